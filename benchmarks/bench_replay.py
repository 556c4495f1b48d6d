"""Replay benchmarks: full robot replay wall time; OSQP solve times per step."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.replay import replay_case
from ftceval.scenario import load_scenario

Benchmark = tuple[str, Callable[[], Any], int]
ROOT = Path(__file__).resolve().parent.parent


def replay_benchmarks() -> Iterator[Benchmark]:
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = robot.case("omega-0.01")
    yield "replay/robot_omega-0.01_200_steps", lambda: replay_case(robot, case), 3


def osqp_figures() -> dict[str, float]:
    """Median and maximum OSQP solve time per MPC step over the robot replays (ms)."""
    robot = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    times = np.concatenate([replay_case(robot, c).solve_times for c in robot.cases])
    return {
        "osqp_solve_ms_median": float(np.median(times) * 1e3),
        "osqp_solve_ms_max": float(np.max(times) * 1e3),
        "steps": float(times.size),
    }
