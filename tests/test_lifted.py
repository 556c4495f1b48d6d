"""The lifted-graph backward step (design §7) against its oracles: the exact LTI basin (the
horizon LP, no CZ involved) and sampled true transitions of a nonlinear plant (every sampled
``x`` with ``f(x, u, d) ∈ K`` must be in the computed pre-image, by certified membership)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.boxes import Box
from ftceval.model import GraphEnclosure
from ftceval.scenario import load_scenario
from ftceval.sets import ConstrainedZonotope
from ftceval.viability import System, ViabilitySettings, backward_operator
from ftceval.viability.evaluation import case_system
from ftceval.viability.lifted import LiftedSettings, lifted_pre
from tests.strategies import lpv_model
from tests.test_viability_constrained import ROOT, _horizon_support, _random_system

Array = np.ndarray


def _lti_graph(a: Array, b: Array):  # type: ignore[no-untyped-def]
    """The exact enclosure of ``f(z) = [A B] z``: value at the centre, constant Jacobian."""
    jacobian = np.hstack([a, b])

    def graph(lower: Array, upper: Array) -> GraphEnclosure:
        centre = (lower + upper) / 2
        value = centre @ jacobian.T
        stacked = np.broadcast_to(jacobian, (len(centre), *jacobian.shape))
        return GraphEnclosure(centre, value, value, stacked, stacked)

    return graph


ROBOT = load_scenario(ROOT / "scenarios/robot/omega-faults.yaml")


def _robot_step(z: Array) -> Array:
    """The robot's step in floats at the points ``z = (x, u, d)`` (count, 7)."""
    return ROBOT.model.step_batch({}, z[:, :3], z[:, 3:5], z[:, 5:])


def _robot_graph(lower: Array, upper: Array) -> GraphEnclosure:
    return ROBOT.model.graph_enclosure(lower, upper, {})


def _hits(lower: Array, upper: Array, goal: Box, seed: int, count: int = 20) -> Array:
    """States ``x`` of sampled transitions ``z = (x, u, d)`` in the box that land in ``goal``."""
    rng = np.random.default_rng(seed)
    z = lower + (upper - lower) * rng.random((20000, lower.size))
    y = _robot_step(z)
    inside = np.all((y >= goal[0]) & (y <= goal[1]), axis=1)
    return z[inside][:count, :3]


@pytest.mark.parametrize(("n", "seed", "steps"), [(2, 0, 20), (4, 1, 12), (8, 2, 6)])
def test_lifted_lti_basins_have_the_support_of_the_horizon_lp(
    n: int, seed: int, steps: int
) -> None:
    """For an LTI plant the enclosure is exact (no remainder) and the lifted step is the
    exact ``Pre(K) ∩ X``: the basins' support values equal the horizon LP's to 1e-7."""
    system = _random_system(n, seed)
    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    graph = _lti_graph(a, b)
    lower = np.concatenate([system.states[0], system.inputs[0]])
    upper = np.concatenate([system.states[1], system.inputs[1]])
    goal = (-0.5 * np.ones(n), 0.5 * np.ones(n))
    basin = ConstrainedZonotope.from_bounds(*goal)
    rng = np.random.default_rng(seed)
    for k in range(1, steps + 1):
        pieces = lifted_pre(
            graph, basin, lower, upper, n, b.shape[1], LiftedSettings(boxes=1)
        ).pieces
        assert len(pieces) == 1
        basin = pieces[0]
        if k in (1, steps):
            for d in rng.standard_normal((3, n)):
                truth = _horizon_support(system, k, goal, d)
                ours = basin.support(d)
                assert ours.upper == pytest.approx(truth, abs=1e-7 * (1.0 + abs(truth)))
                assert ours.lower == pytest.approx(truth, abs=1e-7 * (1.0 + abs(truth)))


BOX = st.floats(0.05, 0.6)
CENTRE = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))


@settings(max_examples=25, deadline=None)
@given(
    centre=CENTRE,
    radius=st.tuples(BOX, BOX, BOX),
    omega=st.floats(0.1, 6.3),
    boxes=st.sampled_from([1, 4, 16]),
    seed=st.integers(0, 2**16),
)
def test_lifted_pre_contains_every_sampled_state_that_maps_into_the_goal(
    centre: tuple[float, float, float],
    radius: tuple[float, float, float],
    omega: float,
    boxes: int,
    seed: int,
) -> None:
    """Soundness (design §7): sample ``x ∈ S``, ``u ∈ U``, ``d ∈ D`` of the robot (the
    model's own graph enclosure); whenever ``f(x, u, d) ∈ K`` the certified membership LP
    must not put ``x`` outside every piece, and ``x`` is in the pieces' box
    (``LiftedPre.hull``, from one batched propagation), which contains every piece."""
    goal = (np.array(centre) - radius, np.array(centre) + radius)
    lower = np.array([-2.0, -2.0, -1.5, 0.0, -omega, 0.8, -0.2])
    upper = np.array([2.0, 2.0, 1.5, 3.0, omega, 1.2, 0.2])
    budget = LiftedSettings(boxes=boxes, rounds=4)
    step = lifted_pre(
        _robot_graph, ConstrainedZonotope.from_bounds(*goal), lower, upper, 3, 2, budget
    )
    pieces, hull = step.pieces, step.hull
    hits = _hits(lower, upper, goal, seed)
    assert (hull is None) == (not pieces)
    for x in hits:
        assert any(p.membership(x).status != "outside" for p in pieces), x
        assert hull is not None and np.all(hull[0] <= x) and np.all(x <= hull[1]), x
    for piece in pieces:
        assert hull is not None
        p_lo, p_hi = piece.interval_hull()
        assert np.all(hull[0] <= p_lo + 1e-9) and np.all(p_hi <= hull[1] + 1e-9)


@settings(max_examples=10, deadline=None)
@given(centre=CENTRE, radius=st.tuples(BOX, BOX, BOX), seed=st.integers(0, 2**16))
def test_quasi_lpv_step_with_the_lifted_box_contains_every_sampled_pre_image_state(
    centre: tuple[float, float, float], radius: tuple[float, float, float], seed: int
) -> None:
    """The wired step (:meth:`BackwardOperator.within` of the robot, quasi-LPV regime cut
    by the lifted box) contains every sampled state whose transition lands in ``K``."""
    case = ROBOT.cases[0]
    system = case_system(ROBOT, case)
    operator = backward_operator(system, ViabilitySettings(sets="constrained", input_pieces=16))
    goal = (np.array(centre) - radius, np.array(centre) + radius)
    states = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    step = operator.within(ConstrainedZonotope.from_bounds(*goal), states).set
    # states near the goal (the pre-image is within one step of it): more hits per sample
    near = (np.maximum(goal[0] - 1, system.states[0]), np.minimum(goal[1] + 1, system.states[1]))
    lower = np.concatenate([near[0], system.inputs[0], system.disturbances[0]])
    upper = np.concatenate([near[1], system.inputs[1], system.disturbances[1]])
    for x in _hits(lower, upper, goal, seed):
        assert step.membership(x).status != "outside", x


def test_zero_order_hold_quasi_lpv_step_falls_back_without_the_lifted_cut() -> None:
    """Zero-order hold has no graph enclosure (the model raises): the lifted box is X, so
    the step is the quasi-LPV regime's alone (here on samples), never an exception."""
    model = lpv_model(
        ("x",),
        [["-1 - 0.1 * x * x"]],
        [[1.0]],
        time="continuous",
        discretization="zoh",
        sample_time=0.1,
    )
    system = System(model, (-np.ones(1), np.ones(1)), (-np.ones(1), np.ones(1)), (np.zeros(0),) * 2)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    goal = ConstrainedZonotope.from_bounds([-0.1], [0.1])
    assert operator.lifted_hull(goal) == system.states
    plain = replace(operator, graphs=())
    states = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    for d in (np.ones(1), -np.ones(1)):
        ours = operator.within(goal, states).set.support(d).upper
        assert ours == pytest.approx(plain.within(goal, states).set.support(d).upper)


@settings(max_examples=25)
@given(
    st.integers(1, 3),
    st.integers(0, 4),
    st.integers(1, 4),
    st.integers(0, 10**6),
)
def test_batched_factor_bounds_contain_every_feasible_factor_of_each_system(
    dim: int, rows: int, count: int, seed: int
) -> None:
    """``batched_factor_bounds`` (one propagation for ``count`` row systems) must contain
    the certified LP interval hull of each system's CZ, and mark a system empty only where
    the emptiness LP also finds it empty; a feasible factor sampled per system is inside."""
    from ftceval.viability.lifted import batched_factor_bounds

    rng = np.random.default_rng(seed)
    g = dim + 2
    points = rng.uniform(-1, 1, (count, g))  # feasible factors: the rows hold at them
    a = rng.normal(size=(count, rows + 1, g))
    b = np.einsum("kij,kj->ki", a, points)
    b[-1, -1] += 3.0 * np.sum(np.abs(a[-1, -1]))  # the last system's last row: infeasible
    lo, hi, alive = batched_factor_bounds(a, b)
    assert not alive[-1] or ConstrainedZonotope(np.zeros(g), np.eye(g), a[-1], b[-1]).is_empty()
    for k in range(count - 1):
        assert alive[k]
        assert np.all(lo[k] <= points[k] + 1e-12) and np.all(points[k] <= hi[k] + 1e-12)
        cz = ConstrainedZonotope(np.zeros(g), np.eye(g), a[k], b[k])
        h_lo, h_hi = cz.interval_hull()
        assert np.all(lo[k] <= h_lo + 1e-9) and np.all(hi[k] >= h_hi - 1e-9)


@settings(max_examples=10)
@given(st.integers(0, 10**6))
def test_graph_preimage_of_one_robot_box_contains_every_sampled_pre_image(seed: int) -> None:
    """``graph_preimage`` over a single box (no bisection): every sampled ``x`` of the box
    whose step lands in the goal is not certified outside. Fails with the remainder dropped."""
    from ftceval.viability.lifted import graph_preimage, linearise

    rng = np.random.default_rng(seed)
    centre = rng.uniform([-1, -1, -0.5], [1, 1, 0.5])
    goal = (centre - 0.3, centre + 0.3)
    lower = np.array([-1.5, -1.5, -1.0, 0.0, -2.0, 1.0, 0.0])
    upper = np.array([1.5, 1.5, 1.0, 3.0, 2.0, 1.0, 0.0])
    line = linearise(_robot_graph(lower[None, :], upper[None, :]), lower[None, :], upper[None, :])
    piece = graph_preimage(line, 0, ConstrainedZonotope.from_bounds(*goal), 3)
    for x in _hits(lower, upper, goal, seed):
        assert piece.membership(x).status != "outside", x


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**16), kept=st.integers(0, 6), fresh=st.integers(0, 6))
def test_enclosed_reuses_known_rows_exactly_as_a_fresh_enclosure(
    seed: int, kept: int, fresh: int
) -> None:
    """``_enclosed`` with known rows (boxes repeated from an earlier batch, shuffled among
    new ones) gives bit for bit the robot's fresh graph enclosure of the whole batch: a
    reused row is the enclosure of the same box (so it stays guaranteed)."""
    from ftceval.viability.lifted import _enclosed

    rng = np.random.default_rng(seed)
    centre = np.array([0.0, 0.0, 0.0, 1.5, 0.0, 1.0, 0.0])
    half = np.array([2.0, 2.0, 1.5, 1.5, 3.0, 0.2, 0.2])

    def boxes(count: int) -> tuple[Array, Array]:
        lo = centre - half * rng.uniform(0.01, 1.0, (count, 7))
        return lo, lo + 2 * half * rng.uniform(0.01, 1.0, (count, 7))

    known_lo, known_hi = boxes(6)
    known = (known_lo, known_hi, _robot_graph(known_lo, known_hi))
    new_lo, new_hi = boxes(fresh)
    pick = rng.integers(0, 6, kept)
    lower = np.concatenate([known_lo[pick], new_lo])
    upper = np.concatenate([known_hi[pick], new_hi])
    order = rng.permutation(len(lower))
    lower, upper = lower[order], upper[order]
    if len(lower) == 0:
        return
    reused, plain = _enclosed(_robot_graph, lower, upper, known), _robot_graph(lower, upper)
    for field in ("centre", "value_lo", "value_hi", "jacobian_lo", "jacobian_hi"):
        assert np.array_equal(getattr(reused, field), getattr(plain, field)), field
