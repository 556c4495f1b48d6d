"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.constrained_lp``: the
closed-form coordinates of the interval hull, pinned where a constraint fixes a coordinate
(a wider box still contains the set, so the soundness tests cannot see it), and the
emptiness test that never turns an undecided answer into one, and the support bound of an
LP stopped by its time limit (design §3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import OptimizeResult

from ftceval.sets import ConstrainedZonotope, InconclusiveTestError, constrained_lp
from ftceval.sets.constrained_lp import Emptiness, interval_hull, is_empty, support


def test_interval_hull_bounds_a_coordinate_fixed_by_a_unit_constraint_by_its_lp() -> None:
    # xi_1 = 0.5 fixes x_1 = 0.5 (a constraint coefficient of 1 on a generator entry of 1);
    # x_2 is free: the closed form c_2 +- ||G_2||_1 = [-1, 1]
    cz = ConstrainedZonotope(np.zeros(2), np.eye(2), np.array([[1.0, 0.0]]), np.array([0.5]))
    lower, upper = interval_hull(cz)
    np.testing.assert_allclose(lower, [0.5, -1.0], atol=1e-9)
    np.testing.assert_allclose(upper, [0.5, 1.0], atol=1e-9)


def test_an_undecided_emptiness_is_not_an_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    cz = ConstrainedZonotope(np.zeros(1), np.eye(1), np.array([[1.0]]), np.array([1.0]))
    monkeypatch.setattr(constrained_lp, "emptiness", lambda _: Emptiness("unknown"))
    with pytest.raises(InconclusiveTestError):
        is_empty(cz)


def test_support_of_an_lp_stopped_by_its_time_limit_is_the_zonotope_bound(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # a solve cut short comes back without x and without eqlin duals (sets/lp.py): no
    # certificate, so upper is the bound for lambda = 0, d'c + ||G'd||_1, and lower is -inf
    stopped = OptimizeResult(x=None, status=1, success=False, message="time limit")
    monkeypatch.setattr(constrained_lp, "solve_lp", lambda *_, **__: stopped)
    cz = ConstrainedZonotope(
        np.array([1.0, 0.0]), np.eye(2), np.array([[1.0, 1.0]]), np.array([0.0])
    )
    bound = support(cz, np.array([1.0, 2.0]))
    assert bound.lower == -np.inf and bound.upper == pytest.approx(1.0 + 3.0)
