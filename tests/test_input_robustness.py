"""Bad input never gets a traceback, small files cannot exhaust the machine, one bad
file loses nothing. The malformed files themselves are in ``tests/malformed`` (checked by
``test_scenario_loading``); these tests cover the behaviour around them."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import ftceval.assess
from ftceval.cli import _json, app
from ftceval.model.expressions import Cost, compile_expression, expression_cost
from ftceval.scenario import ScenarioError, load_text
from ftceval.text import printable

runner = CliRunner()

# one state, one input, healthy case only: assessed in well under a second
TINY = """name: {name}
model: {{states: [x], inputs: [u], A: [[1]], B: [[1]]}}
constraints: {{states: {{lower: [-5], upper: [5]}}, inputs: {{lower: [-1], upper: [1]}}}}
target: {{center: [0], radius: 0.5}}
initial: {{point: [2]}}
specification: {{max_steps: 4}}
"""


def _tiny(folder: Path, name: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(TINY.format(name=name))
    return path


def _cli(*arguments: str, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    """The real CLI in a subprocess (for closed/failing stdout); stderr is captured."""
    command = [sys.executable, "-c", "from ftceval.cli import app; app()", *arguments]
    return subprocess.run(command, stderr=subprocess.PIPE, text=True, timeout=120, **kwargs)


# ------------------------------------------------------------------ one bad file loses nothing
def _crash_on(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    original = ftceval.assess.assess_scenario

    def crashing(scenario: Any) -> Any:
        if scenario.name == name:
            raise ValueError("zonotope center must be finite (no NaN or Inf)\nsecond line")
        return original(scenario)

    monkeypatch.setattr(ftceval.assess, "assess_scenario", crashing)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_an_exception_in_one_file_is_its_error_and_the_others_are_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, jobs: str
) -> None:
    for name in ("a", "b", "c"):
        _tiny(tmp_path, name)
    _crash_on(monkeypatch, "b")  # the pool forks: workers inherit the patch
    result = runner.invoke(app, ["assess", str(tmp_path), "-f", "json", "-j", jobs])
    assert result.exit_code == 3, result.output
    assert "Traceback" not in result.output
    scenarios = json.loads(result.stdout)["scenarios"]
    assert [s["status"] for s in scenarios] == ["ok", "error", "ok"]
    (line,) = scenarios[1]["errors"]
    assert line.startswith(str(tmp_path / "b.yaml") + ": internal error")
    assert "zonotope center must be finite" in line and "\n" not in line
    assert all(s["cases"] for s in (scenarios[0], scenarios[2]))


def test_an_exception_in_check_names_the_file_and_exits_3(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _tiny(tmp_path, "a")

    def broken(*_: Any) -> None:
        raise RecursionError("maximum recursion depth exceeded")

    monkeypatch.setattr("ftceval.scenario.loader.check_model_values", broken)
    result = runner.invoke(app, ["check", str(tmp_path)])
    assert result.exit_code == 3
    assert "Traceback" not in result.output
    assert f"{tmp_path / 'a.yaml'}: internal error" in result.stdout


def test_runtime_warnings_become_report_warnings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = ftceval.assess.assess_scenario

    def noisy(scenario: Any) -> Any:
        np.log(np.zeros(1))  # "divide by zero encountered in log"
        return original(scenario)

    monkeypatch.setattr(ftceval.assess, "assess_scenario", noisy)
    outcome = ftceval.assess.assess_file(_tiny(tmp_path, "a"))
    assert outcome.result is not None
    assert any("numerical warning" in w and "log" in w for w in outcome.result.warnings)


def test_check_of_a_nan_entry_raises_no_numpy_warning() -> None:
    text = TINY.format(name="n").replace("A: [[1]]", "A: [['sqrt(-1)']]")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would fail the test
        with pytest.raises(ScenarioError, match="evaluates to nan"):
            load_text(text, "n.yaml")


def test_a_pole_between_grid_points_gets_no_traceback(tmp_path: Path) -> None:
    text = TINY.format(name="p").replace("A: [[1]]", "A: [['1 + 0.1/(r - 0.45)']]")
    text += "parameters: {r: {range: [0, 1], points: 3}}\n"
    path = tmp_path / "p.yaml"
    path.write_text(text)
    result = runner.invoke(app, ["assess", str(path), "-f", "json"])
    assert result.exit_code in (0, 1, 2, 3), result.output
    assert "Traceback" not in result.output
    json.loads(result.stdout)


# ------------------------------------------------------------------ output targets
def test_an_unwritable_output_is_refused_before_computing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def never(*_: Any, **__: Any) -> None:
        raise AssertionError("computed before checking the output")

    monkeypatch.setattr("ftceval.assess.assess_paths", never)
    path = str(_tiny(tmp_path, "a"))
    for target, message in (
        (tmp_path / "missing" / "r.json", "does not exist"),
        (tmp_path, "is a folder"),
    ):
        result = runner.invoke(app, ["assess", path, "-f", "json", "-o", str(target)])
        assert result.exit_code == 2 and message in result.output, result.output


def test_the_report_file_is_written_atomically_with_the_usual_mode(tmp_path: Path) -> None:
    target = tmp_path / "report.json"
    target.write_text("old")
    target.chmod(0o640)
    result = runner.invoke(
        app, ["assess", str(_tiny(tmp_path, "a")), "-f", "json", "-o", str(target)]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(target.read_text())["summary"]["scenarios"] == 1
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml", "report.json"]


def test_a_closed_stdout_is_an_error_not_a_lost_report(tmp_path: Path) -> None:
    path = str(_tiny(tmp_path, "a"))
    for command in (["check", path], ["assess", path]):
        closed = _cli(
            *command,
            preexec_fn=lambda: os.close(1),
        )
        assert closed.returncode == 2, closed.stderr
        assert "stdout is closed" in closed.stderr and "Traceback" not in closed.stderr


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_full_disk_on_stdout_is_an_error(tmp_path: Path) -> None:
    with open("/dev/full", "w") as full:
        result = _cli("assess", str(_tiny(tmp_path, "a")), "-f", "json", stdout=full)
    assert result.returncode == 2
    assert "No space left" in result.stderr and "Traceback" not in result.stderr


def test_jobs_are_capped_at_the_cpu_count(tmp_path: Path) -> None:
    result = runner.invoke(app, ["assess", str(_tiny(tmp_path, "a")), "-f", "json", "-j", "1000"])
    assert result.exit_code == 0
    assert f"lowered to {os.cpu_count()}" in result.stderr


# ------------------------------------------------------------------ files that are not files
def test_fifos_and_broken_links_are_reported_not_skipped_nor_waited_for(tmp_path: Path) -> None:
    _tiny(tmp_path, "a")
    os.mkfifo(tmp_path / "fifo.yaml")
    (tmp_path / "dangling.yaml").symlink_to(tmp_path / "nowhere.yaml")
    (tmp_path / "loop.yaml").symlink_to(tmp_path / "loop.yaml")
    result = runner.invoke(app, ["check", str(tmp_path)])
    assert result.exit_code == 2
    out = result.stdout
    assert f"{tmp_path / 'fifo.yaml'}:1:1: not a regular file" in out
    assert f"{tmp_path / 'dangling.yaml'}:1:1: cannot read" in out
    assert f"{tmp_path / 'loop.yaml'}:1:1: cannot read" in out


# ------------------------------------------------------------------ signals
def test_sigterm_stops_the_workers(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parent.parent / "scenarios" / "pasteurization"
    for k, source in enumerate(sorted(root.glob("*.yaml"))[:2]):
        (tmp_path / f"{k}.yaml").write_text(source.read_text())
    terminate_with_workers(["assess", str(tmp_path), "-j", "2", "-f", "json"])


def terminate_with_workers(arguments: list[str]) -> str:
    """Run ``ftceval ARGUMENTS``, send SIGTERM once two workers compute, and check: exit
    130, no traceback, every worker gone. Returns what the run printed on stdout."""
    process = subprocess.Popen(
        [sys.executable, "-m", "ftceval", *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 90  # a loaded machine takes a while to start the pool
    while len(_children(process.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1)  # the workers are computing
    children = _children(process.pid)
    assert len(children) >= 2, "the pool did not start"
    process.terminate()
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    time.sleep(0.5)
    assert not [c for c in children if Path(f"/proc/{c}").exists() and _alive(c)]
    return out


def _children(pid: int) -> list[int]:
    tasks = Path(f"/proc/{pid}/task")
    try:
        return [int(c) for t in tasks.iterdir() for c in (t / "children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


# ------------------------------------------------------------------ expressions and output text
def test_repeated_squaring_costs_double_degree_per_definition() -> None:
    costs: dict[str, Cost] = {}
    previous = "x"
    for k in range(8):
        costs[f"d{k}"] = expression_cost(
            compile_expression(f"{previous}*{previous}", {"x", *costs}), costs
        )
        previous = f"d{k}"
    assert [costs[f"d{k}"].degree for k in range(8)] == [2.0 ** (k + 1) for k in range(8)]
    assert expression_cost(compile_expression("sin(x)**3 + pi", {"x"}), {}).degree == 3.0


def test_chained_sums_are_evaluated_in_linear_time() -> None:
    """``d_k = d_{k-1} + d_{k-1}`` has degree 1 (accepted) but its derivative tree, walked
    as a tree, has 2^k paths: only a memoised evaluation finishes."""
    definitions = "".join(f"    d{k}: d{k - 1} + d{k - 1}\n" for k in range(1, 60))
    text = TINY.format(name="chain").replace(
        "model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}",
        "model:\n  states: [x]\n  inputs: [u]\n  definitions:\n    d0: 1e-20*x\n"
        + definitions
        + "  A: [[1]]\n  B: [['1 + d59']]",
    )
    model = load_text(text, "chain.yaml").model
    start = time.perf_counter()
    jacobian = model.jacobian_enclosure(
        (np.array([-1.0]), np.array([1.0])),
        {},
        (np.array([0.5]), np.array([0.5])),
        (np.zeros(0), np.zeros(0)),
    )
    assert time.perf_counter() - start < 5
    exact = 1 + 2.0**59 * 1e-20 * 0.5  # d/dx (x + (1 + 2^59 1e-20 x) u) at u = 0.5
    assert jacobian.lower[0, 0] <= exact <= jacobian.upper[0, 0]
    assert jacobian.upper[0, 0] - jacobian.lower[0, 0] < 1e-9


def test_an_unknown_name_message_lists_at_most_20_names() -> None:
    definitions = "".join(f"    d{k}: '1'\n" for k in range(150))
    text = TINY.format(name="u").replace(
        "model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}",
        "model:\n  states: [x]\n  inputs: [u]\n  definitions:\n"
        + definitions
        + "  A: [[1]]\n  B: [['zz']]",
    )
    with pytest.raises(ScenarioError) as error:
        load_text(text, "u.yaml")
    (problem,) = error.value.problems
    assert "unknown name 'zz'" in problem.message and "and 133 more" in problem.message
    assert len(problem.message) < 400


def test_printable_escapes_every_control_character() -> None:
    assert printable("plain text") == "plain text"
    assert printable("a\nb\x1b[31m\x00\u202e") == "a\\nb\\x1b[31m\\x00\\u202e"
    assert "\n" not in printable("x\r\n\t")


def test_json_has_no_nan() -> None:
    text = _json({"cost": float("nan"), "runs": [float("inf"), 1.5], "ok": True})
    assert json.loads(text) == {"cost": None, "runs": [None, 1.5], "ok": True}


def test_euler_far_past_the_fastest_time_constant_is_a_warning() -> None:
    text = TINY.format(name="e").replace(
        "model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}",
        "model: {time: continuous, discretization: euler, sample_time: 10000, "
        "states: [x], inputs: [u], A: [[-1]], B: [[1]]}",
    )
    (warning,) = load_text(text, "e.yaml").warnings
    assert "e.yaml:2:" in warning and "forward Euler" in warning
    calm = text.replace("sample_time: 10000", "sample_time: 0.5")
    assert load_text(calm, "e.yaml").warnings == ()


def _two_files_one_misbehaving(
    folder: Path, monkeypatch: pytest.MonkeyPatch, name: str, misbehave: Callable[[], None]
) -> None:
    """Scenario files ``a`` and ``name`` in ``folder``; assessing ``name`` first runs
    ``misbehave`` (in the worker process)."""
    for file in ("a", name):
        _tiny(folder, file)
    original = ftceval.assess.assess_scenario

    def patched(scenario: Any) -> Any:
        if scenario.name == name:
            misbehave()
        return original(scenario)

    monkeypatch.setattr(ftceval.assess, "assess_scenario", patched)


def test_a_dead_worker_is_an_internal_error_not_a_lost_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def die() -> None:
        os._exit(9)  # as if killed for using too much memory

    _two_files_one_misbehaving(tmp_path, monkeypatch, "b", die)
    result = runner.invoke(app, ["assess", str(tmp_path), "-f", "json", "-j", "2"])
    assert result.exit_code == 3, result.output
    scenarios = json.loads(result.stdout)["scenarios"]
    assert scenarios[1]["status"] == "error"
    assert "internal error" in scenarios[1]["errors"][0]
    assert "BrokenProcessPool" in scenarios[1]["errors"][0]


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_file_over_the_time_limit_is_an_error_and_the_others_are_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, jobs: str
) -> None:
    _two_files_one_misbehaving(tmp_path, monkeypatch, "slow", lambda: time.sleep(30))
    start = time.perf_counter()
    arguments = ["assess", str(tmp_path), "-f", "json", "-j", jobs, "--time-limit", "1"]
    result = runner.invoke(app, arguments)
    assert time.perf_counter() - start < 20
    assert result.exit_code == 2, result.output
    scenarios = json.loads(result.stdout)["scenarios"]
    assert [s["status"] for s in scenarios] == ["ok", "error"]
    assert scenarios[1]["errors"] == [
        f"{tmp_path / 'slow.yaml'}: time limit of 1 s exceeded (raise it with --time-limit)"
    ]


def test_strict_makes_the_euler_warning_an_error(tmp_path: Path) -> None:
    path = tmp_path / "euler.yaml"
    path.write_text(
        TINY.format(name="e").replace(
            "model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}",
            "model: {time: continuous, discretization: euler, sample_time: 10000, "
            "states: [x], inputs: [u], A: [[-1]], B: [[1]]}",
        )
    )
    assert runner.invoke(app, ["check", str(path)]).exit_code == 0
    strict = runner.invoke(app, ["check", "--strict", str(path)])
    assert strict.exit_code == 2
    assert f"{path}:2:" in strict.stdout and "forward Euler" in strict.stdout
    assert "warning:" not in strict.stdout
    result = runner.invoke(app, ["assess", "--strict", "-f", "json", str(path)])
    assert result.exit_code == 2
    assert json.loads(result.stdout)["scenarios"][0]["status"] == "error"
