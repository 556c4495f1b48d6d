"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.intersection``: which
candidate :func:`intersect` returns. Any combination ``E Z1 + (I - E) Z2`` contains
``Z1 ∩ Z2`` (Eq. (27)), so the soundness tests cannot tell a wrong ``E`` or a dropped
candidate; the F-radius of ``Z ∩ Z`` can: ``E* = 1/2 I`` halves each generator, so the
combined candidate has ``1/sqrt(2)`` of the F-radius of ``Z`` (design §3)."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.sets import Zonotope
from ftceval.sets.intersection import intersect

# the largest generator entry 2, not 1: the scaling by it must cancel in E*
ZONOTOPE = Zonotope(np.array([0.5, -1.0]), np.array([[2.0, 0.0, 0.5], [0.0, 1.0, 0.5]]))


def test_the_intersection_of_a_zonotope_with_itself_is_the_optimal_combination() -> None:
    both = intersect(ZONOTOPE, ZONOTOPE)
    radius = ZONOTOPE.frobenius_radius()
    assert both.frobenius_radius() == pytest.approx(radius / np.sqrt(2.0), rel=1e-9)
    np.testing.assert_allclose(both.center, ZONOTOPE.center, rtol=0.0, atol=1e-15)
    hull, expected = both.interval_hull(), ZONOTOPE.interval_hull()
    np.testing.assert_allclose(hull[0], expected[0], rtol=1e-12)
    np.testing.assert_allclose(hull[1], expected[1], rtol=1e-12)
