"""Forward prover benchmarks (issue 14): boxes and seconds per horizon for the robot's two E0
centres, on the scenario's model and on the heading-sign variant behind issue 14's figures.

``python benchmarks/bench_prover.py`` prints the rows; ``benchmarks/run.py`` stores them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ftceval.model import MatrixFunction, compile_expression
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import System
from ftceval.viability.evaluation import case_system
from ftceval.viability.prover import ProverBudget, forward_lower_bound

ROOT = Path(__file__).resolve().parent.parent
BUDGET = ProverBudget(max_boxes=400_000, max_seconds=30.0)
LAST = 12


def _heading_flipped(system: System) -> System:
    """``e_theta+ = e_theta - Ts omega`` (the sign with which issue 14's figures hold)."""
    rows = list(system.model.b.entries)
    rows[2] = (0.0, compile_expression("-Ts", {"Ts"}))
    model = dataclasses.replace(system.model, b=MatrixFunction(tuple(rows)))
    return dataclasses.replace(system, model=model)


def prover_figures(budget: ProverBudget = BUDGET) -> dict[str, Any]:
    """Per robot case: the forward lower bound from the E0 centre and, per horizon, the
    status, boxes and seconds."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    target = (robot.target.lower, robot.target.upper)
    rows: dict[str, Any] = {}
    for variant in ("scenario", "heading-flipped"):
        for fault in ("omega-0.2", "omega-0.01"):
            case = robot.case(fault)
            system = case_system(robot, case)
            if variant == "heading-flipped":
                system = _heading_flipped(system)
            centre = Zonotope.point(case.initial.zonotope().center)
            bound = forward_lower_bound(system, centre, target, 0, LAST, budget)
            rows[f"prover/robot_{variant}_{fault}_centre"] = {
                "lower": bound.lower,
                "boxes": bound.boxes,
                "seconds": round(bound.seconds, 3),
                "horizons": [
                    {
                        "N": h.steps,
                        "status": h.status,
                        "boxes": h.boxes,
                        "seconds": round(h.seconds, 3),
                    }
                    for h in bound.horizons
                ],
            }
    return rows


if __name__ == "__main__":
    for name, row in prover_figures().items():
        print(f"{name:50s} lower {row['lower']}  boxes {row['boxes']}  {row['seconds']} s")
        for h in row["horizons"]:
            print(
                f"    N={h['N']:2d} {h['status']:18s} {h['boxes']:8d} boxes {h['seconds']:8.2f} s"
            )
