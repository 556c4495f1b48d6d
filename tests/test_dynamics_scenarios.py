"""Ground truth of the shipped ``dynamics`` scenarios (scenarios/cstr, scenarios/pendulum),
independent of the viability pipeline:

- upper side (``tolerant``): a saturated linear feedback, simulated on the scenario's own
  model (:meth:`DynamicsModel.step`), gives an input sequence inside the case's effective
  bounds whose trajectory stays in X and enters the target within ``max_steps``;
- lower side (``not_tolerant``): the faulty input box is a single point, so the trajectory
  is unique; it is simulated in arb ball arithmetic (the evaluator of tests/test_plant.py,
  not ftceval's) and, at every step ``k <= max_steps``, the state is proven outside the
  target or some earlier state proven outside X.

The ``expect`` fields of the files rest on these tests (and only where they hold).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ftceval.model import DynamicsModel
from ftceval.scenario import load_scenario
from ftceval.scenario.scenario import Case, Scenario

from .test_plant import arb, arb_step

ROOT = Path(__file__).resolve().parents[1]
CSTR = ROOT / "scenarios" / "cstr" / "coolant-faults.yaml"
PENDULUM = ROOT / "scenarios" / "pendulum" / "motor-faults.yaml"

Feedback = Callable[[np.ndarray], np.ndarray]
# saturated linear feedback in deviation variables (gains found by hand, see the module doc)
FEEDBACK: dict[Path, Feedback] = {
    CSTR: lambda x: np.array([-10.0 * x[1] - 100.0 * x[0]]),
    PENDULUM: lambda x: np.array([-0.08 * x[0] - 0.006 * x[1]]),
}
# first step in the target of the feedback witness, per case (the upper bound it proves)
WITNESS_STEPS = {
    (CSTR, "healthy"): 29,
    (CSTR, "weak-coolant"): 34,
    (PENDULUM, "healthy"): 28,
    (PENDULUM, "half-torque"): 28,
}


def feedback_witness(scenario: Scenario, case: Case, law: Feedback) -> tuple[int, np.ndarray]:
    """The first step at which the saturated feedback brings the initial point into the
    target with every state strictly inside X, and the inputs used; ``(-1, ...)`` if never
    within ``max_steps``."""
    x = scenario.initial.center
    d = scenario.disturbances.center
    inputs = []
    for k in range(case.max_steps + 1):
        if not scenario.states.contains(x, 1e-9):
            return -1, np.array(inputs)
        if scenario.target.contains(x, 1e-9):
            return k, np.array(inputs)
        u = np.clip(law(x), case.inputs.lower, case.inputs.upper)
        inputs.append(u)
        x = scenario.model.step(x, u, d)
    return -1, np.array(inputs)


@pytest.mark.parametrize(("path", "name"), sorted(WITNESS_STEPS, key=lambda k: (str(k[0]), k[1])))
def test_a_saturated_feedback_witnesses_the_tolerant_cases(path: Path, name: str) -> None:
    scenario = load_scenario(path)
    assert isinstance(scenario.model, DynamicsModel)
    case = scenario.case(name)
    assert case.expect == "tolerant"
    steps, inputs = feedback_witness(scenario, case, FEEDBACK[path])
    assert steps == WITNESS_STEPS[(path, name)] <= case.max_steps
    assert np.all(inputs >= case.inputs.lower) and np.all(inputs <= case.inputs.upper)


def _outside(ball: list, box_lower: np.ndarray, box_upper: np.ndarray) -> bool:
    """Some coordinate is certainly outside the box (arb)."""
    return any(
        v < arb(float(lo)) or v > arb(float(hi))
        for v, lo, hi in zip(ball, box_lower, box_upper, strict=True)
    )


def never_captured(scenario: Scenario, case: Case) -> bool:
    """For a point input box: at every step ``k <= max_steps`` the unique (arb) trajectory
    is proven outside the target, or it has been proven outside X before."""
    assert np.array_equal(case.inputs.lower, case.inputs.upper)
    step = scenario.model.step_map
    u = case.inputs.lower
    d = scenario.disturbances.center
    state = [arb(float(v)) for v in scenario.initial.center]
    left_x = False
    for _ in range(case.max_steps + 1):
        left_x = left_x or _outside(state, scenario.states.lower, scenario.states.upper)
        if not left_x and not _outside(state, scenario.target.lower, scenario.target.upper):
            return False
        if left_x:
            return True  # capture through X is impossible from here on
        state = arb_step(step, [*state, *u, *d], {})
    return True


@pytest.mark.parametrize(("path", "name"), [(CSTR, "stuck-coolant"), (PENDULUM, "motor-lost")])
def test_the_unique_faulty_trajectory_is_proven_never_captured(path: Path, name: str) -> None:
    scenario = load_scenario(path)
    case = scenario.case(name)
    assert case.expect == "not_tolerant"
    assert never_captured(scenario, case)


def test_the_arb_trajectory_check_accepts_a_captured_trajectory() -> None:
    """The lower-side check can fail: with the coolant stuck at the value the feedback would
    need at the target (0 deviation) *and* the initial state at the operating point, the
    trajectory starts in the target."""
    scenario = load_scenario(CSTR)
    case = scenario.case("stuck-coolant")
    at_target = replace(scenario, initial=scenario.target)
    assert not never_captured(at_target, case)


def test_the_arb_step_agrees_with_the_float_step() -> None:
    scenario = load_scenario(PENDULUM)
    z = np.array([0.1, -0.3, 0.004])
    exact = [float(v.mid()) for v in arb_step(scenario.model.step_map, z, {})]
    np.testing.assert_allclose(scenario.model.step(z[:2], z[2:], np.zeros(0)), exact, rtol=1e-14)


def test_a_witness_where_the_prover_excluded_one_fails_loudly_not_as_not_tolerant(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The witness search starts from the prover's bound, so the horizons the prover alone
    excludes get a cross-check when that decides a ``not_tolerant``: a (planted) prover that
    excludes every N up to 50 on the pendulum's healthy case, whose truth is 11, makes the
    assessment fail with an AssertionError (an internal error) from
    ``evaluation._guard_forward_exclusions``, never ``not_tolerant``."""
    from ftceval.viability import assess_case, evaluation
    from ftceval.viability.steps import LowerBound

    def overreaching(*args: object, **_: object) -> tuple[LowerBound, dict[int, object], None]:
        lower = args[3]
        assert isinstance(lower, LowerBound)
        return LowerBound(51, lower.evidence, lower.scanned), {}, None

    monkeypatch.setattr(evaluation, "_forward", overreaching)
    scenario = load_scenario(ROOT / "scenarios" / "pendulum" / "motor-faults.yaml")
    with pytest.raises(AssertionError, match="forward prover excluded"):
        assess_case(scenario, scenario.case("healthy"))
