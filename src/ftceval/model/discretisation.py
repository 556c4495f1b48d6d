"""Continuous-time models made discrete (design §2): forward Euler (``A = I + T Ac``,
``B = T Bc``, the paper's choice; also in interval arithmetic, so enclosures stay guaranteed)
or exact zero-order hold (``expm`` of the block matrix, per point; no interval form)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.linalg

from .interval import Interval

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


__all__ = ["Discretization", "TimeDomain", "euler", "euler_intervals", "zero_order_hold"]
