"""The JSON document of ``ftceval assess --format json`` (shape documented in the README).

``capture_steps`` of a case (and of each frozen grid point)::

    {"lower_bound": 6, "upper_bound": null,          # as before: first k whose basin may
                                                     # contain the start, shortest witness
     "proven_lower_bound": 6,                        # always the proven bound, or null
     "lower_bound_kind": "basin",                    # see below
     "never": false,                                 # proven: no k at all
     "scanned": 6,                                   # last k examined (null: none)
     "centre": {"lower_bound": 12, "upper_bound": 12}}  # where the forward prover ran
                                                     # and the initial set is not a point:
                                                     # the bracket of its centre alone

and, where the forward prover ran (design §8), ``prover``: its ``method``, per horizon
``{"N", "status", "boxes", "seconds", "point": "centre" | "corner", "note"}`` and the
totals ``boxes``, ``seconds`` (``null`` where it did not run).

``lower_bound_kind``:

- ``"basin"``: ``C_lower`` may contain the start; every smaller ``k`` is ruled out (by the
  basins, or for an LTI system by certified infeasible horizon LPs).
- ``"forward"``: the forward branch-and-bound prover (design §8) ruled out the steps from
  the first basin that may contain the start up to ``lower - 1``.
- ``"reach"`` (LTI): every smaller ``k`` is ruled out as for ``"basin"``, and at ``lower``
  the forward reach LP of the initial centre gave inputs that pass the witness check, so
  the scan stopped there without building ``C_lower`` (a checked witness of ``lower``
  steps: ``lower = upper``).
- ``"scan_exhausted"``: every basin up to ``scanned`` (the cap ``max_capture_steps``) is ruled
  out, so ``proven_lower_bound = scanned + 1``; ``lower_bound`` stays ``null``. Tables print
  ``>scanned``.
- ``"never"``: proven impossible at any ``k``: the initial set is not inside X, or the kernel
  is empty and ``specification.stay_viable`` asks for a viable end, or a basin is proven
  empty (in the ``every_step`` mode every later basin is then empty too), or a certificate
  of the horizon LP or of the reach (LTI) proves that no trajectory keeps X for some ``k``
  steps (then for no later ``k`` either). Tables print ``never``.
- ``"not_computed"``: no basin was scanned (the given reference lies outside the kernel, or
  a frozen grid point decided before the scan); ``proven_lower_bound`` is ``null``. Tables
  print ``-``.
- ``"sampled"``: the backward enclosures rest on grid samples and prove nothing
  (``analysis.allow_sampled_enclosures`` not set): ``proven_lower_bound`` is the trivial 0.

A frozen case aggregates its grid points as the verdict does (worst point): ``never`` if
one point is, else the largest proven bound.

The document is written with :func:`to_json`: strict JSON, never ``NaN`` or ``Infinity``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .. import __version__
from ..assess import FileOutcome
from ..sets import NORM_TOL, RESIDUAL_TOL, SOLVER
from ..viability.evaluation import CaseResult
from ..viability.reasons import PointVerdict, TimeLimit
from ..viability.steps import CaptureSteps
from .proofs import proof_text, reason_document

BoundKind = Literal[
    "basin", "forward", "reach", "scan_exhausted", "never", "not_computed", "sampled"
]


@dataclass(frozen=True)
class ProvenLowerBound:
    """What the lower end of ``capture_steps`` proves (module docstring)."""

    kind: BoundKind
    value: int | None
    scanned: int | None


def proven_lower_bound(
    capture: CaptureSteps, kernel_empty: bool, basin_mode: str
) -> ProvenLowerBound:
    """The proven lower bound of one analysis, from its scan evidence."""
    if capture.evidence == ("sampled",):
        return ProvenLowerBound("sampled", 0, None)
    if capture.lower is not None:
        return ProvenLowerBound(_found_kind(capture.evidence), capture.lower, capture.scanned)
    if capture.evidence == ("outside_states",):
        return ProvenLowerBound("never", None, None)
    if not capture.evidence:  # nothing scanned: an empty kernel decided, or the reference
        return ProvenLowerBound("never" if kernel_empty else "not_computed", None, None)
    if basin_mode == "every_step" and "empty" in capture.evidence:
        return ProvenLowerBound("never", None, capture.scanned)
    if capture.viability_lost:
        return ProvenLowerBound("never", None, capture.scanned)
    return ProvenLowerBound("scan_exhausted", capture.scanned + 1, capture.scanned)


def _found_kind(evidence: Sequence[str]) -> BoundKind:
    """The kind of a bound the scan found (module docstring): the forward prover's where
    it raised the bound, else the reach witness's where the scan stopped on one."""
    if "forward" in evidence:
        return "forward"
    return "reach" if evidence[-1:] == ("witness",) else "basin"


def worst_point_bound(points: Sequence[ProvenLowerBound]) -> ProvenLowerBound:
    """The bound of a frozen case over its grid points (the worst point decides)."""
    decisive: tuple[BoundKind, ...] = ("never", "not_computed")
    for kind in decisive:
        if any(p.kind == kind for p in points):
            return ProvenLowerBound(kind, None, None)
    return max(points, key=lambda p: (p.value or 0, p.kind == "scan_exhausted"))


def _bound(capture: CaptureSteps, bound: ProvenLowerBound) -> dict[str, Any]:
    return {
        "lower_bound": capture.lower,
        "upper_bound": capture.upper,
        "proven_lower_bound": bound.value,
        "lower_bound_kind": bound.kind,
        "never": bound.kind == "never",
        "scanned": bound.scanned,
    }


def _point_bound(point: PointVerdict, case: CaseResult) -> ProvenLowerBound:
    # a frozen case's kernel reads empty only when every grid point's kernel is
    return proven_lower_bound(point.capture, case.kernel.empty, case.basin_mode)


def case_bound(case: CaseResult) -> ProvenLowerBound:
    """The proven lower bound of a case (aggregated over a frozen grid)."""
    if case.grid:
        return worst_point_bound([_point_bound(p, case) for p in case.grid])
    return proven_lower_bound(case.capture, case.kernel.empty, case.basin_mode)


def capture_steps_document(case: CaseResult) -> dict[str, Any]:
    """The ``capture_steps`` mapping of a case (module docstring)."""
    document = _bound(case.capture, case_bound(case))
    if case.prover is not None and case.prover.centre:
        document["centre"] = {
            "lower_bound": case.prover.centre_lower,
            "upper_bound": case.prover.centre_upper,
        }
    return document


def prover_document(case: CaseResult) -> dict[str, Any] | None:
    """The ``prover`` mapping of a case (module docstring), ``None`` where it did not run
    (no prover, or the witness probe at the backward bound settled the case first: no
    method, no horizon)."""
    if case.prover is None or not (case.prover.method or case.prover.horizons):
        return None
    horizons = [
        {
            "N": h.steps,
            "status": h.status,
            "boxes": h.boxes,
            "seconds": round(h.seconds, 4),
            "point": "centre" if h.centre else "corner",
            "note": h.note,
        }
        for h in case.prover.horizons
    ]
    boxes = sum(h.boxes for h in case.prover.horizons)
    seconds = round(sum(h.seconds for h in case.prover.horizons), 4)
    return {"method": case.prover.method, "horizons": horizons, "boxes": boxes, "seconds": seconds}


def centre_text(case: CaseResult) -> str:
    """The sentence that adds the bracket of the initial set's centre alone to a proof
    (empty where it was not computed), saying which prover gave its lower bound."""
    figures = case.prover
    if figures is None or figures.centre_lower is None:
        return ""
    lower, upper = figures.centre_lower, figures.centre_upper
    if (lower, upper) == (case.capture.lower, case.capture.upper):
        return ""  # the case's own bracket
    proven = {h.steps for h in figures.horizons if h.centre and h.status == "proved_impossible"}
    first = lower
    while first - 1 in proven:  # the run of horizons proven at the centre below ``lower``
        first -= 1
    if first < lower:
        span = f"N = {first}" if first == lower - 1 else f"N = {first}..{lower - 1}"
        how = f"the forward branch-and-bound prover rules out {span} from the centre"
        how += ", the basins every smaller k" if first > 0 else ""
    else:
        how = "the basins rule out every smaller k for the centre"
    bracket = f"[{lower}, {'-' if upper is None else upper}]"
    return f" The centre of the initial set alone needs {bracket} steps ({how})."


def steps_text(steps: dict[str, Any]) -> str:
    """``[lower, upper]`` of a ``capture_steps`` mapping: ``>30`` when the scan was
    exhausted, ``never`` when proven impossible, ``-`` when unknown."""
    kind = steps.get("lower_bound_kind", "basin")
    lower = {
        "never": "never",
        "scan_exhausted": f">{steps.get('scanned')}",
    }.get(kind, "-" if steps["lower_bound"] is None else str(steps["lower_bound"]))
    upper = steps["upper_bound"]
    return f"[{lower}, {'-' if upper is None else upper}]"


def to_json(document: dict[str, Any]) -> str:
    """Strict JSON (``allow_nan=False``: a non-finite number is a bug, not output)."""
    return json.dumps(document, indent=2, allow_nan=False) + "\n"


def _witness(capture: CaptureSteps) -> dict[str, Any] | None:
    w = capture.witness
    if w is None:
        return None
    return {
        "steps": w.steps,
        "parameters": {k: float(v) for k, v in w.parameters.items()},
        "method": w.method,
        "check": w.check,
        "starts": len(w.starts),
        "inputs": np.asarray(w.sequences[0]).round(12).tolist(),
        # every piece of the cover (vertices, sub-zonotopes, or the set itself) with its own
        # sequence, at full precision: the witness can be re-checked from the report
        "pieces": [
            {
                "center": start.center.tolist(),
                "generators": start.generators.tolist(),
                "inputs": np.asarray(sequence).tolist(),
            }
            for start, sequence in zip(w.starts, w.sequences, strict=True)
        ],
        "trajectory": np.asarray(w.trajectory).round(12).tolist(),
    }


def case_document(case: CaseResult) -> dict[str, Any]:
    """One case as a JSON-ready mapping."""
    return {
        "case": case.case,
        "strategy": case.strategy,
        "semantics": case.semantics,
        "kernel": {
            "empty": case.kernel.empty,
            "iterations": case.kernel.iterations,
            "stop": case.kernel.stop,
            "generators": case.kernel.generators,
        },
        "reference_achievable": case.reference_achievable,
        "capture_steps": capture_steps_document(case),
        "max_steps": case.max_steps,
        "verdict": case.verdict,
        "reason": "time limit" if isinstance(case.reason, TimeLimit) else None,
        "proof": proof_text(case.reason),
        "reason_data": reason_document(case.reason),
        "expected": case.expected,
        "as_expected": case.as_expected,
        "seconds": round(case.seconds, 4),
        "basin": case.basin_mode,
        "witness": _witness(case.capture),
        "prover": prover_document(case),
        "warnings": list(case.warnings),
        "grid": [
            {
                "parameters": p.values,
                "verdict": p.verdict,
                "capture_steps": _bound(p.capture, _point_bound(p, case)),
                "proof": proof_text(p.reason),
            }
            for p in case.grid
        ],
    }


def summary(outcomes: list[FileOutcome]) -> dict[str, int]:
    cases = [c for o in outcomes if o.result for c in o.result.cases]
    return {
        "scenarios": len(outcomes),
        "cases": len(cases),
        "tolerant": sum(c.verdict == "tolerant" for c in cases),
        "not_tolerant": sum(c.verdict == "not_tolerant" for c in cases),
        "inconclusive": sum(c.verdict == "inconclusive" for c in cases),
        "errors": sum(not o.ok for o in outcomes),
        "unexpected": sum(c.as_expected is False for c in cases),
    }


def to_document(outcomes: list[FileOutcome], timings: bool = True) -> dict[str, Any]:
    """The whole run. ``timings=False`` zeroes the seconds (for reproducible comparisons)."""
    scenarios = []
    for o in outcomes:
        cases = [case_document(c) for c in o.result.cases] if o.result else []
        if not timings:
            for c in cases:
                c["seconds"] = 0.0
        scenarios.append(
            {
                "file": o.file,
                "name": o.name,
                "status": "ok" if o.ok else "error",
                "errors": list(o.errors),
                "warnings": list(o.result.warnings) if o.result else [],
                "cases": cases,
            }
        )
    return {
        "tool": "ftceval",
        "version": __version__,
        "solver": {"lp": SOLVER, "norm_tolerance": NORM_TOL, "residual_tolerance": RESIDUAL_TOL},
        "scenarios": scenarios,
        "summary": summary(outcomes),
    }
