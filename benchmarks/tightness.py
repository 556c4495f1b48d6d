"""Tightness of the capture-step bounds against ground truth, for ``make bench``.

- Pasteurization: closed-form minimum steps per frozen F_h and the varying-F_h minimum by the
  1-D recursion over the grid (the best flow at every step).
- Robot: the best witness found by trajectory optimisation up to 15 steps (an upper bound
  on the truth) against the certified lower bound.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ftceval.scenario import load_scenario
from ftceval.viability import assess_case, shortest_witness
from ftceval.viability.evaluation import case_system

ROOT = Path(__file__).resolve().parent.parent


def heater_coefficients(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pasteurization heater's grid of F_h and its scalar ``a``, ``b`` at each point."""
    s = load_scenario(path)
    grid = s.model.parameter_grid()["F_h"]
    a, b, _ = s.model.discrete_matrices({"F_h": grid}, None, len(grid))
    return grid, a[:, 0, 0], b[:, 0, 0]


def heater_truth(path: Path, fault: str) -> int:
    """The varying-F_h minimum steps of the heater from 10 to 19.9: the 1-D recursion with
    the best flow of the grid at every step (the exists-rho reachable set's upper end)."""
    _, a, b = heater_coefficients(path)
    p_max = float(load_scenario(path).case(fault).inputs.upper[0])
    upper_end, k = 10.0, 0
    while upper_end < 19.9:
        upper_end = float(np.max(a * upper_end + b * p_max))
        k += 1
    return k


def tightness() -> dict[str, Any]:
    rows: dict[str, Any] = {}
    heater = ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml"
    s = load_scenario(heater)
    for fault in ("P-max-500", "P-max-1000"):
        result = assess_case(s, s.case(fault))
        rows[f"heater/{fault}"] = {
            "lower": result.capture.lower,
            "upper": result.capture.upper,
            "ground_truth": heater_truth(heater, fault),
        }
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    for fault in ("omega-0.2", "omega-0.01"):
        case = robot.case(fault)
        result = assess_case(robot, case)
        system = case_system(robot, case)
        best = shortest_witness(
            [system],
            case.initial.zonotope(),
            (robot.target.lower, robot.target.upper),
            result.capture.lower or 0,
            15,
            1e-6,
            8,
        )
        rows[f"robot/{fault}"] = {
            "lower": result.capture.lower,
            "upper": result.capture.upper,
            "best_witness_up_to_15": None if best is None else best.steps,
        }
    return rows
