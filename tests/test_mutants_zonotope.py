"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.zonotope``: the support
function refuses a direction of the wrong length by name (design §3: bad input is a located
error, not a numpy broadcasting message), and its value is exact."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.sets import Zonotope


def test_the_support_function_is_exact_and_checks_the_direction() -> None:
    zonotope = Zonotope(np.array([1.0, -1.0]), np.array([[1.0, 0.5], [0.0, 2.0]]))
    assert zonotope.support([1.0, 1.0]) == 0.0 + 1.0 + 2.5
    with pytest.raises(ValueError, match="direction must have length 2"):
        zonotope.support([1.0, 1.0, 1.0])
