"""Soundness of the graph enclosure of the step map (design §7): for boxes of ``z = (x, u,
d)`` (also straddling the extrema of sin and cos) and parameter cells, every sampled ``z`` in
a box satisfies ``f(z) ∈ value + J (z − centre)``, and every pair ``z, z'`` satisfies
``f(z') − f(z) ∈ J (z' − z)`` (the Jacobian holds the mean-value slopes).

The true ``f(z)`` is computed in arb ball arithmetic (python-flint, 128 bits) by an evaluator
written here, independent of the code under test; the containment is decided in arb too,
so float rounding can neither hide nor fake a violation. A plant with a dropped term must
violate it (the test can fail).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import EnclosureError, GraphEnclosure, LPVModel, ModelError, StepMap
from ftceval.model.lpv import MatrixStep
from ftceval.model.plant import linear_rows

from .strategies import (
    Plant,
    at_most,
    dynamics_model,
    dynamics_plants,
    lpv_model,
    soundness_plants,
    zero_order_hold_model,
)

flint = pytest.importorskip("flint")
flint.ctx.prec = 128
arb = flint.arb

PLANTS = soundness_plants()
GRAPH_PLANTS = {**PLANTS, **dynamics_plants()}
Env = Mapping[str, Any]


# ---------------------------------------------------------------- an independent evaluator
def _arb_min(a: Any, b: Any) -> Any:
    return a.min(b)


def _arb_max(a: Any, b: Any) -> Any:
    return a.max(b)


ARB_FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sin": lambda a: a.sin(),
    "cos": lambda a: a.cos(),
    "tan": lambda a: a.tan(),
    "exp": lambda a: a.exp(),
    "log": lambda a: a.log(),
    "sqrt": lambda a: a.sqrt(),
    "abs": abs,
    "tanh": lambda a: a.tanh(),
    "sinc": lambda a: a.sinc(),
    "min": _arb_min,
    "max": _arb_max,
}


def arb_value(node: ast.expr, env: Env) -> Any:
    """The value of a tree in arb arithmetic; numbers and names are floats, taken exactly."""
    if isinstance(node, ast.Constant):
        return arb(float(node.value))  # type: ignore[arg-type]
    if isinstance(node, ast.Name):
        return env[node.id] if node.id in env else arb({"pi": math.pi, "e": math.e}[node.id])
    if isinstance(node, ast.UnaryOp):
        inner = arb_value(node.operand, env)
        return -inner if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp):
        left = arb_value(node.left, env)
        if isinstance(node.op, ast.Pow):
            exponent = float(ast.literal_eval(node.right))
            return left ** int(exponent) if exponent.is_integer() else left ** arb(exponent)
        right = arb_value(node.right, env)
        operations = {ast.Add: left.__add__, ast.Sub: left.__sub__, ast.Mult: left.__mul__}
        return operations.get(type(node.op), left.__truediv__)(right)
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    return ARB_FUNCTIONS[node.func.id](*(arb_value(a, env) for a in node.args))


def _ball(value: Any) -> Any:
    return value if isinstance(value, arb) else arb(float(value))


def arb_step(step: StepMap, z: Any, rho: Mapping[str, float]) -> list[Any]:
    """``f(z)`` of the step map in arb (``z`` floats or arb balls), the definitions
    evaluated in order."""
    env: dict[str, Any] = {k: arb(float(v)) for k, v in step.constants.items()}
    env.update({k: arb(float(v)) for k, v in rho.items()})
    env.update({name: _ball(v) for name, v in zip(step.variables, z, strict=True)})
    for name, expression in step.definitions:
        env[name] = arb_value(expression._tree, env)
    return [arb_value(row, env) for row in step.rows]


def _product_bounds(lo: float, hi: float, factor: Any) -> tuple[Any, Any]:
    """Bounds of ``[lo, hi] * factor`` (factor an arb ball) in arb."""
    products = [arb(lo) * factor, arb(hi) * factor]
    return products[0].min(products[1]), products[0].max(products[1])


def encloses_point(graph: GraphEnclosure, k: int, z: np.ndarray, value: list[Any]) -> bool:
    """Whether every ``value[i]`` lies in ``[value_k] + [J_k] (z − centre_k)``: False only
    when arb proves a ball outside (a ball of radius ~1e-37 straddling a bound is far below
    what a float enclosure can get wrong, and equal points give such balls)."""
    offset = [arb(float(a)) - arb(float(c)) for a, c in zip(z, graph.centre[k], strict=True)]
    for i, true in enumerate(value):
        low, high = arb(float(graph.value_lo[k, i])), arb(float(graph.value_hi[k, i]))
        for j, step in enumerate(offset):
            lo, hi = _product_bounds(graph.jacobian_lo[k, i, j], graph.jacobian_hi[k, i, j], step)
            low, high = low + lo, high + hi
        if true < low or true > high:
            return False
    return True


def encloses_slope(
    graph: GraphEnclosure, k: int, z: np.ndarray, z2: np.ndarray, values: tuple[list[Any], ...]
) -> bool:
    """Whether ``f(z2) − f(z) ∈ [J_k] (z2 − z)`` for every row (arb)."""
    steps = [arb(float(b)) - arb(float(a)) for a, b in zip(z, z2, strict=True)]
    for i, (first, second) in enumerate(zip(*values, strict=True)):
        low = high = arb(0)
        for j, step in enumerate(steps):
            lo, hi = _product_bounds(graph.jacobian_lo[k, i, j], graph.jacobian_hi[k, i, j], step)
            low, high = low + lo, high + hi
        difference = second - first
        if difference < low or difference > high:
            return False
    return True


# ---------------------------------------------------------------- boxes and samples
def _plant_box(plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    parts = (plant.states, plant.inputs, plant.disturbances)
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def draw_boxes(
    plant: Plant, count: int, seed: int, critical: bool
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` sub-boxes of X x U x D; with ``critical``, each coordinate is centred on a
    multiple of pi/2 inside the box where one exists (the extrema of sin and cos)."""
    rng = np.random.default_rng(seed)
    lo, hi = _plant_box(plant)
    width = hi - lo
    centres = rng.uniform(lo, hi, size=(count, lo.size))
    if critical:
        multiples = np.round(centres / (np.pi / 2)) * (np.pi / 2)
        centres = np.where((multiples >= lo) & (multiples <= hi), multiples, centres)
    radii = width * rng.choice([0.0, 1e-9, 1e-3, 0.05, 0.3], size=(count, lo.size))
    return np.maximum(centres - radii, lo), np.minimum(centres + radii, hi)


def sample_box(lower: np.ndarray, upper: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Corners (random signs) and uniform points of one box."""
    rng = np.random.default_rng(seed)
    corners = np.where(rng.random((count, lower.size)) < 0.5, lower, upper)
    return np.concatenate([corners, rng.uniform(lower, upper, size=(count, lower.size))])


def cell_and_rho(plant: Plant, seed: int) -> tuple[dict[str, tuple[float, float]], dict]:
    """A parameter cell of the plant and a parameter value in it (its ends included)."""
    rng = np.random.default_rng(seed)
    cells = plant.cells
    cell = cells[int(rng.integers(len(cells)))]
    rho = {k: float(rng.choice([lo, hi, rng.uniform(lo, hi)])) for k, (lo, hi) in cell.items()}
    return cell, rho


def check_plant(
    step: StepMap,
    graph: GraphEnclosure,
    lower: np.ndarray,
    upper: np.ndarray,
    rho: dict,
    seed: int,
) -> None:
    """Every sampled point and pair of each box satisfies the enclosure."""
    for k in range(graph.count):
        points = sample_box(lower[k], upper[k], 3, seed + k)
        values = [arb_step(step, z, rho) for z in points]
        for z, value in zip(points, values, strict=True):
            assert encloses_point(graph, k, z, value), (k, z)
        for a in range(0, len(points) - 1, 2):
            pair = (values[a], values[a + 1])
            assert encloses_slope(graph, k, points[a], points[a + 1], pair), (k, a)


# ---------------------------------------------------------------- the properties
@pytest.mark.parametrize("name", sorted(GRAPH_PLANTS))
@at_most(25)
@given(seed=st.integers(0, 10**6), critical=st.booleans())
def test_graph_enclosure_contains_every_sampled_point_and_mean_value_slope(
    name: str, seed: int, critical: bool
) -> None:
    """Over the LPV plants and the plants written as ``dynamics``."""
    plant = GRAPH_PLANTS[name]
    lower, upper = draw_boxes(plant, 4, seed, critical)
    cell, rho = cell_and_rho(plant, seed)
    graph = plant.model.graph_enclosure(lower, upper, cell)
    check_plant(plant.model.step_map, graph, lower, upper, rho, seed)


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_graph_enclosure_of_a_batch_equals_the_enclosures_one_by_one(name: str) -> None:
    plant = PLANTS[name]
    lower, upper = draw_boxes(plant, 5, 7, critical=True)
    cell = plant.cells[0]
    batch = plant.model.graph_enclosure(lower, upper, cell)
    for k in range(5):
        one = plant.model.graph_enclosure(lower[k : k + 1], upper[k : k + 1], cell)
        for field in ("centre", "value_lo", "value_hi", "jacobian_lo", "jacobian_hi"):
            assert np.array_equal(getattr(one, field)[0], getattr(batch, field)[k]), field


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_float_step_and_jacobians_match_the_exact_map_and_the_enclosure(name: str) -> None:
    """``step_batch`` is ``f`` up to rounding; ``jacobians_at`` lies in a point box's
    Jacobian enclosure up to rounding (search aids, no guarantee claimed)."""
    plant = PLANTS[name]
    model = plant.model
    lower, upper = draw_boxes(plant, 6, 11, critical=False)
    points = (lower + upper) / 2
    n, m = model.n_states, model.n_inputs
    cell = plant.cells[0]
    rho = {k: lo for k, (lo, _) in cell.items()}
    x, u, d = points[:, :n], points[:, n : n + m], points[:, n + m :]
    values = model.step_batch(rho, x, u, d)
    jx, ju = model.jacobians_at(rho, x, u, d)
    point_cell = {k: (v, v) for k, v in rho.items()}
    graph = model.graph_enclosure(points, points, point_cell)
    for k, z in enumerate(points):
        exact = [float(v.mid()) for v in arb_step(model.step_map, z, rho)]
        np.testing.assert_allclose(values[k], exact, rtol=1e-12, atol=1e-12)
    jacobian = np.concatenate([jx, ju], axis=2)
    tol = 1e-12 * (1 + np.abs(jacobian))
    assert np.all(graph.jacobian_lo[:, :, : n + m] - tol <= jacobian)
    assert np.all(jacobian <= graph.jacobian_hi[:, :, : n + m] + tol)


def test_the_check_fails_for_an_enclosure_with_a_dropped_term() -> None:
    """The planted bug: the robot without ``Ts*cos(eth)*vr`` in its first row. Its
    enclosure must be caught by the same check on the true plant's points."""
    plant = PLANTS["robot"]
    dropped = lpv_model(
        ("ex", "ey", "eth"),
        [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        [[-0.1, "0.1*ey"], [0, "-0.1*ex"], [0, 0.1]],
        [[0, 0], ["0.1*sin(eth)", 0], [0, -0.1]],
    )
    lower, upper = draw_boxes(plant, 4, 3, critical=True)
    graph = dropped.graph_enclosure(lower, upper, {})
    with pytest.raises(AssertionError):
        check_plant(plant.model.step_map, graph, lower, upper, {}, 3)


def test_structure_of_the_robot_is_read_from_its_expressions() -> None:
    model = PLANTS["robot"].model
    structure = model.structure
    # columns: ex ey eth u0 u1 d0 d1; f_0 = ex - 0.1 u0 + 0.1 ey u1 + 0.1 cos(eth) d0
    assert structure.depends[0].tolist() == [True, True, True, True, True, True, False]
    assert structure.affine[0].tolist() == [True, True, False, True, True, True, True]
    assert structure.constant[0].tolist() == [True, False, False, True, False, False, True]
    assert structure.constant[2].all()  # f_2 = eth + 0.1 u1 - 0.1 d1 is linear


def test_graph_enclosure_is_cached_and_read_only() -> None:
    model = PLANTS["state_dependent_a"].model
    lower, upper = draw_boxes(PLANTS["state_dependent_a"], 2, 5, critical=False)
    first = model.graph_enclosure(lower, upper, {})
    assert model.graph_enclosure(lower.copy(), upper.copy(), {}) is first
    assert not first.jacobian_lo.flags.writeable


def test_linear_rows_write_a_unit_entry_as_the_name_itself() -> None:
    rows = linear_rows(("x",), [(("x",), [[1.0]]), (("u",), [[-1.0]])], None)
    assert ast.unparse(rows[0]) == "x + -u"


def test_a_zero_order_hold_model_has_no_graph_enclosure() -> None:
    continuous = LPVModel.from_matrices(np.eye(1), np.ones((1, 1)))
    zoh = replace(continuous, time="continuous", discretization="zoh")
    with pytest.raises(ModelError):
        zoh.graph_enclosure(np.zeros((1, 2)), np.ones((1, 2)), {})
    jx, ju = zoh.jacobians_at({}, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 0)))
    assert jx[0, 0, 0] == pytest.approx(math.e) and ju[0, 0, 0] == pytest.approx(math.e - 1)


def test_graph_enclosure_cache_stays_within_its_memory_cap(monkeypatch: pytest.MonkeyPatch) -> None:
    """The cache drops its oldest entries past ``CACHE_BYTES`` (a long run over many boxes
    keeps a fixed memory), and a dropped box is enclosed again to the same result."""
    import ftceval.model.plant as plant

    monkeypatch.setattr(plant, "CACHE_BYTES", 20_000)
    model = replace(PLANTS["state_dependent_a"].model)
    step_map = model.step_map
    first = None
    for seed in range(40):
        lower, upper = draw_boxes(PLANTS["state_dependent_a"], seed, 5, critical=False)
        out = model.graph_enclosure(lower, upper, {})
        first = first or (lower, upper, out)
        assert 0 < step_map._cache.bytes <= 20_000
        assert step_map._cache.bytes == sum(
            plant._size(k, v) for k, v in step_map._cache.entries.items()
        )
    again = model.graph_enclosure(first[0], first[1], {})
    assert again is not first[2]  # dropped, enclosed anew
    np.testing.assert_array_equal(again.jacobian_hi, first[2].jacobian_hi)


def test_the_matrix_step_of_a_zero_order_hold_model_is_its_discrete_matrices() -> None:
    """:class:`~ftceval.model.lpv.MatrixStep` under zero-order hold (no step map): the step
    is ``A x + B u + Bd d`` of the discrete matrices, ``df/dz = [A, B, Bd]``, dense, and
    constant only when no parameter schedules the matrices."""
    model = zero_order_hold_model()
    assert isinstance(model.float_step, MatrixStep)
    rng = np.random.default_rng(0)
    x, u, d = rng.normal(size=(4, 1)), rng.normal(size=(4, 1)), np.zeros((4, 0))
    params = {"rho": np.linspace(0.0, 1.0, 4)}
    a, b, bd = model.discrete_matrices(params, None, 4)
    expected = np.einsum("kij,kj->ki", a, x) + np.einsum("kij,kj->ki", b, u)
    expected += np.einsum("kij,kj->ki", bd, d)
    np.testing.assert_allclose(model.step_batch(params, x, u, d), expected, rtol=1e-14)
    jx, ju = model.jacobians_at(params, x, u, d)
    np.testing.assert_array_equal(jx, a)
    np.testing.assert_array_equal(ju, b)
    value, jacobian_x, _ = model.linearised_point({"rho": 0.5}, x[0], u[0], d[0])
    np.testing.assert_array_equal(value, model.step(x[0], u[0], d[0], {"rho": 0.5}))
    np.testing.assert_array_equal(jacobian_x, model.discrete_matrices({"rho": 0.5})[0][0])
    structure = model.structure
    assert structure.depends.all() and structure.affine.all() and not structure.constant.any()
    lti = replace(LPVModel.from_matrices(np.eye(2), np.ones((2, 1))), time="continuous")
    assert replace(lti, discretization="zoh").structure.constant.all()


@pytest.mark.parametrize("name", sorted(GRAPH_PLANTS))
def test_linearised_path_is_the_float_step_and_jacobian_at_every_point(name: str) -> None:
    """:meth:`StepMap.linearised_path` (Python floats, one call for a whole rollout) walks
    the float step: every state is ``f`` of the previous one and every Jacobian ``df/dz``
    there, to a few ulps of the numpy evaluation (``math`` may differ in the last ulp)."""
    plant = GRAPH_PLANTS[name]
    model, cell = plant.model, plant.cells[0]
    params = {k: lo for k, (lo, _) in cell.items()}
    rng = np.random.default_rng(7)
    x0 = rng.uniform(*plant.states) * 0.5
    inputs = rng.uniform(*plant.inputs, size=(6, model.n_inputs))
    d = (plant.disturbances[0] + plant.disturbances[1]) / 2
    states, jacobians = model.step_map.linearised_path(params, x0, inputs, d)
    assert states.shape == (7, model.n_states)
    width = model.n_states + model.n_inputs + model.n_disturbances
    assert jacobians.shape == (6, model.n_states, width)
    np.testing.assert_array_equal(states[0], x0)
    for j, u in enumerate(inputs):
        step = model.step_map.values(params, states[j][None], u[None], d[None])[0]
        slope = model.step_map.jacobians(params, states[j][None], u[None], d[None])[0]
        np.testing.assert_allclose(states[j + 1], step, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(jacobians[j], slope, rtol=1e-12, atol=1e-14)
    one_value, one_jacobian = model.step_map.linearised_point(params, x0, inputs[0], d)
    np.testing.assert_array_equal(one_value, states[1])
    np.testing.assert_array_equal(one_jacobian, jacobians[0])


def test_linearised_path_goes_on_from_a_step_outside_the_domain() -> None:
    """A step whose point is outside an operation's domain (``log`` of a negative number)
    gives NaN for that step; the next step is evaluated from those values, as the numpy
    evaluation would (a constant Jacobian entry stays finite)."""
    model = dynamics_model({"x": "log(x) + u", "y": "y + 0.5*u"})
    states, jacobians = model.step_map.linearised_path(
        {}, np.array([-1.0, 0.0]), np.ones((2, 1)), np.zeros(0)
    )
    assert np.isnan(states[1]).all() and np.isnan(states[2]).all()
    assert np.isnan(jacobians[0]).all()  # the whole step: one Python evaluation failed
    assert jacobians[1][1, 2] == 0.5  # from NaN states: the constant entry is still 0.5


@pytest.mark.parametrize("name", sorted(GRAPH_PLANTS))
@pytest.mark.parametrize("separately", [False, True], ids=["one_run", "fallback"])
def test_graph_enclosure_is_the_jacobian_over_the_box_and_the_rows_at_the_centre(
    name: str, separately: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The graph enclosure's one program run over centres and boxes stacked (and its
    fallback, each part on its own, where that run raises) gives bit for bit the interval
    Jacobian over each box and the interval rows at its centre, each from its own program."""
    plant = GRAPH_PLANTS[name]
    step = replace(plant.model.step_map)  # a fresh cache
    if separately:

        def fail(*args: Any) -> None:
            raise EnclosureError("the rows over a box")

        monkeypatch.setattr(StepMap, "_graph_parts", fail)
    lower, upper = draw_boxes(plant, 5, 3, critical=True)
    cell = plant.cells[-1]
    graph = step.graph_enclosure(lower, upper, cell, remember=False)
    jacobian_lo, jacobian_hi = step.jacobian_enclosure(lower, upper, cell, remember=False)
    value_lo, value_hi = step.range_enclosure(graph.centre, graph.centre, cell)
    np.testing.assert_array_equal(graph.jacobian_lo, jacobian_lo)
    np.testing.assert_array_equal(graph.jacobian_hi, jacobian_hi)
    np.testing.assert_array_equal(graph.value_lo, value_lo)
    np.testing.assert_array_equal(graph.value_hi, value_hi)
    np.testing.assert_array_equal(graph.centre, np.clip((lower + upper) / 2, lower, upper))
