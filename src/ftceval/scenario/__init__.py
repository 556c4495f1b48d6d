"""Scenario files: format (pydantic), YAML loading with positions, validation."""

from .loader import Problem, ScenarioError, build_scenario, find_scenarios, load_scenario, load_text
from .scenario import Box, Case, Scenario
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
