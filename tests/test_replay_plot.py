"""Replay (OSQP MPC) and plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import NoReturn

import numpy as np
import pytest
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.plot import plot_replay, plot_sets, save
from ftceval.replay import LinearMPC, MPCSettings, replay_case, replay_scenario
from ftceval.report import replay_document, to_json
from ftceval.report.proofs import proof_text
from ftceval.scenario import load_scenario
from ftceval.viability.evaluation import case_sets

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "scenarios").rglob("*.yaml"))
DOUBLE_INTEGRATOR = ROOT / "scenarios" / "examples" / "double-integrator.yaml"
runner = CliRunner()


def _refuse(name: str) -> NoReturn:
    raise ValueError(f"non-standard JSON constant {name}")


def test_mpc_brings_the_double_integrator_into_its_target() -> None:
    s = load_scenario(DOUBLE_INTEGRATOR)
    result = replay_case(s, s.case("healthy"))
    assert result.entered_target_step is not None and result.entered_target_step <= 8
    assert result.statuses == {"solved": len(result.inputs)}
    assert np.all(result.inputs >= -1 - 1e-9) and np.all(result.inputs <= 1 + 1e-9)
    final = result.states[-1]
    assert np.all(final >= s.target.lower) and np.all(final <= s.target.upper)


def test_fault_saturates_the_plant_and_the_cost_check_compares_with_healthy() -> None:
    s = load_scenario(DOUBLE_INTEGRATOR)
    healthy, weak, *_ = replay_scenario(s)
    assert np.max(np.abs(weak.inputs)) <= 0.1 + 1e-12
    assert weak.healthy_cost == pytest.approx(healthy.cost)
    assert weak.cost_admissible is (weak.cost <= 1.2 * healthy.cost)


def test_an_infeasible_qp_reports_its_solver_status() -> None:
    mpc = LinearMPC(1, 1, MPCSettings(horizon=3, q=np.ones(1), r=np.ones(1)))
    a, b = np.ones((3, 1, 1)), np.ones((3, 1, 1))
    bounds = (np.array([-1.0]), np.array([1.0]), np.array([1.0]), np.array([-1.0]))  # v_lo > v_hi
    solution = mpc.solve(np.zeros(1), a, b, np.zeros((3, 1)), np.zeros(1), np.zeros(1), bounds)
    assert "infeasible" in solution.status


def test_replay_is_deterministic() -> None:
    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    first = replay_case(s, s.case("omega-0.01"))
    second = replay_case(s, s.case("omega-0.01"))
    np.testing.assert_array_equal(first.states, second.states)
    np.testing.assert_array_equal(first.inputs, second.inputs)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_plots_of_every_shipped_scenario_have_the_expected_axes(path: Path, tmp_path: Path) -> None:
    s = load_scenario(path)
    cases = list(s.cases)
    sets = [case_sets(s, c, steps=3) for c in cases]
    figure = plot_sets(s, cases, sets, (0, 1))
    assert len(figure.axes) == len(cases) + 1  # one per case and the colour bar
    assert figure.axes[0].get_xlabel().startswith(s.model.states[0])
    out = tmp_path / "sets.png"
    save(figure, str(out))
    assert out.stat().st_size > 1000
    runs = replay_scenario(s)
    document = json.loads(to_json(replay_document(s, runs)), parse_constant=_refuse)
    assert [r["case"] for r in document["runs"]] == [c.name for c in s.cases]
    figure = plot_replay(s, runs)
    from ftceval.plot.figures import is_tracking_error_model

    rows = s.model.n_states + s.model.n_inputs + (1 if is_tracking_error_model(s) else 0)
    assert len(figure.axes) == rows * len(runs)
    out = tmp_path / "replay.svg"
    save(figure, str(out))
    assert out.stat().st_size > 1000


def test_projection_picks_the_named_dims() -> None:
    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = s.case("omega-0.2")
    figure = plot_sets(s, [case], [case_sets(s, case, steps=1)], (0, 2))
    assert figure.axes[0].get_xlabel() == "ex [m]"
    assert figure.axes[0].get_ylabel() == "eth [rad]"


def test_plot_and_replay_commands(tmp_path: Path) -> None:
    out = tmp_path / "fig.pdf"
    result = runner.invoke(
        app, ["plot", str(DOUBLE_INTEGRATOR), "--out", str(out), "--kind", "all"]
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "fig-sets.pdf").stat().st_size > 0
    assert (tmp_path / "fig-replay.pdf").stat().st_size > 0
    result = runner.invoke(app, ["replay", str(DOUBLE_INTEGRATOR), "--format", "json"])
    assert result.exit_code == 0 and '"entered_target_step": 4' in result.stdout
    assert runner.invoke(app, ["plot", str(DOUBLE_INTEGRATOR), "--out", "x.gif"]).exit_code == 2
    assert (
        runner.invoke(
            app, ["plot", str(DOUBLE_INTEGRATOR), "--out", str(out), "--dims", "0,7"]
        ).exit_code
        == 2
    )
    assert runner.invoke(app, ["replay", str(DOUBLE_INTEGRATOR), "--fault", "nope"]).exit_code == 2


def test_a_checked_replay_witnesses_a_case_left_inconclusive() -> None:
    from dataclasses import replace

    from ftceval.replay.witness import replay_witness, with_replay_witness
    from ftceval.viability import CaptureSteps, assess_case

    s = load_scenario(DOUBLE_INTEGRATOR)
    healthy = assess_case(s, s.case("healthy"))
    stripped = replace(
        healthy,
        verdict="inconclusive",
        capture=CaptureSteps(
            healthy.capture.lower, None, healthy.capture.scanned, healthy.capture.evidence, None
        ),
    )
    upgraded = with_replay_witness(s, stripped)
    assert upgraded.verdict == "tolerant" and "replay" in proof_text(upgraded.reason)
    assert upgraded.capture.upper == 4 and upgraded.capture.witness is not None
    assert replay_witness(s, s.case("actuator-lost")) is None  # never enters the target
    lost = assess_case(s, s.case("actuator-lost"))
    assert with_replay_witness(s, lost) is lost  # not_tolerant stays as proven


def test_detection_delay_plans_with_healthy_bounds_until_the_fault_is_known() -> None:
    s = load_scenario(DOUBLE_INTEGRATOR)
    prompt = replay_case(s, s.case("weak-actuator"), detection_delay=0.0)
    late = replay_case(s, s.case("weak-actuator"), detection_delay=3.0)
    assert np.max(np.abs(late.inputs)) <= 0.1 + 1e-12  # the plant saturates either way
    assert not np.allclose(prompt.inputs, late.inputs)  # planning with other bounds meanwhile


TWO_PARAMETERS = Path(__file__).parent / "replay-scenarios" / "two-parameters.yaml"


def test_replay_witness_holds_every_parameter_in_one_cell() -> None:
    from ftceval.replay.witness import replay_witness

    s = load_scenario(TWO_PARAMETERS)
    witness = replay_witness(s, s.case("healthy"))
    assert witness is not None and set(witness.parameters) == {"g", "k"}
