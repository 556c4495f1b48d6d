"""Certified LP tests on constrained zonotopes: emptiness, point membership, support function,
interval hull (scipy's HiGHS; design §3 and §6).

Same discipline as :mod:`.containment`: an LP status is never believed; a *yes* needs a
primal point re-checked in numpy (residual and bound), a *no* a dual vector whose bound is
recomputed in numpy. The tolerances are :data:`.containment.NORM_TOL` and
:data:`.containment.RESIDUAL_TOL`.

Emptiness and membership are one question on the lifted zonotope ``<[c; -b], [G; A]>``
(Scott 2016, §4.3): ``x ∈ <c, G, A, b>`` iff ``[x - c; b] ∈ <0, [G; A]>``, and the CZ is
non-empty iff ``b ∈ <0, A>``. It is answered by the elastic LP of :func:`elastic_membership`
(bounds and equality rows only, which HiGHS solves faster than the zonotope-norm form with its
``2 g`` inequality rows), certified as in :mod:`.containment`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import csc_array

from ..rounding import UNDERFLOW, UNIT_ROUNDOFF
from ._arrays import FloatArray, StatusFlag, as_vector
from .constrained import ConstrainedZonotope
from .containment import (
    HIGHS_OPTIONS,
    NORM_TOL,
    RESIDUAL_TOL,
    InconclusiveTestError,
    PointMembership,
)
from .lp import solve_lp

EmptinessStatus = Literal["empty", "nonempty", "unknown"]

# LPs with at least this many constraint-matrix entries (rows x columns) go to HiGHS's
# interior-point solver (with its crossover to a vertex, so primal and duals are as the
# simplex's): on the membership LP of a 32-state, 30-step basin it took 374 ms against
# 3,967 ms for the dual simplex, 66 against 280 ms at 16 states; below it the simplex is
# faster (7.3 against 9.7 ms at 112 x 376 entries).
IPM_ENTRIES = 100_000


def _options(rows: int, columns: int) -> dict[str, float | str]:
    """The HiGHS options of an LP of this size (:data:`IPM_ENTRIES`)."""
    if rows * columns < IPM_ENTRIES:
        return dict(HIGHS_OPTIONS)
    return {**HIGHS_OPTIONS, "solver": "ipm"}


@dataclass(frozen=True)
class Emptiness:
    """Certified emptiness of a CZ: ``nonempty`` with ``factors`` (``A xi = b``,
    ``||xi||_inf <= 1 + NORM_TOL``), ``empty`` with ``direction`` ``w`` (``|w'b| >
    (1 + NORM_TOL) ||A'w||_1``: no ``xi`` in the box solves the rows), or ``unknown``."""

    status: EmptinessStatus
    factors: FloatArray | None = field(default=None, repr=False)
    direction: FloatArray | None = field(default=None, repr=False)

    empty = StatusFlag("empty")
    nonempty = StatusFlag("nonempty")


def _elastic_rows(generators: FloatArray) -> csc_array:
    """``[M, I, -I]`` in compressed-column form, built in numpy: scipy's sparse stacking
    cost as much as solving the LP of a 16-row membership test (1.4 ms)."""
    rows, g = generators.shape
    transposed = generators.T
    mask = transposed != 0
    counts = np.cumsum(np.count_nonzero(mask, axis=1))
    nonzeros = int(counts[-1]) if g else 0
    start = np.concatenate([[0], counts, nonzeros + np.arange(1, 2 * rows + 1)])
    index = np.concatenate([np.nonzero(mask)[1], np.arange(rows), np.arange(rows)])
    value = np.concatenate([transposed[mask], np.ones(rows), -np.ones(rows)])
    return csc_array((value, index, start), shape=(rows, g + 2 * rows))


def _gamma(length: int) -> float:
    """Higham's ``gamma`` for a dot product of ``length`` terms, doubled: it also covers the
    rounding of the computed magnitude ``|x|'|y|`` it multiplies (Higham 2002, Eq. (3.5))."""
    return 2.0 * (length + 2) * UNIT_ROUNDOFF


def dual_norm_bound(generators: FloatArray, offset: FloatArray, w: FloatArray) -> float:
    """A guaranteed lower bound of ``|w'r| / ||M'w||_1`` (``M = generators``, ``r = offset``)
    computed in floating point: the numerator rounded down and the denominator up by the
    dot-product error bound ``|fl(x'y) - x'y| <= gamma |x|'|y|`` plus an underflow term,
    so that a value above 1 proves that no ``||xi||_inf <= 1`` solves ``M xi = r`` whatever
    the rounding (Eq. (28)); 0 where the rounding may cancel the numerator. Cost: two
    products with ``M``."""
    rows, columns = generators.shape
    magnitude = np.abs(w)
    gamma = _gamma(rows)
    error = gamma * float(magnitude @ np.abs(offset)) + rows * UNDERFLOW
    numerator = abs(float(w @ offset)) - np.nextafter(error, np.inf)
    numerator = float(np.nextafter(np.nextafter(numerator, -np.inf), -np.inf))
    if not numerator > 0.0:
        return 0.0
    column_error = gamma * (np.abs(generators).T @ magnitude) + rows * UNDERFLOW
    total = float(np.sum(np.abs(generators.T @ w) + column_error))
    denominator = float(np.nextafter(total * (1.0 + _gamma(columns)), np.inf))
    return float(np.nextafter(numerator / denominator, -np.inf))


def _certified(
    generators: FloatArray, offset: FloatArray, xi: FloatArray | None, w: FloatArray | None
) -> PointMembership:
    """The membership answer that a primal ``xi`` and a dual ``w`` certify (module
    docstring of :func:`elastic_membership`), ``unknown`` if neither does."""
    scale = 1.0 + float(np.max(np.abs(offset), initial=0.0))
    scale += float(np.max(np.abs(generators), initial=0.0))
    norm_lower = 0.0
    if xi is not None:
        factors = np.clip(xi, -1.0, 1.0)
        residual = float(np.max(np.abs(generators @ factors - offset), initial=0.0))
        if residual <= RESIDUAL_TOL * scale:
            norm = float(np.max(np.abs(factors), initial=0.0))
            return PointMembership("inside", norm, norm_lower, factors, None)
    direction: FloatArray | None = None
    if w is not None and np.all(np.isfinite(w)):
        norm_lower = dual_norm_bound(generators, offset, w)
        if norm_lower > 0.0:
            direction = np.sign(float(w @ offset)) * w / float(np.linalg.norm(w))
    status = "outside" if norm_lower > 1.0 + NORM_TOL else "unknown"
    return PointMembership(status, float("inf"), norm_lower, None, direction)  # type: ignore[arg-type]


def elastic_membership(generators: FloatArray, offset: FloatArray) -> PointMembership:
    """Certified membership of ``r`` in ``<0, M>`` (``M = generators``).

    Small problems (fewer than :data:`IPM_ENTRIES` entries) first solve the feasibility LP
    ``M xi = r, -1 <= xi <= 1`` (dual simplex, no presolve: HiGHS then returns its Farkas
    ray on infeasibility; 4.1 against 6.2 ms at 112 rows); where that certifies nothing,
    and for large problems (interior point), the elastic LP ``min ||s||_1 s.t.
    M xi + s = r, -1 <= xi <= 1``, whose equality marginals are the dual.

    Certificates, re-checked in numpy: *inside* by the primal ``xi`` (clipped to the box,
    residual ``||M xi - r||_inf <= RESIDUAL_TOL * scale``); *outside* by a dual ``w`` (the
    ray, or the marginals) whose bound ``|w'r| / ||M'w||_1 > 1 + NORM_TOL`` proves that no
    ``||xi||_inf <= 1 + NORM_TOL`` solves ``M xi = r`` (Eq. (28): ``w'r = w'M xi <=
    ||M'w||_1 ||xi||_inf``). ``norm_upper`` is ``||xi||_inf`` (``<= 1``) or ``inf``.
    Cost: one LP with ``g`` variables, or with ``g + 2 rows``, and ``rows`` equality rows.
    """
    rows, g = generators.shape
    if rows * g < IPM_ENTRIES:
        options: dict[str, float | str] = {**HIGHS_OPTIONS, "presolve": "off"}
        result = solve_lp(
            np.zeros(g), A_eq=generators, b_eq=offset, bounds=(-1.0, 1.0), options=options
        )
        ray = result.get("dual_ray")
        answer = _certified(generators, offset, result.x, ray)
        if answer.status != "unknown":
            return answer
    a_eq = _elastic_rows(generators)
    cost = np.concatenate([np.zeros(g), np.ones(2 * rows)])
    bounds = [(-1.0, 1.0)] * g + [(0.0, None)] * (2 * rows)
    options = _options(rows, g + 2 * rows)
    result = solve_lp(cost, A_eq=a_eq, b_eq=offset, bounds=bounds, options=options)
    xi = None if result.x is None else np.asarray(result.x[:g], dtype=np.float64)
    marginals = getattr(getattr(result, "eqlin", None), "marginals", None)
    w = None if marginals is None else np.asarray(marginals, dtype=np.float64)
    return _certified(generators, offset, xi, w)


def emptiness(cz: ConstrainedZonotope) -> Emptiness:
    """Certified emptiness test: the membership of ``b`` in ``<0, A>``.

    Exact up to the module tolerances; a set without rows is non-empty without an LP.
    Cost: one LP with ``g + 1`` variables and ``r`` equality rows.
    """
    if cz.n_constraints == 0:
        return Emptiness("nonempty", np.zeros(cz.n_generators))
    answer = elastic_membership(cz.A, cz.b)
    status: EmptinessStatus = {"inside": "nonempty", "outside": "empty", "unknown": "unknown"}[
        answer.status
    ]  # type: ignore[assignment]
    return Emptiness(status, answer.factors, answer.direction)


def is_empty(cz: ConstrainedZonotope) -> bool:
    """Whether ``cz`` is empty.

    Raises:
        InconclusiveTestError: when neither answer could be certified.
    """
    answer = emptiness(cz)
    if answer.status == "unknown":
        raise InconclusiveTestError("emptiness undecided (rows feasible only within tolerance)")
    return answer.empty


def membership(cz: ConstrainedZonotope, x: ArrayLike) -> PointMembership:
    """Certified three-valued membership of ``x`` in ``cz`` (exact up to the tolerances).

    The result is that of the lifted problem: ``factors`` solve ``G xi = x - c`` and
    ``A xi = b``; ``direction`` (length ``n + r``) is the lifted dual vector ``w`` with
    ``w'[x - c; b] > ||[G; A]'w||_1`` when ``outside``. Cost: one LP with ``g + 1``
    variables and ``n + r`` equality rows.
    """
    point = as_vector(x, "point", cz.dim)
    lifted = np.vstack([cz.generators, cz.A])
    return elastic_membership(lifted, np.concatenate([point - cz.center, cz.b]))


def contains_point(cz: ConstrainedZonotope, x: ArrayLike) -> bool:
    """Whether ``x`` lies in ``cz``.

    Raises:
        InconclusiveTestError: when neither answer could be certified (a point within about
            ``NORM_TOL`` of the boundary, or a solver failure).
    """
    return membership(cz, x).decided()


@dataclass(frozen=True)
class Support:
    """Certified bounds ``lower <= h(d) <= upper`` on the support function ``h(d) =
    max {d'x : x in CZ}``.

    ``upper`` is ``d'c + lambda'b + ||G'd - A'lambda||_1`` for the recorded ``multipliers``
    ``lambda`` (weak duality: valid for *every* ``lambda``), ``-inf`` when the set is
    proven empty. ``lower`` is ``d'x*`` for the re-checked maximiser ``x* = c + G xi*``
    (rows within ``RESIDUAL_TOL``), ``-inf`` when none was verified.
    """

    lower: float
    upper: float
    maximiser: FloatArray | None = field(default=None, repr=False)
    multipliers: FloatArray | None = field(default=None, repr=False)

    @property
    def value(self) -> float:
        """The sound (outer) value: ``upper``."""
        return self.upper


def _dual_upper(cz: ConstrainedZonotope, d: FloatArray, lam: FloatArray) -> float:
    q = cz.generators.T @ d - cz.A.T @ lam
    return float(d @ cz.center + lam @ cz.b + np.sum(np.abs(q)))


def support(cz: ConstrainedZonotope, direction: ArrayLike) -> Support:
    """Support function of ``cz`` in ``direction`` (Scott 2016, §3; design §6), certified.

    Algorithm: without rows, the closed form ``d'c + ||G'd||_1``. Otherwise the LP
    ``max d'G xi s.t. A xi = b, -1 <= xi <= 1``; its equality marginals (both signs tried:
    each gives a valid bound) give ``upper`` by weak duality, recomputed in numpy; the
    primal ``xi`` re-checked gives ``lower``. If no primal is found the set is tested for
    emptiness (a certified empty set has ``upper = -inf``). Soundness: ``upper`` is always
    an upper bound (``lambda = 0`` gives the zonotope part's support). Cost: one LP with
    ``g`` variables and ``r`` rows.
    """
    d = as_vector(direction, "direction", cz.dim)
    q = cz.generators.T @ d
    if cz.n_constraints == 0:
        xi = np.sign(q)
        value = float(d @ cz.center + np.sum(np.abs(q)))
        return Support(value, value, cz.center + cz.generators @ xi, np.zeros(0))
    options = _options(cz.n_constraints, cz.n_generators)
    result = solve_lp(-q, A_eq=cz.A, b_eq=cz.b, bounds=(-1.0, 1.0), options=options)
    candidates = [np.zeros(cz.n_constraints)]
    marginals = getattr(getattr(result, "eqlin", None), "marginals", None)
    if marginals is not None:
        y = np.asarray(marginals, dtype=np.float64)
        candidates += [y, -y]
    uppers = [_dual_upper(cz, d, lam) for lam in candidates]
    best = int(np.argmin(uppers))
    upper, lam = uppers[best], candidates[best]
    if result.x is not None:
        xi = np.clip(np.asarray(result.x, dtype=np.float64), -1.0, 1.0)
        scale = 1.0 + float(np.max(np.abs(cz.b))) + float(np.max(np.abs(cz.A), initial=0.0))
        if float(np.max(np.abs(cz.A @ xi - cz.b))) <= RESIDUAL_TOL * scale:
            point = cz.center + cz.generators @ xi
            return Support(min(float(d @ point), upper), upper, point, lam)
        return Support(-np.inf, upper, None, lam)
    if emptiness(cz).empty:
        return Support(-np.inf, -np.inf, None, None)
    return Support(-np.inf, upper, None, lam)


def interval_hull(cz: ConstrainedZonotope) -> tuple[FloatArray, FloatArray]:
    """A box ``[lower, upper]`` that contains ``cz``: ``upper_i = upper(h(e_i))``,
    ``lower_i = -upper(h(-e_i))`` (sound; tight to the LP tolerances). Coordinates that no
    constrained generator touches use the closed form ``c_i ± ||G_i||_1``. An empty set may
    give ``lower_i > upper_i`` (``±inf``) or a box: either contains it. Cost: at most
    ``2 n`` support LPs."""
    lower = np.empty(cz.dim)
    upper = np.empty(cz.dim)
    touched = np.any(cz.generators[:, np.any(cz.A != 0, axis=0)] != 0, axis=1)
    radius = np.sum(np.abs(cz.generators), axis=1)
    for i in range(cz.dim):
        if not touched[i]:
            lower[i], upper[i] = cz.center[i] - radius[i], cz.center[i] + radius[i]
            continue
        e = np.zeros(cz.dim)
        e[i] = 1.0
        upper[i] = support(cz, e).upper
        lower[i] = -support(cz, -e).upper
    return lower, upper
