"""The witness searches of one case share their outcomes (``shortest_witness``'s ``log``):
the centre's bracket after a ``centre_first`` scan of the set repeats none of its point
searches, and keeps the bracket it had without the log (design §8: the robot's second E0,
centre [10, 12], box [10, 13])."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import steps, witness
from ftceval.viability.evaluation import assess_case, case_system
from ftceval.viability.steps import SearchLog, _logged_witness, shortest_witness

ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def test_the_robot_s_centre_bracket_repeats_no_search_of_the_set_scan(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    searched: Counter[tuple[bool, int]] = Counter()
    original = steps.find_witness

    def counted(system, initial, k, *args, **kwargs):  # type: ignore[no-untyped-def]
        searched[(initial.n_generators == 0, k)] += 1
        return original(system, initial, k, *args, **kwargs)

    monkeypatch.setattr(steps, "find_witness", counted)
    scenario = load_scenario(ROBOT)
    result = assess_case(scenario, scenario.case("omega-0.01"))
    assert (result.capture.lower, result.capture.upper) == (10, 13)
    assert result.prover is not None
    assert (result.prover.centre_lower, result.prover.centre_upper) == (10, 12)
    assert searched[(True, 12)] == 1  # the centre's witness, found once by the set's scan
    assert max(searched.values()) == 1


def test_the_set_s_search_repeats_no_slsqp_run_of_its_centre(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A set and its centre optimise the same trajectory: after the centre's search at a
    ``k``, the set's search there runs SLSQP only from guesses the centre did not try."""
    runs: Counter[bytes] = Counter()
    original = witness.minimize

    def counted(objective, guess, *args, **kwargs):  # type: ignore[no-untyped-def]
        runs[np.asarray(guess).tobytes()] += 1
        return original(objective, guess, *args, **kwargs)

    monkeypatch.setattr(witness, "minimize", counted)
    scenario = load_scenario(ROBOT)
    result = assess_case(scenario, scenario.case("omega-0.01"))
    assert (result.capture.lower, result.capture.upper) == (10, 13)
    assert max(runs.values()) == 1


def test_a_logged_outcome_is_reused_and_a_new_start_is_searched(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scenario = load_scenario(ROBOT)
    system = case_system(scenario, scenario.case("healthy"))
    start = Zonotope.point(np.array([0.52, -0.19, -0.59]))
    target = scenario.target
    log = SearchLog()
    found = shortest_witness([system], start, target, 3, 3, 1e-6, log=log)
    assert found is not None and found.steps == 3
    asked: list[int] = []
    monkeypatch.setattr(steps, "find_witness", lambda *a, **k: asked.append(a[2]))
    assert shortest_witness([system], start, target, 3, 3, 1e-6, log=log) is found
    assert _logged_witness(log, 0, system, start, 3, target, 1e-6, 4, ()) is found
    assert asked == []
    other = Zonotope.point(np.array([0.5, -0.19, -0.59]))
    assert shortest_witness([system], other, target, 3, 3, 1e-6, log=log) is None
    assert asked == [3]  # another start is searched (here: stubbed to find nothing)
