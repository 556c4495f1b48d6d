"""The JSON document of ``ftceval assess --format json`` (shape documented in the README)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import __version__
from ..assess import FileOutcome
from ..sets import NORM_TOL, RESIDUAL_TOL, SOLVER
from ..viability.evaluation import CaseResult
from ..viability.steps import CaptureSteps


def _steps(capture: CaptureSteps) -> dict[str, int | None]:
    return {"lower_bound": capture.lower, "upper_bound": capture.upper}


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
        "capture_steps": _steps(case.capture),
        "max_steps": case.max_steps,
        "verdict": case.verdict,
        "proof": case.proof,
        "expected": case.expected,
        "as_expected": case.as_expected,
        "seconds": round(case.seconds, 4),
        "basin": case.basin_mode,
        "witness": _witness(case.capture),
        "warnings": list(case.warnings),
        "grid": [
            {
                "parameters": {k: float(v) for k, v in p.parameters.items()},
                "verdict": p.verdict,
                "capture_steps": _steps(p.capture),
                "proof": p.proof,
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
