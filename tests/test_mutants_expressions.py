"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.expressions``: the
interval form of each unary function (:func:`_interval_only`, whose closures are built once
at import, so only a call made inside a test sees a mutant of it) and the names a symbolic
derivative reads (design §3: an enclosure is evaluated over the names it declares)."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.model import Interval
from ftceval.model.expressions import FUNCTIONS, _interval_only, compile_expression, derivative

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
