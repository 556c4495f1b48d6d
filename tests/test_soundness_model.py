"""Sampled soundness of the model's enclosures: the interval matrix product, the
interval inverse, interval Jacobians and symbolic derivatives, the one-step enclosure
``step_enclosure`` and the witness check built on it.

Each test samples the true objects (member matrices, states, inputs, disturbances, the
parameter in its cell) and requires the enclosure to contain the true result: by exact
rational arithmetic or a relative tolerance of 1e-9 for matrices, by the certified
membership LP (never ``outside``) for sets.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from ftceval.model import Interval, LPVModel, ModelError, compile_expression
from ftceval.model.enclosures import (
    interval_backward_enclosure,
    interval_inverse,
    interval_inverse_bounds,
    interval_inverses,
    interval_matmul,
    sampled_backward_enclosure,
)
from ftceval.model.expressions import derivative
from ftceval.sets import IntervalMatrix, Zonotope, point_membership
from ftceval.viability import System, verify

from .strategies import Plant, at_most, plane_boxes, plane_samples, sample_points, soundness_plants

PLANTS = soundness_plants()
MATRIX_TOL = 1e-9


def _members(lower: np.ndarray, upper: np.ndarray, count: int, seed: int) -> list[np.ndarray]:
    """Member matrices of ``[lower, upper]``: random corners (where enclosures are tight)
    and uniform points."""
    rng = np.random.default_rng(seed)
    corners = [np.where(rng.random(lower.shape) < 0.5, lower, upper) for _ in range(count)]
    return corners + [rng.uniform(lower, upper) for _ in range(count)]


def _encloses_matrix(enclosure: IntervalMatrix, matrix: np.ndarray) -> bool:
    tol = MATRIX_TOL * (1.0 + float(np.max(np.abs(matrix))))
    return enclosure.contains_matrix(matrix, tol)


@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 3), st.integers(0, 10**6))
def test_interval_matmul_contains_the_exact_product_of_member_matrices(
    n: int, k: int, m: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-3, 4)
    left_mid, right_mid = scale * rng.standard_normal((n, k)), rng.standard_normal((k, m))
    left_rad, right_rad = np.abs(rng.standard_normal((n, k))), 0.1 * rng.random((k, m))
    left = Interval(left_mid - left_rad, left_mid + left_rad)
    right = Interval(right_mid - right_rad, right_mid + right_rad)
    product = interval_matmul(left, right)
    for a, b in zip(
        _members(left.lo, left.hi, 4, seed), _members(right.lo, right.hi, 4, seed + 1), strict=True
    ):
        for i in range(n):
            for j in range(m):
                exact = sum(Fraction(a[i, t]) * Fraction(b[t, j]) for t in range(k))
                assert Fraction(product.lo[i, j]) <= exact <= Fraction(product.hi[i, j])


@given(
    st.integers(1, 3),
    st.sampled_from([0.0, 1e-9, 1e-4, 0.02, 0.08]),
    st.integers(0, 10**6),
)
def test_interval_inverse_contains_the_inverse_of_every_member_matrix(
    n: int, radius: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    mid = np.eye(n) + 0.4 * rng.standard_normal((n, n))
    assume(np.linalg.cond(mid) < 20)
    rad = radius * (0.5 + rng.random((n, n))) * (1 + np.abs(mid))
    matrix = IntervalMatrix(mid - rad, mid + rad)
    model = LPVModel.from_matrices(np.eye(n), np.zeros((n, 1)))
    try:
        inverse = model.interval_inverse(matrix)
    except ModelError:  # the interval may contain a singular matrix: refusing is sound
        assume(False)
    for member in _members(matrix.lower, matrix.upper, 40, seed):
        assert _encloses_matrix(inverse, np.linalg.inv(member)), member


@given(
    st.integers(1, 3),
    st.integers(1, 4),
    st.sampled_from([0.0, 1e-6, 0.02, 0.08]),
    st.integers(0, 10**6),
)
def test_interval_inverses_of_a_stack_contain_the_inverse_of_every_member_matrix(
    n: int, count: int, radius: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    mids = np.eye(n) + 0.4 * rng.standard_normal((count, n, n))
    assume(all(np.linalg.cond(m) < 20 for m in mids))
    rads = radius * (0.5 + rng.random((count, n, n))) * (1 + np.abs(mids))
    try:
        inverses = interval_inverses(mids - rads, mids + rads)
    except ModelError:  # some interval may contain a singular matrix: refusing is sound
        assume(False)
    assert len(inverses) == count
    for k, inverse in enumerate(inverses):
        for member in _members(mids[k] - rads[k], mids[k] + rads[k], 20, seed + k):
            assert _encloses_matrix(inverse, np.linalg.inv(member)), (k, member)
        one = interval_inverse(IntervalMatrix(mids[k] - rads[k], mids[k] + rads[k]))
        np.testing.assert_allclose(inverse.lower, one.lower, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(inverse.upper, one.upper, rtol=1e-12, atol=1e-15)
    # the stacked bounds are the same enclosures, as arrays
    lower, upper = interval_inverse_bounds(mids - rads, mids + rads)
    np.testing.assert_array_equal(lower, np.array([i.lower for i in inverses]))
    np.testing.assert_array_equal(upper, np.array([i.upper for i in inverses]))


def test_interval_inverse_of_a_diagonal_interval_is_tight_and_sound() -> None:
    a = IntervalMatrix(np.diag([1.9, 0.45]), np.diag([2.1, 0.55]))
    inverse = LPVModel.from_matrices(np.eye(2), np.zeros((2, 1))).interval_inverse(a)
    for d0 in (1.9, 2.0, 2.1):
        for d1 in (0.45, 0.5, 0.55):
            assert _encloses_matrix(inverse, np.diag([1 / d0, 1 / d1]))
    # an enclosure, not the whole plane: off-diagonal entries stay near zero
    assert float(np.max(np.abs(inverse.upper[0, 1]))) < 0.1


DERIVATIVE_EXPRESSIONS = [
    "x*y - y**2",
    "sin(x) * cos(y)",
    "x / (y + 4)",
    "exp(0.5*x) - y**3",
    "tan(x/3)",
    "log(x + 5) / (y**2 + 1)",
    "sqrt(x + 3) * y",
    "cos(x*y) ** 2",
    "(x + 2) ** -1.5",
]


@given(
    st.sampled_from(DERIVATIVE_EXPRESSIONS),
    plane_boxes(x_starts=(-2.0, 1.5), x_width=0.5),
    st.integers(0, 10**6),
)
def test_derivative_enclosure_contains_the_complex_step_derivative(
    text: str, box: dict[str, tuple[float, float]], seed: int
) -> None:
    e = compile_expression(text, {"x", "y"})
    dx = derivative(e, "x")
    assert dx is not None
    enclosure = dx.enclose({name: Interval(*bounds) for name, bounds in box.items()})
    samples = plane_samples(box, 50, seed)
    h = 1e-30  # complex step: Im f(x + ih) / h is f'(x) to rounding, no cancellation
    exact = np.imag(e.evaluate({"x": samples["x"] + 1j * h, "y": samples["y"].astype(complex)})) / h
    tol = MATRIX_TOL * (1.0 + np.abs(exact))
    assert np.all(exact >= enclosure.lo - tol) and np.all(exact <= enclosure.hi + tol)


def _sub_box(plant: Plant, rng: np.random.Generator, fraction: float) -> tuple[np.ndarray, ...]:
    """A random box inside X whose widths are ``fraction`` of X's."""
    lo, hi = plant.states
    width = fraction * (hi - lo)
    start = lo + rng.random(lo.shape) * (hi - lo - width)
    return start, start + width


def _parameter(cell: dict[str, tuple[float, float]], rng: np.random.Generator) -> dict[str, float]:
    return {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in cell.items()}


@given(
    st.sampled_from(sorted(PLANTS)),
    st.sampled_from([0.02, 0.2, 1.0]),
    st.integers(0, 10**6),
)
def test_jacobian_enclosure_contains_the_jacobian_at_every_sampled_point(
    name: str, fraction: float, seed: int
) -> None:
    plant = PLANTS[name]
    model, rng = plant.model, np.random.default_rng(seed)
    box = _sub_box(plant, rng, fraction)
    cell = plant.cells[int(rng.integers(len(plant.cells)))]
    u_lo, u_hi = plant.inputs
    d_lo, d_hi = plant.disturbances
    enclosure = model.jacobian_enclosure(box, cell, plant.inputs, plant.disturbances)
    for _ in range(20):
        params = _parameter(cell, rng)
        x = rng.uniform(*box)
        u, d = rng.uniform(u_lo, u_hi), rng.uniform(d_lo, d_hi)
        jacobian = model.jacobian_at(params, x[None, :], u[None, :], d)[0]
        assert _encloses_matrix(enclosure, jacobian), (name, x, u, d, params)


@given(st.sampled_from(sorted(PLANTS)), st.integers(0, 10**6))
def test_jacobian_at_matches_central_differences_of_the_step(name: str, seed: int) -> None:
    plant = PLANTS[name]
    model, rng = plant.model, np.random.default_rng(seed)
    params = _parameter(plant.cells[0], rng)
    x = rng.uniform(*plant.states)
    u, d = rng.uniform(*plant.inputs), rng.uniform(*plant.disturbances)
    h = 1e-6
    columns = [
        (model.step(x + h * e, u, d, params) - model.step(x - h * e, u, d, params)) / (2 * h)
        for e in np.eye(model.n_states)
    ]
    jacobian = model.jacobian_at(params, x[None, :], u[None, :], d)[0]
    np.testing.assert_allclose(jacobian, np.array(columns).T, atol=1e-7)


@st.composite
def step_cases(
    draw: st.DrawFn,
) -> tuple[Plant, Zonotope, np.ndarray, dict[str, tuple[float, float]], int]:
    """A plant, a start set inside X (a box or a skewed zonotope), an input, a cell."""
    plant = PLANTS[draw(st.sampled_from(sorted(PLANTS)))]
    seed = draw(st.integers(0, 10**6))
    rng = np.random.default_rng(seed)
    lo, hi = _sub_box(plant, rng, draw(st.sampled_from([0.01, 0.1, 0.4])))
    centre, radius = (lo + hi) / 2, (hi - lo) / 2
    n = plant.model.n_states
    if draw(st.booleans()):
        start = Zonotope.from_bounds(lo, hi)
    else:  # skewed, still inside the box: generators scaled to the radius
        mixing = rng.standard_normal((n, n + 1))
        mixing /= np.sum(np.abs(mixing), axis=1, keepdims=True)
        start = Zonotope(centre, radius[:, None] * mixing)
    u = rng.uniform(*plant.inputs)
    cell = plant.cells[int(rng.integers(len(plant.cells)))]
    return plant, start, u, cell, seed


@at_most(30)
@given(step_cases(), st.booleans())
def test_step_enclosure_contains_every_sampled_successor(
    case: tuple[Plant, Zonotope, np.ndarray, dict[str, tuple[float, float]], int],
    disturbed: bool,
) -> None:
    plant, start, u, cell, seed = case
    rng = np.random.default_rng(seed)
    d_lo, d_hi = plant.disturbances
    if not disturbed:
        d_lo = d_hi = rng.uniform(d_lo, d_hi)
    enclosure = plant.model.step_enclosure(start, u, (d_lo, d_hi), cell)
    for x in sample_points(start, 16, seed):
        d = rng.uniform(d_lo, d_hi)
        y = plant.model.step(x, u, d, _parameter(cell, rng))
        assert point_membership(enclosure, y).status != "outside", (x, d, y)


def test_a_verified_witness_keeps_every_sampled_trajectory_in_the_target() -> None:
    # the check of `tolerant` (robot-like plant, a start box, five inputs): the target is the
    # hull of the enclosures that verify itself propagates, so verify accepts; every sampled
    # trajectory (start point and disturbances) must then end inside it
    plant = PLANTS["robot"]
    system = System(plant.model, plant.states, plant.inputs, plant.disturbances)
    start = Zonotope.from_bounds([0.5, -0.2, -0.6], [0.6, -0.1, -0.5])
    inputs = np.array([[1.0, 0.5], [1.2, -0.3], [0.8, 1.0], [1.0, 0.0], [0.5, -1.0]])
    current = start
    for u in inputs:
        current = plant.model.step_enclosure(current, u, plant.disturbances, {}).reduce(20)
    lo, hi = current.interval_hull()
    # verify pads each step by a bound on its rounding: a hair more than the float hull
    target = (lo - 1e-9 * (hi - lo), hi + 1e-9 * (hi - lo))
    assert verify(system, start, inputs, target) is not None
    rng = np.random.default_rng(7)
    for x in sample_points(start, 200, 3):
        for u in inputs:
            x = plant.model.step(x, u, rng.uniform(*plant.disturbances))
        assert np.all(x >= target[0]) and np.all(x <= target[1]), x


@at_most(20)
@given(st.sampled_from(sorted(PLANTS)), st.sampled_from([0.05, 0.5]), st.integers(0, 10**6))
def test_interval_backward_enclosure_contains_the_backward_matrices_of_every_sample(
    name: str, fraction: float, seed: int
) -> None:
    """``interval_backward_enclosure`` (Eq. (4)-(5)): for rho in the cell and x in the state
    box, ``A^-1``, ``-A^-1 B`` and ``-A^-1 Bd`` lie in the guaranteed enclosure; the sampled
    enclosure contains the samples it was built from (its corners and centres)."""
    plant = PLANTS[name]
    model = plant.model
    rng = np.random.default_rng(seed)
    lo, hi = plant.states
    centre = rng.uniform(lo, hi)
    half = fraction * (hi - lo) / 2
    box = (np.maximum(centre - half, lo), np.minimum(centre + half, hi))
    cells = plant.cells or [{}]
    for cell in cells:
        guaranteed = interval_backward_enclosure(model, cell, box)
        sampled = sampled_backward_enclosure(model, cell, box)
        assert guaranteed.guaranteed and not sampled.guaranteed
        count = 12
        params = {n: rng.uniform(a, b, count) for n, (a, b) in cell.items()}
        states = rng.uniform(box[0], box[1], (count, model.n_states))
        a, b, bd = model.discrete_matrices(params, states, count)
        centre_params = {n: (a_ + b_) / 2 for n, (a_, b_) in cell.items()}
        a0, b0, bd0 = model.discrete_matrices(centre_params, ((box[0] + box[1]) / 2)[None, :], 1)
        for i in range(count):
            a_inv = np.linalg.inv(a[i])
            assert _encloses_matrix(guaranteed.a_inv, a_inv), (name, cell, i)
            assert _encloses_matrix(guaranteed.neg_a_inv_b, -a_inv @ b[i]), (name, cell, i)
            assert _encloses_matrix(guaranteed.neg_a_inv_bd, -a_inv @ bd[i]), (name, cell, i)
        a0_inv = np.linalg.inv(a0[0])
        assert _encloses_matrix(sampled.a_inv, a0_inv)
        assert _encloses_matrix(sampled.neg_a_inv_b, -a0_inv @ b0[0])
        assert _encloses_matrix(sampled.neg_a_inv_bd, -a0_inv @ bd0[0])
