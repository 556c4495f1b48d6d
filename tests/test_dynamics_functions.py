"""The functions a mechanical or chemical model needs (``sinc``, ``tanh``, and the slope hulls
of ``abs``/``min``/``max``), and the graph enclosure of models written as ``dynamics``:

- each interval function contains the arb (python-flint, 128-bit) value at sampled points of
  boxes drawn where enclosures break (around 0, the extrema of sin, huge and tiny values);
- ``sinc``'s derivative enclosure contains arb's ``(x cos x - sin x) / x^2``;
- graph enclosures of dynamics models using every function contain the arb values and
  mean-value slopes (in tests/test_plant.py, over the plants of
  :func:`tests.strategies.dynamics_plants`);
- a linear ``dynamics`` becomes the LTI :class:`LPVModel` of the same map.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import Interval, LPVModel, compile_expression, linear_form

from .strategies import box_samples, dynamics_model, interval_boxes
from .test_plant import arb

Box = tuple[float, float]


def _outside(ball: object, lo: float, hi: float) -> bool:
    return bool(ball < arb(lo) or ball > arb(hi))  # type: ignore[operator]


def _sinc_slope_ball(x: float) -> object:
    if x == 0:
        return arb(0)
    b = arb(x)
    return (b * b.cos() - b.sin()) / (b * b)


FUNCTIONS = {
    "sinc": (Interval.sinc, lambda x: arb(x).sinc()),
    "tanh": (Interval.tanh, lambda x: arb(x).tanh()),
    "sinc_slope": (Interval.sinc_slope, _sinc_slope_ball),
}


@given(st.sampled_from(sorted(FUNCTIONS)), interval_boxes(), st.integers(0, 10**6))
def test_new_functions_contain_the_arb_value_of_every_sample(
    name: str, box: Box, seed: int
) -> None:
    interval_fn, ball_fn = FUNCTIONS[name]
    result = interval_fn(Interval(*box))
    points = box_samples(*box, 12, seed) + [v for v in (0.0, 3.0, -3.0) if box[0] <= v <= box[1]]
    for x in points:
        assert not _outside(ball_fn(x), float(result.lo), float(result.hi)), (name, box, x)


def test_a_planted_sinc_bug_is_caught_by_the_sample_check() -> None:
    """The check can fail: the enclosure of sin alone is not one of sinc."""
    result = Interval(2.0, 2.5).sin()
    assert any(
        _outside(arb(x).sinc(), float(result.lo), float(result.hi))
        for x in box_samples(2.0, 2.5, 8, 0)
    )


def test_sinc_is_one_at_zero_and_its_derivative_zero() -> None:
    sinc = compile_expression("sinc(x)", {"x"})
    assert sinc.evaluate({"x": np.array([0.0, 1e-200])}).tolist() == [1.0, 1.0]
    model = dynamics_model({"x": "sinc(x)"}, states=("x",))
    jx, _ = model.jacobians_at({}, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 0)))
    assert jx[0, 0, 0] == 0.0


def test_a_linear_dynamics_becomes_the_lti_model_of_the_same_map() -> None:
    model = dynamics_model(
        {"x": "-k*x + y", "y": "-2*y + 3*u"},
        constants={"k": 0.5},
        time="continuous",
        sample_time=0.1,
    )
    linear = linear_form(model)
    assert isinstance(linear, LPVModel) and not linear.state_dependent
    assert "exactly linear" in linear.description_of_map
    np.testing.assert_allclose(
        linear.a.constant, [[1 - 0.05, 0.1], [0, 1 - 0.2]], rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(linear.b.constant, [[0], [0.3]], rtol=0, atol=1e-15)
    x, u = np.array([0.3, -1.2]), np.array([0.7])
    np.testing.assert_allclose(linear.step(x, u, np.zeros(0)), model.step(x, u, np.zeros(0)))


@pytest.mark.parametrize(
    "rows", [("x*x", "u"), ("x + 1", "u"), ("sin(x)", "y + u")], ids=["product", "offset", "sin"]
)
def test_a_nonlinear_or_affine_dynamics_stays_a_dynamics_model(rows: tuple[str, str]) -> None:
    model = dynamics_model(dict(zip(("x", "y"), rows, strict=True)))
    assert linear_form(model) is None
