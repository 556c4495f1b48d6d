"""Closed-loop replay of a scenario case: the plant (the quasi-LPV model evaluated at the true
state *is* the nonlinear plant) under the linearised MPC, with the fault acting in its window.

Inputs are handled as *effective* inputs ``v`` (what reaches ``B``): the MPC plans ``v`` within
the bounds it believes (healthy, or the case's faulty ones from the fault onset plus an
optional detection delay); the plant saturates the command at the actual bounds (the faulty
ones inside the window). Accommodation, reconfiguration (``v = 0``) and loss of effectiveness
(``v`` = factor x command) are all bounds on ``v``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from ..model import LPVModel
from ..scenario import Case, Scenario
from .mpc import LinearMPC, MPCSettings, StepSolution


@dataclass(frozen=True)
class ReplayResult:
    case: str
    times: np.ndarray  # (K+1,)
    states: np.ndarray  # (K+1, n)
    inputs: np.ndarray  # (K, m) effective inputs applied to the plant
    stage_costs: np.ndarray  # (K,)
    window: tuple[float, float]
    entered_target_step: int | None  # first step at or after the fault onset in the target
    steps_after_onset: int | None
    cost: float
    healthy_cost: float | None
    alpha: float
    statuses: dict[str, int]
    unsolved_steps: tuple[int, ...]
    iterations: np.ndarray
    solve_times: np.ndarray
    warnings: tuple[str, ...] = field(default=())

    @property
    def cost_admissible(self) -> bool | None:
        """``J_f <= (1 + alpha) J_0`` (paper, Section 4.2 remark)."""
        if self.healthy_cost is None:
            return None
        return bool(self.cost <= (1 + self.alpha) * self.healthy_cost)


def _reference_input(scenario: Scenario, q: np.ndarray) -> np.ndarray:
    """Steady input for the reference: least squares of ``(I - A) x_r - Bd d = B v`` on the
    weighted states."""
    x_r = scenario.reference
    d = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
    a, b, bd = (
        m[0] for m in scenario.model.discrete_matrices(replay_parameters(scenario), x_r[None, :])
    )
    weights = np.sqrt(np.maximum(q, 0)) + 1e-9
    rhs = (np.eye(len(x_r)) - a) @ x_r - bd @ d
    v, *_ = np.linalg.lstsq(weights[:, None] * b, weights * rhs, rcond=None)
    return np.asarray(np.clip(v, scenario.inputs.lower, scenario.inputs.upper), dtype=np.float64)


def _linearise(
    model: LPVModel,
    path: np.ndarray,
    nominal: np.ndarray,
    d: np.ndarray,
    params: dict[str, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LTV prediction model along ``(path, nominal)``: ``x_{k+1} ≈ A_k x_k + B_k v_k + w_k``
    with ``A_k = df/dx`` (symbolic derivatives; for a model without states in its entries
    simply ``A``), ``B_k = B(x_k)`` and ``w_k = f(x_k, v_k) - A_k x_k - B_k v_k``. Holding
    ``A(x)``, ``B(x)`` frozen instead would hide the couplings that sit in state-dependent
    entries (the robot's ``Ts vr sin(e_theta)``)."""
    horizon = path.shape[0]
    a_pts, b_pts, bd_pts = model.discrete_matrices(
        {k: np.full(horizon, v) for k, v in params.items()}, path, horizon
    )
    if not model.state_dependent:
        return a_pts, b_pts, np.einsum("kij,j->ki", bd_pts, d)
    grid = {k: np.full(horizon, v) for k, v in params.items()}
    a = model.jacobian_at(grid, path, nominal, d)
    f = (
        np.einsum("kij,kj->ki", a_pts, path)
        + np.einsum("kij,kj->ki", b_pts, nominal)
        + np.einsum("kij,j->ki", bd_pts, d)
    )
    w = f - np.einsum("kij,kj->ki", a, path) - np.einsum("kij,kj->ki", b_pts, nominal)
    return a, b_pts, w


def replay_parameters(scenario: Scenario) -> dict[str, float]:
    """Exogenous parameters in the replay: the middle of each range (documented)."""
    return {p.name: (p.lower + p.upper) / 2 for p in scenario.model.parameters}


def replay_case(
    scenario: Scenario,
    case: Case,
    detection_delay: float | None = None,
    parameters: dict[str, float] | None = None,
    healthy_cost: float | None = None,
) -> ReplayResult:
    """Simulate ``case`` in closed loop for ``mpc.duration`` seconds (default 4 x max_steps
    samples). ``detection_delay`` (default: the scenario's ``mpc.detection_delay``) is the
    time between the fault onset and the MPC planning with the faulty bounds; meanwhile the
    plant saturates commands planned with the healthy ones. Deterministic."""
    delay = scenario.mpc.detection_delay if detection_delay is None else detection_delay
    model = scenario.model
    ts = model.sample_time
    n, m = model.n_states, model.n_inputs
    spec = scenario.mpc
    q = np.array(spec.Q if spec.Q is not None else np.ones(n), dtype=float)
    r = np.array(spec.R if spec.R is not None else np.full(m, 1e-2), dtype=float)
    settings = MPCSettings(horizon=spec.horizon, q=q, r=r)
    steps = round(spec.duration / ts) if spec.duration else 4 * max(scenario.max_steps, 5)
    params = parameters if parameters is not None else replay_parameters(scenario)
    onset, end = case.window if case.window is not None else (0.0, steps * ts)
    if case.strategy == "none" or case.phase == "after":
        # healthy, or the fault has cleared: the run starts where the analysis does
        onset = end = 0.0
    healthy = (scenario.inputs.lower, scenario.inputs.upper)
    faulty = (case.fault_inputs.lower, case.fault_inputs.upper)
    d = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
    x_ref = scenario.reference
    v_ref = _reference_input(scenario, q)
    mpc = LinearMPC(n, m, settings)
    x = case.initial.center.copy()
    states, inputs, costs, unsolved = [x.copy()], [], [], []
    statuses: Counter[str] = Counter()
    iterations, times = [], []
    plan: StepSolution | None = None
    warnings = []
    for k in range(steps):
        t = k * ts
        in_window = onset <= t < end
        known = onset + delay <= t < end
        v_lo, v_hi = faulty if known else healthy
        if plan is not None:
            path = np.vstack([x, plan.states[:-1]])
            nominal = np.vstack([plan.inputs[1:], plan.inputs[-1:]])
        else:
            path, nominal = np.tile(x, (spec.horizon, 1)), np.tile(v_ref, (spec.horizon, 1))
        a, b, w = _linearise(model, path, nominal, d, params)
        solution = mpc.solve(
            x, a, b, w, x_ref, v_ref, (scenario.states.lower, scenario.states.upper, v_lo, v_hi)
        )
        statuses[solution.status] += 1
        iterations.append(solution.iterations)
        times.append(solution.solve_time)
        if solution.status in ("solved", "solved inaccurate") and np.all(
            np.isfinite(solution.inputs)
        ):
            plan = solution
            command = solution.inputs[0]
        else:
            unsolved.append(k)
            command = plan.inputs[1] if plan is not None and len(plan.inputs) > 1 else v_ref
            plan = None
        act_lo, act_hi = faulty if in_window else healthy
        applied = np.clip(command, act_lo, act_hi)
        cost = float((x - x_ref) @ (q * (x - x_ref)) + (applied - v_ref) @ (r * (applied - v_ref)))
        x = model.step(x, applied, d, params)
        states.append(x.copy())
        inputs.append(applied)
        costs.append(cost)
    states_arr = np.array(states)
    inside = np.all(
        (states_arr >= scenario.target.lower) & (states_arr <= scenario.target.upper), axis=1
    )
    first_step = int(np.ceil(min(onset, steps * ts) / ts))
    entered = next((k for k in range(first_step, steps + 1) if inside[k]), None)
    if unsolved:
        warnings.append(f"OSQP did not solve {len(unsolved)} step(s): {unsolved[:5]}")
    return ReplayResult(
        case=case.name,
        times=np.arange(steps + 1) * ts,
        states=states_arr,
        inputs=np.array(inputs).reshape(steps, m),
        stage_costs=np.array(costs),
        window=(onset, end),
        entered_target_step=entered,
        steps_after_onset=None if entered is None else entered - first_step,
        cost=float(np.sum(costs)),
        healthy_cost=healthy_cost,
        alpha=scenario.alpha,
        statuses=dict(statuses),
        unsolved_steps=tuple(unsolved),
        iterations=np.array(iterations),
        solve_times=np.array(times),
        warnings=tuple(warnings),
    )


def replay_scenario(
    scenario: Scenario, fault: str | None = None, detection_delay: float | None = None
) -> list[ReplayResult]:
    """The healthy run, then each fault (or only ``fault``), with ``J_0`` from the healthy
    run for the cost check."""
    healthy = replay_case(scenario, scenario.cases[0])
    chosen = [c for c in scenario.cases[1:] if fault is None or c.name == fault]
    if fault is not None and not chosen and fault != "healthy":
        raise KeyError(f"no fault {fault!r} in {scenario.name}")
    results = [healthy] if fault in (None, "healthy") else []
    results += [
        replay_case(scenario, c, detection_delay, healthy_cost=healthy.cost) for c in chosen
    ]
    return results
