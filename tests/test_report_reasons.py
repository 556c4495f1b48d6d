"""Results as data: every kind of :data:`~ftceval.viability.reasons.Reason` renders in the
table, Markdown, JSON and JUnit reports from the one structure, and the JSON states which
prover decided."""

from __future__ import annotations

import io
import json
import typing
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from rich.console import Console

from ftceval.assess import FileOutcome
from ftceval.report import render_table, to_document, to_json, to_junit
from ftceval.report.document import proven_lower_bound
from ftceval.report.markdown import to_markdown
from ftceval.report.proofs import KINDS, decided_by, proof_text, reason_document
from ftceval.sets import Zonotope
from ftceval.viability import reasons as r
from ftceval.viability.evaluation import CaseResult, ScenarioResult, ruled_out_by
from ftceval.viability.kernel import KernelResult
from ftceval.viability.steps import CaptureSteps
from ftceval.viability.witness import Witness

POINT = r.Context(initial_set=False)
SET = r.Context(initial_set=True, scheduling=("rho",), enclosures="accepted", feedback=True)
WITNESS = Witness(
    3, (Zonotope.point([0.0, 0.0]),), (np.zeros((3, 1)),), {"rho": 0.5}, np.zeros((4, 2)),
    "LP", "checked exactly",
)  # fmt: skip
NO_CAPTURE = r.NoCapture(SET, 5, 8, 8, ("basin",) * 6 + ("forward",) * 2)
F1, F2 = (r.Parameter("F", 1.0, "l/s"),), (r.Parameter("F", 2.0, "l/s"),)
OUTSIDE = CaptureSteps(None, None, 0, ("outside_states",), None)
GRID = r.FrozenGrid(
    (
        r.PointVerdict(
            F1, "tolerant", CaptureSteps(3, 3, 3, (), None), r.Witnessed(POINT, 5, WITNESS)
        ),
        r.PointVerdict(F2, "not_tolerant", OUTSIDE, r.OutsideStates(POINT)),
    )
)

EXAMPLES: dict[type, tuple[r.Reason, r.VerdictName, str, list[str]]] = {
    r.OutsideStates: (r.OutsideStates(POINT), "not_tolerant", "not inside the state", ["states"]),
    r.EmptyKernel: (r.EmptyKernel(SET, 4, (1.0, 2.0)), "not_tolerant", "[1, 2] cannot", ["kernel"]),
    r.ReferenceOutside: (
        r.ReferenceOutside(POINT, (0.5,)),
        "not_tolerant",
        "reference [0.5] lies outside",
        ["kernel"],
    ),
    r.NoCapture: (NO_CAPTURE, "not_tolerant", "forward branch-and-bound", ["basin", "forward"]),
    r.Witnessed: (
        r.Witnessed(SET, 5, WITNESS, (r.Parameter("rho", 0.5, "K"),)),
        "tolerant",
        "rho = 0.5 K held constant: LP, checked exactly",
        ["witness"],
    ),
    r.Undecided: (r.Undecided(POINT, 5, 2, None, True), "inconclusive", "up to 5 steps by", []),
    r.ScanTooShort: (r.ScanTooShort(SET, 9, 6), "inconclusive", "k <= 6 contains", []),
    r.TimeLimit: (r.TimeLimit(2.0, 4, 4), "inconclusive", "so far: at least 4 steps", []),
    r.FrozenGrid: (
        GRID,
        "not_tolerant",
        "F: tolerant in [1, 1], not_tolerant in [2, 2]. At F = 2 l/s: The initial point",
        ["states"],
    ),
}


def test_examples_cover_every_reason_kind() -> None:
    assert set(EXAMPLES) == set(typing.get_args(r.Reason)) == set(KINDS)


def _outcome(reason: r.Reason, verdict: r.VerdictName) -> FileOutcome:
    kernel = KernelResult(Zonotope.point([0.0]), "converged", 1, 1)
    case = CaseResult(
        "fault",
        "none",
        "varying",
        kernel,
        None,
        CaptureSteps(2, None, 2, ("outside", "outside", "inside"), None),
        5,
        verdict,
        reason,
        verdict,
        0.1,
    )
    return FileOutcome("x.yaml", "x", ScenarioResult("x.yaml", "x", (case,)))


@pytest.mark.parametrize("kind", list(EXAMPLES), ids=lambda k: k.__name__)
def test_every_reason_kind_renders_in_every_format(kind: type) -> None:
    reason, verdict, words, provers = EXAMPLES[kind]
    sentence = proof_text(reason)
    assert words in sentence and sentence.endswith(".")
    outcomes = [_outcome(reason, verdict)]
    document = json.loads(to_json(to_document(outcomes)))
    case = document["scenarios"][0]["cases"][0]
    assert case["proof"] == sentence
    assert case["reason_data"]["kind"] == KINDS[kind]
    assert case["reason_data"]["decided_by"] == provers == decided_by(reason)
    assert case["reason"] == ("time limit" if kind is r.TimeLimit else None)
    assert sentence.replace("|", "\\|") in to_markdown(document)
    junit = ET.fromstring(to_junit(outcomes))
    out = junit.find(".//system-out")
    assert out is not None and out.text == sentence
    console = Console(file=io.StringIO(), width=10_000)
    render_table(outcomes, console)
    assert sentence in console.file.getvalue()  # type: ignore[attr-defined]


def test_reason_data_carries_the_figures_of_the_sentence() -> None:
    data = reason_document(NO_CAPTURE)
    assert (data["max_steps"], data["lower"], data["scanned"]) == (5, 8, 8)
    assert data["ruled_out"] == ["basin"] * 6 + ["forward"] * 2
    assert data["context"]["scheduling"] == ["rho"]
    grid = reason_document(GRID)
    assert grid["points"][1]["reason"]["kind"] == "outside_states"
    assert grid["points"][0]["parameters"] == [{"name": "F", "value": 1.0, "unit": "l/s"}]
    assert reason_document(EXAMPLES[r.Witnessed][0])["witness"]["steps"] == 3


def test_scan_evidence_names_the_prover_of_each_ruled_out_step() -> None:
    evidence = ("empty", "outside", "farkas", "forward", "unknown", "forward")
    assert ruled_out_by(evidence) == ("basin", "basin", "farkas", "forward")
    assert ruled_out_by(("sampled",)) == ()


def test_lower_bound_kind_says_forward_when_the_prover_raised_the_bound() -> None:
    """The bug of the previous reports: ``basin`` although the forward prover gave it."""
    by_prover = CaptureSteps(8, None, 8, ("outside",) * 6 + ("forward",) * 2 + ("unknown",), None)
    assert proven_lower_bound(by_prover, False, "every_step").kind == "forward"
    by_basin = CaptureSteps(6, None, 6, ("outside",) * 6 + ("inside",), None)
    assert proven_lower_bound(by_basin, False, "every_step").kind == "basin"


def test_viability_combine_is_the_module_not_a_function() -> None:
    import ftceval.viability.combine as module

    assert hasattr(module, "intersect_sets") and callable(module.smallest)
