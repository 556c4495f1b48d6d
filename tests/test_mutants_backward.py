"""Tests that kill surviving mutants (make mutate) of ``ftceval.viability.backward``: the
pieces :func:`_input_pieces` cuts the input box into (design §3: the backward step of a
model whose input slope varies is hulled over input pieces; any cover of U is sound, so
only the pieces themselves can show which inputs are cut and into how many parts)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ftceval.boxes import Box
from ftceval.model import BackwardEnclosure, DynamicsModel, LPVModel, Parameter
from ftceval.model.expressions import compile_expression
from ftceval.sets import ConstrainedZonotope, IntervalMatrix, Zonotope, point_membership
from ftceval.viability import System, ViabilitySettings, backward_operator
from ftceval.viability.backward import _hull_matrices, _input_pieces, _nominals

from .strategies import lpv_model
from .test_mutants_expressions import scalar_lpv

# x+ = x + x u0 + u1 + x u2: the slopes in u0 and u2 vary with x, the one in u1 does not
MODEL = lpv_model(("x",), [[1.0]], [["x", 1.0, "x"]])


def _pieces(lo: list[float], hi: list[float], pieces: int) -> list[tuple[list[float], ...]]:
    out = _input_pieces(MODEL, Box(np.array(lo), np.array(hi)), pieces)
    return [(list(p[0]), list(p[1])) for p in out]


def test_only_inputs_of_varying_slope_and_positive_width_are_cut() -> None:
    # u2 has a varying slope but no width, u1 a width but a constant slope: u0 alone is cut
    assert _pieces([0.0, 0.0, 0.5], [1.0, 2.0, 0.5], 4) == [
        ([0.0, 0.0, 0.5], [0.25, 2.0, 0.5]),
        ([0.25, 0.0, 0.5], [0.5, 2.0, 0.5]),
        ([0.5, 0.0, 0.5], [0.75, 2.0, 0.5]),
        ([0.75, 0.0, 0.5], [1.0, 2.0, 0.5]),
    ]
    assert _pieces([0.0, 0.0, 0.5], [1.0, 2.0, 0.5], 1) == [([0.0, 0.0, 0.5], [1.0, 2.0, 0.5])]


def test_two_cut_inputs_share_the_pieces_as_a_grid() -> None:
    # 9 pieces over u0 and u2: 3 parts of each, every combination once
    out = _pieces([0.0, 0.0, 0.0], [3.0, 2.0, 6.0], 9)
    expected = [
        ([float(i), 0.0, 2.0 * k], [i + 1.0, 2.0, 2.0 * k + 2.0])
        for i in range(3)
        for k in range(3)
    ]
    assert out == expected


def test_a_box_without_cut_inputs_is_one_piece() -> None:
    assert _pieces([0.0, 0.0, 0.5], [0.0, 2.0, 0.5], 4) == [([0.0, 0.0, 0.5], [0.0, 2.0, 0.5])]


def test_nominals_are_the_graph_value_plus_the_exact_slopes_over_outward_rounded_pieces() -> None:
    # x+ = x + x u + d at x = 2, U = [0, 1], D = [-0.25, 0.25]: {f} = 3 + 2 (u - 1/2) + d.
    # The zonotope: the graph's value interval at the centre as one generator, then each
    # slope times the half-width of its piece rounded outward (just above 1/2 and 1/4)
    model = lpv_model(("x",), [[1.0]], [["x"]], [[1.0]])
    x = np.array([2.0])
    u, d = Box(np.array([0.0]), np.array([1.0])), Box(np.array([-0.25]), np.array([0.25]))
    graph = model.graph_enclosure(np.array([[2.0, 0.0, -0.25]]), np.array([[2.0, 1.0, 0.25]]), {})
    nominal = _nominals(model, x, [u], d, {})
    np.testing.assert_array_equal(nominal.centres, [[3.0]])
    value, slope_u, slope_d, wrap = nominal.generators[0, 0]
    assert value == (graph.value_hi[0, 0] - graph.value_lo[0, 0]) / 2 > 0
    assert 1.0 < slope_u < 1.0 + 1e-15
    assert 0.25 < slope_d < 0.25 + 1e-15
    assert wrap == 0.0
    assert nominal.keep.tolist() == [[True, True, True, False]]


def test_nominals_wrap_a_slope_that_varies_over_the_piece() -> None:
    # x+ = x + u^2 at x = 2, U = [0, 1]: the slope 2u is [0, 2] = 1 +- 1 over the piece, so
    # the zonotope is 2.25 + 1 (u - 1/2) plus the wrap 1 * |u - 1/2| <= 1/2 (rounded outward)
    model = DynamicsModel(("x",), ("u",), (), (compile_expression("x + u * u", {"x", "u"}),))
    nominal = _nominals(
        model,
        np.array([2.0]),
        [Box(np.array([0.0]), np.array([1.0]))],
        Box(np.zeros(0), np.zeros(0)),
        {},
    )
    np.testing.assert_array_equal(nominal.centres, [[2.25]])
    _, slope, wrap = nominal.generators[0, 0]
    assert 0.5 < slope < 0.5 + 1e-15
    assert 0.5 < wrap < 0.5 + 1e-15


def test_the_lifted_hull_without_graph_maps_is_the_state_box() -> None:
    # an LTI system has no graph maps: no lifted cut, X itself (never "proven empty")
    model = lpv_model(("x",), [[0.5]], [[1.0]])
    system = System(
        model,
        Box(-np.ones(1), np.ones(1)),
        Box(-np.ones(1), np.ones(1)),
        Box(np.zeros(0), np.zeros(0)),
    )
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    assert operator.graphs == ()
    goal = ConstrainedZonotope.from_bounds([5.0], [6.0])
    assert operator.lifted_hull(goal) == system.states


@pytest.mark.parametrize(("slope", "reach"), [("1", 0.1), ("1 + x", 1.0)])
def test_mean_value_pre_image_contains_every_grid_state_that_maps_into_the_goal(
    slope: str, reach: float
) -> None:
    # x+ = 2 x + x^2 / 4 + s(x) u on the state box S = [1.2, 1.8], where df/dx = 2 + x/2
    # varies by 0.3: the mean-value form is sound only about the centre of S, with the
    # Jacobian over S (and over each input piece where s depends on x, which splits U)
    text = f"2 * x + 0.25 * x * x + ({slope}) * u"
    model = DynamicsModel(("x",), ("u",), (), (compile_expression(text, {"x", "u"}),))
    inputs = Box(np.array([-reach]), np.array([reach]))
    system = System(
        model, Box(np.array([-4.0]), np.array([4.0])), inputs, Box(np.zeros(0), np.zeros(0))
    )
    operator = backward_operator(system, ViabilitySettings())
    goal = Zonotope.from_bounds([3.3], [3.8])
    box = Box(np.array([1.2]), np.array([1.8]))
    pre = operator._mean_value(goal, box)
    assert pre is not None
    lo, hi = pre.interval_hull()
    x, u = np.meshgrid(np.linspace(1.2, 1.8, 241), np.linspace(-reach, reach, 41))
    image = 2 * x + 0.25 * x * x + (1 + (x if slope != "1" else 0.0)) * u
    inside = x[(image >= 3.3) & (image <= 3.8)]
    assert inside.size > 0
    assert lo[0] <= inside.min() and inside.max() <= hi[0]


def test_the_hull_of_cell_enclosures_contains_each_cell_and_stays_guaranteed() -> None:
    def cell(a: float, b: float, guaranteed: bool = True) -> BackwardEnclosure:
        scalar = IntervalMatrix(np.array([[a]]), np.array([[a + 0.5]]))
        return BackwardEnclosure(scalar, IntervalMatrix([[b]], [[b]]), scalar, guaranteed)

    hull = _hull_matrices(
        [cell(-1.0, 1.0), cell(2.0, -3.0), cell(0.0, 0.0)]
    )  # the first is extreme
    assert (hull.a_inv.lower.tolist(), hull.a_inv.upper.tolist()) == ([[-1.0]], [[2.5]])
    assert (hull.neg_a_inv_b.lower.tolist(), hull.neg_a_inv_b.upper.tolist()) == ([[-3.0]], [[1.0]])
    assert hull.guaranteed is True
    assert _hull_matrices([cell(1.0, -1.0), cell(2.0, -3.0, False)]).guaranteed is False


# ------------------------------------------------- backward_operator: which operator is built
NO_D = Box(np.zeros(0), np.zeros(0))
SAMPLED_NOTE = "grid samples"


def _continuous(
    entry: str, discretization: str, parameters: tuple[Parameter, ...] = ()
) -> LPVModel:
    """``x' = entry * x + u`` discretised with ``T = 0.1`` by ``discretization``."""
    return scalar_lpv(
        entry, parameters, time="continuous", discretization=discretization, sample_time=0.1
    )


def test_the_lti_pre_image_holds_the_states_of_an_asymmetric_input_and_disturbance() -> None:
    """``x+ = A x + B u + Bd d`` with ``U = [0.5, 1]``, ``D = [0.2, 0.4]`` (not symmetric about
    0, where ``-A^-1 B U = A^-1 B U`` would hide a sign): for sampled ``x, u, d`` the pre-image
    of a small box around ``f(x, u, d)`` contains ``x`` (Eq. (5), design §3)."""
    a, b, bd = (
        np.array([[1.0, 0.1], [0.0, 1.0]]),
        np.array([[0.0], [1.0]]),
        np.array([[1.0], [0.0]]),
    )
    model = LPVModel.from_matrices(a, b, bd)
    inputs, disturbances = (
        Box(np.array([0.5]), np.array([1.0])),
        Box(np.array([0.2]), np.array([0.4])),
    )
    system = System(model, Box(-3 * np.ones(2), 3 * np.ones(2)), inputs, disturbances)
    operator = backward_operator(system, ViabilitySettings())
    np.testing.assert_array_equal(operator.forward[0], a)
    np.testing.assert_array_equal(operator.forward[1], b)
    np.testing.assert_array_equal(operator.forward[2], bd)
    rng = np.random.default_rng(5)
    for _ in range(6):
        x, u, d = rng.uniform(-1, 1, 2), rng.uniform(0.5, 1.0, 1), rng.uniform(0.2, 0.4, 1)
        y = a @ x + b @ u + bd @ d
        pre = operator.apply(Zonotope.from_bounds(y - 0.01, y + 0.01))
        assert point_membership(pre, x).status == "inside"


def test_a_nonlinear_model_gets_guaranteed_graph_maps_one_per_cell() -> None:
    model = DynamicsModel(("x",), ("u",), (), (compile_expression("x + x * u", {"x", "u"}),))
    system = System(
        model, Box(np.array([-1.0]), np.array([1.0])), Box(np.array([0.0]), np.array([1.0])), NO_D
    )
    operator = backward_operator(system, ViabilitySettings())
    assert operator.guaranteed is True
    assert operator.notes == ()
    assert len(operator.graphs) == 1


@pytest.mark.parametrize(("discretization", "guaranteed"), [("euler", True), ("zoh", False)])
def test_a_quasi_lpv_operator_is_guaranteed_unless_its_enclosures_are_sampled(
    discretization: str, guaranteed: bool
) -> None:
    """Zero-order hold has no interval enclosure: the cells fall back to samples, which the
    operator must say (``guaranteed`` False, a note), design §3."""
    model = _continuous("-1 - 0.1*x", discretization)
    system = System(
        model, Box(np.array([-2.0]), np.array([2.0])), Box(np.array([0.0]), np.array([1.0])), NO_D
    )
    operator = backward_operator(system, ViabilitySettings())
    assert operator.guaranteed is guaranteed
    assert len(operator.notes) == (0 if guaranteed else 1)
    assert all(SAMPLED_NOTE in note for note in operator.notes)
    assert len(operator.graphs) == 1


@pytest.mark.parametrize(("discretization", "guaranteed"), [("euler", True), ("zoh", False)])
def test_exogenous_cell_enclosures_are_those_of_the_systems_cells(
    discretization: str, guaranteed: bool
) -> None:
    """One enclosure per cell of the *system* (a refined sub-cell here, not the model's grid
    cells), guaranteed unless sampled (zero-order hold)."""
    model = _continuous("-1 - rho", discretization, (Parameter("rho", 0.0, 1.0, 3),))
    cells = ({"rho": (0.0, 0.1)},)
    system = System(
        model,
        Box(np.array([-2.0]), np.array([2.0])),
        Box(np.array([0.0]), np.array([1.0])),
        NO_D,
        cells,
    )
    operator = backward_operator(system, ViabilitySettings())
    assert len(operator.cell_enclosures) == 1
    assert operator.guaranteed is guaranteed
    assert len(operator.notes) == (0 if guaranteed else 1)


# ------------------------------------------------- the mean-value pre-image of one step
def _scalar_system(row: str, states: tuple[float, float], cells: int = 0) -> System:
    """``x+ = row(x, u, rho)`` over ``X = states``, ``U = [0, 1]``; ``cells`` > 0: ``rho`` in
    ``[0, 1]`` on ``cells + 1`` grid points (varying semantics, ``cells`` cells)."""
    parameters = (Parameter("rho", 0.0, 1.0, cells + 1),) if cells else ()
    model = DynamicsModel(
        ("x",), ("u",), (), (compile_expression(row, {"x", "u", "rho"}),), parameters=parameters
    )
    grid = tuple(model.parameter_cells()) if cells else ()
    return System(model, Box(np.array([states[0]]), np.array([states[1]])), UNIT_INPUT, NO_D, grid)


UNIT_INPUT = Box(np.array([0.0]), np.array([1.0]))
MEAN_VALUE_CASES = [  # the row, X, rho's cells: the Jacobian 2 + x (+ u, + rho) varies
    ("2*x + 0.5*x**2 + u", (3.0, 4.0), 0),  # one piece, one cell; X away from 0
    ("2*x + 0.5*x**2 + 4*x*u", (3.0, 4.0), 0),  # the input slope 4 x varies: input pieces
    # the input slope x - 3.5 is 0 at the centre (f(x̄, U) a point): each piece's inverse
    # [1 / (2 + u)] counts, the first piece's alone misses x = 4 at u = 1
    ("2*x + (x - 3.5)*u", (3.0, 4.0), 0),
    ("2*x + 0.5*x**2 + rho*x + u", (3.0, 4.0), 2),  # two cells of rho
]


@pytest.mark.parametrize(("row", "states", "cells"), MEAN_VALUE_CASES)
def test_the_mean_value_pre_image_holds_every_sampled_state(
    row: str, states: tuple[float, float], cells: int
) -> None:
    """For ``x`` at the corners and inside ``X``, ``u`` and ``rho`` at their corners: the
    mean-value pre-image (over ``X``) of a small box around ``f(x, u, rho)`` contains ``x``
    (every piece, every cell and the whole Jacobian interval count), with 2 and 4 input
    pieces."""
    system = _scalar_system(row, states, cells)
    operators = [backward_operator(system, ViabilitySettings(input_pieces=p)) for p in (2, 4)]
    tree = compile_expression(row, {"x", "u", "rho"})
    for operator, x in itertools.product(operators, np.linspace(*states, 5)):
        for u in (0.0, 1.0):
            for rho in (0.0, 1.0) if cells else (0.0,):
                y = float(tree.evaluate({"x": x, "u": u, "rho": rho}))
                k = Zonotope.from_bounds([y - 1e-3], [y + 1e-3])
                pre = operator._mean_value(k, system.states)
                assert pre is not None
                assert point_membership(pre, np.array([x])).status != "outside", (x, u, rho)


@pytest.mark.parametrize("entry", ["2 + rho", "2 + rho + 0.1*x"])
def test_the_interval_matrix_pre_image_holds_the_states_of_every_cell(entry: str) -> None:
    """``x+ = (2 + rho (+ 0.1 x)) x + u``, ``rho`` over two cells: the pre-image of a small
    box around a sampled step contains its state (the hull over the cells, Eq. (5)),
    exogenous (``_combine`` on the cell enclosures) and quasi-LPV (the lifted hull's box per
    cell, then ``_contracted``)."""
    model = scalar_lpv(entry, (Parameter("rho", 0.0, 1.0, 3),))
    cells = tuple(model.parameter_cells())
    system = System(model, Box(np.array([1.0]), np.array([2.0])), UNIT_INPUT, NO_D, cells)
    operator = backward_operator(system, ViabilitySettings())
    for x in (1.0, 1.5, 2.0):
        for u in (0.0, 1.0):
            for rho in (0.0, 1.0):
                y = model.step(np.array([x]), np.array([u]), np.zeros(0), {"rho": rho})
                k = Zonotope.from_bounds(y - 1e-3, y + 1e-3)
                pre = operator.apply(k)
                assert point_membership(pre, np.array([x])).status != "outside", (x, u, rho)


def test_the_lifted_hull_holds_the_states_of_every_disturbance_and_cell() -> None:
    """``x+ = 2 x + 0.5 x^2 + rho x + u + d``, ``D = [-0.5, 0.5]``, two cells of ``rho``, a
    second state fixed at ``y = 0.5`` (a zero-width side of X): the lifted-graph box of a
    small target around a sampled step contains the sampled state, and is not "empty"."""
    names = {"x", "y", "u", "d", "rho"}
    model = DynamicsModel(
        ("x", "y"),
        ("u",),
        ("d",),
        tuple(compile_expression(r, names) for r in ("2*x + 0.5*x**2 + rho*x + u + d", "y")),
        parameters=(Parameter("rho", 0.0, 1.0, 3),),
    )
    states = Box(np.array([1.0, 0.5]), np.array([2.0, 0.5]))
    disturbances = Box(np.array([-0.5]), np.array([0.5]))
    system = System(model, states, UNIT_INPUT, disturbances, tuple(model.parameter_cells()))
    operator = backward_operator(system, ViabilitySettings())
    for x, u, d, rho in ((1.0, 0.0, -0.5, 0.0), (2.0, 1.0, 0.5, 1.0), (1.5, 0.0, -0.5, 1.0)):
        y = model.step(np.array([x, 0.5]), np.array([u]), np.array([d]), {"rho": rho})
        k = ConstrainedZonotope.from_zonotope(Zonotope.from_bounds(y - 1e-3, y + 1e-3))
        box = operator.lifted_hull(k)
        assert box is not None
        assert box[0].shape == (2,)
        assert box[0][0] <= x <= box[1][0], (x, u, d, rho)
