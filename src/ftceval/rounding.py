"""The floating-point constants of every rounding bound in the package (IEEE 754 binary64,
round to nearest): the unit roundoff ``u``, a bound on the error of one product that
underflows, and Higham's ``gamma_K = K u / (1 - K u)`` (the relative error of ``K`` chained
roundings; Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1)."""

from __future__ import annotations

import numpy as np

UNIT_ROUNDOFF = 2.0**-53
UNDERFLOW = 1e-300  # > the error of one product that underflows (half the least subnormal)


def gamma(count: int) -> float:
    """Higham's ``gamma_K`` for ``K = count`` (``count * UNIT_ROUNDOFF < 1``).

    >>> gamma(1) > UNIT_ROUNDOFF
    True
    """
    return count * UNIT_ROUNDOFF / (1 - count * UNIT_ROUNDOFF)


def sum_bounds(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tightest float bounds ``lo <= a + b <= hi`` of the exact sum (elementwise):
    ``fl(a + b)`` on both sides when the addition is exact, else it and its neighbour on the
    side of the error, which Knuth's TwoSum finds exactly (Higham, §4.3). Finite inputs.

    >>> [float(v) for v in sum_bounds(np.array(1.0), np.array(0.25))]  # exact: one point
    [1.25, 1.25]
    >>> lo, hi = sum_bounds(np.array(0.1), np.array(0.2))  # 0.30000000000000004 is above
    >>> float(lo) < float(hi) == 0.30000000000000004
    True
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    s = a + b
    b_part = s - a
    error = (a - (s - b_part)) + (b - b_part)
    lo = np.where(error < 0, np.nextafter(s, -np.inf), s)
    hi = np.where(error > 0, np.nextafter(s, np.inf), s)
    return np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)


def difference_up(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least float ``>= a - b`` in exact arithmetic (elementwise): ``fl(a - b)`` when the
    subtraction is exact, else the next float up (:func:`sum_bounds`).

    >>> float(difference_up(np.array(1.0), np.array(0.25)))  # exact: not widened
    0.75
    """
    return sum_bounds(np.asarray(a, dtype=np.float64), -np.asarray(b, dtype=np.float64))[1]
