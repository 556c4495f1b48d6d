"""Interval enclosures for the backward step of Eq. (4)/(5) (design §2, §3): the interval
matrix products and inverses, and the
enclosures of ``A^-1``, ``-A^-1 B``, ``-A^-1 Bd`` over one parameter cell (guaranteed by
interval evaluation, or bounding grid samples only, and saying which).

All arithmetic is the outward-rounded :class:`~ftceval.model.interval.Interval` arithmetic, so
guaranteed results contain the exact ones (sampled-containment tests in
``tests/test_soundness_model.py``).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..rounding import difference_up
from ..sets import IntervalMatrix
from .base import ModelError
from .checks import (
    BALANCED_CONDITION_LIMIT,
    ill_conditioned,
    neumann,
    point_text,
    scale_free_conditions,
)
from .interval import Interval, interval_matmul

if TYPE_CHECKING:
    from .lpv import LPVModel


@dataclass(frozen=True)
class BackwardEnclosure:
    """Enclosures of the backward-step matrices over one parameter cell (Eq. (5)).

    ``guaranteed`` is True when they come from interval evaluation (sound for every ``rho``
    in the cell), False when from samples (they bound the samples only).
    """

    a_inv: IntervalMatrix
    neg_a_inv_b: IntervalMatrix
    neg_a_inv_bd: IntervalMatrix
    guaranteed: bool
    cell: dict[str, tuple[float, float]] = field(default_factory=dict)


def hull(values: Interval) -> Interval:
    """Hull over the leading (pieces) axis."""
    return Interval(values.lo.min(axis=0), values.hi.max(axis=0))


def interval_inverse(matrix: IntervalMatrix) -> IntervalMatrix:
    """Guaranteed enclosure of the inverses of every matrix in ``matrix``.

    Raises:
        ModelError: when the interval may contain a singular matrix.
    """
    inverse = _interval_inverse(Interval(matrix.lower, matrix.upper))
    return IntervalMatrix(inverse.lo, inverse.hi)


def interval_inverses(lower: np.ndarray, upper: np.ndarray) -> list[IntervalMatrix]:
    """:func:`interval_inverse` of every interval matrix ``[lower[k], upper[k]]`` of a stack
    (count, n, n), in one vectorised computation (the input pieces of a mean-value step).

    Raises:
        ModelError: when some interval may contain a singular matrix.
    """
    lo, hi = interval_inverse_bounds(lower, upper)
    return [IntervalMatrix(a, b) for a, b in zip(lo, hi, strict=True)]


def interval_inverse_bounds(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`interval_inverses` as two stacked arrays (count, n, n) of lower and upper
    bounds, for callers that work on the whole stack at once.

    Raises:
        ModelError: when some interval may contain a singular matrix.
    """
    inverse = _interval_inverse(Interval(lower, upper))
    return inverse.lo, inverse.hi


def _interval_inverse(a: Interval) -> Interval:
    """Guaranteed enclosure of ``{A^-1 : A in [A]}`` (second-order Neumann bound), for one
    interval matrix or a stack of them (leading axes).

    With ``M ≈ mid(A)^-1`` and ``F = I - M A``, entrywise ``|F| <= |I - M mid| + |M| rad =: Fb``
    and ``q = ||Fb||_inf`` (:func:`neumann`). If ``q < 1``, ``A^-1 = M + F M + F^2 (I - F)^-1
    M``, so entrywise ``|A^-1 - M| <= Fb |M| + q^2 / (1 - q) ||M||_inf``. Exact structure is
    kept where it matters: a diagonal interval ``A`` gets zero off-diagonal first-order terms.

    Raises:
        ModelError: when ``q >= 1`` for some matrix (it may contain a singular matrix).
    """
    mid = np.clip((a.lo + a.hi) / 2, a.lo, a.hi)  # [mid -+ rad] contains [A] exactly
    m, f_bound, q = neumann(mid, np.maximum(difference_up(a.hi, mid), difference_up(mid, a.lo)))
    if not np.all(q < 1.0):
        raise ModelError("interval A may be singular over the cell")
    norm_m = np.max(np.sum(np.abs(m), axis=-1), axis=-1)
    second = (q * q / (1.0 - q) * norm_m)[..., None, None]
    spread = f_bound @ np.abs(m) + second
    spread = np.nextafter(spread * (1 + 1e-12), np.inf)
    return Interval.rounded(np.asarray(m - spread), np.asarray(m + spread))


def interval_backward_enclosure(
    model: LPVModel,
    cell: Mapping[str, tuple[float, float]],
    state_box: tuple[np.ndarray, np.ndarray] | None,
) -> BackwardEnclosure:
    """Guaranteed inverse and products over the interval matrices of the cell."""
    a, b, bd = model._discrete_intervals(cell, state_box)
    a_inv = _interval_inverse(a)
    neg_b = -interval_matmul(a_inv, b)
    neg_bd = -interval_matmul(a_inv, bd)
    return BackwardEnclosure(
        IntervalMatrix(a_inv.lo, a_inv.hi),
        IntervalMatrix(neg_b.lo, neg_b.hi),
        IntervalMatrix(neg_bd.lo, neg_bd.hi),
        guaranteed=True,
        cell=dict(cell),
    )


def sampled_backward_enclosure(
    model: LPVModel,
    cell: Mapping[str, tuple[float, float]],
    state_box: tuple[np.ndarray, np.ndarray] | None,
) -> BackwardEnclosure:
    """Enclosures of the sampled backward matrices (cell corners and centre, state-box
    corners and centre): they bound the samples only, ``guaranteed=False``.

    Raises:
        ModelError: naming the sample where ``A`` is singular, ill-conditioned or not
            finite (never numpy's ``LinAlgError``).
    """
    names = list(cell)
    parameter_points = list(itertools.product(*[sorted(set(cell[n])) for n in names]))
    parameter_points.append(tuple((cell[n][0] + cell[n][1]) / 2 for n in names))
    if state_box is not None:
        lo, hi = state_box
        state_points = [np.array(c) for c in itertools.product(*zip(lo, hi, strict=True))]
        state_points.append((lo + hi) / 2)
    else:
        state_points = [np.zeros(model.n_states)]
    combos = list(itertools.product(parameter_points, state_points))
    count = len(combos)
    params = {n: np.array([c[0][i] for c in combos]) for i, n in enumerate(names)}
    states = np.array([c[1] for c in combos]) if model.state_dependent else None
    a, b, bd = model.discrete_matrices(params, states, count)
    conditions = scale_free_conditions(a)
    worst = int(np.argmax(conditions))
    if conditions[worst] > BALANCED_CONDITION_LIMIT:
        where = {n: float(params[n][worst]) for n in names}
        if states is not None:
            where.update({n: float(v) for n, v in zip(model.states, states[worst], strict=True)})
        span = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in cell.items())
        raise ModelError(f"{ill_conditioned(conditions[worst], point_text(where))} ({span})")
    a_inv = np.linalg.inv(a)
    return BackwardEnclosure(
        IntervalMatrix.from_samples(a_inv),
        IntervalMatrix.from_samples(-a_inv @ b),
        IntervalMatrix.from_samples(-a_inv @ bd),
        guaranteed=False,
        cell=dict(cell),
    )


__all__ = [
    "BackwardEnclosure",
    "hull",
    "interval_backward_enclosure",
    "interval_inverse",
    "interval_inverse_bounds",
    "interval_inverses",
    "interval_matmul",
    "sampled_backward_enclosure",
]
