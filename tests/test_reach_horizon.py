"""The certified horizon problem (viability.horizon) against the dense horizon LP oracle
(tests/horizon.py) and against simulated trajectories, including badly scaled systems
(spectral radius above 1, k up to 100), and its use by the reach exclusions and the scan."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
)
from ftceval.viability.horizon import (
    Horizon,
    backward_multipliers,
    horizon_membership,
    infeasible,
)
from ftceval.viability.reach import reach_exclusions
from ftceval.viability.steps import _viability_lost

from .horizon import horizon_feasible
from .strategies import at_most
from .test_viability_reach import _bench_problem, _grown, box_system, lti_problems


def _horizon(system: System, target: Zonotope) -> Horizon:
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    d = system.disturbance_zonotope() if system.model.n_disturbances else None
    return Horizon(operator.forward, system.input_zonotope(), d, system.states, target)


@st.composite
def growing_systems(draw: st.DrawFn) -> tuple[System, np.ndarray, Zonotope]:
    """A random LTI system with spectral radius between 1 and 1.2 (the reachable sets grow
    like ``rho^k``: 8e7 at k = 100), inputs of very different scales, sometimes a
    disturbance; a start and a box target inside a generous X."""
    n = draw(st.integers(2, 4))
    m = draw(st.integers(1, 2))
    q = draw(st.integers(0, 1))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    a = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    a *= draw(st.sampled_from([1.0, 1.1, 1.2])) / max(abs(np.linalg.eigvals(a)))
    b = rng.standard_normal((n, m)) * np.array(draw(st.sampled_from([[1.0], [1e-3], [1e3]])))
    bd = 0.01 * rng.standard_normal((n, q))
    system = box_system(a, b, bd, draw(st.sampled_from([10.0, 1e4, 1e9])))
    x0 = rng.uniform(-1.0, 1.0, n)
    centre = draw(st.sampled_from([0.0, 5.0])) * rng.uniform(-1.0, 1.0, n)
    radius = draw(st.sampled_from([0.01, 0.5]))
    return system, x0, Zonotope.from_bounds(centre - radius, centre + radius)


@at_most(80)
@given(growing_systems(), st.integers(1, 100), st.integers(0, 2**32 - 1))
def test_infeasible_never_certifies_a_simulated_trajectory(
    problem: tuple[System, np.ndarray, Zonotope], steps: int, seed: int
) -> None:
    """A trajectory simulated with random vertex inputs (and disturbances) ends in a target
    padded by a bound of its simulation's rounding, with X wide enough: the horizon problem
    is feasible, so :func:`infeasible` must certify nothing, for the backward multipliers of
    the directions that make that trajectory extreme and for random multipliers."""
    system, x0, _ = problem
    rng = np.random.default_rng(seed)
    a, b, bd = _horizon(system, Zonotope.point(x0)).forward
    states = [x0]
    for _ in range(steps):
        u = rng.choice([-1.0, 1.0], b.shape[1])
        states.append(a @ states[-1] + b @ u + bd @ rng.uniform(-1.0, 1.0, bd.shape[1]))
    scale = float(np.max(np.abs(states)))
    if not np.isfinite(scale) or scale > 1e12:
        return
    pad = 1e-9 * (1.0 + scale)
    target = Zonotope.from_bounds(states[-1] - pad, states[-1] + pad)
    wide = 2.0 * scale + 1.0
    system = replace(system, states=(-wide * np.ones(x0.size), wide * np.ones(x0.size)))
    problem_data = _horizon(system, target)
    for w in [*np.eye(x0.size), *rng.standard_normal((3, x0.size))]:
        assert not infeasible(problem_data, x0, backward_multipliers(a, w, steps))
    assert not infeasible(problem_data, x0, rng.standard_normal((steps, x0.size)))


@at_most(40)
@given(growing_systems())
def test_reach_exclusions_never_rule_out_a_feasible_horizon_at_long_horizons(
    problem: tuple[System, np.ndarray, Zonotope],
) -> None:
    """Badly scaled systems, k = 0..100: every ``k`` the reach certificates exclude has an
    infeasible horizon LP (a target grown by 1e-6 relative to the reachable set, so that
    the oracle's own tolerances cannot excuse a wrong exclusion; every excluded ``k`` with
    ``k % 7 == 0`` is checked, and the last one)."""
    system, x0, target = problem
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    d = system.disturbance_zonotope() if system.model.n_disturbances else None
    steps = reach_exclusions(
        operator.forward, system.input_zonotope(), d, x0, target, system.states
    )
    labels = [step.exclusion for step in itertools.islice(steps, 101)]
    excluded = [k for k, label in enumerate(labels) if label is not None]
    for k in sorted({k for k in excluded if k % 7 == 0} | set(excluded[-1:])):
        a = operator.forward[0]
        size = float(np.max(np.abs(np.linalg.matrix_power(a, k) @ x0))) + 1.0
        assert not horizon_feasible(system, x0, k, _grown(target, 1e-6 * size)), (k, labels[k])


@at_most(40)
@given(lti_problems(), st.integers(1, 8))
def test_horizon_membership_agrees_with_the_dense_horizon_lp(
    problem: tuple[System, np.ndarray, Zonotope], steps: int
) -> None:
    """:func:`horizon_membership`: ``outside`` only where the dense oracle is infeasible on
    a target grown by 1e-7, ``inside`` only where it is feasible on that target (the
    residual tolerance of ``inside``), and ``unknown`` never on these small systems."""
    system, x0, target = problem
    answer = horizon_membership(_horizon(system, target), x0, steps).status
    grown = _grown(target, 1e-7)
    assert answer != "unknown"
    if answer == "outside":
        assert not horizon_feasible(system, x0, steps, grown)
    else:
        assert horizon_feasible(system, x0, steps, grown)
    if horizon_feasible(system, x0, steps, _grown(target, -1e-7)):
        assert answer == "inside"


def test_horizon_membership_refuses_a_start_outside_x() -> None:
    """``x0`` outside X is in no basin (every ``C_k`` lies in X), whatever the dynamics."""
    system, target, x0 = _bench_problem(8)
    assert horizon_membership(_horizon(system, target), 3.0 * x0, 27).status == "outside"
    assert horizon_membership(_horizon(system, target), x0, 27).status == "inside"


def test_the_reach_certifies_every_k_to_100_on_the_badly_scaled_bench_problem() -> None:
    """The benchmark's out-of-reach problem at n = 16 (columns ``A^j B`` spread to 1e5 by
    k = 100): every ``k`` up to 100 is excluded by a reach certificate (the a-priori
    rounding bound alone, carried through ``|A|^k``, stopped certifying at k = 76)."""
    system, target, x0 = _bench_problem(16, 10.0, 3.0, 0.5)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.forward is not None
    steps = reach_exclusions(
        operator.forward, system.input_zonotope(), None, x0, target, system.states
    )
    assert [step.exclusion for step in itertools.islice(steps, 101)] == ["target"] * 101


def test_the_scan_answers_exact_basins_by_the_horizon_lp_without_building_them(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """n = 8 of the benchmark (X binds): k = 24..26 are ruled out and k = 27 is found by
    the horizon LP, with no backward step and no basin LP."""
    system, target, x0 = _bench_problem(8)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    built: list[int] = []
    monkeypatch.setattr(ConstrainedZonotope, "membership", lambda self, x: built.append(1))
    monkeypatch.setattr(type(operator), "within", lambda *args: built.append(1))
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 30
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value == 27 and lower.evidence[24:] == ("farkas",) * 3 + ("inside",)
    assert not built


@at_most(40)
@given(lti_problems(), st.integers(1, 8), st.sampled_from([1.0, 0.3]))
def test_viability_lost_only_where_no_trajectory_keeps_x(
    problem: tuple[System, np.ndarray, Zonotope], steps: int, tight: float
) -> None:
    """The viability problem (no target): :func:`horizon_membership` says ``outside`` only
    where the dense oracle with the goal X (grown by 1e-7) is infeasible, and so does
    :func:`_viability_lost` on the multipliers of the capture answer; X is sometimes
    shrunk around the start so that it binds."""
    system, x0, target = problem
    half = np.maximum(tight * system.states[1], 1.01 * np.abs(x0))
    system = replace(system, states=(-half, half))
    problem_data = _horizon(system, target)
    lo, hi = system.states
    keeps = horizon_feasible(system, x0, steps, (lo - 1e-7, hi + 1e-7))
    viability = horizon_membership(replace(problem_data, target=None), x0, steps)
    assert not (keeps and viability.status == "outside")
    capture = horizon_membership(problem_data, x0, steps)
    assert not (keeps and _viability_lost(problem_data, x0, capture.multipliers))
    if not horizon_feasible(system, x0, steps, (lo + 1e-7, hi - 1e-7)):
        assert viability.status == "outside" or keeps


def test_the_x_binds_bench_problem_at_n_32_is_decided_exactly_to_100() -> None:
    """n = 32 of the benchmark (X binds): the reach rules out k = 0..32; at k = 33 the
    viability problem is infeasible (no trajectory keeps X for 33 steps), so every k up to
    100 is ruled out (the previous scan stopped at 83 on an undecided basin LP)."""
    system, target, x0 = _bench_problem(32)
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    scan = iter_capture_basins(
        operator, target, ConstrainedZonotope.from_zonotope(system.state_zonotope()), 100
    )
    lower = capture_lower_bound(scan, Zonotope.point(x0))
    assert lower.value is None and lower.scanned == 100
    assert set(lower.evidence) == {"farkas"}
    assert not horizon_feasible(system, x0, 33, system.states)
