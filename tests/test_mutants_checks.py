"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.checks``: the exact
diagonal similarity of :func:`balance` (LAPACK ``gebal`` without permutation, powers of 2)
and the balanced bound that :func:`condition_bounds` takes where the plain one exceeds the
limit (design §2: the backward step needs ``A^-1``; a rescaling of the states is not an
ill-posed model), and the stacked :func:`condition_numbers` (which matrix is ``inf``)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ftceval.model import Interval
from ftceval.model.checks import (
    BALANCED_CONDITION_LIMIT,
    balance,
    condition_bounds,
    condition_numbers,
    norm_condition_bounds,
    scale_free_conditions,
)

# the double integrator with the position in 1e-5 m: cond(A) = 1e10. gebal without
# permutation scales by D = diag(2^11, 2^-5), so D^-1 A D has 1e5 * 2^-16 above the diagonal
SCALED = np.array([[1.0, 1e5], [0.0, 1.0]])
RADIUS = np.array([[0.0, 1e3], [0.0, 0.0]])
SIMILARITY = np.array([[1.0, 2.0**-16], [2.0**16, 1.0]])  # d_j / d_i


def test_balance_is_the_exact_diagonal_similarity_of_gebal_without_permutation() -> None:
    mid, rad = balance(SCALED[None], RADIUS[None])
    np.testing.assert_array_equal(mid[0], SCALED * SIMILARITY)
    np.testing.assert_array_equal(rad[0], RADIUS * SIMILARITY)


def test_balance_leaves_a_non_finite_midpoint_as_it_is() -> None:
    stack = np.stack([np.array([[np.inf, 1e5], [0.0, 1.0]]), SCALED])
    mid, rad = balance(stack, np.zeros_like(stack))
    np.testing.assert_array_equal(mid[0], stack[0])
    np.testing.assert_array_equal(mid[1], SCALED * SIMILARITY)
    np.testing.assert_array_equal(rad, 0.0)


def test_condition_bounds_of_a_rescaled_interval_are_those_of_the_balanced_one() -> None:
    interval = Interval((SCALED - RADIUS)[None], (SCALED + RADIUS)[None])
    plain = norm_condition_bounds(SCALED[None], RADIUS[None])
    balanced = norm_condition_bounds((SCALED * SIMILARITY)[None], (RADIUS * SIMILARITY)[None])
    assert plain[0] > BALANCED_CONDITION_LIMIT
    assert balanced[0] < 10.0
    np.testing.assert_array_equal(condition_bounds(interval), balanced)


def test_scale_free_condition_of_a_rescaled_matrix_is_the_balanced_one() -> None:
    expected = np.linalg.cond(SCALED * SIMILARITY)
    np.testing.assert_allclose(scale_free_conditions(SCALED[None]), [expected], rtol=1e-12)


def test_condition_numbers_of_a_stack_mark_only_the_non_finite_matrix() -> None:
    """``inf`` for the matrix with a NaN entry and for a singular one (silently), the true
    condition number of the others; a single matrix gives a scalar."""
    stack = np.array([np.eye(2), [[np.nan, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 0.0]]])
    with warnings.catch_warnings(), np.errstate(all="warn"):
        warnings.simplefilter("error")
        out = condition_numbers(stack)
    np.testing.assert_array_equal(out, [1.0, np.inf, np.inf])
    single = condition_numbers(np.diag([2.0, 1.0]))
    assert single.shape == () and float(single) == pytest.approx(2.0)
