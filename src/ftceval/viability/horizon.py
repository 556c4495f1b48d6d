"""The horizon problem of an LTI capture step from a point, with certificates re-checked in
outward-rounded arithmetic on the original data (design §1, §3, §4; Definition 2.2).

Is there a trajectory ``x_j = A x_(j-1) + B u_(j-1) + Bd d_(j-1)`` from ``x_0 = x0`` with
``u_j`` in U, ``d_j`` in D (*exists d*, design §1), ``x_j`` in X for ``0 < j < k`` and
``x_k`` in T? For exact basins viable in X itself and a target inside X this is the
membership of ``x0`` in the ``k``-step capture basin ``C_k``, asked without building
``C_k``.

**No** (:func:`infeasible`): multipliers ``lambda_1..lambda_k`` (one per dynamics row
block) give, for every trajectory, the identity

``lambda_k'x_k + sum_(0<j<k) (lambda_j - A'lambda_(j+1))'x_j - sum_j (B'lambda_j)'u_(j-1)
- sum_j (Bd'lambda_j)'d_(j-1) - (A'lambda_1)'x0 = 0``

(the Farkas certificate of the sparse horizon LP), so a positive lower bound of its left
side over T, X, U, D (or a negative upper bound) proves that no trajectory exists. The
coefficients are recomputed here from ``A, B, Bd`` and the sets as given, each product with
its a-posteriori bound ``|fl(M v) - M v| <= gamma |M| |v|``, and the bound over each set
is rounded outward: nothing is believed from the solver, and no error is carried through
powers of ``|A|`` (what limits the a-priori bounds of :mod:`.reach` to moderate ``k``).

The float ``A, B, Bd`` need not be the exact discrete matrices (Euler's ``I + T A``, entry
expressions and ``expm`` round; design §2). :class:`ForwardMatrices` carries bounds ``R`` of
that distance, and the exact step is the float one plus a free disturbance ``e_j`` with
``|e_j| <= E = R_A |x| + R_B |u| + R_Bd |d|`` (:func:`step_error`, ``|x|`` over X and
``x0``): the identity gains ``-sum_j lambda_j'e_j``, so its lower bound loses
``sum_j |lambda_j|'E`` (design §3, §4).
:func:`backward_multipliers` makes the multipliers of a separating direction ``w`` of the
forward reachable set (``lambda_j = A'lambda_(j+1)`` in floating point: the residuals on
the ``x_j`` are rounding errors, bounded with X).

**Yes** (:func:`horizon_membership`): a primal point of the sparse LP whose equality
residual is within :data:`~ftceval.sets.RESIDUAL_TOL` (relative), with the same meaning as
the constrained-zonotope membership's ``inside`` (the basin bloated by that residual).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import OptimizeResult
from scipy.sparse import csc_array, eye_array, hstack, kron

from ..boxes import Box
from ..rounding import UNDERFLOW, UNIT_ROUNDOFF, gamma
from ..sets import RESIDUAL_TOL, Zonotope
from ..sets.constrained_lp import IPM_ENTRIES
from ..sets.containment import HIGHS_OPTIONS, Status
from ..sets.lp import solve_lp

Matrices = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True, eq=False)
class ForwardMatrices:
    """The float forward matrices ``A, B, Bd`` of an LTI step and ``radii``: componentwise
    bounds of their distance from the exact discrete matrices (``|A_exact - A| <= R_A``,
    design §2); ``None`` when the floats are the data. Unpacks as ``a, b, bd`` and indexes
    as that triple."""

    a: np.ndarray
    b: np.ndarray
    bd: np.ndarray
    radii: Matrices | None = None

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.a, self.b, self.bd))

    def __getitem__(self, index: int) -> np.ndarray:
        return (self.a, self.b, self.bd)[index]


def magnitude(zonotope: Zonotope) -> np.ndarray:
    """``|c| + |G| 1`` rounded up: a bound of ``|z|`` over the zonotope (no zero generator
    is rounded: ``(1 + gamma)`` covers the sum's rounding)."""
    total = np.abs(zonotope.center) + np.sum(np.abs(zonotope.generators), axis=1)
    count = zonotope.n_generators + 1
    return np.asarray(np.nextafter(total * (1.0 + gamma(count)), np.inf), dtype=np.float64)


def step_error(
    forward: ForwardMatrices | Matrices,
    states: np.ndarray,
    inputs: np.ndarray,
    disturbances: np.ndarray | None,
) -> np.ndarray:
    """``E = R_A |x| + R_B |u| + R_Bd |d|`` rounded up (``states``, ``inputs``,
    ``disturbances``: bounds of ``|x|``, ``|u|``, ``|d|``): the distance of the exact step
    from the float one, per row (module docstring). Zero for exact data; a zero radius
    times an infinite magnitude counts 0 (that entry has no error).

    >>> exact = ForwardMatrices(np.eye(1), np.eye(1), np.zeros((1, 0)))
    >>> float(step_error(exact, np.array([1e300]), np.ones(1), None)[0])
    0.0
    """
    radii = forward.radii if isinstance(forward, ForwardMatrices) else None
    if radii is None:
        return np.zeros(forward[0].shape[0])
    parts = [(radii[0], states), (radii[1], inputs)]
    if disturbances is not None:
        parts.append((radii[2], disturbances))
    radius = np.hstack([r for r, _ in parts])
    size = np.concatenate([np.asarray(v, dtype=np.float64) for _, v in parts])
    with np.errstate(invalid="ignore"):
        products = np.where(radius > 0, radius * size[None, :], 0.0)
    total = np.sum(products, axis=1) * (1.0 + gamma(2 * size.size + 2)) + size.size * UNDERFLOW
    return np.asarray(np.nextafter(total, np.inf), dtype=np.float64)


@dataclass(frozen=True)
class Horizon:
    """The data of the capture problem: the forward matrices ``(A, B, Bd)`` (with their
    distance from the exact ones, :class:`ForwardMatrices`; a plain triple is exact data),
    U, D (``None``: no disturbance), X (a box) and T (``None``: the viability problem,
    ``x_k`` in X: if it is infeasible at ``k``, so is every capture problem from ``k`` on,
    Definition 2.2)."""

    forward: ForwardMatrices | Matrices
    inputs: Zonotope
    disturbances: Zonotope | None
    states: Box
    target: Zonotope | None


@dataclass(frozen=True)
class HorizonAnswer:
    """The certified answer of :func:`horizon_membership`: ``status``, and for ``outside``
    the ``multipliers`` (k, n) that :func:`infeasible` accepted (they may prove more, e.g.
    the viability problem without the target)."""

    status: Status
    multipliers: np.ndarray | None = field(default=None, repr=False)


def _products(lam: np.ndarray, matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``lam @ matrix`` (row ``j``: ``(M'lambda_j)'``) and a componentwise bound of its
    rounding error: ``gamma |lam| |M|`` with ``gamma`` covering the rounding of the bound
    itself (Higham 2002, Eq. (3.5)), plus an underflow term per product."""
    inner = matrix.shape[0]
    error = gamma(2 * inner + 4) * (np.abs(lam) @ np.abs(matrix)) + inner * UNDERFLOW
    return lam @ matrix, error


def _over_zonotope(
    coefficients: np.ndarray, error: np.ndarray, zonotope: Zonotope
) -> tuple[np.ndarray, np.ndarray]:
    """Per row ``c`` of ``coefficients``: ``min_{z in Z} c'z`` in floating point, and a bound
    of how far the true minimum of every ``c~`` with ``|c~ - c| <= error`` lies below it
    (the error times ``max |z|``, plus the rounding of the value: ``gamma |c|'max |z|``, and
    an absolute underflow bound per product of the value, which the relative terms miss
    where ``|c| |z|`` is subnormal)."""
    magnitude = np.abs(zonotope.center) + np.sum(np.abs(zonotope.generators), axis=1)
    value = coefficients @ zonotope.center - np.sum(
        np.abs(coefficients @ zonotope.generators), axis=1
    )
    length = zonotope.dim + zonotope.n_generators + 2
    products = zonotope.dim * (zonotope.n_generators + 1)
    slack = (error + gamma(2 * length) * np.abs(coefficients)) @ magnitude + products * UNDERFLOW
    return value, slack


def _over_box(
    coefficients: np.ndarray, error: np.ndarray, box: Box
) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`_over_zonotope` for the box ``[lo, hi]``: ``sum_i min(c_i lo_i, c_i hi_i)``
    (an infinite bound gives a non-finite value: then nothing is certified)."""
    lo, hi = box
    magnitude = np.maximum(np.abs(lo), np.abs(hi))
    value = np.sum(np.minimum(coefficients * lo, coefficients * hi), axis=1)
    slack = (error + gamma(2 * lo.size + 4) * np.abs(coefficients)) @ magnitude
    return value, slack + 2 * lo.size * UNDERFLOW  # the products' underflow, as above


def _positive(problem: Horizon, x0: np.ndarray, lam: np.ndarray) -> bool:
    """Whether the left side of the identity (module docstring) is proven positive for every
    trajectory: the sum of its lower bounds over the sets, minus their slacks (with the
    data error ``|lambda_j|'E`` of every step) and the rounding of the sum, all rounded
    down."""
    a, b, bd = problem.forward
    through_a, a_error = _products(lam, a)
    through_b, b_error = _products(lam, b)
    states = problem.states
    steps = lam.shape[0]
    ends = steps if problem.target is None else steps - 1
    after = np.vstack([through_a[1:], np.zeros((1, lam.shape[1]))])[:ends]
    after_error = np.vstack([a_error[1:], np.zeros((1, lam.shape[1]))])[:ends]
    residual = lam[:ends] - after
    parts = [
        _over_box(
            residual,
            after_error + 2.0 * UNIT_ROUNDOFF * np.abs(residual),
            Box(np.asarray(states[0], dtype=np.float64), np.asarray(states[1], dtype=np.float64)),
        ),
        _over_box(-through_a[:1], a_error[:1], Box(x0, x0)),
        _over_zonotope(-through_b, b_error, problem.inputs),
    ]
    if problem.target is not None:
        parts.append(_over_zonotope(lam[-1:], np.zeros((1, lam.shape[1])), problem.target))
    if problem.disturbances is not None and problem.disturbances.dim:
        through_d, d_error = _products(lam, bd)
        parts.append(_over_zonotope(-through_d, d_error, problem.disturbances))
    values = np.concatenate([value for value, _ in parts])
    slacks = np.concatenate([slack for _, slack in parts] + [_data_slack(problem, x0, lam)])
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(slacks))):
        return False
    count = values.size + steps + 2
    rounding = gamma(2 * count) * (float(np.sum(np.abs(values))) + float(np.sum(slacks)))
    bound = float(np.sum(values)) - float(np.sum(slacks)) * (1.0 + gamma(2 * count)) - rounding
    return bool(np.nextafter(bound, -np.inf) > 0.0)


def _data_slack(problem: Horizon, x0: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """``sum_j |lambda_j|'E`` rounded up (:func:`step_error` with ``|x|`` over X and
    ``x0``): what the data error of the matrices can move the identity; one entry."""
    lo, hi = (np.asarray(v, dtype=np.float64) for v in problem.states)
    states = np.maximum(np.maximum(np.abs(lo), np.abs(hi)), np.abs(x0))
    d = problem.disturbances
    error = step_error(
        problem.forward,
        states,
        magnitude(problem.inputs),
        magnitude(d) if d is not None and d.dim else None,
    )
    if not np.any(error):
        return np.zeros(1)
    with np.errstate(invalid="ignore"):
        total = float(np.sum(np.abs(lam) @ error)) * (1.0 + gamma(lam.size + 2))
    return np.array([np.nextafter(total, np.inf)])


def infeasible(problem: Horizon, x0: np.ndarray, multipliers: np.ndarray) -> bool:
    """Certified: no trajectory of ``k = len(multipliers)`` steps from ``x0`` through X ends
    in T (module docstring), by the multipliers or their negatives. ``False`` means "not
    proven". Cost: ``O(k n (n + m + q + g))``."""
    lam = np.asarray(multipliers, dtype=np.float64)
    if lam.ndim != 2 or lam.shape[0] == 0 or not np.all(np.isfinite(lam)):
        return False
    point = np.asarray(x0, dtype=np.float64)
    return _positive(problem, point, lam) or _positive(problem, point, -lam)


def backward_multipliers(a: np.ndarray, direction: np.ndarray, steps: int) -> np.ndarray:
    """``lambda_k = w``, ``lambda_j = fl(A'lambda_(j+1))``: the multipliers (steps, n) of a
    direction ``w`` that separates T from the forward reachable set ``Z_k`` (the identity is
    then ``w'x_k - w'(A^k x0 + ...)``, up to rounding residuals). Cost: ``steps`` products."""
    lam = np.empty((steps, a.shape[0]))
    lam[-1] = direction
    for j in range(steps - 2, -1, -1):
        lam[j] = lam[j + 1] @ a
    return lam


def _rows(problem: Horizon, steps: int) -> tuple[csc_array, int]:
    """The equality rows of the sparse horizon LP in the variables ``[x_1..x_e, xi_U
    (k blocks), xi_D (k blocks), eta_T]`` (factors of U, D, T; ``e = k - 1``, or ``k``
    without a target), one row block per step: ``x_j - A x_(j-1) - B G_U xi_(j-1) -
    Bd G_D zeta_(j-1)`` (``x_k = t + G_T eta``), and the number of state variables."""
    a, b, bd = problem.forward
    n = a.shape[0]
    ends = steps if problem.target is None else steps - 1
    shift = eye_array(steps, k=-1, format="csc")
    states = kron(eye_array(steps, ends, format="csc"), eye_array(n)) - kron(
        shift[:, :ends], csc_array(a)
    )
    blocks = [states, kron(eye_array(steps), csc_array(-(b @ problem.inputs.generators)))]
    if problem.disturbances is not None and problem.disturbances.dim:
        drive = -(bd @ problem.disturbances.generators)
        blocks.append(kron(eye_array(steps), csc_array(drive)))
    if problem.target is not None:
        last = np.zeros((steps * n, problem.target.n_generators))
        last[-n:] = problem.target.generators
        blocks.append(csc_array(last))
    return csc_array(hstack(blocks, format="csc")), ends * n


def _offset(problem: Horizon, x0: np.ndarray, steps: int) -> np.ndarray:
    """The right side: ``B c_U + Bd c_D`` per block, ``+ A x0`` in the first, ``- t`` in
    the last."""
    a, b, bd = problem.forward
    shift = b @ problem.inputs.center
    if problem.disturbances is not None and problem.disturbances.dim:
        shift = shift + bd @ problem.disturbances.center
    offset = np.tile(shift, steps)
    offset[: a.shape[0]] += a @ x0
    if problem.target is not None:
        offset[-a.shape[0] :] -= problem.target.center
    return offset


def _elastic(
    matrix: csc_array, offset: np.ndarray, bounds: list[tuple[float, float]], large: bool
) -> OptimizeResult:
    """The elastic LP ``min ||s||_1`` s.t. ``M v + s = r`` within the bounds, by interior
    point (with crossover) when ``large``."""
    rows, columns = matrix.shape
    elastic = csc_array(hstack([matrix, eye_array(rows), -eye_array(rows)], format="csc"))
    cost = np.concatenate([np.zeros(columns), np.ones(2 * rows)])
    return solve_lp(
        cost,
        A_eq=elastic,
        b_eq=offset,
        bounds=bounds + [(0.0, None)] * (2 * rows),
        options={**HIGHS_OPTIONS, "solver": "ipm"} if large else HIGHS_OPTIONS,
    )


def horizon_membership(problem: Horizon, x0: np.ndarray, steps: int) -> HorizonAnswer:
    """Certified three-valued answer of the horizon problem for ``steps >= 1``: ``outside``
    by :func:`infeasible` on the LP's Farkas ray or, after an optimum of the elastic LP
    that leaves a residual, its equality marginals; ``inside`` by a primal point within the
    residual tolerance (module docstring); ``unknown`` otherwise. ``x0`` outside X is
    ``outside`` (every basin lies in X). Solved as the feasibility LP (dual simplex, no
    presolve: HiGHS then returns a Farkas ray), then if needed the elastic LP; from
    :data:`~ftceval.sets.constrained_lp.IPM_ENTRIES` matrix entries only the elastic LP, by
    interior point: at n = 32, k = 50 the feasibility LP's dual simplex took 7-40 s, the
    interior point 0.8 s. Cost: one or two sparse LPs of ``k (n + g_U + g_D) + g_T``
    variables and ``k n`` rows."""
    point = np.asarray(x0, dtype=np.float64)
    lo, hi = (np.asarray(v, dtype=np.float64) for v in problem.states)
    if np.any(point < lo) or np.any(point > hi):
        return HorizonAnswer("outside")
    matrix, n_states = _rows(problem, steps)
    offset = _offset(problem, point, steps)
    rows, columns = matrix.shape
    ends = n_states // point.size
    lower = np.concatenate([np.tile(lo, ends), -np.ones(columns - n_states)])
    upper = np.concatenate([np.tile(hi, ends), np.ones(columns - n_states)])
    bounds = list(zip(lower, upper, strict=True))
    large = rows * columns >= IPM_ENTRIES
    result = None
    if not large:
        options: dict[str, float | str] = {**HIGHS_OPTIONS, "presolve": "off"}
        result = solve_lp(
            np.zeros(columns), A_eq=matrix, b_eq=offset, bounds=bounds, options=options
        )
        ray = result.get("dual_ray")
        if ray is not None and infeasible(problem, point, np.reshape(ray, (steps, -1))):
            return HorizonAnswer("outside", np.reshape(ray, (steps, -1)))
    if result is None or result.x is None:
        result = _elastic(matrix, offset, bounds, large)
        marginals = getattr(getattr(result, "eqlin", None), "marginals", None)
        if marginals is not None and infeasible(problem, point, np.reshape(marginals, (steps, -1))):
            return HorizonAnswer("outside", np.reshape(marginals, (steps, -1)))
        if result.x is None:
            return HorizonAnswer("unknown")
    values = np.clip(np.asarray(result.x[:columns], dtype=np.float64), lower, upper)
    residual = float(np.max(np.abs(matrix @ values - offset), initial=0.0))
    scale = 1.0 + float(np.max(np.abs(offset), initial=0.0))
    scale += float(np.max(np.abs(matrix.data), initial=0.0))
    return HorizonAnswer("inside" if residual <= RESIDUAL_TOL * scale else "unknown")
