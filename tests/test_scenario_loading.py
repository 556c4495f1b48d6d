"""Scenario files: every malformed file gets its located message and exit code 2, the shipped
scenarios are valid and satisfy the published JSON Schema."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import pytest
import yaml
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.scenario import ScenarioError, ScenarioSpec, load_scenario, load_text
from ftceval.scenario.schema import schema_text, shipped_schema

ROOT = Path(__file__).resolve().parent.parent
MALFORMED = sorted((ROOT / "tests" / "malformed").glob("*.yaml"))
SHIPPED = sorted((ROOT / "scenarios").rglob("*.yaml"))
runner = CliRunner()


def _expectation(path: Path) -> tuple[str, str]:
    match = re.match(r"# expect: (\d+:\d+): (.*)", path.read_text().splitlines()[0])
    assert match, f"{path.name} lacks its '# expect: LINE:COL: message' line"
    return match.group(1), match.group(2)


@pytest.mark.parametrize("path", MALFORMED, ids=[p.stem for p in MALFORMED])
def test_malformed_file_gets_its_located_message_and_exit_2(path: Path) -> None:
    position, message = _expectation(path)
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [line for line in result.output.splitlines() if line.startswith(str(path))]
    assert any(line.startswith(f"{path}:{position}:") and message in line for line in lines), (
        result.output
    )


def test_the_malformed_corpus_covers_every_required_mistake() -> None:
    names = {p.stem for p in MALFORMED}
    required = {
        "unknown-key",
        "wrong-shape",
        "bad-expression",
        "nan",
        "inf",
        "inverted-bounds",
        "unknown-fault-input",
        "yaml-syntax",
        "duplicate-key",
        "python-tag",
        "alias-bomb",
        "empty",
        "singular-a",
    }
    # one regression file per finding
    required |= {
        "control-characters-in-name",
        "definitions-150-deep",
        "definitions-1500-sin",
        "definitions-repeated-squaring",
        "division-by-zero",
        "expression-400-digits",
        "huge-b",
        "huge-bound",
        "integer-5000-digits",
        "key-named-float",
        "key-named-list-float",
        "key-named-str",
        "limit-cell-refinement",
        "limit-cells",
        "limit-definitions-count",
        "limit-duration",
        "limit-grid-points",
        "limit-horizon",
        "limit-input-pieces",
        "limit-max-capture-steps",
        "limit-max-steps",
        "limit-parameters",
        "limit-points",
        "limit-witness-starts",
        "literal-400-digits",
        "nesting-2000",
        "newline-in-parameter-name",
        "pole-at-grid-point",
        "quasi-lpv-zoh",
        "sqrt-negative",
        "tag-bad-bool",
        "tag-bad-float",
        "tag-bad-int",
    }
    assert required <= names


def test_python_tag_is_never_constructed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = f"name: !!python/object/apply:os.system ['touch {marker}']\n"
    with pytest.raises(ScenarioError, match="unsupported YAML tag"):
        load_text(text)
    assert not marker.exists()


def test_all_errors_of_a_file_are_reported_at_once() -> None:
    text = (ROOT / "tests" / "malformed" / "inverted-bounds.yaml").read_text()
    text = text.replace("initial: {point: [0.5, 0]}", "initial: {point: [0.5]}")
    with pytest.raises(ScenarioError) as error:
        load_text(text, "f.yaml")
    messages = [p.message for p in error.value.problems]
    assert any("exceeds" in m for m in messages) and any("2 entries" in m for m in messages)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_are_valid_and_satisfy_the_schema(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.cases[0].name == "healthy"
    schema = json.loads((ROOT / "scenarios" / "ftceval.schema.json").read_text())
    jsonschema.validate(yaml.safe_load(path.read_text()), schema)


def test_published_schema_is_current() -> None:
    """The package data is the schema of the code, and scenarios/ holds the same file."""
    shipped = shipped_schema()
    assert json.loads(shipped) == ScenarioSpec.model_json_schema(), "run: make schema"
    assert shipped == schema_text()
    assert (ROOT / "scenarios" / "ftceval.schema.json").read_text() == shipped, "make schema"


def test_check_command_on_the_shipped_folder_exits_0() -> None:
    result = runner.invoke(app, ["check", str(ROOT / "scenarios")])
    assert result.exit_code == 0, result.output


def test_check_command_on_a_mixed_folder_exits_2(tmp_path: Path) -> None:
    (tmp_path / "good.yaml").write_text((SHIPPED[0]).read_text())
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bad.yml").write_text("name: [\n")
    result = runner.invoke(app, ["check", str(tmp_path)])
    assert result.exit_code == 2
    assert "bad.yml:" in result.output


def test_check_command_on_a_missing_path_is_a_usage_error() -> None:
    result = runner.invoke(app, ["check", "/no/such/file.yaml"])
    assert result.exit_code == 2
    assert "no such file" in result.output


def test_fault_strategies_become_effective_input_bounds() -> None:
    s = load_scenario(ROOT / "scenarios" / "examples" / "double-integrator.yaml")
    weak, half, lost = (s.case(n) for n in ("weak-actuator", "half-effective", "actuator-lost"))
    assert (weak.inputs.lower[0], weak.inputs.upper[0]) == (-0.1, 0.1)
    assert (half.inputs.lower[0], half.inputs.upper[0], half.gain[0]) == (-0.5, 0.5, 0.5)
    assert (lost.inputs.lower[0], lost.inputs.upper[0], lost.gain[0]) == (0.0, 0.0, 0.0)


def test_phase_after_uses_the_healthy_bounds_from_the_fault_initial_set() -> None:
    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = s.case("omega-0.2")
    assert case.inputs.upper[1] == pytest.approx(6.2832)
    assert case.fault_inputs.upper[1] == pytest.approx(0.2)
    assert case.initial.center == pytest.approx([0.52, -0.19, -0.59])
