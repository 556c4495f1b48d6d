"""``ftceval assess``: formats, exit codes, batch behaviour, golden verdicts."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from ftceval.cli import app

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
runner = CliRunner()

# verdicts and bounds of every shipped case (not floats): the tool's golden results, one
# case a row: scenario, case, verdict, lower and upper bound of capture_steps (- for none)
GOLDEN_TABLE = """
double-integrator                      healthy         tolerant       4   4
double-integrator                      weak-actuator   not_tolerant  11  11
double-integrator                      half-effective  tolerant       6   6
double-integrator                      actuator-lost   not_tolerant   -   -
# singular A (a delay state): assessed once the loader accepts it with sets: constrained
delay                                  healthy         tolerant       5   5
delay                                  weak-actuator   not_tolerant  12  12
delay                                  actuator-lost   not_tolerant   -   -
pasteurization-heater-10-steps         healthy         tolerant       3   3
pasteurization-heater-10-steps         P-max-500       not_tolerant  16  16
pasteurization-heater-10-steps         P-max-1000      tolerant       6   6
pasteurization-heater-5-steps          healthy         tolerant       3   3
pasteurization-heater-5-steps          P-max-500       not_tolerant  16  16
pasteurization-heater-5-steps          P-max-1000      not_tolerant   6   6
pasteurization-heater-10-steps-frozen  healthy         tolerant       4   4
pasteurization-heater-10-steps-frozen  P-max-500       not_tolerant   -   -
pasteurization-heater-10-steps-frozen  P-max-1000      not_tolerant   -   -
robot-omega-faults                     healthy         tolerant       3   3
robot-omega-faults                     omega-0.2       tolerant       3   3
robot-omega-faults                     omega-0.01      not_tolerant  10  13
# the forward prover raises the backward lower bounds (6, 9, 38 and 10, 15, 36) and
# proves every N up to the scan cap impossible for stuck-coolant and motor-lost
cstr-coolant-faults                    healthy         tolerant      12  13
cstr-coolant-faults                    weak-coolant    tolerant      17  19
cstr-coolant-faults                    stuck-coolant   not_tolerant  50   -
pendulum-motor-faults                  healthy         tolerant      11  11
pendulum-motor-faults                  half-torque     tolerant      16  17
pendulum-motor-faults                  motor-lost      not_tolerant  60   -
"""


def golden(table: str) -> dict[tuple[str, str], tuple[str, int | None, int | None]]:
    """The rows of ``table`` by (scenario, case); ``#`` lines are comments."""
    rows = [line.split() for line in table.splitlines() if line.strip()]
    return {
        (scenario, case): (verdict, *(None if b == "-" else int(b) for b in (lower, upper)))
        for scenario, case, verdict, lower, upper in (r for r in rows if r[0] != "#")
    }


GOLDEN = golden(GOLDEN_TABLE)


@pytest.fixture(scope="module")
def shipped() -> dict[str, Any]:
    result = runner.invoke(app, ["assess", str(SCENARIOS), "--format", "json", "--jobs", "2"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)  # type: ignore[no-any-return]


def test_shipped_scenarios_meet_their_golden_verdicts(shipped: dict[str, Any]) -> None:
    found = {}
    for scenario in shipped["scenarios"]:
        assert scenario["status"] == "ok", scenario["errors"]
        for case in scenario["cases"]:
            steps = case["capture_steps"]
            found[(scenario["name"], case["case"])] = (
                case["verdict"],
                steps["lower_bound"],
                steps["upper_bound"],
            )
            assert case["as_expected"] in (True, None)
            lower, upper = steps["lower_bound"], steps["upper_bound"]
            assert lower is None or upper is None or lower <= upper
    assert found == GOLDEN


def test_json_document_has_the_documented_shape(shipped: dict[str, Any]) -> None:
    assert shipped["tool"] == "ftceval" and "version" in shipped
    assert set(shipped["summary"]) >= {
        "scenarios",
        "cases",
        "tolerant",
        "not_tolerant",
        "inconclusive",
        "errors",
        "unexpected",
    }
    case = shipped["scenarios"][0]["cases"][0]
    assert set(case) >= {
        "case",
        "strategy",
        "semantics",
        "kernel",
        "reference_achievable",
        "capture_steps",
        "max_steps",
        "verdict",
        "proof",
        "expected",
        "as_expected",
        "seconds",
    }
    assert set(case["kernel"]) >= {"empty", "iterations", "stop"}
    frozen = next(s for s in shipped["scenarios"] if s["name"].endswith("frozen"))
    assert len(frozen["cases"][1]["grid"]) == 26


def _small_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "batch"
    (folder / "sub").mkdir(parents=True)
    shutil.copy(SCENARIOS / "examples" / "double-integrator.yaml", folder / "a.yaml")
    shutil.copy(SCENARIOS / "pasteurization" / "heater-5steps.yaml", folder / "sub" / "b.yml")
    return folder


def _without_timings(text: str) -> dict[str, Any]:
    document = json.loads(text)
    for scenario in document["scenarios"]:
        for case in scenario["cases"]:
            case["seconds"] = 0
    return document  # type: ignore[no-any-return]


def test_jobs_2_gives_the_same_json_as_jobs_1(tmp_path: Path) -> None:
    folder = _small_folder(tmp_path)
    one = runner.invoke(app, ["assess", str(folder), "-f", "json", "-j", "1"])
    two = runner.invoke(app, ["assess", str(folder), "-f", "json", "-j", "2"])
    assert one.exit_code == two.exit_code == 0
    assert _without_timings(one.stdout) == _without_timings(two.stdout)


def test_a_folder_mixing_valid_and_invalid_files_reports_both_and_exits_2(tmp_path: Path) -> None:
    folder = _small_folder(tmp_path)
    (folder / "broken.yaml").write_text("name: x\nmodel: [\n")
    result = runner.invoke(app, ["assess", str(folder), "-f", "json"])
    assert result.exit_code == 2
    document = json.loads(result.stdout)
    statuses = {Path(s["file"]).name: s["status"] for s in document["scenarios"]}
    assert statuses == {"a.yaml": "ok", "broken.yaml": "error", "b.yml": "ok"}
    broken = next(s for s in document["scenarios"] if s["status"] == "error")
    assert broken["errors"][0].startswith(str(folder / "broken.yaml") + ":")
    assert document["summary"]["errors"] == 1


def test_a_failed_expectation_exits_1_and_is_a_junit_failure(tmp_path: Path) -> None:
    text = (SCENARIOS / "examples" / "double-integrator.yaml").read_text()
    path = tmp_path / "wrong.yaml"
    path.write_text(text.replace("healthy: {expect: tolerant}", "healthy: {expect: not_tolerant}"))
    assert runner.invoke(app, ["assess", str(path)]).exit_code == 1
    result = runner.invoke(app, ["assess", str(path), "-f", "junit"])
    assert result.exit_code == 1
    root = ET.fromstring(result.stdout)
    cases = root.findall(".//testcase")
    assert len(cases) == 4
    failures = [c for c in cases if c.find("failure") is not None]
    assert [c.get("name") for c in failures] == ["healthy"]
    props = {p.get("name"): p.get("value") for p in failures[0].iter("property")}
    assert props["verdict"] == "tolerant" and props["lower_bound"] == "4"


def test_junit_reports_an_invalid_file_as_an_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("")
    result = runner.invoke(app, ["assess", str(path), "-f", "junit"])
    assert result.exit_code == 2
    suite = ET.fromstring(result.stdout).find("testsuite")
    assert suite is not None and suite.get("errors") == "1"


def test_fail_on_turns_a_verdict_into_exit_1() -> None:
    path = SCENARIOS / "examples" / "double-integrator.yaml"
    assert runner.invoke(app, ["assess", str(path)]).exit_code == 0
    assert runner.invoke(app, ["assess", str(path), "--fail-on", "not_tolerant"]).exit_code == 1
    assert runner.invoke(app, ["assess", str(path), "--fail-on", "inconclusive"]).exit_code == 0


def test_table_format_and_output_file(tmp_path: Path) -> None:
    path = SCENARIOS / "examples" / "double-integrator.yaml"
    result = runner.invoke(app, ["assess", str(path)])
    assert "weak-actuator" in result.stdout and "not_tolerant" in result.stdout
    out = tmp_path / "report.json"
    result = runner.invoke(app, ["assess", str(path), "-f", "json", "-o", str(out)])
    assert result.exit_code == 0 and json.loads(out.read_text())["summary"]["cases"] == 4


@pytest.mark.parametrize(
    "arguments",
    [["--format", "xml"], ["--fail-on", "tolerant"], ["--jobs", "0"]],
)
def test_usage_errors_exit_2(arguments: list[str]) -> None:
    path = SCENARIOS / "examples" / "double-integrator.yaml"
    assert runner.invoke(app, ["assess", str(path), *arguments]).exit_code == 2


def test_missing_path_exits_2() -> None:
    result = runner.invoke(app, ["assess", "/no/such/scenarios"])
    assert result.exit_code == 2 and "no such file" in result.output


def test_readme_reproduction_table_matches_the_assessment(shipped: dict[str, Any]) -> None:
    from ftceval.report import to_markdown

    paper = {
        "pasteurization-heater-10-steps",
        "pasteurization-heater-5-steps",
        "robot-omega-faults",
    }
    order = ["heater-10steps.yaml", "heater-5steps.yaml", "omega-faults.yaml"]
    chosen = [s for s in shipped["scenarios"] if s["name"] in paper]
    chosen.sort(key=lambda s: order.index(Path(s["file"]).name))
    expected = to_markdown({"scenarios": chosen})
    readme = (ROOT / "README.md").read_text()
    start = readme.index("<!-- reproduction-table:start -->\n") + len(
        "<!-- reproduction-table:start -->\n"
    )
    end = readme.index("<!-- reproduction-table:end -->")
    assert readme[start:end] == expected, (
        "run `make reproduce` and paste build/reproduction/results.md"
    )
