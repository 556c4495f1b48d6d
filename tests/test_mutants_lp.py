"""Tests that kill surviving mutants (make mutate) of the LPs of ``ftceval.sets``: the
documented contract of :func:`solve_lp` (a stopped LP is never a certificate, the default
time limit is read at call time, options reach HiGHS) and the values of
:func:`equilibrate_rows` (``sets/lp.py``); in ``sets/constrained_lp.py`` the closed-form
coordinates of the interval hull, pinned where a constraint fixes a coordinate (a wider box
still contains the set, so the soundness tests cannot see it), the emptiness test that never
turns an undecided answer into one, and the support bound of an LP stopped by its time
limit (design §3)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import OptimizeResult

from ftceval import deadline
from ftceval.sets import ConstrainedZonotope, InconclusiveTestError, constrained_lp, lp
from ftceval.sets.constrained_lp import Emptiness, interval_hull, is_empty, support
from ftceval.sets.lp import equilibrate_rows, solve_lp

# min x + y  s.t.  x + y >= 1,  x, y >= 0: optimum 1
COST, A_UB, B_UB, BOUNDS = [1.0, 1.0], [[-1.0, -1.0]], [-1.0], [(0.0, None)] * 2


def test_an_lp_stopped_by_its_time_limit_has_no_solution_and_no_duals() -> None:
    result = solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=0.0)
    assert result.x is None
    assert result.status == lp.SOLVER_LIMIT_STATUS == 1
    assert result.success is False
    assert "ineqlin" not in result and "eqlin" not in result
    assert "time limit" in result.message.lower()  # scipy's own message, kept


def test_the_default_time_limit_is_read_at_call_time(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(lp, "LP_TIME_LIMIT", 0.0)
    assert solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS).x is None
    # an explicit limit wins over the module default
    assert solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=5.0).x is not None


def test_a_solved_lp_keeps_scipys_result_with_duals() -> None:
    result = solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS)
    assert result.status == 0 and result.success
    np.testing.assert_allclose(result.fun, 1.0)
    np.testing.assert_allclose(result.ineqlin.marginals, [-1.0])
    equality = solve_lp(COST, A_eq=[[1.0, 1.0]], b_eq=[2.0], bounds=BOUNDS)
    np.testing.assert_allclose(equality.fun, 2.0)
    np.testing.assert_allclose(equality.eqlin.marginals, [1.0])


def test_an_infeasible_lp_is_reported_as_such_not_as_stopped() -> None:
    result = solve_lp([1.0], A_ub=[[1.0]], b_ub=[-1.0], bounds=[(0.0, None)])
    assert result.status == 2 and result.x is None


def test_options_reach_highs() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        solve_lp([1.0], bounds=[(0.0, 1.0)], options={"no_such_option": 1.0})
    assert any("no_such_option" in str(w.message) for w in caught)


def test_equilibrate_rows_divides_by_the_largest_magnitude() -> None:
    matrix = np.array([[0.5, -0.25], [-4.0, 2.0], [0.0, 0.0], [np.inf, 1.0], [0.125, 0.0]])
    np.testing.assert_array_equal(equilibrate_rows(matrix), [2.0, 0.25, 1.0, 1.0, 8.0])
    assert equilibrate_rows(np.zeros((0, 3))).shape == (0,)
    assert equilibrate_rows(np.zeros((2, 0))).tolist() == [1.0, 1.0]


def test_the_case_deadline_shortens_the_time_limit_handed_to_highs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    limits: list[float] = []

    def spy(*args: object, options: dict[str, float], **kwargs: object) -> object:
        limits.append(options["time_limit"])
        return linprog(*args, options=options, **kwargs)

    linprog = lp.linprog
    monkeypatch.setattr(lp, "linprog", spy)
    solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=7.0)
    with deadline.limit(1000.0):  # the LP's own limit ends first
        solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=7.0)
    with deadline.limit(3.0):  # the case deadline ends first
        solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=7.0)
    assert limits[:2] == [7.0, 7.0]
    assert 0.0 < limits[2] <= 3.0
    monkeypatch.setattr(deadline, "remaining", lambda: 0.0)  # a deadline that has just passed
    solve_lp(COST, A_ub=A_UB, b_ub=B_UB, bounds=BOUNDS, time_limit=7.0)
    assert limits[3] == lp.MIN_TIME_LIMIT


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
