"""Soundness against the scenario's data where floats are not the data: the float zonotope
of a box, the start of a witness, the replay's viability, an overflowing step (a red-team
review of the witness check). Each test fails on the code before its fix."""

from __future__ import annotations

import textwrap
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.model.checks import neumann
from ftceval.model.discretisation import interval_expm
from ftceval.model.interval import Interval
from ftceval.replay.witness import replay_witness
from ftceval.rounding import difference_up, sum_bounds
from ftceval.scenario import load_text
from ftceval.sets import Zonotope
from ftceval.viability import System, assess_scenario
from ftceval.viability.horizon import Horizon, infeasible
from ftceval.viability.reach import reach_exclusions
from ftceval.viability.witness import _vertices, verify
from tests.strategies import dynamics_model

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@given(st.lists(st.tuples(finite, finite), min_size=1, max_size=3))
def test_the_zonotope_of_a_box_contains_the_box_in_exact_arithmetic(pairs: list) -> None:
    lo = np.array([min(p) for p in pairs])
    hi = np.array([max(p) for p in pairs])
    box = Zonotope.from_bounds(lo, hi)
    radius = np.abs(box.generators).sum(axis=1)
    for i in range(len(lo)):
        centre, r = Fraction(box.center[i]), Fraction(radius[i])
        assert centre - r <= Fraction(lo[i]) and centre + r >= Fraction(hi[i])
        # and it is tight: the centre's rounding (half an ulp of the larger bound) and one ulp
        ulp = Fraction(np.spacing(max(abs(lo[i]), abs(hi[i]))))
        assert r - (Fraction(hi[i]) - Fraction(lo[i])) / 2 <= 2 * ulp


def test_the_zonotope_of_a_box_with_a_float_midpoint_is_the_box() -> None:
    box = Zonotope.from_bounds([-1.0, 2.0, 3.0], [1.0, 6.0, 3.0])
    assert box.center.tolist() == [0.0, 4.0, 3.0]
    assert box.generators.tolist() == [[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]]


@given(st.lists(st.tuples(finite, finite), min_size=1, max_size=3))
def test_the_vertices_of_a_box_zonotope_bracket_the_box(pairs: list) -> None:
    # the per-vertex witness covers the convex hull of these pieces: it must hold the box
    lo = np.array([min(p) for p in pairs])
    hi = np.array([max(p) for p in pairs])
    pieces = _vertices(Zonotope.from_bounds(lo, hi))
    low = np.min([p.interval_hull()[0] for p in pieces], axis=0)
    high = np.max([p.interval_hull()[1] for p in pieces], axis=0)
    assert np.all(low <= lo) and np.all(high >= hi)


def _assess(text: str):  # type: ignore[no-untyped-def]
    return assess_scenario(load_text(textwrap.dedent(text))).cases[0]


def test_an_initial_box_inside_x_is_not_outside_x_by_its_float_hull() -> None:
    # fl(fl(0.4) - fl(0.3)) < 0.1: the float hull of the zonotope of [0.1, 0.7] is below X's
    # bound 0.1, and that hull was what the "outside X, never capturable" test read. Truth:
    # u = 1, then u = 1.5 - x_1 (clipped) bring every point into [2, 3] in 2 steps.
    case = _assess(
        """
        name: hull-one-ulp
        model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}
        constraints: {states: {lower: [0.1], upper: [5]}, inputs: {lower: [-1], upper: [1]}}
        target: {lower: [2], upper: [3]}
        initial: {lower: [0.1], upper: [0.7]}
        specification: {max_steps: 4}
        """
    )
    assert (case.verdict, case.capture.lower, case.capture.upper) == ("tolerant", 2, 2)


def _replay_scenario(specification: str):  # type: ignore[no-untyped-def]
    return load_text(
        textwrap.dedent(
            """
            name: replay-viability
            model:
              states: [x]
              inputs: [u]
              A: [[1.5]]
              B: [["0.1*(1 + 0.01*x**2)"]]
            constraints: {states: {lower: [-1], upper: [1]}, inputs: {lower: [-1], upper: [1]}}
            target: {lower: [0.5], upper: [0.6]}
            initial: {point: [0.3]}
            mpc: {horizon: 5, Q: [1], R: [0.1], duration: 3}
            """
        )
        + f"specification: {specification}\n"
    )


def test_the_replay_witness_respects_stay_viable() -> None:
    # x+ = 1.5 x + 0.1 (1 + 0.01 x^2) u, |u| <= 1, X = [-1, 1]: every x > 0.21 grows until it
    # leaves X, so T = [0.5, 0.6] holds no viable state; with stay_viable no capture counts.
    # The replay's open-loop check ignored it and upgraded the case to tolerant.
    viable = _replay_scenario("{max_steps: 3, stay_viable: true}")
    assert replay_witness(viable, viable.cases[0]) is None
    # the same replay without stay_viable is a witness (the test can fail)
    plain = _replay_scenario("{max_steps: 3}")
    assert replay_witness(plain, plain.cases[0]) is not None


def test_verify_refuses_a_set_whose_step_overflows() -> None:
    # exp(710) overflows: the step's enclosure is not finite; verify refused a point start
    # but raised ValueError (building a zonotope from inf) for a set start
    model = dynamics_model({"x": "exp(x) + u", "y": "y"})
    box = (np.full(2, -1e3), np.full(2, 1e3))
    system = System(model, box, (np.array([-1.0]), np.array([1.0])), (np.zeros(0), np.zeros(0)))
    for start in (Zonotope.point([710.0, 0.0]), Zonotope(np.array([710.0, 0.0]), 0.1 * np.eye(2))):
        with np.errstate(over="ignore"):
            assert verify(system, start, np.array([[0.0]]), box) is None


flint = pytest.importorskip("flint")


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 3).flatmap(
        lambda n: st.lists(st.floats(-60, 60), min_size=n * n, max_size=n * n).map(
            lambda v: np.array(v).reshape(1, round(len(v) ** 0.5), -1)
        )
    )
)
def test_interval_expm_contains_the_arb_exponential(matrix: np.ndarray) -> None:
    # the rigorous exponential (python-flint arb, 200 bits) of the float matrix lies inside
    enclosure = interval_expm(Interval.point(matrix))
    n = matrix.shape[-1]
    flint.ctx.prec = 200
    exact = flint.arb_mat([[flint.arb(float(v)) for v in row] for row in matrix[0]]).exp()
    for i in range(n):
        for j in range(n):
            ball = exact[i, j]
            assert ball.lower() >= flint.arb(float(enclosure.lo[0, i, j]))
            assert ball.upper() <= flint.arb(float(enclosure.hi[0, i, j]))


def _euler_model() -> LPVModel:
    # x' = -10 x + u, Euler T = 0.1: fl(1 + fl(0.1 * -10)) = 0, the exact 1 + 0.1_f (-10) is
    # -5.55e-17 (design §2: the map of the parsed numbers)
    base = LPVModel.from_matrices([[-10.0]], [[1.0]])
    return replace(base, time="continuous", discretization="euler", sample_time=0.1)


def test_the_lti_witness_check_bounds_the_error_of_the_float_discrete_matrices() -> None:
    model = _euler_model()
    assert model.discrete_matrices({})[0][0, 0, 0] == 0.0  # the float matrix is not exact
    states = (np.array([-2e11]), np.array([2e11]))
    system = System(model, states, (np.array([-1.0]), np.array([1.0])), (np.zeros(0), np.zeros(0)))
    start, inputs, target = (
        Zonotope.point([1e11]),
        np.array([[0.0]]),
        (np.array([-1e-20]), np.array([1.0])),
    )
    exact = Fraction(1e11) + Fraction(0.1) * (Fraction(-10.0) * Fraction(1e11))
    assert not Fraction(-1e-20) <= exact  # x_1 = -5.55e-6 misses the target
    assert verify(system, start, inputs, target) is None
    # a target that holds the exact x_1 is still proven (the bound is small)
    assert verify(system, start, inputs, (np.array([-1e-4]), np.array([1.0]))) is not None


def test_a_zero_order_hold_witness_rests_on_a_guaranteed_exponential() -> None:
    # x' = [[0, w], [-w, 0]] x + [0, w]' u, w = 1000, T = 1: scipy's expm is 8e-12 off; a
    # target of radius 1e-6 around the float end state (u = 0.5) from (1e6, 0) holds no exact
    # end state for any u in [-1, 1] (arb); the float check accepted it
    base = LPVModel.from_matrices([[0.0, 1000.0], [-1000.0, 0.0]], [[0.0], [1000.0]])
    model = replace(base, time="continuous", discretization="zoh", sample_time=1.0)
    states = (np.full(2, -1e7), np.full(2, 1e7))
    system = System(model, states, (np.array([-1.0]), np.array([1.0])), (np.zeros(0), np.zeros(0)))
    start, inputs = Zonotope.point([1e6, 0.0]), np.array([[0.5]])
    end = (
        model.discrete_matrices({})[0][0] @ [1e6, 0.0]
        + model.discrete_matrices({})[1][0, :, 0] * 0.5
    )
    target = (end - 1e-6, end + 1e-6)
    assert verify(system, start, inputs, target) is None
    # with a target that the enclosure's width allows the witness stands
    assert verify(system, start, inputs, (end - 1e-2, end + 1e-2)) is not None


@settings(max_examples=60, deadline=None)
@given(
    st.integers(2, 3).flatmap(
        lambda n: st.tuples(
            st.lists(st.floats(-4, 4), min_size=n * n, max_size=n * n),
            st.floats(1e-12, 1e-3),
        )
    )
)
def test_the_neumann_residual_bound_holds_in_exact_arithmetic(data: tuple) -> None:
    # an ill-conditioned midpoint: a rank-one matrix plus a small perturbation. The float
    # residual |I - M mid| is rounding noise there, below the exact one; Rohn's test (q < 1)
    # and the interval inverse rest on Fb bounding the exact residual.
    values, eps = data
    n = round(len(values) ** 0.5)
    v = np.array(values[:n]) + 1.0
    mid = np.outer(v, v) + eps * np.array(values).reshape(n, n)
    m, f_bound, _ = neumann(mid, np.zeros((n, n)))
    if not np.all(np.isfinite(m)):
        return  # refused as too ill-conditioned: nothing claimed
    for i in range(n):
        for j in range(n):
            exact = (i == j) - sum(Fraction(m[i, k]) * Fraction(mid[k, j]) for k in range(n))
            assert abs(exact) <= Fraction(f_bound[i, j])


def test_horizon_and_reach_certificates_bound_the_underflow_of_their_products() -> None:
    # x1 = a x0 + sum b_i u_i at subnormal scale: the target point 3 * 2^-1074 is reached
    # exactly (u_i = s 2^-1074, s = 0.854), but every product 0.49 * 2^-1074 underflows with
    # an absolute error the relative slacks miss: both certificates excluded k = 1
    tiny = 2.0**-1074
    a, b = np.array([[0.49]]), np.full((1, 6), 0.49)
    inputs = Zonotope(np.zeros(6), tiny * np.eye(6))
    target = Zonotope(np.array([3 * tiny]), np.zeros((1, 1)))
    states = (np.array([-1.0]), np.array([1.0]))
    x0 = np.array([tiny])
    s = (3 * Fraction(tiny) - Fraction(0.49) * Fraction(tiny)) / (
        6 * Fraction(0.49) * Fraction(tiny)
    )
    assert -1 <= s <= 1  # the exact trajectory exists
    problem = Horizon((a, b, np.zeros((1, 0))), inputs, None, states, target)
    assert not infeasible(problem, x0, np.array([[1.0]]))
    reach = reach_exclusions((a, b, np.zeros((1, 0))), inputs, None, x0, target, states)
    assert [next(reach).exclusion for _ in range(2)][1] is None


@given(finite, finite)
def test_sum_bounds_and_difference_up_bracket_the_exact_value(a: float, b: float) -> None:
    lo, hi = sum_bounds(np.array(a), np.array(b))
    exact = Fraction(a) + Fraction(b)
    assert Fraction(float(lo)) <= exact <= Fraction(float(hi))
    assert float(hi) - float(lo) <= 2 * np.spacing(abs(a) + abs(b))  # tight: a neighbour
    assert Fraction(float(difference_up(np.array(a), np.array(b)))) >= Fraction(a) - Fraction(b)
