"""Closed-loop replay of scenario cases under a linearised MPC solved by OSQP."""

from .closed_loop import ReplayResult, replay_case, replay_scenario
from .mpc import LinearMPC, MPCSettings, StepSolution

__all__ = [
    "LinearMPC",
    "MPCSettings",
    "ReplayResult",
    "StepSolution",
    "replay_case",
    "replay_scenario",
]
