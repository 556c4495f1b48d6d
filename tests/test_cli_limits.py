"""``--limit NAME=VALUE``: the command line raises (or lowers) a limit of
``analysis.limits`` over the file's value, up to the same hard ceiling."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.scenario import ScenarioError, load_text
from ftceval.scenario.limits import parse_limits

from .shipped import DOUBLE_INTEGRATOR

ROOT = Path(__file__).resolve().parent.parent
DOUBLE = DOUBLE_INTEGRATOR
LONG = DOUBLE.replace("specification: {max_steps: 8}", "specification: {max_steps: 600}")
runner = CliRunner()


def test_a_command_line_limit_accepts_a_file_refused_by_the_default(tmp_path: Path) -> None:
    path = tmp_path / "long.yaml"
    path.write_text(LONG + "analysis: {limits: {work: 100000000}}\n")
    refused = runner.invoke(app, ["check", str(path)])
    assert refused.exit_code == 2 and "beyond the limit of 500" in refused.stdout
    accepted = runner.invoke(app, ["check", str(path), "--limit", "max_steps=600"])
    assert accepted.exit_code == 0, accepted.output


def test_the_command_line_wins_over_the_file_and_may_lower_a_limit() -> None:
    raised = LONG + "analysis: {limits: {max_steps: 600, work: 100000000}}\n"
    assert load_text(raised, "f.yaml").max_steps == 600
    with pytest.raises(ScenarioError, match="beyond the limit of 599"):
        load_text(raised, "f.yaml", limits={"max_steps": 599})


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("nope=3", "unknown limit (limits: parameters, points,"),
        ("max_steps=x", "give NAME=INTEGER"),
        ("grid_points=2000000", "the hard ceiling of grid_points is 1000000"),
        ("max_steps=0", "the hard ceiling of max_steps is 10000"),
    ],
)
def test_a_bad_limit_is_a_usage_error_on_every_command(option: str, message: str) -> None:
    with pytest.raises(ValueError, match="--limit"):
        parse_limits([option])
    file = str(ROOT / "scenarios" / "examples" / "double-integrator.yaml")
    for command in (["check", file], ["assess", file], ["sweep", file]):
        result = runner.invoke(app, [*command, "--limit", option])
        assert result.exit_code == 2 and message in result.stderr, (command, result.output)
        assert result.stdout == ""
