"""The not_tolerant side against the exact discrete matrices (design §2-§4): the float
matrices of an Euler or ``dynamics:`` model are not the data, and the LTI backward step,
the horizon and reach certificates and the Farkas test must not exclude what the exact
step reaches. Points and trajectories are sampled and stepped in rational arithmetic
(Fraction) with the exact matrices ``I + T A`` of the parsed numbers, at adversarial
magnitudes (states up to 1e11, Euler entries that cancel to 0 in floats). Each test fails
on the code before the pads (checked by planting the old behaviour back)."""

from __future__ import annotations

import textwrap
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.scenario import load_text
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import System, assess_scenario
from ftceval.viability.backward import backward_operator, forward_matrices
from ftceval.viability.horizon import (
    ForwardMatrices,
    Horizon,
    _data_slack,
    horizon_membership,
    magnitude,
    step_error,
)
from ftceval.viability.reach import reach_exclusions
from ftceval.viability.settings import ViabilitySettings
from ftceval.viability.witness import _invariant_radius, lti_impossible

F = Fraction

# Euler pairs (T, a) whose fl(1 + fl(T a)) cancels or nearly cancels: the exact 1 + T a of
# the parsed numbers is off by up to 1e-16 from the float entry
EULER = [(0.1, -10.0), (0.3, -10.0 / 3.0), (0.01, -100.0), (0.1, -9.99), (0.7, -1.0 / 0.7)]


def _euler(a: list[list[float]], b: list[list[float]], ts: float) -> LPVModel:
    base = LPVModel.from_matrices(np.array(a), np.array(b))
    return replace(base, time="continuous", discretization="euler", sample_time=ts)


def _exact(model: LPVModel) -> tuple[list[list[Fraction]], list[list[Fraction]]]:
    """The exact Euler matrices ``I + T A``, ``T B`` of the float entries (a discrete
    model: the entries)."""
    a, b = model.a.constant, model.b.constant
    assert a is not None and b is not None
    n, m = b.shape
    if model.time == "discrete":
        return [[F(float(v)) for v in row] for row in a], [[F(float(v)) for v in row] for row in b]
    t = F(model.sample_time)
    ad = [[F(i == j) + t * F(float(a[i, j])) for j in range(n)] for i in range(n)]
    bd = [[t * F(float(b[i, j])) for j in range(m)] for i in range(n)]
    return ad, bd


def _step(ad: list, bd: list, x: list[Fraction], u: list[Fraction]) -> list[Fraction]:
    return [
        sum((ad[i][j] * x[j] for j in range(len(x))), F(0))
        + sum((bd[i][j] * u[j] for j in range(len(u))), F(0))
        for i in range(len(ad))
    ]


def _box_around(point: list[Fraction]) -> tuple[np.ndarray, np.ndarray]:
    """A float box of a few ulps that contains the exact ``point``."""
    mid = np.array([float(v) for v in point])
    return np.nextafter(np.nextafter(mid, -np.inf), -np.inf), np.nextafter(
        np.nextafter(mid, np.inf), np.inf
    )


# inputs at the bounds of U half the time: where the exact step leaves the float reach
_inputs = st.one_of(st.sampled_from([F(-1), F(1)]), st.fractions(-1, 1, max_denominator=1000))


@st.composite
def cancelling_systems(draw: st.DrawFn) -> tuple[System, list[Fraction], list[Fraction]]:
    """A 1- or 2-state Euler system with a cancelling diagonal entry, a state box up to
    1e11 and an exact state and input inside X and U."""
    n = draw(st.integers(1, 2))
    ts, a = draw(st.sampled_from(EULER))
    coupling = draw(st.sampled_from([0.0, 0.5, -1.25]))
    matrix = [[a, coupling], [0.0, draw(st.sampled_from([a, -1.0, 0.5]))]][:n]
    matrix = [row[:n] for row in matrix]
    model = _euler(matrix, [[1.0]] + [[0.25]] * (n - 1), ts)
    size = draw(st.sampled_from([1.0, 1e6, 1e11]))
    states = (np.full(n, -size), np.full(n, size))
    system = System(model, states, (np.array([-1.0]), np.array([1.0])), (np.zeros(0),) * 2)
    fractions = st.fractions(-1, 1, max_denominator=1000)
    x = [F(float(size * draw(fractions))) for _ in range(n)]  # a float start
    return system, x, [draw(_inputs)]


def _assess(text: str):  # type: ignore[no-untyped-def]
    return assess_scenario(load_text(textwrap.dedent(text))).cases[0]


def _euler_scenario(
    name: str, model: str, states: str, target: str, x0: float, specification: str, sets: str
) -> str:
    """A one-state Euler scenario (T = 0.1, ``|u| <= 1``): ``model`` its model lines
    (``A``/``B`` or ``dynamics``), ``states`` and ``target`` the bounds' YAML, ``x0`` the
    initial point."""
    return f"""
    name: {name}
    model:
      time: continuous
      discretization: euler
      sample_time: 0.1
      states: [x]
      inputs: [u]
      {model}
    constraints: {{states: {states}, inputs: {{lower: [-1], upper: [1]}}}}
    target: {target}
    initial: {{lower: [{x0}], upper: [{x0}]}}
    specification: {specification}
    analysis: {{sets: {sets}}}
    """


def _r12(model: str = "A: [[-10]]\n      B: [[1]]") -> str:
    return _euler_scenario(
        "r12",
        model,
        "{lower: [-1e12], upper: [1e12]}",
        "{lower: [0.10001], upper: [0.1001]}",
        -5e11,
        "{max_steps: 3}",
        "constrained",
    )


def test_r12_an_euler_cancellation_is_not_proven_never_capturable() -> None:
    # fl(1 + fl(0.1 * -10)) = 0 but the exact entry is -5.55e-17: from -5e11, u = 1 reaches
    # 0.1 + 2.78e-5, inside the target, in one step. It was not_tolerant ("> 20 steps").
    ad, bd = _exact(_euler([[-10.0]], [[1.0]], 0.1))
    end = _step(ad, bd, [F(-5e11)], [F(1)])[0]
    assert F(0.10001) <= end <= F(0.1001)
    case = _assess(_r12())
    assert case.verdict != "not_tolerant"
    assert case.capture.lower is not None and case.capture.lower <= 1


def test_r2d_a_linear_dynamics_model_carries_the_error_of_its_float_jacobian() -> None:
    # the same map written as model.dynamics: its LTI form (model.dynamics.linear_form) had
    # the float Jacobian 0 as exact
    text = _r12('dynamics: {x: "-10*x + u"}')
    case = _assess(text)
    assert case.verdict != "not_tolerant"
    model = load_text(textwrap.dedent(text)).model  # the loader's linear_form
    assert isinstance(model, LPVModel) and model.origin is not None
    assert model.a.constant is not None
    assert model.a.constant[0, 0] == 0.0  # the float Jacobian cancels
    a, b, _ = model.matrix_intervals({})
    exact = 1 + F(0.1) * F(-10.0)
    assert F(float(a.lo[0, 0])) <= exact <= F(float(a.hi[0, 0])) and exact != 0
    assert F(float(b.lo[0, 0])) <= F(0.1) <= F(float(b.hi[0, 0]))


def _exact_and_float_steps(
    system: System, forward: ForwardMatrices, x: list[Fraction], u: list[Fraction]
) -> tuple[list[Fraction], list[Fraction]]:
    """The step from ``x`` under ``u`` in exact arithmetic on the exact discrete matrices
    and on the float ones (``forward``)."""
    ad, bd = _exact(system.model)  # type: ignore[arg-type]
    floats = [[[F(float(v)) for v in row] for row in m] for m in (forward.a, forward.b)]
    return _step(ad, bd, x, u), _step(floats[0], floats[1], x, u)


@settings(max_examples=80, deadline=None)
@given(cancelling_systems())
def test_step_error_bounds_the_exact_step_minus_the_float_step(data: tuple) -> None:
    system, x, u = data
    forward = forward_matrices(system)
    exact, float_step = _exact_and_float_steps(system, forward, x, u)
    lo, hi = system.states
    error = step_error(forward, np.maximum(np.abs(lo), np.abs(hi)), np.ones(1), None)
    for i, value in enumerate(exact):
        assert abs(value - float_step[i]) <= F(float(error[i]))
    # magnitude bounds |z| over a zonotope (here the state box)
    assert all(
        F(float(m)) >= abs(v) for m, v in zip(magnitude(system.state_zonotope()), x, strict=True)
    )


def _within_holds(system: System, x: list[Fraction], u: list[Fraction]) -> None:
    """x in S and u in U with the exact step in K (a few ulps around it): the computed
    ``Pre(K) ∩ S`` must hold x. Its rows are ``[fl([A B] G_J) -G_goal] (xi, eta) =
    fl(c_goal - fl([A B] c_J))``; with K and the pad boxes (diagonal generators) the goal
    factors exist iff ``|fl([A B] G_J) xi - b|_i <= r_K,i + p_i``, checked exactly."""
    n = system.model.n_states
    ad, bd = _exact(system.model)  # type: ignore[arg-type]
    goal = Zonotope.from_bounds(*_box_around(_step(ad, bd, x, u)))
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    step = operator.within(ConstrainedZonotope.from_zonotope(goal), viable).set
    s, uz = system.state_zonotope(), system.input_zonotope()
    xi = [(x[i] - F(s.center[i])) / F(s.generators[i, i]) for i in range(n)]
    xi += [(u[0] - F(uz.center[0])) / F(uz.generators[0, 0])]
    joint = len(xi)
    rows, rhs = step.A[-n:], step.b[-n:]
    for i in range(n):
        value = sum((F(rows[i, j]) * xi[j] for j in range(joint)), F(0)) - F(rhs[i])
        assert abs(value) <= sum((abs(F(v)) for v in rows[i, joint:]), F(0))
        # and the point itself is the projection of those factors
        point = F(step.center[i]) + sum(
            (F(step.generators[i, j]) * xi[j] for j in range(joint)), F(0)
        )
        assert point == x[i]


@settings(max_examples=80, deadline=None)
@given(cancelling_systems())
def test_the_constrained_lti_step_holds_every_exact_pre_image_point(data: tuple) -> None:
    _within_holds(*data)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.1, 1.0), st.floats(-1.0, 1.0), st.sampled_from([1e6, 1e11]))
def test_the_constrained_step_pads_the_rounding_of_its_rows(
    a: float, s: float, size: float
) -> None:
    # exact data (discrete x+ = a x + u), but a x + u cancels: the rows' rounding
    # (fl(a r_S) xi) is far above the width of K, so only the rounding pad holds x
    model = LPVModel.from_matrices([[a]], [[1.0]])
    box = (np.array([-size]), np.array([size]))
    system = System(model, box, box, (np.zeros(0),) * 2)
    x = F(float(s * size))
    _within_holds(system, [x], [F(float(-a * float(x)))])


def _apply_holds(system: System, points: list[tuple[Fraction, Fraction]]) -> None:
    """1-D: every exact ``x`` whose exact step with ``u`` lies in K (a few ulps around it)
    lies in the hull of the computed ``Pre(K)`` (exact for one dimension), in rationals."""
    ad, bd = _exact(system.model)  # type: ignore[arg-type]
    operator = backward_operator(system, ViabilitySettings())
    for x, u in points:
        pre = operator.apply(Zonotope.from_bounds(*_box_around(_step(ad, bd, [x], [u]))))
        centre = F(pre.center[0])
        radius = sum((abs(F(v)) for v in pre.generators[0]), F(0))
        assert centre - radius <= x <= centre + radius


def _scalar(model: LPVModel, states: float, inputs: float) -> System:
    return System(
        model,
        (np.array([-states]), np.array([states])),
        (np.array([-inputs]), np.array([inputs])),
        (np.zeros(0),) * 2,
    )


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([(0.1, -9.99), (0.3, -3.33), (0.7, -1.4)]), st.sampled_from([1e6, 1e11]))
def test_the_zonotope_lti_step_holds_every_exact_pre_image_point(pair: tuple, size: float) -> None:
    # 1-D Euler, A regular in floats but off from the exact 1 + T a by the rounding
    ts, a = pair
    system = _scalar(_euler([[a]], [[1.0]], ts), size, 1.0)
    _apply_holds(
        system,
        [(F(size), F(1)), (F(-size), F(-1)), (F(size) / 3, F(0)), (F(-size) / 7, F(1))],
    )


@settings(max_examples=80, deadline=None)
@given(st.floats(1.0, 10.0), st.sampled_from([1e6, 1e11]), st.integers(-40, 40))
def test_the_zonotope_step_bounds_its_inverse_and_rounding(a: float, size: float, j: int) -> None:
    # exact data (discrete x+ = a x + u), x at the edge of Pre(K) (u = u_max): a x + u_max
    # cancels to some ulps of the size, so the inverse's error (|1/a - fl(1/a)| size) and the
    # rounding of the products exceed K's width
    system = _scalar(LPVModel.from_matrices([[a]], [[1.0]]), size, size)
    edge = float(-size / a)
    x = F(edge) + j * F(np.spacing(edge))
    _apply_holds(system, [(x, F(size)), (-x, F(-size))])


def _trajectory(
    system: System, x0: list[Fraction], inputs: list[list[Fraction]]
) -> list[list[Fraction]]:
    ad, bd = _exact(system.model)  # type: ignore[arg-type]
    states = [x0]
    for u in inputs:
        states.append(_step(ad, bd, states[-1], u))
    return states


@settings(max_examples=60, deadline=None)
@given(cancelling_systems(), st.integers(1, 3), st.data())
def test_no_certificate_excludes_an_exact_trajectory(data: tuple, steps: int, draw) -> None:  # type: ignore[no-untyped-def]
    # an exact trajectory through X ends in a target of a few ulps around its end: the
    # horizon LP, the Farkas test and the forward reach must not exclude its k
    system, x0, u0 = data
    more = [[draw.draw(_inputs)] for _ in range(steps - 1)]
    path = _trajectory(system, x0, [u0, *more])
    lo, hi = system.states
    if any(not (F(lo[i]) <= v <= F(hi[i])) for x in path for i, v in enumerate(x)):
        return  # leaves X: not a capture trajectory (T lies in X, Definition 2.2)
    start = np.array([float(v) for v in x0])  # exact: x0 is a float
    _not_excluded(system, start, steps, _box_around(path[-1]))


def _not_excluded(
    system: System, start: np.ndarray, steps: int, target: tuple[np.ndarray, np.ndarray]
) -> None:
    """The horizon LP, the Farkas test and the forward reach leave ``steps`` open for a
    target that holds an exact end state from ``start``."""
    assert lti_impossible(system, start, steps, target) is False
    disturbances = system.disturbance_zonotope() if system.model.n_disturbances else None
    problem = Horizon(
        forward_matrices(system),
        system.input_zonotope(),
        disturbances,
        system.states,
        Zonotope.from_bounds(*target),
    )
    assert horizon_membership(problem, start, steps).status != "outside"
    reach = reach_exclusions(
        forward_matrices(system), problem.inputs, disturbances, start, problem.target, system.states
    )
    assert [next(reach).exclusion for _ in range(steps + 1)][steps] is None


def test_exact_matrices_carry_no_data_error() -> None:
    # a plain triple (exact data) and zero radii: the step error is 0 or the underflow term
    exact = ForwardMatrices(np.eye(2), np.ones((2, 1)), np.zeros((2, 0)))
    assert not np.any(step_error(exact, np.full(2, 1e300), np.ones(1), None))
    zero = replace(exact, radii=(np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((2, 0))))
    assert np.all(step_error(zero, np.full(2, np.inf), np.ones(1), None) < 1e-290)


@settings(max_examples=60, deadline=None)
@given(cancelling_systems())
def test_the_goal_pad_and_the_data_slack_cover_the_exact_step(data: tuple) -> None:
    # _goal_pad (backward step) and horizon._data_slack (the certificates' |lambda|'E) are
    # at least the exact step's distance from the float one, at the sampled point
    system, x, u = data
    forward = forward_matrices(system)
    gap = [abs(e - f) for e, f in zip(*_exact_and_float_steps(system, forward, x, u), strict=True)]
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    lo, hi = system.states
    pad = operator._goal_pad(np.maximum(np.abs(lo), np.abs(hi)), np.zeros(len(x)))
    assert all(F(float(p)) >= g for p, g in zip(pad, gap, strict=True))
    problem = Horizon(forward, system.input_zonotope(), None, system.states, None)
    start = np.array([float(v) for v in x])
    for i in range(len(x)):
        unit = np.zeros((1, len(x)))
        unit[0, i] = 1.0
        assert F(float(_data_slack(problem, start, unit)[0])) >= gap[i]


@pytest.mark.parametrize("sets", ["constrained", "zonotope"])
@pytest.mark.parametrize("model", ["A: [[-5]]\n      B: [[1]]", 'dynamics: {x: "-5*x + u"}'])
def test_a_viable_end_certificate_holds_for_the_exact_matrices_not_the_float_ones(
    model: str, sets: str
) -> None:
    """Euler T = 0.1, a = -5: the float A is exactly 0.5, the exact one 1 + fl(0.1) * -5 is
    below it. With u = 1 the float map fixes x = fl(0.2), the bottom of X; the exact map's
    fixed point lies below it and every exact trajectory from X (u = 1 is the highest)
    leaves X, so no end state is viable and capture with stay_viable is impossible. The
    invariance check took the float map as exact (a wrong tolerant [0, 0]); with the data
    error it certifies nothing here."""
    ad, bd = _exact(_euler([[-5.0]], [[1.0]], 0.1))
    x, steps = F(0.3), 0
    while x >= F(0.2) and steps < 1000:
        x, steps = _step(ad, bd, [x], [F(1)])[0], steps + 1
    assert x < F(0.2)  # the highest exact trajectory leaves X
    text = _euler_scenario(
        "viable-end-half",
        model,
        "{lower: [0.2], upper: [0.3]}",
        "{lower: [0.2], upper: [0.25]}",
        0.2,
        "{max_steps: 3, stay_viable: true}",
        sets,
    )
    case = _assess(text)
    assert case.verdict != "tolerant"


def test_the_invariant_box_absorbs_the_data_error_or_is_refused() -> None:
    """``_invariant_radius`` on ``v -> 0.5 v + 0.5`` at its exact fixed point 1: radius 0 for
    exact data; with ``|A' - A| <= 1e-3`` and a step error 1e-3 the box must hold every such
    map (``r >= (1e-3 + 1e-3 r) / 0.499``, certified in rationals); with ``|A| + R_A >= 1``
    nothing is certified."""
    a, x, states = np.array([[0.5]]), np.array([1.0]), (np.array([0.0]), np.array([2.0]))
    c = [F(1, 2)]
    exact = _invariant_radius(a, c, x, states, [F(0)], np.zeros((1, 1)))
    assert exact is not None and exact[0] == 0.0
    widened = _invariant_radius(a, c, x, states, [F(1, 1000)], np.full((1, 1), 1e-3))
    assert widened is not None and widened[0] >= 1e-3 / (0.5 - 1e-3)
    assert _invariant_radius(a, c, x, states, [F(1, 1000)], np.full((1, 1), 0.5)) is None
