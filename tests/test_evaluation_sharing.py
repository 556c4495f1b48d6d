"""The backward analysis shared by the cases of a scenario with the same system (design
§4: the kernel and the capture basins depend on the system, the target and the viable set
only), on the robot of the paper: its two faults are assessed after they cleared, under the
healthy input bounds, from two initial sets."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ftceval import deadline
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import basin, evaluation
from ftceval.viability.backward import backward_operator
from ftceval.viability.basin import SharedBasins, iter_capture_basins

ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def _same(first: Zonotope | None, second: Zonotope | None) -> bool:
    if first is None or second is None:
        return first is second
    return bool(
        np.array_equal(first.center, second.center)
        and np.array_equal(first.generators, second.generators)
    )


def _robot_scan(steps: int) -> basin.BasinScan[Zonotope]:
    scenario = load_scenario(ROBOT)
    system = evaluation.case_system(scenario, scenario.case("healthy"))
    operator = backward_operator(system, evaluation.settings_for(scenario))
    return iter_capture_basins(operator, scenario.target.zonotope(), system.state_zonotope(), steps)


def test_shared_basins_are_the_scan_s_basins_in_any_interleaving() -> None:
    scan = _robot_scan(3)
    fresh = list(scan)
    shared = SharedBasins(scan)
    early = iter(shared)
    head = [next(early), next(early)]  # C_0, C_1 built by the first iteration
    whole = list(shared)  # the second reuses them and builds C_2, C_3
    tail = list(early)  # the first goes on with the basins the second built
    assert len(whole) == len(fresh) == 4
    assert all(_same(a, b) for a, b in zip(whole, fresh, strict=True))
    assert all(_same(a, b) for a, b in zip(head + tail, fresh, strict=True))
    assert all(a is b for a, b in zip(head + tail, whole, strict=True))


def test_shared_basins_interrupted_by_the_time_limit_build_on_when_asked_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A step stopped by the deadline closes the scan's generator: the next iteration must
    still yield every basin (a shortened sequence would read as "every k ruled out")."""
    scan = _robot_scan(3)
    fresh = list(scan)
    checks = iter(range(100))

    def stop_at_the_second_step() -> None:
        if next(checks) == 1:
            raise deadline.DeadlineExceeded(1.0)

    monkeypatch.setattr(basin.deadline, "check", stop_at_the_second_step)
    shared = SharedBasins(scan)
    with pytest.raises(deadline.DeadlineExceeded):
        list(shared)
    again = list(shared)
    assert len(again) == len(fresh)
    assert all(_same(a, b) for a, b in zip(again, fresh, strict=True))


def test_the_backward_analysis_is_shared_only_by_systems_with_the_same_bounds() -> None:
    scenario = load_scenario(ROBOT)
    settings = evaluation.settings_for(scenario)
    healthy = evaluation.case_system(scenario, scenario.case("healthy"))
    cleared = evaluation.case_system(scenario, scenario.case("omega-0.01"))
    stuck = replace(
        cleared, inputs=(cleared.inputs[0], np.array([3.0, 0.2]))
    )  # the fault still active
    cache: evaluation.BackwardCache = {}
    first = evaluation._backward(scenario, healthy, settings, cache)
    assert evaluation._backward(scenario, cleared, settings, cache) is first
    assert evaluation._backward(scenario, stuck, settings, cache) is not first
    assert evaluation._backward(scenario, healthy, settings, None) is not first


def test_the_robot_s_cases_build_one_operator_and_keep_their_brackets(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scenario = load_scenario(ROBOT)
    built: list[object] = []
    original = evaluation.backward_operator

    def counted(system: object, settings: object) -> object:
        built.append(system)
        return original(system, settings)  # type: ignore[arg-type]

    monkeypatch.setattr(evaluation, "backward_operator", counted)
    result = evaluation.assess_scenario(scenario)
    assert len(built) == 1  # healthy, omega-0.2 (its copy) and omega-0.01 share one system
    brackets = {c.case: (c.capture.lower, c.capture.upper, c.verdict) for c in result.cases}
    assert brackets == {
        "healthy": (3, 3, "tolerant"),
        "omega-0.2": (3, 3, "tolerant"),
        "omega-0.01": (10, 13, "not_tolerant"),
    }
    alone = evaluation.assess_case(scenario, scenario.case("omega-0.01"))
    assert _figures(alone) == _figures(result.cases[2])


def _figures(result: evaluation.CaseResult) -> tuple[object, ...]:
    """What a case proved, without its timings."""
    prover = result.prover
    assert prover is not None
    horizons = [(h.steps, h.status, h.boxes, h.centre) for h in prover.horizons]
    return result.capture.evidence, horizons, prover.centre_lower, prover.centre_upper


def test_the_time_limit_during_the_centre_search_keeps_the_verdict(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The centre's search runs after the verdict: a time limit that passes during it
    leaves the centre the set's bracket (its witness brings the centre in too)."""
    original = evaluation.shortest_witness

    def out_of_time_at_the_centre(systems, initial, *args, **kwargs):  # type: ignore[no-untyped-def]
        if initial.n_generators == 0:
            raise deadline.DeadlineExceeded(1.0)
        return original(systems, initial, *args, **kwargs)

    monkeypatch.setattr(evaluation, "shortest_witness", out_of_time_at_the_centre)
    scenario = load_scenario(ROBOT)
    result = evaluation.assess_case(scenario, scenario.case("omega-0.01"))
    assert not result.timed_out and result.verdict == "not_tolerant"
    assert (result.capture.lower, result.capture.upper) == (10, 13)
    assert result.prover is not None
    assert (result.prover.centre_lower, result.prover.centre_upper) == (10, 13)
