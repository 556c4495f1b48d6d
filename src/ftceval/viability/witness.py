"""Witnesses: input sequences that provably bring the initial set into the target in ``k``
steps while every state and input stays within its bounds (design §1: what proves
``tolerant``).

Search, then check. The search may use any heuristic; only the check counts:

- **LTI** (frozen grid point, no state in the matrices): one LP per ``k`` over the stacked
  predictions (HiGHS), most central final state first; for a box initial set with few
  generators, one LP per vertex (an LTI system with convex sets: the vertices' witnesses
  prove every point of the box), otherwise one sequence robust to the whole box.
- **quasi-LPV**: trajectory optimisation from the centre of the initial set with SLSQP from
  several starts (the model's own nonlinear step, so the prediction is the plant).

Check (:func:`verify`): the inputs are inside the bounds, and the forward reachable sets of
the initial set under the inputs, computed on the scenario's model — exactly for a point
with a fixed disturbance (simulation) or an LTI system (zonotopes), and otherwise with the
guaranteed mean-value enclosure of each step
(:meth:`ftceval.model.LPVModel.step_enclosure`) — stay in X and end inside the target.
A witness that fails the check is discarded.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy.optimize import minimize

from ..boxes import Box
from ..model import EnclosureError, ModelError
from ..rounding import UNDERFLOW, gamma
from ..sets import Zonotope
from ..sets.lp import solve_lp
from .backward import System, forward_matrices
from .horizon import Horizon, horizon_membership
from .prover_enclosure import Bounds, down, matvec, up


@dataclass(frozen=True)
class Witness:
    """A checked witness: ``sequences[i]`` (k, m) drives ``starts[i]`` into the target.

    ``parameters`` are the scheduling values the witness holds fixed (exogenous rho);
    ``trajectory`` is the nominal state sequence from the first start (k+1, n).
    """

    steps: int
    starts: tuple[Zonotope, ...]
    sequences: tuple[np.ndarray, ...]
    parameters: Mapping[str, float]
    trajectory: np.ndarray
    method: str
    check: str


def _shrink(box: Box, margin: float) -> Box:
    lo, hi = box
    pad = margin * (hi - lo)
    return Box(lo + pad, hi - pad)


def _inside(hull: Box, box: Box) -> bool:
    return bool(np.all(hull[0] >= box[0]) and np.all(hull[1] <= box[1]))


def simulate(system: System, x0: np.ndarray, inputs: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Nominal trajectory (k+1, n) of the model from ``x0`` under ``inputs`` (k, m)."""
    params = system.parameter_point
    states = [np.asarray(x0, dtype=np.float64)]
    for u in inputs:
        states.append(system.model.step(states[-1], u, d, params))
    return np.array(states)


# Order (generators per state) of the reachable sets a witness check propagates: any order is
# sound, since Girard's reduction encloses (design §3); a higher one accepts more witnesses of
# a set at more cost per step. Not the scenario's analysis.order, which sizes the basins.
CHECK_ORDER = 20


def verify(system: System, start: Zonotope, inputs: np.ndarray, target: Box) -> str | None:
    """Check a witness; return a sentence saying how it was checked, or ``None`` if it fails.

    Sound, also against floating-point rounding: a ``str`` result means every state reachable
    from ``start`` under ``inputs`` (for every disturbance in D) is in X at every step
    ``1 .. k`` and in the target at the end (``start ⊆ X`` is the caller's: see
    :func:`_holds`). A point under a fixed disturbance is re-simulated in
    outward-rounded interval arithmetic (one guaranteed enclosure of the step per state,
    :func:`_point_path`); the LTI sets carry a bound on their rounding (:func:`_lti_path`);
    the other sets use the guaranteed mean-value enclosure of each step.
    """
    u_lo, u_hi = system.inputs
    if np.any(inputs < u_lo) or np.any(inputs > u_hi):
        return None
    d_lo, d_hi = system.disturbances
    model = system.model
    fixed_d = bool(np.all(d_lo == d_hi))
    if not model.state_dependent:
        hulls = _lti_path(system, start, inputs)
    elif start.n_generators == 0 and fixed_d:
        # the float simulation first: it refuses most search candidates at a fraction of
        # the cost of the guaranteed one (it can only refuse, never accept)
        path = simulate(system, start.center, inputs, d_lo)
        if not (np.all(np.isfinite(path)) and _holds([Box(x, x) for x in path], system, target)):
            return None
        hulls = _point_path(system, start.center, inputs, d_lo)
    else:
        hulls = _enclosed_path(system, start, inputs)
    if hulls is None or not _holds(hulls, system, target):
        return None
    if start.n_generators == 0 and fixed_d:
        return "re-simulated on the model"
    if not model.state_dependent:
        return "reachable sets propagated exactly on the LTI model"
    return "reachable sets propagated with guaranteed mean-value enclosures of the model"


def _holds(hulls: list[Box], system: System, target: Box) -> bool:
    """The boxes of ``x_1 .. x_k`` in X and the last one (``x_0`` for ``k = 0``) in the
    target. ``x_0 ∈ X`` is the start's own property, not the inputs': the evaluation checks
    the initial box's bounds against X before any witness (a float zonotope of that box may
    stick out of it, and of X, by an ulp where its midpoint rounds). ``x_0``'s box is the
    start's hull in round-to-nearest: for the zonotope of a box (:meth:`Zonotope.from_bounds`,
    which contains the box exactly) it contains the box, rounding being monotone."""
    return all(_inside(hull, system.states) for hull in hulls[1:]) and _inside(hulls[-1], target)


def _lti_path(system: System, start: Zonotope, inputs: np.ndarray) -> list[Box] | None:
    """Guaranteed interval hulls of the reachable sets ``x_0 .. x_k`` of an LTI model
    (design §3: ``A Z + B u + Bd D`` is exact for zonotopes). The float zonotopes
    ``<c_k, G_k>`` are exact up to rounding, so a radius ``r_k`` with ``true set ⊆ <c_k,
    G_k> ⊕ [-r_k, r_k]`` is carried along: the centre's error from the outward-rounded
    product ``[A B Bd] (c, u, d_c)``, the generators' by Higham's bound ``gamma_{n+2} |A|
    |G| 1``, and ``r_{k+1} >= |A| r_k``. The float matrices are not the exact discrete ones
    (Euler's ``I + T A``, entry expressions, ``expm`` round): their distance ``R`` to the
    guaranteed enclosures of :meth:`~ftceval.model.LPVModel.matrix_intervals` adds
    ``R (|x|, |u|, |d|)`` per step, ``|x|`` bounded over the current set. ``None`` where a
    value is not finite or a matrix has no enclosure."""
    model = system.model
    a, b, bd = (m[0] for m in model.discrete_matrices(system.parameter_point))
    try:
        enclosed = model.matrix_intervals(system.parameter_point)
    except (EnclosureError, ModelError):
        return None
    lower = np.hstack([m.lo for m in enclosed])
    upper = np.hstack([m.hi for m in enclosed])
    # the float matrices, moved into the enclosure where they fall outside (scipy's expm
    # has no error bound): the propagation may use any matrices the error is measured from
    stacked = np.clip(np.hstack([a, b, bd]), lower, upper)
    n, m = model.n_states, model.n_inputs
    a, bd = stacked[:, :n], stacked[:, n + m :]
    matrix_error = np.maximum(up(upper - stacked), up(stacked - lower))
    d_lo, d_hi = system.disturbances
    d_centre = np.clip((d_lo + d_hi) / 2, d_lo, d_hi)
    d_radius = np.maximum(up(d_centre - d_lo), up(d_hi - d_centre))  # [d_c -+ r] ⊇ D
    d_extent = np.maximum(np.abs(d_lo), np.abs(d_hi))
    d_generators = bd * d_radius if model.n_disturbances else np.zeros((n, 0))
    magnitude = np.abs(a)
    centre, generators = start.center, start.generators
    radius = np.zeros(n)
    hulls = [Box(*start.interval_hull())]  # x_0: the start as given (see _holds)
    for u in inputs:
        # |x| over the current set, then the matrices' own error on (x, u, d)
        count = generators.shape[1] + 2
        magnitude_x = np.abs(centre) + np.abs(generators).sum(axis=1)
        extent = up(up(magnitude_x) * (1 + gamma(count)) + radius)
        operands = np.concatenate([extent, np.abs(u), d_extent])
        data_error = up((matrix_error @ operands) * (1 + 2 * gamma(len(operands) + 2)) + UNDERFLOW)
        product = matvec(Bounds.point(stacked), Bounds.point(np.concatenate([centre, u, d_centre])))
        centre = np.clip((product.lo + product.hi) / 2, product.lo, product.hi)
        centre_error = np.maximum(up(centre - product.lo), up(product.hi - centre))
        spread = magnitude @ np.abs(generators).sum(axis=1)
        spread = spread + np.abs(bd) @ d_radius if model.n_disturbances else spread
        generator_error = up(2 * gamma(n + 2) * spread + (n + 2) * UNDERFLOW)
        carried = up((magnitude @ radius) * (1 + 2 * gamma(n + 2)))
        radius = up(up(up(carried + centre_error) + generator_error) + data_error)
        generators = np.hstack([a @ generators, d_generators])
        hulls.append(_padded_hull(centre, generators, radius))
        if not (np.all(np.isfinite(radius)) and np.all(np.isfinite(generators))):
            return None
    return hulls


def _padded_hull(centre: np.ndarray, generators: np.ndarray, radius: np.ndarray) -> Box:
    """A box that contains ``<centre, generators> ⊕ [-radius, radius]`` (outward rounded)."""
    count = generators.shape[1] + 2
    half = up(np.abs(generators).sum(axis=1) * (1 + 2 * gamma(count)) + radius)
    return Box(down(centre - half), up(centre + half))


def _point_path(
    system: System, x0: np.ndarray, inputs: np.ndarray, d: np.ndarray
) -> list[Box] | None:
    """Guaranteed boxes of the states ``x_0 .. x_k`` from the point ``x0`` under ``inputs``
    and the fixed disturbance ``d``: each step is the outward-rounded interval evaluation of
    the step map over the last box (:meth:`ftceval.model.plant.StepMap.range_enclosure`,
    design §7). The boxes stay at the rounding level (a point has no width for a mean-value
    form to act on), so this is the simulation, with its rounding bounded, at one program
    run per step. ``None`` where a step has no finite enclosure; for zero-order hold (no
    step map) the float simulation, whose matrix exponentials are not outward rounded
    either."""
    cell = {k: (v, v) for k, v in system.parameter_point.items()}
    lo = hi = np.asarray(x0, dtype=np.float64)
    hulls = [Box(lo, hi)]
    try:
        step = system.model.step_map
        for u in inputs:
            u = np.asarray(u, dtype=np.float64)
            lower, upper = step.range_enclosure(
                np.concatenate([lo, u, d])[None], np.concatenate([hi, u, d])[None], cell
            )
            lo, hi = lower[0], upper[0]
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
                return None
            hulls.append(Box(lo, hi))
    except EnclosureError:
        return None
    except ModelError:
        path = simulate(system, x0, inputs, d)
        if not np.all(np.isfinite(path)):
            return None
        return [Box(x, x) for x in path]
    return hulls


def _enclosed_path(system: System, start: Zonotope, inputs: np.ndarray) -> list[Box] | None:
    """Interval hulls of guaranteed enclosures of the reachable sets of a state-dependent
    model (:meth:`ftceval.model.LPVModel.step_enclosure` per step, reduced to
    ``CHECK_ORDER``); ``None`` where a step has no enclosure (or for zero-order hold).

    The step's zonotope operations (shift, interval-matrix product, sums, reduction) run in
    floating point; each result is padded by a bound on their rounding
    (:func:`_rounding_pad`), so the sets contain the exact ones, not only up to ulps."""
    cell = {k: (v, v) for k, v in system.parameter_point.items()}
    d_lo, d_hi = system.disturbances
    current = start
    hulls = [Box(*current.interval_hull())]  # x_0: the start as given (see _holds)
    for u in inputs:
        lo, hi = current.interval_hull()
        try:
            step = system.model.step_enclosure(current, u, system.disturbances, cell)
            graph = system.model.graph_enclosure(
                np.concatenate([lo, u, d_lo])[None], np.concatenate([hi, u, d_hi])[None], cell
            )
        except (EnclosureError, ModelError):
            return None
        reduced = step.reduce(CHECK_ORDER)
        slope = np.maximum(np.abs(graph.jacobian_lo[0]), np.abs(graph.jacobian_hi[0]))
        operands = np.concatenate([np.abs(lo) + np.abs(hi), np.abs(u), np.abs(d_lo) + np.abs(d_hi)])
        value = np.maximum(np.abs(graph.value_lo[0]), np.abs(graph.value_hi[0]))
        magnitude = slope @ (operands + np.abs(graph.centre[0])) + value
        for zonotope in (current, step, reduced):
            magnitude = magnitude + _extent(zonotope)
        count = slope.shape[1] + step.n_generators + current.n_generators + 8
        pad = _rounding_pad(magnitude, count)
        if not np.all(np.isfinite(pad)):
            return None
        current = reduced + Zonotope(np.zeros(len(lo)), np.diag(pad))
        hulls.append(_padded_hull(current.center, current.generators, np.zeros(len(lo))))
    return hulls


def _extent(zonotope: Zonotope) -> np.ndarray:
    """``|c| + |G| 1``, the magnitude of every point of ``zonotope`` (elementwise)."""
    return np.asarray(np.abs(zonotope.center) + np.abs(zonotope.generators).sum(axis=1))


def _rounding_pad(magnitude: np.ndarray, count: int) -> np.ndarray:
    """A bound on the rounding of ``count`` chained float operations whose operands are at
    most ``magnitude`` (Higham's ``gamma_K`` with a factor 16 for the operations' number and
    for computing the bound itself), plus the underflow of as many products."""
    return up(16 * gamma(count) * magnitude + count * UNDERFLOW)


# ------------------------------------------------------------------------------ LTI search
@dataclass(frozen=True)
class _Stacked:
    """``G u <= h`` over the stacked inputs ``u`` (steps * m), within ``u_lo <= u <= u_hi``;
    ``final = (gamma_k, nominal_k)`` gives the last state as ``gamma_k u + nominal_k``."""

    g: np.ndarray
    h: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    final: tuple[np.ndarray, np.ndarray]


def _stacked(
    system: System,
    start: Zonotope,
    steps: int,
    target: Box,
    margin: float,
    free_disturbances: bool = False,
) -> _Stacked:
    """The LTI predictions ``x_j = A^j x0 + Gamma_j u + offset_j`` for every point of ``start``
    and every disturbance in D (robust half-widths ``spread_j``), as linear inequalities:
    ``x_j`` in X for ``j < k`` and in the target at ``k`` (sets shrunk by ``margin``).

    ``free_disturbances``: the disturbances become decision variables next to the inputs
    (``u`` is then ``[u_0, d_0, u_1, d_1, ...]``, ``B`` is ``[B Bd]``): feasibility means
    *some* input and disturbance sequence works, so infeasibility rules out every feedback
    policy, not only open-loop sequences."""
    model = system.model
    a, b, bd = (m[0] for m in model.discrete_matrices(system.parameter_point))
    u_lo, u_hi = _shrink(system.inputs, margin)
    d_lo, d_hi = system.disturbances
    d_c, d_r = (d_lo + d_hi) / 2, (d_hi - d_lo) / 2
    disturbed = bool(model.n_disturbances)
    if free_disturbances and disturbed:
        b = np.hstack([b, bd])
        u_lo, u_hi = np.concatenate([u_lo, d_lo]), np.concatenate([u_hi, d_hi])
        disturbed = False
    n, m = model.n_states, b.shape[1]
    x_lo, x_hi = _shrink(system.states, margin)
    t_lo, t_hi = _shrink(target, margin)
    phi, gamma = np.eye(n), np.zeros((n, steps * m))
    offset, spread_d = np.zeros(n), np.zeros(n)
    spread_gen = start.generators.copy()
    rows, rhs = [], []
    nominal = start.center
    for j in range(steps):
        phi = a @ phi
        gamma = a @ gamma
        gamma[:, j * m : (j + 1) * m] += b
        offset = a @ offset + (bd @ d_c if disturbed else 0.0)
        if disturbed:
            spread_d = np.abs(a) @ spread_d + np.abs(bd) @ d_r
        spread_gen = a @ spread_gen
        spread = np.sum(np.abs(spread_gen), axis=1) + spread_d
        nominal = phi @ start.center + offset
        lo, hi = (t_lo, t_hi) if j == steps - 1 else (x_lo, x_hi)
        rows += [gamma, -gamma]  # lo + spread <= nominal + gamma u <= hi - spread
        rhs += [hi - spread - nominal, -(lo + spread - nominal)]
    return _Stacked(
        np.vstack(rows),
        np.concatenate(rhs),
        np.tile(u_lo, steps),
        np.tile(u_hi, steps),
        (gamma, nominal),
    )


def _lti_lp(
    system: System, start: Zonotope, steps: int, target: Box, margin: float
) -> np.ndarray | None:
    """Open-loop inputs (steps, m) driving every point of ``start`` (robustly, through its
    generators and D) into ``target`` in ``steps`` steps, most central final state first."""
    m = system.model.n_inputs
    if steps == 0:
        return np.zeros((0, m))
    lp = _stacked(system, start, steps, target, margin)
    t_lo, t_hi = _shrink(target, margin)
    t_c, t_r = (t_lo + t_hi) / 2, np.maximum((t_hi - t_lo) / 2, 0.0)
    gamma, nominal = lp.final
    zeros = np.zeros((lp.g.shape[0], 1))
    # |x_k - t_c| <= s * t_r with s minimised: the most central final state
    a_ub = np.vstack(
        [
            np.hstack([lp.g, zeros]),
            np.hstack([gamma, -t_r[:, None]]),
            np.hstack([-gamma, -t_r[:, None]]),
        ]
    )
    b_ub = np.concatenate([lp.h, t_c - nominal, nominal - t_c])
    bounds: list[tuple[float, float | None]] = [
        (float(lo), float(hi)) for lo, hi in zip(lp.u_lo, lp.u_hi, strict=True)
    ]
    bounds.append((0.0, None))
    cost = np.zeros(steps * m + 1)
    cost[-1] = 1.0
    result = solve_lp(cost, A_ub=a_ub, b_ub=b_ub, bounds=bounds)
    if result.x is None:
        return None
    return np.asarray(result.x[:-1], dtype=np.float64).reshape(steps, m)


def _exact(matrix: np.ndarray, vector: np.ndarray) -> list[Fraction]:
    """``matrix @ vector`` in exact rational arithmetic on the floats given."""
    values = [Fraction(float(v)) for v in vector]
    return [
        sum((Fraction(float(matrix[i, j])) * values[j] for j in range(len(values))), Fraction(0))
        for i in range(matrix.shape[0])
    ]


def _invariant_radius(
    a: np.ndarray,
    affine: list[Fraction],
    x: np.ndarray,
    states: Box,
    error: list[Fraction],
    a_radius: np.ndarray,
) -> np.ndarray | None:
    """A radius ``r`` with the box ``V = [x - r, x + r]`` invariant under every exact step
    ``v -> A' v + c'`` with ``|A' - A| <= a_radius`` and ``|A' x + c' - (A x + c)| <=
    error`` (``affine = c`` exact; design §3: the float matrices are not the model) and
    inside ``states``, checked in exact rational arithmetic on the floats given:
    ``|A x + c - x| + error + (|A| + a_radius) r <= r``, since ``A' V + c'`` lies within
    ``(|A| + a_radius) r`` of ``A' x + c'``. ``r = 0`` when ``x`` is an exact fixed point of
    exact data; else ``r = (I - |A| - a_radius)^-1 (|res| + error)`` (with 1 % slack) when
    that matrix is a contraction. ``None`` when neither is certified."""
    n = x.size
    image = _exact(a, x)
    res = [image[i] + affine[i] - Fraction(float(x[i])) for i in range(n)]
    slack = [abs(res[i]) + error[i] for i in range(n)]
    absolute = np.abs(a) + a_radius
    if all(v == 0 for v in slack):
        radius = np.zeros(n)
    else:
        if not float(np.max(np.abs(np.linalg.eigvals(absolute)))) < 1.0:
            return None
        radius = np.linalg.solve(np.eye(n) - absolute, np.array(slack, dtype=float))
        radius = radius * 1.01 + 1e-300
        if not np.all(np.isfinite(radius)):
            return None
    rad = [Fraction(float(v)) for v in radius]
    for i in range(n):
        spread = sum(
            (
                (abs(Fraction(float(a[i, j]))) + Fraction(float(a_radius[i, j]))) * rad[j]
                for j in range(n)
            ),
            Fraction(0),
        )
        if slack[i] + spread > rad[i]:
            return None
        centre = Fraction(float(x[i]))
        if centre - rad[i] < Fraction(float(states[0][i])):
            return None
        if centre + rad[i] > Fraction(float(states[1][i])):
            return None
    return radius


F0 = Fraction(0)


def _data_error(radii: tuple[np.ndarray, ...], *values: np.ndarray) -> list[Fraction]:
    """``sum_k R_k |v_k|`` per row, exactly (``radii`` the bounds of ``|M_exact - M|`` of
    the matrices that multiply ``values``, :func:`.backward.forward_matrices`)."""
    rows = radii[0].shape[0]
    total = [F0] * rows
    for radius, value in zip(radii, values, strict=True):
        for i in range(rows):
            pairs = zip(radius[i], value, strict=True)
            total[i] += sum((Fraction(float(r)) * abs(Fraction(float(v))) for r, v in pairs), F0)
    return total


def viable_end(system: System, witness: Witness, target: Box) -> str | None:
    """Certificate that every end state of ``witness`` is viable (Definition 2.2): each lies
    in a box ``V ⊆ X`` that one constant admissible input keeps invariant (an admissible
    equilibrium when ``V`` is the point itself), so the trajectory can stay in X forever.
    The input comes from an LP (``min |(A - I) x + B u + Bd d|_inf``, ``u`` in U); the
    invariance ``A V + B u + Bd d ⊆ V`` is checked in exact rational arithmetic on the float
    data widened by its distance from the exact matrices (:func:`_invariant_radius`,
    :func:`.backward.forward_matrices`): a residual that drifts (however small) is refused,
    and so is a model without guaranteed matrix enclosures.

    Only for an LTI system with a fixed disturbance and point starts; for the vertices of a
    box, a point inside ends in the convex combination of the vertices' invariant boxes,
    which the same combination of their inputs keeps invariant. ``None`` otherwise.
    """
    model = system.model
    d_lo, d_hi = system.disturbances
    if not system.is_lti or np.any(d_lo != d_hi) or any(s.n_generators for s in witness.starts):
        return None
    forward = forward_matrices(system)
    if forward.radii is None:
        return None  # no bound of the float data's error: nothing is certified
    a, b, bd = forward
    n, m = model.n_states, model.n_inputs
    drift = np.zeros(n) if not model.n_disturbances else bd @ d_lo
    exact_drift = _exact(bd, d_lo) if model.n_disturbances else [Fraction(0)] * n
    # variables [u, t]: minimise t with -t <= rest + B u <= t
    a_ub = np.vstack([np.hstack([b, -np.ones((n, 1))]), np.hstack([-b, -np.ones((n, 1))])])
    bounds = [(float(lo), float(hi)) for lo, hi in zip(*system.inputs, strict=True)]
    for start, sequence in zip(witness.starts, witness.sequences, strict=True):
        x = simulate(system, start.center, sequence, d_lo)[-1]
        if not _inside(Box(x, x), system.states) or not _inside(Box(x, x), target):
            return None
        rest = (a - np.eye(n)) @ x + drift
        result = solve_lp(
            np.r_[np.zeros(m), 1.0],
            A_ub=a_ub,
            b_ub=np.r_[-rest, rest],
            bounds=[*bounds, (0.0, None)],
        )
        if result.x is None:
            return None
        u = np.clip(np.asarray(result.x[:m], dtype=np.float64), *system.inputs)
        affine = [p + q for p, q in zip(_exact(b, u), exact_drift, strict=True)]
        error = _data_error(forward.radii, x, u, d_lo)
        if _invariant_radius(a, affine, x, system.states, error, forward.radii[0]) is None:
            return None
    return "ends in a box that a constant admissible input keeps invariant (exact rational check)"


def lti_impossible(system: System, x0: np.ndarray, steps: int, target: Box) -> bool:
    """Certified proof that no input sequence takes ``x0`` into ``target`` in exactly
    ``steps`` steps through X (LTI system): the horizon problem's Farkas certificate
    (:func:`.horizon.horizon_membership`, re-checked in outward-rounded arithmetic), on the
    float matrices with their distance from the exact ones as one more free disturbance
    (:func:`.backward.forward_matrices`, design §3, §4).

    Disturbances are free variables of the LP (*exists d*): the certificate shows that no
    pair of input and disturbance sequences works, so no feedback policy (the input may
    depend on the states seen so far) can work for every disturbance sequence either.
    ``False`` means "not proven". Cost: one or two sparse LPs of ``steps (n + m + q)``
    variables.
    """
    point = np.asarray(x0, dtype=np.float64)
    if steps == 0:
        return bool(np.any(point < target[0]) or np.any(point > target[1]))
    model = system.model
    problem = Horizon(
        forward_matrices(system),
        system.input_zonotope(),
        system.disturbance_zonotope() if model.n_disturbances else None,
        system.states,
        Zonotope.from_bounds(*target),
    )
    return horizon_membership(problem, point, steps).status == "outside"


VERTEX_LIMIT = 6  # up to 2**6 vertex LPs per k for a box initial set
COVER_LIMIT = 16  # pieces of a cover of the initial set by robust sub-zonotopes
REPEAT_TOLERANCE = 1e-6  # two SLSQP optima this close (relative) are one local minimum


def _vertices(initial: Zonotope) -> tuple[Zonotope, ...]:
    """The vertices ``c + G s`` (``s ∈ {-1, 1}^g``) of ``initial``, as small boxes whose convex
    hull contains the set the witness is for (the per-vertex witness covers that hull by
    convexity). A coordinate with one generator entry is the float ``c_i ± |g_ij|``: the
    corners of the start's round-to-nearest hull, which contains the box a zonotope of
    :meth:`Zonotope.from_bounds` was built from (rounding is monotone; see :func:`_holds`);
    any other coordinate is the outward-rounded interval of ``c_i + (G s)_i``."""
    c, g = initial.center, initial.generators
    stacked = Bounds.point(np.hstack([g, c[:, None]]))
    single = np.count_nonzero(g, axis=1) <= 1
    vertices = []
    for signs in itertools.product((-1.0, 1.0), repeat=initial.n_generators):
        value = matvec(stacked, Bounds.point(np.array([*signs, 1.0])))
        nearest = c + g @ np.array(signs)
        lo = np.where(single, nearest, value.lo)
        hi = np.where(single, nearest, value.hi)
        vertices.append(Zonotope.from_bounds(lo, hi))
    return tuple(vertices)


def _halves(piece: Zonotope) -> tuple[Zonotope, Zonotope]:
    """Split along the longest generator: ``<c ± g/2, [G with g/2]>`` cover ``<c, G>``."""
    i = int(np.argmax(np.linalg.norm(piece.generators, axis=0)))
    g = piece.generators[:, i] / 2
    generators = piece.generators.copy()
    generators[:, i] = g
    return Zonotope(piece.center - g, generators), Zonotope(piece.center + g, generators)


def _checked_lp(
    system: System, piece: Zonotope, steps: int, target: Box, margin: float
) -> tuple[Zonotope, np.ndarray, str] | None:
    """``(piece, inputs, check)``: the robust LP's sequence for ``piece``, re-checked by
    :func:`verify`; ``None`` when the LP is infeasible or the check fails."""
    inputs = _lti_lp(system, piece, steps, target, margin)
    check = None if inputs is None else verify(system, piece, inputs, target)
    return None if inputs is None or check is None else (piece, inputs, check)


def _robust_cover(
    system: System, initial: Zonotope, steps: int, target: Box, margin: float
) -> list[tuple[Zonotope, np.ndarray, str]] | None:
    """A cover of ``initial`` by sub-zonotopes, each with one open-loop sequence robust to
    the whole piece and to D (checked), halving the pieces that fail; ``None`` past
    :data:`COVER_LIMIT` pieces."""
    pending, done = [initial], []
    while pending:
        piece = pending.pop()
        solved = _checked_lp(system, piece, steps, target, margin)
        if solved is not None:
            done.append(solved)
            continue
        if piece.n_generators == 0 or len(done) + len(pending) + 2 > COVER_LIMIT:
            return None
        pending.extend(_halves(piece))
    return done


def lti_witness(
    system: System, initial: Zonotope, steps: int, target: Box, margin: float
) -> Witness | None:
    """A checked LTI witness for exactly ``steps`` steps, or ``None``.

    The claim is the paper's ``E0 ⊆ C_k``: every point of the initial set is captured, each
    with its own inputs. A box with at most :data:`VERTEX_LIMIT` generators gets one LP per
    vertex (a point of the box uses the same convex combination of the vertex sequences: the
    system is linear and X, U, T are convex); a larger set gets a cover by sub-zonotopes with
    one robust sequence each. Every sequence is re-checked by :func:`verify`."""
    init = initial.remove_zero_generators()
    if init.n_generators <= VERTEX_LIMIT:
        pieces = []
        for start in _vertices(init) if init.n_generators else (init,):
            solved = _checked_lp(system, start, steps, target, margin)
            if solved is None:
                return None
            pieces.append(solved)
        method = "LP per vertex of the initial box" if init.n_generators else "LP"
    else:
        cover = _robust_cover(system, init, steps, target, margin)
        if cover is None:
            return None
        pieces = cover
        method = (
            "one robust LP for the whole initial set"
            if len(cover) == 1
            else f"robust LP per piece of a cover of the initial set by {len(cover)} pieces"
        )
    first, sequence, check = pieces[0]
    return Witness(
        steps,
        tuple(p[0] for p in pieces),
        tuple(p[1] for p in pieces),
        dict(system.parameter_point),
        simulate(system, first.center, sequence, np.mean(system.disturbances, axis=0)),
        method,
        check,
    )


# ------------------------------------------------------------------------ quasi-LPV search
class _Rollout:
    """Trajectory (k+1, n) of the model from ``x0`` under a flat input sequence, with the
    sensitivities ``dx_j/du`` (k+1, n, k*m) by the forward recursion
    ``S_{j+1} = J_j S_j + B_j E_j`` (:func:`_linearised_path`), for the SLSQP gradients.
    Remembers the last sequence: SLSQP asks for values and gradients of the same iterate."""

    def __init__(self, system: System, x0: np.ndarray, steps: int, d: np.ndarray) -> None:
        self.system, self.x0, self.steps, self.d = system, x0, steps, d
        self.last: tuple[bytes, np.ndarray, np.ndarray] | None = None

    def __call__(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.asarray(flat, dtype=np.float64).tobytes()
        if self.last is not None and self.last[0] == key:
            return self.last[1], self.last[2]
        m, n = self.system.model.n_inputs, self.x0.shape[0]
        inputs = np.asarray(flat, dtype=np.float64).reshape(self.steps, m)
        sensitivity = np.zeros((self.steps + 1, n, self.steps * m))
        with np.errstate(all="ignore"):
            path, jacobians = _linearised_path(self.system, self.x0, inputs, self.d)
            for j, jacobian in enumerate(jacobians):
                sensitivity[j + 1] = jacobian[:, :n] @ sensitivity[j]
                sensitivity[j + 1][:, j * m : (j + 1) * m] += jacobian[:, n : n + m]
        self.last = (key, path, sensitivity)
        return path, sensitivity


def _linearised_path(
    system: System, x0: np.ndarray, inputs: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """States (k+1, n) and ``df/dz`` (k, n, n+m+p) along the float rollout from ``x0``: one
    call of the step map (:meth:`ftceval.model.plant.StepMap.linearised_path`), or for
    zero-order hold (no step map) one :meth:`ftceval.model.SteppedModel.linearised_point` of
    the matrix step per step."""
    model, params = system.model, system.parameter_point
    try:
        return model.step_map.linearised_path(params, x0, inputs, d)
    except ModelError:
        states, jacobians = [np.asarray(x0, dtype=np.float64)], []
        for u in inputs:
            x, jacobian_x, jacobian_u = model.linearised_point(params, states[-1], u, d)
            states.append(x)
            jacobians.append(np.hstack([jacobian_x, jacobian_u]))
        return np.array(states), np.array(jacobians).reshape(len(inputs), len(x0), -1)


SlsqpRuns = dict[tuple[bytes, int, bytes], tuple[np.ndarray, float, bool]]
"""SLSQP outcomes ``(x, objective, converged)`` of :func:`find_witness` by (start centre,
steps, first guess), for one system, target and margin: a point and a set with that centre
optimise the same trajectory (only their checks differ), so a set's search after its
centre's repeats none of the centre's runs."""


def find_witness(
    system: System,
    initial: Zonotope,
    steps: int,
    target: Box,
    margin: float,
    starts: int = 4,
    warm_starts: Sequence[np.ndarray] = (),
    *,
    seed: int = 0,
    runs: SlsqpRuns | None = None,
) -> Witness | None:
    """A checked witness for exactly ``steps`` steps, or ``None``: for an LTI system the LPs
    of :func:`lti_witness` (``starts``, ``warm_starts`` and ``seed`` unused), otherwise
    SLSQP on the model's own dynamics.

    SLSQP starts: ``warm_starts`` (e.g. a replayed MPC sequence, or the forward prover's
    ``found`` or ``best`` sequence, each (steps, m)), the centre of U, then ``starts - 1``
    random sequences (``seed``). The gradients of the objective and of the state
    constraints are analytic: forward sensitivities of the model's own step
    (:class:`_Rollout`), exact up to rounding, one rollout per iterate instead of
    ``steps * m`` finite differences. The starts stop early when two converged ones end at
    the same objective value without a checked witness (:func:`_repeated`): a heuristic
    about the search, which can only cost an upper bound, never soundness (every witness is
    checked by :func:`verify`). ``runs``: SLSQP outcomes of earlier searches with the same
    system, target and margin, reused and extended (:data:`SlsqpRuns`; the same outcomes,
    SLSQP being deterministic)."""
    if system.is_lti:
        return lti_witness(system, initial, steps, target, margin)
    if steps == 0:
        check = verify(system, initial, np.zeros((0, system.model.n_inputs)), target)
        if check is None:
            return None
        return Witness(
            0,
            (initial,),
            (np.zeros((0, system.model.n_inputs)),),
            dict(system.parameter_point),
            initial.center[None, :],
            "none",
            check,
        )
    m = system.model.n_inputs
    u_lo, u_hi = _shrink(system.inputs, margin)
    t_lo, t_hi = target
    t_c = (t_lo + t_hi) / 2
    t_r = np.maximum((t_hi - t_lo) / 2, 1e-9)
    x_lo, x_hi = _shrink(system.states, margin)
    d = np.mean(system.disturbances, axis=0)
    x0 = initial.center

    rollout = _Rollout(system, x0, steps, d)

    def path(flat: np.ndarray) -> np.ndarray:
        return rollout(flat)[0]

    def objective(flat: np.ndarray) -> float:
        return float(np.sum(((path(flat)[-1] - t_c) / t_r) ** 2))

    def objective_gradient(flat: np.ndarray) -> np.ndarray:
        p, sensitivity = rollout(flat)
        return np.asarray(2 * ((p[-1] - t_c) / t_r**2) @ sensitivity[-1], dtype=np.float64)

    def state_margins(flat: np.ndarray) -> np.ndarray:
        p = path(flat)[1:]
        return np.concatenate([(p - x_lo).ravel(), (x_hi - p).ravel()])

    def state_margins_jacobian(flat: np.ndarray) -> np.ndarray:
        sensitivity = rollout(flat)[1][1:].reshape(steps * x0.shape[0], steps * m)
        return np.vstack([sensitivity, -sensitivity])

    rng = np.random.default_rng(seed)
    guesses = [
        np.clip(np.asarray(w, dtype=np.float64).ravel(), np.tile(u_lo, steps), np.tile(u_hi, steps))
        for w in warm_starts
    ]
    guesses.append(np.tile((u_lo + u_hi) / 2, steps))
    guesses += [rng.uniform(np.tile(u_lo, steps), np.tile(u_hi, steps)) for _ in range(starts - 1)]
    bounds = list(zip(np.tile(u_lo, steps), np.tile(u_hi, steps), strict=True))
    optima: list[float] = []
    refused: list[np.ndarray] = []
    for guess in guesses:
        key = (x0.tobytes(), steps, guess.tobytes())
        if runs is None or key not in runs:
            result = minimize(
                objective,
                guess,
                jac=objective_gradient,
                method="SLSQP",
                bounds=bounds,
                constraints=[{"type": "ineq", "fun": state_margins, "jac": state_margins_jacobian}],
                options={"maxiter": 200, "ftol": 1e-12},
            )
            run = (np.asarray(result.x), float(result.fun), bool(result.success))
            if runs is not None:
                runs[key] = run
        else:
            run = runs[key]
        optimum, value, converged = run
        inputs = np.clip(optimum.reshape(steps, m), u_lo, u_hi)
        repeated = converged and _repeated(value, optima)
        if repeated and _seen(inputs, refused, system.inputs):
            return None  # the same local minimum again: its sequence already failed the check
        check = verify(system, initial, inputs, target)
        if check is not None:
            return Witness(
                steps,
                (initial,),
                (inputs,),
                dict(system.parameter_point),
                path(inputs.ravel()),
                "SLSQP from the centre",
                check,
            )
        if repeated:
            return None
        if converged:
            optima.append(value)
        refused.append(inputs)
    return None


def _repeated(value: float, optima: Sequence[float]) -> bool:
    """Whether a converged start ended at the objective value of an earlier one (relative
    :data:`REPEAT_TOLERANCE`), away from 0: the same local minimum found again, whose
    sequence already failed the check, so further starts are not tried. At 0 (the target's
    centre reached) the minimisers are not isolated and differ in how robust they are, so
    the search goes on."""
    return value > REPEAT_TOLERANCE and any(
        abs(value - seen) <= REPEAT_TOLERANCE * max(value, seen) for seen in optima
    )


def _seen(inputs: np.ndarray, refused: Sequence[np.ndarray], bounds: Box) -> bool:
    """Whether ``inputs`` equals a sequence the check already refused, to
    :data:`REPEAT_TOLERANCE` of the input ranges (two starts that converged to one local
    minimum): checking it again would repeat the refusal."""
    scale = np.maximum(bounds[1] - bounds[0], 1e-300)
    return any(bool(np.all(np.abs(inputs - seen) <= REPEAT_TOLERANCE * scale)) for seen in refused)
