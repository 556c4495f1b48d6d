"""``--prover-max-boxes`` / ``--prover-max-seconds``: the command line sets the forward
prover's budget (design §8) over every file's ``analysis.prover``, within the same bounds,
through the library (:class:`ftceval.assess.AssessOptions`), and the report says so."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.scenario import ScenarioError, load_text
from ftceval.scenario.limits import ProverOverride, with_prover_budget

from .shipped import DOUBLE_INTEGRATOR
from .test_dynamics_loader import REST, scenario_text

runner = CliRunner()
# a nonlinear pendulum whose weak case the prover settles at N = 18 with 4 boxes (found)
PENDULUM = scenario_text(rest="\n".join(line for line in REST.split("\n") if "stuck" not in line))


def file_accepts(name: str, value: float) -> bool:
    """Whether a scenario file may hold ``analysis.prover.<name>: value``."""
    try:
        load_text(DOUBLE_INTEGRATOR + f"analysis: {{prover: {{{name}: {value!r}}}}}\n", "f.yaml")
    except ScenarioError:
        return False
    return True


def override_accepts(name: str, value: float) -> bool:
    try:
        ProverOverride(**{name: value})  # type: ignore[arg-type]
    except ValueError:
        return False
    return True


@settings(max_examples=40, deadline=None)
@given(
    st.one_of(
        st.tuples(st.just("max_boxes"), st.integers(-5, 10_000_005)),
        st.tuples(st.just("max_seconds"), st.floats(-1.0, 3601.0)),
        st.tuples(st.just("max_seconds"), st.sampled_from([0.0, 1e-9, 3600.0, 3600.5])),
    )
)
def test_the_override_accepts_exactly_the_values_a_file_may_hold(
    field: tuple[str, float],
) -> None:
    name, value = field
    assert override_accepts(name, value) == file_accepts(name, value)


def test_the_budget_replaces_the_files_and_notes_it() -> None:
    scenario = load_text(DOUBLE_INTEGRATOR, "f.yaml")
    assert with_prover_budget(scenario, ProverOverride()) is scenario
    changed = with_prover_budget(scenario, ProverOverride(max_boxes=7))
    prover = changed.analysis.prover
    assert (prover.max_boxes, prover.max_seconds) == (7, scenario.analysis.prover.max_seconds)
    assert changed.warnings[-1] == (
        "analysis.prover overridden on the command line: max_boxes 200000 -> 7"
    )
    assert changed.analysis.model_copy(update={"prover": scenario.analysis.prover}) == (
        scenario.analysis
    )
    disabled = load_text(DOUBLE_INTEGRATOR + "analysis: {prover: {enabled: false}}\n", "f.yaml")
    note = with_prover_budget(disabled, ProverOverride(max_seconds=2.5)).warnings[-1]
    assert "max_seconds 10.0 -> 2.5 (no effect: the file disables the prover" in note


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--prover-max-boxes", "0"], "--prover-max-boxes 0: Input should be greater than or"),
        (["--prover-max-boxes", "10000001"], "--prover-max-boxes 10000001: Input should be less"),
        (["--prover-max-seconds", "0"], "--prover-max-seconds 0.0: Input should be greater"),
        (["--prover-max-seconds", "nan"], "--prover-max-seconds nan: Input should be a finite"),
        (["--prover-max-seconds", "inf"], "--prover-max-seconds inf: Input should be a finite"),
        (["--prover-max-seconds", "3601"], "--prover-max-seconds 3601.0: Input should be less"),
        (["--prover-max-boxes", "many"], "Invalid value for '--prover-max-boxes'"),
    ],
)
def test_a_bad_budget_is_a_usage_error(options: list[str], message: str) -> None:
    result = runner.invoke(app, ["assess", "no-such-file.yaml", *options])
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert result.stdout == ""


def test_assess_runs_the_prover_on_the_given_budget_and_says_so(tmp_path: Path) -> None:
    path = tmp_path / "pendulum.yaml"
    path.write_text(PENDULUM + "analysis: {prover: {max_seconds: 60}}\n")
    options = ["--prover-max-boxes", "1", "--prover-max-seconds", "30"]
    result = runner.invoke(app, ["assess", str(path), "--format", "json", *options])
    assert result.exit_code == 0, result.output
    (scenario,) = json.loads(result.stdout)["scenarios"]
    assert scenario["warnings"] == [
        "analysis.prover overridden on the command line: "
        "max_boxes 200000 -> 1, max_seconds 60.0 -> 30.0"
    ]
    weak = next(case for case in scenario["cases"] if case["case"] == "weak")
    # the file's budget finds a sequence at N = 18 after 4 boxes; one box cannot
    assert any("N=18: budget_exhausted (1 boxes" in note for note in weak["warnings"])
    steps = weak["capture_steps"]  # a budget moves the bracket, never past the 18 proven above
    assert steps["lower_bound"] <= 18 <= steps["upper_bound"]
