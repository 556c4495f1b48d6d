"""Viability on constrained zonotopes against independent oracles: the horizon LP over the
input sequence (states eliminated, a different formulation from the CZ), the N-step viable
set by LP, and ZonoOpt's constrained-zonotope basins (compared by support values with our
HiGHS LP, never by its own ``contains_point``)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import linprog

from ftceval.model import LPVModel
from ftceval.scenario import load_scenario
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
    viability_kernel,
)
from ftceval.viability.evaluation import case_system

from .horizon import horizon_feasible, predictions

ROOT = Path(__file__).resolve().parent.parent
CONSTRAINED = ViabilitySettings(sets="constrained")


def _system(a: np.ndarray, b: np.ndarray, x_box: float = 10.0) -> System:
    n, m = b.shape
    return System(
        LPVModel.from_matrices(a, b),
        (-x_box * np.ones(n), x_box * np.ones(n)),
        (-np.ones(m), np.ones(m)),
        (np.zeros(0), np.zeros(0)),
    )


def _random_system(n: int, seed: int) -> System:
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    return _system(a, rng.standard_normal((n, max(1, n // 2))))


def _horizon_support(
    system: System, steps: int, goal: tuple[np.ndarray, np.ndarray], d: np.ndarray
) -> float:
    """``max d'x0`` over x0 in X, inputs in U, ``x_j`` in X for ``j < steps`` and ``x_steps``
    in ``goal`` — the exact basin's support, as one LP in ``(x0, u_0..u_{steps-1})`` with the
    predictions ``x_j = A^j x0 + sum_i A^(j-1-i) B u_i`` written out (no CZ involved)."""
    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    m = b.shape[1]
    x_lo, x_hi = system.states
    rows, rhs = [], []
    for j, phi, gamma in predictions(a, b, steps):
        lo, hi = goal if j == steps else (x_lo, x_hi)
        block = np.hstack([phi, gamma])
        rows += [block, -block]
        rhs += [hi, -lo]
    lo0, hi0 = (x_lo, x_hi) if steps else (np.maximum(goal[0], x_lo), np.minimum(goal[1], x_hi))
    inputs = list(zip(*system.inputs, strict=True))
    bounds = list(zip(lo0, hi0, strict=True)) + inputs * steps
    cost = -np.concatenate([d, np.zeros(steps * m)])
    result = linprog(
        cost,
        A_ub=np.vstack(rows) if rows else None,
        b_ub=np.concatenate(rhs) if rhs else None,
        bounds=bounds,
        method="highs",
    )
    assert result.status == 0, result.message
    return float(-result.fun)


@pytest.mark.parametrize("n", [2, 3, 4, 6, 8, 11, 16])
def test_lti_basins_have_the_support_of_the_horizon_lp(n: int) -> None:
    """Exact LTI basins: at every k = 0..30, the support of C_k in two random directions
    equals the horizon LP's (primal and dual bound within 1e-7), for n = 2..16."""
    steps = 30
    system = _random_system(n, n)
    operator = backward_operator(system, CONSTRAINED)
    goal = (-0.5 * np.ones(n), 0.5 * np.ones(n))
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    basins = list(iter_capture_basins(operator, Zonotope.from_bounds(*goal), viable, steps))
    assert len(basins) == steps + 1
    rng = np.random.default_rng(n)
    for k, basin in enumerate(basins):
        assert basin is not None
        for d in rng.standard_normal((2, n)):
            ours = basin.support(d)
            truth = _horizon_support(system, k, goal, d)
            tol = 1e-7 * (1.0 + abs(truth))
            assert ours.upper == pytest.approx(truth, abs=tol), k
            assert ours.lower == pytest.approx(truth, abs=tol), k


def test_kernel_iterates_are_the_n_step_viable_sets() -> None:
    system = _random_system(3, 4)
    # a tight state box: the N-step viable sets shrink at every step
    system = System(system.model, (-np.ones(3), np.ones(3)), system.inputs, system.disturbances)
    operator = backward_operator(system, CONSTRAINED)
    steps = 5
    kernel = viability_kernel(operator, max_iterations=steps, tolerance=0.0)
    assert kernel.constrained is not None
    rng = np.random.default_rng(5)
    for d in rng.standard_normal((4, 3)):
        # K_t: stay in X for t steps (x_t in X is the "goal")
        truth = _horizon_support(system, kernel.iterations, system.states, d)
        assert kernel.constrained.support(d).upper == pytest.approx(truth, abs=1e-7)


def _n_step_viable(system: System, x: np.ndarray, steps: int, margin: float) -> bool:
    """Is there an input sequence keeping ``x`` in X (shrunk by ``margin`` when > 0, grown
    when < 0) for ``steps`` steps? (horizon LP feasibility)."""
    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    m = b.shape[1]
    lo, hi = system.states[0] + margin, system.states[1] - margin
    rows, rhs = [], []
    for _, phi, gamma in predictions(a, b, steps):
        rows += [gamma, -gamma]
        rhs += [hi - phi @ x, -(lo - phi @ x)]
    result = linprog(
        np.zeros(steps * m),
        A_ub=np.vstack(rows),
        b_ub=np.concatenate(rhs),
        bounds=[(-1.0, 1.0)] * (steps * m),
        method="highs",
    )
    return bool(result.status == 0)


def test_double_integrator_kernel_is_strictly_inside_x_and_equals_the_truth() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "examples" / "double-integrator.yaml")
    system = case_system(scenario, scenario.case("healthy"))
    kernel = viability_kernel(backward_operator(system, CONSTRAINED))
    assert kernel.stop == "converged"
    cz = kernel.constrained
    assert cz is not None
    width = system.states[1] - system.states[0]
    assert cz.area() < 0.95 * float(np.prod(width))  # the corners of X are not viable
    # the zonotope path cannot represent X ∩ Pre(X): its kernel is X
    assert viability_kernel(backward_operator(system, ViabilitySettings())).iterations == 1
    decided = 0
    for p in np.linspace(-10.0, 10.0, 9):
        for s in np.linspace(-3.0, 3.0, 9):
            x = np.array([p, s])
            viable = _n_step_viable(system, x, 40, 1e-7)
            maybe = _n_step_viable(system, x, 40, -1e-7)
            if viable == maybe:  # not within 1e-7 of the boundary
                decided += 1
                assert cz.membership(x).status == ("inside" if viable else "outside"), x
    assert decided >= 70


def test_singular_a_is_accepted_and_exact() -> None:
    # a pure delay state: x1+ = u, x2+ = x1 (A singular)
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[1.0], [0.0]])
    system = _system(a, b, 2.0)
    with pytest.raises(np.linalg.LinAlgError):
        backward_operator(system, ViabilitySettings())
    operator = backward_operator(system, CONSTRAINED)
    goal = (np.array([-0.1, 0.4]), np.array([0.1, 0.6]))
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    basins = list(iter_capture_basins(operator, Zonotope.from_bounds(*goal), viable, 3))
    for k in (1, 2, 3):
        basin = basins[k]
        assert basin is not None
        for d in (np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([-1.0, 0.3])):
            assert basin.support(d).upper == pytest.approx(
                _horizon_support(system, k, goal, d), abs=1e-8
            )
    # x2 can only take x1's value: from x = (0.5, 0) the target's x2 = 0.5 needs 2 steps
    lower = capture_lower_bound(
        iter_capture_basins(operator, Zonotope.from_bounds(*goal), viable, 3),
        Zonotope.point([0.0, 0.0]),
    )
    assert lower.value == 2


def test_capture_steps_on_constrained_basins_match_the_horizon_lp() -> None:
    system = _random_system(4, 6)
    operator = backward_operator(system, CONSTRAINED)
    goal = (-0.5 * np.ones(4), 0.5 * np.ones(4))
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    x0 = np.full(4, 1.5)
    lower = capture_lower_bound(
        iter_capture_basins(operator, Zonotope.from_bounds(*goal), viable, 30),
        Zonotope.point(x0),
    )
    assert lower.value is not None and lower.value > 0
    assert set(lower.evidence[:-1]) <= {"outside", "farkas"}

    # the first k with a feasible horizon LP (a target grown by 1e-7 for the "no" side)
    assert horizon_feasible(system, x0, lower.value, goal)
    grown = (goal[0] - 1e-7, goal[1] + 1e-7)
    assert not any(horizon_feasible(system, x0, k, grown) for k in range(lower.value))


def test_zonoopt_basins_have_our_support_values() -> None:
    zonoopt = pytest.importorskip("zonoopt")
    from scipy.sparse import csc_matrix

    system = _random_system(4, 7)
    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    goal = Zonotope.from_bounds(-0.5 * np.ones(4), 0.5 * np.ones(4))
    x, u = system.state_zonotope(), system.input_zonotope()

    def zono(z: Zonotope) -> object:
        return zonoopt.Zono(csc_matrix(z.generators), z.center)

    joint = zonoopt.cartesian_product(zono(x), zono(u))
    theirs = zonoopt.intersection(zono(goal), zono(x))
    operator = backward_operator(system, CONSTRAINED)
    viable = ConstrainedZonotope.from_zonotope(x)
    ours = list(iter_capture_basins(operator, goal, viable, 10))
    rng = np.random.default_rng(8)
    for k in range(1, 11):
        step = zonoopt.intersection(joint, theirs, csc_matrix(np.hstack([a, b])))
        theirs = zonoopt.project_onto_dims(step, list(range(4)))
        if k not in (1, 5, 10):
            continue
        if theirs.is_0_1_form():
            theirs.convert_form()
        cz = ConstrainedZonotope(
            np.asarray(theirs.get_c()).ravel(),
            np.asarray(theirs.get_G().todense()),
            np.asarray(theirs.get_A().todense()),
            np.asarray(theirs.get_b()).ravel(),
        )
        basin = ours[k]
        assert basin is not None
        for d in rng.standard_normal((3, 4)):
            assert cz.support(d).upper == pytest.approx(basin.support(d).upper, abs=1e-7)


def test_openblas_threads_default_to_one_unless_set() -> None:
    code = "import ftceval, os; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "3"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "3"


def test_varying_constrained_basins_contain_every_frozen_exact_basin() -> None:
    # the non-LTI step: zonotope Eq. (5) step on an enclosure of K, exact ∩ Viab
    from .test_sets_constrained import members

    scenario = load_scenario(ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml")
    case = scenario.case("P-max-1000")
    cells = tuple(scenario.model.parameter_cells(scenario.analysis.cell_refinement))
    varying = case_system(scenario, case, cells)
    target = scenario.target.zonotope()
    viable = ConstrainedZonotope.from_zonotope(varying.state_zonotope())
    steps = 4
    wide = list(iter_capture_basins(backward_operator(varying, CONSTRAINED), target, viable, steps))
    grid = scenario.model.parameter_grid()["F_h"]
    checked = 0
    for value in (grid[0], grid[len(grid) // 2], grid[-1]):
        frozen = case_system(scenario, case, ({"F_h": (float(value), float(value))},))
        exact = iter_capture_basins(backward_operator(frozen, CONSTRAINED), target, viable, steps)
        for k, basin in enumerate(exact):
            if basin is None or basin.emptiness().empty:
                continue
            enclosure = wide[k]
            assert enclosure is not None
            for x in members(basin, 6, k):
                assert enclosure.membership(x).status != "outside", (value, k, x)
                checked += 1
    assert checked >= 6 * 3 * steps


def test_capped_kernel_is_reduced_and_contains_the_exact_kernel() -> None:
    from .test_sets_constrained import members

    scenario = load_scenario(ROOT / "scenarios" / "examples" / "double-integrator.yaml")
    system = case_system(scenario, scenario.case("healthy"))
    exact = viability_kernel(backward_operator(system, CONSTRAINED)).constrained
    capped_settings = ViabilitySettings(sets="constrained", constraint_cap=4, generator_cap=12)
    capped = viability_kernel(backward_operator(system, capped_settings), max_iterations=6)
    assert exact is not None and capped.constrained is not None
    assert capped.reduced
    assert capped.constrained.n_constraints <= 4 and capped.constrained.n_generators <= 12
    for x in members(exact, 16, 1):
        assert capped.constrained.membership(x).status != "outside"
    assert capped.kernel is not None  # the zonotope enclosure contains it too
    for x in members(exact, 8, 2):
        assert capped.kernel.membership(x).status != "outside"


def _delay_system(bounds: tuple[float, float]) -> tuple[System, Zonotope, np.ndarray]:
    """``scenarios/examples/delay.yaml`` read as plain YAML (the loader refuses its singular
    A until it accepts one with ``analysis.sets: constrained``), with the input bounds of
    a case."""
    spec = yaml.safe_load((ROOT / "scenarios" / "examples" / "delay.yaml").read_text())
    model, states = spec["model"], spec["constraints"]["states"]
    system = System(
        LPVModel.from_matrices(np.array(model["A"], float), np.array(model["B"], float)),
        (np.array(states["lower"], float), np.array(states["upper"], float)),
        (np.array([bounds[0]]), np.array([bounds[1]])),
        (np.zeros(0), np.zeros(0)),
    )
    centre, radius = (np.array(spec["target"][k], float) for k in ("center", "radius"))
    return (
        system,
        Zonotope.from_bounds(centre - radius, centre + radius),
        np.array(spec["initial"]["point"], float),
    )


@pytest.mark.parametrize(("bounds", "steps"), [((-1.0, 1.0), 5), ((-0.1, 0.1), 12)])
def test_delay_scenario_is_assessed_exactly_on_constrained_zonotopes(
    bounds: tuple[float, float], steps: int
) -> None:
    """The pure-delay example (singular A): the kernel is strictly inside X, and the first
    capture step is that of the horizon LP: one more than the double integrator's (4 and
    11 steps), for the delay."""
    system, target, x0 = _delay_system(bounds)
    with pytest.raises(np.linalg.LinAlgError):
        backward_operator(system, ViabilitySettings())
    operator = backward_operator(system, ViabilitySettings(sets="constrained", max_iterations=6))
    kernel = viability_kernel(operator)
    assert kernel.constrained is not None
    assert kernel.constrained.support(np.array([1.0, 1.0, 0.0])).upper < 13.0 - 1e-3
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    lower = capture_lower_bound(
        iter_capture_basins(operator, target, viable, 14), Zonotope.point(x0)
    )
    assert lower.value == steps
    lo, hi = target.interval_hull()
    assert horizon_feasible(system, x0, steps, (lo - 1e-7, hi + 1e-7))
    assert not any(horizon_feasible(system, x0, k, (lo + 1e-7, hi - 1e-7)) for k in range(steps))


@pytest.mark.parametrize(("bounds", "iterations"), [((-1.0, 1.0), 5), ((-0.1, 0.1), 21)])
def test_delay_kernels_stop_by_their_polytopes_at_the_n_step_viable_set(
    bounds: tuple[float, float], iterations: int
) -> None:
    """3-D iterates stop by the certified polytope test (:func:`ftceval.sets.polytope`), no
    affine-map LP: at the iteration where the t-step viable sets stop shrinking, and the
    kernel is then the 60-step viable set (horizon LP supports, strictly inside X)."""
    system, _, _ = _delay_system(bounds)
    kernel = viability_kernel(backward_operator(system, CONSTRAINED))
    assert kernel.stop == "converged" and kernel.iterations == iterations
    assert kernel.constrained is not None
    rng = np.random.default_rng(7)
    for d in np.vstack([rng.standard_normal((4, 3)), [[1.0, 1.0, 0.0]]]):
        truth = _horizon_support(system, 60, system.states, d)
        assert kernel.constrained.support(d).upper == pytest.approx(truth, abs=1e-6)
    assert _horizon_support(system, 60, system.states, np.array([1.0, 1.0, 0.0])) < 13.0 - 1e-3


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_the_outline_stop_test_sees_a_cut_corner_and_accepts_an_equal_set(dim: int) -> None:
    """``K_t ⊆ K_{t+1} ⊕ tol B`` from the outlines: a box with one corner cut off by 1e-3 is
    not a converged successor of the box (the corner sticks out by far more than the
    tolerance), the box itself and the box cut by less than the tolerance are."""
    from ftceval.viability.kernel import _outline, _outlines_converged

    box = ConstrainedZonotope.from_bounds(-np.ones(dim), np.ones(dim))
    scale = 2.0 * np.ones(dim)
    ones = np.ones(dim)
    outline = _outline(box)
    assert outline is not None
    for cut, converged in ((1e-3, False), (1e-9, True), (0.0, True)):
        successor = _outline(box.intersect_halfspace(ones, dim - cut) if cut else box)
        assert successor is not None
        assert _outlines_converged(outline, successor, 1e-6, scale) is converged, cut
