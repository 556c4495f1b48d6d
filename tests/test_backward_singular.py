"""The LTI backward operator and a singular ``A`` (design §6): the zonotope step needs
``A^-1`` and refuses a singular ``A`` with a clear error, also where ``np.linalg.inv``
returns a meaningless inverse without raising; constrained zonotopes take it. Singularity is
decided exactly on the float entries (:func:`ftceval.viability.backward._singular`)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.viability import System, ViabilitySettings, backward_operator
from ftceval.viability.backward import _singular

# exactly singular (the second row is three times the first, exactly: 48-bit entries), yet
# LAPACK's pivots do not vanish and np.linalg.inv returns entries of about 6e16
SINGULAR = np.array([[0.09999999999999987, 0.6999999999999993], [0.0, 0.0]])
SINGULAR[1] = 3 * SINGULAR[0]


def _system(a: np.ndarray) -> System:
    n = a.shape[0]
    return System(
        LPVModel.from_matrices(a, np.ones((n, 1))),
        (-np.ones(n), np.ones(n)),
        (-np.ones(1), np.ones(1)),
        (np.zeros(0), np.zeros(0)),
    )


def test_an_exactly_singular_a_that_numpy_inverts_is_refused_with_a_clear_error() -> None:
    assert np.all(np.isfinite(np.linalg.inv(SINGULAR)))  # numpy does not notice
    with pytest.raises(ValueError, match="A is singular"):
        backward_operator(_system(SINGULAR), ViabilitySettings())
    operator = backward_operator(_system(SINGULAR), ViabilitySettings(sets="constrained"))
    assert operator.lti is None and operator.forward is not None


def test_a_regular_a_keeps_its_inverse() -> None:
    a = np.array([[1.0, 1.0 / 3.0], [3.0, 1.0 + 2.0**-20]])
    operator = backward_operator(_system(a), ViabilitySettings())
    assert operator.lti is not None  # a guaranteed interval inverse
    np.testing.assert_allclose(operator.lti.mid @ a, np.eye(2), atol=1e-3)


def _determinant(rows: list[list[Fraction]]) -> Fraction:
    """Leibniz's formula: independent of the elimination under test."""
    n = len(rows)
    total = Fraction(0)
    for perm in itertools.permutations(range(n)):
        inversions = sum(perm[i] > perm[j] for i in range(n) for j in range(i + 1, n))
        term = Fraction(-1 if inversions % 2 else 1)
        for i, j in enumerate(perm):
            term *= rows[i][j]
        total += term
    return total


entries = st.sampled_from([-2.0, -1.0, -0.5, 0.0, 0.1, 0.3, 1.0, 3.0])


@given(st.lists(entries, min_size=9, max_size=9), st.sampled_from([None, 0.3, 3.0, -1.0]))
def test_singular_is_an_exact_zero_determinant(values: list[float], factor: float | None) -> None:
    a = np.reshape(values, (3, 3))
    if factor is not None:  # a row that is another times a factor (exact or rounded)
        a[2] = factor * a[0]
    exact = _determinant([[Fraction(float(v)) for v in row] for row in a])
    assert _singular(a) == (exact == 0)
