"""Vectorised interval arithmetic with outward rounding, for guaranteed enclosures of matrix
entries over a parameter box (NOTES §2: grid samples do not bound an entry between points).

An :class:`Interval` holds arrays ``lo <= hi`` of one shape. Every operation widens its result
outward by one ulp on each side (``numpy.nextafter``), which covers the rounding error of a
single correctly rounded float operation; the enclosure is therefore guaranteed, not only
approximate. Operations whose result is unbounded (division by an interval containing 0,
``log`` of a non-positive interval) raise :class:`EnclosureError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


class EnclosureError(ArithmeticError):
    """The operation has no finite enclosure over the given intervals."""


def _down(x: Array) -> Array:
    return np.asarray(np.nextafter(x, -np.inf), dtype=np.float64)


def _up(x: Array) -> Array:
    return np.asarray(np.nextafter(x, np.inf), dtype=np.float64)


@dataclass(frozen=True, eq=False, init=False)
class Interval:
    """Intervals ``[lo, hi]`` elementwise (arrays of a common shape; scalars are 0-d)."""

    lo: Array
    hi: Array

    def __init__(self, lo: ArrayLike, hi: ArrayLike | None = None) -> None:
        low = np.asarray(lo, dtype=np.float64)
        high = low if hi is None else np.asarray(hi, dtype=np.float64)
        low, high = np.broadcast_arrays(low, high)
        if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low > high):
            raise EnclosureError("invalid interval (NaN or lower > upper)")
        object.__setattr__(self, "lo", np.array(low))
        object.__setattr__(self, "hi", np.array(high))

    @staticmethod
    def _trusted(lo: Array, hi: Array) -> Interval:
        """Construct without the broadcasting and ordering checks, for results of the
        operations below (ordered by construction); NaN is still refused."""
        if np.isnan(lo).any() or np.isnan(hi).any():
            raise EnclosureError("interval operation produced NaN")
        out = object.__new__(Interval)
        object.__setattr__(out, "lo", lo)
        object.__setattr__(out, "hi", hi)
        return out

    @staticmethod
    def point(value: ArrayLike) -> Interval:
        """The degenerate interval ``[v, v]`` (fast path, no ordering check needed)."""
        v = np.asarray(value, dtype=np.float64)
        return Interval._trusted(v, v)

    @staticmethod
    def rounded(lo: Array, hi: Array) -> Interval:
        """An interval widened outward by one ulp (the rounding of one operation)."""
        return Interval._trusted(_down(lo), _up(hi))

    def __add__(self, other: Interval) -> Interval:
        return Interval.rounded(self.lo + other.lo, self.hi + other.hi)

    def __sub__(self, other: Interval) -> Interval:
        return Interval.rounded(self.lo - other.hi, self.hi - other.lo)

    def __neg__(self) -> Interval:
        return Interval._trusted(-self.hi, -self.lo)

    def __mul__(self, other: Interval) -> Interval:
        products = np.stack(
            [self.lo * other.lo, self.lo * other.hi, self.hi * other.lo, self.hi * other.hi]
        )
        return Interval.rounded(products.min(axis=0), products.max(axis=0))

    def reciprocal(self) -> Interval:
        if np.any((self.lo <= 0) & (self.hi >= 0)):
            raise EnclosureError("division by an interval that contains 0")
        return Interval.rounded(1.0 / self.hi, 1.0 / self.lo)

    def __truediv__(self, other: Interval) -> Interval:
        return self * other.reciprocal()

    def power(self, exponent: float) -> Interval:
        """``x ** p`` for a constant ``p``: integer powers on any interval, others on
        ``x >= 0``."""
        if float(exponent).is_integer():
            p = int(exponent)
            if p < 0:
                return self.power(-p).reciprocal()
            if p == 0:
                return Interval(np.ones_like(self.lo))
            a, b = self.lo**p, self.hi**p
            if p % 2 == 1:
                return Interval.rounded(a, b)
            low = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(a, b))
            return Interval.rounded(low, np.maximum(a, b))
        if np.any(self.lo < 0):
            raise EnclosureError("non-integer power of an interval with negative values")
        if exponent < 0:
            return self.power(-exponent).reciprocal()
        return Interval.rounded(self.lo**exponent, self.hi**exponent)

    # monotone elementary functions -----------------------------------------------------
    def exp(self) -> Interval:
        return Interval.rounded(np.exp(self.lo), np.exp(self.hi))

    def log(self) -> Interval:
        if np.any(self.lo <= 0):
            raise EnclosureError("log of an interval that reaches 0 or below")
        return Interval.rounded(np.log(self.lo), np.log(self.hi))

    def sqrt(self) -> Interval:
        if np.any(self.lo < 0):
            raise EnclosureError("sqrt of an interval with negative values")
        return Interval.rounded(np.sqrt(self.lo), np.sqrt(self.hi))

    def abs(self) -> Interval:
        low = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(abs(self.lo), abs(self.hi)))
        return Interval(low, np.maximum(abs(self.lo), abs(self.hi)))

    def minimum(self, other: Interval) -> Interval:
        return Interval(np.minimum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    def maximum(self, other: Interval) -> Interval:
        return Interval(np.maximum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    # periodic functions: extrema where a critical point lies inside -----------------
    def sin(self) -> Interval:
        return (self - Interval(np.pi / 2)).cos()

    def cos(self) -> Interval:
        lo, hi = self.lo, self.hi
        values = np.stack([np.cos(lo), np.cos(hi)])
        low, high = values.min(axis=0), values.max(axis=0)
        # cos reaches +1 at 2k pi and -1 at (2k+1) pi
        k_max = np.ceil(lo / (2 * np.pi))
        has_max = k_max * 2 * np.pi <= hi
        k_min = np.ceil((lo - np.pi) / (2 * np.pi))
        has_min = k_min * 2 * np.pi + np.pi <= hi
        wide = (hi - lo) >= 2 * np.pi
        high = np.where(has_max | wide, 1.0, high)
        low = np.where(has_min | wide, -1.0, low)
        rounded = Interval.rounded(low, high)
        return Interval(np.maximum(rounded.lo, -1.0), np.minimum(rounded.hi, 1.0))

    def tan(self) -> Interval:
        # tan is increasing between its poles at pi/2 + k pi
        k = np.ceil((self.lo - np.pi / 2) / np.pi)
        if np.any(k * np.pi + np.pi / 2 <= self.hi):
            raise EnclosureError("tan over an interval that contains a pole")
        return Interval.rounded(np.tan(self.lo), np.tan(self.hi))
