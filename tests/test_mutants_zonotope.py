"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.zonotope``: the support
function refuses a direction of the wrong length by name (design §3: bad input is a located
error, not a numpy broadcasting message), and its value is exact."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.sets import Zonotope


def test_the_support_function_is_exact_and_checks_the_direction() -> None:
    zonotope = Zonotope(np.array([1.0, -1.0]), np.array([[1.0, 0.5], [0.0, 2.0]]))
    assert zonotope.support([1.0, 1.0]) == 0.0 + 1.0 + 2.5
    with pytest.raises(ValueError, match="direction must have length 2"):
        zonotope.support([1.0, 1.0, 1.0])


def _small_generators() -> Zonotope:
    """Six generators of infinity norm at most 0.1 in the plane (their sums are below 1)."""
    angles = np.linspace(0.0, np.pi, 6, endpoint=False)
    return Zonotope(np.array([0.5, -0.5]), 0.1 * np.vstack([np.cos(angles), np.sin(angles)]))


def _assert_encloses(outer: Zonotope, inner: Zonotope) -> None:
    """Every vertex candidate ``c + G s`` (s in {-1, 1}^g) of ``inner`` lies in ``outer``."""
    g = inner.n_generators
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * g)).reshape(g, -1)
    for point in (inner.center[:, None] + inner.generators @ signs).T:
        assert outer.contains_point(point), point


def test_reduction_boxes_small_generators_too() -> None:
    """Girard reduction to order 1 boxes every generator it does not keep; the box of
    generators whose absolute sums are below 1 must not be dropped (design §3)."""
    small = _small_generators()
    _assert_encloses(small.reduce(1, "girard"), small)


@pytest.mark.parametrize("tol", [0.5, 1.0])
def test_dropping_small_generators_boxes_them(tol: float) -> None:
    """``remove_zero_generators(tol)`` with every generator at most ``tol``: all are boxed
    into the centre's neighbourhood, the result still contains ``Z``."""
    small = _small_generators()
    _assert_encloses(small.remove_zero_generators(tol), small)


def test_a_translation_must_have_the_dimension_of_the_zonotope() -> None:
    """A vector of another length is refused by name, not broadcast (``Z + [1]`` would
    shift every coordinate)."""
    zonotope = Zonotope(np.array([1.0, -1.0]), np.eye(2))
    np.testing.assert_array_equal((zonotope + np.array([1.0, 2.0])).center, [2.0, 1.0])
    with pytest.raises(ValueError, match="translation must have length 2"):
        zonotope + np.array([1.0])
