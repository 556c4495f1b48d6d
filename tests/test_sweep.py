"""Fault-severity sweeps against independent truths: the heater's closed-form capture steps
and monotonicity (design §9)."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from ftceval.report.sweep import point_proof, sweep_csv, sweep_document
from ftceval.scenario import load_text
from ftceval.sweep import SeverityAxis, SweepError, nested, sweep_map, sweep_severity

# x+ = x + u, x0 = 0, target [9.5, 10.5]: k steps need k * u_max >= 9.5, so the smallest
# tolerable upper bound at max_steps = 5 is 1.9 (closed form).
INTEGRATOR = textwrap.dedent(
    """
    name: integrator
    model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}
    constraints:
      states: {lower: [-20], upper: [20]}
      inputs: {lower: [-1], upper: [4]}
    faults:
      - {name: weak, strategy: accommodation, inputs: {u: [-1, 1]}}
    target: {lower: [9.5], upper: [10.5]}
    initial: {point: [0]}
    specification: {max_steps: 5}
    """
)


def test_bisection_brackets_the_closed_form_critical_value_with_proofs_on_both_sides() -> None:
    scenario = load_text(INTEGRATOR)
    result = sweep_severity(scenario, SeverityAxis("weak", "u", "upper", 4.0, 0.0), 0.05)
    assert result.method == "bisection"
    assert result.tolerant_up_to is not None and result.not_tolerant_from is not None
    # truth: tolerant iff u_max >= 1.9
    assert result.tolerant_up_to.value >= 1.9 > result.not_tolerant_from.value
    assert result.tolerant_up_to.value - result.not_tolerant_from.value <= 0.05
    assert "witness" in point_proof(result.tolerant_up_to)
    for p in result.points:  # every proven verdict agrees with the closed form
        if p.verdict != "inconclusive":
            assert (p.verdict == "tolerant") == (5 * p.value >= 9.5 - 1e-9), p
    document = sweep_document(result)
    assert json.loads(json.dumps(document, allow_nan=False))["band"] == list(result.band or ())
    assert sweep_csv(result).count("\n") == len(result.points) + 1


def test_map_derives_every_specification_from_one_bracket() -> None:
    scenario = load_text(INTEGRATOR)
    values = [1.0, 2.0, 4.0]
    result = sweep_map(scenario, SeverityAxis("weak", "u", "upper", 4.0, 1.0), values, [2, 5, 10])
    for value, row in zip(values, result.verdicts, strict=True):
        truth = int(np.ceil(9.5 / value))  # minimum steps, closed form
        for steps, verdict in zip(result.steps, row, strict=True):
            assert verdict == ("tolerant" if steps >= truth else "not_tolerant")


def test_effectiveness_without_zero_in_the_box_falls_back_to_a_grid() -> None:
    text = INTEGRATOR.replace("{lower: [-1], upper: [4]}", "{lower: [1], upper: [4]}")
    text = text.replace("inputs: {u: [-1, 1]}", "inputs: {u: [1, 2]}")
    scenario = load_text(text)
    axis = SeverityAxis("weak", "u", "effectiveness", 1.0, 0.5)
    assert nested(scenario, axis) is not None
    result = sweep_severity(scenario, axis, 0.1, points=3)
    assert result.method == "grid" and len(result.points) == 3
    assert result.tolerant_up_to is None and "no bisection" in result.notes[0]


def test_bad_sweeps_are_refused_with_a_reason() -> None:
    scenario = load_text(INTEGRATOR)
    with pytest.raises(SweepError, match="unknown input"):
        sweep_severity(scenario, SeverityAxis("weak", "v", "upper", 4, 0), 0.1)
    with pytest.raises(SweepError, match="empties the input box"):
        sweep_severity(scenario, SeverityAxis("weak", "u", "upper", 4, -2), 0.1)
    with pytest.raises(SweepError, match="no case"):
        sweep_severity(scenario, SeverityAxis("nope", "u", "upper", 4, 0), 0.1)


def test_sweep_figures_render(tmp_path: Path) -> None:
    from ftceval.plot.sweep import plot_sweep, plot_sweep_map

    scenario = load_text(INTEGRATOR)
    axis = SeverityAxis("weak", "u", "upper", 4.0, 1.0)
    plot_sweep(sweep_severity(scenario, axis, 0.5)).savefig(tmp_path / "s.png")
    plot_sweep_map(sweep_map(scenario, axis, [1.0, 2.0, 4.0], [2, 5])).savefig(tmp_path / "m.png")
    assert (tmp_path / "s.png").stat().st_size > 1000 and (tmp_path / "m.png").stat().st_size > 1000


def test_sweep_command_prints_strict_json_and_refuses_bad_options(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ftceval.cli import app

    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    runner = CliRunner()
    args = ["sweep", str(path), "--fault", "weak", "--input", "u", "--from", "4", "--to", "0"]
    done = runner.invoke(app, [*args, "--resolution", "0.5", "-f", "json"])
    assert done.exit_code == 0, done.output
    document = json.loads(done.stdout, parse_constant=lambda c: pytest.fail(c))
    assert document["kind"] == "severity_sweep" and document["method"] == "bisection"
    bad = runner.invoke(app, [*args, "--kind", "sideways"])
    assert bad.exit_code == 2 and "--kind" in bad.output
    unknown = runner.invoke(app, [*args[:-4], "--fault", "nope", "--from", "4", "--to", "0"])
    assert unknown.exit_code == 2 and "no case" in unknown.output


def test_a_fault_assessed_after_it_clears_cannot_be_swept() -> None:
    text = INTEGRATOR.replace(
        "inputs: {u: [-1, 1]}}", "inputs: {u: [-1, 1]}, phase: after, initial: {point: [0]}}"
    )
    with pytest.raises(SweepError, match="phase: after"):
        sweep_severity(load_text(text), SeverityAxis("weak", "u", "upper", 4.0, 0.0), 0.1)


def test_the_scenario_sweep_block_is_the_default_and_is_validated(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ftceval.cli import app
    from ftceval.scenario import ScenarioError

    block = (
        "sweep: {fault: weak, input: u, kind: upper, mildest: 4, harshest: 0, resolution: 0.5}\n"
    )
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR + block)
    done = CliRunner().invoke(app, ["sweep", str(path), "-f", "json"])
    assert done.exit_code == 0, done.output
    document = json.loads(done.stdout)
    assert document["axis"]["fault"] == "weak" and document["method"] == "bisection"
    assert document["tolerant_up_to"]["value"] >= 1.9 > document["not_tolerant_from"]["value"]
    with pytest.raises(ScenarioError, match=r"sweep\.fault: unknown fault 'nope'"):
        load_text(INTEGRATOR + block.replace("fault: weak", "fault: nope"))
    bare = tmp_path / "bare.yaml"
    bare.write_text(INTEGRATOR)
    missing = CliRunner().invoke(app, ["sweep", str(bare)])
    assert missing.exit_code == 2 and "sweep: block" in missing.output


CSTR = Path(__file__).resolve().parent.parent / "scenarios" / "cstr" / "coolant-faults.yaml"


def test_severities_are_absolute_inputs_translated_by_the_operating_point() -> None:
    """design §9: the CSTR's coolant is in deviations tC = T_c - 300 K; a sweep value is an
    absolute T_c (a bound) or a factor on the absolute T_c, as the file's faults are."""
    from ftceval.scenario import load_scenario
    from ftceval.sweep import severity_case

    scenario = load_scenario(CSTR)
    weak = severity_case(scenario, SeverityAxis("weak-coolant", "tC", "effectiveness", 1, 0), 0.95)
    loaded = scenario.case("weak-coolant")  # effectiveness 0.95 in the file
    assert np.allclose(weak.inputs.lower, loaded.inputs.lower)
    assert np.allclose(weak.inputs.upper, loaded.inputs.upper)
    assert weak.input_offset is not None and loaded.input_offset is not None
    assert np.allclose(weak.input_offset, loaded.input_offset)
    stuck = severity_case(scenario, SeverityAxis("stuck-coolant", "tC", "upper", 330, 300), 300)
    assert (stuck.inputs.lower.tolist(), stuck.inputs.upper.tolist()) == ([0.0], [0.0])
    axis = SeverityAxis("weak-coolant", "tC", "effectiveness", 1, 0)
    assert nested(scenario, axis) is not None  # 0 K is not in [270, 330] K: no bisection
