"""The quasi-LPV witness search (``viability.witness``): its float rollout in one call of the
step map equals the step-by-step one, also for zero-order hold (no step map), and a start
that converges to a sequence the check already refused is not checked again."""

from __future__ import annotations

import numpy as np
import pytest

import ftceval.viability.witness as witness
from ftceval.boxes import Box
from ftceval.sets import Zonotope
from ftceval.viability import System

from .strategies import dynamics_model, zero_order_hold_model


def _system(model: object, cell: dict[str, tuple[float, float]]) -> System:
    n, m = model.n_states, model.n_inputs  # type: ignore[attr-defined]
    return System(
        model,  # type: ignore[arg-type]
        Box(np.full(n, -10.0), np.full(n, 10.0)),
        Box(np.full(m, -1.0), np.full(m, 1.0)),
        Box(np.zeros(0), np.zeros(0)),
        (cell,),
    )


@pytest.mark.parametrize(
    "system",
    [
        _system(zero_order_hold_model(), {"rho": (0.5, 0.5)}),
        _system(dynamics_model({"x": "x + 0.1*y", "y": "y + 0.1*(sin(x) + u)"}), {}),
    ],
    ids=["zero_order_hold", "step_map"],
)
def test_the_rollout_path_equals_the_model_step_by_step(system: System) -> None:
    model = system.model
    rng = np.random.default_rng(2)
    x0 = rng.uniform(-1.0, 1.0, model.n_states)
    inputs = rng.uniform(-1.0, 1.0, (5, model.n_inputs))
    states, jacobians = witness._linearised_path(system, x0, inputs, np.zeros(0))
    x = x0
    for j, u in enumerate(inputs):
        value, jacobian_x, jacobian_u = model.linearised_point(
            system.parameter_point, x, u, np.zeros(0)
        )
        np.testing.assert_array_equal(states[j + 1], value)
        np.testing.assert_array_equal(jacobians[j][:, : model.n_states], jacobian_x)
        np.testing.assert_array_equal(jacobians[j][:, model.n_states :], jacobian_u)
        x = value


def test_a_start_that_repeats_a_refused_minimum_is_not_checked_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A target out of reach: every start ends at the same constrained minimum (full input),
    which the check refuses once; the repeat ends the search without a second check."""
    system = _system(dynamics_model({"x": "x + 0.1*u", "y": "y"}), {})
    checked: list[np.ndarray] = []

    def refuse(system: System, start: Zonotope, inputs: np.ndarray, target: Box) -> None:
        checked.append(inputs)

    monkeypatch.setattr(witness, "verify", refuse)
    target = Box(np.array([5.0, -0.1]), np.array([5.2, 0.1]))
    found = witness.find_witness(system, Zonotope.point(np.zeros(2)), 3, target, 0.0, starts=4)
    assert found is None
    assert len(checked) == 1
    np.testing.assert_allclose(checked[0], np.ones((3, 1)))
