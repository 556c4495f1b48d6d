"""Forward prover and witness-search benchmarks (design §8): per robot case, the boxes and
seconds per horizon N of the forward branch-and-bound prover from the E0 centre, alone and
with its states confined to the backward basins the assessment computes (*meet in the
middle*), and the shortest checked witnesses past the specification (centre point and whole
E0 box).

``python benchmarks/bench_prover.py`` prints the rows; ``benchmarks/run.py`` stores them.
Box budgets, not clocks, bound every run, so the box counts are the same on any machine.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability.backward import Box, backward_operator
from ftceval.viability.basin import iter_capture_basins
from ftceval.viability.evaluation import basin_domain, case_system, settings_for
from ftceval.viability.kernel import viability_kernel
from ftceval.viability.prover import BasinHulls, ProverBudget, forward_lower_bound
from ftceval.viability.steps import capture_lower_bound, shortest_witness

ROOT = Path(__file__).resolve().parent.parent
# without the basins N = 8 takes about 17,600 boxes; with them N = 9 more than 40,000
BUDGETS = {
    "alone": ProverBudget(max_boxes=20_000, max_seconds=600.0),
    "basins": ProverBudget(max_boxes=10_000, max_seconds=600.0),
}
LAST = 12
WITNESS_FIRST, WITNESS_LAST = 11, 13  # second E0: 12 from the centre, 13 for the box


def _basin_hulls(fault: str) -> tuple[Box, ...]:
    """The interval hulls of the basins ``C_0 .. C_L`` the assessment scans for the E0 of
    ``fault`` (``L`` its backward lower bound)."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = robot.case(fault)
    system = case_system(robot, case)
    settings = settings_for(robot)
    operator = backward_operator(system, settings)
    domain = basin_domain(robot, system, viability_kernel(operator), settings)
    assert domain is not None
    steps = settings.max_capture_steps
    basins = iter_capture_basins(operator, robot.target.zonotope(), domain, steps)
    hulls = BasinHulls(basins, system.model.n_states)
    capture_lower_bound(hulls, case.initial.zonotope())
    return hulls.boxes


def prover_figures() -> dict[str, Any]:
    """Per robot case and variant (``alone``, ``basins``): the forward lower bound from the
    E0 centre and, per horizon, the status, boxes and seconds; for the second E0, the
    shortest witnesses found from ``WITNESS_FIRST`` for the centre and for the box, with
    their seconds."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    target = (robot.target.lower, robot.target.upper)
    rows: dict[str, Any] = {}
    for fault in ("omega-0.2", "omega-0.01"):
        case = robot.case(fault)
        system = case_system(robot, case)
        centre = Zonotope.point(case.initial.zonotope().center)
        for variant, budget in BUDGETS.items():
            hulls = _basin_hulls(fault) if variant == "basins" else ()
            bound = forward_lower_bound(system, centre, target, 0, LAST, budget, hulls)
            rows[f"prover/robot_{fault}_centre_{variant}"] = {
                "lower": bound.lower,
                "basins": len(hulls),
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
        met = f"basins C_0..C_{row['basins'] - 1}" if row["basins"] else "no basins"
        print(f"{name:45s} lower {row['lower']}  boxes {row['boxes']}  {row['seconds']} s ({met})")
        for h in row["horizons"]:
            print(
                f"    N={h['N']:2d} {h['status']:18s} {h['boxes']:8d} boxes {h['seconds']:8.2f} s"
            )
