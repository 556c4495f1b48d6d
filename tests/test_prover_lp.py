"""The prover's certified joint LP (design §8) and its one-enclosure path for fixed inputs,
against sampled trajectories of random nonlinear plants in both model forms, with basins
as zonotopes and constrained zonotopes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import OptimizeResult

from ftceval.scenario import load_text
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import assess_case, prover_lp
from ftceval.viability.prover import (
    ProverBudget,
    _outward_hull,
    fixed_input_exclusions,
    prove_unreachable,
)
from ftceval.viability.prover_enclosure import Bounds, ForwardModel, down, enclose, up
from ftceval.viability.prover_lp import (
    BasinRows,
    _linear,
    _reach,
    _spread,
    _times,
    farkas_bound,
    prune,
    relaxation,
)

from .test_prover import Problem, _sample_path, both_forms, enclosed_box, integrator, sampled

WITH_LP = ProverBudget(max_boxes=2000, max_seconds=2.0, batch=256, lp=True)
NO_LP = dataclasses.replace(WITH_LP, lp=False)


def _basin_around(
    x: np.ndarray, margin: np.ndarray, constrained: bool, rng: np.random.Generator
) -> tuple[Zonotope | ConstrainedZonotope, np.ndarray]:
    """A basin holding ``x`` (a box around it, cut by a random half-space through a point
    beyond ``x`` when ``constrained``), with factors ``η`` of ``x`` in it."""
    box = Zonotope.from_bounds(x - margin, x + margin)
    if not constrained:
        return box, (x - box.center) / np.diag(box.generators)
    h = rng.standard_normal(x.shape[0])
    cz = ConstrainedZonotope.from_zonotope(box).intersect_halfspace(h, float(h @ x) + 0.01)
    membership = cz.membership(x)
    assert membership.factors is not None
    return cz, membership.factors


@settings(max_examples=40, deadline=None)
@given(both_forms(), st.integers(1, 4), st.booleans(), st.integers(0, 10**6))
def test_joint_lp_relaxation_contains_every_sampled_trajectory(
    problem: Problem, steps: int, constrained: bool, seed: int
) -> None:
    """Every sampled trajectory of a (contracted) box, with its basin factors, satisfies
    every row of :func:`relaxation` (mean-value rows, each step's graph rows, the basins as
    sets), so no ``y >= 0`` gives a positive :func:`farkas_bound` and :func:`prune` never
    discards the box."""
    box = enclosed_box(problem, steps, seed)
    rng, x0, centre, lo, hi, wide = box.rng, box.x0, box.centre, box.lo, box.hi, box.limits
    system = problem.system
    m = system.model.n_inputs
    sub_lo = lo + rng.uniform(0, 0.3, lo.shape) * (hi - lo)  # a contracted box
    sub_hi = hi - rng.uniform(0, 0.3, hi.shape) * (hi - lo)
    u = rng.uniform(sub_lo, sub_hi)
    path = _sample_path(problem, x0, u.reshape(steps, m), rng)
    if np.max(np.abs(path)) > 1e3:
        return
    basins, factors = [], []
    for j in range(steps):
        basin, eta = _basin_around(path[steps - j], rng.uniform(0.01, 0.1, 2), constrained, rng)
        basins.append(BasinRows.of(basin))
        factors.append(eta)
    delta = Bounds(down(sub_lo - centre), up(sub_hi - centre))
    disturbance = Bounds(*(np.asarray(v, dtype=np.float64) for v in system.disturbances))
    relax = relaxation(box.enclosures, 0, x0, centre, delta, wide, disturbance, basins)
    z = np.concatenate([u - centre, path[1:].ravel(), *factors])
    scale = 1e-9 * (1 + np.abs(relax.b) + np.abs(relax.a) @ np.abs(z))
    assert np.all(relax.a @ z <= relax.b + scale)
    assert np.all(relax.lower - 1e-9 <= z) and np.all(z <= relax.upper + 1e-9)
    for _ in range(5):
        y = rng.exponential(1.0, relax.b.shape[0]) * (rng.random(relax.b.shape[0]) < 0.3)
        assert farkas_bound(relax, y) <= float(y @ scale)
    assert not prune(relax).infeasible


def test_joint_lp_proves_on_the_first_box_what_row_by_row_tests_must_split() -> None:
    """One step of ``x+ = x + B u``, ``u`` in ``[0, 1]^3``, into ``u_0 + u_1, u_1 + u_2,
    u_0 + u_2 >= 1`` and ``u_0 + u_1 + u_2 <= 1.4``: the first three sum to ``>= 1.5``, so
    no input reaches the target, but every row alone (and the interval contraction on each)
    leaves the whole box. The joint LP certifies it without a split."""
    system = integrator(np.array([[1, 1, 0], [0, 1, 1], [1, 0, 1], [1, 1, 1.0]]), (0.0, 1.0))
    target = (np.array([1.0, 1.0, 1.0, -10.0]), np.array([10.0, 10.0, 10.0, 1.4]))
    alone = prove_unreachable(system, np.zeros(4), 1, target, NO_LP)
    joint = prove_unreachable(system, np.zeros(4), 1, target, WITH_LP)
    assert joint.status == "proved_impossible" and joint.boxes == 1
    assert alone.status == "proved_impossible" and alone.boxes > 1


def test_joint_lp_meets_the_basin_set_where_its_hull_allows_the_target() -> None:
    """``x+ = x + u`` in the plane, ``|u| <= 1``, from 0 into ``[1.5, 2] x [-2, -1.5]`` in
    two steps through the diagonal segment from (-1, -1) to (1, 1) as ``C_1``: its hull
    ``[-1, 1]^2`` allows the target, the segment does not (``x_1 = (s, s)`` needs ``s >=
    0.5`` and ``s <= -0.5``). The root box's LP is certified infeasible with the set, not
    with its hull alone."""
    system = integrator(np.eye(2), (-1.0, 1.0))
    target = (np.array([1.5, -2.0]), np.array([2.0, -1.5]))
    segment = Zonotope(np.zeros(2), np.array([[1.0], [1.0]]))
    basins = (BasinRows.of(Zonotope.from_bounds(*target)), BasinRows.of(segment))
    hull = _outward_hull(segment)
    limits = (np.stack([hull[0], target[0]]), np.stack([hull[1], target[1]]))
    lo, hi = -np.ones((1, 4)), np.ones((1, 4))
    enclosures = enclose(ForwardModel.of(system), np.zeros(2), lo, hi, limits)
    assert enclosures.alive[0]  # the interval tests keep the box
    delta = Bounds(lo[0], hi[0])
    d = Bounds(np.zeros(0), np.zeros(0))
    centre = np.zeros(4)
    with_set = relaxation(enclosures, 0, np.zeros(2), centre, delta, limits, d, basins)
    hull_only = relaxation(enclosures, 0, np.zeros(2), centre, delta, limits, d)
    assert prune(with_set).infeasible
    assert not prune(hull_only).infeasible


@settings(max_examples=30, deadline=None)
@given(both_forms(), st.integers(2, 4), st.booleans(), st.integers(0, 10**6))
def test_prover_with_the_joint_lp_and_basin_sets_never_rules_out_a_sampled_sequence(
    problem: Problem, steps: int, constrained: bool, seed: int
) -> None:
    """Meet in the middle with the sets: basins holding the sampled path's states (boxes, or
    boxes cut by a half-space), their hulls and the sets themselves given to the prover with
    the joint LP on; the sampled sequence must not be ruled out."""
    case = sampled(problem, steps, seed)
    assume(case is not None)
    assert case is not None
    rng, path = case.rng, case.path
    sets = [
        _basin_around(path[-1 - j], rng.uniform(0.0, 0.05, 2) + 1e-3, constrained, rng)[0]
        for j in range(steps)
    ]
    hulls = [_outward_hull(b) if isinstance(b, Zonotope) else b.interval_hull() for b in sets]
    outcome = prove_unreachable(problem.system, case.x0, steps, case.target, WITH_LP, hulls, sets)
    assert outcome.status != "proved_impossible"


def test_fixed_inputs_one_enclosure_excludes_exactly_the_unreachable_horizons() -> None:
    """``x+ = x + u`` with ``u`` stuck at 1, from 0: only N = 3 ends in [2.9, 3.1]; with X
    ending at 3.5 the trajectory leaves X at step 4, which excludes every later N even for a
    target far beyond X; a basin ``C_1`` excludes the N whose ``x_{N-1}`` it misses."""
    system = integrator(np.eye(1), (1.0, 1.0))
    target = (np.array([2.9]), np.array([3.1]))
    assert fixed_input_exclusions(system, np.zeros(1), target, 8) == frozenset(range(1, 9)) - {3}
    short = dataclasses.replace(system, states=(np.array([-10.0]), np.array([3.5])))
    far = (np.array([-1.0]), np.array([100.0]))
    assert fixed_input_exclusions(short, np.zeros(1), far, 8) == frozenset(range(5, 9))
    basins = [far, (np.array([5.0]), np.array([6.0]))]  # x_{N-1} = N - 1 in C_1: N = 6, 7
    excluded = fixed_input_exclusions(system, np.zeros(1), far, 8, basins)
    assert excluded == frozenset(range(2, 9)) - {6, 7}


@settings(max_examples=30, deadline=None)
@given(both_forms(), st.integers(1, 6), st.integers(0, 10**6))
def test_fixed_input_exclusions_never_exclude_a_horizon_a_sampled_trajectory_reaches(
    problem: Problem, steps: int, seed: int
) -> None:
    """U a random point: the sampled trajectory (d, rho drawn per step) ends in a small
    target around its own end at ``steps`` through X, so that horizon is not excluded."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1, 1, problem.system.model.n_inputs)
    system = dataclasses.replace(problem.system, inputs=(u, u))
    x0 = rng.uniform(-1, 1, 2)
    path = _sample_path(problem, x0, np.tile(u, (steps, 1)), rng)
    if np.max(np.abs(path)) > 9:
        return
    target = (path[-1] - 0.01, path[-1] + 0.01)
    assert steps not in fixed_input_exclusions(system, x0, target, steps + 2)


@given(st.integers(1, 4), st.integers(1, 5), st.integers(0, 10**6))
def test_lp_row_bounds_enclose_every_sampled_product_and_deviation(
    n: int, q: int, seed: int
) -> None:
    """The LP's rounded helpers: ``_linear`` gives ``M, R`` with ``[S] ⊆ M ± R``; ``_reach``
    bounds ``|z - c|`` over a box; ``_spread`` bounds ``R |z|``; ``_times`` encloses ``M v``
    for every ``v`` of a box (sampled members, exact rational arithmetic)."""
    from fractions import Fraction

    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-3, 4)
    s_lo = scale * rng.standard_normal((n, q))
    s = Bounds(s_lo, s_lo + scale * rng.uniform(0, 1, (n, q)))
    middle, radius = _linear(s)
    assert np.all(middle - radius <= s.lo) and np.all(s.hi <= middle + radius)
    v_lo = scale * rng.standard_normal(q)
    v = Bounds(v_lo, v_lo + scale * rng.uniform(0, 1, q))
    c = scale * rng.standard_normal(q)
    reach = _reach(v, c)
    product, spread = _times(middle, v), _spread(radius, reach)
    for _ in range(10):
        z = rng.uniform(v.lo, v.hi)
        assert np.all(np.abs(z - c) <= reach)
        for i in range(n):
            exact = sum(Fraction(a) * Fraction(b) for a, b in zip(middle[i], z, strict=True))
            assert Fraction(product.lo[i]) <= exact <= Fraction(product.hi[i])
            deviation = sum(
                Fraction(r) * abs(Fraction(a) - Fraction(b))
                for r, a, b in zip(radius[i], z, c, strict=True)
            )
            assert deviation <= Fraction(spread.hi[i]) and Fraction(spread.lo[i]) == -spread.hi[i]


def test_a_solver_claim_of_infeasibility_without_a_valid_certificate_discards_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """:func:`prune` trusts no solver status: a (mock) HiGHS answer "infeasible, t = 1" with
    a wrong dual on a feasible relaxation (``x+ = x + u`` from 0 into the box ``[-1, 1]^2``,
    reachable with ``u = 0``) keeps the box, because the Farkas bound is re-checked."""
    system = integrator(np.eye(2), (-1.0, 1.0))
    limits = (-np.ones((1, 2)), np.ones((1, 2)))
    lo, hi = -np.ones((1, 2)), np.ones((1, 2))
    enclosures = enclose(ForwardModel.of(system), np.zeros(2), lo, hi, limits)
    relax = relaxation(
        enclosures,
        0,
        np.zeros(2),
        np.zeros(2),
        Bounds(lo[0], hi[0]),
        limits,
        Bounds(np.zeros(0), np.zeros(0)),
    )
    rows, columns = relax.a.shape

    def lying_solver(*_: object, **__: object) -> OptimizeResult:
        return OptimizeResult(
            x=np.concatenate([np.zeros(columns), [1.0]]),
            status=0,
            ineqlin=OptimizeResult(marginals=-np.full(rows, 1.0 / rows)),
        )

    monkeypatch.setattr(prover_lp, "solve_lp", lying_solver)
    assert not prune(relax).infeasible


def test_analysis_prover_lp_switches_the_joint_lp_on_in_an_assessment() -> None:
    """``analysis.prover.lp: true`` reaches the prover (its method string says so) and keeps
    the pendulum's half-torque bracket (GOLDEN: [16, 17]) or tightens it."""
    path = Path(__file__).resolve().parent.parent / "scenarios" / "pendulum" / "motor-faults.yaml"
    text = path.read_text()
    assert "prover: {max_boxes: 4, max_seconds: 300}" in text
    scenario = load_text(text.replace("max_boxes: 4,", "max_boxes: 4, lp: true,"), str(path))
    result = assess_case(scenario, scenario.case("half-torque"))
    assert any("certified joint LP" in w for w in result.warnings)
    assert result.capture.lower is not None and result.capture.lower >= 16
    assert result.capture.upper is not None and result.capture.upper <= 17


def test_a_point_input_reachable_for_some_disturbance_is_undecided_in_one_box() -> None:
    """``x+ = x + u + d``, U = {1}, D = [-0.1, 0.1], from 0 into [1.05, 1.1]: reached at
    N = 1 with d >= 0.05 (exists d), so N = 1 is never proved impossible; the point box has
    no halves, so the search stops at once instead of splitting copies of it (it spent the
    whole budget before), while N = 2, 3 are excluded by the one enclosure."""
    from ftceval.model import LPVModel
    from ftceval.viability import System
    from ftceval.viability.prover import forward_lower_bound

    model = LPVModel.from_matrices(np.eye(1), np.eye(1), np.eye(1))
    one, box = np.array([1.0]), (np.array([-10.0]), np.array([10.0]))
    system = System(model, box, (one, one), (np.array([-0.1]), np.array([0.1])))
    target = (np.array([1.05]), np.array([1.1]))
    assert sorted(fixed_input_exclusions(system, np.zeros(1), target, 3)) == [2, 3]
    bound = forward_lower_bound(
        system, Zonotope.point(np.zeros(1)), target, 1, 3, ProverBudget(max_boxes=5000, batch=64)
    )
    assert bound.lower == 1
    (first,) = bound.horizons
    assert first.status == "budget_exhausted" and first.boxes == 1
