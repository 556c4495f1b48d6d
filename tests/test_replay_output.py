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
from ftceval.replay.closed_loop import state_violations
from ftceval.replay.mpc import captured_c_stdout
from ftceval.scenario import load_scenario, load_text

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


# the paper's robot with a circular reference (omega_r = 0.5 rad/s): the omega fault matters
CIRCLE = ROBOT.read_text().replace("{value: [1.0, 0.0]}", "{value: [1.0, 0.5]}")


def test_timeline_replay_tracks_then_the_fault_strikes_then_it_recovers() -> None:
    s = load_text(CIRCLE)
    assert s.disturbances.upper[1] == 0.5
    run = replay_case(s, s.case("omega-0.2"), start="timeline", steps=80)
    assert run.window == (2.0, 4.0) and run.clock == 4.0
    at = {t: round(t / 0.1) for t in (2.0, 4.0)}
    np.testing.assert_allclose(run.states[0], s.initial.center)
    assert np.max(np.abs(run.states[at[2.0]])) < 0.05  # tracking when the fault strikes
    window = run.inputs[at[2.0] : at[4.0], 1]
    assert np.all(np.abs(window) <= 0.2 + 1e-12)  # accommodated: inside the faulty bounds
    assert abs(run.states[at[4.0], 2]) > 0.3  # the heading error the fault leaves
    assert run.steps_after_onset is not None and run.steps_after_onset <= 20  # recovery
    assert run.entered_target_step == at[4.0] + run.steps_after_onset


def test_analysis_replay_starts_from_e0_with_the_fault_cleared() -> None:
    s = load_scenario(ROBOT)
    case = s.case("omega-0.01")
    run = replay_case(s, case, start="analysis", steps=10)
    assert run.window is None and run.clock == 0.0
    np.testing.assert_allclose(run.states[0], case.initial.center)
    assert np.max(np.abs(run.inputs[:, 1])) > 0.01  # healthy bounds: the fault has cleared
