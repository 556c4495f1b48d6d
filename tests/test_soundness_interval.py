"""Sampled soundness of every :class:`~ftceval.model.Interval` operation.

For each operation: sample points of the argument boxes, compute the true result of each
point *rigorously* — exact rationals (:class:`fractions.Fraction`) for the arithmetic,
arb balls (python-flint, 128-bit) for the library functions — and require the interval to
contain it. The boxes straddle the extrema of sin/cos and the poles of tan by a few ulp, sit
on 0, are wider than 2 pi, or have tiny and huge magnitudes (:func:`interval_boxes`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from ftceval.model import EnclosureError, Interval

from .strategies import box_samples, interval_boxes
from .test_dynamics_functions import FUNCTIONS, _outside

flint = pytest.importorskip("flint")
flint.ctx.prec = 128
arb = flint.arb

Box = tuple[float, float]


def _encloses(result: Interval, value: Fraction) -> bool:
    """``lo <= value <= hi`` in exact arithmetic (infinite bounds compare as such)."""
    lo, hi = float(result.lo), float(result.hi)
    above = lo == -math.inf or (lo != math.inf and Fraction(lo) <= value)
    below = hi == math.inf or (hi != -math.inf and value <= Fraction(hi))
    return above and below


def _encloses_ball(result: Interval, ball: object, range_: Box = (-math.inf, math.inf)) -> bool:
    """The whole arb ball lies in ``[lo, hi]`` (certain comparisons only). A bound equal to
    the function's own range end (``range_``: +-1 for sin and cos) holds without a check:
    arb cannot always decide it (cos(5e-324) is 1 - 1e-647, its ball straddles 1)."""
    lo, hi = float(result.lo), float(result.hi)
    if not ball.is_finite():  # beyond arb's exponent range (exp(2e77)): only +-inf bounds it
        return bool(lo == -math.inf or hi == math.inf)
    return bool((lo <= range_[0] or ball >= arb(lo)) and (hi >= range_[1] or ball <= arb(hi)))


def _contains_zero(box: Box) -> bool:
    return box[0] <= 0.0 <= box[1]


ARITHMETIC: dict[str, tuple[Callable[[Interval, Interval], Interval], Callable[..., Fraction]]] = {
    "add": (lambda a, b: a + b, lambda x, y: x + y),
    "sub": (lambda a, b: a - b, lambda x, y: x - y),
    "mul": (lambda a, b: a * b, lambda x, y: x * y),
    "div": (lambda a, b: a / b, lambda x, y: x / y),
    "min": (lambda a, b: a.minimum(b), min),
    "max": (lambda a, b: a.maximum(b), max),
}


def _check_arithmetic(name: str, first: Box, second: Box, seed: int) -> None:
    interval_op, exact_op = ARITHMETIC[name]
    a, b = Interval(*first), Interval(*second)
    if name == "div" and _contains_zero(second):
        with pytest.raises(EnclosureError):
            interval_op(a, b)
    else:
        result = interval_op(a, b)
        for x in box_samples(*first, 6, seed):
            for y in box_samples(*second, 6, seed + 1):
                exact = exact_op(Fraction(x), Fraction(y))
                assert _encloses(result, exact), (name, first, second, x, y)


@given(
    st.sampled_from(sorted(ARITHMETIC)),
    interval_boxes(),
    interval_boxes(),
    st.integers(0, 10**6),
)
def test_arithmetic_contains_the_exact_result_of_every_sampled_pair(
    name: str, first: Box, second: Box, seed: int
) -> None:
    _check_arithmetic(name, first, second, seed)


def _check_unary(name: str, box: Box, seed: int) -> None:
    a = Interval(*box)
    if name == "reciprocal" and _contains_zero(box):
        with pytest.raises(EnclosureError):
            a.reciprocal()
    else:
        result = {"neg": lambda: -a, "abs": a.abs, "reciprocal": a.reciprocal}[name]()
        for x in box_samples(*box, 12, seed):
            exact = {"neg": -Fraction(x), "abs": abs(Fraction(x))}.get(name)
            assert _encloses(result, exact if exact is not None else 1 / Fraction(x))


@given(st.sampled_from(["neg", "abs", "reciprocal"]), interval_boxes(), st.integers(0, 10**6))
def test_unary_arithmetic_contains_the_exact_result_of_every_sample(
    name: str, box: Box, seed: int
) -> None:
    _check_unary(name, box, seed)


def _power_underflows(p: int, box: Box) -> bool:
    """A negative power of a box off 0 whose smallest ``|x|^|p|`` lies below the least
    subnormal: it rounds to 0, and ``1 / [0, tiny]`` is refused (sound, not a case to check)."""
    smallest = min(abs(Fraction(box[0])), abs(Fraction(box[1])))
    return p < 0 and not _contains_zero(box) and smallest ** (-p) <= Fraction(2) ** -1074


def _check_integer_power(p: int, box: Box, seed: int) -> None:
    a = Interval(*box)
    if p < 0 and _contains_zero(box):
        with pytest.raises(EnclosureError):
            a.power(p)
    else:
        result = a.power(p)
        for x in box_samples(*box, 12, seed):
            assert _encloses(result, Fraction(x) ** p), (p, box, x)


@given(st.integers(-5, 6), interval_boxes(), st.integers(0, 10**6))
def test_integer_power_contains_the_exact_power_of_every_sample(
    p: int, box: Box, seed: int
) -> None:
    assume(not _power_underflows(p, box))
    _check_integer_power(p, box, seed)


def _check_fractional_power(p: float, box: Box, seed: int) -> None:
    a = Interval(*box)
    if box[0] < 0 or (p < 0 and box[0] <= 0):
        with pytest.raises(EnclosureError):
            a.power(p)
    else:
        result = a.power(p)
        for x in box_samples(*box, 12, seed):
            ball = arb(0) if x == 0 else arb(x) ** arb(p)
            assert _encloses_ball(result, ball), (p, box, x)


@given(st.sampled_from([0.5, 1.5, 2.5, -0.5, -1.5]), interval_boxes(), st.integers(0, 10**6))
def test_fractional_power_contains_the_arb_power_of_every_sample(
    p: float, box: Box, seed: int
) -> None:
    _check_fractional_power(p, box, seed)


def _critical_points(box: Box, phase: object) -> list[float]:
    """The floats next to the true ``phase + k pi`` inside the box, for the first few ``k``
    at or above ``lo`` (boxes of moderate magnitude only: arb needs ``k`` exactly)."""
    lo, hi = box
    if abs(lo) > 1e12:
        return []
    first = math.floor(lo / math.pi) - 1
    points: list[float] = []
    for k in range(first, first + 12):
        nearest = float((phase + k * arb.pi()).mid())
        for v in (np.nextafter(nearest, -np.inf), nearest, np.nextafter(nearest, np.inf)):
            if lo <= v <= hi:
                points.append(float(v))
    return points


LIBRARY = {
    "exp": (Interval.exp, lambda b: b.exp()),
    "log": (Interval.log, lambda b: b.log()),
    "sqrt": (Interval.sqrt, lambda b: b.sqrt()),
    "sin": (Interval.sin, lambda b: b.sin()),
    "cos": (Interval.cos, lambda b: b.cos()),
    "tan": (Interval.tan, lambda b: b.tan()),
}


def _check_library_function(name: str, box: Box, seed: int) -> None:
    interval_fn, ball_fn = LIBRARY[name]
    a = Interval(*box)
    if (name == "log" and box[0] <= 0) or (name == "sqrt" and box[0] < 0):
        with pytest.raises(EnclosureError):
            interval_fn(a)
    else:
        result = interval_fn(a)
        points = box_samples(*box, 12, seed)
        if name in ("sin", "cos"):
            # the extrema: sin's at pi/2 + k pi, cos's at k pi (the true pi, not the float)
            points += _critical_points(box, arb.pi() / 2 if name == "sin" else arb(0))
        for x in points:
            ball = arb(0) if (x == 0 and name == "sqrt") else ball_fn(arb(x))
            range_ = (-1.0, 1.0) if name in ("sin", "cos") else (-math.inf, math.inf)
            assert _encloses_ball(result, ball, range_), (name, box, x)


@given(
    st.sampled_from(["exp", "log", "sqrt", "sin", "cos"]), interval_boxes(), st.integers(0, 10**6)
)
def test_library_functions_contain_the_arb_value_of_every_sample(
    name: str, box: Box, seed: int
) -> None:
    _check_library_function(name, box, seed)


def _poles_of_tan(box: Box, margin: float = 0.0) -> bool:
    """A true pole ``pi/2 + k pi`` lies in the box widened by ``margin`` on each side."""
    lo, hi = box
    poles = [
        arb.pi() / 2 + k * arb.pi()
        for k in range(math.floor(lo / math.pi) - 1, math.floor(hi / math.pi) + 2)
    ]
    return any(bool(arb(lo - margin) <= p) and bool(p <= arb(hi + margin)) for p in poles)


def _near_a_pole_of_tan(box: Box) -> bool:
    """No pole inside, but one within float error of the box: refusing is allowed there
    (conservative), so it is not a case to check."""
    margin = 1e-12 * (abs(box[0]) + abs(box[1]) + 1.0)
    return not _poles_of_tan(box) and _poles_of_tan(box, margin)


def _check_tan(box: Box, seed: int) -> None:
    if _poles_of_tan(box):
        with pytest.raises(EnclosureError):
            Interval(*box).tan()
    else:
        result = Interval(*box).tan()
        for x in box_samples(*box, 12, seed):
            assert _encloses_ball(result, arb(x).tan()), (box, x)


@given(interval_boxes(kinds=("generic", "critical", "zero", "tiny")), st.integers(0, 10**6))
def test_tan_contains_the_arb_value_or_refuses_a_pole(box: Box, seed: int) -> None:
    assume(not _near_a_pole_of_tan(box))
    _check_tan(box, seed)


def test_sin_and_cos_hit_the_extrema_of_the_true_pi() -> None:
    # the float pi/2 is below the true pi/2: [fl(pi/2), next] still contains the peak of sin
    half_pi = np.pi / 2
    peak = Interval(half_pi, np.nextafter(half_pi, np.inf)).sin()
    assert float(peak.hi) == 1.0
    assert float(Interval(-0.1, 0.1).cos().hi) == 1.0
    trough = Interval(np.pi - 1e-9, np.pi + 1e-9).cos()
    assert float(trough.lo) == -1.0
    assert float(Interval(0.1, 0.2).cos().hi) < 0.9951  # no interior maximum: endpoint value


def test_huge_and_wide_arguments_give_the_whole_range() -> None:
    for box in [(1e300, 1e300), (0.0, 7.0), (-1e20, -1e20)]:
        for fn in (Interval.sin, Interval.cos):
            result = fn(Interval(*box))
            assert (float(result.lo), float(result.hi)) == (-1.0, 1.0)
    with pytest.raises(EnclosureError):
        Interval(1e300).tan()


def test_enclosures_of_tiny_values_stay_tight() -> None:
    tiny = Interval(1e-300)
    for fn in (Interval.sin, Interval.sqrt, Interval.exp, Interval.log):
        result = fn(tiny)
        reference = {Interval.sin: 1e-300, Interval.sqrt: 1e-150, Interval.exp: 1.0}.get(
            fn, math.log(1e-300)
        )
        assert abs(float(result.hi) - float(result.lo)) <= 1e-14 * abs(reference)


# Deterministic companions: every operation on the boxes where enclosures break, whatever
# the hypothesis profile (the "mutation" profile of make mutate draws few examples).
CRITICAL_BOXES: list[Box] = [
    (-1.0, 2.0),
    (0.0, 1.0),
    (-1.0, 0.0),
    (-0.5, 0.25),
    (0.0, 0.0),
    (-3.0, -1e-300),
    (1e-300, 2e-300),
    (3.0, 3.1),
    (np.pi / 2 - 1e-9, np.pi / 2 + 1e-9),
    (np.pi - 0.5, np.pi + 0.5),
    (-np.pi - 1e-3, -np.pi + 1e-3),
    (0.5, 7.5),
    (7e13, 7e13),
    (1e15, 1.5e15),
    (-2e300, -1e300),
]


@pytest.mark.parametrize("name", sorted(ARITHMETIC))
def test_arithmetic_on_every_pair_of_critical_boxes(name: str) -> None:
    for first in CRITICAL_BOXES:
        for second in CRITICAL_BOXES:
            _check_arithmetic(name, first, second, 1)


@pytest.mark.parametrize("name", ["neg", "abs", "reciprocal"])
def test_unary_arithmetic_on_every_critical_box(name: str) -> None:
    for box in CRITICAL_BOXES:
        _check_unary(name, box, 1)


@pytest.mark.parametrize("p", [-3, -2, -1, 0, 1, 2, 3, 4, 5])
def test_integer_power_on_every_critical_box(p: int) -> None:
    for box in CRITICAL_BOXES:
        if not _power_underflows(p, box):
            _check_integer_power(p, box, 1)


@pytest.mark.parametrize("p", [0.5, 1.5, -0.5])
def test_fractional_power_on_every_critical_box(p: float) -> None:
    for box in CRITICAL_BOXES:
        _check_fractional_power(p, box, 1)


@pytest.mark.parametrize("name", ["exp", "log", "sqrt", "sin", "cos"])
def test_library_functions_on_every_critical_box(name: str) -> None:
    for box in CRITICAL_BOXES:
        _check_library_function(name, box, 1)


def test_tan_on_every_critical_box_of_moderate_magnitude() -> None:
    for box in CRITICAL_BOXES:
        if max(abs(box[0]), abs(box[1])) < 1e3 and not _near_a_pole_of_tan(box):
            _check_tan(box, 1)


# beyond sinc's split at 3, around its minimum at 4.4934 (where sinc' changes sign), and
# negative there (sinc' is odd); sinc' at +-1
SMOOTH_BOXES: list[Box] = [
    (4.4, 4.6),
    (4.0, 9.0),
    (-6.0, -5.0),
    (-9.0, -4.0),
    (-4.6, 2.0),
    (1.0, 1.0),  # the points where sinc' changes from its series to its closed form
    (-1.0, -1.0),
    (1e-5, 1e-5),  # numpy's sin(x) / x is more than 1 ulp below sinc here
    (-1e-5, -1e-5),
    (0.5, 0.5),
    (2.5, 2.5),
]


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_sinc_tanh_and_sinc_slope_on_every_critical_box(name: str) -> None:
    interval_fn, ball_fn = FUNCTIONS[name]
    for box in CRITICAL_BOXES + SMOOTH_BOXES:
        result = interval_fn(Interval(*box))
        for x in box_samples(*box, 12, 1):  # arb's ball may straddle a bound: certainly out
            assert not _outside(ball_fn(x), float(result.lo), float(result.hi)), (name, box, x)


def test_beyond_the_periodic_limit_sin_cos_are_whole_and_tan_refuses() -> None:
    # 7e13 > 2**45: the float k of k pi is still right there, but the rule is [-1, 1]
    for fn in (Interval.sin, Interval.cos):
        result = fn(Interval(7e13))
        assert (float(result.lo), float(result.hi)) == (-1.0, 1.0)
    with pytest.raises(EnclosureError):
        Interval(7e13).tan()
    finite = Interval(3e13).tan()  # below the limit and away from a pole: a finite enclosure
    assert np.isfinite(finite.lo) and np.isfinite(finite.hi)


def test_abs_is_exact_on_either_side_of_zero_and_zero_when_straddling() -> None:
    for box, expected in [
        ((0.5, 2.0), (0.5, 2.0)),
        ((-3.0, -2.0), (2.0, 3.0)),
        ((-1.0, 0.5), (0.0, 1.0)),
        ((-0.25, 2.0), (0.0, 2.0)),
    ]:
        result = Interval(*box).abs()
        assert (float(result.lo), float(result.hi)) == expected, box


def test_operations_keep_the_shape_of_array_intervals() -> None:
    box = Interval(np.array([[1.0, -2.0]]), np.array([[2.0, 3.0]]))
    for result in (box.power(0), box.power(2), box.abs(), box.cos(), box.exp()):
        assert result.lo.shape == result.hi.shape == (1, 2)
    np.testing.assert_array_equal(box.power(0).lo, [[1.0, 1.0]])


# sinc over boxes inside [-3, 3] (SINC_SPLIT), where only its endpoint values bound it, and the
# clipping of sinc and tanh to their true ranges (clipping loses nothing): pins that the
# sampled tests above, over wide boxes, do not see (make mutate)
# boxes: positive, negative, straddling 0, a point, the split; then boxes across the split
INNER_BOXES = [(1.0, 2.0), (-2.5, -0.5), (-1.0, 2.0), (0.0, 3.0), (2.0, 2.0), (-3.0, 3.0)]
ACROSS_BOXES = [(1.0, 6.0), (-6.0, 2.0), (2.5, 10.0), (-0.5, 4.5)]


def _float_sinc(x: np.ndarray) -> np.ndarray:
    safe = np.where(x == 0, 1.0, x)
    return np.where(x == 0, 1.0, np.sin(safe) / safe)


@pytest.mark.parametrize(("lo", "hi"), INNER_BOXES + ACROSS_BOXES)
def test_sinc_of_a_box_inside_or_across_the_split_contains_sinc_of_every_sample(
    lo: float, hi: float
) -> None:
    enclosure = Interval(lo, hi).sinc()
    samples = _float_sinc(np.linspace(lo, hi, 201))
    assert np.all(enclosure.lo <= samples) and np.all(samples <= enclosure.hi)


def test_sinc_inside_the_split_is_bounded_by_its_endpoint_values() -> None:
    # sinc decreases on [0, SINC_SPLIT]: over |x| in [1, 2] its range is [sinc(2), sinc(1)]
    enclosure = Interval(np.array([1.0, -2.0]), np.array([2.0, -1.0])).sinc()
    np.testing.assert_allclose(enclosure.hi, np.sin(1.0), rtol=1e-12)
    np.testing.assert_allclose(enclosure.lo, np.sin(2.0) / 2.0, rtol=1e-12)


def test_sinc_beyond_the_split_is_the_interval_quotient_over_the_box_only() -> None:
    # over [5, 6]: sin in [sin 5, sin 6] = [-0.959, -0.279], 1/x in [1/6, 1/5], so the
    # quotient lies in [-0.192, -0.047]; the whole tail from 3 on would reach [SINC_MIN, 0.047]
    enclosure = Interval(5.0, 6.0).sinc()
    np.testing.assert_allclose(enclosure.lo, np.sin(5.0) / 5.0, rtol=1e-12)
    np.testing.assert_allclose(enclosure.hi, np.sin(6.0) / 6.0, rtol=1e-12)


def test_tanh_of_a_wide_box_and_sinc_around_zero_are_clipped_to_their_true_ranges() -> None:
    enclosure = Interval(-50.0, 50.0).tanh()
    assert float(enclosure.lo) == -1.0 and float(enclosure.hi) == 1.0
    assert float(Interval(-1.0, 1.0).sinc().hi) == 1.0


# sinc' over boxes inside [-1, 1], where the enclosure is the alternating-series bounds of the
# docstring, -M/3 <= sinc'(x) <= -m/3 + m^3/30 over |x| in [m, M] (odd: negated for x < 0),
# with no closed-form part: pins the pieces of the hull, which a wider enclosure (a piece
# started at 0, or an empty piece of the other sign hulled in) passes the sampled tests with
# positive; negative; straddling 0 with the larger magnitude on either side; ending on 0
SERIES_BOXES: list[tuple[Box, Box]] = [
    ((0.5, 0.8), (-0.8 / 3, -0.5 / 3 + 0.5**3 / 30)),
    ((-0.8, -0.5), (0.5 / 3 - 0.5**3 / 30, 0.8 / 3)),
    ((-0.5, 0.8), (-0.8 / 3, 0.5 / 3)),
    ((-0.8, 0.5), (-0.5 / 3, 0.8 / 3)),
    ((0.0, 0.5), (-0.5 / 3, 0.0)),
    ((-0.5, 0.0), (0.0, 0.5 / 3)),
]


@pytest.mark.parametrize(("box", "expected"), SERIES_BOXES)
def test_sinc_slope_inside_one_is_the_hull_of_the_series_bounds_of_each_sign(
    box: Box, expected: Box
) -> None:
    enclosure = Interval(*box).sinc_slope()
    np.testing.assert_allclose(
        [float(enclosure.lo), float(enclosure.hi)], expected, rtol=1e-12, atol=1e-300
    )


def test_sinc_slope_beyond_one_is_the_closed_form_over_the_box_only_clipped_to_one_half() -> None:
    # at the point 1.5 the closed form (x cos x - sin x) / x^2 is tight: no series piece and
    # no part of [1, 1.5] hulled in
    x = 1.5
    point = Interval(x).sinc_slope()
    exact = (x * np.cos(x) - np.sin(x)) / x**2
    assert float(point.lo) <= exact <= float(point.hi)
    assert float(point.hi) - float(point.lo) < 1e-12
    # across 1 the series bound -M/3 of [0.5, 1] is the lower bound (not -1.0001/3)
    assert float(Interval(0.5, 1.0001).sinc_slope().lo) == pytest.approx(-1 / 3, rel=1e-12)
    # the interval evaluation over [1.2, 1.4] reaches -0.54, over [1, 10] beyond +-1/2: the
    # clip to |sinc'| <= 1/2
    assert float(Interval(1.2, 1.4).sinc_slope().lo) == -0.5
    wide = Interval(1.0, 10.0).sinc_slope()
    assert (float(wide.lo), float(wide.hi)) == (-0.5, 0.5)
