"""The forward branch-and-bound prover (design §8) against independent evidence: sampled
trajectories of random nonlinear systems (soundness), the exact LTI horizon LP, and the
robot of the paper."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ftceval.model import (
    DynamicsModel,
    LPVModel,
    MatrixFunction,
    Parameter,
    compile_expression,
)
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import System
from ftceval.viability.evaluation import case_system
from ftceval.viability.prover import (
    BasinHulls,
    ProverBudget,
    _Boxes,
    _outward_hull,
    _Search,
    _sensitivity_split,
    forward_lower_bound,
    prove_unreachable,
    splittable_states,
)
from ftceval.viability.prover_enclosure import (
    Bounds,
    Enclosures,
    ForwardModel,
    _cell_hull,
    enclose,
    matvec,
)
from ftceval.viability.prover_norm import NormGroup
from ftceval.viability.witness import lti_impossible, lti_witness

ROOT = Path(__file__).resolve().parent.parent
ROBOT = ROOT / "scenarios" / "robot" / "omega-faults.yaml"
SMALL = ProverBudget(max_boxes=2000, max_seconds=2.0, batch=256)


# ------------------------------------------------------------------ random nonlinear systems
@dataclasses.dataclass(frozen=True)
class Problem:
    system: System
    rho: tuple[float, float] | None


def _problem(model: LPVModel | DynamicsModel, m: int, with_rho: bool) -> Problem:
    """The random plants' common boxes: X = ±10, U = ±1, D = ±0.2, rho in [0, 1]."""
    system = System(
        model,
        (-10 * np.ones(2), 10 * np.ones(2)),
        (-np.ones(m), np.ones(m)),
        (np.array([-0.2]), np.array([0.2])),
        tuple(model.parameter_cells()),
    )
    return Problem(system, (0.0, 1.0) if with_rho else None)


@st.composite
def nonlinear_systems(draw: st.DrawFn) -> Problem:
    """Two states, one or two inputs, a disturbance, optionally an exogenous ``rho`` that
    varies per step, discrete or Euler-discretised continuous time; entries mix sin, cos,
    exp and products of states."""
    c = [draw(st.floats(-0.3, 0.3)) for _ in range(8)]
    m = draw(st.integers(1, 2))
    with_rho = draw(st.booleans())
    continuous = draw(st.booleans())  # forward Euler of the same matrices, T = 0.5
    names = {"x0", "x1", "rho"} if with_rho else {"x0", "x1"}
    rho = "rho" if with_rho else "0.5"

    def e(text: str) -> object:
        return compile_expression(text, names)

    a = ((1.0, e(f"{c[0]}*sin(x1)")), (e(f"{c[1]}*cos(x0) + {c[2]}*{rho}"), 1.0))
    b_rows = [[e(f"1 + {c[3]}*x1")], [e(f"{c[4]}*exp(-x0**2) + 0.5")]]
    if m == 2:
        b_rows[0].append(e(f"{c[5]}*{rho}"))
        b_rows[1].append(e(f"1 + {c[6]}*x0*x1"))
    bd = ((0.1,), (e(f"{c[7]}*cos(x1)"),))
    model = lpv_plant(
        a,
        b_rows,
        bd,
        with_rho,
        time="continuous" if continuous else "discrete",
        sample_time=0.5 if continuous else 1.0,
    )
    return _problem(model, m, with_rho)


def lpv_plant(
    a: object, b_rows: list[list[object]], bd: object, with_rho: bool, **options: object
) -> LPVModel:
    """The random quasi-LPV plants' model: states ``x0, x1``, inputs ``u0..``, disturbance
    ``d0``, the parameter ``rho`` in [0, 1] when asked, ``options`` passed on."""
    return LPVModel(
        states=("x0", "x1"),
        inputs=tuple(f"u{i}" for i in range(len(b_rows[0]))),
        disturbances=("d0",),
        a=MatrixFunction(a),  # type: ignore[arg-type]
        b=MatrixFunction(tuple(tuple(r) for r in b_rows)),  # type: ignore[arg-type]
        bd=MatrixFunction(bd),  # type: ignore[arg-type]
        parameters=(Parameter("rho", 0.0, 1.0, 3),) if with_rho else (),
        **options,  # type: ignore[arg-type]
    )


@st.composite
def dynamics_systems(draw: st.DrawFn) -> Problem:
    """The same sizes written as ``model.dynamics`` rows, nonlinear in the inputs too
    (``u**2``, ``tanh(u)``, ``x u / (2 + x^2)``), discrete or Euler with T = 0.5."""
    c = [draw(st.floats(-0.3, 0.3)) for _ in range(9)]
    m = draw(st.integers(1, 2))
    with_rho = draw(st.booleans())
    continuous = draw(st.booleans())
    inputs = tuple(f"u{i}" for i in range(m))
    names = {"x0", "x1", "d0", *inputs} | ({"rho"} if with_rho else set())
    rho = "rho" if with_rho else "0.5"
    last = inputs[-1]
    rows = (
        f"{c[0]}*sin(x1) + u0*(1 + {c[1]}*x1) + {c[2]}*tanh({last}) + 0.1*d0",
        f"{c[3]}*cos(x0)*x1 + {c[4]}*{rho} + (0.5 + {c[5]}*exp(-x0**2))*u0"
        f" + {c[6]}*u0**2 + {c[7]}*x0*{last}/(2 + x1**2) + {c[8]}*cos(x1)*d0",
    )
    if not continuous:  # a discrete map near the identity
        rows = (f"x0 + {rows[0]}", f"x1 + {rows[1]}")
    model = DynamicsModel(
        states=("x0", "x1"),
        inputs=inputs,
        disturbances=("d0",),
        rows=tuple(compile_expression(r, names) for r in rows),
        parameters=(Parameter("rho", 0.0, 1.0, 3),) if with_rho else (),
        time="continuous" if continuous else "discrete",
        sample_time=0.5 if continuous else 1.0,
    )
    return _problem(model, m, with_rho)


def both_forms() -> st.SearchStrategy[Problem]:
    """Random plants in either model form (A/B/Bd matrices or ``dynamics`` rows)."""
    return st.one_of(nonlinear_systems(), dynamics_systems())


def _sample_path(
    problem: Problem, x0: np.ndarray, inputs: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """A trajectory under ``inputs`` with d and rho drawn afresh at every step."""
    system = problem.system
    path = [x0]
    for u in inputs:
        d = rng.uniform(*system.disturbances)
        params = {} if problem.rho is None else {"rho": float(rng.uniform(*problem.rho))}
        path.append(system.model.step(path[-1], u, d, params))
    return np.array(path)


def integrator(b: np.ndarray, u: tuple[float, float]) -> System:
    """``x+ = x + B u`` with ``X = ±10`` and every input in ``u``."""
    n, m = b.shape
    return System(
        LPVModel.from_matrices(np.eye(n), b),
        (np.full(n, -10.0), np.full(n, 10.0)),
        (np.full(m, u[0]), np.full(m, u[1])),
        (np.zeros(0), np.zeros(0)),
    )


@dataclasses.dataclass(frozen=True)
class EnclosedBox:
    """A random input-sequence box ``[lo, hi]`` around ``centre`` (in ``±0.5``), from a
    random ``x0``, enclosed with the wide constraint boxes ``limits``."""

    rng: np.random.Generator
    x0: np.ndarray
    centre: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    limits: tuple[np.ndarray, np.ndarray]
    enclosures: Enclosures


def enclosed_box(problem: Problem, steps: int, seed: int) -> EnclosedBox:
    rng = np.random.default_rng(seed)
    m = problem.system.model.n_inputs
    x0 = rng.uniform(-1, 1, 2)
    centre = rng.uniform(-0.5, 0.5, steps * m)
    radius = rng.uniform(0.0, 0.5, steps * m)
    lo, hi = centre - radius, centre + radius
    wide = (np.full((steps, 2), -1e6), np.full((steps, 2), 1e6))
    enclosures = enclose(ForwardModel.of(problem.system), x0, lo[None], hi[None], wide)
    return EnclosedBox(rng, x0, centre, lo, hi, wide, enclosures)


def sampled_plants(test: Callable[[Problem, int, int], None]) -> Callable[..., None]:
    """``test`` run on 40 random plants of either form, horizons 1..4 and a seed for its
    samples."""
    drawn = given(both_forms(), st.integers(1, 4), st.integers(0, 10**6))(test)
    return settings(max_examples=40, deadline=None)(drawn)


@sampled_plants
def test_forward_enclosure_contains_every_sampled_trajectory(
    problem: Problem, steps: int, seed: int
) -> None:
    box = enclosed_box(problem, steps, seed)
    rng, x0, centre, lo, hi, enclosures = (
        box.rng,
        box.x0,
        box.centre,
        box.lo,
        box.hi,
        box.enclosures,
    )
    m = problem.system.model.n_inputs
    assert enclosures.alive.all()
    for _ in range(20):
        u = rng.uniform(lo, hi)
        path = _sample_path(problem, x0, u.reshape(steps, m), rng)
        if np.max(np.abs(path)) > 1e5:
            continue
        delta = Bounds.point(np.broadcast_to(u - centre, (steps, u.size)))
        s = Bounds(enclosures.s.lo[0], enclosures.s.hi[0])
        mv = Bounds.point(enclosures.x_hat[0]) + matvec(s, delta)
        mv = mv + Bounds(enclosures.r.lo[0], enclosures.r.hi[0])
        assert np.all(mv.lo <= path[1:]) and np.all(path[1:] <= mv.hi)
        kept = enclosures.boxes  # what the pruning uses: natural ∩ mean value
        assert np.all(kept.lo[0] <= path[1:]) and np.all(path[1:] <= kept.hi[0])


@dataclasses.dataclass(frozen=True)
class Sampled:
    """A sampled admissible trajectory ``path`` from ``x0`` and a tight target around its
    end point (pruning is aggressive right next to it)."""

    rng: np.random.Generator
    x0: np.ndarray
    path: np.ndarray
    target: tuple[np.ndarray, np.ndarray]
    inputs: np.ndarray


def sampled(problem: Problem, steps: int, seed: int) -> Sampled | None:
    """A random sequence in U from a random start, ``None`` when its path leaves ``|x| <= 9``
    (not admissible: X is ``±10``)."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-1, 1, 2)
    inputs = rng.uniform(-1, 1, (steps, problem.system.model.n_inputs))
    path = _sample_path(problem, x0, inputs, rng)
    if np.max(np.abs(path)) > 9:
        return None
    return Sampled(rng, x0, path, (path[-1] - 0.01, path[-1] + 0.01), inputs)


@sampled_plants
def test_prover_never_rules_out_a_horizon_that_a_sampled_sequence_reaches(
    problem: Problem, steps: int, seed: int
) -> None:
    case = sampled(problem, steps, seed)
    assume(case is not None)
    assert case is not None
    target = case.target
    outcome = prove_unreachable(problem.system, case.x0, steps, target, SMALL)
    assert outcome.status != "proved_impossible"
    if outcome.status == "found":
        assert outcome.inputs is not None and outcome.trajectory is not None
        assert np.all(outcome.trajectory[-1] >= target[0] - 1e-12)
        assert np.all(outcome.trajectory[-1] <= target[1] + 1e-12)


@settings(max_examples=30, deadline=None)
@given(both_forms(), st.integers(2, 4), st.integers(0, 10**6))
def test_prover_meeting_the_basins_never_rules_out_a_horizon_that_a_sampled_sequence_reaches(
    problem: Problem, steps: int, seed: int
) -> None:
    """Meet in the middle: boxes standing in for the basin hulls (any over-approximation of
    the states ``x_{N-j}`` of a trajectory that reaches the target at N: here the sampled
    path ± a small random margin) confine the intermediate states; the sampled sequence
    must still not be ruled out."""
    case = sampled(problem, steps, seed)
    assume(case is not None)
    assert case is not None
    path = case.path
    margins = case.rng.uniform(0.0, 0.05, path.shape)
    # basins[j] holds x_{N-j}: j = 0 the end point, up to j = N - 1 the first step
    basins = [(path[-1 - j] - margins[j], path[-1 - j] + margins[j]) for j in range(steps)]
    outcome = prove_unreachable(problem.system, case.x0, steps, case.target, SMALL, basins)
    assert outcome.status != "proved_impossible"


def test_prover_proves_an_unreachable_target_and_finds_a_reachable_one() -> None:
    """Scalar ``x+ = x + u``, |u| <= 1, from 0: the target [2.5, 3] needs 3 steps."""
    system = integrator(np.eye(1), (-1.0, 1.0))
    target = (np.array([2.5]), np.array([3.0]))
    bound = forward_lower_bound(system, Zonotope.point(np.zeros(1)), target, 0, 5, SMALL)
    assert bound.lower == 3
    assert [h.status for h in bound.horizons] == ["proved_impossible"] * 3 + ["found"]
    found = bound.horizons[-1]
    assert found.inputs is not None and found.trajectory is not None
    assert 2.5 <= found.trajectory[-1, 0] <= 3.0


# ------------------------------------------------------------------ LTI: the exact LP
def _random_lti(seed: int) -> tuple[System, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    n = 2
    a = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    b = rng.standard_normal((n, 1))
    model = LPVModel.from_matrices(a, b)
    system = System(
        model,
        (-5 * np.ones(n), 5 * np.ones(n)),
        (-np.ones(1), np.ones(1)),
        (np.zeros(0), np.zeros(0)),
    )
    x0 = rng.uniform(-3, 3, n)
    return system, x0, (-0.5 * np.ones(n), 0.5 * np.ones(n))


def test_prover_agrees_with_the_exact_lti_lp() -> None:
    decided = 0
    cases = 0
    for seed in range(12):
        system, x0, target = _random_lti(seed)
        for steps in (1, 2, 3, 4):
            cases += 1
            impossible = lti_impossible(system, x0, steps, target)
            witness = lti_witness(system, Zonotope.point(x0), steps, target, 0.0)
            outcome = prove_unreachable(system, x0, steps, target, SMALL)
            if outcome.status == "proved_impossible":
                assert witness is None, (seed, steps)
                decided += impossible
            elif outcome.status == "found":
                assert not impossible, (seed, steps)
                decided += witness is not None
    assert decided >= 0.8 * cases  # agreement, not only consistency


# ------------------------------------------------------------------ the robot of the paper
def _robot(fault: str, heading_sign: float = -1.0) -> tuple[System, np.ndarray, tuple]:  # type: ignore[type-arg]
    scenario = load_scenario(ROBOT)
    case = scenario.case(fault)
    system = case_system(scenario, case)
    if heading_sign > 0:  # e_theta+ = e_theta + Ts omega: the sign Eqs. (23)-(24) print
        rows = list(system.model.b.entries)
        rows[2] = (0.0, compile_expression("Ts", {"Ts"}))
        model = dataclasses.replace(system.model, b=MatrixFunction(tuple(rows)))
        system = dataclasses.replace(system, model=model)
    return system, case.initial.zonotope().center, (scenario.target.lower, scenario.target.upper)


def test_robot_first_e0_needs_more_than_four_steps_with_the_printed_heading_sign() -> None:
    """With the sign the paper prints (contradicting its Eq. (22)) the first E0 needs five
    steps, not the paper's three: the reason the scenario uses omega_r - omega."""
    system, x0, target = _robot("omega-0.2", heading_sign=1.0)
    bound = forward_lower_bound(system, Zonotope.point(x0), target, 0, 4, ProverBudget())
    assert bound.lower is None  # every N <= 4 proven impossible
    assert all(h.status == "proved_impossible" for h in bound.horizons)


@pytest.mark.parametrize("fault", ["omega-0.2"])
def test_robot_first_e0_lower_bound_is_three_as_in_the_paper(fault: str) -> None:
    system, x0, target = _robot(fault)
    bound = forward_lower_bound(system, Zonotope.point(x0), target, 0, 6, ProverBudget())
    assert bound.lower == 3
    assert bound.horizons[-1].status == "found"


def test_one_uncapturable_corner_excludes_a_horizon_for_the_set() -> None:
    """x+ = x + u, |u| <= 1, E0 = [-1, 0], target [2.5, 3]: the centre reaches it in 3
    steps, the corner -1 needs 4, so 3 is ruled out for the set by that corner."""
    system = integrator(np.eye(1), (-1.0, 1.0))
    target = (np.array([2.5]), np.array([3.0]))
    initial = Zonotope.from_bounds([-1.0], [0.0])
    bound = forward_lower_bound(system, initial, target, 0, 6, SMALL)
    assert bound.lower == 4
    assert bound.horizons[3].status == "proved_impossible"
    assert bound.horizons[3].start[0] == pytest.approx(-1.0)
    assert bound.horizons[3].boxes >= 2  # the centre's search counts too


def test_basin_hulls_keep_what_the_scan_consumed_and_an_empty_basin_excludes() -> None:
    """:class:`BasinHulls` passes the basins through and keeps the hulls of those consumed
    (``None``, an empty basin, as an empty box); an empty ``C_1`` rules out every N >= 2
    without a single box, while the scalar ``x+ = x + u`` still reaches [2.5, 3] in 3
    steps when the basins allow it."""
    basins = [Zonotope.from_bounds([2.5], [3.0]), Zonotope.from_bounds([1.5], [3.0]), None]
    hulls = BasinHulls(iter(basins), 1)
    assert [b is None for b in hulls][:2] == [False, False]
    assert np.allclose(hulls.boxes[1][0], [1.5]) and np.isinf(hulls.boxes[2][0][0])
    system = integrator(np.eye(1), (-1.0, 1.0))
    target = (np.array([2.5]), np.array([3.0]))
    excluded = prove_unreachable(system, np.zeros(1), 3, target, SMALL, hulls.boxes)
    assert excluded.status == "proved_impossible" and excluded.boxes == 0
    found = prove_unreachable(system, np.zeros(1), 3, target, SMALL, hulls.boxes[:2])
    assert found.status == "found"


_CELL = st.tuples(st.floats(-10, 10), st.floats(0, 5)).map(lambda t: (t[0], t[0] + t[1]))


@given(st.lists(st.dictionaries(st.sampled_from(["p", "q"]), _CELL, min_size=1), min_size=1))
def test_cell_hull_contains_every_cell_and_no_more(
    cells: list[dict[str, tuple[float, float]]],
) -> None:
    """``_cell_hull`` (the prover's *exists rho* range): every cell lies inside it, and each
    bound is some cell's bound (not wider than the cells' union needs)."""
    hull = _cell_hull(cells)
    assert set(hull) == {name for cell in cells for name in cell}
    for cell in cells:
        for name, (lo, hi) in cell.items():
            assert hull[name][0] <= lo and hi <= hull[name][1]
    for name, (lo, hi) in hull.items():
        assert lo in [c[name][0] for c in cells if name in c]
        assert hi in [c[name][1] for c in cells if name in c]


@given(st.integers(1, 4), st.integers(1, 12), st.integers(0, 10**6))
def test_outward_hull_contains_every_sampled_member_of_a_zonotope_basin(
    n: int, p: int, seed: int
) -> None:
    """``_outward_hull`` (the prover's hard bound on ``x_k``): contains the plain hull and every
    member ``c + G xi`` evaluated in exact rational arithmetic, corners included."""
    from fractions import Fraction

    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-3, 4)
    basin = Zonotope(scale * rng.standard_normal(n), scale * rng.standard_normal((n, p)))
    lo, hi = _outward_hull(basin)
    plain_lo, plain_hi = basin.interval_hull()
    assert np.all(lo <= plain_lo) and np.all(plain_hi <= hi)
    for _ in range(8):
        xi = np.sign(rng.standard_normal(p))
        for i in range(n):
            exact = Fraction(basin.center[i]) + sum(
                Fraction(g) * Fraction(s) for g, s in zip(basin.generators[i], xi, strict=True)
            )
            assert Fraction(lo[i]) <= exact <= Fraction(hi[i])


def test_a_split_by_float_sensitivities_halves_the_most_influential_input() -> None:
    """``_sensitivity_split`` on ``x+ = x + 3 u0 + u1`` over two steps: the first input
    moves ``x_2`` three times as much as the second, so a box is cut in half along
    ``u0`` of one step (the two halves tile it), and the search remembers the box
    centre as the best so far."""
    system = System(
        LPVModel.from_matrices(np.eye(1), np.array([[3.0, 1.0]])),
        (np.array([-10.0]), np.array([10.0])),
        (-np.ones(2), np.ones(2)),
        (np.zeros(0), np.zeros(0)),
    )
    boxes = _Boxes(
        -np.ones((1, 4)), np.ones((1, 4)), np.full((1, 2, 1), -10.0), np.full((1, 2, 1), 10.0)
    )
    search = _Search([])
    target = (np.array([5.0]), np.array([6.0]))
    assert _sensitivity_split(system, np.zeros(1), boxes, target, search) is None
    (halves,) = search.stack
    cut = np.flatnonzero(halves.lo[0] != halves.lo[1])
    assert cut.size == 1 and cut[0] in (0, 2)  # u0 of step 0 or of step 1
    assert halves.hi[0, cut[0]] == halves.lo[1, cut[0]] == 0.0
    assert search.best is not None and np.allclose(search.best, 0.0)


def test_the_states_the_search_may_split_are_those_the_norm_group_reads_nonlinearly() -> None:
    """The robot's heading enters its position rows (the norm group) through cos and sin:
    its domains may be bisected; without the norm group nothing is, and a linear plant has
    no such state at all."""
    system, _, _ = _robot("omega-0.01")
    group = NormGroup.of(system.model.step_map)
    assert group is not None and group.states == (0, 1)
    assert splittable_states(system, group).tolist() == [False, False, True]
    assert not splittable_states(system, None).any()
    linear = integrator(np.eye(2), (-1.0, 1.0))
    assert not splittable_states(linear, NormGroup.of(linear.model.step_map)).any()


def test_a_state_split_halves_one_state_domain_and_shares_the_inputs() -> None:
    """``bisect`` at ``steps*m + k*n + i`` cuts the domain of state i at step k at its
    midpoint (the halves tile it) and copies the input box into both halves; below
    ``steps*m`` it cuts an input and shares the domains."""
    rng = np.random.default_rng(4)
    steps, m, n = 3, 2, 2
    lo, x_lo = rng.uniform(-2, -1, (2, steps * m)), rng.uniform(-2, -1, (2, steps, n))
    boxes = _Boxes(lo, lo + 2.0, x_lo, x_lo + 4.0)
    state, flat = (1, 1), steps * m + 1 * n + 1
    halves = boxes.bisect(np.array([flat, 3]))
    left, right = halves.take(slice(0, 2)), halves.take(slice(2, 4))  # both boxes, each half
    assert np.array_equal(left.lo, boxes.lo) and np.array_equal(right.hi, boxes.hi)
    middle = (boxes.x_lo[0][state] + boxes.x_hi[0][state]) / 2
    assert left.x_hi[0][state] == right.x_lo[0][state] == middle
    assert np.array_equal(left.lo[0], right.lo[0]) and np.array_equal(left.hi[0], right.hi[0])
    untouched = np.ones((steps, n), dtype=bool)
    untouched[state] = False
    assert np.array_equal(left.x_hi[0][untouched], boxes.x_hi[0][untouched])
    assert np.array_equal(right.x_lo[0][untouched], boxes.x_lo[0][untouched])
    # the second box was cut at input 3 and shares its state domains
    assert left.hi[1, 3] == right.lo[1, 3] == (boxes.lo[1, 3] + boxes.hi[1, 3]) / 2
    assert np.array_equal(left.x_lo[1], boxes.x_lo[1])
    assert np.array_equal(right.x_hi[1], boxes.x_hi[1])


def _holds(boxes: _Boxes, inputs: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Per box: whether the sequence ``inputs`` and its states ``path[1:]`` lie in it."""
    return np.all((boxes.lo <= inputs) & (inputs <= boxes.hi), axis=1) & np.all(
        (boxes.x_lo <= path[1:]) & (path[1:] <= boxes.x_hi), axis=(1, 2)
    )


def losses(
    system: System,
    x0: np.ndarray,
    inputs: np.ndarray,
    path: np.ndarray,
    target: tuple[np.ndarray, np.ndarray],
    budget: ProverBudget,
) -> list[int]:
    """Run the prover on the admissible trajectory ``path`` of ``inputs`` (steps, m) and
    return the box counts at which a batch was taken while no box of the batch or of the
    stack held it any more (empty: it was never lost until the search stopped)."""
    pop = _Search.pop
    flat = inputs.ravel()
    lost: list[int] = []

    def watched(search: _Search, batch: int) -> _Boxes:
        taken = pop(search, batch)
        parts = [taken, *search.stack]
        if not any(_holds(part, flat, path).any() for part in parts if len(part)):
            lost.append(search.boxes)
        return taken

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_Search, "pop", watched)
        prove_unreachable(system, x0, inputs.shape[0], target, budget)
    return lost


@sampled_plants
def test_the_search_never_loses_a_sampled_admissible_trajectory(
    problem: Problem, steps: int, seed: int
) -> None:
    """Stronger than the verdict: at every batch the search takes, the sampled sequence and
    its trajectory lie in some box of the batch or of the stack (contraction, the norm
    bounds, the enclosures and every split keep every admissible trajectory), until the
    search stops."""
    case = sampled(problem, steps, seed)
    assume(case is not None)
    assert case is not None
    assert not losses(problem.system, case.x0, case.inputs, case.path, case.target, SMALL)
