"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.expressions`` and of the
pruning of ``ftceval.model.lpv``: the interval form of each unary function
(:func:`_interval_only`, whose closures are built once at import, so only a call made inside
a test sees a mutant of it), the names a symbolic derivative reads (design §3: an enclosure
is evaluated over the names it declares), the value of derivatives and signed exponents, and
which parameters an LPV model's pruned entries and definitions read (design §2)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ftceval.model import Interval, LPVModel, MatrixFunction, Parameter
from ftceval.model.expressions import (
    FUNCTIONS,
    ExpressionError,
    _interval_only,
    compile_expression,
    derivative,
    derivative_tree,
)

UNARY = sorted(FUNCTIONS - {"min", "max"})


@pytest.mark.parametrize("name", UNARY)
def test_the_interval_form_of_a_unary_function_is_that_interval_method(name: str) -> None:
    box = Interval(np.array([0.25, 1.0]), np.array([0.5, 1.25]))
    result, expected = _interval_only(name)(box), getattr(box, name)()
    np.testing.assert_array_equal(result.lo, expected.lo)
    np.testing.assert_array_equal(result.hi, expected.hi)


def test_a_derivative_reads_the_names_of_its_expression_and_the_variable() -> None:
    expression = compile_expression("x * sin(y) + rho", {"x", "y", "rho", "z"})
    slope = derivative(expression, "x")
    assert slope is not None
    assert slope.names == frozenset({"x", "y", "rho"})
    assert slope.text == "d(x * sin(y) + rho)/dx"


@pytest.mark.parametrize(
    ("text", "slope"),
    [
        ("-x", -1.0),
        ("+x", 1.0),
        ("x ** 1", 1.0),
        ("x ** -2", -2.0 / 8.0),
        ("x ** +2", 4.0),
        ("cos(x)", -np.sin(2.0)),
        ("tan(x)", 1.0 / np.cos(2.0) ** 2),
    ],
)
def test_a_derivative_has_the_value_of_the_true_slope(text: str, slope: float) -> None:
    """``d/dx`` at ``x = 2``: the sign of a unary minus, the power rule at ``p = 1`` and
    with a signed literal exponent, the outer derivatives of ``cos`` and ``tan``."""
    tree = derivative(compile_expression(text, {"x"}), "x")
    assert tree is not None
    assert float(tree.evaluate({"x": 2.0})) == pytest.approx(slope, rel=1e-12)


def test_a_power_with_a_signed_literal_exponent_has_its_value() -> None:
    """``x ** -2`` and ``x ** +2`` at ``x = 2`` (the literal's sign is read, not dropped)."""
    assert compile_expression("x ** -2", {"x"}).evaluate({"x": 2.0}) == 0.25
    assert compile_expression("x ** +2", {"x"}).evaluate({"x": 2.0}) == 4.0


def test_an_exponent_that_is_not_a_number_literal_is_refused() -> None:
    with pytest.raises(ExpressionError, match="number literal"):
        compile_expression("x ** -y", {"x", "y"})


def test_the_chain_rule_goes_through_a_definition_given_as_an_expression() -> None:
    """``d(q u)/dx`` with ``q = x^2``: ``chain`` holds ``dq/dx`` built by
    :func:`derivative_tree` from the definition's :class:`Expression`."""
    q = compile_expression("x ** 2", {"x"})
    chain = {"q": derivative_tree(q, "x", {})}
    tree = derivative(compile_expression("q * u", {"q", "u"}), "x", chain)
    assert tree is not None
    assert float(tree.evaluate({"x": 3.0, "u": 2.0, "q": 9.0})) == pytest.approx(12.0)


# ------------------------------------------------- LPV models: pruning with the definitions
RHO = (Parameter("rho", 0.5, 1.0, 2),)


def scalar_lpv(
    entry: str,
    parameters: tuple[Parameter, ...] = (),
    definitions: tuple[tuple[str, str], ...] = (),
    **options: Any,
) -> LPVModel:
    """``x+ = entry x + u0`` (or its continuous form with the model ``options``), over the
    ``parameters`` and ``definitions``."""
    names = {"x", *(p.name for p in parameters), *(name for name, _ in definitions)}
    return LPVModel(
        states=("x",),
        inputs=("u0",),
        disturbances=(),
        a=MatrixFunction(((compile_expression(entry, names),),)),
        b=MatrixFunction(((1.0,),)),
        bd=MatrixFunction(((),)),
        parameters=parameters,
        definitions=tuple((name, compile_expression(t, names)) for name, t in definitions),
        **options,
    )


@pytest.mark.parametrize(
    ("entry", "definitions", "scheduling"),
    [
        ("1 + 0*rho", (), ()),  # the entry is pruned: LTI
        ("k", (("k", "1 + 0*rho"),), ()),  # the definition is pruned (and stored pruned)
        ("1 + 0*q", (("q", "1/rho"),), ("rho",)),  # 0 * q is not 0 where q may be undefined
    ],
)
def test_an_lpv_model_is_scheduled_by_what_its_pruned_entries_read(
    entry: str, definitions: tuple[tuple[str, str], ...], scheduling: tuple[str, ...]
) -> None:
    """Design §2: an LTI model written with ``0*rho`` terms is LTI; a definition that may
    be undefined (``1/rho``) keeps its names (:func:`prune_expression`)."""
    assert scalar_lpv(entry, RHO, definitions).scheduling_parameters == scheduling


def test_an_expression_encloses_as_an_interval_over_numbers_too() -> None:
    """A constant, or a name bound to a float: the enclosure is an :class:`Interval`."""
    box = compile_expression("2 * pi", set()).enclose({})
    assert isinstance(box, Interval)
    assert box.lo <= 2 * np.pi <= box.hi
    point = compile_expression("x", {"x"}).enclose({"x": 2.0})
    assert isinstance(point, Interval)
    assert point.lo == point.hi == 2.0
    value = compile_expression("x * 2 + 1", {"x"}).enclose({"x": 2.0})
    assert value.lo <= 5.0 <= value.hi


def test_the_interval_matrices_of_a_cell_are_hulled_over_pieces() -> None:
    """``A = 1 + rho^2 - rho`` over ``rho in [0, 1]`` is ``[3/4, 1]``: hulled over the pieces
        of the cell, ``A^-1`` is below 1.36 (the pieces of a quarter of them: above 1.45; one
    interval evaluation: ``[0, 2]``, no inverse)."""
    model = scalar_lpv("1 + rho*rho - rho", RHO)
    enclosure = model.backward_enclosures(None, [{"rho": (0.0, 1.0)}])[0]
    assert enclosure.guaranteed
    assert enclosure.a_inv.lower[0, 0] <= 1.0 and enclosure.a_inv.upper[0, 0] < 1.36
