"""Interval matrices ``[M] = {M : lower <= M <= upper}`` and their action on zonotopes.

The product ``[M] Z`` is enclosed by the zonotope inclusion of the paper's Property 6.2, in the
form used by Eq. (5) (Alamo, Bravo, Camacho 2005, Automatica 41):

    [M] <c, G>  ⊆  < mid(M) c, [ mid(M) G , diag( rad(M) (|c| + |G| 1) ) ] >

Proof sketch: ``M = mid + D`` with ``|D| <= rad``; for ``x = c + G xi`` the error term
satisfies ``|D x| <= rad |x| <= rad (|c| + |G| 1)`` componentwise. The result therefore
**contains** ``{M x : M in [M], x in Z}``, and it is exact when ``rad = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._arrays import FloatArray, as_matrix, frozen_array
from .zonotope import Zonotope


@dataclass(frozen=True, eq=False, init=False)
class IntervalMatrix:
    """An interval matrix with elementwise bounds ``lower <= upper`` (both (m, n)).

    ``M @ Z`` encloses ``{A x : A in M, x in Z}`` (design §2, Eq. (5)):

    >>> from ftceval.sets import Zonotope
    >>> m = IntervalMatrix([[0.9, 0.0], [0.0, 1.0]], [[1.1, 0.1], [0.0, 1.0]])
    >>> image = m @ Zonotope.from_bounds([-1, -1], [1, 1])
    >>> [round(float(v), 12) for v in image.interval_hull()[1]]  # rounded outward
    [1.2, 1.0]
    >>> image.contains(Zonotope.from_bounds([-1, -1], [1, 1])).status
    'contained'

    Raises:
        ValueError: on NaN/Inf, shape mismatch, or ``lower > upper`` anywhere.
    """

    lower: FloatArray
    upper: FloatArray

    __array_ufunc__ = None

    def __init__(self, lower: ArrayLike, upper: ArrayLike | None = None) -> None:
        lo = as_matrix(lower, "interval matrix lower bound")
        hi = lo if upper is None else as_matrix(upper, "interval matrix upper bound")
        if hi.shape != lo.shape:
            raise ValueError(f"interval matrix bounds have shapes {lo.shape} and {hi.shape}")
        if np.any(lo > hi):
            i, j = (int(v) for v in np.argwhere(lo > hi)[0])
            raise ValueError(f"interval matrix lower bound exceeds upper bound at ({i}, {j})")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @classmethod
    def from_samples(cls, samples: ArrayLike) -> IntervalMatrix:
        """Elementwise min/max of a stack of matrices, shape (k, m, n), ``k >= 1``.

        This encloses the *samples*, not what lies between them: a matrix function sampled on
        a grid may leave this hull between grid points.
        """
        stack = frozen_array(samples, "matrix samples", 3)
        if stack.shape[0] == 0:
            raise ValueError("from_samples needs at least one matrix")
        return cls(stack.min(axis=0), stack.max(axis=0))

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.lower.shape[0]), int(self.lower.shape[1]))

    @property
    def mid(self) -> FloatArray:
        """Centre matrix ``(lower + upper) / 2``."""
        return np.asarray((self.lower + self.upper) / 2.0, dtype=np.float64)

    @property
    def rad(self) -> FloatArray:
        """Radius matrix ``(upper - lower) / 2`` (half the paper's ``diam``)."""
        return np.asarray((self.upper - self.lower) / 2.0, dtype=np.float64)

    def contains_matrix(self, matrix: ArrayLike, tol: float = 0.0) -> bool:
        """Whether ``lower - tol <= M <= upper + tol`` elementwise."""
        m = as_matrix(matrix, "matrix")
        return bool(np.all(m >= self.lower - tol) and np.all(m <= self.upper + tol))

    def hull(self, other: IntervalMatrix) -> IntervalMatrix:
        """Smallest interval matrix containing both."""
        return IntervalMatrix(
            np.minimum(self.lower, other.lower), np.maximum(self.upper, other.upper)
        )

    def __neg__(self) -> IntervalMatrix:
        return IntervalMatrix(-self.upper, -self.lower)

    def __repr__(self) -> str:
        return f"IntervalMatrix(shape={self.shape}, max_rad={float(np.max(self.rad, initial=0))})"

    def __matmul__(self, zonotope: Zonotope) -> Zonotope:
        """Zonotope inclusion of ``[M] Z`` (Property 6.2 / Eq. (5)); contains the true set."""
        if not isinstance(zonotope, Zonotope):
            return NotImplemented
        if self.shape[1] != zonotope.dim:
            raise ValueError(
                f"interval matrix has {self.shape[1]} columns, zonotope has dim {zonotope.dim}"
            )
        mid, rad = self.mid, self.rad
        center = mid @ zonotope.center
        spread = rad @ (np.abs(zonotope.center) + zonotope.radius())
        wrap = np.diag(spread)[:, spread > 0]
        return Zonotope(center, np.hstack([mid @ zonotope.generators, wrap]))
