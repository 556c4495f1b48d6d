"""Closed-loop replay of scenario cases under a linearised MPC solved by OSQP."""

from .closed_loop import (
    ConstraintViolation,
    ReplayResult,
    ReplayStart,
    replay_case,
    replay_scenario,
    replay_steps,
)
from .mpc import LinearMPC, MPCSettings, StepSolution

__all__ = [
    "ConstraintViolation",
    "LinearMPC",
    "MPCSettings",
    "ReplayResult",
    "ReplayStart",
    "StepSolution",
    "replay_case",
    "replay_scenario",
    "replay_steps",
]
