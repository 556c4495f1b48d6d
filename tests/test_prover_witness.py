"""The witness search's analytic sensitivities, against finite differences on the
robot of the paper, and warm starts taken from the forward prover."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability.evaluation import case_system
from ftceval.viability.prover import ProverBudget, prove_unreachable
from ftceval.viability.witness import _Rollout, find_witness

from .test_prover import _robot

ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def test_rollout_sensitivities_equal_finite_differences_of_the_robot() -> None:
    scenario = load_scenario(ROBOT)
    case = scenario.case("omega-0.01")
    system = case_system(scenario, case)
    steps, m = 6, system.model.n_inputs
    rng = np.random.default_rng(3)
    flat = rng.uniform(np.tile(system.inputs[0], steps), np.tile(system.inputs[1], steps))
    d = np.mean(system.disturbances, axis=0)
    rollout = _Rollout(system, case.initial.zonotope().center, steps, d)
    path, sensitivity = rollout(flat)
    h = 1e-6
    for p in range(steps * m):
        bump = flat.copy()
        bump[p] += h
        forward = _Rollout(system, case.initial.zonotope().center, steps, d)(bump)[0]
        np.testing.assert_allclose((forward - path) / h, sensitivity[:, :, p], atol=1e-4)


def test_prover_sequence_is_a_warm_start_that_the_witness_search_keeps() -> None:
    system, x0, target = _robot("omega-0.2", heading_sign=-1.0)
    found = prove_unreachable(system, x0, 3, target, ProverBudget())
    assert found.status == "found" and found.inputs is not None
    witness = find_witness(
        system, Zonotope.point(x0), 3, target, 0.0, starts=1, warm_starts=[found.inputs]
    )
    assert witness is not None
    assert witness.check == "re-simulated on the model"
