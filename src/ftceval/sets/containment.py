"""Exact set tests by linear programming (scipy's HiGHS), each answer with its evidence.

Every test returns *proven* answers only: a "yes" carries a primal certificate and a "no" a
dual one, both re-checked here in plain numpy, independently of the solver's status. An LP
status alone is never believed (see design §3: HiGHS was seen to report *infeasible* for a
point that is inside). When neither certificate checks out, the answer is ``unknown``.

Tolerances (module constants, recorded in the results):

- ``NORM_TOL`` — ``x`` counts as inside when a verified factor vector has
  ``||xi||_inf <= 1 + NORM_TOL``, and as outside when a dual direction proves the zonotope
  norm ``||x - c||_Z >= 1 + NORM_TOL``.
- ``RESIDUAL_TOL`` — equality residuals ``||G xi - (x - c)||_inf`` up to
  ``RESIDUAL_TOL * scale`` are accepted, ``scale = 1 + ||x - c||_inf + max|G|``. An accepted
  "inside" therefore means "inside ``Z`` bloated by that residual"; callers that need a
  strict inside (witness checks) shrink their sets by a margin first.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Generic, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import csr_matrix, hstack, identity, kron, vstack

from ._arrays import FloatArray, StatusFlag, as_vector
from .lp import LP_TIME_LIMIT, solve_lp
from .zonotope import Zonotope

NORM_TOL = 1e-9
RESIDUAL_TOL = 1e-9
VERTEX_LIMIT = 8  # inner sets with at most this many generators are also checked vertex-wise
N_RANDOM_DIRECTIONS = 32
# tight HiGHS tolerances: the default 1e-7 feasibility slack is larger than NORM_TOL, so a
# point on the boundary could get neither certificate
HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
SOLVER = (
    "HiGHS through scipy's bindings (as scipy.optimize.linprog(method='highs')), "
    f"feasibility tolerances 1e-10, time limit {LP_TIME_LIMIT:g} s"
)

Status = Literal["inside", "outside", "unknown"]


class InconclusiveTestError(RuntimeError):
    """Neither a primal nor a dual certificate could be verified for an exact test."""


@dataclass(frozen=True)
class PointMembership:
    """Result of :func:`point_membership`.

    ``norm_upper`` is the zonotope norm ``||x - c||_Z`` implied by the verified factors
    (``inf`` if none), ``norm_lower`` the bound proven by the dual ``direction``
    (``w'(x - c) / ||G'w||_1``). ``inside`` needs ``norm_upper <= 1 + NORM_TOL``, ``outside``
    needs ``norm_lower > 1 + NORM_TOL``.
    """

    status: Status
    norm_upper: float
    norm_lower: float
    factors: FloatArray | None = field(default=None, repr=False)
    direction: FloatArray | None = field(default=None, repr=False)

    inside = StatusFlag("inside")
    outside = StatusFlag("outside")

    def decided(self) -> bool:
        """Whether the point is inside, for a certified answer.

        Raises:
            InconclusiveTestError: when neither answer could be certified (a point within
                about ``NORM_TOL`` of the boundary, or a solver failure).
        """
        if self.status == "unknown":
            raise InconclusiveTestError(
                f"membership undecided: norm in [{self.norm_lower}, {self.norm_upper}]"
            )
        return self.inside


def _scale(offset: FloatArray, generators: FloatArray) -> float:
    return (
        1.0
        + float(np.max(np.abs(offset), initial=0.0))
        + float(np.max(np.abs(generators), initial=0.0))
    )


def _dual_bound(generators: FloatArray, offset: FloatArray, w: FloatArray) -> float:
    """Lower bound ``w'r / ||G'w||_1`` on ``||r||_Z`` (Eq. (28)); ``inf`` for a direction that
    separates ``r`` from the range of ``G``; 0 when ``w`` proves nothing."""
    numerator = abs(float(w @ offset))
    denominator = float(np.sum(np.abs(generators.T @ w)))
    if numerator <= 0.0:
        return 0.0
    if denominator <= numerator * 1e-14:
        return float("inf")
    return numerator / denominator


def _range_residual_direction(generators: FloatArray, offset: FloatArray) -> FloatArray:
    """The component of ``r`` orthogonal to the range of ``G``: a separating direction
    when ``r`` is not in that range."""
    if generators.shape[1] == 0:
        return offset.copy()
    solution, *_ = np.linalg.lstsq(generators, offset, rcond=None)
    return np.asarray(offset - generators @ solution, dtype=np.float64)


def zonotope_norm_membership(generators: FloatArray, offset: FloatArray) -> PointMembership:
    """Certified membership of ``r = x - c`` in ``<0, G>``.

    Algorithm: first the interval hull (an axis ``e_i`` with ``|r_i| > ||G_i||_1`` proves
    *outside* without an LP), then the zonotope-norm LP
    ``min t s.t. G xi = r, -t <= xi <= t`` (feasible whenever ``r`` is in the range of
    ``G``); the primal ``xi`` is checked for residual and bound, the equality marginals
    give a dual direction ``w`` whose bound is recomputed by :func:`_dual_bound`. Exact up
    to the module tolerances. Cost: one LP with ``g + 1`` variables and ``n`` equality rows.
    """
    n, g = generators.shape
    scale = _scale(offset, generators)
    if g == 0:
        gap = float(np.max(np.abs(offset), initial=0.0))
        if gap <= RESIDUAL_TOL * scale:
            return PointMembership("inside", 0.0, 0.0, np.zeros(0), None)
        unit = offset / float(np.linalg.norm(offset))
        return PointMembership("outside", float("inf"), float("inf"), None, unit)
    # cheap certificate first: a coordinate axis outside the interval hull (w = ±e_i)
    row_sums = np.sum(np.abs(generators), axis=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        axis_bounds = np.where(row_sums > 0, np.abs(offset) / row_sums, np.inf)
    axis_bounds[np.abs(offset) <= RESIDUAL_TOL * scale] = 0.0
    best_axis = int(np.argmax(axis_bounds))
    if axis_bounds[best_axis] > 1.0 + NORM_TOL:
        w = np.zeros(n)
        w[best_axis] = np.sign(offset[best_axis])
        return PointMembership("outside", float("inf"), float(axis_bounds[best_axis]), None, w)
    cost = np.zeros(g + 1)
    cost[-1] = 1.0
    eye = identity(g, format="csr")
    t_column = csr_matrix(-np.ones((g, 1)))
    a_ub = vstack([hstack([eye, t_column]), hstack([-eye, t_column])], format="csr")
    a_eq = np.hstack([generators, np.zeros((n, 1))])
    bounds = [(None, None)] * g + [(0.0, None)]
    result = solve_lp(
        cost,
        A_ub=a_ub,
        b_ub=np.zeros(2 * g),
        A_eq=a_eq,
        b_eq=offset,
        bounds=bounds,
        options=HIGHS_OPTIONS,
    )
    norm_upper, norm_lower = float("inf"), 0.0
    factors: FloatArray | None = None
    direction: FloatArray | None = None
    if result.x is not None:
        xi = np.asarray(result.x[:g], dtype=np.float64)
        residual = float(np.max(np.abs(generators @ xi - offset), initial=0.0))
        if residual <= RESIDUAL_TOL * scale:
            factors, norm_upper = xi, float(np.max(np.abs(xi), initial=0.0))
    marginals = getattr(getattr(result, "eqlin", None), "marginals", None)
    candidates = [] if marginals is None else [np.asarray(marginals, dtype=np.float64)]
    if result.x is None or norm_upper > 1.0 + NORM_TOL:
        candidates.append(_range_residual_direction(generators, offset))
    for w in candidates:
        bound = _dual_bound(generators, offset, w)
        if bound > norm_lower:
            # oriented towards the point and normalised: w'x > h_Z(w) when outside
            norm_lower = bound
            direction = np.sign(float(w @ offset)) * w / float(np.linalg.norm(w))
    if norm_upper <= 1.0 + NORM_TOL:
        return PointMembership("inside", norm_upper, norm_lower, factors, direction)
    if norm_lower > 1.0 + NORM_TOL:
        return PointMembership("outside", norm_upper, norm_lower, factors, direction)
    return PointMembership("unknown", norm_upper, norm_lower, factors, direction)


def point_membership(zonotope: Zonotope, x: ArrayLike) -> PointMembership:
    """Certified three-valued membership of the point ``x`` in ``zonotope`` (exact).

    Raises:
        TypeError: if ``zonotope`` is not a :class:`Zonotope` (a constrained zonotope's
            equality rows would be ignored: use its own ``membership``).
    """
    if not isinstance(zonotope, Zonotope):
        raise TypeError(
            f"point_membership needs a Zonotope, not {type(zonotope).__name__} "
            "(a ConstrainedZonotope answers by its own .membership)"
        )
    point = as_vector(x, "point", zonotope.dim)
    return zonotope_norm_membership(zonotope.generators, point - zonotope.center)


def contains_point(zonotope: Zonotope, x: ArrayLike) -> bool:
    """Whether ``x`` lies in ``zonotope`` (exact, up to the module tolerances).

    Raises:
        InconclusiveTestError: when neither answer could be certified (a point within about
            ``NORM_TOL`` of the boundary, or a solver failure).
    """
    return point_membership(zonotope, x).decided()


def intersection_membership(first: Zonotope, second: Zonotope) -> PointMembership:
    """``Z1 ∩ Z2 ≠ ∅`` iff ``c2 - c1 ∈ <0, [G1 G2]>``: its certified membership answer
    (``inside`` = they intersect; ``outside`` = disjoint, ``direction`` separates them)."""
    if first.dim != second.dim:
        raise ValueError(f"intersection test of dims {first.dim} and {second.dim}")
    generators = np.hstack([first.generators, second.generators])
    return zonotope_norm_membership(generators, second.center - first.center)


def is_disjoint(first: Zonotope, second: Zonotope) -> bool:
    """Exact emptiness test of ``Z1 ∩ Z2`` (up to the module tolerances).

    Raises:
        InconclusiveTestError: when neither answer could be certified.
    """
    answer = intersection_membership(first, second)
    if answer.status == "unknown":
        raise InconclusiveTestError("disjointness undecided (sets touch within tolerance)")
    return answer.outside


# --------------------------------------------------------------------------- containment
ContainmentStatus = Literal["contained", "not_contained", "unknown"]


Certificate = TypeVar("Certificate")


@dataclass(frozen=True)
class ContainmentResult(Generic[Certificate]):
    """Three-valued answer to ``inner ⊆ outer`` with its evidence.

    - ``contained`` with the ``certificate`` of its ``method`` (zonotopes:
      ``"sadraddini-tedrake"``, ``(Gamma, beta)`` with ``G_in = G_out Gamma``,
      ``c_in - c_out = G_out beta``, ``||[Gamma, beta]||_inf <= 1``; constrained zonotopes:
      an :class:`~ftceval.sets.constrained_containment.AffineCertificate`), or without one
      by ``method="vertices"`` (every vertex of ``inner`` certified inside) or
      ``"polygon"``.
    - ``not_contained`` with ``witness_point`` (a point of ``inner`` certified outside) and,
      when found, ``witness_direction`` ``d`` with ``h_inner(d) > h_outer(d)``.
    - ``unknown``: neither could be certified.
    """

    status: ContainmentStatus
    method: str
    certificate: Certificate | None = field(default=None, repr=False)
    witness_point: FloatArray | None = field(default=None, repr=False)
    witness_direction: FloatArray | None = field(default=None, repr=False)

    contained = StatusFlag("contained")
    not_contained = StatusFlag("not_contained")


@dataclass(frozen=True)
class ZonotopeContainment(ContainmentResult[tuple[FloatArray, FloatArray]]):
    """The zonotope test's answer: its certificate is Sadraddini-Tedrake's
    ``(Gamma, beta)``. A class, not a subscripted alias, so that ``isinstance`` works."""


def _support_gap(outer: Zonotope, inner: Zonotope, d: FloatArray) -> float:
    """``h_inner(d) - h_outer(d)`` relative to the sets' scale; > tolerance proves
    non-containment."""
    scale = float(np.linalg.norm(d)) * (
        1.0 + float(np.max(np.abs(outer.center), initial=0.0)) + float(np.max(outer.radius()))
    )
    return (inner.support(d) - outer.support(d)) / scale


def _maximiser(inner: Zonotope, d: FloatArray) -> FloatArray:
    return np.asarray(
        inner.center + inner.generators @ np.sign(inner.generators.T @ d), dtype=np.float64
    )


def min_row_norm(
    lifted: FloatArray, free: csr_matrix, rhs: FloatArray
) -> tuple[FloatArray, FloatArray] | None:
    """The LP of Sadraddini & Tedrake (2019, Thms. 1 and 3): ``min s`` over ``P`` (``g x k``,
    ``g`` the columns of ``lifted``, ``k`` those of ``rhs``), free variables ``F`` and
    ``s``, such that ``lifted P + free vec(F) = rhs`` (``free`` acts on the row-major
    ``vec``), with ``s`` the largest row 1-norm of ``P`` (``-T <= P <= T``,
    ``Σ_j T_ij <= s``).

    Returns ``(P, F)`` when the solver gives a point whose rows of ``P`` have 1-norm
    ``<= 1 + NORM_TOL``, else ``None``; the caller re-checks the equality residual (at its
    own scale) before it believes the certificate. Cost: one sparse LP with ``2 g k +
    |F| + 1`` variables and ``rows(rhs) k`` equality rows.
    """
    g, k = lifted.shape[1], rhs.shape[1]
    n_p, n_f = g * k, free.shape[1]
    # row-major vec: vec(L P) = kron(L, I_k) vec(P)
    a_eq = hstack(
        [
            kron(csr_matrix(lifted), identity(k), format="csr"),
            csr_matrix((rhs.size, n_p)),
            free,
            csr_matrix((rhs.size, 1)),
        ],
        format="csr",
    )
    eye = identity(n_p, format="csr")
    row_sum = kron(identity(g), csr_matrix(np.ones((1, k))), format="csr")
    no_f, no_s = csr_matrix((n_p, n_f)), csr_matrix((n_p, 1))
    a_ub = vstack(
        [
            hstack([eye, -eye, no_f, no_s]),
            hstack([-eye, -eye, no_f, no_s]),
            hstack(
                [
                    csr_matrix((g, n_p)),
                    row_sum,
                    csr_matrix((g, n_f)),
                    csr_matrix(-np.ones((g, 1))),
                ]
            ),
        ],
        format="csr",
    )
    cost = np.zeros(2 * n_p + n_f + 1)
    cost[-1] = 1.0
    bounds = [(None, None)] * n_p + [(0.0, None)] * n_p + [(None, None)] * n_f + [(0.0, None)]
    result = solve_lp(
        cost,
        A_ub=a_ub,
        b_ub=np.zeros(2 * n_p + g),
        A_eq=a_eq,
        b_eq=rhs.reshape(-1),
        bounds=bounds,
        options=HIGHS_OPTIONS,
    )
    if result.x is None:
        return None
    p = np.asarray(result.x[:n_p], dtype=np.float64).reshape(g, k)
    if float(np.max(np.sum(np.abs(p), axis=1))) > 1.0 + NORM_TOL:
        return None
    return p, np.asarray(result.x[2 * n_p : 2 * n_p + n_f], dtype=np.float64)


def sadraddini_tedrake(outer: Zonotope, inner: Zonotope) -> tuple[FloatArray, FloatArray] | None:
    """Sufficient LP for ``inner ⊆ outer`` (Sadraddini & Tedrake 2019, Thm. 3).

    Finds ``Gamma, beta`` with ``G_in = G_out Gamma``, ``c_in - c_out = G_out beta`` minimising
    ``s = max_i sum_j |[Gamma, beta]_ij|`` (:func:`min_row_norm`). Returns the certificate
    when it re-checks (``s <= 1 + NORM_TOL``, residuals within ``RESIDUAL_TOL``), else
    ``None``. Sound (a returned certificate proves containment), not complete. Cost: one LP
    with ``2 g_out (g_in + 1) + 1`` variables.
    """
    g_out, g_in, n = outer.n_generators, inner.n_generators, outer.dim
    if g_out == 0:
        return None
    rhs = np.hstack([inner.generators, (inner.center - outer.center).reshape(-1, 1)])
    solved = min_row_norm(outer.generators, csr_matrix((n * (g_in + 1), 0)), rhs)
    if solved is None:
        return None
    m = solved[0]
    residual = float(np.max(np.abs(outer.generators @ m - rhs), initial=0.0))
    if residual > RESIDUAL_TOL * _scale(rhs[:, -1], rhs):
        return None
    return m[:, :g_in], m[:, g_in]


def _candidate_directions(dim: int) -> FloatArray:
    rng = np.random.default_rng(20260101)
    axes = np.vstack([np.eye(dim), -np.eye(dim)])
    random = rng.standard_normal((N_RANDOM_DIRECTIONS, dim))
    return np.vstack([axes, random])


def contains(outer: Zonotope, inner: Zonotope) -> ZonotopeContainment:
    """Three-valued test of ``inner ⊆ outer`` for zonotopes (LazySets' ``issubset`` style).

    Algorithm, cheapest proof first:
    1. a point ``inner``: certified membership (exact);
    2. support functions on the axes and seeded random directions: a direction with
       ``h_inner(d) > h_outer(d)`` proves *not contained*;
    3. the Sadraddini–Tedrake LP: a certificate proves *contained*;
    4. when ``inner`` has at most ``VERTEX_LIMIT`` generators, every vertex by certified
       membership: exact both ways (``outer`` is convex);
    5. otherwise the maximisers of ``inner`` along the candidate directions, by membership:
       one certified outside proves *not contained*;
    6. else ``unknown``.
    """
    if outer.dim != inner.dim:
        raise ValueError(f"containment of dim {inner.dim} in dim {outer.dim}")
    outer, inner = outer.remove_zero_generators(), inner.remove_zero_generators()
    if inner.n_generators == 0:
        answer = point_membership(outer, inner.center)
        status: ContainmentStatus = {
            "inside": "contained",
            "outside": "not_contained",
            "unknown": "unknown",
        }[answer.status]  # type: ignore[assignment]
        witness = inner.center.copy() if answer.outside else None
        return ZonotopeContainment(status, "point", None, witness, answer.direction)
    directions = _candidate_directions(outer.dim)
    for d in directions:
        if _support_gap(outer, inner, d) > NORM_TOL:
            return ZonotopeContainment(
                "not_contained", "support", None, _maximiser(inner, d), d.copy()
            )
    certificate = sadraddini_tedrake(outer, inner)
    if certificate is not None:
        return ZonotopeContainment("contained", "sadraddini-tedrake", certificate)
    if inner.n_generators <= VERTEX_LIMIT:
        undecided = False
        for signs in itertools.product((-1.0, 1.0), repeat=inner.n_generators):
            vertex = inner.center + inner.generators @ np.array(signs)
            answer = point_membership(outer, vertex)
            if answer.outside:
                return ZonotopeContainment(
                    "not_contained", "vertices", None, vertex, answer.direction
                )
            undecided = undecided or not answer.inside
        if not undecided:
            return ZonotopeContainment("contained", "vertices")
    for d in directions:
        vertex = _maximiser(inner, d)
        answer = point_membership(outer, vertex)
        if answer.outside:
            return ZonotopeContainment("not_contained", "maximiser", None, vertex, answer.direction)
    return ZonotopeContainment("unknown", "exhausted")
