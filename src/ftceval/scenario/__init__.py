"""Scenario files: format (pydantic, :mod:`.schema`), YAML loading with positions
(:mod:`.loader`), the model block compiled (:mod:`.models`), cross-field checks
(:mod:`.checks`), budgets (:mod:`.limits`)."""

from ..boxes import Box
from .checks import Problem, ScenarioError
from .loader import build_scenario, find_scenarios, load_scenario, load_text
from .scenario import Case, Scenario
from .schema import ScenarioSpec

__all__ = [
    "Box",
    "Case",
    "Problem",
    "Scenario",
    "ScenarioError",
    "ScenarioSpec",
    "build_scenario",
    "find_scenarios",
    "load_scenario",
    "load_text",
]
