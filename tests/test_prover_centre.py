"""The forward prover's figures and the bracket of the initial set's centre alone in an
assessment (design §8), on the robot of the paper: its second E0 needs 12 steps from the
centre (a checked witness) and 12 or 13 for the whole box."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ftceval.report.document import capture_steps_document, centre_text, prover_document
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability.evaluation import _centre_bracket, _figures, assess_case
from ftceval.viability.prover import ForwardBound, ProverResult
from ftceval.viability.steps import CaptureSteps

ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def test_a_budget_that_proves_ten_gives_the_centre_eleven_to_twelve_and_skips_eleven() -> None:
    """With 2,000 boxes the prover excludes N = 6..10 from the centre (N = 10 in about
    1,700 boxes, its heading domains split), projects N = 11 far past the budget and skips
    it; the centre's own witness is 12 steps, the box's 13: centre [11, 12], box [11, 13].
    The proof sentence names the prover of the centre's bound."""
    scenario = load_scenario(ROBOT)
    prover = scenario.analysis.prover.model_copy(update={"max_boxes": 2_000})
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
    assert centre_text(result) == ""  # nothing to add to the case's own bracket


def test_the_centre_bound_counts_only_the_horizons_proven_at_the_centre() -> None:
    """``_centre_bracket``: N = 0, 1 proven at the centre raise its bound to 2, N = 2
    proven at a corner does not; the centre's own witness (3 steps, searched between 2
    and the set's 5 - 1) lowers the upper end; a bound above the set's witness is a bug."""
    initial = Zonotope(np.zeros(1), np.ones((1, 1)))
    at = {0: initial.center, 1: initial.center, 2: initial.center + 1.0}
    horizons = tuple(ProverResult("proved_impossible", n, start, 1, 0.0) for n, start in at.items())
    scan = ForwardBound(3, 0, 4, horizons)
    asked: list[tuple[int, int]] = []

    def search(first: int, last: int) -> SimpleNamespace:
        asked.append((first, last))
        return SimpleNamespace(steps=3)

    capture = CaptureSteps(3, 5, 3, (), None)
    assert _centre_bracket(initial, capture, scan, (), search) == (2, 3)
    assert asked == [(2, 4)]
    with pytest.raises(AssertionError):
        _centre_bracket(initial, CaptureSteps(3, 1, 3, (), None), scan, (), search)


def test_the_prover_block_is_null_where_the_prover_did_not_run() -> None:
    # the witness probe at the backward bound settled the case: no method, no horizon
    figures = _figures(None, Zonotope(np.zeros(1), np.ones((1, 1))), (3, 3))
    assert prover_document(SimpleNamespace(prover=figures)) is None


def test_the_centre_sentence_credits_the_prover_only_with_its_run_below_the_bound() -> None:
    # N = 6 and N = 8 proven at the centre, N = 7 only at a corner (the basins exclude the
    # centre there): the prover rules out N = 8 from the centre, not N = 6..8
    initial = Zonotope(np.zeros(1), np.ones((1, 1)))
    at = {6: initial.center, 7: initial.center + 1.0, 8: initial.center}
    scan = ForwardBound(
        9, 6, 12, tuple(ProverResult("proved_impossible", n, s, 1, 0.0) for n, s in at.items())
    )
    figures = _figures(scan, initial, (9, 10))
    case = SimpleNamespace(prover=figures, capture=SimpleNamespace(lower=9, upper=12))
    text = centre_text(case)  # type: ignore[arg-type]
    assert "rules out N = 8 from the centre, the basins every smaller k" in text
