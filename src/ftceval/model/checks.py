"""Is ``A`` invertible and well conditioned? Condition numbers, the interval regularity test
(Rohn's sufficient condition, by the Neumann series) and the model check built on them
(design §2: a backward step of Eq. (4)/(5) needs ``A^-1`` at every parameter value).

Soundness direction: a model that passes :func:`check_invertible` has an invertible ``A``
at every parameter value of its range; :func:`condition_bounds` are guaranteed upper bounds.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from ..rounding import UNDERFLOW, gamma
from .base import ModelError
from .expressions import EnclosureError
from .interval import Interval

if TYPE_CHECKING:
    from .lpv import LPVModel

CONDITION_LIMIT = 1e12  # a midpoint matrix is not inverted above this condition number
# Models are refused above this scale-free condition number of A (the smaller of cond(A) and
# cond of the balanced A, see scale_free_conditions): one step of A^-1 then
# loses more than half of the 16 digits, and the intersections (pinv) and certified LP tests
# (tolerances ~1e-9) work on rounding noise within a few steps (a condition number of 9e8 broke
# end_only basins). Balancing keeps a mere rescaling of the states acceptable.
BALANCED_CONDITION_LIMIT = 1e8


def check_invertible(
    model: LPVModel, state_box: tuple[np.ndarray, np.ndarray] | None = None
) -> None:
    """Raise :class:`ModelError` where ``A`` is singular or ill-conditioned, at a grid
    point or anywhere in a grid cell.

    1. Every grid point: the scale-free condition number of ``A``
       (:func:`scale_free_conditions`, so a mere rescaling of the states is not refused)
       must be at most ``BALANCED_CONDITION_LIMIT``.
    2. Every grid cell, when the entries have an interval form (discrete or Euler): the
       cell is cut into ``MAX_PIECES`` pieces and each piece's interval matrix must pass
       the sufficient regularity test (Neumann/Rohn: ``|| |I - M mid| + |M| rad ||_inf
       < 1``), which proves that *no* matrix of the piece is singular, with a
       guaranteed bound on the scale-free condition number at most the limit
       (:func:`condition_bounds`). A piece that fails is reported with its parameter
       values, and with the sampled value where ``A`` is (numerically) singular if one
       of its corners or its centre is. Sound in the direction that matters: a model
       that passes has an invertible ``A`` at every parameter value of the range; a
       model refused may, rarely, be regular with a too-wide enclosure (refine the
       grid).
       Entries without interval form over a piece (a pole) are left to the sampled
       enclosures, which say they are not guaranteed.

    Quasi-LPV models are checked with the states in ``state_box`` (default: at 0).
    Cost: ``MAX_PIECES`` interval evaluations and ``n x n`` inversions per cell.
    """
    grid = model.parameter_grid()
    count = model.grid_size()
    states = None
    if model.state_dependent:
        point = np.zeros(model.n_states) if state_box is None else _box_centre(state_box)
        states = np.repeat(point[None, :], count, axis=0)
    a, _, _ = model.discrete_matrices(grid, states, count)
    conditions = scale_free_conditions(a)
    for k in range(count):
        if conditions[k] > BALANCED_CONDITION_LIMIT:
            where = point_text({n: float(v[k]) for n, v in grid.items()}) or "constant A"
            raise ModelError(ill_conditioned(conditions[k], where))
    if model.time == "continuous" and model.discretization == "zoh":
        return  # expm(Ac T) is invertible for every Ac; its conditioning is sampled above
    box = state_box
    if model.state_dependent and box is None:
        box = (np.zeros(model.n_states), np.zeros(model.n_states))
    for cell in model.parameter_cells():
        if any(lo < hi for lo, hi in cell.values()) or model.state_dependent:
            _check_cell_regular(model, cell, box)


def _check_cell_regular(
    model: LPVModel,
    cell: Mapping[str, tuple[float, float]],
    state_box: tuple[np.ndarray, np.ndarray] | None,
) -> None:
    """Step 2 of :func:`check_invertible` for one cell."""
    try:
        pieces, a, _, _ = model._piece_intervals(cell, state_box)
    except EnclosureError:
        return
    bounds = condition_bounds(a)
    failed = np.flatnonzero(~(bounds <= BALANCED_CONDITION_LIMIT))
    if failed.size == 0:
        return
    piece = {n: pieces[int(failed[0])][i] for i, n in enumerate(cell)}
    span = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in cell.items())
    samples = _corners_and_centre(piece)
    params = {n: np.array([p[n] for p in samples]) for n in piece}
    states = None
    if model.state_dependent and state_box is not None:
        states = np.repeat(_box_centre(state_box)[None, :], len(samples), axis=0)
    values, _, _ = model.discrete_matrices(params, states, len(samples))
    conditions = scale_free_conditions(values)
    worst = int(np.argmax(conditions))
    if conditions[worst] > BALANCED_CONDITION_LIMIT:
        raise ModelError(
            f"{ill_conditioned(conditions[worst], point_text(samples[worst]))} (grid cell {span})"
        )
    where = ", ".join(f"{n} in [{lo:.6g}, {hi:.6g}]" for n, (lo, hi) in piece.items())
    reason = (
        "the interval regularity test fails there"
        if np.isinf(bounds[failed[0]])
        else f"guaranteed condition bound {bounds[failed[0]]:.3g}"
    )
    raise ModelError(
        f"A may be singular or ill-conditioned for {where} (grid cell {span}): {reason} "
        f"(largest sampled condition number {conditions[worst]:.3g}); refine the "
        "parameter grid if A is in fact well-conditioned"
    )


def neumann(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M ≈ mid^-1``, ``Fb = |I - M mid| + |M| rad`` and ``q = ||Fb||_inf`` for a stack of
    interval matrices ``mid ± rad`` (leading axes); ``q = inf`` (and ``M = Fb = nan``) where
    ``mid`` is not finite or too ill-conditioned to invert (condition above
    ``CONDITION_LIMIT``). For every ``A`` in the interval, ``|I - M A| <= Fb`` entrywise, so
    ``q < 1`` proves every such ``A`` invertible (Rohn's sufficient regularity condition, in
    the infinity norm). ``Fb`` is an upper bound in exact arithmetic: the float residual
    ``I - M mid`` is off by at most ``gamma_{n+1} (I + |M| |mid|)`` (Higham, §3.5), far more
    than the residual itself for an ill-conditioned ``mid``, and ``|M| rad`` by
    ``gamma_n |M| rad``."""
    n = mid.shape[-1]
    flat_mid, flat_rad = mid.reshape(-1, n, n), rad.reshape(-1, n, n)
    m = np.full_like(flat_mid, np.nan)
    f_bound = np.full_like(flat_mid, np.nan)
    q = np.full(flat_mid.shape[0], np.inf)
    usable = (condition_numbers(flat_mid) <= CONDITION_LIMIT) & np.all(
        np.isfinite(flat_rad), axis=(1, 2)
    )
    if np.any(usable):
        m[usable] = np.linalg.inv(flat_mid[usable])
        f_bound[usable] = _residual_bound(m[usable], flat_mid[usable], flat_rad[usable])
        q[usable] = np.max(np.sum(f_bound[usable], axis=2), axis=1)
    q[~np.isfinite(q)] = np.inf
    shape = mid.shape[:-2]
    return m.reshape(mid.shape), f_bound.reshape(mid.shape), q.reshape(shape)


def _residual_bound(m: np.ndarray, mid: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """``|I - M mid| + |M| rad`` bounded above in exact arithmetic (see :func:`neumann`)."""
    n = mid.shape[-1]
    eye = np.eye(n)
    magnitude = np.abs(m)
    rounding = gamma(n + 1) * (eye + magnitude @ np.abs(mid)) + (n + 1) * UNDERFLOW
    spread = (magnitude @ rad) * (1 + gamma(n + 1))
    total = (np.abs(eye - m @ mid) + rounding + spread) * (1 + gamma(4))
    return np.asarray(np.nextafter(total, np.inf), dtype=np.float64)


def balance(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``D^-1 [mid ± rad] D`` per matrix of a stack, ``D`` from balancing the midpoint
    (:func:`scipy.linalg.matrix_balance`, LAPACK ``gebal`` without permutation): powers of
    2, so the scaling is exact. Non-finite midpoints are left as they are."""
    scaled_mid, scaled_rad = np.array(mid), np.array(rad)
    for k, matrix in enumerate(mid):
        if np.all(np.isfinite(matrix)):
            _, (scale, _) = scipy.linalg.matrix_balance(matrix, permute=False, separate=True)
            similarity = scale[None, :] / scale[:, None]  # entry a_ij d_j / d_i
            scaled_mid[k], scaled_rad[k] = matrix * similarity, rad[k] * similarity
    return scaled_mid, scaled_rad


def norm_condition_bounds(mid: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """Guaranteed upper bounds on the infinity-norm condition number of every matrix of each
    interval ``mid ± rad`` of a stack; ``inf`` where the regularity test fails.
    ``||A||_inf <= || |mid| + rad ||_inf`` and, by the Neumann series of :func:`neumann`,
    ``||A^-1||_inf <= ||M||_inf / (1 - q)`` when ``q < 1`` (which also proves every ``A`` of
    the interval invertible: Rohn's sufficient regularity condition)."""
    m, _, q = neumann(mid, rad)
    out = np.full(q.shape, np.inf)
    regular = q < 1.0
    norm_a = np.max(np.sum(np.abs(mid) + rad, axis=2), axis=1)
    norm_m = np.max(np.sum(np.abs(m), axis=2), axis=1)
    out[regular] = norm_a[regular] * norm_m[regular] / (1.0 - q[regular])
    return out


def condition_bounds(a: Interval) -> np.ndarray:
    """Guaranteed upper bounds, one per interval matrix of a stack ``(count, n, n)``, on the
    scale-free condition number (the smaller of the plain and the balanced one,
    :func:`balance`) of every matrix in it; ``inf`` where the interval may contain a
    singular matrix. Balancing runs only where the plain bound exceeds the limit.
    Cost: one inversion per matrix, plus one balancing and inversion where needed."""
    mid, rad = (a.lo + a.hi) / 2, (a.hi - a.lo) / 2
    out = norm_condition_bounds(mid, rad)
    high = out > BALANCED_CONDITION_LIMIT
    if np.any(high):
        out[high] = np.minimum(out[high], norm_condition_bounds(*balance(mid[high], rad[high])))
    return out


def condition_numbers(a: np.ndarray) -> np.ndarray:
    """2-norm condition numbers of a stack (leading axes), ``inf`` for a matrix with a
    non-finite entry or whose SVD fails (numpy raises ``LinAlgError`` on NaN)."""
    n = a.shape[-1]
    flat = a.reshape(-1, n, n)
    out = np.full(flat.shape[0], np.inf)
    finite = np.all(np.isfinite(flat), axis=(1, 2))
    if np.any(finite):
        try:
            with np.errstate(all="ignore"):
                out[finite] = np.linalg.cond(flat[finite])
        except np.linalg.LinAlgError:
            pass  # keep inf: no usable SVD
    out[~np.isfinite(out)] = np.inf
    return out.reshape(a.shape[:-2])


def scale_free_conditions(a: np.ndarray) -> np.ndarray:
    """Condition numbers of a stack ``(count, n, n)``, each the smaller of ``cond(A)`` and
    ``cond(D^-1 A D)`` with ``D`` from balancing (:func:`balance`); ``inf`` where ``A`` has
    a non-finite entry. A diagonal similarity is a rescaling of the states, which changes
    ``cond(A)`` but not how well the backward step is posed: the 1e5-scaled double
    integrator has ``cond(A) = 1e10`` and a balanced condition number of about 2.6."""
    out = condition_numbers(a)
    high = out > BALANCED_CONDITION_LIMIT
    if np.any(high):
        balanced, _ = balance(a[high], np.zeros_like(a[high]))
        out[high] = np.minimum(out[high], condition_numbers(balanced))
    return np.asarray(out, dtype=np.float64)


def point_text(point: Mapping[str, float]) -> str:
    return ", ".join(f"{n}={v:.6g}" for n, v in point.items())


def ill_conditioned(condition: float, where: str) -> str:
    return (
        f"A is singular or ill-conditioned (condition number {condition:.3g} > "
        f"{BALANCED_CONDITION_LIMIT:g}) at {where}"
    )


def _box_centre(box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    return np.asarray((box[0] + box[1]) / 2, dtype=np.float64)


def _corners_and_centre(piece: Mapping[str, tuple[float, float]]) -> list[dict[str, float]]:
    names = list(piece)
    corners = [
        dict(zip(names, c, strict=True))
        for c in itertools.product(*[sorted(set(piece[n])) for n in names])
    ]
    return [*corners, {n: (lo + hi) / 2 for n, (lo, hi) in piece.items()}]


__all__ = [
    "BALANCED_CONDITION_LIMIT",
    "CONDITION_LIMIT",
    "check_invertible",
    "condition_bounds",
    "condition_numbers",
    "ill_conditioned",
    "neumann",
    "norm_condition_bounds",
    "scale_free_conditions",
]
