"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.plant`` and of the step
enclosure built on it (``SteppedModel.step_enclosure``): the folder that shares equal
subtrees and names constant ones (design §7: one node per distinct subtree, the same
values), the pruning of identically zero Jacobian entries, the compiled programs' columns and
definitions, and the disturbance term of the mean-value step. Each step map is built inside
its test, so that a mutant of the code that builds it is seen (a map built at import is not)."""

from __future__ import annotations

import ast
import warnings

import numpy as np
import pytest

from ftceval.model import DynamicsModel, EnclosureError, Parameter, StepMap, compile_expression
from ftceval.model.plant import PARAMETER_PIECES, MapError, split_range
from ftceval.sets import Zonotope

NAMES = frozenset({"x", "y", "u", "d", "q", "k"})


def _map(
    rows: list[str],
    definitions: tuple[tuple[str, str], ...] = (),
    constants: dict[str, float] | None = None,
) -> StepMap:
    """The step map of ``rows`` over the states ``x, y`` (as many as rows), the input ``u``
    and the disturbance ``d``."""
    defs = tuple((name, compile_expression(text, NAMES)) for name, text in definitions)
    trees = tuple(compile_expression(row, NAMES)._tree for row in rows)
    return StepMap(("x", "y")[: len(rows)], ("u",), ("d",), (), constants or {}, defs, trees)


def _value_at(step: StepMap, point: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The graph enclosure's value at a point box: the interval value of ``f`` there."""
    box = np.array([point])
    graph = step.graph_enclosure(box, box, {})
    return graph.value_lo[0], graph.value_hi[0]


def test_nodes_that_differ_only_in_their_operator_are_not_shared() -> None:
    """``x + u``, ``x * u``, ``x - u``, ``x / u``, ``-x`` and ``+x`` have the same children;
    the folder must keep them apart (``_signature`` names the operator): a merged node
    would give one row the value of another."""
    rows = ["x + u", "x * u", "x - u", "x / u", "-x", "+x"]
    states = tuple(f"s{k}" for k in range(len(rows)))
    trees = tuple(compile_expression(row, {"x", "u"})._tree for row in rows)
    step = StepMap(("x", *states), ("u",), (), (), {}, (), (ast.Name("x", ast.Load()), *trees))
    box = np.array([[3.0, *([0.0] * len(rows)), 2.0]])
    graph = step.graph_enclosure(box, box, {})
    expected = np.array([3.0, 5.0, 6.0, 1.0, 1.5, -3.0, 3.0])
    assert np.all(graph.value_lo[0] <= expected)
    assert np.all(expected <= graph.value_hi[0])
    np.testing.assert_allclose(graph.value_lo[0], expected, rtol=1e-12)


def test_a_product_with_the_number_one_is_dropped_exactly() -> None:
    """``1 * x`` and ``x * 1`` are ``x`` (docstring of ``StepMap._folded``): their value at a
    point box is that point, not widened by the ulp of an interval product."""
    lo, hi = _value_at(_map(["1 * x", "y * 1"]), [1.1, 0.3, 0.0, 0.0])
    np.testing.assert_array_equal(lo, [1.1, 0.3])
    np.testing.assert_array_equal(hi, [1.1, 0.3])


def test_an_exponent_written_as_a_constant_subtree_stays_a_number() -> None:
    """``x ** -2``: the exponent ``-2`` is a constant subtree, which the folder must not
    turn into a placeholder name (a power needs its exponent as a number literal)."""
    lo, hi = _value_at(_map(["x ** -2 + u"]), [2.0, 1.0, 0.0])
    assert lo[0] <= 1.25 <= hi[0]
    assert hi[0] - lo[0] < 1e-12


def test_identically_zero_jacobian_entries_are_none() -> None:
    """``x + 0*u`` does not depend on ``u`` and ``0*x*u`` on nothing: their derivative trees
    (``0 * 1``, ...) are pruned to ``None``, so the structure sees no dependence."""
    step = _map(["x + 0*u", "0*x*u + y"])
    assert step.jacobian[0][1:] == (None, None, None)
    assert step.jacobian[1][0] is None
    assert step.jacobian[1][2:] == (None, None)
    np.testing.assert_array_equal(step.structure.depends, [[1, 0, 0, 0], [0, 1, 0, 0]])


def test_a_map_without_any_jacobian_entry_evaluates() -> None:
    """Constant rows: the Jacobian program has no tree, so its column index is empty (and
    must still be an integer index)."""
    step = _map(["2.0", "3.0 + 0*x"])
    np.testing.assert_array_equal(step.jacobians({}, [1.0, 2.0], [1.0], [0.0]), np.zeros((1, 2, 4)))
    np.testing.assert_array_equal(step.values({}, [1.0, 2.0], [1.0], [0.0]), [[2.0, 3.0]])


def test_rows_read_definitions_through_the_compiled_program() -> None:
    """A row that reads a definition (``q = x * u``): the programs are compiled with the
    definitions, in floats and in intervals."""
    step = _map(["q + x"], definitions=(("q", "x * u"),))
    np.testing.assert_array_equal(step.values({}, [2.0], [3.0], [0.0]), [[8.0]])
    lo, hi = _value_at(step, [2.0, 3.0, 0.0])
    assert lo[0] <= 8.0 <= hi[0]


def test_the_names_a_jacobian_reads_go_through_the_definitions() -> None:
    """``q * u`` with ``q = x * x``: ``d/du = q`` reads ``x`` (through ``q``), not the name
    ``q``; ``d/dx = 2 x u``. So the scheduling names are ``x`` and ``u``."""
    step = _map(["q * u + y", "y"], definitions=(("q", "x * x"),))
    assert step.jacobian_reads == {"x", "u"}
    np.testing.assert_array_equal(step.structure.constant, [[0, 1, 0, 1], [1, 1, 1, 1]])


@pytest.mark.parametrize("d_box", [(-1.0, 0.0), (1.0, 2.0), (-3.0, -2.0)])
def test_step_enclosure_holds_the_sampled_steps_of_an_off_centre_disturbance(
    d_box: tuple[float, float],
) -> None:
    """``x+ = x + d^2 + y d``, the disturbance box off the origin: every sampled step lies in
    the enclosure. The disturbance term needs the whole interval Jacobian in ``d`` (its
    lower end is ``2 d_lo + y`` < its upper one) and the box centred on ``d̂``."""
    rows = tuple(compile_expression(t, {"x", "y", "d"}) for t in ("x + d**2 + y*d", "y"))
    model = DynamicsModel(states=("x", "y"), inputs=("u",), disturbances=("d",), rows=rows)
    x = Zonotope.from_bounds([0.0, 0.5], [1.0, 1.0])
    d_lo, d_hi = np.array([d_box[0]]), np.array([d_box[1]])
    out = model.step_enclosure(x, np.array([0.0]), (d_lo, d_hi), {})
    lo, hi = out.interval_hull()
    rng = np.random.default_rng(3)
    xs = rng.uniform([0.0, 0.5], [1.0, 1.0], size=(200, 2))
    ds = rng.uniform(d_lo, d_hi, size=(200, 1))
    corners = np.array([[a, b, c] for a in (0.0, 1.0) for b in (0.5, 1.0) for c in d_box])
    samples = np.vstack([np.hstack([xs, ds]), corners])
    steps = np.column_stack(
        [samples[:, 0] + samples[:, 2] ** 2 + samples[:, 1] * samples[:, 2], samples[:, 1]]
    )
    assert np.all(steps >= lo - 1e-12) and np.all(steps <= hi + 1e-12)
    assert all(out.contains_point(s) for s in steps[::10])


def test_the_parameter_grid_is_one_flat_array_per_parameter() -> None:
    """Two parameters on 2 and 3 points: 6 grid points, each parameter a flat array of them;
    no parameter: one grid point."""
    rows = (compile_expression("a * x + b * u", {"x", "u", "a", "b"}),)
    parameters = (Parameter("a", 0.0, 1.0, 2), Parameter("b", 0.0, 2.0, 3))
    model = DynamicsModel(("x",), ("u",), (), rows, parameters=parameters)
    grid = model.parameter_grid()
    assert model.grid_size() == 6
    assert all(values.shape == (6,) for values in grid.values())
    assert sorted(zip(grid["a"].tolist(), grid["b"].tolist(), strict=True)) == [
        (a, b) for a in (0.0, 1.0) for b in (0.0, 1.0, 2.0)
    ]
    plain = DynamicsModel(("x",), ("u",), (), (compile_expression("x", {"x"}),))
    assert plain.grid_size() == 1


# ------------------------------------------------- float evaluation, boxes and parameter cells
def test_float_values_broadcast_one_row_against_many() -> None:
    """``x u + d`` with one of ``x``, ``u``, ``d`` given at 3 points, the others at one: 3
    values, each from its own row (the count is the largest batch, whichever it is)."""
    step = _map(["x * u + d"])
    many, one = np.array([[1.0], [2.0], [3.0]]), np.array([[2.0]])
    np.testing.assert_array_equal(step.values({}, many, one, one), [[4.0], [6.0], [8.0]])
    np.testing.assert_array_equal(step.values({}, one, many, one), [[4.0], [6.0], [8.0]])
    np.testing.assert_array_equal(step.values({}, one, one, many), [[5.0], [6.0], [7.0]])
    two = np.array([[1.0], [2.0]])
    np.testing.assert_array_equal(step.values({}, two, one, one), [[4.0], [6.0]])


def test_float_values_of_integer_points_and_constant_rows() -> None:
    """Integer coordinates are read as floats (``x ** -2`` of the integer 2 is 0.25, not an
    integer power error); constant rows have their value at every point of a batch."""
    np.testing.assert_array_equal(_map(["x ** -2"]).values({}, [[2]], [[1]], [[0]]), [[0.25]])
    step = _map(["2.0", "3.0"])
    points = np.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(step.values({}, points, [[1.0]], [[0.0]]), [[2.0, 3.0]] * 2)


def test_float_values_outside_the_domain_are_silent() -> None:
    """``log(0)``: the float evaluation (a search aid) gives -inf without a warning."""
    with warnings.catch_warnings(), np.errstate(all="warn"):
        warnings.simplefilter("error")
        assert _map(["log(x)"]).values({}, [[0.0]], [[0.0]], [[0.0]])[0, 0] == -np.inf


def test_a_parameter_without_a_value_or_a_range_is_refused() -> None:
    step = StepMap(
        ("x",), ("u",), (), ("rho",), {}, (), (compile_expression("rho * x", {"x", "rho"})._tree,)
    )
    with pytest.raises(MapError, match="no value for parameter"):
        step.values({}, [[1.0]], [[0.0]], np.zeros((1, 0)))
    with pytest.raises(MapError, match="no range for parameter"):
        step.graph_enclosure(np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]]), {})


def test_boxes_of_the_wrong_shape_or_order_are_refused() -> None:
    step = _map(["x + u"])
    with pytest.raises(MapError, match="boxes must have shape"):
        step.graph_enclosure(np.zeros((1, 2)), np.zeros((1, 2)), {})
    with pytest.raises(MapError, match="boxes must have shape"):
        step.graph_enclosure(np.zeros((1, 3)), np.zeros((2, 3)), {})
    with pytest.raises(EnclosureError, match="lower > upper"):
        step.graph_enclosure(np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 0.0]]), {})


@pytest.mark.parametrize("end", [-1.5e308, 1.5e308])
def test_the_centre_of_a_huge_box_stays_in_the_box(end: float) -> None:
    """``(lo + hi) / 2`` overflows for ``lo = hi = ±1.5e308``: the centre is clipped back
    into the box from either side (the mean-value form expands at a point of the box)."""
    box = np.array([[end, 0.0, 0.0]])
    with np.errstate(over="ignore"):  # the sum's overflow is expected
        graph = _map(["x"]).graph_enclosure(box, box, {})
    assert graph.centre[0, 0] == end
    assert graph.value_lo[0, 0] <= end <= graph.value_hi[0, 0]


def test_a_wide_parameter_cell_is_cut_into_pieces() -> None:
    """``rho^2 - rho`` over ``rho in [0, 1]`` is ``[-1/4, 0]``; one interval evaluation gives
    ``[-1, 1]``, the ``PARAMETER_PIECES`` pieces hulled about ``[-0.254, 0.004]`` (a
    degenerate second parameter takes no share of the pieces)."""
    tree = compile_expression("rho*rho - rho + 0*k*x", {"x", "rho", "k"})._tree
    step = StepMap(("x",), (), (), ("rho", "k"), {}, (), (tree,))
    box = np.array([[0.0]])
    graph = step.graph_enclosure(box, box, {"rho": (0.0, 1.0), "k": (2.0, 2.0)})
    assert -0.26 < graph.value_lo[0, 0] <= -0.25 and 0.0 <= graph.value_hi[0, 0] < 0.01
    pieces = step._parameter_pieces({"rho": (0.0, 1.0), "k": (2.0, 2.0)})
    assert pieces["rho"].lo.shape == (PARAMETER_PIECES, 1)


@pytest.mark.parametrize(
    ("rows", "definitions"),
    [
        (["x*y*u*d + sin(x*y)*u", "y"], ()),
        (["q*u + d*q", "y*q"], (("q", "x*y"),)),
    ],
)
def test_the_names_a_jacobian_reads_are_all_found_in_a_shared_dag(
    rows: list[str], definitions: tuple[tuple[str, str], ...]
) -> None:
    """Derivative trees share subtrees (``x*y`` in ``d/dx`` and ``d/dy``): a walk that
    stops at the first node it has seen would miss ``u`` or ``d`` (the scheduling names)."""
    assert _map(rows, definitions=definitions).jacobian_reads == {"x", "y", "u", "d"}


def test_a_parameter_grid_and_its_cells_cover_the_range() -> None:
    """One grid point on a range means its two ends; a range of one value is one point;
    two points give one cell ``[lo, hi]``; a range is cut into equal pieces whose ends are
    exactly its ends (design §2: the cells cover the whole parameter range)."""
    np.testing.assert_array_equal(Parameter("rho", 0.0, 1.0, 1).grid(), [0.0, 1.0])
    np.testing.assert_array_equal(Parameter("rho", 0.5, 0.5, 3).grid(), [0.5])
    rows = (compile_expression("rho * x", {"x", "rho"}),)
    model = DynamicsModel(("x",), (), (), rows, parameters=(Parameter("rho", 0.0, 1.0, 2),))
    assert model.parameter_cells() == [{"rho": (0.0, 1.0)}]
    assert split_range(0.0, 1.0, 4) == [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)]
