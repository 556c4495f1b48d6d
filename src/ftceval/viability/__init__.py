"""Viability algorithms (paper, Section 2 and Algorithm 3): backward reachable sets, viability
kernels, capture basins, capture steps with witnesses, and the fault-tolerance verdicts with
their reasons as data (:mod:`.reasons`).

``combine`` is a module here (:mod:`.combine`, choosing among sound enclosures); the
function that joins a lower bound and a witness is :func:`.steps.combine`."""

from .backward import BackwardOperator, System, backward_operator
from .basin import CaptureBasins, capture_basins, iter_capture_basins
from .evaluation import CaseResult, ScenarioResult, assess_case, assess_scenario
from .kernel import KernelResult, viability_kernel
from .reasons import PointVerdict, Reason, VerdictName
from .settings import ViabilitySettings
from .steps import CaptureSteps, LowerBound, capture_lower_bound, shortest_witness
from .witness import Witness, find_witness, verify

__all__ = [
    "BackwardOperator",
    "CaptureBasins",
    "CaptureSteps",
    "CaseResult",
    "KernelResult",
    "LowerBound",
    "PointVerdict",
    "Reason",
    "ScenarioResult",
    "System",
    "VerdictName",
    "ViabilitySettings",
    "Witness",
    "assess_case",
    "assess_scenario",
    "backward_operator",
    "capture_basins",
    "capture_lower_bound",
    "find_witness",
    "iter_capture_basins",
    "shortest_witness",
    "verify",
    "viability_kernel",
]
