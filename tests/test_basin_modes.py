"""Capture basins in both modes and both representations (:mod:`ftceval.viability.basin`)
against sampled true trajectories: a state that reaches the target in exactly ``k`` steps
with every state in X lies in ``C_k`` (Definition 2.2; ``end_only`` is weaker, so it holds
there too)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.sets import ConstrainedZonotope, Zonotope, point_membership
from ftceval.viability import System, ViabilitySettings, backward_operator, iter_capture_basins

from .strategies import at_most

STEPS = 6


def _start_of(
    a: np.ndarray, b: np.ndarray, end: np.ndarray, inputs: np.ndarray
) -> list[np.ndarray]:
    """The states ``x_0 .. x_k`` that end at ``end`` under ``inputs`` (``A`` inverted
    backwards: a different computation from the basins' pre-images)."""
    path = [end]
    for u in inputs[::-1]:
        path.append(np.linalg.solve(a, path[-1] - b @ u))
    return path[::-1]


@at_most(25)
@given(
    seed=st.integers(0, 100_000),
    sets=st.sampled_from(["zonotope", "constrained"]),
    mode=st.sampled_from(["every_step", "end_only"]),
)
def test_capture_basins_contain_every_sampled_start_of_a_capturing_trajectory(
    seed: int, sets: str, mode: str
) -> None:
    rng = np.random.default_rng(seed)
    a = np.eye(2) + 0.2 * rng.standard_normal((2, 2))
    b = rng.standard_normal((2, 1))
    if np.linalg.cond(a) > 1e3:
        return
    x_box = (-3.0 * np.ones(2), 3.0 * np.ones(2))
    system = System(
        LPVModel.from_matrices(a, b), x_box, (-np.ones(1), np.ones(1)), (np.zeros(0), np.zeros(0))
    )
    operator = backward_operator(system, ViabilitySettings(sets=sets))  # type: ignore[arg-type]
    states = system.state_zonotope()
    viable = ConstrainedZonotope.from_zonotope(states) if sets == "constrained" else states
    target = Zonotope.from_bounds(-0.5 * np.ones(2), 0.5 * np.ones(2))
    basins = list(iter_capture_basins(operator, target, viable, STEPS, mode))  # type: ignore[arg-type]
    checked = 0
    for _ in range(60):
        k = int(rng.integers(0, STEPS + 1))
        path = _start_of(a, b, rng.uniform(-0.4, 0.4, 2), rng.uniform(-0.95, 0.95, (k, 1)))
        if any(np.max(np.abs(x)) > 2.9 for x in path):
            continue  # leaves X (with a margin): no claim
        basin = basins[k]
        assert basin is not None, (k, path[0])
        if isinstance(basin, ConstrainedZonotope):
            outside = basin.membership(path[0]).outside
        else:
            outside = point_membership(basin, path[0]).outside
        assert not outside, (k, path[0])
        checked += 1
    assert checked > 0
