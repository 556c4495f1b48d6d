"""``capture_steps`` in reports: the proven lower bound is never lost (``>N``, ``never``), and
the verdict table fits 80 columns with the proofs as numbered notes."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from rich.console import Console

from ftceval.assess import FileOutcome, assess_paths
from ftceval.report import render_table, steps_text, to_document, to_json, to_junit
from ftceval.report.document import ProvenLowerBound, proven_lower_bound, worst_point_bound
from ftceval.report.markdown import to_markdown
from ftceval.viability.steps import CaptureSteps

ROOT = Path(__file__).resolve().parent.parent
DOUBLE_INTEGRATOR = ROOT / "scenarios" / "examples" / "double-integrator.yaml"


def _steps(lower: int | None, evidence: tuple[str, ...], upper: int | None = None) -> CaptureSteps:
    return CaptureSteps(lower, upper, max(len(evidence) - 1, 0), evidence, None)


@pytest.mark.parametrize(
    ("capture", "kernel_empty", "mode", "expected"),
    [
        (_steps(3, ("outside",) * 3 + ("inside",), 5), False, "every_step", ("basin", 3, 3)),
        (_steps(None, ("outside",) * 31), False, "every_step", ("scan_exhausted", 31, 30)),
        (_steps(None, ("farkas",) * 5), False, "every_step", ("scan_exhausted", 5, 4)),
        (_steps(None, ("outside", "empty", "empty")), False, "every_step", ("never", None, 2)),
        # the paper's end-only basins: an empty C_k says nothing about C_{k+1}
        (
            _steps(None, ("outside", "empty", "outside")),
            False,
            "end_only",
            ("scan_exhausted", 3, 2),
        ),
        (_steps(None, ()), True, "every_step", ("never", None, None)),  # stay_viable
        (_steps(None, ("outside_states",)), False, "every_step", ("never", None, None)),
        (_steps(0, ("sampled",)), False, "every_step", ("sampled", 0, None)),
        # an empty kernel without stay_viable: capture is still scanned, the scan decides
        (_steps(None, ("outside",) * 3), True, "every_step", ("scan_exhausted", 3, 2)),
        (_steps(None, ()), False, "every_step", ("not_computed", None, None)),
    ],
)
def test_proven_lower_bound_reads_the_scan_evidence(
    capture: CaptureSteps, kernel_empty: bool, mode: str, expected: tuple[object, ...]
) -> None:
    bound = proven_lower_bound(capture, kernel_empty, mode)
    assert (bound.kind, bound.value, bound.scanned) == expected


def test_steps_text_distinguishes_never_from_more_than_the_cap() -> None:
    base = {"lower_bound": None, "upper_bound": None, "scanned": 30}
    assert steps_text({**base, "lower_bound_kind": "scan_exhausted"}) == "[>30, -]"
    assert steps_text({**base, "lower_bound_kind": "never"}) == "[never, -]"
    assert steps_text({**base, "lower_bound_kind": "not_computed"}) == "[-, -]"
    assert steps_text({"lower_bound": 6, "upper_bound": 9, "lower_bound_kind": "basin"}) == "[6, 9]"
    assert steps_text({"lower_bound": 6, "upper_bound": None}) == "[6, -]"  # older documents


def test_a_frozen_case_takes_its_worst_grid_point() -> None:
    basin = ProvenLowerBound("basin", 16, 16)
    exhausted = ProvenLowerBound("scan_exhausted", 31, 30)
    never = ProvenLowerBound("never", None, 20)
    assert worst_point_bound([basin, exhausted]) == exhausted
    assert worst_point_bound([basin, ProvenLowerBound("basin", 20, 20)]).value == 20
    assert worst_point_bound([basin, exhausted, never]).kind == "never"


@pytest.fixture(scope="module")
def outcomes() -> list[FileOutcome]:
    return assess_paths([DOUBLE_INTEGRATOR])


def test_json_keeps_the_bound_beyond_the_scan(outcomes: list[FileOutcome]) -> None:
    cases = {c["case"]: c for c in to_document(outcomes)["scenarios"][0]["cases"]}
    lost = cases["actuator-lost"]["capture_steps"]
    assert lost["lower_bound"] is None  # unchanged key: no basin up to the cap may contain
    assert lost["lower_bound_kind"] == "scan_exhausted" and lost["never"] is False
    assert lost["proven_lower_bound"] == lost["scanned"] + 1 == 25
    weak = cases["weak-actuator"]["capture_steps"]
    assert (weak["lower_bound_kind"], weak["proven_lower_bound"]) == ("reach", 11)
    assert "| [>24, -] | 8 |" in to_markdown(to_document(outcomes))


def test_junit_carries_the_proven_bound(outcomes: list[FileOutcome]) -> None:
    root = ET.fromstring(to_junit(outcomes))
    lost = next(c for c in root.iter("testcase") if c.get("name") == "actuator-lost")
    props = {p.get("name"): p.get("value") for p in lost.iter("property")}
    assert props["lower_bound"] == "" and props["proven_lower_bound"] == "25"
    assert props["lower_bound_kind"] == "scan_exhausted"


def test_table_fits_80_columns_with_numbered_proofs(outcomes: list[FileOutcome]) -> None:
    buffer = io.StringIO()
    render_table(outcomes, Console(file=buffer, width=80, color_system=None))
    text = buffer.getvalue()
    assert max(len(line) for line in text.splitlines()) <= 80
    row = next(line for line in text.splitlines() if "actuator-lost" in line)
    assert "[>24, -] / 8" in row and "not_tolerant" in row and "[4]" in row
    assert "[4] actuator-lost: No over-approximated capture basin" in text


def test_documents_are_written_as_strict_json() -> None:
    assert to_json({"cost": 1.5}) == '{\n  "cost": 1.5\n}\n'
    with pytest.raises(ValueError, match="not JSON compliant"):
        to_json({"cost": float("nan")})
