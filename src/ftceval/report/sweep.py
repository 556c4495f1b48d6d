"""Sweep reports: a JSON document, CSV rows and a rich table (:mod:`ftceval.sweep`).

JSON shape (``ftceval sweep -f json``)::

    {"tool": "ftceval", "kind": "severity_sweep", "scenario": "...",
     "axis": {"fault": "P-max-500", "input": "P", "kind": "upper",
              "mildest": 2000.0, "harshest": 0.0},
     "max_steps": 10, "method": "bisection" | "grid", "notes": [...],
     "tolerant_up_to": {point} | null, "not_tolerant_from": {point} | null,
     "band": [tolerant value, not_tolerant value] | null,
     "points": [{"value", "verdict", "lower_bound", "upper_bound", "scanned", "never",
                 "proof", "seconds"}, ... mildest first]}

A map (``--max-steps A:B``) has ``"kind": "severity_map"``, ``values``, ``steps`` and
``verdicts[i][j]`` (value ``i``, max_steps ``j``) besides the ``points``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import asdict
from typing import Any

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..sweep import SweepMap, SweepPoint, SweepResult
from .document import steps_text
from .proofs import proof_text
from .table import COLOURS


def point_proof(point: SweepPoint) -> str:
    """The proof sentence of a point, or why a failed point proves nothing."""
    if point.reason is None:
        return f"the assessment failed ({point.error}): no proof at this value"
    return proof_text(point.reason)


def _point(point: SweepPoint, timings: bool = True) -> dict[str, Any]:
    out = {
        "value": point.value,
        "verdict": point.verdict,
        "lower_bound": point.lower,
        "upper_bound": point.upper,
        "scanned": point.scanned,
        "never": point.never,
        "proof": point_proof(point),
    }
    if timings:
        out["seconds"] = round(point.seconds, 3)
    return out


def sweep_document(result: SweepResult | SweepMap, timings: bool = True) -> dict[str, Any]:
    """The JSON document of a sweep or a map (module docstring)."""
    common = {
        "tool": "ftceval",
        "scenario": result.scenario,
        "axis": asdict(result.axis),
        "points": [_point(p, timings) for p in result.points],
    }
    if isinstance(result, SweepMap):
        return {
            **common,
            "kind": "severity_map",
            "values": list(result.values),
            "steps": list(result.steps),
            "verdicts": [list(row) for row in result.verdicts],
        }
    return {
        **common,
        "kind": "severity_sweep",
        "max_steps": result.max_steps,
        "method": result.method,
        "notes": list(result.notes),
        "tolerant_up_to": None
        if result.tolerant_up_to is None
        else _point(result.tolerant_up_to, timings),
        "not_tolerant_from": None
        if result.not_tolerant_from is None
        else _point(result.not_tolerant_from, timings),
        "band": None if result.band is None else list(result.band),
    }


def sweep_csv(result: SweepResult | SweepMap) -> str:
    """One row per assessed value (a map: one row per value and max_steps)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    axis = (result.axis.fault, result.axis.input, result.axis.kind)
    if isinstance(result, SweepMap):
        writer.writerow(
            ["fault", "input", "kind", "value", "max_steps", "verdict", "lower", "upper"]
        )
        writer.writerows(
            [*axis, p.value, steps, verdict, p.lower, p.upper]
            for p, row in zip(result.points, result.verdicts, strict=True)
            for steps, verdict in zip(result.steps, row, strict=True)
        )
    else:
        writer.writerow(["fault", "input", "kind", "value", "verdict", "lower", "upper", "proof"])
        writer.writerows(
            [*axis, p.value, p.verdict, p.lower, p.upper, point_proof(p)] for p in result.points
        )
    return buffer.getvalue()


def _steps(point: SweepPoint) -> str:
    """``[lower, upper]`` in the assess report's notation (``>24``, ``never``, ``-``)."""
    kind = "never" if point.never else "scan_exhausted" if point.lower is None else "basin"
    return steps_text(
        {
            "lower_bound": point.lower,
            "upper_bound": point.upper,
            "lower_bound_kind": kind,
            "scanned": point.scanned,
        }
    )


def render_sweep(result: SweepResult, console: Console) -> None:
    """The critical values with their proofs, then one row per assessed value."""
    axis = result.axis
    title = f"{result.scenario}: {axis.fault}, {axis.input} {axis.kind} ({result.method})"
    table = Table(title=Text(title, style="bold"), show_lines=False)
    for column in ("value", "verdict", "\\[lower, upper] / max_steps"):
        table.add_column(column)
    for p in result.points:
        table.add_row(
            Text(f"{p.value:g}"),
            Text(p.verdict, style=COLOURS[p.verdict]),
            Text(f"{_steps(p)} / {result.max_steps}"),
        )
    console.print(table)
    for label, point in (
        ("tolerant up to", result.tolerant_up_to),
        ("not tolerant from", result.not_tolerant_from),
    ):
        if point is None:
            console.print(Text(f"{label}: no proof in the range"))
        else:
            console.print(
                Text(f"{label} {axis.input} {axis.kind} = {point.value:g}: {point_proof(point)}")
            )
    for note in result.notes:
        console.print(Text(f"note: {note}", style="yellow"))
