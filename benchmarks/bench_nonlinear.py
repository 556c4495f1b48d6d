"""Backward scans of the shipped nonlinear scenarios (design §7): per case the backward lower
bound and the wall time of the scan (no witness search, no forward prover), and for the
robot's second E0 why the bound stops at C_6.

``python benchmarks/bench_nonlinear.py`` prints the figures (about half a minute).

The robot diagnosis: the tracking error ``e = (ex, ey)`` obeys ``e+ = M(omega) e + Ts w``
with ``M = [[1, Ts omega], [-Ts omega, 1]]`` (``||M e|| >= ||e||``) and
``||w|| = ||(-v + vr cos eth, vr sin eth)|| <= v + vr``, so ``||e_k|| >= ||e_0|| - Ts (v_max
+ vr) k``: an independent lower bound from the norm alone. The basins' extent in ``ex``
instead grows by a factor of about ``cos(Ts omega_max) + sin(Ts omega_max)`` per step, the
box (or zonotope) hull of the pre-image rotated by every ``Ts omega`` in the input range.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import backward_operator, capture_lower_bound, iter_capture_basins
from ftceval.viability.evaluation import case_system, settings_for

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("robot/omega-faults", "cstr/coolant-faults", "pendulum/motor-faults")


def _logged(basins: Iterable[Any], hulls: list[Any]) -> Iterator[Any]:
    """The basins, each one's interval hull recorded on the way (``None``: empty)."""
    for basin in basins:
        hulls.append(None if basin is None else basin.interval_hull())
        yield basin


def scan_figures(name: str) -> dict[str, dict[str, Any]]:
    """Per case: the backward lower bound of the whole initial set, the seconds of the
    scan, and the interval hull of every basin built (``None``: empty)."""
    scenario = load_scenario(ROOT / f"scenarios/{name}.yaml")
    settings = settings_for(scenario)
    out: dict[str, dict[str, Any]] = {}
    for case in scenario.cases:
        system = case_system(scenario, case)
        operator = backward_operator(system, settings)
        hulls: list[Any] = []
        began = time.perf_counter()
        target, states = scenario.target.zonotope(), system.state_zonotope()
        basins = iter_capture_basins(operator, target, states, settings.max_capture_steps)
        initial = Zonotope.from_bounds(case.initial.lower, case.initial.upper)
        lower = capture_lower_bound(_logged(basins, hulls), initial).value
        out[case.name] = {"lower": lower, "s": time.perf_counter() - began, "hulls": hulls}
    return out


def robot_norm_bound(reach: float = 0.4, target_radius: float = 0.05) -> int:
    """The norm argument of the module docstring for the robot's second E0 (its nearest
    corner to the origin): the smallest ``k`` with ``||e_0|| - reach k <= ||target||``."""
    scenario = load_scenario(ROOT / "scenarios/robot/omega-faults.yaml")
    case = scenario.cases[2]
    nearest = np.minimum(np.abs(case.initial.lower[:2]), np.abs(case.initial.upper[:2]))
    gap = float(np.linalg.norm(nearest)) - float(np.hypot(target_radius, target_radius))
    return int(np.ceil(gap / reach))


if __name__ == "__main__":
    for name in SCENARIOS:
        for case, figures in scan_figures(name).items():
            print(f"nonlinear/{name}:{case} lower={figures['lower']} {figures['s']:.2f} s")
            if case == "omega-0.01":
                extent = [float(h[1][0]) for h in figures["hulls"] if h is not None]
                growth = [b - a for a, b in itertools.pairwise(extent)]
                ratios = [b / a for a, b in itertools.pairwise(growth)]
                print(f"  max ex of C_k: {np.round(extent, 2).tolist()}")
                print(f"  growth per step: {np.round(growth, 2).tolist()}")
                print(f"  growth ratios: {np.round(ratios, 2).tolist()}, cos + sin of")
                print(f"  Ts omega_max = {np.cos(0.62832) + np.sin(0.62832):.2f}")
    print(f"robot omega-0.01: norm argument lower bound {robot_norm_bound()}")
