"""Numerical robustness of the core (issue 19), each finding against an independent truth:
LP time limits and row scaling, exactness of LTI models written with parameters, singular
A inside a parameter cell, intersections with ill-conditioned operands."""

from __future__ import annotations

import numpy as np
import pytest

import ftceval.sets.lp as lp
from ftceval.model import LPVModel
from ftceval.sets import Zonotope, point_membership
from ftceval.viability import System
from ftceval.viability.witness import lti_impossible
from tests.test_viability import reach_lp

DOUBLE_INTEGRATOR = (np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]))
X_BOX = (np.array([-10.0, -3.0]), np.array([10.0, 3.0]))
T_BOX = (np.array([-0.25, -0.25]), np.array([0.25, 0.25]))
NO_D = (np.zeros(0), np.zeros(0))


def scaled_double_integrator(
    scale: np.ndarray, force: float
) -> tuple[System, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The double integrator in the coordinates ``z = S x``: ``S A S^-1``, ``S B``."""
    a, b = DOUBLE_INTEGRATOR
    s = np.diag(scale)
    model = LPVModel.from_matrices(s @ a @ np.linalg.inv(s), s @ b)
    inputs = (np.array([-force]), np.array([force]))
    system = System(model, (scale * X_BOX[0], scale * X_BOX[1]), inputs, NO_D)
    return system, scale * np.array([4.0, 0.0]), (scale * T_BOX[0], scale * T_BOX[1])


# ------------------------------------------------------------------ LP limits and scaling
@pytest.mark.parametrize("force", [1.0, 0.1])
def test_farkas_exclusion_is_scale_invariant_and_matches_horizon_lp_truth(force: float) -> None:
    """States scaled by 1e5 and 1e-5: the Farkas test must rule out exactly the horizons
    that the well-scaled horizon LP (independent oracle) finds infeasible. Without row
    equilibration k = 3 (force 1) and k = 9 (force 0.1) were no longer proven."""
    a, b = DOUBLE_INTEGRATOR
    inputs = (np.array([-force]), np.array([force]))
    system, x0, target = scaled_double_integrator(np.array([1e5, 1e-5]), force)
    for k in range(13):
        feasible = reach_lp(a, b, np.array([4.0, 0.0]), X_BOX, inputs, T_BOX, k)
        assert lti_impossible(system, x0, k, target) is (not feasible), k


def test_timed_out_lp_is_no_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    """An LP stopped by its time limit gives no certificate: ``unknown``, never a proof."""
    system, x0, target = scaled_double_integrator(np.ones(2), 1.0)
    assert lti_impossible(system, x0, 3, target)  # proven with time to spare
    z = Zonotope(np.zeros(3), np.random.default_rng(0).standard_normal((3, 9)))
    assert point_membership(z, np.full(3, 0.1)).status == "inside"
    monkeypatch.setattr(lp, "LP_TIME_LIMIT", 0.0)
    assert not lti_impossible(system, x0, 3, target)
    assert point_membership(z, np.full(3, 0.1)).status == "unknown"


def test_solve_lp_strips_a_partial_solve() -> None:
    rng = np.random.default_rng(0)
    a_ub = rng.standard_normal((300, 200))
    result = lp.solve_lp(
        -np.ones(200), A_ub=a_ub, b_ub=rng.uniform(1, 2, 300), bounds=(-1, 1), time_limit=0.0
    )
    assert result.x is None and not result.success and "eqlin" not in result


def test_equilibrated_rows_have_unit_largest_entry() -> None:
    m = np.array([[1e5, -2e5], [0.0, 0.0], [3e-6, 1e-6]])
    scaled = m * lp.equilibrate_rows(m)[:, None]
    assert np.allclose(np.max(np.abs(scaled), axis=1), [1.0, 0.0, 1.0])
