"""Sweeps on the execution backends (:mod:`ftceval.execution`): the same points and report on
a local process pool as in this process; a point that fails is reported and proves nothing;
the progress bar goes to a terminal's stderr only, never to stdout."""

from __future__ import annotations

import json
import os
import pty
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import ftceval.sweep
from ftceval.cli import app
from ftceval.execution import SERIAL, Backend, Failure, open_runner
from ftceval.report.sweep import sweep_document
from ftceval.scenario import load_text
from ftceval.sweep import SeverityAxis, sweep_map, sweep_severity
from tests.test_input_robustness import terminate_with_workers
from tests.test_sweep import INTEGRATOR

AXIS = SeverityAxis("weak", "u", "upper", 4.0, 0.0)
SWEEP = ["sweep", "--fault", "weak", "--input", "u", "--from", "4", "--to", "0"]


def test_a_process_pool_assesses_the_same_points_as_this_process() -> None:
    scenario = load_text(INTEGRATOR)
    pool = Backend(jobs=2)
    here = sweep_severity(scenario, AXIS, 0.25, backend=SERIAL)
    there = sweep_severity(scenario, AXIS, 0.25, backend=pool)
    assert sweep_document(there, timings=False) == sweep_document(here, timings=False)
    values, steps = [4.0, 3.0, 2.0, 1.0], [2, 5, 10]
    assert sweep_document(
        sweep_map(scenario, AXIS, values, steps, pool), timings=False
    ) == sweep_document(sweep_map(scenario, AXIS, values, steps, SERIAL), timings=False)


def _slow_first(item: int) -> int:
    """Item 0 finishes last; item 3 raises."""
    if item == 0:
        time.sleep(1.0)
    if item == 3:
        raise ArithmeticError("three is not allowed")
    return item * item


def test_pool_results_come_in_item_order_with_the_failure_in_its_place() -> None:
    finished: list[int] = []
    with open_runner(Backend(jobs=2)) as pool:
        results = pool.map(_slow_first, list(range(6)), lambda i, _: finished.append(i))
    assert finished[-1] == 0 and sorted(finished) == list(range(6))  # completion order
    assert results == [0, 1, 4, Failure("ArithmeticError: three is not allowed"), 16, 25]


def _failing_at(monkeypatch: pytest.MonkeyPatch, bad: str) -> None:
    original = ftceval.sweep.assess_case

    def failing(scenario: Any, case: Any) -> Any:
        if case.name.endswith(f"={bad}]"):
            raise FloatingPointError("the LP broke down\nsecond line")
        return original(scenario, case)

    monkeypatch.setattr(ftceval.sweep, "assess_case", failing)


def test_a_failing_point_proves_nothing_and_the_bisection_still_brackets(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _failing_at(monkeypatch, "2")  # the first probe, between 4 and 0
    result = sweep_severity(load_text(INTEGRATOR), AXIS, 0.05)
    failed = [p for p in result.points if p.error is not None]
    assert [p.value for p in failed] == [2.0]
    assert failed[0].verdict == "inconclusive" and failed[0].verdict_at(0) == "inconclusive"
    assert "FloatingPointError: the LP broke down" in str(failed[0].error)
    assert any(note.startswith("2: the assessment failed") for note in result.notes)
    assert result.tolerant_up_to is not None and result.not_tolerant_from is not None
    assert result.tolerant_up_to.value >= 1.9 > result.not_tolerant_from.value  # closed form
    assert result.tolerant_up_to.value - result.not_tolerant_from.value <= 0.05


def test_a_failed_point_is_in_the_report_and_the_exit_code_is_3(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    _failing_at(monkeypatch, "2")
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    command = [SWEEP[0], str(path), *SWEEP[1:], "--points", "3", "--max-steps", "1:6"]
    done = CliRunner().invoke(app, [*command, "-f", "json"])
    assert done.exit_code == 3, done.output
    document = json.loads(done.stdout)
    assert document["verdicts"][1] == ["inconclusive"] * 6  # value 2 of [4, 2, 0]
    assert "the assessment failed" in document["points"][1]["proof"]
    assert "1 point(s) failed" in done.stderr


def _run_with_terminal_stderr(arguments: list[str], env: dict[str, str]) -> tuple[str, str]:
    """stdout (a pipe) and what reached stderr (a pseudo-terminal) of the real CLI."""
    leader, follower = pty.openpty()
    command = [sys.executable, "-m", "ftceval", *arguments]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=follower, env=env)
    os.close(follower)
    seen = b""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        ready, _, _ = select.select([leader], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(leader, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
        elif process.poll() is not None:
            break
    stdout = process.communicate(timeout=60)[0]
    os.close(leader)
    return stdout.decode(), seen.decode(errors="replace")


@pytest.mark.parametrize("ci", [False, True])
def test_the_progress_bar_is_drawn_on_a_terminal_stderr_only_outside_ci(
    tmp_path: Path, ci: bool
) -> None:
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    env = {k: v for k, v in os.environ.items() if k != "CI"} | ({"CI": "true"} if ci else {})
    arguments = [SWEEP[0], str(path), *SWEEP[1:], "--points", "5", "--max-steps", "1:6"]
    stdout, stderr = _run_with_terminal_stderr([*arguments, "-f", "json"], env)
    assert json.loads(stdout)["kind"] == "severity_map"  # the bar never reaches stdout
    assert ("sweeping" in stderr and "/5" in stderr) is not ci, stderr


def test_sigterm_stops_a_sweep_and_its_workers(tmp_path: Path) -> None:
    heater = Path(__file__).resolve().parent.parent / "scenarios" / "pasteurization"
    sweep = ["sweep", str(heater / "heater-10steps.yaml"), "--points", "4", "--max-steps", "1:20"]
    assert terminate_with_workers([*sweep, "-j", "2", "-f", "json"]) == ""
