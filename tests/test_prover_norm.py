"""Norm bounds of the forward prover (design §8, :mod:`ftceval.viability.prover_norm`)
against sampled truth: random rotation-like plants whose position rows are affine in the
position, their singular values and offsets at sampled points, sampled trajectories that
must never be pruned, and the robot of the paper."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ftceval.model import DynamicsModel, Parameter, compile_expression
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import System
from ftceval.viability import prover_norm as norms
from ftceval.viability.evaluation import case_system
from ftceval.viability.prover import (
    WITNESSED,
    ProverBudget,
    _projected,
    forward_lower_bound,
    prove_unreachable,
)
from ftceval.viability.prover_enclosure import Bounds, ForwardModel

from .shipped import ROOT
from .test_prover import Problem as Plant  # a system and its parameter range
from .test_prover import losses

SMALL = ProverBudget(max_boxes=400, max_seconds=2.0, batch=128)
ROBOT = ROOT / "scenarios" / "robot" / "omega-faults.yaml"
PENDULUM = ROOT / "scenarios" / "pendulum" / "motor-faults.yaml"


@st.composite
def rotation_plants(draw: st.DrawFn) -> Plant:
    """States ``(p, q, h)``, inputs ``(v, w)``, a disturbance: ``(p, q)`` rows affine in
    ``(p, q)`` with a matrix that mixes a rotation by ``T w`` with random terms in ``h``,
    ``v``, ``w`` and ``rho`` (so ``sigma_min`` and ``||M||`` move), an offset nonlinear in
    ``h`` and ``v``, and a heading row ``h + T (c - w)``, optionally with a parameter."""
    c = [draw(st.floats(-0.3, 0.3)) for _ in range(9)]
    with_rho = draw(st.booleans())
    rho = "rho" if with_rho else "0.5"
    names = {"p", "q", "h", "v", "w", "d0"} | ({"rho"} if with_rho else set())
    rows = (
        f"(1 + {c[0]}*cos(h))*p + (0.3*w + {c[1]}*v)*q + 0.3*(cos(h) - v) + {c[2]}*d0",
        f"(-0.3*w + {c[3]}*sin(h)*{rho})*p + (1 + {c[4]}*w**2)*q + 0.3*sin(h)*(1 + {c[5]}*v)",
        f"h + 0.3*({c[6]} - w) + {c[7]}*sin(h)*{rho} + {c[8]}*d0",
    )
    model = DynamicsModel(
        states=("p", "q", "h"),
        inputs=("v", "w"),
        disturbances=("d0",),
        rows=tuple(compile_expression(r, names) for r in rows),
        parameters=(Parameter("rho", 0.0, 1.0, 3),) if with_rho else (),
        time="discrete",
        sample_time=1.0,
    )
    system = System(
        model,
        (np.full(3, -10.0), np.full(3, 10.0)),
        (np.array([0.0, -2.0]), np.array([3.0, 2.0])),
        (np.array([-0.2]), np.array([0.2])),
        tuple(model.parameter_cells()),
    )
    return Plant(system, (0.0, 1.0) if with_rho else None)


def _params(plant: Plant, rng: np.random.Generator) -> dict[str, float]:
    return {} if plant.rho is None else {"rho": float(rng.uniform(*plant.rho))}


def _path(plant: Plant, x0: np.ndarray, inputs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A trajectory with d and rho drawn afresh at every step."""
    path = [x0]
    for u in inputs:
        d = rng.uniform(*plant.system.disturbances)
        path.append(plant.system.model.step(path[-1], u, d, _params(plant, rng)))
    return np.array(path)


def test_the_norm_group_is_derived_from_the_expressions() -> None:
    """The robot's position error ``(e_x, e_y)`` is a group (its rows are affine in it,
    with a rotation-like matrix); the pendulum's rows are not affine in any pair."""
    robot = load_scenario(ROBOT).model.step_map
    group = norms.NormGroup.of(robot)
    assert group is not None and group.states == (0, 1)
    assert group.pairs == ((0, 0), (0, 1), (1, 1))
    assert norms.NormGroup.of(load_scenario(PENDULUM).model.step_map) is None


@settings(max_examples=40, deadline=None)
@given(rotation_plants(), st.integers(0, 10**6))
def test_singular_value_and_offset_bounds_hold_at_every_sampled_point(
    plant: Plant, seed: int
) -> None:
    """``s <= sigma_min(M(z)) <= ||M(z)|| <= top`` and ``min |g| <= |g(z)| <= max |g|``
    at sampled points ``z`` of a random box (``x_S = 0`` as the bounds are used), every
    parameter value of the range; ``M`` and ``g`` from the float step and Jacobian."""
    rng = np.random.default_rng(seed)
    step = plant.system.model.step_map
    group = norms.NormGroup.of(step)
    assert group is not None and group.states == (0, 1)
    centre = np.concatenate([[0.0, 0.0], rng.uniform(-3, 3, 1), rng.uniform(0, 3, 1)])
    centre = np.concatenate([centre, rng.uniform(-2, 2, 1), rng.uniform(-0.2, 0.2, 1)])
    radius = rng.uniform(0, 1.5, centre.size) * (np.arange(centre.size) > 1)
    lower, upper = (centre - radius)[None], (centre + radius)[None]
    cell = ForwardModel.of(plant.system).cell
    s, top = norms.singular_value_bounds(group, lower, upper, dict(cell))
    g = norms.offset_norm_bounds(group, lower, upper, dict(cell), pieces=3)
    for _ in range(30):
        z = rng.uniform(lower[0], upper[0])
        params = _params(plant, rng)
        x, u, d = z[:3], z[3:5], z[5:]
        jacobian = step.jacobians(params, x, u, d)[0][:2, :2]
        singular = np.linalg.svd(jacobian, compute_uv=False)
        assert s[0] <= singular[-1] * (1 + 1e-12) + 1e-12
        assert singular[0] <= top[0] * (1 + 1e-12) + 1e-12
        offset = np.linalg.norm(step.values(params, x, u, d)[0][:2])
        assert g.lo[0] - 1e-12 <= offset <= g.hi[0] + 1e-12


@settings(max_examples=60, deadline=None)
@given(rotation_plants(), st.integers(1, 6), st.integers(0, 10**6))
def test_norm_pruning_never_discards_a_box_holding_a_sampled_trajectory(
    plant: Plant, steps: int, seed: int
) -> None:
    """An input box around a sampled sequence, state domains hugging its path (the target
    at the end: the tightest the prover ever uses) and the box is never pruned."""
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 1)])
    inputs = np.column_stack([rng.uniform(0, 3, steps), rng.uniform(-2, 2, steps)])
    path = _path(plant, x0, inputs, rng)
    width = rng.uniform(0, 0.3, inputs.shape)
    u_lo = np.maximum(inputs - width * rng.uniform(size=inputs.shape), plant.system.inputs[0])
    u_hi = np.minimum(inputs + width * rng.uniform(size=inputs.shape), plant.system.inputs[1])
    margin = rng.uniform(0, 0.02, path[1:].shape)
    states = Bounds((path[1:] - margin)[None], (path[1:] + margin)[None])
    group = norms.NormGroup.of(plant.system.model.step_map)
    assert group is not None
    forward = ForwardModel.of(plant.system)
    alive = norms.norm_alive(
        group,
        dict(forward.cell),
        forward.disturbance,
        x0,
        Bounds(u_lo[None], u_hi[None]),
        states,
        pieces=int(rng.integers(1, 5)),
    )
    assert alive.all()


@settings(max_examples=30, deadline=None)
@given(rotation_plants(), st.integers(1, 4), st.integers(0, 10**6))
def test_prover_with_norms_never_rules_out_a_horizon_that_a_sampled_sequence_reaches(
    plant: Plant, steps: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 1)])
    inputs = np.column_stack([rng.uniform(0, 3, steps), rng.uniform(-2, 2, steps)])
    path = _path(plant, x0, inputs, rng)
    if np.max(np.abs(path)) > 9:
        return
    target = (path[-1] - 0.01, path[-1] + 0.01)
    outcome = prove_unreachable(plant.system, x0, steps, target, SMALL)
    assert outcome.status != "proved_impossible"


@settings(max_examples=40, deadline=None)
@given(rotation_plants(), st.integers(1, 4), st.integers(0, 10**6))
def test_the_search_splitting_headings_never_loses_a_sampled_trajectory(
    plant: Plant, steps: int, seed: int
) -> None:
    """Rotation plants have a norm group whose offset reads the heading ``h`` nonlinearly,
    so the search bisects heading domains (preferred over every input here) as well as
    inputs; the sampled trajectory stays in some box of the batch or the stack at every
    batch until the search stops."""
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 1)])
    inputs = np.column_stack([rng.uniform(0, 3, steps), rng.uniform(-2, 2, steps)])
    path = _path(plant, x0, inputs, rng)
    assume(np.max(np.abs(path)) <= 9)
    target = (path[-1] - 0.01, path[-1] + 0.01)
    budget = dataclasses.replace(SMALL, state_preference=1e9)
    assert not losses(plant.system, x0, inputs, path, target, budget)


def test_the_robot_second_e0_is_excluded_up_to_nine_steps_on_the_first_box() -> None:
    """The distance argument (``|e_0| = 3.45`` shrinks by at most ``Ts max |g|`` per step,
    the target's norms are at most 0.071): N = 9 on the root box, from the centre, without
    the backward basins; without the norm bounds the same budget decides nothing."""
    robot = load_scenario(ROBOT)
    case = robot.case("omega-0.01")
    system = case_system(robot, case)
    target = (robot.target.lower, robot.target.upper)
    centre = case.initial.zonotope().center
    one = ProverBudget(max_boxes=1)
    assert prove_unreachable(system, centre, 9, target, one).status == "proved_impossible"
    without = dataclasses.replace(one, norms=False)
    assert prove_unreachable(system, centre, 9, target, without).status == "budget_exhausted"


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4), st.integers(0, 10**6))
def test_norm_range_holds_the_norm_of_every_sampled_member_of_a_box(size: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    centre, radius = rng.uniform(-2, 2, size), rng.uniform(0, 2, size) * rng.integers(0, 2, size)
    lo, hi = centre - radius, centre + radius
    bounds = norms._norm_range(lo[None], hi[None])
    for x in rng.uniform(lo, hi, (50, size)):
        assert bounds.lo[0] <= np.linalg.norm(x) <= bounds.hi[0]


@settings(max_examples=30, deadline=None)
@given(rotation_plants(), st.integers(0, 10**6))
def test_range_enclosure_holds_the_step_of_every_sampled_point(plant: Plant, seed: int) -> None:
    """The plain interval enclosure of the step map over a box (``StepMap.range_enclosure``)
    holds ``f`` at sampled points, every parameter value of the range."""
    rng = np.random.default_rng(seed)
    step = plant.system.model.step_map
    centre = np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(0, 3, 1), rng.uniform(-2, 2, 2)])
    lower, upper = centre - rng.uniform(0, 1, 6), centre + rng.uniform(0, 1, 6)
    lo, hi = step.range_enclosure(lower[None], upper[None], ForwardModel.of(plant.system).cell)
    for _ in range(30):
        z = rng.uniform(lower, upper)
        f = step.values(_params(plant, rng), z[:3], z[3:5], z[5:])[0]
        assert np.all(lo[0] <= f) and np.all(f <= hi[0])


def test_a_witness_at_the_checkpoint_ends_the_scan() -> None:
    """``forward_lower_bound``: the witness probe settles a horizon the quick attempt left
    open (the robot's first E0 at N = 3, where a witness exists), and is asked nowhere
    else (N = 2 is proven on the first box)."""
    robot = load_scenario(ROBOT)
    target = (robot.target.lower, robot.target.upper)
    first_e0 = robot.case("omega-0.2")
    system = case_system(robot, first_e0)
    centre = Zonotope.point(first_e0.initial.zonotope().center)
    asked: list[int] = []

    def witness(steps: int, best: np.ndarray | None) -> bool:
        asked.append(steps)
        return steps == 3

    bound = forward_lower_bound(system, centre, target, 2, 5, ProverBudget(), witness=witness)
    assert bound.lower == 3 and asked == [3]
    assert bound.horizons[-1].note == WITNESSED and bound.horizons[-1].status == "found"


def test_the_projected_growth_needs_one_horizon_of_real_work() -> None:
    """74 -> 1,711 boxes (the robot's N = 7, 8 without the norm bounds) project 39,561 for
    N = 9; a horizon before decided on a handful of boxes counts as the floor (1 -> 3,961:
    about the robot's N = 9, 10 with them), and a last horizon decided on a handful of boxes
    projects nothing."""
    assert _projected([74, 1_711], 16) == pytest.approx(1_711**2 / 74)
    assert _projected([1, 3_961], 16) == pytest.approx(3_961**2 / 16)
    assert _projected([3_961], 16) == pytest.approx(3_961**2 / 16)
    assert _projected([1_711, 1], 16) is None and _projected([], 16) is None
