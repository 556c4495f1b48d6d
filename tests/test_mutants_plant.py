"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.plant`` and of the step
enclosure built on it (``SteppedModel.step_enclosure``): the folder that shares equal
subtrees and names constant ones (design §7: one node per distinct subtree, the same
values), the pruning of identically zero Jacobian entries, the compiled programs' columns and
definitions, and the disturbance term of the mean-value step. Each step map is built inside
its test, so that a mutant of the code that builds it is seen (a map built at import is not)."""

from __future__ import annotations

import ast

import numpy as np
import pytest

from ftceval.model import DynamicsModel, Parameter, StepMap, compile_expression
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
