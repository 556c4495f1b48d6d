"""What kind of proof the lower end of ``capture_steps`` is (the JSON ``lower_bound_kind``):
``"reach"`` where the LTI scan stopped on a checked witness of the reach LP without building
the basin, and ``"never"`` where a certificate proves that no trajectory keeps X for some
``k`` steps (Definition 2.2's monotone part: no capture at that ``k`` or any later one), on
both LTI paths that find one: the forward reach of zonotope basins (``"states"``) and the
horizon LP of constrained basins."""

from __future__ import annotations

import textwrap

import pytest

from ftceval.report.document import _found_kind, capture_steps_document, steps_text
from ftceval.scenario import load_text
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import ViabilitySettings, backward_operator, iter_capture_basins
from ftceval.viability.evaluation import assess_case, assess_scenario
from ftceval.viability.steps import capture_lower_bound, combine
from tests.shipped import DOUBLE_INTEGRATOR
from tests.test_semantics import UNSTABLE as GROWING
from tests.test_viability_reach import _bench_problem

# test_semantics' x+ = 2 x + u with |u| <= 0.1 and X = [-1, 1]: from 0.5, x_1 >= 0.9 and
# x_2 >= 1.7 leaves X, so no trajectory keeps X for 2 steps; x_0 and x_1 miss the target
UNSTABLE = (
    textwrap.dedent(GROWING)
    .replace("{lower: [-10], upper: [10]}", "{lower: [-1], upper: [1]}")
    .replace("{lower: [-1], upper: [1]}\ntarget", "{lower: [-0.1], upper: [0.1]}\ntarget")
    .replace("target: {lower: [5], upper: [6]}", "target: {center: [0], radius: 0.05}")
    .replace("initial: {point: [3]}", "initial: {point: [0.5]}")
)


@pytest.mark.parametrize("sets", ["zonotope", "constrained"])
def test_viability_lost_within_the_scan_is_never_capturable(sets: str) -> None:
    scenario = load_text(UNSTABLE + f"analysis: {{sets: {sets}}}\n")
    result = assess_case(scenario, scenario.case("healthy"))
    assert result.verdict == "not_tolerant"
    assert result.capture.lower is None and result.capture.viability_lost
    steps = capture_steps_document(result)
    assert steps["lower_bound_kind"] == "never" and steps["never"] is True
    assert steps["proven_lower_bound"] is None
    assert steps_text(steps) == "[never, -]"


def test_a_scan_that_only_misses_the_target_stays_scan_exhausted() -> None:
    # x+ = x / 2 + 1/2 from 0.9 tends to 1: it keeps X forever and never meets the target
    text = UNSTABLE.replace("A: [[2]]", "A: [[0.5]]").replace(
        "inputs: {lower: [-0.1], upper: [0.1]}", "inputs: {lower: [0.5], upper: [0.5]}"
    )
    scenario = load_text(text.replace("initial: {point: [0.5]}", "initial: {point: [0.9]}"))
    result = assess_case(scenario, scenario.case("healthy"))
    assert result.verdict == "not_tolerant" and not result.capture.viability_lost
    assert capture_steps_document(result)["lower_bound_kind"] == "scan_exhausted"


def test_a_reach_witness_stop_is_a_reach_bound() -> None:
    scenario = load_text(DOUBLE_INTEGRATOR)
    cases = {c.case: c for c in assess_scenario(scenario).cases}
    weak = cases["weak-actuator"]
    assert weak.capture.evidence[-1] == "witness"  # C_11 was not built
    steps = capture_steps_document(weak)
    assert (steps["lower_bound_kind"], steps["proven_lower_bound"]) == ("reach", 11)
    assert steps["upper_bound"] == 11
    lost = capture_steps_document(cases["actuator-lost"])
    assert lost["lower_bound_kind"] == "scan_exhausted" and lost["never"] is False


def test_the_horizon_certificate_of_lost_viability_marks_the_scan() -> None:
    """n = 32 of the reach benchmark (X binds): every reach set meets X, and at k = 33 the
    horizon LP's certificate proves that no trajectory keeps X for 33 steps."""
    system, target, x0 = _bench_problem(32)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    states = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    lower = capture_lower_bound(
        iter_capture_basins(operator, target, states, 40), Zonotope.point(x0)
    )
    assert lower.value is None and lower.viability_lost
    assert combine(lower, None).viability_lost


def test_the_kind_of_a_found_bound_names_what_raised_or_stopped_the_scan() -> None:
    assert _found_kind(("outside", "farkas", "witness")) == "reach"
    assert _found_kind(("outside", "forward", "unknown")) == "forward"
    assert _found_kind(("farkas", "inside")) == "basin"
    assert _found_kind(("witness", "forward", "unknown")) == "forward"
