"""The forward-reach exclusions of LTI capture steps (viability.reach) against the horizon LP,
and the capture-step scan that uses them against the plain basin scan."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
)
from ftceval.viability.reach import TARGET_SHRINK, Reach, _axis, _inputs, reach_exclusions
from ftceval.viability.steps import _box
from ftceval.viability.steps import _reach as scan_reach
from ftceval.viability.witness import simulate

from .horizon import horizon_feasible
from .strategies import at_most

STEPS = 8


def box_system(a: np.ndarray, b: np.ndarray, bd: np.ndarray, x_box: float) -> System:
    """The LTI system ``(A, B, Bd)`` (no disturbance where ``Bd`` has no column) with
    X = +-x_box, U = +-1 and D = +-1."""
    n, m, q = a.shape[0], b.shape[1], bd.shape[1]
    return System(
        LPVModel.from_matrices(a, b, bd if q else None),
        (-x_box * np.ones(n), x_box * np.ones(n)),
        (-np.ones(m), np.ones(m)),
        (-np.ones(q), np.ones(q)),
    )


@st.composite
def lti_problems(draw: st.DrawFn) -> tuple[System, np.ndarray, Zonotope]:
    """A small random LTI system (sometimes with a disturbance range, sometimes flipping
    its sign every step, so that a target off the origin is reachable at every other
    ``k`` only), a start in X and a box target: capture takes a few steps or never
    happens."""
    n = draw(st.integers(2, 4))
    m = draw(st.integers(1, 2))
    q = draw(st.integers(0, 1))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    a = np.eye(n) + draw(st.sampled_from([0.05, 0.2, 0.4])) * rng.standard_normal((n, n))
    a = draw(st.sampled_from([1.0, -1.0])) * a
    b = draw(st.sampled_from([0.3, 1.0])) * rng.standard_normal((n, m))
    bd = 0.05 * rng.standard_normal((n, q))
    system = box_system(a, b, bd, draw(st.sampled_from([2.0, 4.0, 10.0])))
    x_box = float(system.states[1][0])
    x0 = rng.uniform(-0.6 * x_box, 0.6 * x_box, n)
    radius = draw(st.sampled_from([0.3, 1.0])) * x_box / 4
    centre = draw(st.sampled_from([0.0, 0.5])) * rng.uniform(-x_box, x_box, n)
    return system, x0, Zonotope.from_bounds(centre - radius, centre + radius)


def _reach(
    system: System, x0: np.ndarray, target: Zonotope, lp_until_hit: bool = False
) -> list[Reach]:
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    d = system.disturbance_zonotope() if system.model.n_disturbances else None
    steps = reach_exclusions(
        operator.forward, system.input_zonotope(), d, x0, target, system.states, lp_until_hit
    )
    return list(itertools.islice(steps, STEPS + 1))


def _exclusions(system: System, x0: np.ndarray, target: Zonotope) -> list[str | None]:
    return [step.exclusion for step in _reach(system, x0, target)]


def _grown(target: Zonotope, by: float) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = target.interval_hull()
    return lo - by, hi + by


@at_most(60)
@given(lti_problems())
def test_reach_exclusions_never_rule_out_a_feasible_horizon(
    problem: tuple[System, np.ndarray, Zonotope],
) -> None:
    """Every ``k`` the reach certificates exclude has an infeasible horizon LP (checked on a
    target grown by 1e-7, so that the LP's own tolerance cannot excuse a wrong exclusion),
    and once X is proven lost it stays lost."""
    system, x0, target = problem
    labels = _exclusions(system, x0, target)
    for k, label in enumerate(labels):
        if label is not None:
            assert not horizon_feasible(system, x0, k, _grown(target, 1e-7)), (k, label)
    first = labels.index("states") if "states" in labels else len(labels)
    assert all(label == "states" for label in labels[first:])


@at_most(60)
@given(lti_problems())
def test_reach_exclusions_with_lp_until_hit_exclude_a_subset_and_stop_the_lp(
    problem: tuple[System, np.ndarray, Zonotope],
) -> None:
    """``reach_exclusions(..., lp_until_hit=True)``: up to the first candidate the same steps
    as without it; after it no candidate (no LP), and only exclusions the LP-backed scan
    makes too (the closed-form certificates are a subset of its tests)."""
    system, x0, target = problem
    full, until = _reach(system, x0, target), _reach(system, x0, target, lp_until_hit=True)
    hit = next((k for k, step in enumerate(until) if step.inputs is not None), len(until))
    assert [s.exclusion for s in until[: hit + 1]] == [s.exclusion for s in full[: hit + 1]]
    assert all(step.inputs is None for step in until[hit + 1 :])
    for fast, slow in zip(until, full, strict=True):
        assert fast.exclusion is None or fast.exclusion == slow.exclusion


def test_the_reach_lp_stops_at_its_first_hit_on_the_bench_problem() -> None:
    """n = 8 of the benchmark: the reach LP first finds a candidate at k = 24; with
    ``lp_until_hit`` it is not solved at k = 25, 26, 27 (no candidates), and the constrained
    scan (which sets it) still stops at the true minimum 27, by its horizon LPs."""
    system, target, x0 = _bench_problem(8)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    steps = reach_exclusions(
        operator.forward, system.input_zonotope(), None, x0, target, system.states, True
    )
    first = list(itertools.islice(steps, 28))
    assert [k for k, step in enumerate(first) if step.inputs is not None] == [24]
    assert all(step.exclusion is None for step in first[24:])
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 30
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value == 27 and lower.evidence[24:] == ("farkas",) * 3 + ("inside",)


@at_most(40)
@given(lti_problems(), st.sampled_from(["constrained", "zonotope"]))
def test_capture_steps_with_reach_equal_the_plain_scan_and_the_horizon_lp(
    problem: tuple[System, np.ndarray, Zonotope], sets: str
) -> None:
    """On constrained basins the scan with the reach exclusions gives the plain scan's answer
    (a plain iterator of the same basins has no operator to read), which is the first ``k``
    with a feasible horizon LP (up to the LP tolerances: a target grown or shrunk by 1e-7).
    On zonotope basins it is a lower bound at least the plain one and at most the truth."""
    system, x0, target = problem
    settings = ViabilitySettings(sets=sets, max_capture_steps=STEPS)  # type: ignore[arg-type]
    operator = backward_operator(system, settings)
    states = system.state_zonotope()
    viable = ConstrainedZonotope.from_zonotope(states) if sets == "constrained" else states
    scan = iter_capture_basins(operator, target, viable, STEPS)
    point = Zonotope.point(x0)
    fast = capture_lower_bound(scan, point)
    plain = capture_lower_bound(iter(scan), point)
    if sets == "constrained":
        assert fast.value == plain.value
    else:  # zonotope basins over-approximate: the exact exclusions can only raise the bound
        assert plain.value is None or (fast.value is None or fast.value >= plain.value)
    assert "unknown" not in fast.evidence
    if fast.value is not None and sets == "constrained":
        assert horizon_feasible(system, x0, fast.value, _grown(target, 1e-7))
    last = STEPS if fast.value is None else fast.value
    shrunk = _grown(target, -1e-7)
    assert not any(horizon_feasible(system, x0, k, shrunk) for k in range(last))


def _bench_problem(
    n: int, x_box: float = 2.0, start: float = 1.0, radius: float = 0.8
) -> tuple[System, Zonotope, np.ndarray]:
    """The benchmark's problem (``bench_constrained._problem``): A = I + 0.05 randn,
    B = 0.1 randn (n, n/2) (seed 12), X = +-x_box, U = +-1, from ``start * 1`` into
    +-radius; by default the "X binds" case."""
    rng = np.random.default_rng(12)
    a = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    b = 0.1 * rng.standard_normal((n, n // 2))
    system = System(
        LPVModel.from_matrices(a, b),
        (-x_box * np.ones(n), x_box * np.ones(n)),
        (-np.ones(n // 2), np.ones(n // 2)),
        (np.zeros(0), np.zeros(0)),
    )
    target = Zonotope.from_bounds(-radius * np.ones(n), radius * np.ones(n))
    return system, target, np.full(n, start)


def test_reach_exclusions_spare_the_basin_lps(monkeypatch: pytest.MonkeyPatch) -> None:
    """On a system whose target is out of reach even without X, no basin is built or tested
    (the benchmark's case): every ``k`` is ruled out by a reach certificate."""
    n = 8
    system, target, x0 = _bench_problem(n, 10.0, 3.0, 0.5)
    tested: list[int] = []
    monkeypatch.setattr(
        ConstrainedZonotope, "membership", lambda self, x: tested.append(1)
    )  # any basin LP would fail loudly here
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 30
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value is None and lower.scanned == 30
    assert set(lower.evidence) == {"farkas"} and not tested


def test_the_states_exclusion_survives_a_radius_sum_that_loses_its_small_terms() -> None:
    """A hull radius summed in plain floating point loses every term below half an ulp of the
    running total (here 1e-16 per step against 1), while the centre moves exactly: the
    "X cannot be kept" exclusion then fired at k = 58 although u = (-1, 0, 1) keeps
    x_1 = -1 in X at every step and reaches T at k = 60 (checked exactly below). The
    radius is now summed upward (found by an adversarial review)."""
    small = 1e-16
    a = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    b = np.diag([1.0, small, 1.0])
    inputs = Zonotope.from_bounds(np.array([-1.0, 0.0, 0.0]), np.array([1.0, 2.0, 1.0]))
    states = (np.array([-10.0, -10.0, -1.0]), np.array([-1.0 + 2e-15, 10.0, 100.0]))
    target = Zonotope.from_bounds(np.array([-1.5, -1.0, 59.5]), np.array([-0.5, 1.0, 61.0]))
    x0 = np.array([-5.0, 0.0, 0.0])
    # the witness, exactly: x_1 = -1 from step 1 on (in X), x_3 = k, x_60 in T
    assert -1.0 <= -1.0 + 2e-15 and 59.5 <= 60 <= 61
    steps = reach_exclusions((a, b, np.zeros((3, 0))), inputs, None, x0, target, states)
    assert "states" not in [step.exclusion for step in itertools.islice(steps, 61)]


def test_the_axis_separation_counts_the_rounding_slack() -> None:
    """The closed-form axis test separates the interval hulls only beyond the rounding
    slack: |offset_i| must exceed (1 + NORM_TOL) times the row's radius *plus* slack_i."""
    generators = np.array([[1.0, 0.0], [0.0, 2.0]])
    offset = np.array([1.0 + 5e-9, 0.5])
    axis = _axis(generators, offset, np.zeros(2))
    assert axis is not None and axis.tolist() == [1.0, 0.0]
    assert _axis(generators, -offset, np.zeros(2)).tolist() == [-1.0, 0.0]  # type: ignore[union-attr]
    assert _axis(generators, offset, np.array([1e-8, 0.0])) is None  # within the slack
    assert _axis(generators, np.array([0.5, -1.0]), np.zeros(2)) is None  # hulls overlap


@at_most(60)
@given(lti_problems())
def test_reach_candidates_are_input_sequences_that_reach_the_target_ignoring_x(
    problem: tuple[System, np.ndarray, Zonotope],
) -> None:
    """Where the elastic LP leaves ``k`` open with factors, :func:`_inputs` turns them into
    ``k`` inputs in U; without a disturbance their trajectory from ``x0`` on the model,
    ignoring X, ends in T shrunk by half of :data:`TARGET_SHRINK` (the block order is
    ``[target, A^0 drive, A^1 drive, ...]``: a reversed sequence ends elsewhere)."""
    system, x0, target = problem
    lo, hi = target.interval_hull()
    pad = 0.5 * TARGET_SHRINK * (hi - lo) / 2
    for k, step in enumerate(_reach(system, x0, target)):
        if step.inputs is None:
            continue
        assert step.exclusion is None and step.inputs.shape == (k, system.model.n_inputs)
        assert np.all(step.inputs >= system.inputs[0] - 1e-12)
        assert np.all(step.inputs <= system.inputs[1] + 1e-12)
        if not system.model.n_disturbances:
            end = simulate(system, x0, step.inputs, np.zeros(0))[-1]
            assert np.all(end >= lo + pad) and np.all(end <= hi - pad), (k, end, lo, hi)


@at_most(60)
@given(lti_problems(), st.sampled_from([1.02, 1.2]))
def test_a_reach_witness_the_scan_accepts_is_a_feasible_horizon(
    problem: tuple[System, np.ndarray, Zonotope], tight: float
) -> None:
    """With X shrunk to just around the start (so that the unconstrained reach LP often
    reaches T only by leaving X), every ``k`` at which the scan accepts the reach LP's
    inputs as a witness has a feasible horizon LP (target grown by 1e-7): the witness check
    refuses the candidates that leave X."""
    system, x0, target = problem
    half = tight * float(np.max(np.abs(x0))) * np.ones(x0.size)
    system = replace(system, states=(-half, half))
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    scan = iter_capture_basins(operator, target, system.state_zonotope(), STEPS)
    steps = scan_reach(scan, Zonotope.point(x0))
    assert steps is not None
    for k, (_, witnessed) in enumerate(itertools.islice(steps, STEPS + 1)):
        if witnessed:
            assert horizon_feasible(system, x0, k, _grown(target, 1e-7)), k


def test_the_inputs_of_the_factors_run_backwards_through_the_blocks() -> None:
    """Two steps of a 1-D input with generator 2 about 1: block ``A^0 drive`` holds
    ``u_1``, block ``A^1 drive`` holds ``u_0``."""
    inputs = Zonotope(np.array([1.0]), np.array([[2.0]]))
    sequence = _inputs(np.array([0.5, -0.25]), inputs, 2)
    assert sequence.tolist() == [[0.5], [2.0]]
    assert _inputs(np.zeros(0), inputs, 0).shape == (0, 1)


def test_a_checked_reach_witness_ends_the_scan_without_a_basin(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """n = 16 of the benchmark: k = 0..4 are excluded by reach certificates, and at k = 5
    the reach LP's inputs pass the witness check, so the scan stops at the true minimum 5
    (the first feasible horizon LP) without building or testing any basin."""
    system, target, x0 = _bench_problem(16)
    built: list[int] = []
    monkeypatch.setattr(ConstrainedZonotope, "membership", lambda self, x: built.append(1))
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    monkeypatch.setattr(type(operator), "within", lambda *args: built.append(1))
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 30
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value == 5 and lower.evidence == ("farkas",) * 5 + ("witness",) and not built
    box = target.interval_hull()
    assert horizon_feasible(system, x0, 5, box)
    assert not any(horizon_feasible(system, x0, k, box) for k in range(5))


def test_a_reach_candidate_that_leaves_x_is_refused() -> None:
    """n = 8 of the benchmark: at k = 24, 25, 26 the reach LP reaches T only by leaving X
    (its candidates exist, the horizon LPs are infeasible); the witness check refuses them,
    the horizon LPs rule those k out, and the scan stops at the true minimum 27."""
    system, target, x0 = _bench_problem(8)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    steps = list(
        itertools.islice(
            reach_exclusions(
                operator.forward, system.input_zonotope(), None, x0, target, system.states
            ),
            28,
        )
    )
    assert all(steps[k].inputs is not None for k in (24, 25, 26, 27))
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 30
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value == 27 and lower.evidence[24:27] == ("farkas",) * 3
    box = target.interval_hull()
    assert horizon_feasible(system, x0, 27, box)
    assert not any(horizon_feasible(system, x0, k, box) for k in (24, 25, 26))


def test_only_a_box_target_is_read_as_its_interval_hull() -> None:
    """:func:`_box`: a target built from bounds is its hull; a rotated one is not a box,
    and the scan then takes no reach witness (its hull would accept points outside it)."""
    box = Zonotope.from_bounds(np.array([-1.0, 0.0]), np.array([1.0, 3.0]))
    assert _box(box) is not None
    assert [v.tolist() for v in _box(box)] == [[-1.0, 0.0], [1.0, 3.0]]  # type: ignore[union-attr]
    rotated = Zonotope(np.zeros(2), np.array([[1.0, 1.0], [1.0, -1.0]]))
    assert _box(rotated) is None


def test_no_reach_witness_for_basins_viable_in_a_set_smaller_than_x() -> None:
    """Basins viable in a kernel inside X (``stay_viable``, design §4) admit fewer
    trajectories than the witness check's X: on the n = 16 benchmark problem with
    V = +-1.1 instead of X = +-2, k = 5 is ruled out by the basin LP (the reach LP's inputs
    at k = 5 stay in X, not in V) and the scan stops at 6, as the plain scan does."""
    system, target, x0 = _bench_problem(16)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    viable = ConstrainedZonotope.from_bounds(-1.1 * np.ones(16), 1.1 * np.ones(16))
    scan = iter_capture_basins(operator, target, viable, 30)
    fast = capture_lower_bound(scan, Zonotope.point(x0))
    assert fast.value == capture_lower_bound(iter(scan), Zonotope.point(x0)).value == 6
    assert "witness" not in fast.evidence and fast.evidence[5] == "outside"


def test_a_reach_witness_on_the_bound_of_u_is_clipped_into_u() -> None:
    """U = [0.7, 0.9] has centre + radius = 0.9000000000000001 in floating point: a target
    that needs u_0 = 0.9 exactly (T = [0.9 - 5e-10, 1], shrunk by 1e-8 of its radius) gets
    the reach candidate 0.9000000000000001, outside U; clipped into U it passes the check,
    so the scan stops at k = 1 by the witness instead of building C_1."""
    system = System(
        LPVModel.from_matrices(np.eye(1), np.eye(1)),
        (np.array([-10.0]), np.array([10.0])),
        (np.array([0.7]), np.array([0.9])),
        (np.zeros(0), np.zeros(0)),
    )
    target = Zonotope.from_bounds([0.9 - 5e-10], [1.0])
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    candidate = list(
        itertools.islice(
            reach_exclusions(
                operator.forward, system.input_zonotope(), None, np.zeros(1), target, system.states
            ),
            2,
        )
    )[1].inputs
    assert candidate is not None and candidate[0, 0] > 0.9
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 3
    )
    assert capture_lower_bound(scan, Zonotope.point([0.0])).evidence == ("farkas", "witness")
