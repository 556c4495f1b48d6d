"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.interval``: ``sin`` and
``cos`` of a box that reaches a peak or a trough are clipped to their true range ``[-1, 1]``
(module docstring: clipping to the true range loses nothing), not merely enclosed."""

from __future__ import annotations

import numpy as np

from ftceval.model import Interval


def test_sin_and_cos_of_a_box_through_a_peak_and_a_trough_are_exactly_minus_one_to_one() -> None:
    box = Interval(np.array([-2.0, 3.0]), np.array([2.0, 7.0]))  # ±pi/2 and pi, 2 pi inside
    for image in (box.sin(), box.cos()):
        np.testing.assert_array_equal(image.lo.min(), -1.0)
        np.testing.assert_array_equal(image.hi.max(), 1.0)
    np.testing.assert_array_equal(box.sin().hi[0], 1.0)
    np.testing.assert_array_equal(box.sin().lo[0], -1.0)
