"""Options shared by several commands and the sweep's options: each bad value is a usage
error (exit 2, nothing on stdout) that names the option, before any computation; the sweep's
values are checked as a scenario's ``sweep:`` block is (:func:`ftceval.sweep.requested_sweep`)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.scenario.schema import SweepSpec
from ftceval.sweep import SweepError, requested_sweep

from .test_sweep import INTEGRATOR

runner = CliRunner()
AXIS = ["--fault", "weak", "--input", "u", "--from", "4", "--to", "0"]


@pytest.fixture
def integrator(tmp_path: Path) -> str:
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    return str(path)


@pytest.mark.parametrize(
    ("command", "message"),
    [
        (["assess", "{file}", "-f", "csv"], "--format must be table, json, junit or markdown"),
        (["replay", "{file}", "-f", "csv"], "--format must be table or json"),
        (["replay", "{file}", "--start", "now"], "--start must be timeline or analysis"),
        (["replay", "{file}", "--plot", "r.txt"], "--plot must end in .png, .svg or .pdf"),
        (["plot", "{file}", "-o", "p.txt"], "--out must end in .png, .svg or .pdf"),
        (["plot", "{file}", "-o", "p.png", "--kind", "x"], "--kind must be sets, replay or all"),
        (["sweep", "{file}", *AXIS, "-f", "junit"], "--format must be table, json or csv"),
        (["sweep", "{file}", *AXIS, "--plot", "s.jpg"], "--plot must end in .png, .svg or .pdf"),
        (["sweep", "{file}", *AXIS, "--kind", "x"], "--kind x: Input should be 'upper', 'lower'"),
        (["sweep", "{file}", *AXIS, "--points", "1"], "--points 1: Input should be greater"),
        (["sweep", "{file}", *AXIS, "--points", "201"], "--points 201: Input should be less"),
        (["sweep", "{file}", *AXIS, "--resolution", "-1"], "--resolution -1.0: Input should be"),
        (["sweep", "{file}", *AXIS[:6], "--to", "inf"], "--to inf: Input should be a finite"),
        (["sweep", "{file}", *AXIS[:6]], "give --fault, --input, --from and --to, or a sweep:"),
        (["sweep", "{file}", *AXIS, "--max-steps", "3"], "--max-steps takes A:B"),
        (["sweep", "{file}", *AXIS, "--max-steps", "5:2"], "--max-steps needs 0 <= A <= B"),
    ],
)
def test_a_bad_option_is_a_usage_error_naming_it(
    integrator: str, tmp_path: Path, command: list[str], message: str
) -> None:
    arguments = [integrator if a == "{file}" else a for a in command]
    result = runner.invoke(app, arguments)
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert result.stdout == ""


def test_the_command_line_sweep_overrides_the_block_field_by_field() -> None:
    block = SweepSpec(fault="weak", input="u", mildest=4, harshest=0, points=5)
    asked = requested_sweep(block, {"harshest": 1.0, "points": None, "kind": "lower"})
    assert asked == block.model_copy(update={"harshest": 1.0, "kind": "lower"})
    assert asked.gap == 3 / 64
    with pytest.raises(SweepError, match="or a sweep: block"):
        requested_sweep(None, {"fault": "weak", "input": "u", "mildest": 1.0})
