"""The report of ``ftceval replay``: a JSON-ready document and the rich table rendered from it.

Per run (``runs[i]``)::

    {"case": "omega-0.2", "start": "timeline", "status": "completed" | "diverged",
     "diverged_step": null, "window": [2.0, 4.0] | null, "clock_start": 4.0,
     "deadline": 4.5, "entered_target_step": 44, "steps_after_onset": 4,
     "within_deadline": true, "max_steps": 5,
     "cost": 12.3 | null, "healthy_cost": 10.1 | null, "cost_admissible": true | null,
     "cost_note": null | "why a cost or the check is null",
     "constraint_violations": [{"state": "x_p", "steps": 3, "first_step": 7,
                                "worst": -1.4, "bound": 0.0}],
     "disturbance": {"source": "assessment" | "mpc.disturbance",
                     "values": [[0.0, [1.0, -0.5]], ...], "note": null | "..."},
     "solver": {"statuses": {...}, "unsolved_steps": [...], "iterations_median": 25.0, ...},
     "final_state": [...], "warnings": [...]}

``clock_start`` is when the capture clock starts (the fault onset, or the window's end for a
``phase: after`` fault), ``steps_after_onset`` counts from it and ``deadline`` is
``clock_start + max_steps * T``. ``disturbance.values`` lists ``[time, value]`` wherever the
run's disturbance changes; ``source`` is ``mpc.disturbance`` when a full-timeline replay used
the scenario's replay profile instead of the assessment's disturbance, and ``note`` then says
that the run is not the assessment's setting. Every number is finite: a non-finite one
becomes ``null`` with a note, and the document is written with
:func:`~ftceval.report.document.to_json`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..replay import ReplayResult
from ..scenario import Scenario
from ..text import printable


def finite(value: float, digits: int = 6) -> float | None:
    """``value`` rounded, or ``None`` when it is not a finite number."""
    number = float(value)
    return round(number, digits) if math.isfinite(number) else None


def _median(values: np.ndarray) -> float | None:
    return finite(float(np.median(values))) if values.size else None


def _cost_note(run: ReplayResult) -> str | None:
    if run.status == "diverged":
        return f"the run diverged at step {run.diverged_step}: its J is unbounded, not admissible"
    if run.cost is not None and run.healthy_cost is None and run.case != "healthy":
        return "no finite J_0 (the healthy run diverged): the cost check is not possible"
    return None


def _disturbance(scenario: Scenario, run: ReplayResult) -> dict[str, Any]:
    """Where the run's disturbance changes, and a note when it is not the assessment's."""
    ts = scenario.model.sample_time
    changes = [
        [finite(k * ts), [finite(v) for v in value]]
        for k, value in enumerate(run.disturbances)
        if k == 0 or not np.array_equal(value, run.disturbances[k - 1])
    ]
    note = None
    if run.disturbance_source == "mpc.disturbance":
        middle = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
        assessed = ", ".join(f"{v:g}" for v in middle)
        note = (
            f"this run's disturbance is mpc.disturbance, not the assessment's [{assessed}]: "
            "its steps and cost are not the analysed setting"
        )
    return {"source": run.disturbance_source, "values": changes, "note": note}


def run_document(scenario: Scenario, run: ReplayResult) -> dict[str, Any]:
    """One run as a JSON-ready mapping (module docstring)."""
    case = scenario.case(run.case)
    names = scenario.model.states
    steps = run.steps_after_onset
    return {
        "case": run.case,
        "start": run.start,
        "status": run.status,
        "diverged_step": run.diverged_step,
        "window": None if run.window is None else [finite(t) for t in run.window],
        "clock_start": finite(run.clock),
        "deadline": finite(run.deadline),
        "entered_target_step": run.entered_target_step,
        "steps_after_onset": steps,
        "within_deadline": steps is not None and steps <= case.max_steps,
        "max_steps": case.max_steps,
        "cost": None if run.cost is None else finite(run.cost),
        "healthy_cost": None if run.healthy_cost is None else finite(run.healthy_cost),
        "cost_admissible": run.cost_admissible,
        "cost_note": _cost_note(run),
        "constraint_violations": [
            {
                "state": names[v.index],
                "steps": len(v.steps),
                "first_step": v.steps[0],
                "worst": finite(v.worst),
                "bound": finite(v.bound),
            }
            for v in run.violations
        ],
        "solver": {
            "statuses": run.statuses,
            "unsolved_steps": list(run.unsolved_steps),
            "iterations_median": _median(run.iterations),
            "solve_time_median_s": _median(run.solve_times),
            "solve_time_max_s": finite(float(np.max(run.solve_times)))
            if run.solve_times.size
            else None,
        },
        "disturbance": _disturbance(scenario, run),
        "final_state": [finite(v) for v in run.states[-1]],
        "warnings": list(run.warnings),
    }


def replay_document(scenario: Scenario, runs: Sequence[ReplayResult]) -> dict[str, Any]:
    """The whole ``ftceval replay`` report."""
    return {"scenario": scenario.name, "runs": [run_document(scenario, r) for r in runs]}


def _entered(run: dict[str, Any]) -> str:
    if run["status"] == "diverged":
        return f"diverged at step {run['diverged_step']}"
    step = run["entered_target_step"]
    return "never" if step is None else f"step {step}"


def render_replay_table(document: dict[str, Any], console: Console) -> None:
    """The runs as one table, then each run's violations and warnings; user-provided strings
    through :func:`~ftceval.text.printable` (no control sequences) and plain ``Text``."""
    table = Table(title=Text(printable(f"{document['scenario']}: closed-loop replay")))
    for column in ("case", "target entered", "steps / max", "J", "J_f <= (1+a) J_0", "OSQP"):
        table.add_column(column, overflow="fold")
    notes: list[Text] = []
    for run in document["runs"]:
        steps = "-" if run["steps_after_onset"] is None else str(run["steps_after_onset"])
        table.add_row(
            Text(printable(run["case"])),
            Text(_entered(run)),
            Text(f"{steps} / {run['max_steps']}"),
            Text("-" if run["cost"] is None else f"{run['cost']:.4g}"),
            Text({None: "-", True: "yes", False: "no"}[run["cost_admissible"]]),
            Text(", ".join(f"{k}: {v}" for k, v in run["solver"]["statuses"].items())),
        )
        for v in run["constraint_violations"]:
            notes.append(
                Text(
                    printable(
                        f"  {run['case']}: {v['state']} outside its constraint at {v['steps']} "
                        f"step(s) from step {v['first_step']} (worst {v['worst']:.4g}, "
                        f"bound {v['bound']:.4g})"
                    ),
                    style="red",
                )
            )
        notes.extend(
            Text(printable(f"  {run['case']}: {w}"), style="yellow") for w in run["warnings"]
        )
        if run["cost_note"]:
            notes.append(Text(printable(f"  {run['case']}: {run['cost_note']}"), style="yellow"))
    shared = dict.fromkeys(r["disturbance"]["note"] for r in document["runs"])
    notes.extend(Text(printable(f"  every run: {n}"), style="yellow") for n in shared if n)
    console.print(table)
    for note in notes:
        console.print(note)
