"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.intersection``: which
candidate :func:`intersect` returns, and the strip steps of :func:`intersect_strip` and
:func:`intersect_bounds` (which lambda, which coordinates are cut, which inputs are
refused). Any combination ``E Z1 + (I - E) Z2`` contains ``Z1 ∩ Z2`` (Eq. (27)), so the
soundness tests cannot tell a wrong ``E`` or a dropped candidate; the F-radius of ``Z ∩ Z``
can: ``E* = 1/2 I`` halves each generator, so the combined candidate has ``1/sqrt(2)`` of the
F-radius of ``Z`` (design §3). Likewise any strip lambda is sound: the optimal one is pinned
by its F-radius."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ftceval.sets import Zonotope
from ftceval.sets.intersection import intersect, intersect_bounds, intersect_strip

# the largest generator entry 2, not 1: the scaling by it must cancel in E*
ZONOTOPE = Zonotope(np.array([0.5, -1.0]), np.array([[2.0, 0.0, 0.5], [0.0, 1.0, 0.5]]))


def test_the_intersection_of_a_zonotope_with_itself_is_the_optimal_combination() -> None:
    both = intersect(ZONOTOPE, ZONOTOPE)
    radius = ZONOTOPE.frobenius_radius()
    assert both.frobenius_radius() == pytest.approx(radius / np.sqrt(2.0), rel=1e-9)
    np.testing.assert_allclose(both.center, ZONOTOPE.center, rtol=0.0, atol=1e-15)
    hull, expected = both.interval_hull(), ZONOTOPE.interval_hull()
    np.testing.assert_allclose(hull[0], expected[0], rtol=1e-12)
    np.testing.assert_allclose(hull[1], expected[1], rtol=1e-12)


# ------------------------------------------------- intersect_strip and intersect_bounds
UNIT = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])


def test_the_strip_step_uses_the_optimal_lambda() -> None:
    """``[-1, 1]^2`` cut by ``|x| <= 1/2``: ``lambda* = G G' p / (p' G G' p + d^2) = 0.8 e1``
    (Althoff's strip intersection, design §3), so the result has the generators
    ``[[0.2, 0, 0.4], [0, 1, 0]]``, F-radius² 1.2 (another lambda is sound but larger)."""
    cut = intersect_strip(UNIT, [1.0, 0.0], 0.0, 0.5)
    assert cut.frobenius_radius() ** 2 == pytest.approx(1.2, rel=1e-12)
    np.testing.assert_allclose(np.abs(cut.generators).sum(axis=1), [0.6, 1.0], rtol=1e-12)


def test_a_small_set_is_cut_too() -> None:
    """A strip step whose denominator ``p' G G' p + d^2`` is below 1 is still taken."""
    small = Zonotope.from_bounds([-0.1, -0.1], [0.1, 0.1])
    cut = intersect_strip(small, [1.0, 0.0], 0.0, 0.05)
    assert cut.frobenius_radius() < small.frobenius_radius()


def test_the_strip_normal_must_have_the_dimension_of_the_zonotope() -> None:
    with pytest.raises(ValueError, match="strip normal must have length 2"):
        intersect_strip(UNIT, [1.0, 0.0, 0.0], 0.0, 0.5)


def test_an_overflowing_strip_step_returns_the_zonotope_without_a_warning() -> None:
    """Generators near 1e160: ``G G' p`` overflows; a centre at -1e308 cut at 1e308: the new
    centre overflows. The step returns ``Z`` itself, with the floating-point warnings of the
    step silenced (not raised under ``-W error``)."""
    big = Zonotope(np.zeros(2), np.array([[1e160, 1e160], [1e160, -1e160]]))
    far = Zonotope(np.array([-1e308, 0.0]), np.eye(2))
    with warnings.catch_warnings(), np.errstate(all="warn"):
        warnings.simplefilter("error")
        assert intersect_strip(big, [1.0, 0.0], 0.0, 1.0) is big
        assert intersect_strip(big, [1.0, 1.0], 0.0, 1.0) is big
        assert intersect_strip(far, [1.0, 0.0], 1e308, 1.0) is far


def test_bounds_cut_every_finite_coordinate() -> None:
    """After a coordinate with an infinite side, or one the hull already satisfies, the
    next finite coordinate is still cut (``|y| <= 0.6`` after the strip step); a one-sided
    cut is a cut."""
    for lower, upper in (([-np.inf, -0.5], [np.inf, 0.5]), ([-3.0, -0.5], [3.0, 0.5])):
        lo, hi = intersect_bounds(UNIT, lower, upper).interval_hull()
        assert lo[1] >= -0.6 - 1e-12 and hi[1] <= 0.6 + 1e-12
    lo, _ = intersect_bounds(UNIT, [-0.5, -5.0], [5.0, 5.0]).interval_hull()
    assert lo[0] > -0.99


def test_bounds_touching_the_hull_give_the_flat_box() -> None:
    """``x >= 1`` touches ``[-1, 1]^2`` on a side: the box ``hull ∩ bounds`` is the segment
    ``{1} x [-1, 1]`` (F-radius 1), smaller than the strip result (F-radius² 1.2)."""
    touching = intersect_bounds(UNIT, [1.0, -5.0], [2.0, 5.0])
    lo, hi = touching.interval_hull()
    np.testing.assert_array_equal([lo[0], hi[0]], [1.0, 1.0])
    assert touching.frobenius_radius() == pytest.approx(1.0)


def test_bounds_disjoint_from_the_hull_give_a_zonotope() -> None:
    """``x in [5, 6]`` misses ``[-1, 1]^2``: the box is empty, the strip result is returned
    (any set encloses the empty intersection), no error."""
    assert isinstance(intersect_bounds(UNIT, [5.0, -5.0], [6.0, 5.0]), Zonotope)


@pytest.mark.parametrize(
    ("lower", "upper", "message"),
    [
        ([0.0, 0.0], [1.0, 1.0, 1.0], "length 2"),
        ([0.0, 0.0, 0.0], [1.0, 1.0], "length 2"),
        ([0.0, 2.0], [1.0, 1.0], "ordered"),
        ([np.nan, 0.0], [1.0, 1.0], "ordered"),
        ([0.0, 0.0], [1.0, np.nan], "ordered"),
    ],
)
def test_bounds_of_the_wrong_length_or_order_are_refused(
    lower: list[float], upper: list[float], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        intersect_bounds(UNIT, lower, upper)


def test_ranking_candidates_of_huge_generators_is_silent() -> None:
    """An F-radius beyond 1e308 (inf) ranks last, without an overflow warning."""
    huge = Zonotope(np.zeros(2), np.array([[1e200, 0.0], [0.0, 1e200]]))
    with warnings.catch_warnings(), np.errstate(over="warn"):
        warnings.simplefilter("error")
        assert intersect(huge, UNIT) is not huge
