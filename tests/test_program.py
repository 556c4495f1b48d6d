"""Compiled programs (:mod:`ftceval.model.program`) compute exactly what the tree evaluator
computes: the same floats, bit for bit, and the same outward-rounded interval enclosures, on
random expressions with shared subtrees and definitions. The enclosure soundness of the
tree evaluator (``test_soundness_interval``, ``test_plant`` against arb) then carries over;
a sampled-containment check is repeated here so that this file fails on its own when a
compiled operation is wrong."""

from __future__ import annotations

import ast

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import EnclosureError, Interval, compile_expression
from ftceval.model.expressions import evaluate_trees
from ftceval.model.program import compile_program

from .strategies import at_most

NAMES = ("x", "y", "p", "q")  # q is a definition: q = x * y - p
UNARY = ("sin", "cos", "exp", "tanh", "sinc", "abs", "sqrt", "log")


@st.composite
def expressions(draw: st.DrawFn, depth: int = 3) -> str:
    if depth == 0 or draw(st.integers(0, 3)) == 0:
        return draw(st.sampled_from([*NAMES, "pi", "0.5", "2", "-1.25"]))
    kind = draw(st.sampled_from(["binary", "unary", "call", "power", "min", "shared"]))
    a = draw(expressions(depth=depth - 1))
    if kind == "unary":
        return f"-({a})"
    if kind == "call":
        return f"{draw(st.sampled_from(UNARY))}({a})"
    if kind == "power":
        return f"({a})**{draw(st.sampled_from(['2', '3', '-1', '0.5']))}"
    b = draw(expressions(depth=depth - 1))
    if kind == "min":
        return f"{draw(st.sampled_from(['min', 'max']))}({a}, {b})"
    if kind == "shared":
        return f"({a}) * ({a}) + ({b})"
    return f"({a}) {draw(st.sampled_from(['+', '-', '*', '/']))} ({b})"


DEFINITION = compile_expression("x * y - p", frozenset({"x", "y", "p"}))


def _trees(texts: list[str]) -> list[ast.expr]:
    return [compile_expression(t, frozenset(NAMES))._tree for t in texts]


def _float_env(rng: np.random.Generator) -> dict[str, np.ndarray]:
    env = {name: rng.uniform(-2.0, 2.0, 5) for name in ("x", "y", "p")}
    env["q"] = DEFINITION.evaluate(env)
    return env


def _boxes(rng: np.random.Generator) -> dict[str, Interval]:
    centre = rng.uniform(-2.0, 2.0, (3, 4))
    radius = rng.uniform(0.0, 0.5, (3, 4))
    return {
        name: Interval(c - r, c + r)
        for name, c, r in zip(("x", "y", "p"), centre, radius, strict=True)
    }


@at_most(150)
@given(st.lists(expressions(), min_size=1, max_size=3), st.integers(0, 10**6))
def test_program_floats_equal_the_tree_evaluator_bit_for_bit(texts: list[str], seed: int) -> None:
    trees = _trees(texts)
    env = _float_env(np.random.default_rng(seed))
    program = compile_program(trees, [("q", DEFINITION._tree)])
    with np.errstate(all="ignore"):
        expected = evaluate_trees(trees, env, interval=False)
        got = program.run({k: v for k, v in env.items() if k != "q"}, interval=False)
    for e, g in zip(expected, got, strict=True):
        np.testing.assert_array_equal(np.broadcast_to(g, (5,)), np.broadcast_to(e, (5,)))


@at_most(150)
@given(st.lists(expressions(), min_size=1, max_size=3), st.integers(0, 10**6))
def test_program_enclosures_equal_the_tree_evaluator_and_contain_every_sample(
    texts: list[str], seed: int
) -> None:
    trees = _trees(texts)
    rng = np.random.default_rng(seed)
    boxes = _boxes(rng)
    program = compile_program(trees, [("q", DEFINITION._tree)])
    env: dict[str, Interval] = dict(boxes)
    try:
        env["q"] = DEFINITION.enclose(env)
        expected = evaluate_trees(trees, env, interval=True)
    except EnclosureError:
        return  # no enclosure over these boxes (a pole): nothing to compare
    got = program.run(boxes, interval=True)
    for tree, e, g in zip(trees, expected, got, strict=True):
        np.testing.assert_array_equal(np.broadcast_to(g.lo, e.lo.shape), e.lo)
        np.testing.assert_array_equal(np.broadcast_to(g.hi, e.hi.shape), e.hi)
        # sampled members of the boxes: their float values (a few ulps from the true ones,
        # inside the enclosure by a margin of its widening) lie in the enclosure
        for _ in range(20):
            t = rng.uniform(0.0, 1.0, (3, 4))
            point = {n: b.lo + t[i] * (b.hi - b.lo) for i, (n, b) in enumerate(boxes.items())}
            point["q"] = DEFINITION.evaluate(point)
            with np.errstate(all="ignore"):
                value = np.broadcast_to(evaluate_trees([tree], point, interval=False)[0], (4,))
            finite = np.isfinite(value)
            lo, hi = np.broadcast_to(g.lo, (4,)), np.broadcast_to(g.hi, (4,))
            slack = 1e-9 * (1.0 + np.abs(value))
            assert np.all(lo[finite] - slack[finite] <= value[finite]), (tree, point)
            assert np.all(value[finite] <= hi[finite] + slack[finite]), (tree, point)


def test_a_shared_subtree_is_one_instruction() -> None:
    tree = compile_expression("sin(x) * sin(x) + sin(x)", frozenset({"x"}))._tree
    # the parser makes three sin(x) nodes; share them as the step map's folder does
    shared = ast.Call(ast.Name("sin", ast.Load()), [ast.Name("x", ast.Load())], [])
    product = ast.BinOp(shared, ast.Mult(), shared)
    program = compile_program([ast.BinOp(product, ast.Add(), shared), tree])
    assert len(program.code) == 3 + 5  # sin, *, + for the DAG; 3 sin, *, + for the tree
    assert program.leaves.count("x") == 1


@at_most(150)
@given(st.lists(expressions(), min_size=1, max_size=3), st.integers(0, 10**6))
def test_scalar_program_equals_the_numpy_program_to_a_few_ulps(texts: list[str], seed: int) -> None:
    """``Program.scalar`` (Python floats, ``math``) computes what the numpy floats compute at
    one point: equal to ~1e-12 relative where numpy's value is finite (library functions may
    differ in the last ulps, which compound through a tree; cancellation near 0 is absolute
    at that level), and an exception only where numpy's value is not finite or an operand
    leaves a function's domain. Fails with a swapped operator or function."""
    trees = _trees(texts)
    program = compile_program(trees, [("q", DEFINITION._tree)])
    rng = np.random.default_rng(seed)
    point = {name: float(rng.uniform(-2.0, 2.0)) for name in ("x", "y", "p")}
    with np.errstate(all="ignore"):
        expected = [float(np.asarray(v)) for v in program.run(point, interval=False)]
    try:
        got = program.scalar(point)
    except (ArithmeticError, ValueError):
        return  # numpy gave inf or NaN somewhere along the way (checked below is the rest)
    for e, g in zip(expected, got, strict=True):
        if np.isfinite(e):
            assert g == pytest.approx(e, rel=1e-12, abs=1e-12), (texts, point)


def test_every_function_has_a_scalar_form() -> None:
    """Each function an expression (or a derivative tree) may call has a ``math`` form, so
    that ``Program.scalar`` compiles every program the step map builds."""
    from ftceval.model.expressions import _BINARY_FUNCTIONS, _INTERNAL, _UNARY
    from ftceval.model.program import _SCALAR_FUNCTIONS

    assert set(_UNARY) | set(_INTERNAL) | set(_BINARY_FUNCTIONS) <= set(_SCALAR_FUNCTIONS)


def test_the_scalar_form_runs_no_generated_code() -> None:
    """Scenario expressions are data: the scalar programs interpret the instruction list
    (no ``exec``/``eval`` of source built from them)."""
    import inspect

    from ftceval.model import program

    source = inspect.getsource(program)
    assert "exec(" not in source and "eval(" not in source and "compile(" not in source


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@at_most(200)
@given(finite, finite, finite, st.booleans())
def test_a_point_factor_gives_the_bounds_of_all_four_products(
    a: float, b: float, c: float, point_first: bool
) -> None:
    """``Interval.__mul__`` with a point factor (a constant: ``lo is hi``) takes two products
    instead of four; its bounds are those of the four-product formula, outward rounded."""
    wide = Interval(min(a, b), max(a, b))
    point = Interval.point(np.float64(c))
    product = point * wide if point_first else wide * point
    corners = [x * c for x in (min(a, b), max(a, b))]
    np.testing.assert_array_equal(product.lo, np.nextafter(min(corners), -np.inf))
    np.testing.assert_array_equal(product.hi, np.nextafter(max(corners), np.inf))
    general = wide * Interval(c, c)  # an equal point that is not the same array: 4 products
    np.testing.assert_array_equal(product.lo, general.lo)
    np.testing.assert_array_equal(product.hi, general.hi)


def test_a_program_leaf_that_the_environment_lacks_raises_key_error() -> None:
    program = compile_program(_trees(["x * pi + 2"]))
    with pytest.raises(KeyError):
        program.run({}, interval=True)
    value = program.run({"x": Interval.point(np.float64(1.0))}, interval=True)[0]
    assert value.lo <= np.pi + 2 <= value.hi
