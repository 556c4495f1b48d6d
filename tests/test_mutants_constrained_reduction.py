"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.constrained_reduction``:
the outward pad of the implied factor intervals (``PROPAGATION_PAD`` times the row's
magnitude ``|b_i| + sum_k |A_ik| max(|lo_k|, |hi_k|)`` over ``|A_ij|``: what covers the
rounding of the propagation, Scott 2016 §4.1) and what :func:`factor_bounds` learns from the
constraints (a cut, or emptiness). Any wider box is sound, so the soundness tests cannot see
a smaller pad or a skipped propagation; these values can."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.sets import ConstrainedZonotope, factor_bounds
from ftceval.sets.constrained_reduction import PROPAGATION_PAD, _implied


def test_the_implied_intervals_are_padded_by_the_row_magnitude() -> None:
    """``1e6 xi_0 + 3e6 xi_1 = 1e6`` over ``xi_0 in [-1, 1]``, ``xi_1 in [-2, 2]``: ``xi_0 in
    [-5, 7]``, ``xi_1 in [0, 2/3]``, each padded by ``PAD (1e6 + 1e6 + 6e6) / |A_ij|``."""
    a, b = np.array([[1e6, 3e6]]), np.array([1e6])
    rows, cols, r_lo, r_hi = _implied(a, b, np.array([-1.0, -2.0]), np.array([1.0, 2.0]))
    assert rows.tolist() == [0, 0] and cols.tolist() == [0, 1]
    magnitude = 1e6 + 1e6 + 6e6
    pads = PROPAGATION_PAD * magnitude / np.array([1e6, 3e6])
    np.testing.assert_allclose(r_lo, np.array([-5.0, 0.0]) - pads, rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(r_hi, np.array([7.0, 2.0 / 3.0]) + pads, rtol=0.0, atol=1e-14)


def test_factor_bounds_cut_the_factors_by_every_constraint() -> None:
    """``xi_0 + xi_1 = 1.5``: both factors in ``[0.5, 1]`` (padded); with a second row
    ``xi_2 = 0.25`` the third factor too (one row or two, the propagation runs)."""
    one = ConstrainedZonotope([0.0], [[1.0, 1.0, 1.0]], [[1.0, 1.0, 0.0]], [1.5])
    bounds = factor_bounds(one)
    assert bounds is not None
    np.testing.assert_allclose(bounds[0], [0.5, 0.5, -1.0], atol=1e-9)
    two = ConstrainedZonotope(
        [0.0], [[1.0, 1.0, 1.0]], [[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [1.5, 0.25]
    )
    bounds = factor_bounds(two)
    assert bounds is not None
    np.testing.assert_allclose(bounds[0], [0.5, 0.5, 0.25], atol=1e-9)
    np.testing.assert_allclose(bounds[1], [1.0, 1.0, 0.25], atol=1e-9)


@pytest.mark.parametrize("b", [3.0, -2.5])
def test_factor_bounds_prove_an_infeasible_constraint_empty(b: float) -> None:
    """``xi_0 + xi_1 = b`` with ``|b| > 2`` has no factor in ``[-1, 1]^2``."""
    assert factor_bounds(ConstrainedZonotope([0.0], [[1.0, 1.0]], [[1.0, 1.0]], [b])) is None
