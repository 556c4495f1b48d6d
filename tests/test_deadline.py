"""The per-case time limit (design §1): a case that runs out of time is ``inconclusive`` with
reason "time limit" and the bounds proven before the stop, and never contradicts the verdict
of a run without a limit."""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ftceval import deadline
from ftceval.cli import app
from ftceval.report.proofs import proof_text
from ftceval.scenario import load_text
from ftceval.scenario.limits import with_case_time_limit
from ftceval.sets.lp import solve_lp
from ftceval.viability import evaluation
from ftceval.viability.evaluation import CaseResult, assess_scenario

from .shipped import DOUBLE_INTEGRATOR

runner = CliRunner()

# a 6-state chain that never converges (tolerance 0, constrained sets): minutes without a limit
LONG = """
name: long
model:
  states: [x1, x2, x3, x4, x5, x6]
  inputs: [u]
  A: [[1, 0.1, 0, 0, 0, 0], [0, 1, 0.1, 0, 0, 0], [0, 0, 1, 0.1, 0, 0],
      [0, 0, 0, 1, 0.1, 0], [0, 0, 0, 0, 1, 0.1], [0, 0, 0, 0, 0, 1]]
  B: [[0], [0], [0], [0], [0], [0.1]]
constraints:
  states: {lower: [-1, -1, -1, -1, -1, -1], upper: [1, 1, 1, 1, 1, 1]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - {name: weak, strategy: accommodation, inputs: {u: [-0.5, 0.5]}}
target: {center: [0, 0, 0, 0, 0, 0], radius: 0.1}
initial: {center: [0, 0, 0, 0, 0, 0], radius: 0.5}
specification: {max_steps: 20}
analysis: {sets: constrained, max_iterations: 10000, tolerance: 0, time_limit: TIME}
"""


def test_check_raises_only_after_the_deadline_and_carries_the_last_note() -> None:
    deadline.check()  # no deadline: nothing happens
    assert deadline.remaining() is None
    with deadline.limit(0.05):
        deadline.check()
        deadline.note("proven so far")
        time.sleep(0.06)
        with pytest.raises(deadline.DeadlineExceeded) as stop:
            deadline.check()
    assert stop.value.seconds == 0.05 and stop.value.progress == "proven so far"
    deadline.check()  # the limit is gone with its block
    assert deadline.remaining() is None


def test_an_inner_limit_never_extends_an_outer_one() -> None:
    with deadline.limit(0.05), deadline.limit(100):
        left = deadline.remaining()
        assert left is not None and left <= 0.05
    with deadline.limit(100), deadline.limit(0.05):
        left = deadline.remaining()
        assert left is not None and left <= 0.05


def test_solve_lp_stops_at_a_passed_deadline() -> None:
    assert solve_lp([1.0], bounds=[(0, 1)]).success  # no deadline
    with deadline.limit(0.01):
        time.sleep(0.02)
        with pytest.raises(deadline.DeadlineExceeded):
            solve_lp([1.0], bounds=[(0, 1)])


def test_a_long_case_finishes_quickly_as_inconclusive_with_reason_time_limit() -> None:
    scenario = load_text(LONG.replace("TIME", "1"), "long.yaml")
    began = time.perf_counter()
    result = assess_scenario(scenario)
    assert time.perf_counter() - began < 120  # two cases of 1 s; loose: shared CI machines
    for case in result.cases:
        assert case.verdict == "inconclusive" and case.timed_out
        assert proof_text(case.reason).startswith("Time limit of 1 s per case reached")


def test_case_time_limit_option_gives_parseable_json_with_the_reason(tmp_path: Path) -> None:
    path = tmp_path / "long.yaml"
    path.write_text(LONG.replace("time_limit: TIME", "max_capture_steps: 40"))
    began = time.perf_counter()
    result = runner.invoke(app, ["assess", str(path), "-f", "json", "--case-time-limit", "1"])
    assert time.perf_counter() - began < 120
    cases = json.loads(result.stdout)["scenarios"][0]["cases"]
    assert [c["verdict"] for c in cases] == ["inconclusive", "inconclusive"]
    assert all("Time limit of 1 s per case" in c["proof"] for c in cases)
    assert all(c["capture_steps"]["lower_bound_kind"] != "never" for c in cases)


FAST = load_text(DOUBLE_INTEGRATOR, "double-integrator.yaml")


@functools.cache
def _unlimited() -> dict[str, CaseResult]:
    return {c.case: c for c in assess_scenario(FAST).cases}


@settings(max_examples=6, deadline=None)
@given(seconds=st.floats(0.001, 0.5))
def test_a_time_limit_never_changes_a_proven_verdict_nor_overstates_a_bound(
    seconds: float,
) -> None:
    """Whatever the limit, each case is the unlimited verdict or ``inconclusive`` (reason
    "time limit"), and its proven lower bound is at most the unlimited one."""
    for case in assess_scenario(with_case_time_limit(FAST, seconds)).cases:
        full = _unlimited()[case.case]
        if not case.timed_out:
            assert (case.verdict, case.capture.lower) == (full.verdict, full.capture.lower)
            continue
        assert case.verdict == "inconclusive" and case.capture.upper is None
        if case.capture.lower is not None and full.capture.lower is not None:
            assert case.capture.lower <= full.capture.lower
        if case.capture.lower is None and case.capture.evidence:  # every scanned k ruled out
            assert full.capture.lower is None or full.capture.lower > case.capture.scanned


def test_a_stop_during_the_witness_search_keeps_the_proven_lower_bound(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The witness search outlives the deadline: the basin scan's bound is still reported."""

    def stall(*args: object, **kwargs: object) -> None:
        time.sleep(deadline.remaining() or 0.0)
        deadline.check()

    monkeypatch.setattr(evaluation, "shortest_witness", stall)
    for case in assess_scenario(with_case_time_limit(FAST, 1.5)).cases:
        full = _unlimited()[case.case]
        if full.capture.lower is None:  # scan exhausted: no witness search to stall
            continue
        assert (case.verdict, case.timed_out) == ("inconclusive", True)
        assert case.capture.lower == full.capture.lower and case.capture.upper is None
        assert f"proven so far: at least {full.capture.lower} steps" in proof_text(case.reason)


SLOW_WITNESS = """
name: slow-witness
model: {states: [x, y], inputs: [u], A: [[1, 0], [0, 1]], B: [[1 + x*y], [1 + x*y]]}
constraints: {states: {lower: [-1, -1], upper: [1, 1]}, inputs: {lower: [-1], upper: [1]}}
target: {center: [0, 0], radius: 0.1}
initial: {center: [0, 0], radius: 0.5}
specification: {max_steps: 500}
"""


def test_a_long_nonlinear_witness_search_stops_at_the_case_time_limit(tmp_path: Path) -> None:
    path = tmp_path / "slow.yaml"
    path.write_text(SLOW_WITNESS)
    arguments = ["assess", str(path), "-f", "json", "--case-time-limit", "2", "--time-limit", "8"]
    result = runner.invoke(app, arguments)
    (case,) = json.loads(result.stdout)["scenarios"][0]["cases"]
    assert case["verdict"] == "inconclusive" and "Time limit of 2 s" in case["proof"]
