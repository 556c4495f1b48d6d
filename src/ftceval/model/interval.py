"""Vectorised interval arithmetic with outward rounding, for guaranteed enclosures of matrix
entries over a parameter box (design §2: grid samples do not bound an entry between points).

An :class:`Interval` holds arrays ``lo <= hi`` of one shape. Operations whose result is
unbounded (division by an interval containing 0, ``log`` of a non-positive interval, ``tan``
over a pole) raise :class:`EnclosureError`.

Rounding rule (what makes the enclosures guaranteed, not only approximate):

- ``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754, so their bounds are widened
  outward by **one ulp** (``numpy.nextafter``), which covers the half-ulp rounding error.
- The library functions ``exp log sin cos tan`` and ``**`` are *not* correctly rounded
  (numpy's own accuracy tests allow errors of up to 2 ulp for float64), so their bounds are
  widened by ``LIBRARY_ULPS = 4`` ulp, twice that allowance. ``exp`` is then clipped at 0,
  ``sin``/``cos`` at ``[-1, 1]`` (clipping to the true range loses nothing).
- The extrema of ``sin``/``cos`` and the poles of ``tan`` lie at ``phase + k pi`` with the
  true ``pi``; the float ``k * pi`` can be off by a few ulp of the argument, so a critical
  point within that error of the interval counts as inside (conservative). Beyond
  ``|x| >= PERIODIC_LIMIT = 2**45`` the integer ``k`` itself is not reliable: ``sin``/``cos``
  return ``[-1, 1]`` there and ``tan`` raises.
- ``-x``, ``abs``, ``min``, ``max`` are exact and not widened.

Checked against rigorous ball arithmetic (arb, python-flint) in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

LIBRARY_ULPS = 4
PERIODIC_LIMIT = 2.0**45
# relative error of a float critical point ``phase + k * period`` against the true one: the
# constants pi/2, pi, 2 pi carry half an ulp each and the product and sum one rounding each
_CRITICAL_POINT_ERROR = 4 * float(np.finfo(np.float64).eps)


class EnclosureError(ArithmeticError):
    """The operation has no finite enclosure over the given intervals."""


def _down(x: Array, ulps: int = 1) -> Array:
    out = np.asarray(x, dtype=np.float64)
    for _ in range(ulps):
        out = np.nextafter(out, -np.inf)
    return np.asarray(out, dtype=np.float64)


def _up(x: Array, ulps: int = 1) -> Array:
    out = np.asarray(x, dtype=np.float64)
    for _ in range(ulps):
        out = np.nextafter(out, np.inf)
    return np.asarray(out, dtype=np.float64)


def _library(lo: Array, hi: Array) -> Interval:
    """Bounds computed by a library function, widened by ``LIBRARY_ULPS`` each way."""
    return Interval._trusted(_down(lo, LIBRARY_ULPS), _up(hi, LIBRARY_ULPS))


def _reaches(lo: Array, hi: Array, phase: float, period: float) -> Mask:
    """Where some ``phase + k period`` (k an integer, the constants taken exactly) may lie in
    ``[lo, hi]``. Conservative: a point within the float error of ``[lo, hi]`` counts, so
    ``True`` may be a false alarm (a looser enclosure), ``False`` is never wrong for
    ``|x| < PERIODIC_LIMIT``, where ``(lo - phase) / period`` is within 1 of the true value
    and one of the four integers tried below is the first critical point at or above ``lo``.
    """
    base = np.floor((lo - phase) / period)
    # the four candidates side by side on a new last axis: one numpy call per operation
    point = phase + (base[..., None] + _SHIFTS) * period
    error = _CRITICAL_POINT_ERROR * (np.abs(point) + 1.0)
    inside = (point + error >= lo[..., None]) & (point - error <= hi[..., None])
    return np.asarray(inside.any(axis=-1))


_SHIFTS = np.array([-1.0, 0.0, 1.0, 2.0])


def _huge(lo: Array, hi: Array) -> Mask:
    return np.asarray((np.abs(lo) >= PERIODIC_LIMIT) | (np.abs(hi) >= PERIODIC_LIMIT))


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
        """Construct without broadcasting, for results of the operations below (ordered by
        construction); NaN is still refused, by the one comparison ``lo <= hi`` (False
        where either bound is NaN; also where an operation broke the order)."""
        if not np.less_equal(lo, hi).all():
            raise EnclosureError("interval operation produced NaN (or lower > upper)")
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
        return Interval._trusted(
            np.asarray(np.nextafter(lo, -np.inf), dtype=np.float64),
            np.asarray(np.nextafter(hi, np.inf), dtype=np.float64),
        )

    def __add__(self, other: Interval) -> Interval:
        return Interval.rounded(self.lo + other.lo, self.hi + other.hi)

    def __sub__(self, other: Interval) -> Interval:
        return Interval.rounded(self.lo - other.hi, self.hi - other.lo)

    def __neg__(self) -> Interval:
        return Interval._trusted(-self.hi, -self.lo)

    def __mul__(self, other: Interval) -> Interval:
        if other.lo is other.hi or self.lo is self.hi:
            # a point factor (a constant, :meth:`point`): two of the four products are the
            # other two, so the same bounds from half the operations
            point, wide = (other, self) if other.lo is other.hi else (self, other)
            low_end, high_end = wide.lo * point.lo, wide.hi * point.lo
            return Interval.rounded(np.minimum(low_end, high_end), np.maximum(low_end, high_end))
        a, b = self.lo * other.lo, self.lo * other.hi
        c, d = self.hi * other.lo, self.hi * other.hi
        low = np.minimum(np.minimum(a, b), np.minimum(c, d))
        high = np.maximum(np.maximum(a, b), np.maximum(c, d))
        return Interval.rounded(low, high)

    def reciprocal(self) -> Interval:
        if np.any((self.lo <= 0) & (self.hi >= 0)):
            raise EnclosureError("division by an interval that contains 0")
        return Interval.rounded(1.0 / self.hi, 1.0 / self.lo)

    def __truediv__(self, other: Interval) -> Interval:
        return self * other.reciprocal()

    def power(self, exponent: float) -> Interval:
        """``x ** p`` for a constant ``p``: integer powers on any interval, others on
        ``x >= 0``. Bounds from ``numpy.power`` (a library function: ``LIBRARY_ULPS``)."""
        if float(exponent).is_integer():
            p = int(exponent)
            if p < 0:
                return self.power(-p).reciprocal()
            if p == 0:
                return Interval(np.ones_like(self.lo))
            a, b = self.lo**p, self.hi**p
            if p % 2 == 1:
                return _library(a, b)
            straddles = (self.lo <= 0) & (self.hi >= 0)
            even = _library(np.where(straddles, 0.0, np.minimum(a, b)), np.maximum(a, b))
            return Interval._trusted(np.maximum(even.lo, 0.0), even.hi)
        if np.any(self.lo < 0):
            raise EnclosureError("non-integer power of an interval with negative values")
        if exponent < 0:
            return self.power(-exponent).reciprocal()
        powered = _library(self.lo**exponent, self.hi**exponent)
        return Interval._trusted(np.maximum(powered.lo, 0.0), powered.hi)

    # monotone elementary functions -----------------------------------------------------
    def exp(self) -> Interval:
        bounds = _library(np.exp(self.lo), np.exp(self.hi))
        return Interval._trusted(np.maximum(bounds.lo, 0.0), bounds.hi)

    def log(self) -> Interval:
        if np.any(self.lo <= 0):
            raise EnclosureError("log of an interval that reaches 0 or below")
        return _library(np.log(self.lo), np.log(self.hi))

    def sqrt(self) -> Interval:
        if np.any(self.lo < 0):
            raise EnclosureError("sqrt of an interval with negative values")
        root = Interval.rounded(np.sqrt(self.lo), np.sqrt(self.hi))
        return Interval._trusted(np.maximum(root.lo, 0.0), root.hi)

    def abs(self) -> Interval:
        low = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(abs(self.lo), abs(self.hi)))
        return Interval(low, np.maximum(abs(self.lo), abs(self.hi)))

    def minimum(self, other: Interval) -> Interval:
        return Interval(np.minimum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    def maximum(self, other: Interval) -> Interval:
        return Interval(np.maximum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    # periodic functions: extrema where a critical point lies inside -----------------
    def _periodic(self, function: np.ufunc, peak: float, trough: float) -> Interval:
        """``function`` (sin or cos) with maxima at ``peak + 2k pi`` and minima at
        ``trough + 2k pi``: the endpoint values, replaced by +-1 where :func:`_reaches`
        finds a critical point inside, widened by ``LIBRARY_ULPS`` and clipped to [-1, 1]."""
        lo, hi = self.lo, self.hi
        at_lo, at_hi = function(lo), function(hi)
        huge = _huge(lo, hi)
        high = np.where(_reaches(lo, hi, peak, 2 * np.pi) | huge, 1.0, np.maximum(at_lo, at_hi))
        low = np.where(_reaches(lo, hi, trough, 2 * np.pi) | huge, -1.0, np.minimum(at_lo, at_hi))
        bounds = _library(low, high)
        return Interval._trusted(np.maximum(bounds.lo, -1.0), np.minimum(bounds.hi, 1.0))

    def sin(self) -> Interval:
        return self._periodic(np.sin, np.pi / 2, -np.pi / 2)

    def cos(self) -> Interval:
        return self._periodic(np.cos, 0.0, np.pi)

    def tan(self) -> Interval:
        # tan is increasing between its poles at pi/2 + k pi
        if np.any(_huge(self.lo, self.hi)):
            raise EnclosureError(f"tan beyond |x| >= {PERIODIC_LIMIT:g}: poles not excluded")
        if np.any(_reaches(self.lo, self.hi, np.pi / 2, np.pi)):
            raise EnclosureError("tan over an interval that contains a pole")
        return _library(np.tan(self.lo), np.tan(self.hi))

    # ---------------------------------------------------------------- smooth extras
    def tanh(self) -> Interval:
        bounds = _library(np.tanh(self.lo), np.tanh(self.hi))
        return Interval._trusted(np.maximum(bounds.lo, -1.0), np.minimum(bounds.hi, 1.0))

    def sinc(self) -> Interval:
        """``sin(x) / x`` (1 at 0). sinc is even and decreasing on ``[0, 4.49]``, so over
        ``|x|`` in ``[m, M]`` the part up to ``SINC_SPLIT = 3`` is bounded by its endpoint
        values (widened by ``SINC_ULPS``: the library error of sin, relative, can be up to
        twice as many ulp of the quotient, plus the division's) and the part
        beyond by ``sin(x) * (1 / x)`` in interval arithmetic; clipped to the true range
        ``[SINC_MIN, 1]``."""
        m, big = _magnitudes(self.lo, self.hi)
        inner = m <= SINC_SPLIT
        near, far = np.where(inner, m, 0.0), np.where(inner, np.minimum(big, SINC_SPLIT), 0.0)
        inner_hi = _up(_sinc_float(near), SINC_ULPS)
        inner_lo = _down(_sinc_float(far), SINC_ULPS)
        outer = big > SINC_SPLIT
        start = np.where(outer, np.maximum(m, SINC_SPLIT), SINC_SPLIT)
        tail = Interval._trusted(start, np.where(outer, big, SINC_SPLIT))
        tail_value = tail.sin() * tail.reciprocal()
        lo = np.where(inner, inner_lo, np.inf)
        hi = np.where(inner, inner_hi, -np.inf)
        lo = np.where(outer, np.minimum(lo, tail_value.lo), lo)
        hi = np.where(outer, np.maximum(hi, tail_value.hi), hi)
        return Interval._trusted(np.maximum(lo, SINC_MIN), np.minimum(hi, 1.0))

    def sinc_slope(self) -> Interval:
        """The derivative of sinc, ``(x cos x - sin x) / x^2`` (0 at 0), an odd function:
        from ``sinc(x) = int_0^1 cos(t x) dt``, ``|sinc'(x)| <= 1 / 2`` (the clip); on
        ``[0, 1]`` the alternating series gives ``-x/3 <= sinc'(x) <= -x/3 + x^3/30`` (both
        decreasing), beyond 1 interval evaluation of the closed form. The positive and the
        negative part of the interval are enclosed separately and hulled."""
        positive = self.hi >= 0
        negative = self.lo < 0
        p_lo, p_hi = _sinc_slope_nonnegative(
            np.where(positive, np.maximum(self.lo, 0.0), 0.0), np.where(positive, self.hi, 0.0)
        )
        n_lo, n_hi = _sinc_slope_nonnegative(
            np.where(negative, np.maximum(-self.hi, 0.0), 0.0), np.where(negative, -self.lo, 0.0)
        )
        lo = np.minimum(np.where(positive, p_lo, np.inf), np.where(negative, -n_hi, np.inf))
        hi = np.maximum(np.where(positive, p_hi, -np.inf), np.where(negative, -n_lo, -np.inf))
        return Interval._trusted(lo, hi)


SINC_SPLIT = 3.0
SINC_ULPS = 2 * LIBRARY_ULPS + 1
SINC_MIN = -0.2173  # below the global minimum of sinc, -0.21723362821 at x = 4.4934


def interval_matmul(left: Interval, right: Interval) -> Interval:
    """Interval matrix product ``(..., n, k) @ (..., k, p)`` of stacks (leading axes
    broadcast), rounded outward at every operation."""
    shape = np.broadcast_shapes(left.lo[..., :, :1].shape, right.lo[..., :1, :].shape)
    total = Interval.point(np.zeros(shape))
    for j in range(left.lo.shape[-1]):
        column = Interval._trusted(left.lo[..., :, j : j + 1], left.hi[..., :, j : j + 1])
        row = Interval._trusted(right.lo[..., j : j + 1, :], right.hi[..., j : j + 1, :])
        total = total + column * row
    return total


def _magnitudes(lo: Array, hi: Array) -> tuple[Array, Array]:
    """``min |x|`` and ``max |x|`` over ``[lo, hi]``."""
    straddles = (lo <= 0) & (hi >= 0)
    small = np.where(straddles, 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return small, np.maximum(np.abs(lo), np.abs(hi))


def _sinc_float(x: Array) -> Array:
    """sinc in floats (1 at 0)."""
    safe = np.where(x == 0, 1.0, x)
    return np.asarray(np.where(x == 0, 1.0, np.sin(safe) / safe), dtype=np.float64)


def _sinc_slope_nonnegative(m: Array, big: Array) -> tuple[Array, Array]:
    """Bounds of sinc' over ``[m, big]``, ``0 <= m <= big`` (:meth:`Interval.sinc_slope`)."""
    series = m <= 1.0
    near = Interval.point(np.where(series, m, 0.0))
    far = Interval.point(np.where(series, np.minimum(big, 1.0), 0.0))
    third = Interval.point(np.float64(3.0))
    lo = np.where(series, (-(far / third)).lo, np.inf)
    upper = -(near / third) + near.power(3) / Interval.point(np.float64(30.0))
    hi = np.where(series, upper.hi, -np.inf)
    closed = big > 1.0
    x = Interval._trusted(np.where(closed, np.maximum(m, 1.0), 1.0), np.where(closed, big, 1.0))
    value = (x * x.cos() - x.sin()) * x.power(2).reciprocal()
    lo = np.where(closed, np.minimum(lo, value.lo), lo)
    hi = np.where(closed, np.maximum(hi, value.hi), hi)
    return np.maximum(lo, -0.5), np.minimum(hi, 0.5)
