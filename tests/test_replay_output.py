"""``ftceval replay``: stdout is only the report, JSON is strict, divergence is a status."""

from __future__ import annotations

import ctypes
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.replay import LinearMPC, MPCSettings, replay_case, replay_scenario
from ftceval.replay.closed_loop import _linearise, replay_parameters, state_violations
from ftceval.replay.mpc import captured_c_stdout
from ftceval.scenario import ScenarioError, load_scenario, load_text

ROOT = Path(__file__).resolve().parent.parent
ROBOT = ROOT / "scenarios" / "robot" / "omega-faults.yaml"
runner = CliRunner()

# an unstable plant that loses its only actuator: the closed loop must diverge
DIVERGING = Path(__file__).parent / "replay-scenarios" / "unstable-lost.yaml"


def _no_constants(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name}")


def strict_json(text: str) -> Any:
    """``json.loads`` that refuses NaN, Infinity and -Infinity."""
    return json.loads(text, parse_constant=_no_constants)


def test_strict_json_refuses_nan() -> None:
    with pytest.raises(ValueError, match="NaN"):
        strict_json('{"healthy_cost": NaN}')


def test_diverging_replay_prints_only_strict_json_and_plots(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    figure = tmp_path / "diverged.png"
    result = runner.invoke(
        app, ["replay", str(DIVERGING), "-f", "json", "--plot", str(figure)], catch_exceptions=False
    )
    leaked = capfd.readouterr()
    assert result.exit_code == 0
    assert leaked.out == ""  # nothing printed at the C level (OSQP) either
    assert "Warning" not in leaked.err
    document = strict_json(result.stdout)
    healthy, lost = document["runs"]
    assert healthy["status"] == "completed" and healthy["cost"] is not None
    assert lost["status"] == "diverged" and lost["diverged_step"] is not None
    assert lost["cost"] is None and lost["cost_admissible"] is False and lost["cost_note"]
    assert lost["constraint_violations"][0]["state"] == "x"
    assert any("diverged" in w for w in lost["warnings"])
    assert all(abs(v) < 1e3 for v in lost["final_state"])
    assert figure.stat().st_size > 1000


def test_replay_json_of_a_shipped_scenario_is_strict_and_shares_the_horizon() -> None:
    result = runner.invoke(app, ["replay", str(ROBOT), "-f", "json", "--fault", "omega-0.01"])
    assert result.exit_code == 0, result.output
    healthy, fault = strict_json(result.stdout)["runs"]
    assert (healthy["case"], healthy["window"], fault["case"]) == ("healthy", None, "omega-0.01")
    assert fault["window"] == [8.0, 12.0] and fault["clock_start"] == 12.0
    assert fault["deadline"] == pytest.approx(12.5)
    assert fault["healthy_cost"] == healthy["cost"]  # J_0 over the same horizon as J_f


def test_non_finite_qp_data_never_reaches_osqp(capfd: pytest.CaptureFixture[str]) -> None:
    mpc = LinearMPC(1, 1, MPCSettings(horizon=3, q=np.ones(1), r=np.ones(1)))
    a, b = np.ones((3, 1, 1)), np.ones((3, 1, 1))
    bounds = (np.array([-1.0]), np.array([1.0]), np.array([-1.0]), np.array([1.0]))
    x0 = np.array([np.inf])
    solution = mpc.solve(x0, a, b, np.zeros((3, 1)), np.zeros(1), np.zeros(1), bounds)
    assert solution.status.startswith("invalid data")
    assert np.all(np.isnan(solution.inputs))
    assert capfd.readouterr().out == ""


def test_c_level_prints_are_captured_not_shown(capfd: pytest.CaptureFixture[str]) -> None:
    libc = ctypes.CDLL(None)
    with captured_c_stdout() as printed:
        libc.printf(b"ERROR in osqp_update_data_vec: Problem data validation.\n")
    assert printed == ["ERROR in osqp_update_data_vec: Problem data validation.\n"]
    print("after")  # Python's stdout is back
    assert capfd.readouterr().out == "after\n"


def test_numpy_warnings_of_a_replay_go_into_its_warnings(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    s = load_scenario(DIVERGING)
    plant = type(s.model)
    step = plant.step

    def noisy_step(self: Any, *args: Any, **kwargs: Any) -> Any:
        np.log(np.zeros(1))  # RuntimeWarning: divide by zero encountered in log
        return step(self, *args, **kwargs)

    monkeypatch.setattr(plant, "step", noisy_step)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning escaping the replay fails the test
        healthy, lost = replay_scenario(s)
    expected = f"RuntimeWarning: divide by zero encountered in log (x{len(healthy.inputs)})"
    assert expected in healthy.warnings
    assert lost.status == "diverged"


def test_state_violations_name_the_worst_value_and_its_bound() -> None:
    states = np.array([[0.0, 0.0], [1.5, 0.0], [2.5, -3.0], [0.0, 0.0]])
    (first, second) = state_violations(states, np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    assert (first.index, first.steps, first.worst, first.bound) == (0, (1, 2), 2.5, 1.0)
    assert (second.index, second.steps, second.worst, second.bound) == (1, (2,), -3.0, -1.0)
    assert state_violations(states, np.full(2, -5.0), np.full(2, 5.0)) == ()


def test_timeline_replay_tracks_then_each_fault_strikes_then_it_recovers() -> None:
    s = load_scenario(ROBOT)  # mpc.disturbance: a circle, omega_r = -0.5 rad/s
    for name, (onset, end), bound in (
        ("omega-0.2", (2.0, 4.0), 0.2),
        ("omega-0.01", (8.0, 12.0), 0.01),
    ):
        run = replay_case(s, s.case(name), start="timeline")
        assert run.window == (onset, end) and run.clock == end
        assert run.disturbance_source == "mpc.disturbance"
        np.testing.assert_allclose(run.disturbances, np.tile([1.0, -0.5], (len(run.inputs), 1)))
        at = {t: round(t / 0.1) for t in (onset, end)}
        np.testing.assert_allclose(run.states[0], s.initial.center)
        assert np.max(np.abs(run.states[at[onset]])) < 0.05  # tracking when the fault strikes
        window = run.inputs[at[onset] : at[end], 1]
        assert np.all(np.abs(window) <= bound + 1e-12)  # accommodated: inside the faulty bounds
        assert abs(run.states[at[end], 2]) > 0.5  # the heading error the fault leaves
        assert run.status == "completed" and run.violations == ()
        assert run.steps_after_onset is not None and run.steps_after_onset <= 40  # recovery
        assert run.entered_target_step == at[end] + run.steps_after_onset
        assert np.max(np.abs(run.states[-1])) < 0.05  # and stays recovered


def test_the_replay_profile_never_reaches_the_assessment_or_the_analysis_replay() -> None:
    s = load_scenario(ROBOT)
    assert s.disturbances.upper[1] == 0.0  # the straight reference the assessment uses
    run = replay_case(s, s.case("omega-0.2"), start="analysis", steps=5)
    assert run.disturbance_source == "assessment"
    np.testing.assert_array_equal(run.disturbances, np.tile([1.0, 0.0], (5, 1)))


def test_a_piecewise_replay_disturbance_switches_at_its_times() -> None:
    text = ROBOT.read_text().replace(
        "disturbance: [{at: 0, value: [1.0, -0.5]}]",
        "disturbance: [{at: 0, value: [1.0, 0.0]}, {at: 1.0, value: [1.0, -0.5]}]",
    )
    s = load_text(text)
    run = replay_case(s, s.case("healthy"), start="timeline", steps=20)
    assert run.disturbances[:10, 1].tolist() == [0.0] * 10
    assert run.disturbances[10:, 1].tolist() == [-0.5] * 10
    assert np.max(np.abs(run.states[-1])) < 0.05  # tracks the turn too


@pytest.mark.parametrize(
    ("profile", "message"),
    [
        ("[{at: 0, value: [1.0]}]", "must have 2 entries"),
        ("[{at: 1, value: [1.0, 0.0]}]", "first piece must start at 0 s"),
        ("[{at: 0, value: [1, 0]}, {at: 0, value: [1, 1]}]", "increasing times"),
    ],
)
def test_a_bad_replay_disturbance_is_a_located_error(profile: str, message: str) -> None:
    text = ROBOT.read_text().replace("[{at: 0, value: [1.0, -0.5]}]", profile)
    with pytest.raises(ScenarioError) as error:
        load_text(text)
    assert any(message in str(p) and "mpc" in str(p) for p in error.value.problems)


def test_replay_reports_say_when_the_disturbance_is_not_the_assessments() -> None:
    result = runner.invoke(app, ["replay", str(ROBOT), "-f", "json", "--fault", "omega-0.2"])
    assert result.exit_code == 0, result.output
    for run in strict_json(result.stdout)["runs"]:
        assert run["disturbance"]["source"] == "mpc.disturbance"
        assert run["disturbance"]["values"] == [[0.0, [1.0, -0.5]]]
        assert "not the assessment's [1, 0]" in run["disturbance"]["note"]
    analysis = runner.invoke(app, ["replay", str(ROBOT), "-f", "json", "--start", "analysis"])
    for run in strict_json(analysis.stdout)["runs"]:
        assert run["disturbance"] == {
            "source": "assessment",
            "values": [[0.0, [1.0, 0.0]]],
            "note": None,
        }


def test_analysis_replay_starts_from_e0_with_the_fault_cleared() -> None:
    s = load_scenario(ROBOT)
    case = s.case("omega-0.01")
    run = replay_case(s, case, start="analysis", steps=10)
    assert run.window is None and run.clock == 0.0
    np.testing.assert_allclose(run.states[0], case.initial.center)
    assert np.max(np.abs(run.inputs[:, 1])) > 0.01  # healthy bounds: the fault has cleared


PLANTS_AS_F = [
    ROOT / "scenarios" / "cstr" / "coolant-faults.yaml",
    ROOT / "scenarios" / "pendulum" / "motor-faults.yaml",
]


@pytest.mark.parametrize("path", [ROBOT, *PLANTS_AS_F], ids=lambda p: p.parent.name)
def test_the_linearised_model_is_exact_at_its_linearisation_points(path: Path) -> None:
    s = load_scenario(path)
    rng = np.random.default_rng(7)
    lo, hi = s.states.lower, s.states.upper
    x = lo + (hi - lo) * rng.uniform(0.3, 0.7, size=(4, s.model.n_states))
    u = s.inputs.lower + (s.inputs.upper - s.inputs.lower) * rng.uniform(size=(4, s.model.n_inputs))
    d = np.tile((s.disturbances.lower + s.disturbances.upper) / 2, (4, 1))
    params = replay_parameters(s)
    a, b, w = _linearise(s.model, x, u, d, params)
    grid = {k: np.full(4, v) for k, v in params.items()}
    expected = s.model.step_batch(grid, x, u, d)
    predicted = np.einsum("kij,kj->ki", a, x) + np.einsum("kij,kj->ki", b, u) + w
    np.testing.assert_allclose(predicted, expected, rtol=1e-12, atol=1e-12)
    # and its derivatives are the step's: a small move is predicted to first order
    step = 1e-6 * (hi - lo)
    moved = s.model.step_batch(grid, x + step, u, d)
    np.testing.assert_allclose(moved - expected, np.einsum("kij,j->ki", a, step), atol=1e-9)


@pytest.mark.parametrize("path", PLANTS_AS_F, ids=lambda p: p.parent.name)
def test_plants_written_as_f_are_replayed_into_their_target(path: Path) -> None:
    s = load_scenario(path)
    assert type(s.model).__name__ == "DynamicsModel"
    healthy = replay_case(s, s.case("healthy"))
    assert healthy.status == "completed" and healthy.violations == ()
    assert healthy.steps_after_onset is not None and healthy.steps_after_onset <= s.max_steps
    assert healthy.statuses == {"solved": len(healthy.inputs)}
