"""Forward prover and witness-search benchmarks (design §8): per robot case, the boxes and
seconds per horizon N of the forward branch-and-bound prover from the E0 centre, and the
shortest checked witnesses past the specification (centre point and whole E0 box).

``python benchmarks/bench_prover.py`` prints the rows; ``benchmarks/run.py`` stores them.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability.evaluation import case_system
from ftceval.viability.prover import ProverBudget, forward_lower_bound
from ftceval.viability.steps import shortest_witness

ROOT = Path(__file__).resolve().parent.parent
BUDGET = ProverBudget(max_boxes=400_000, max_seconds=30.0)
LAST = 12
WITNESS_FIRST, WITNESS_LAST = 11, 13  # second E0: 12 from the centre, 13 for the box


def prover_figures(budget: ProverBudget = BUDGET) -> dict[str, Any]:
    """Per robot case: the forward lower bound from the E0 centre and, per horizon, the
    status, boxes and seconds; for the second E0, the shortest witnesses found from
    ``WITNESS_FIRST`` for the centre and for the box, with their seconds."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    target = (robot.target.lower, robot.target.upper)
    rows: dict[str, Any] = {}
    for fault in ("omega-0.2", "omega-0.01"):
        case = robot.case(fault)
        system = case_system(robot, case)
        initial = case.initial.zonotope()
        centre = Zonotope.point(initial.center)
        bound = forward_lower_bound(system, centre, target, 0, LAST, budget)
        rows[f"prover/robot_{fault}_centre"] = {
            "lower": bound.lower,
            "boxes": bound.boxes,
            "seconds": round(bound.seconds, 3),
            "horizons": [
                {"N": h.steps, "status": h.status, "boxes": h.boxes, "seconds": round(h.seconds, 3)}
                for h in bound.horizons
            ],
        }
    case = robot.case("omega-0.01")
    system = case_system(robot, case)
    initial = case.initial.zonotope()
    for name, start in (("centre", Zonotope.point(initial.center)), ("box", initial)):
        began = time.perf_counter()
        witness = shortest_witness(
            [system], start, target, WITNESS_FIRST, WITNESS_LAST, 1e-6, centre_first=True
        )
        rows[f"witness/robot_omega-0.01_{name}"] = {
            "steps": None if witness is None else witness.steps,
            "seconds": round(time.perf_counter() - began, 3),
            "check": None if witness is None else witness.check,
        }
    return rows


if __name__ == "__main__":
    for name, row in prover_figures().items():
        if name.startswith("witness/"):
            print(f"{name:45s} steps {row['steps']}  {row['seconds']} s  ({row['check']})")
            continue
        print(f"{name:45s} lower {row['lower']}  boxes {row['boxes']}  {row['seconds']} s")
        for h in row["horizons"]:
            print(
                f"    N={h['N']:2d} {h['status']:18s} {h['boxes']:8d} boxes {h['seconds']:8.2f} s"
            )
