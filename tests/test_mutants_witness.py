"""Tests that kill surviving mutants (make mutate) of ``ftceval.viability.witness``: the
checks behind ``tolerant`` (:func:`verify`, :func:`viable_end`) and behind the lower bounds
(:func:`lti_impossible`), each on a one- or two-state system whose answer is computed by hand
(design §1: only the check counts)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from ftceval.model import DynamicsModel, LPVModel, Parameter, compile_expression
from ftceval.sets import Zonotope, lp
from ftceval.viability import System, verify
from ftceval.viability.witness import Witness, lti_impossible, simulate, viable_end

from .strategies import lpv_model, soundness_plants

EXACT = "reachable sets propagated exactly on the LTI model"
SIMULATED = "re-simulated on the model"
MEAN_VALUE = "reachable sets propagated with guaranteed mean-value enclosures of the model"
INVARIANT = "ends in a box that a constant admissible input keeps invariant (exact rational check)"


def _box(lo: float | list[float], hi: float | list[float]) -> tuple[np.ndarray, np.ndarray]:
    return np.atleast_1d(np.asarray(lo, dtype=float)), np.atleast_1d(np.asarray(hi, dtype=float))


def _scalar(
    a: float,
    b: float,
    states: tuple[float, float] = (-1.0, 1.0),
    inputs: tuple[float, float] = (-1.0, 1.0),
    bd: float | None = None,
    disturbances: tuple[float, float] = (0.0, 0.0),
) -> System:
    """``x+ = a x + b u (+ bd d)`` on boxes ``X``, ``U`` (and ``D``)."""
    model = LPVModel.from_matrices([[a]], [[b]], None if bd is None else [[bd]])
    d = _box(*disturbances) if bd is not None else (np.zeros(0), np.zeros(0))
    return System(model, _box(*states), _box(*inputs), d)


def _witness(starts: list[float], sequences: list[list[float]]) -> Witness:
    return Witness(
        steps=len(sequences[0]),
        starts=tuple(Zonotope.point([x]) for x in starts),
        sequences=tuple(np.array(s, dtype=float).reshape(-1, 1) for s in sequences),
        parameters={},
        trajectory=np.zeros((len(sequences[0]) + 1, 1)),
        method="test",
        check="test",
    )


# ---------------------------------------------------------------------------- verify
def test_simulate_is_the_nominal_trajectory() -> None:
    system = _scalar(0.5, 1.0)
    path = simulate(system, np.array([1.0]), np.array([[0.25], [0.0]]), np.zeros(0))
    np.testing.assert_allclose(path, [[1.0], [0.75], [0.375]])


def test_verify_accepts_inputs_on_the_bounds_and_refuses_them_beyond() -> None:
    system = _scalar(1.0, 1.0, inputs=(-0.5, 0.5))
    target = _box(0.4, 0.6)
    start = Zonotope.point([0.0])
    assert verify(system, start, np.array([[0.5]]), target) == SIMULATED
    assert verify(system, start, np.array([[0.5 + 1e-12]]), target) is None
    down = _box(-0.6, -0.4)
    assert verify(system, start, np.array([[-0.5]]), down) == SIMULATED
    assert verify(system, start, np.array([[-0.5 - 1e-12]]), down) is None


@pytest.mark.parametrize(
    ("start", "target", "check"),
    [
        (Zonotope.point([0.0]), _box(-0.1, 0.1), SIMULATED),
        (Zonotope.from_bounds([-0.1], [0.1]), _box(-0.2, 0.2), EXACT),
    ],
)
def test_verify_checks_every_state_of_the_path_and_the_end_against_x(
    start: Zonotope, target: tuple[np.ndarray, np.ndarray], check: str
) -> None:
    system = _scalar(1.0, 1.0)
    # 0 -> 0.8 -> 1.6 (outside X) -> 0.8 -> 0 (a box start: each state +- 0.1)
    assert verify(system, start, np.array([[0.8], [0.8], [-0.8], [-0.8]]), target) is None
    assert verify(system, start, np.array([[0.8], [0.05], [-0.8], [-0.05]]), target) == check
    # the end is in the target but the target reaches beyond X: the last state is outside X
    wide = _box(0.5, 2.0)
    assert verify(system, start, np.array([[0.8], [0.7]]), wide) is None
    assert verify(system, start, np.array([[0.8], [0.0]]), wide) == check


def test_verify_of_a_point_refuses_the_edges_of_the_target_and_accepts_just_inside() -> None:
    # the check bounds its rounding, so a state exactly on a bound is not known to be inside
    system = _scalar(1.0, 1.0)
    start = Zonotope.point([0.0])
    assert verify(system, start, np.array([[0.5]]), _box(0.5 - 1e-12, 0.6)) == SIMULATED
    assert verify(system, start, np.array([[0.6]]), _box(0.5, 0.6 + 1e-12)) == SIMULATED
    assert verify(system, start, np.array([[0.5]]), _box(0.5, 0.6)) is None
    assert verify(system, start, np.array([[0.6]]), _box(0.5, 0.6)) is None
    assert verify(system, start, np.array([[0.45]]), _box(0.5, 0.6)) is None
    assert verify(system, start, np.array([[0.65]]), _box(0.5, 0.6)) is None


def _inexact_step() -> tuple[float, float, float, float]:
    """``a, x0, u`` and ``fl(a x0 + u)`` of a step whose exact value (rational arithmetic on
    the same floats) lies above its float result."""
    rng = np.random.default_rng(0)
    while True:
        a, x0, u = rng.uniform(0.1, 3.0), rng.uniform(0.1, 3.0), rng.uniform(-0.5, 0.5)
        rounded = a * x0 + u
        if Fraction(a) * Fraction(x0) + Fraction(u) > Fraction(rounded):
            return a, x0, u, rounded


@pytest.mark.parametrize("generators", [0, 1])
def test_verify_refuses_an_end_state_that_only_rounding_puts_inside_the_target(
    generators: int,
) -> None:
    # the float simulation ends exactly on T's upper bound, the exact end state above it: a
    # check in plain floats accepted it (a wrong "tolerant")
    a, x0, u, rounded = _inexact_step()
    system = _scalar(a, 1.0, states=(-10.0, 10.0))
    start = Zonotope(np.array([x0]), np.zeros((1, generators)))
    assert verify(system, start, np.array([[u]]), _box(rounded - 1.0, rounded)) is None
    assert verify(system, start, np.array([[u]]), _box(rounded - 1.0, rounded + 1e-9)) in (
        SIMULATED,
        EXACT,
    )


def test_verify_of_a_quasi_lpv_point_bounds_the_rounding_of_its_simulation() -> None:
    # x+ = x + 0.1 sin(x) u: the guaranteed re-simulation ends in a box of a few ulps around
    # the float simulation, so a target edge exactly at the float end state is refused
    model = lpv_model(("x",), [[1.0]], [["0.1*sin(x)"]])
    system = System(model, _box(-10, 10), _box(-1, 1), _box([], []))
    start = Zonotope.point([1.3])
    end = float(simulate(system, np.array([1.3]), np.array([[0.7]]), np.zeros(0))[-1, 0])
    assert verify(system, start, np.array([[0.7]]), _box(end - 1.0, end + 1e-12)) == SIMULATED
    assert verify(system, start, np.array([[0.7]]), _box(end - 1.0, end)) is None


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_verify_of_a_point_refuses_a_path_that_overflows() -> None:
    unbounded = (-np.inf, np.inf)
    system = _scalar(1e200, 1.0, states=unbounded, inputs=(0.0, 1.0))
    target = _box(*unbounded)
    assert verify(system, Zonotope.point([1e200]), np.array([[0.0]]), target) is None
    assert verify(system, Zonotope.point([1.0]), np.array([[0.0]]), target) == SIMULATED


def test_verify_of_a_set_propagates_the_disturbance_exactly() -> None:
    # x+ = x + u + d, d in [-0.1, 0.1]: from 0 under u = 0.5 the reachable set is [0.4, 0.6]
    system = _scalar(1.0, 1.0, bd=1.0, disturbances=(-0.1, 0.1))
    start = Zonotope.point([0.0])
    assert verify(system, start, np.array([[0.5]]), _box(0.39, 0.61)) == EXACT
    assert verify(system, start, np.array([[0.5]]), _box(0.41, 0.61)) is None
    assert verify(system, start, np.array([[0.5]]), _box(0.39, 0.59)) is None
    # a fixed disturbance is simulated, and it is added
    fixed = _scalar(1.0, 1.0, bd=1.0, disturbances=(0.1, 0.1))
    assert verify(fixed, start, np.array([[0.5]]), _box(0.59, 0.61)) == SIMULATED
    assert verify(fixed, start, np.array([[0.5]]), _box(0.49, 0.51)) is None


def test_verify_of_a_box_needs_the_whole_end_set_in_the_target() -> None:
    system = _scalar(1.0, 1.0)
    start = Zonotope.from_bounds([-0.1], [0.1])
    target = _box(-0.2, 0.2)
    assert verify(system, start, np.array([[0.0]]), _box(-0.1 - 1e-12, 0.1 + 1e-12)) == EXACT
    assert verify(system, start, np.array([[0.0]]), _box(-0.1, 0.1)) is None  # touches T
    assert verify(system, start, np.array([[0.0]]), _box(-0.1, 0.09)) is None
    assert verify(system, start, np.array([[0.0]]), _box(-0.09, 0.1)) is None
    # x_0 in X is the caller's (test_soundness_data: the initial box's own bounds); x_1 is not
    assert verify(system, Zonotope.from_bounds([0.95], [1.05]), np.array([[0.0]]), target) is None


def test_verify_of_a_box_uses_the_matrices_of_the_frozen_grid_point() -> None:
    # x+ = p x + u at the grid point p = 0.5 (LTI once frozen), a box start
    scheduled = lpv_model(("x",), [["p"]], [[1.0]], parameters=(Parameter("p", 0.0, 1.0, 3),))
    system = System(scheduled, _box(-1, 1), _box(-1, 1), _box([], []), ({"p": (0.5, 0.5)},))
    start = Zonotope.from_bounds([0.4], [0.6])
    assert verify(system, start, np.array([[0.0]]), _box(0.2 - 1e-12, 0.3 + 1e-12)) == EXACT
    assert verify(system, start, np.array([[0.0]]), _box(0.21, 0.3)) is None


def test_verify_of_a_quasi_lpv_system_uses_the_mean_value_enclosures() -> None:
    plant = soundness_plants()["robot"]
    system = System(plant.model, plant.states, plant.inputs, plant.disturbances)
    start = Zonotope.from_bounds([0.5, -0.2, -0.6], [0.6, -0.1, -0.5])
    inputs = np.array([[1.0, 0.5], [1.2, -0.3]])
    current = start
    for u in inputs:
        current = plant.model.step_enclosure(current, u, plant.disturbances, {}).reduce(20)
    lo, hi = current.interval_hull()
    width = hi - lo
    # the check pads each step by a bound on its rounding: a hair more than the float hull
    assert verify(system, start, inputs, (lo - 1e-9 * width, hi + 1e-9 * width)) == MEAN_VALUE
    assert verify(system, start, inputs, (lo + 0.01 * width, hi)) is None
    assert verify(system, start, inputs, (lo, hi - 0.01 * width)) is None


# ------------------------------------------------------------------------- viable_end
def test_an_exact_equilibrium_is_a_viable_end() -> None:
    # x+ = 0.5 x + u from 1 with u = 0: ends at 0.5, held by u = 0.25 exactly
    system = _scalar(0.5, 1.0, inputs=(0.0, 0.5))
    assert viable_end(system, _witness([1.0], [[0.0]]), _box(0.4, 0.6)) == INVARIANT
    # an unstable exact equilibrium is viable too: 1.5 * 0.5 - 0.25 = 0.5
    unstable = _scalar(1.5, 1.0)
    assert viable_end(unstable, _witness([0.5], [[-0.25]]), _box(0.4, 0.6)) == INVARIANT


def test_a_contracting_box_is_a_viable_end_when_it_fits_in_x() -> None:
    # x+ = 0.5 x + 0.3 (U = {0.3}): from 0.4 to 0.5; residual 0.05, r = 0.05 / 0.5 * 1.01
    target = _box(0.4, 0.6)
    witness = _witness([0.4], [[0.3]])
    assert viable_end(_scalar(0.5, 1.0, inputs=(0.3, 0.3)), witness, target) == INVARIANT
    assert viable_end(_scalar(0.5, 1.0, (0.45, 1.0), (0.3, 0.3)), witness, target) is None
    assert viable_end(_scalar(0.5, 1.0, (-1.0, 0.55), (0.3, 0.3)), witness, target) is None
    assert viable_end(_scalar(0.5, 1.0, (0.397, 1.0), (0.3, 0.3)), witness, target) == INVARIANT
    assert viable_end(_scalar(0.5, 1.0, (-1.0, 0.603), (0.3, 0.3)), witness, target) == INVARIANT


def test_a_drift_without_contraction_is_not_a_viable_end() -> None:
    drifting = _scalar(1.0, 1e-9, inputs=(0.5, 1.0))
    assert viable_end(drifting, _witness([0.5], [[0.5]]), _box(0.4, 0.6)) is None
    expanding = _scalar(1.5, 1.0, inputs=(0.3, 0.3))
    assert viable_end(expanding, _witness([0.4], [[0.3]]), _box(0.4, 1.0)) is None


def test_a_fixed_disturbance_is_part_of_the_viable_end() -> None:
    # x+ = 0.5 x + u + 0.1: from 1 (u = 0) to 0.6; held by u = 0.2; X = [0.55, 0.65] is too
    # small for the box a u that ignored the disturbance would need
    system = _scalar(0.5, 1.0, (0.55, 0.65), (0.0, 0.5), bd=1.0, disturbances=(0.1, 0.1))
    assert viable_end(system, _witness([1.0], [[0.0]]), _box(0.55, 0.65)) == INVARIANT
    held = _scalar(0.5, 1.0, (0.55, 0.65), (0.0, 0.1), bd=1.0, disturbances=(0.1, 0.1))
    assert viable_end(held, _witness([1.0], [[0.0]]), _box(0.55, 0.65)) is None


def test_viable_end_refuses_what_it_cannot_certify() -> None:
    system = _scalar(0.5, 1.0, inputs=(0.0, 0.5))
    assert viable_end(system, _witness([1.0], [[0.0]]), _box(0.6, 0.7)) is None  # misses
    assert viable_end(system, _witness([1.0], [[0.0]]), _box(0.3, 0.45)) is None
    outside_x = _scalar(0.5, 1.0, states=(-1.0, 0.45), inputs=(0.0, 0.5))
    assert viable_end(outside_x, _witness([1.0], [[0.0]]), _box(0.4, 0.6)) is None
    outside_x = _scalar(0.5, 1.0, states=(0.55, 1.0), inputs=(0.0, 0.5))
    assert viable_end(outside_x, _witness([1.0], [[0.0]]), _box(0.4, 0.6)) is None
    # every start must be certified
    both = _witness([1.0, 0.6], [[0.0], [0.0]])
    assert viable_end(system, both, _box(0.25, 0.6)) == INVARIANT
    assert viable_end(system, both, _box(0.4, 0.6)) is None
    start = Zonotope.from_bounds([0.9], [1.0])
    boxed = Witness(1, (start,), (np.zeros((1, 1)),), {}, np.zeros((2, 1)), "test", "test")
    assert viable_end(system, boxed, _box(0.4, 0.6)) is None
    disturbed = _scalar(0.5, 1.0, inputs=(0.0, 0.5), bd=1.0, disturbances=(0.0, 0.1))
    assert viable_end(disturbed, _witness([1.0], [[0.0]]), _box(0.4, 0.7)) is None
    plant = soundness_plants()["robot"]
    quasi = System(plant.model, plant.states, plant.inputs, (np.zeros(0), np.zeros(0)))
    assert viable_end(quasi, _witness([0.0], [[0.0]]), plant.states) is None


# ---------------------------------------------------------------------- lti_impossible
def test_zero_steps_is_impossible_exactly_outside_the_target() -> None:
    system = _scalar(1.0, 1.0)
    target = _box(0.0, 0.5)
    assert lti_impossible(system, np.array([0.25]), 0, target) is False
    assert lti_impossible(system, np.array([0.0]), 0, target) is False
    assert lti_impossible(system, np.array([0.5]), 0, target) is False
    assert lti_impossible(system, np.array([-0.1]), 0, target) is True
    assert lti_impossible(system, np.array([0.6]), 0, target) is True


def test_impossibility_is_proven_only_beyond_reach() -> None:
    # x+ = x + u, |u| <= 1, X = [-10, 10]: from 0 the reachable set after k steps is [-k, k]
    system = _scalar(1.0, 1.0, states=(-10.0, 10.0))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(5.0, 6.0)) is True
    assert lti_impossible(system, x0, 1, _box(-6.0, -5.0)) is True
    assert lti_impossible(system, x0, 4, _box(5.0, 6.0)) is True
    assert lti_impossible(system, x0, 5, _box(5.0, 6.0)) is False
    assert lti_impossible(system, x0, 1, _box(1.0, 2.0)) is False  # touches: u = 1
    assert lti_impossible(system, x0, 1, _box(1.001, 2.0)) is True
    # the intermediate states must stay in X = [-10, 10]: to 9.5 in 1 step is beyond U,
    # in 10 steps it is possible, and through X only
    assert lti_impossible(system, x0, 10, _box(9.5, 10.0)) is False
    narrow = _scalar(1.0, 1.0, states=(-0.5, 10.0))
    assert lti_impossible(narrow, np.array([0.0]), 2, _box(-2.0, -1.6)) is True
    assert lti_impossible(system, np.array([0.0]), 2, _box(-2.0, -1.6)) is False


def test_impossibility_treats_disturbances_as_free() -> None:
    # x+ = x + u + d: some (u, d) reaches [1.5, 2] in one step, none reaches [2.5, 3]
    system = _scalar(1.0, 1.0, states=(-10.0, 10.0), bd=1.0, disturbances=(-1.0, 1.0))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(1.5, 2.0)) is False
    assert lti_impossible(system, x0, 1, _box(2.5, 3.0)) is True
    assert lti_impossible(system, x0, 1, _box(-3.0, -2.5)) is True


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_impossibility_over_scaled_states_and_overflow() -> None:
    # states in 1e6 units: the row scaling keeps the certificate meaningful
    system = _scalar(1.0, 1e6, states=(-1e7, 1e7))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(2e6, 3e6)) is True
    assert lti_impossible(system, x0, 2, _box(2e6, 3e6)) is False
    overflow = _scalar(1e200, 1.0, states=(-np.inf, np.inf))
    assert lti_impossible(overflow, np.array([1e200]), 2, _box(0.0, 1.0)) is False


@pytest.mark.parametrize("steps", [1, 3])
def test_impossibility_in_two_dimensions(steps: int) -> None:
    # a double integrator: the position cannot jump, the velocity changes by at most 1
    model = LPVModel.from_matrices([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]])
    system = System(model, _box([-10, -10], [10, 10]), _box([-1], [1]), _box([], []))
    target = _box([2.5, -10.0], [3.0, 10.0])
    # from rest the position after k steps is at most 0 + 1 + ... + (k - 1): 0 for k = 1,
    # 3 for k = 3
    assert lti_impossible(system, np.zeros(2), steps, target) is (steps == 1)


def test_impossibility_with_asymmetric_input_bounds() -> None:
    # x+ = x + u, u in [-0.5, 2]: from 0 one step reaches [-0.5, 2] exactly
    system = _scalar(1.0, 1.0, states=(-10.0, 10.0), inputs=(-0.5, 2.0))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(2.5, 3.0)) is True
    assert lti_impossible(system, x0, 1, _box(-3.0, -1.0)) is True
    assert lti_impossible(system, x0, 1, _box(1.5, 3.0)) is False
    assert lti_impossible(system, x0, 1, _box(-3.0, -0.4)) is False


def test_an_lp_stopped_by_its_time_limit_proves_no_impossibility(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    system = _scalar(1.0, 1.0, states=(-10.0, 10.0))
    assert lti_impossible(system, np.array([0.0]), 1, _box(5.0, 6.0)) is True
    monkeypatch.setattr(lp, "LP_TIME_LIMIT", 0.0)
    assert lti_impossible(system, np.array([0.0]), 1, _box(5.0, 6.0)) is False


def test_impossibility_needs_a_gap_beyond_the_rounding_tolerance_of_its_magnitudes() -> None:
    # x+ = x + u, |u| <= 1e6: one step reaches [-1e6, 1e6]. The certificate is re-checked
    # with rigorous rounding bounds (horizon.infeasible), about 1e-9 at this size; whether
    # a gap of 1e-4 is proven depends on the LP's feasibility tolerance (HiGHS may call it
    # feasible: then nothing is certified). A target that touches the reach (u = 1e6 hits
    # it) is not proven, one 1e-2 beyond it is
    system = _scalar(1.0, 1.0, states=(-1e7, 1e7), inputs=(-1e6, 1e6))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(1e6, 2e6)) is False
    assert lti_impossible(system, x0, 1, _box(-2e6, -1e6)) is False
    assert lti_impossible(system, x0, 1, _box(1e6 + 1e-2, 2e6)) is True
    assert lti_impossible(system, x0, 1, _box(-2e6, -1e6 - 1e-2)) is True


def test_impossibility_by_a_gap_just_above_the_absolute_tolerance_is_proven() -> None:
    # x+ = x + u, |u| <= 1e-12: magnitudes near 0, so the rigorous tolerance is far below
    # 1e-9 (the old absolute part): a target 0.5e-9 beyond reach is proven unreachable, one
    # that touches it is not
    system = _scalar(1.0, 1.0, inputs=(-1e-12, 1e-12))
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(1e-12 + 0.5e-9, 1.0)) is True
    assert lti_impossible(system, x0, 1, _box(-1.0, -1e-12 - 0.5e-9)) is True
    assert lti_impossible(system, x0, 1, _box(1e-12, 1.0)) is False


def test_impossibility_from_a_start_off_the_origin_shifts_both_bounds_by_it() -> None:
    # x+ = x + u, u in [0, 1]: from x0 one step reaches [x0, x0 + 1]; the nominal A x0 is
    # taken off both the upper and the lower bound of the target (from x0 = 0, as in the
    # tests above, a wrong sign of it cannot show)
    system = _scalar(1.0, 1.0, states=(-10.0, 10.0), inputs=(0.0, 1.0))
    assert lti_impossible(system, np.array([-1.0]), 1, _box(-1.0, -0.5)) is False
    assert lti_impossible(system, np.array([1.0]), 1, _box(1.0, 1.5)) is False
    assert lti_impossible(system, np.array([-1.0]), 1, _box(0.1, 0.5)) is True
    assert lti_impossible(system, np.array([1.0]), 1, _box(0.5, 0.9)) is True


def test_free_disturbances_are_not_also_applied_at_the_centre_of_d() -> None:
    # x+ = x + u + d, u in [0, 1], d in [1, 1.5] (centre 1.25): one step from 0 reaches
    # [1, 2.5]; a target at its lower end is reachable (u = 0, d = 1)
    system = _scalar(
        1.0, 1.0, states=(-10.0, 10.0), inputs=(0.0, 1.0), bd=1.0, disturbances=(1.0, 1.5)
    )
    x0 = np.array([0.0])
    assert lti_impossible(system, x0, 1, _box(1.0, 1.2)) is False
    assert lti_impossible(system, x0, 1, _box(2.6, 3.0)) is True
    assert lti_impossible(system, x0, 1, _box(0.0, 0.9)) is True


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_impossibility_over_unbounded_states_solves_no_lp(monkeypatch: pytest.MonkeyPatch) -> None:
    # X = R: the rows of x_1 in X have an infinite right-hand side. The check says "not
    # proven" without building an LP from them (HiGHS given an infinite cost does not return)
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("an LP built from non-finite data")

    system = _scalar(1.0, 1.0, states=(-np.inf, np.inf))
    monkeypatch.setattr("ftceval.viability.witness.solve_lp", refuse)
    assert lti_impossible(system, np.array([0.0]), 2, _box(5.0, 6.0)) is False


def test_a_set_start_of_a_nonlinear_model_is_verified_as_a_set() -> None:
    """``x+ = x + x^2/10 + u`` from ``[0.9, 1.1]`` (one generator, no disturbance): the
    centre's step 1.1 is in the target ``[1.05, 1.15]``, the set's ``[0.98, 1.22]`` is not,
    so the witness fails. Only a point start is re-simulated alone (design §3)."""
    model = DynamicsModel(("x",), ("u",), (), (compile_expression("x + 0.1*x*x + u", {"x", "u"}),))
    none = (np.zeros(0), np.zeros(0))
    system = System(
        model, (np.array([-10.0]), np.array([10.0])), (np.array([-1.0]), np.array([1.0])), none
    )
    start = Zonotope(np.array([1.0]), np.array([[0.1]]))
    target = (np.array([1.05]), np.array([1.15]))
    assert verify(system, start, np.array([[0.0]]), target) is None
    assert verify(system, Zonotope(np.array([1.0])), np.array([[0.0]]), target) is not None
