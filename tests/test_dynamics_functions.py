"""The functions a mechanical or chemical model needs (``sinc``, ``tanh``, and the slope hulls
of ``abs``/``min``/``max``), and the graph enclosure of models written as ``dynamics``:

- each interval function contains the arb (python-flint, 128-bit) value at sampled points of
  boxes drawn where enclosures break (around 0, the extrema of sin, huge and tiny values);
- ``sinc``'s derivative enclosure contains arb's ``(x cos x - sin x) / x^2``;
- graph enclosures of dynamics models using every function contain the arb values and
  mean-value slopes (the check of tests/test_plant.py);
- a linear ``dynamics`` becomes the LTI :class:`LPVModel` of the same map.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import DynamicsModel, Interval, LPVModel, compile_expression, linear_form

from .strategies import Plant, at_most, box_samples, interval_boxes
from .test_plant import arb, check_plant, draw_boxes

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
    model = _dynamics({"x": "sinc(x)"}, states=("x",))
    jx, _ = model.jacobians_at({}, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 0)))
    assert jx[0, 0, 0] == 0.0


def _dynamics(rows: dict[str, str], states: tuple[str, ...] = ("x", "y")) -> DynamicsModel:
    names = frozenset(states) | {"u", "d"}
    return DynamicsModel(
        states=states,
        inputs=("u",),
        disturbances=("d",) if "d" in " ".join(rows.values()) else (),
        rows=tuple(compile_expression(rows[s], names) for s in states),
    )


def _plant(model: DynamicsModel, x: float, u: float) -> Plant:
    n, p = model.n_states, model.n_disturbances
    box = (np.full(n, -x), np.full(n, x))
    return Plant(model, box, (np.array([-u]), np.array([u])), (np.full(p, -0.5), np.full(p, 0.5)))  # type: ignore[arg-type]


DYNAMICS_PLANTS = {
    "pendulum_sinc": _plant(
        _dynamics({"x": "x + 0.1*y", "y": "y + 0.1*(7*x*sinc(x) - 0.2*y + u)"}), 4.0, 1.0
    ),
    "tanh_friction": _plant(
        _dynamics({"x": "x + 0.05*y", "y": "y - 0.05*(tanh(3*y) + 0.5*y*abs(y)) + 0.05*u + d"}),
        2.0,
        1.0,
    ),
    "arrhenius": _plant(
        _dynamics(
            {"x": "x + 0.02*(1 - x) - 0.02*exp(-2/(1.5 + 0.1*y))*x", "y": "y + 0.02*(u - y)"}
        ),
        1.0,
        1.0,
    ),
    "saturation": _plant(
        _dynamics(
            {
                "x": "x + 0.1*max(min(u, 0.5), -0.5) + 0.05*sqrt(1 + x**2)",
                "y": "y + 0.1*log(2 + x)*u",
            }
        ),
        1.0,
        2.0,
    ),
}


@pytest.mark.parametrize("name", sorted(DYNAMICS_PLANTS))
@at_most(25)
@given(seed=st.integers(0, 10**6), critical=st.booleans())
def test_dynamics_graph_enclosure_contains_every_sampled_point_and_slope(
    name: str, seed: int, critical: bool
) -> None:
    plant = DYNAMICS_PLANTS[name]
    lower, upper = draw_boxes(plant, 4, seed, critical)
    graph = plant.model.graph_enclosure(lower, upper, {})
    check_plant(plant.model.step_map, graph, lower, upper, {}, seed)


def test_a_linear_dynamics_becomes_the_lti_model_of_the_same_map() -> None:
    model = DynamicsModel(
        states=("x", "y"),
        inputs=("u",),
        disturbances=(),
        rows=tuple(compile_expression(t, {"x", "y", "u", "k"}) for t in ("-k*x + y", "-2*y + 3*u")),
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
    model = DynamicsModel(
        states=("x", "y"),
        inputs=("u",),
        disturbances=(),
        rows=tuple(compile_expression(t, {"x", "y", "u"}) for t in rows),
    )
    assert linear_form(model) is None
