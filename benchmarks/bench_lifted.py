"""Lifted-graph backward step (design §7) figures: exactness and cost on LTI plants against
the exact constrained-zonotope step, and the robot's backward lower bounds with their time.

``python benchmarks/bench_lifted.py`` prints the figures (a minute or two on 2 cores).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.model import LPVModel
from ftceval.scenario import load_scenario
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
)
from ftceval.viability.evaluation import case_system, settings_for
from ftceval.viability.lifted import LiftedSettings, lifted_pre

ROOT = Path(__file__).resolve().parent.parent


def _lti(n: int, seed: int) -> System:
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    b = rng.standard_normal((n, max(1, n // 2)))
    model = LPVModel.from_matrices(a, b)
    box = 10.0 * np.ones(n)
    m = b.shape[1]
    return System(model, (-box, box), (-np.ones(m), np.ones(m)), (np.zeros(0), np.zeros(0)))


def lti_figures(n: int, steps: int = 10, seed: int = 0) -> dict[str, float]:
    """``steps`` lifted steps (one box: the LTI enclosure is exact) against the exact CZ
    step: the largest support difference in 8 random directions, and both times."""
    system = _lti(n, seed)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    states = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    lower = np.concatenate([system.states[0], system.inputs[0]])
    upper = np.concatenate([system.states[1], system.inputs[1]])

    def graph(lo: np.ndarray, hi: np.ndarray) -> Any:
        return system.model.graph_enclosure(lo, hi, {})

    goal = ConstrainedZonotope.from_bounds(-0.5 * np.ones(n), 0.5 * np.ones(n))
    exact, lifted = goal, goal
    began = time.perf_counter()
    for _ in range(steps):
        exact = operator.within(exact, states).set
    exact_s = time.perf_counter() - began
    began = time.perf_counter()
    m = system.model.n_inputs
    for _ in range(steps):
        (lifted,) = lifted_pre(graph, lifted, lower, upper, n, m, LiftedSettings(boxes=1)).pieces
    lifted_s = time.perf_counter() - began
    rng = np.random.default_rng(seed)
    gap = max(
        abs(lifted.support(d).upper - exact.support(d).upper) for d in rng.standard_normal((8, n))
    )
    return {"support_gap": gap, "lifted_s": lifted_s, "exact_s": exact_s}


def robot_figures(sets: str = "zonotope") -> dict[str, Any]:
    """Backward lower bounds (centre and whole E0) of the shipped robot scenario per case,
    with the wall time of the scans (no witness search, no forward prover)."""
    scenario = load_scenario(ROOT / "scenarios/robot/omega-faults.yaml")
    settings = settings_for(scenario)
    settings = ViabilitySettings(**{**settings.__dict__, "sets": sets})
    out: dict[str, Any] = {}
    for case in scenario.cases:
        system = case_system(scenario, case)
        operator = backward_operator(system, settings)
        domain: Zonotope | ConstrainedZonotope = system.state_zonotope()
        if sets == "constrained":
            domain = ConstrainedZonotope.from_zonotope(domain)
        began = time.perf_counter()
        bounds = []
        for initial in (
            Zonotope.point((case.initial.lower + case.initial.upper) / 2),
            Zonotope.from_bounds(case.initial.lower, case.initial.upper),
        ):
            basins = iter_capture_basins(
                operator, scenario.target.zonotope(), domain, settings.max_capture_steps
            )
            bounds.append(capture_lower_bound(basins, initial).value)
        out[case.name] = {"centre": bounds[0], "box": bounds[1], "s": time.perf_counter() - began}
    return out


if __name__ == "__main__":
    for n in (4, 8):
        print(f"lifted/lti n={n}", lti_figures(n))
    for sets in ("zonotope", "constrained"):
        print(f"lifted/robot sets={sets}", robot_figures(sets))
