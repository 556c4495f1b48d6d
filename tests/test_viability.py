"""Viability algorithms against independent oracles: an LP over the horizon written here
(states and inputs as variables, dynamics as equalities), closed forms, and sampled
trajectories of the nonlinear robot."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import linprog

from ftceval.model import LPVModel
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_basins,
    capture_lower_bound,
    shortest_witness,
    verify,
    viability_kernel,
)
from ftceval.viability.steps import combine
from ftceval.viability.witness import lti_impossible

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = ViabilitySettings(max_iterations=30, max_capture_steps=12)


def reach_lp(a, b, x0, x_box, u_box, t_box, k):  # type: ignore[no-untyped-def]
    """Oracle: can x0 be steered into t_box in exactly k steps, staying in x_box?
    Variables [x_1..x_k, u_0..u_{k-1}], dynamics as equality constraints."""
    n, m = b.shape
    nx, nu = n * k, m * k
    rows, rhs = [], []
    for j in range(k):
        row = np.zeros((n, nx + nu))
        row[:, j * n : (j + 1) * n] = np.eye(n)
        if j > 0:
            row[:, (j - 1) * n : j * n] = -a
        row[:, nx + j * m : nx + (j + 1) * m] = -b
        rows.append(row)
        rhs.append(a @ x0 if j == 0 else np.zeros(n))
    bounds = []
    for j in range(k):
        box = t_box if j == k - 1 else x_box
        bounds += list(zip(box[0], box[1], strict=True))
    bounds += list(zip(np.tile(u_box[0], k), np.tile(u_box[1], k), strict=True))
    if k == 0:
        return bool(np.all(x0 >= t_box[0]) and np.all(x0 <= t_box[1]))
    res = linprog(
        np.zeros(nx + nu),
        A_eq=np.vstack(rows),
        b_eq=np.concatenate(rhs),
        bounds=bounds,
        method="highs",
    )
    return res.status == 0


def oracle_min_steps(a, b, x0, x_box, u_box, t_box, cap):  # type: ignore[no-untyped-def]
    for k in range(cap + 1):
        if reach_lp(a, b, x0, x_box, u_box, t_box, k):
            return k
    return None


@st.composite
def lti_problems(draw: st.DrawFn):  # type: ignore[no-untyped-def]
    seed = draw(st.integers(0, 10**6))
    n = draw(st.integers(2, 3))
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.25 * rng.standard_normal((n, n))
    b = rng.standard_normal((n, 1))
    x0 = rng.uniform(-3, 3, n)
    return a, b, x0


def _lti(a, b, x_box, u_box):  # type: ignore[no-untyped-def]
    """A disturbance-free LTI System with state box ``x_box`` and input box ``u_box``."""
    model = LPVModel.from_matrices(a, b)
    boxes = [tuple(np.asarray(v, dtype=float) for v in box) for box in (x_box, u_box)]
    return System(model, boxes[0], boxes[1], (np.zeros(0), np.zeros(0)))


def _system(a, b, x_half=5.0, u_half=1.0):  # type: ignore[no-untyped-def]
    n, m = np.atleast_2d(b).shape
    return _lti(
        a,
        b,
        (-x_half * np.ones(n), x_half * np.ones(n)),
        (-u_half * np.ones(m), u_half * np.ones(m)),
    )


@given(lti_problems())
def test_frozen_lti_capture_steps_equal_the_lp_oracle(problem) -> None:  # type: ignore[no-untyped-def]
    a, b, x0 = problem
    n = a.shape[0]
    assume(abs(np.linalg.det(a)) >= 1e-3)
    system = _system(a, b)
    target = (-0.5 * np.ones(n), 0.5 * np.ones(n))
    operator = backward_operator(system, SETTINGS)
    basins = capture_basins(operator, Zonotope.from_bounds(*target), system.state_zonotope(), 10)
    lower = capture_lower_bound(
        basins, Zonotope.point(x0), lambda k: lti_impossible(system, x0, k, target)
    )
    witness = None
    if lower.value is not None:
        witness = shortest_witness([system], Zonotope.point(x0), target, lower.value, 10, 1e-6)
    steps = combine(lower, witness)  # raises if lower > upper
    truth = oracle_min_steps(a, b, x0, system.states, system.inputs, target, 10)
    if truth is None:
        assert steps.upper is None
    else:
        # exact: the basins and the certified Farkas test rule out every k below the truth,
        # and the LP witness is exact for LTI systems
        assert steps.lower == truth
        assert steps.upper == truth


@given(lti_problems(), st.integers(1, 4))
def test_points_that_reach_the_target_in_k_steps_lie_in_the_k_step_basin(problem, k) -> None:  # type: ignore[no-untyped-def]
    a, b, x0 = problem
    assume(abs(np.linalg.det(a)) >= 1e-3)
    n = a.shape[0]
    system = _system(a, b)
    target = (-0.5 * np.ones(n), 0.5 * np.ones(n))
    assume(reach_lp(a, b, x0, system.states, system.inputs, target, k))
    basins = capture_basins(
        backward_operator(system, SETTINGS),
        Zonotope.from_bounds(*target),
        system.state_zonotope(),
        k,
    )
    basin = basins.basins[k]
    assert basin is not None and basin.membership(x0).status != "outside"


@given(lti_problems())
def test_states_that_reach_an_equilibrium_lie_in_the_kernel(problem) -> None:  # type: ignore[no-untyped-def]
    a, b, x0 = problem
    assume(abs(np.linalg.det(a)) >= 1e-3)
    n = a.shape[0]
    system = _system(a, b)
    # the origin with u = 0 is an equilibrium inside X: reaching it keeps the state viable
    assume(reach_lp(a, b, x0, system.states, system.inputs, (np.zeros(n), np.zeros(n)), 12))
    kernel = viability_kernel(backward_operator(system, SETTINGS))
    assert kernel.kernel is not None
    assert kernel.kernel.membership(x0).status != "outside"


def test_scalar_system_matches_the_closed_form() -> None:
    # x+ = 0.9 x + u, u in [0, 1], from 0 into [5, 5.2]: after k steps at most (1-0.9^k)/0.1
    system = _lti([[0.9]], [[1.0]], ([-10.0], [10.0]), ([0.0], [1.0]))
    closed_form = int(np.ceil(np.log(1 - 5.0 * 0.1) / np.log(0.9)))
    target = (np.array([5.0]), np.array([5.2]))
    basins = capture_basins(
        backward_operator(system, SETTINGS),
        Zonotope.from_bounds(*target),
        system.state_zonotope(),
        12,
    )
    lower = capture_lower_bound(basins, Zonotope.point([0.0]))
    witness = shortest_witness([system], Zonotope.point([0.0]), target, lower.value or 0, 12, 1e-6)
    assert lower.value == closed_form == 7
    assert witness is not None and witness.steps == closed_form


def test_empty_kernel_is_proven() -> None:
    # x+ = 2 x + u with u in [5, 6]: every state is pushed out of [-1, 1] within a few steps
    system = _lti([[2.0]], [[1.0]], ([-1.0], [1.0]), ([5.0], [6.0]))
    result = viability_kernel(backward_operator(system, SETTINGS))
    assert result.empty and result.stop == "empty"


def test_verify_rejects_tampered_witnesses() -> None:
    system = _system(np.eye(2), np.array([[1.0], [0.0]]))
    target = (np.array([0.9, -0.1]), np.array([1.1, 0.1]))
    start = Zonotope.point([0.0, 0.0])
    assert verify(system, start, np.array([[1.0]]), target) is not None
    assert verify(system, start, np.array([[1.5]]), target) is None  # input out of bounds
    assert verify(system, start, np.array([[0.5]]), target) is None  # misses the target
    assert (
        verify(system, Zonotope.from_bounds([-0.2, 0], [0.2, 0]), np.array([[1.0]]), target) is None
    )


@functools.cache
def _robot():  # type: ignore[no-untyped-def]
    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = s.case("healthy")
    system = System(
        s.model,
        (s.states.lower, s.states.upper),
        (case.inputs.lower, case.inputs.upper),
        (s.disturbances.lower, s.disturbances.upper),
    )
    settings = ViabilitySettings(input_pieces=16, max_capture_steps=2)
    basins = capture_basins(
        backward_operator(system, settings), s.target.zonotope(), system.state_zonotope(), 2
    )
    return s, system, basins


@given(st.integers(0, 10**6))
def test_robot_points_one_and_two_steps_before_the_target_lie_in_the_basins(seed: int) -> None:
    s, system, basins = _robot()
    rng = np.random.default_rng(seed)
    d = s.disturbances.lower
    checked = 0
    for k in (1, 2):
        y = rng.uniform(s.target.lower, s.target.upper)
        inputs = rng.uniform(system.inputs[0], system.inputs[1], size=(k, 2))
        x = y.copy()
        for u in inputs[::-1]:  # invert x+ = x + B(x) u + Bd(x) d by fixed-point iteration
            z = x.copy()
            for _ in range(200):
                z = x - (s.model.step(z, u, d) - z)
            x = z
        path = [x]
        for u in inputs:
            path.append(s.model.step(path[-1], u, d))
        if not np.allclose(path[-1], y, atol=1e-9) or not all(
            np.all(p >= s.states.lower) and np.all(p <= s.states.upper) for p in path
        ):
            continue
        basin = basins.basins[k]
        assert basin is not None and basin.membership(x).status != "outside"
        checked += 1
    assert checked >= 1  # the inversion converges (Ts |omega| < 1): the property is exercised


PAPER_CASES = [
    # file, case, verdict, lower, upper (recorded; see the README for the comparison)
    ("pasteurization/heater-10steps.yaml", "P-max-500", "not_tolerant", 16, 16),
    ("pasteurization/heater-10steps.yaml", "P-max-1000", "tolerant", 6, 6),
    ("pasteurization/heater-5steps.yaml", "P-max-500", "not_tolerant", 16, 16),
    ("pasteurization/heater-5steps.yaml", "P-max-1000", "not_tolerant", 6, 6),
]


@pytest.mark.parametrize(("file", "case", "verdict", "lower", "upper"), PAPER_CASES)
def test_paper_pasteurization_cases_through_the_library(file, case, verdict, lower, upper) -> None:  # type: ignore[no-untyped-def]
    from ftceval.viability import assess_case

    s = load_scenario(ROOT / "scenarios" / file)
    result = assess_case(s, s.case(case))
    assert (result.verdict, result.capture.lower, result.capture.upper) == (verdict, lower, upper)


QUASI_LPV_WITH_PARAMETER = Path(__file__).parent / "analysis-scenarios" / "bilinear.yaml"


@functools.cache
def _bilinear():  # type: ignore[no-untyped-def]
    s = load_scenario(QUASI_LPV_WITH_PARAMETER)
    model = s.model
    system = System(
        model,
        (s.states.lower, s.states.upper),
        (s.inputs.lower, s.inputs.upper),
        (np.zeros(0), np.zeros(0)),
        tuple(model.parameter_cells(2)),
    )
    basins = capture_basins(
        backward_operator(system, ViabilitySettings(input_pieces=8)),
        s.target.zonotope(),
        system.state_zonotope(),
        2,
    )
    return s, basins


@given(st.integers(0, 10**6))
def test_quasi_lpv_with_a_parameter_contains_pre_images_between_grid_points(seed: int) -> None:
    s, basins = _bilinear()
    rng = np.random.default_rng(seed)
    for k in (1, 2):
        p = rng.uniform(0.5, 1.5)  # anywhere in the range, not only on the grid
        y = rng.uniform(s.target.lower, s.target.upper)
        inputs = rng.uniform(-2, 2, size=(k, 1))
        x = y.copy()
        for u in inputs[::-1]:
            z = x.copy()
            for _ in range(300):
                z = x - (s.model.step(z, u, np.zeros(0), {"p": p}) - z)
            x = z
        forward = x
        for u in inputs:
            forward = s.model.step(forward, u, np.zeros(0), {"p": p})
        assert np.allclose(forward, y, atol=1e-9)  # x really is a k-step pre-image of y
        if not (np.all(np.abs(x) <= 3)):
            continue
        basin = basins.basins[k]
        assert basin is not None and basin.membership(x).status != "outside"


def test_mean_value_enclosure_of_the_robot_witness_is_tighter_than_boxing() -> None:
    """The claim behind the robot's tolerant verdict, measured: propagating E0 under the
    5-step witness with the mean-value form ends inside the 0.05 target, with radii below
    those of boxing B(x) u with interval matrices (about 0.0198 vs 0.0232 in e_y)."""
    from ftceval.sets import IntervalMatrix
    from ftceval.viability.evaluation import case_system
    from ftceval.viability.witness import find_witness

    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    case = s.case("omega-0.2")
    target = (s.target.lower, s.target.upper)
    d = (s.disturbances.lower, s.disturbances.upper)
    witness = find_witness(case_system(s, case), case.initial.zonotope(), 5, target, 1e-6)
    assert witness is not None
    mean_value = boxed = case.initial.zonotope()
    for u in witness.sequences[0]:
        mean_value = s.model.step_enclosure(mean_value, u, d, {}).reduce(20)
        a, b, bd = s.model._discrete_intervals({}, boxed.interval_hull())
        boxed = (
            (IntervalMatrix(a.lo, a.hi) @ boxed)
            + (IntervalMatrix(b.lo, b.hi) @ Zonotope.point(u))
            + (IntervalMatrix(bd.lo, bd.hi) @ Zonotope.point(d[0]))
        ).reduce(20)
    assert np.all(mean_value.radius()[:2] < 0.05)
    assert np.all(mean_value.radius()[:2] < 0.9 * boxed.radius()[:2])
