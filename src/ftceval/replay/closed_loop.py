"""Closed-loop replay of a scenario case: the plant (the quasi-LPV model evaluated at the true
state *is* the nonlinear plant; a plant written as ``f(x, u, d)`` is stepped as written) under
the MPC linearised along its previous plan, with the fault acting in its window.

Inputs are handled as *effective* inputs ``v`` (what reaches the plant): the MPC plans ``v`` within
the bounds it believes (healthy, or the case's faulty ones from the fault onset plus an
optional detection delay); the plant saturates the command at the actual bounds (the faulty
ones inside the window). Accommodation, reconfiguration (``v = 0``) and loss of effectiveness
(``v`` = factor x command) are all bounds on ``v``.

Two replays of a case (``start``):

- ``"timeline"`` (default): the whole story, as the paper's Figs. 4-5 and 8-9 — healthy
  operation from the scenario's initial state, the fault striking at its window's start
  (from ``t = 0`` for a permanent fault), the strategy while it lasts, the window's end and
  the recovery. Every run of a scenario has the same length, so ``J_0`` and ``J_f`` sum over
  the same horizon.
- ``"analysis"``: the capture analysis' own setting — from the case's initial state, with
  a ``phase: after`` fault already cleared (``t = 0`` is when it left the state at ``E0``).
  This is the replay :mod:`.witness` checks.

The disturbance is the assessment's (the middle of ``constraints.disturbances``) except in a
full-timeline replay of a scenario with ``mpc.disturbance``: a piecewise-constant profile, e.g.
the robot's reference path (``v_r``, ``omega_r``), which the MPC knows over its horizon. Such a
run differs from the assessment's setting, and :attr:`ReplayResult.disturbance_source` says so.

For a state-dependent (quasi-LPV) model the linearisation is iterated
:data:`LINEARISATION_PASSES` times per sample around the latest plan (sequential quadratic
programming), each pass with the inputs held within :data:`TRUST_REGION` of their range of
the plan it linearises around. A single linearisation around the previous plan chattered
between the robot's omega bounds after the second fault (bilinear terms ``e_y omega``) and
diverged; with the trust region the replays recover.

The *capture clock* starts where the analysis does: at the fault onset, or at the window's
end for ``phase: after``; the deadline is the clock plus ``max_steps`` samples. A run whose
state becomes non-finite or leaves the state box by more than :data:`DIVERGENCE_FACTOR` box
widths is stopped there (``status = "diverged"``, no cost). numpy floating-point warnings and
anything the solver prints are captured into :attr:`ReplayResult.warnings`.
"""

from __future__ import annotations

import warnings as pywarnings
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from ..model import DynamicsModel, LPVModel
from ..scenario import Case, Scenario
from .mpc import LinearMPC, MPCSettings, StepSolution

ReplayStart = Literal["timeline", "analysis"]
RunStatus = Literal["completed", "diverged"]
DisturbanceSource = Literal["assessment", "mpc.disturbance"]
DIVERGENCE_FACTOR = 10.0
LINEARISATION_PASSES = 3
TRUST_REGION = 0.2  # of each input's range, per pass


@dataclass(frozen=True)
class ConstraintViolation:
    """State ``index`` outside its constraint at the sample indices ``steps``; ``worst`` is
    the farthest value, ``bound`` the bound it crossed."""

    index: int
    steps: tuple[int, ...]
    worst: float
    bound: float


@dataclass(frozen=True)
class ReplayResult:
    """One closed-loop run. ``window``: when the plant has the faulty bounds (``None``: never
    in this run); ``clock``: when the capture clock starts; ``cost``: ``None`` when the run
    diverged; ``disturbances``: the disturbance at each sample, from ``disturbance_source``
    (module docstring)."""

    case: str
    start: ReplayStart
    times: np.ndarray  # (K+1,)
    states: np.ndarray  # (K+1, n)
    inputs: np.ndarray  # (K, m) effective inputs applied to the plant
    disturbances: np.ndarray  # (K, nd)
    disturbance_source: DisturbanceSource
    stage_costs: np.ndarray  # (K,)
    window: tuple[float, float] | None
    clock: float
    deadline: float
    status: RunStatus
    diverged_step: int | None
    entered_target_step: int | None  # first step at or after the clock start in the target
    steps_after_onset: int | None  # counted from the clock start
    cost: float | None
    healthy_cost: float | None
    alpha: float
    statuses: dict[str, int]
    unsolved_steps: tuple[int, ...]
    iterations: np.ndarray
    solve_times: np.ndarray
    violations: tuple[ConstraintViolation, ...] = ()
    warnings: tuple[str, ...] = field(default=())

    @property
    def cost_admissible(self) -> bool | None:
        """``J_f <= (1 + alpha) J_0`` (paper, Section 4.2 remark); a diverged run's cost is
        unbounded, so not admissible; ``None`` without a finite ``J_0``."""
        if self.status == "diverged":
            return False
        if self.healthy_cost is None or self.cost is None:
            return None
        return bool(self.cost <= (1 + self.alpha) * self.healthy_cost)


REFERENCE_ITERATIONS = 3


def _reference_input(scenario: Scenario, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Steady input for the reference under the disturbance ``d``: Gauss-Newton on the
    weighted least squares of ``f(x_r, v, d) = x_r`` from the middle of the input box
    (:data:`REFERENCE_ITERATIONS` steps; one is exact for a plant affine in ``v``, as every
    LPV model is)."""
    model, x_r = scenario.model, scenario.reference
    params = {k: np.full(1, v) for k, v in replay_parameters(scenario).items()}
    weights = np.sqrt(np.maximum(q, 0)) + 1e-9
    v = (scenario.inputs.lower + scenario.inputs.upper) / 2
    for _ in range(REFERENCE_ITERATIONS):
        residual = model.step_batch(params, x_r[None], v[None], d[None])[0] - x_r
        ju = model.jacobians_at(params, x_r[None], v[None], d[None])[1][0]
        delta, *_ = np.linalg.lstsq(weights[:, None] * ju, -weights * residual, rcond=None)
        v = v + delta
    return np.asarray(np.clip(v, scenario.inputs.lower, scenario.inputs.upper), dtype=np.float64)


def _linearise(
    model: LPVModel | DynamicsModel,
    path: np.ndarray,
    nominal: np.ndarray,
    d: np.ndarray,
    params: dict[str, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LTV prediction model along ``(path, nominal)`` under the disturbances ``d`` (N, nd):
    ``x_{k+1} ≈ A_k x_k + B_k v_k + w_k`` with ``A_k = df/dx``, ``B_k = df/du`` (symbolic
    derivatives of the step, :meth:`~ftceval.model.SteppedModel.jacobians_at`) and the
    affine term ``w_k = f(x_k, v_k, d_k) - A_k x_k - B_k v_k``, for an LPV model and a plant
    written as ``f(x, u, d)`` alike. Exact for an LTI or exogenously scheduled model;
    holding ``A(x)``, ``B(x)`` frozen instead would hide the couplings that sit in
    state-dependent entries (the robot's ``Ts vr sin(e_theta)``)."""
    grid = {k: np.full(path.shape[0], v) for k, v in params.items()}
    a, b = model.jacobians_at(grid, path, nominal, d)
    if not model.state_dependent:  # affine in (x, u): the term is f(0, 0, d), without rounding
        return a, b, model.step_batch(grid, np.zeros_like(path), np.zeros_like(nominal), d)
    f = model.step_batch(grid, path, nominal, d)
    w = f - np.einsum("kij,kj->ki", a, path) - np.einsum("kij,kj->ki", b, nominal)
    return a, b, w


def replay_parameters(scenario: Scenario) -> dict[str, float]:
    """Exogenous parameters in the replay: the middle of each range (documented)."""
    return {p.name: (p.lower + p.upper) / 2 for p in scenario.model.parameters}


def replay_disturbances(
    scenario: Scenario, start: ReplayStart, samples: int
) -> tuple[np.ndarray, DisturbanceSource]:
    """The disturbance at each of ``samples`` sample times and where it comes from: the
    piecewise-constant ``mpc.disturbance`` in a full-timeline replay that has one, else the
    middle of the assessment's disturbance range (module docstring)."""
    pieces = scenario.mpc.disturbance
    if start != "timeline" or not pieces:
        middle = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
        return np.tile(middle, (samples, 1)), "assessment"
    times = np.arange(samples) * scenario.model.sample_time
    starts = np.array([p.at for p in pieces])
    chosen = np.searchsorted(starts, times + 1e-9, side="right") - 1
    values = np.array([p.value for p in pieces], dtype=float)
    return values[chosen].reshape(samples, scenario.model.n_disturbances), "mpc.disturbance"


def replay_steps(scenario: Scenario, start: ReplayStart = "timeline") -> int:
    """Samples per run: ``mpc.duration`` (default 4 x max_steps); in the timeline, long enough
    for every window to end and ``4 max_steps`` samples of recovery after it."""
    spec, ts = scenario.mpc, scenario.model.sample_time
    steps = round(spec.duration / ts) if spec.duration else 4 * max(scenario.max_steps, 5)
    if start == "analysis":
        return steps
    ends = [c.window[1] for c in scenario.cases if c.window is not None]
    recovery = 4 * max(max(c.max_steps for c in scenario.cases), 5)
    return max([steps] + [int(np.ceil(e / ts - 1e-9)) + recovery for e in ends])


def _schedule(
    case: Case, start: ReplayStart, horizon: float
) -> tuple[tuple[float, float] | None, float]:
    """``(window, clock)`` of a run lasting ``horizon`` seconds (module docstring)."""
    if case.strategy == "none":
        return None, 0.0
    if start == "analysis" and case.phase == "after":
        return None, 0.0  # the fault has cleared: the run starts where the analysis does
    window = case.window if case.window is not None else (0.0, horizon)
    return window, window[1] if case.phase == "after" else window[0]


def _far_out(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Non-finite, or outside the state box widened by ``DIVERGENCE_FACTOR`` widths."""
    width = np.maximum(upper - lower, 1e-12)
    return not (
        np.all(np.isfinite(x))
        and np.all(x >= lower - DIVERGENCE_FACTOR * width)
        and np.all(x <= upper + DIVERGENCE_FACTOR * width)
    )


def state_violations(
    states: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[ConstraintViolation, ...]:
    """Every state coordinate that leaves ``[lower, upper]`` somewhere along ``states``."""
    found = []
    for i in range(states.shape[1]):
        column = states[:, i]
        below, above = column < lower[i], column > upper[i]
        steps = np.flatnonzero(below | above)
        if steps.size == 0:
            continue
        excess = np.maximum(lower[i] - column, column - upper[i])
        k = int(np.argmax(excess))
        bound = lower[i] if below[k] else upper[i]
        found.append(ConstraintViolation(i, tuple(int(j) for j in steps), float(column[k]), bound))
    return tuple(found)


def _summarise(caught: list[pywarnings.WarningMessage], printed: list[str]) -> list[str]:
    """Captured numpy warnings and solver prints, one line each with a count."""
    lines = Counter(f"{w.category.__name__}: {w.message}" for w in caught)
    lines.update(
        f"OSQP printed (captured, not shown): {line.strip()}"
        for text in printed
        for line in text.splitlines()
        if line.strip()
    )
    return [f"{text} (x{count})" if count > 1 else text for text, count in lines.items()]


def _plan(
    mpc: LinearMPC,
    model: LPVModel | DynamicsModel,
    x: np.ndarray,
    path: np.ndarray,
    nominal: np.ndarray,
    d: np.ndarray,
    params: dict[str, float],
    x_ref: np.ndarray,
    v_ref: np.ndarray,
    box: tuple[np.ndarray, np.ndarray],
    bounds: tuple[np.ndarray, np.ndarray],
) -> StepSolution:
    """One MPC step from ``x``: a single QP on the LTV model along ``(path, nominal)``, or
    for a state-dependent model :data:`LINEARISATION_PASSES` QPs, each linearised along the
    previous pass' plan with the inputs kept within :data:`TRUST_REGION` of their range of
    that plan's (module docstring). Returns the last solved pass (or the first pass' failure)
    with the iterations, solve times and solver messages of every pass."""
    v_lo, v_hi = bounds
    passes = LINEARISATION_PASSES if model.state_dependent else 1
    solution: StepSolution | None = None
    spent = (0, 0.0, "")
    for _ in range(passes):
        a, b, w = _linearise(model, path, nominal, d, params)
        if model.state_dependent:
            delta = TRUST_REGION * (v_hi - v_lo)
            lower = np.clip(nominal - delta, v_lo, v_hi)
            upper = np.clip(nominal + delta, v_lo, v_hi)
        else:
            lower, upper = v_lo, v_hi
        attempt = mpc.solve(x, a, b, w, x_ref, v_ref, (*box, lower, upper))
        spent = (
            spent[0] + attempt.iterations,
            spent[1] + attempt.solve_time,
            spent[2] + attempt.messages,
        )
        if not _usable(attempt):
            break
        solution = attempt
        path = np.vstack([x, attempt.states[:-1]])
        nominal = attempt.inputs
    chosen = solution if solution is not None else attempt
    return replace(chosen, iterations=spent[0], solve_time=spent[1], messages=spent[2])


def _usable(solution: StepSolution) -> bool:
    """Solved, with finite inputs."""
    return solution.status in ("solved", "solved inaccurate") and bool(
        np.all(np.isfinite(solution.inputs))
    )


def replay_case(
    scenario: Scenario,
    case: Case,
    detection_delay: float | None = None,
    parameters: dict[str, float] | None = None,
    healthy_cost: float | None = None,
    start: ReplayStart = "timeline",
    steps: int | None = None,
) -> ReplayResult:
    """Simulate ``case`` in closed loop for ``steps`` samples (default :func:`replay_steps`),
    from ``start`` (module docstring). ``detection_delay`` (default: the scenario's
    ``mpc.detection_delay``) is the time between the fault onset and the MPC planning with
    the faulty bounds; meanwhile the plant saturates commands planned with the healthy ones.
    Deterministic."""
    delay = scenario.mpc.detection_delay if detection_delay is None else detection_delay
    model = scenario.model
    ts = model.sample_time
    n, m = model.n_states, model.n_inputs
    spec = scenario.mpc
    q = np.array(spec.Q if spec.Q is not None else np.ones(n), dtype=float)
    r = np.array(spec.R if spec.R is not None else np.full(m, 1e-2), dtype=float)
    settings = MPCSettings(horizon=spec.horizon, q=q, r=r)
    steps = replay_steps(scenario, start) if steps is None else steps
    params = parameters if parameters is not None else replay_parameters(scenario)
    window, clock = _schedule(case, start, steps * ts)
    onset, end = window if window is not None else (0.0, 0.0)
    healthy = (scenario.inputs.lower, scenario.inputs.upper)
    faulty = (case.fault_inputs.lower, case.fault_inputs.upper)
    box = (scenario.states.lower, scenario.states.upper)
    profile, source = replay_disturbances(scenario, start, steps + spec.horizon)
    x_ref = scenario.reference
    mpc = LinearMPC(n, m, settings)
    x = (scenario.initial if start == "timeline" else case.initial).center.copy()
    states, inputs, costs, unsolved = [x.copy()], [], [], []
    applied_d: list[np.ndarray] = []
    statuses: Counter[str] = Counter()
    iterations, times, printed = [], [], []
    plan: StepSolution | None = None
    diverged: int | None = None
    with pywarnings.catch_warnings(record=True) as caught:
        pywarnings.simplefilter("always")
        references = {
            tuple(v): _reference_input(scenario, q, v) for v in np.unique(profile, axis=0)
        }
        for k in range(steps):
            t = k * ts
            in_window = onset <= t < end
            known = onset + delay <= t < end
            v_lo, v_hi = faulty if known else healthy
            d, ahead = profile[k], profile[k : k + spec.horizon]
            v_ref = references[tuple(d)]
            if plan is not None:
                path = np.vstack([x, plan.states[:-1]])
                nominal = np.vstack([plan.inputs[1:], plan.inputs[-1:]])
            else:
                path = np.tile(x, (spec.horizon, 1))
                nominal = np.tile(v_ref, (spec.horizon, 1))
            solution = _plan(
                mpc, model, x, path, nominal, ahead, params, x_ref, v_ref, box, (v_lo, v_hi)
            )
            statuses[solution.status] += 1
            iterations.append(solution.iterations)
            times.append(solution.solve_time)
            if solution.messages:
                printed.append(solution.messages)
            if _usable(solution):
                plan = solution
                command = solution.inputs[0]
            else:
                unsolved.append(k)
                command = plan.inputs[1] if plan is not None and len(plan.inputs) > 1 else v_ref
                plan = None
            act_lo, act_hi = faulty if in_window else healthy
            applied = np.clip(command, act_lo, act_hi)
            e, du = x - x_ref, applied - v_ref
            x = model.step(x, applied, d, params)
            if not np.all(np.isfinite(x)):
                diverged = k + 1
                break
            states.append(x.copy())
            inputs.append(applied)
            applied_d.append(d)
            costs.append(float(e @ (q * e) + du @ (r * du)))
            if _far_out(x, *box):
                diverged = k + 1
                break
    warnings = _summarise(caught, printed)
    states_arr = np.array(states)
    done = len(inputs)
    inside = np.all(
        (states_arr >= scenario.target.lower) & (states_arr <= scenario.target.upper), axis=1
    )
    first_step = int(np.ceil(min(clock, steps * ts) / ts - 1e-9))
    entered = next((k for k in range(first_step, done + 1) if inside[k]), None)
    if unsolved:
        warnings.append(f"OSQP did not solve {len(unsolved)} step(s): {unsolved[:5]}")
    if diverged is not None:
        warnings.append(
            f"diverged at step {diverged} (t = {diverged * ts:g}): the state became "
            f"non-finite or left the state box by more than {DIVERGENCE_FACTOR:g} widths; "
            f"the run stops there and has no cost"
        )
    return ReplayResult(
        case=case.name,
        start=start,
        times=np.arange(done + 1) * ts,
        states=states_arr,
        inputs=np.array(inputs).reshape(done, m),
        disturbances=np.array(applied_d).reshape(done, model.n_disturbances),
        disturbance_source=source,
        stage_costs=np.array(costs),
        window=window,
        clock=clock,
        deadline=clock + case.max_steps * ts,
        status="completed" if diverged is None else "diverged",
        diverged_step=diverged,
        entered_target_step=entered,
        steps_after_onset=None if entered is None else entered - first_step,
        cost=None if diverged is not None else float(np.sum(costs)),
        healthy_cost=healthy_cost,
        alpha=scenario.alpha,
        statuses=dict(statuses),
        unsolved_steps=tuple(unsolved),
        iterations=np.array(iterations),
        solve_times=np.array(times),
        violations=state_violations(states_arr, *box),
        warnings=tuple(warnings),
    )


def replay_scenario(
    scenario: Scenario,
    fault: str | None = None,
    detection_delay: float | None = None,
    start: ReplayStart = "timeline",
) -> list[ReplayResult]:
    """The healthy run, then each fault (or only ``fault``; ``"healthy"``: none), all of the
    same length, with ``J_0`` from the healthy run for the cost check (``None`` if it
    diverged)."""
    steps = replay_steps(scenario, start)
    healthy = replay_case(scenario, scenario.cases[0], start=start, steps=steps)
    chosen = [c for c in scenario.cases[1:] if fault is None or c.name == fault]
    if fault is not None and not chosen and fault != "healthy":
        raise KeyError(f"no fault {fault!r} in {scenario.name}")
    results = [healthy]
    results += [
        replay_case(
            scenario, c, detection_delay, healthy_cost=healthy.cost, start=start, steps=steps
        )
        for c in chosen
    ]
    return results
