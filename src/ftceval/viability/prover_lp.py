"""Certified LP pruning of one search box of the forward prover (design §8, §3): every
mean-value row of every step and coordinate at once, and the backward basins as sets.

The mean-value form of :func:`.prover_enclosure.enclose`, ``x_k ∈ x̂_k + [S_k] δ + [r_k]``
for ``δ = u - û`` in the box ``Δ``, is relaxed to a polyhedron in ``δ``: with ``M_k`` any
float matrix and ``R_k >= |[S_k] - M_k|`` (rounded up), ``[S_k] δ ⊆ M_k δ ± R_k |Δ|`` where
``|Δ|`` is the largest ``|δ|`` of the box. A trajectory of the box that meets the
constraints of step k then satisfies, for every coordinate i,

- the constraint box ``C_k = [l_k, h_k]`` (X before the horizon, the target at it, the state
  domains the contractor proved): ``l_k - x̂_k - r̄_k - e_k <= M_k δ <= h_k - x̂_k - r̲_k + e_k``
  with ``e_k = R_k |Δ|``;
- the basin ``C_{N-k} = <c, G, A, b>`` itself (*meet in the middle* with the set, not its
  hull): some ``η`` with ``|η|_inf <= 1``, ``A η = b`` and
  ``c - x̂_k - r̄_k - e_k <= M_k δ - G η <= c - x̂_k - r̲_k + e_k``.

The rows of different steps and coordinates share ``δ`` (the robot's ``e_x`` and ``e_y``
are coupled through the rotation by omega), which the interval tests and the Gauss-Seidel
contraction of :mod:`.prover`, one row at a time, lose. All rows are written ``a z <= b``
over bounded variables ``z = (δ, η_1, ...)`` with outward-rounded right-hand sides.

Certificate (Farkas): the box is discarded only when some ``y >= 0`` has
``min_{z in bounds} y'(a z - b) > 0`` (then no ``z`` satisfies every row), recomputed with
outward-rounded dot products (:func:`.prover_enclosure.dot`), never the LP status. ``y``
comes from the minimax LP ``min t s.t. a z - t 1 <= b`` (HiGHS through
:func:`~ftceval.sets.lp.solve_lp`, rows equilibrated): its row duals sum to one and give
``min_z y'(a z - b) = t*``. The problem is written directly rather than as a constrained
zonotope (:func:`~ftceval.sets.constrained_lp.emptiness`): a CZ of the same set needs a
slack generator per row, and its certificate is checked to a tolerance, not in rounded
arithmetic.

Soundness: sound for any ``M_k`` (its choice, the midpoint, only decides tightness); the
relaxation contains every trajectory that the mean-value form contains. Cost: one LP with
``steps m + Σ g_j + 1`` variables and at most ``4 steps n + 2 Σ r_j`` rows, about a
millisecond for the robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..sets import ConstrainedZonotope, Zonotope
from ..sets.containment import HIGHS_OPTIONS
from ..sets.lp import equilibrate_rows, solve_lp
from .prover_enclosure import Bounds, Enclosures, dot, up


@dataclass(frozen=True)
class BasinRows:
    """A basin ``<c, G, A, b>`` as the LP reads it (a zonotope has no rows ``A``)."""

    center: np.ndarray
    generators: np.ndarray
    a: np.ndarray
    b: np.ndarray

    @classmethod
    def of(cls, basin: Zonotope | ConstrainedZonotope) -> BasinRows:
        if isinstance(basin, Zonotope):
            g = basin.generators
            return cls(basin.center, g, np.zeros((0, g.shape[1])), np.zeros(0))
        return cls(basin.center, basin.generators, basin.A, basin.b)


@dataclass(frozen=True)
class Relaxation:
    """The polyhedron ``{z : a z <= b, lower <= z <= upper}`` of one box (module
    docstring); the first ``inputs`` variables are ``δ``."""

    a: np.ndarray
    b: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    inputs: int


@dataclass(frozen=True)
class Pruning:
    """The answer for one box: ``infeasible`` (a re-checked Farkas certificate: no
    trajectory of the box meets the constraints), else the LP's ``delta`` where it found
    one (a candidate point sequence ``û + δ``, unchecked)."""

    infeasible: bool
    delta: np.ndarray | None = None


def _reach(box: Bounds, centre: np.ndarray) -> np.ndarray:
    """``max |z - centre|`` over the box, elementwise, rounded up."""
    return np.asarray(np.maximum(up(box.hi - centre), up(centre - box.lo)), dtype=np.float64)


def _linear(matrix: Bounds) -> tuple[np.ndarray, np.ndarray]:
    """A float matrix ``M`` (the midpoint) and ``R >= |[matrix] - M|`` (rounded up)."""
    middle = (matrix.lo + matrix.hi) / 2
    return middle, _reach(matrix, middle)


def _spread(radius: np.ndarray, reach: np.ndarray) -> Bounds:
    """``[-e, e]`` with ``e >= radius |z|`` for ``|z| <= reach`` (rounded up)."""
    e = dot(Bounds.point(radius), Bounds.point(reach)).hi
    return Bounds(-e, e)


def _times(matrix: np.ndarray, vector: Bounds) -> Bounds:
    """Enclosure of ``matrix v`` for ``v`` in ``vector``."""
    return dot(Bounds.point(matrix), Bounds(vector.lo[None, :], vector.hi[None, :]))


@dataclass
class _Rows:
    """Two-sided rows ``lower <= a z <= upper`` collected block by block over a growing
    set of variables (a private builder of :func:`relaxation`)."""

    width: int
    blocks: list[tuple[dict[int, np.ndarray], np.ndarray, np.ndarray]]

    def add(self, columns: dict[int, np.ndarray], lower: np.ndarray, upper: np.ndarray) -> None:
        """Rows whose coefficients ``columns[start]`` occupy variables ``start, ...``."""
        self.blocks.append((columns, lower, upper))

    def matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """All rows as ``a z <= b``; sides with a non-finite entry dropped (fewer rows: a
        weaker, still sound relaxation)."""
        parts, lowers, uppers = [], [], []
        for columns, lower, upper in self.blocks:
            block = np.zeros((lower.shape[0], self.width))
            for start, coefficients in columns.items():
                block[:, start : start + coefficients.shape[1]] += coefficients
            parts.append(block)
            lowers.append(lower)
            uppers.append(upper)
        matrix = np.concatenate(parts)
        a = np.concatenate([matrix, -matrix])
        b = np.concatenate([np.concatenate(uppers), -np.concatenate(lowers)])
        finite = np.isfinite(b) & np.all(np.isfinite(a), axis=1)
        return a[finite], b[finite]


def relaxation(
    enclosures: Enclosures,
    box: int,
    x0: np.ndarray,
    u_hat: np.ndarray,
    delta: Bounds,
    limits: tuple[np.ndarray, np.ndarray],
    disturbance: Bounds,
    basins: Sequence[BasinRows | None] = (),
) -> Relaxation:
    """The LP of box ``box`` of ``enclosures`` (built from ``x0`` around the reference
    input ``u_hat`` (P,)): ``delta`` (P,) the (contracted) input box minus ``u_hat``,
    ``limits`` (steps, n) each its constraint boxes ``C_k``, ``disturbance`` the box D,
    ``basins[j]`` the basin ``C_j`` (``None``: not used) for the state ``N - j`` (module
    docstring). Variables ``z = (δ, x_1, ..., x_N, η_j, ...)``, ``x_k`` bounded by its
    enclosure ∩ ``C_k`` (inside the box the step's graph enclosure holds on)."""
    x_hat = enclosures.x_hat[box]
    steps, n = x_hat.shape
    width = delta.lo.shape[0]
    m = width // steps
    graphs = enclosures.steps_graph
    used = [j for j in range(min(len(basins), steps)) if basins[j] is not None]
    extra = sum(basins[j].generators.shape[1] for j in used)  # type: ignore[union-attr]
    rows = _Rows(width + steps * n + extra, [])
    state = [width + k * n for k in range(steps)]  # the first column of x_{k+1}
    reach = np.maximum(np.abs(delta.lo), np.abs(delta.hi))

    # the mean-value form: x_k - M_k δ ∈ x̂_k + [r_k] ± R_k |Δ|
    middle, radius = _linear(Bounds(enclosures.s.lo[box], enclosures.s.hi[box]))
    for k in range(steps):
        rest = Bounds(enclosures.r.lo[box, k], enclosures.r.hi[box, k])
        free = Bounds.point(x_hat[k]) + rest + _spread(radius[k], reach)
        rows.add({state[k]: np.eye(n), 0: -middle[k]}, free.lo, free.hi)

    # each step's graph: x_{k+1} - M_x x_k - M_u δ_k ∈ [f(c)] - M_x c_x + M_u (û_k - c_u)
    #   + M_d (D - c_d) ± R |z_k - c|   (x_0 is the point: M_x (x_0 - c_x) instead)
    for k in range(steps):
        c = graphs.centre[box, k]
        c_x, c_u, c_d = c[:n], c[n : n + m], c[n + m :]
        mid, rad = _linear(Bounds(graphs.slope.lo[box, k], graphs.slope.hi[box, k]))
        u_shift = Bounds.point(u_hat[k * m : (k + 1) * m]) - Bounds.point(c_u)
        if k == 0:
            x_part = Bounds.point(x0) - Bounds.point(c_x)
            x_reach = np.maximum(np.abs(x_part.lo), np.abs(x_part.hi))
        else:
            x_part = Bounds.point(-c_x)
            domain = Bounds(graphs.domain.lo[box, k], graphs.domain.hi[box, k])
            x_reach = _reach(domain, c_x)
        u_reach = up(reach[k * m : (k + 1) * m] + _reach(u_shift, np.zeros(m)))
        w = np.concatenate([x_reach, u_reach, _reach(disturbance, c_d)])
        value = Bounds(graphs.value.lo[box, k], graphs.value.hi[box, k])
        rhs = value + _times(mid[:, :n], x_part) + _times(mid[:, n : n + m], u_shift)
        rhs = rhs + _times(mid[:, n + m :], disturbance - Bounds.point(c_d)) + _spread(rad, w)
        columns = {state[k]: np.eye(n), k * m: -mid[:, n : n + m]}
        if k > 0:
            columns[state[k - 1]] = -mid[:, :n]
        rows.add(columns, rhs.lo, rhs.hi)

    # meet in the middle with the sets: x_k = c_j + G_j η_j, A_j η_j = b_j (j = N - k)
    column = width + steps * n
    for j in used:
        basin = basins[j]
        assert basin is not None
        g = basin.generators.shape[1]
        rows.add(
            {state[steps - 1 - j]: np.eye(n), column: -basin.generators}, basin.center, basin.center
        )
        if basin.a.shape[0]:
            rows.add({column: basin.a}, basin.b, basin.b)
        column += g
    a, b = rows.matrix()
    x_lo = np.maximum(enclosures.boxes.lo[box], limits[0]).ravel()
    x_hi = np.minimum(enclosures.boxes.hi[box], limits[1]).ravel()
    lower = np.concatenate([delta.lo, x_lo, -np.ones(extra)])
    upper = np.concatenate([delta.hi, x_hi, np.ones(extra)])
    return Relaxation(a, b, lower, upper, width)


def farkas_bound(relax: Relaxation, y: np.ndarray) -> float:
    """A guaranteed lower bound of ``min_{lower <= z <= upper} y'(a z - b)`` for ``y >= 0``
    (outward-rounded dot products): positive proves the rows infeasible on the bounds."""
    q = dot(Bounds.point(relax.a.T), Bounds.point(y))  # a'y, enclosed
    least = dot(q, Bounds(relax.lower, relax.upper)).lo
    offered = dot(Bounds.point(relax.b), Bounds.point(y)).hi
    return float(np.nextafter(least - offered, -np.inf))


def prune(relax: Relaxation) -> Pruning:
    """Solve the minimax LP of ``relax`` and re-check its Farkas certificate (module
    docstring); any failure of the solver is "not infeasible" (the box is kept)."""
    if relax.a.shape[0] == 0:
        return Pruning(False)
    scales = equilibrate_rows(relax.a)
    a = relax.a * scales[:, None]
    rows, count = a.shape
    cost = np.zeros(count + 1)
    cost[-1] = 1.0
    bounds = [*zip(relax.lower, relax.upper, strict=True), (None, None)]
    result = solve_lp(
        cost,
        A_ub=np.hstack([a, -np.ones((rows, 1))]),
        b_ub=relax.b * scales,
        bounds=bounds,
        options=HIGHS_OPTIONS,
    )
    marginals = getattr(getattr(result, "ineqlin", None), "marginals", None)
    if marginals is not None and result.x is not None and result.x[-1] > 0:
        y = np.maximum(-np.asarray(marginals, dtype=np.float64), 0.0) * scales
        if np.all(np.isfinite(y)) and farkas_bound(relax, y) > 0:
            return Pruning(True)
    if result.x is not None and result.x[-1] <= 0:
        return Pruning(False, np.asarray(result.x[: relax.inputs], dtype=np.float64))
    return Pruning(False)
