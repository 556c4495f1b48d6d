"""Forward prover and witness-search benchmarks (design §8): per robot case, the boxes and
seconds per horizon N of the forward branch-and-bound prover from the E0 centre, its states
confined to the backward basins the assessment computes (*meet in the middle*): as the
assessment runs it (with the norm bounds of :mod:`ftceval.viability.prover_norm`), without
the norm bounds, and with the certified joint LP; the second E0's horizons N = 10, 11, 12 one
by one (``prove_unreachable`` from the centre, the assessment's prover with a budget of
``HORIZON_BOXES``: N = 10 is proven, N = 11 is not within it, N = 12 has a 12-step witness,
which the witness search finds and this search does not within the budget);
and the shortest checked witnesses past the specification (centre point and whole E0 box).

``python benchmarks/bench_prover.py [--no-witness]`` prints the rows; ``benchmarks/run.py``
stores them.
Box budgets, not clocks, bound every run, so the box counts are the same on any machine.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import prover
from ftceval.viability.backward import backward_operator
from ftceval.viability.basin import iter_capture_basins
from ftceval.viability.evaluation import basin_domain, case_system, settings_for
from ftceval.viability.kernel import viability_kernel
from ftceval.viability.steps import capture_lower_bound, shortest_witness

ROOT = Path(__file__).resolve().parent.parent
# second E0, with the basins C_0..C_6: with the norm bounds N = 6..9 take one box each and
# N = 10 about 1,700 with heading splits, about 4,500 without (N = 11 is then skipped:
# projected at about 180,000 boxes); without the norm bounds N = 7 takes 77 boxes and N = 8
# more than 3,000 (3,000 show the growth without running for minutes); the joint LP costs
# tens of ms per box, so its scan stops at N = 9
BUDGET = prover.ProverBudget(max_boxes=6_000, max_seconds=600.0)
HORIZONS, HORIZON_BOXES = (10, 11, 12), 20_000
VARIANTS = {
    "basins": (BUDGET, 12),
    "basins_no_state_splits": (dataclasses.replace(BUDGET, state_preference=0.0), 12),
    "basins_no_norms": (dataclasses.replace(BUDGET, max_boxes=3_000, norms=False), 9),
    "basins_lp": (dataclasses.replace(BUDGET, max_boxes=3_000, lp=True), 9),
}
WITNESS_FIRST, WITNESS_LAST = 11, 13  # second E0: 12 from the centre, 13 for the box


def _basins(fault: str) -> tuple[int, prover.BasinHulls]:
    """The backward lower bound of the E0 of ``fault`` and the basins ``C_0 .. C_L`` the
    assessment scans for it (``L`` that bound), hulls and sets."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = robot.case(fault)
    system = case_system(robot, case)
    settings = settings_for(robot)
    operator = backward_operator(system, settings)
    domain = basin_domain(robot, system, viability_kernel(operator), settings)
    assert domain is not None
    steps = settings.max_capture_steps
    basins = iter_capture_basins(operator, robot.target.zonotope(), domain, steps)
    hulls = prover.BasinHulls(basins, system.model.n_states)
    lower = capture_lower_bound(hulls, case.initial.zonotope())
    assert lower.value is not None
    return lower.value, hulls


def prover_figures(witnesses: bool = True) -> dict[str, Any]:
    """Per robot case and variant (``basins``: the assessment's prover, its states confined
    to the backward basins; ``basins_no_state_splits``: the same splitting inputs only;
    ``basins_no_norms``: the same without the norm bounds;
    ``basins_lp``: with the certified joint LP meeting the basin sets), the forward lower
    bound from the E0 centre scanned up from the backward bound and, per horizon, the
    status, boxes, seconds and note; with ``witnesses``, for the second E0, the shortest
    witnesses found from ``WITNESS_FIRST`` for the centre and for the box, with their
    seconds."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    target = (robot.target.lower, robot.target.upper)
    rows: dict[str, Any] = {}
    for fault in ("omega-0.2", "omega-0.01"):
        case = robot.case(fault)
        system = case_system(robot, case)
        centre = Zonotope.point(case.initial.zonotope().center)
        first, hulls = _basins(fault)
        for variant, (budget, last) in VARIANTS.items():
            bound = prover.forward_lower_bound(
                system, centre, target, first, last, budget, hulls.boxes, hulls.sets
            )
            rows[f"prover/robot_{fault}_centre_{variant}"] = {
                "lower": bound.lower,
                "basins": len(hulls.boxes),
                "boxes": bound.boxes,
                "seconds": round(bound.seconds, 3),
                "horizons": [
                    {
                        "N": h.steps,
                        "status": h.status,
                        "boxes": h.boxes,
                        "seconds": round(h.seconds, 3),
                        "note": h.note,
                    }
                    for h in bound.horizons
                ],
            }
    case = robot.case("omega-0.01")
    system = case_system(robot, case)
    _, hulls = _basins("omega-0.01")
    budget = dataclasses.replace(BUDGET, max_boxes=HORIZON_BOXES)
    for steps in HORIZONS:
        began, cpu = time.perf_counter(), time.process_time()
        result = prover.prove_unreachable(
            system, case.initial.zonotope().center, steps, target, budget, hulls.boxes
        )
        rows[f"prover/robot_omega-0.01_centre_N{steps}"] = {
            "status": result.status,
            "boxes": result.boxes,
            "seconds": round(time.perf_counter() - began, 3),
            "cpu_seconds": round(time.process_time() - cpu, 3),
        }
    if not witnesses:
        return rows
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
    for name, row in prover_figures("--no-witness" not in sys.argv).items():
        if "_N" in name:
            print(
                f"{name:45s} {row['status']:18s} {row['boxes']:8d} boxes {row['seconds']:8.2f} s"
                f" ({row['cpu_seconds']:.2f} CPU-s)"
            )
            continue
        if name.startswith("witness/"):
            print(f"{name:45s} steps {row['steps']}  {row['seconds']} s  ({row['check']})")
            continue
        met = f"basins C_0..C_{row['basins'] - 1}" if row["basins"] else "no basins"
        print(f"{name:45s} lower {row['lower']}  boxes {row['boxes']}  {row['seconds']} s ({met})")
        for h in row["horizons"]:
            print(
                f"    N={h['N']:2d} {h['status']:18s} {h['boxes']:8d} boxes {h['seconds']:8.2f} s"
                f" {h['note']}"
            )
