"""The forward prover's figures and the bracket of the initial set's centre alone in an
assessment (design §8), on the robot of the paper: its second E0 needs 12 steps from the
centre (a checked witness) and 12 or 13 for the whole box."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ftceval.report.document import capture_steps_document, centre_text, prover_document
from ftceval.scenario import load_scenario
from ftceval.viability.evaluation import assess_case

ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def test_a_budget_that_proves_ten_gives_the_centre_eleven_to_twelve_and_skips_eleven() -> None:
    """With 6,000 boxes the prover excludes N = 6..10 from the centre (N = 10 in about
    4,000 boxes), projects N = 11 far past the budget and skips it; the centre's own
    witness is 12 steps, the box's 13: centre [11, 12], box [11, 13]. The proof sentence
    names the prover of the centre's bound."""
    scenario = load_scenario(ROBOT)
    prover = scenario.analysis.prover.model_copy(update={"max_boxes": 6_000})
    scenario = replace(scenario, analysis=scenario.analysis.model_copy(update={"prover": prover}))
    result = assess_case(scenario, scenario.case("omega-0.01"))
    assert result.verdict == "not_tolerant"
    assert (result.capture.lower, result.capture.upper) == (11, 13)
    steps = capture_steps_document(result)
    assert steps["centre"] == {"lower_bound": 11, "upper_bound": 12}
    figures = prover_document(result)
    assert figures is not None
    by_n = {h["N"]: h for h in figures["horizons"]}
    assert all(by_n[n]["status"] == "proved_impossible" for n in range(6, 11))
    assert all(by_n[n]["point"] == "centre" for n in range(6, 11))
    assert by_n[11]["status"] == "budget_exhausted" and by_n[11]["note"].startswith("skipped")
    assert by_n[11]["boxes"] <= 16  # the projection stops it before the budget is spent
    sentence = centre_text(result)
    assert "[11, 12]" in sentence and "forward branch-and-bound prover" in sentence


def test_the_first_e0_centre_bracket_is_the_case_bracket() -> None:
    """A bracket closed for the box, [3, 3], is the centre's too: no centre search."""
    scenario = load_scenario(ROBOT)
    result = assess_case(scenario, scenario.case("omega-0.2"))
    assert (result.capture.lower, result.capture.upper) == (3, 3)
    assert capture_steps_document(result)["centre"] == {"lower_bound": 3, "upper_bound": 3}
