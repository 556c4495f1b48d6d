"""Continuous-time models made discrete (design §2): forward Euler (``A = I + T Ac``,
``B = T Bc``, the paper's choice; also in interval arithmetic, so enclosures stay guaranteed)
or exact zero-order hold (``expm`` of the block matrix, per point; in floats for the search
aids, and as a guaranteed interval enclosure, :func:`interval_expm`, for the witness check)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.linalg

from .interval import EnclosureError, Interval, interval_matmul

# Taylor order of :func:`interval_expm` after scaling to ||X||_inf <= 1/2: the remainder bound
# 2^-17 / 17! (1 - 1/36)^-1 is 2e-20, below the rounding of the sum itself
TAYLOR_ORDER = 16

TimeDomain = Literal["discrete", "continuous"]
Discretization = Literal["euler", "zoh"]


def euler(
    a: np.ndarray, b: np.ndarray, bd: np.ndarray, t: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward Euler of stacks (count, n, .): ``I + T A``, ``T B``, ``T Bd``."""
    return np.eye(a.shape[-1]) + t * a, t * b, t * bd


def euler_intervals(
    a: Interval, b: Interval, bd: Interval, t: float
) -> tuple[Interval, Interval, Interval]:
    """:func:`euler` in outward-rounded interval arithmetic (guaranteed)."""
    step = Interval(t)
    return Interval(np.eye(a.lo.shape[-1])) + step * a, step * b, step * bd


def zero_order_hold(
    a: np.ndarray, b: np.ndarray, t: float, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation per point: ``expm([[A, B], [0, 0]] T)``."""
    count, n, _ = a.shape
    k = b.shape[2]
    ad, bd_all = np.empty_like(a), np.empty_like(b)
    for i in range(count):
        block = np.zeros((n + k, n + k))
        block[:n, :n], block[:n, n:] = a[i], b[i]
        e = scipy.linalg.expm(block * t)
        ad[i], bd_all[i] = e[:n, :n], e[:n, n:]
    return ad, bd_all[:, :, :m], bd_all[:, :, m:]


def interval_expm(m: Interval) -> Interval:
    """A guaranteed enclosure of ``expm(M)`` for every ``M`` in the stacked interval matrices
    ``m`` (count, N, N): scaling and squaring with a Taylor remainder bound (Moler and Van
    Loan, "Nineteen dubious ways", method 3), in outward-rounded interval arithmetic.

    With ``X = M / 2^s``, ``||X||_inf <= nu <= 1/2``: ``expm(X) = sum_{j<=q} X^j / j! + R``
    with ``||R||_inf <= nu^{q+1} / (q+1)! / (1 - nu / (q+2))``, so every entry of ``R`` lies
    in ``[-rho, rho]``; then ``expm(M) = expm(X)^(2^s)`` by ``s`` interval squarings.

    >>> e = interval_expm(Interval.point(np.array([[[0.0, 1.0], [0.0, 0.0]]])))
    >>> bool(np.all(e.lo <= [[1, 1], [0, 1]]) and np.all(e.hi >= [[1, 1], [0, 1]]))
    True

    Raises:
        EnclosureError: if an entry is not finite.
    """
    magnitude = np.maximum(np.abs(m.lo), np.abs(m.hi))
    if not np.all(np.isfinite(magnitude)):
        raise EnclosureError("expm of a matrix with a non-finite entry")
    norm = float(np.max(np.sum(magnitude, axis=-1), initial=0.0)) * (1 + 1e-12)
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    x = m * Interval.point(2.0**-squarings)
    nu = norm * 2.0**-squarings * (1 + 1e-12)
    identity = Interval.point(np.broadcast_to(np.eye(m.lo.shape[-1]), m.lo.shape).copy())
    total, term = identity, identity
    for j in range(1, TAYLOR_ORDER + 1):
        term = interval_matmul(term, x) * Interval.point(1.0 / j)
        total = total + term
    factorial = float(np.prod(np.arange(1, TAYLOR_ORDER + 2, dtype=np.float64)))
    rho = nu ** (TAYLOR_ORDER + 1) / factorial / (1 - nu / (TAYLOR_ORDER + 2)) * (1 + 1e-10)
    total = total + Interval(-rho, rho)
    for _ in range(squarings):
        total = interval_matmul(total, total)
    if not (np.all(np.isfinite(total.lo)) and np.all(np.isfinite(total.hi))):
        raise EnclosureError("expm enclosure overflowed")
    return total


def zero_order_hold_intervals(
    a: Interval, b: Interval, t: float, m: int
) -> tuple[Interval, Interval, Interval]:
    """:func:`zero_order_hold` as guaranteed enclosures (:func:`interval_expm` of the block
    ``[[A, B], [0, 0]] T``) of stacks (count, n, .) of interval matrices."""
    count, n, _ = a.lo.shape
    k = b.lo.shape[2]
    lo, hi = np.zeros((count, n + k, n + k)), np.zeros((count, n + k, n + k))
    lo[:, :n, :n], hi[:, :n, :n] = a.lo, a.hi
    lo[:, :n, n:], hi[:, :n, n:] = b.lo, b.hi
    e = interval_expm(Interval(lo, hi) * Interval.point(t))
    part = Interval._trusted
    return (
        part(e.lo[:, :n, :n], e.hi[:, :n, :n]),
        part(e.lo[:, :n, n : n + m], e.hi[:, :n, n : n + m]),
        part(e.lo[:, :n, n + m :], e.hi[:, :n, n + m :]),
    )


__all__ = [
    "Discretization",
    "TimeDomain",
    "euler",
    "euler_intervals",
    "interval_expm",
    "zero_order_hold",
    "zero_order_hold_intervals",
]
