"""Tests that kill surviving mutants (make mutate) of the enclosures of
``ftceval.model.lpv`` and ``ftceval.model.enclosures``: the interval inverse, the interval
Jacobian, the one-step enclosure and the sampled backward enclosure, pinned on one-state
models whose enclosures are computed by hand (soundness tests cannot see an enclosure that
is sound but wider than its formula, nor a sampled enclosure built from the wrong samples:
it bounds the samples it took, whichever they are)."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.model import Interval, LPVModel, ModelError, Parameter
from ftceval.model.enclosures import interval_inverse, sampled_backward_enclosure
from ftceval.model.lpv import _condition_bounds
from ftceval.sets import IntervalMatrix, Zonotope

from .strategies import lpv_model

TOL = 1e-9
IDENTITY = LPVModel.from_matrices([[1.0]], [[0.0]])


def _inverse(lo: float, hi: float) -> tuple[float, float]:
    inverse = IDENTITY.interval_inverse(IntervalMatrix([[lo]], [[hi]]))
    return float(inverse.lower[0, 0]), float(inverse.upper[0, 0])


def test_interval_inverse_of_a_scalar_interval_is_the_second_order_neumann_bound() -> None:
    # [0.9, 1.1]: M = 1, Fb = q = 0.1, spread = Fb |M| + q^2 / (1 - q) |M| = 0.1 + 0.01 / 0.9
    lo, hi = _inverse(0.9, 1.1)
    assert lo == pytest.approx(1.0 - 0.1 - 0.01 / 0.9, abs=TOL) and lo <= 1 / 1.1
    assert hi == pytest.approx(1.0 + 0.1 + 0.01 / 0.9, abs=TOL) and hi >= 1 / 0.9
    # [0.5, 1.5]: q = 0.5, spread = 0.5 + 0.25 / 0.5 = 1: [0, 2], and 1 / 0.5 = 2 is inside
    lo, hi = _inverse(0.5, 1.5)
    assert lo == pytest.approx(0.0, abs=TOL) and hi == pytest.approx(2.0, abs=TOL)
    assert lo <= 0.0 and hi >= 2.0  # rounded outward
    # [2, 4]: M = 1/3, Fb = q = 1/3, spread = 1/9 + (1/9) / (2/3) / 3 = 1/6
    lo, hi = _inverse(2.0, 4.0)
    assert lo == pytest.approx(1 / 3 - 1 / 6, abs=TOL) and hi == pytest.approx(1 / 2, abs=TOL)


def test_interval_inverse_second_order_term_uses_the_infinity_norm_of_m() -> None:
    # diag([0.9, 1.1]) twice: M = I, Fb = 0.1 I, q = 0.1, ||M||_inf = 1; every entry gets
    # q^2 / (1 - q) ||M||_inf = 0.01 / 0.9 on top of (Fb |M|)_ij
    model = LPVModel.from_matrices(np.eye(2), np.zeros((2, 1)))
    inverse = model.interval_inverse(IntervalMatrix(np.diag([0.9, 0.9]), np.diag([1.1, 1.1])))
    second = 0.01 / 0.9
    np.testing.assert_allclose(inverse.upper, np.eye(2) * 1.1 + second, atol=TOL)
    np.testing.assert_allclose(inverse.lower, np.eye(2) * 0.9 - second, atol=TOL)


def test_interval_inverse_second_order_term_uses_the_row_sums_of_m() -> None:
    # M = mid^-1 = [[1, 1, 1], [0, 1, 0], [0, 0, 1]]: ||M||_inf = 3 (its row sums), while
    # its column sums are at most 2; with rad = 0.01 everywhere Fb = |M| rad, q = 0.09
    m = np.array([[1.0, 1.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    mid, rad = np.linalg.inv(m), np.full((3, 3), 0.01)
    f_bound = np.abs(m) @ rad
    q = float(np.max(f_bound.sum(axis=1)))
    spread = f_bound @ np.abs(m) + q * q / (1.0 - q) * 3.0
    inverse = interval_inverse(IntervalMatrix(mid - rad, mid + rad))
    np.testing.assert_allclose(inverse.upper, m + spread, atol=TOL)
    np.testing.assert_allclose(inverse.lower, m - spread, atol=TOL)


def test_interval_inverse_of_a_point_matrix_is_the_inverse() -> None:
    point = IntervalMatrix([[2.0, 1.0], [1.0, 3.0]])
    model = LPVModel.from_matrices(np.eye(2), np.zeros((2, 1)))
    inverse = model.interval_inverse(point)
    exact = np.array([[3.0, -1.0], [-1.0, 2.0]]) / 5
    assert np.all(inverse.lower <= exact) and np.all(inverse.upper >= exact)
    assert float(np.max(inverse.upper - inverse.lower)) < 1e-14


@pytest.mark.parametrize(
    ("lower", "upper"),
    [
        ([[-0.5]], [[1.5]]),  # contains 0: q = 2
        ([[0.0]], [[2.0]]),  # q = 1 exactly
        ([[0.0]], [[0.0]]),
        ([[1.0, 1.0], [1.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]]),  # singular midpoint
        ([[1.0, 0.0], [0.0, 1e-20]], [[1.0, 0.0], [0.0, 1e-20]]),  # beyond CONDITION_LIMIT
    ],
)
def test_interval_inverse_refuses_an_interval_that_may_be_singular(
    lower: list[list[float]], upper: list[list[float]]
) -> None:
    n = len(lower)
    model = LPVModel.from_matrices(np.eye(n), np.zeros((n, 1)))
    with pytest.raises(ModelError, match="may be singular"):
        model.interval_inverse(IntervalMatrix(lower, upper))


def test_interval_inverse_just_inside_regularity() -> None:
    # [0.01, 1.99]: q = 0.99 < 1, the inverse exists and is enclosed: 1 / 0.01 = 100
    lo, hi = _inverse(0.01, 1.99)
    assert lo <= 1 / 1.99 and hi >= 100.0
    assert hi == pytest.approx(1.0 + 0.99 + 0.99**2 / 0.01, rel=1e-9)


# f(x, u, d) = (0.5 + 0.1 x) x + x u + (1 + x) d over x in [0, 1], u = 0.5, d in [-0.1, 0.1]
QUASI = lpv_model(("x",), [["0.5 + 0.1*x"]], [["x"]], [["1 + x"]])
BOX = (np.array([0.0]), np.array([1.0]))
U = np.array([0.5])
D = (np.array([-0.1]), np.array([0.1]))


def test_jacobian_enclosure_of_a_quasi_lpv_model() -> None:
    # df/dx = 0.5 + 0.2 x + u + d over the boxes: [0.5 + 0.5 - 0.1, 0.7 + 0.5 + 0.1]
    jacobian = QUASI.jacobian_enclosure(BOX, {}, (U, U), D)
    assert float(jacobian.lower[0, 0]) == pytest.approx(0.9, abs=TOL)
    assert float(jacobian.upper[0, 0]) == pytest.approx(1.3, abs=TOL)
    # an input box widens it by its own width
    wide = QUASI.jacobian_enclosure(BOX, {}, (U - 0.5, U + 0.5), D)
    assert float(wide.lower[0, 0]) == pytest.approx(0.4, abs=TOL)
    assert float(wide.upper[0, 0]) == pytest.approx(1.8, abs=TOL)


def test_step_enclosure_of_a_quasi_lpv_model_is_the_mean_value_form() -> None:
    # f(c, d_c) = 0.275 + 0.25 at c = 0.5; J = df/dx over the box and D (the graph
    # enclosure of design §7) is [1.0, 1.2] + dBd/dx [-0.1, 0.1] = [0.9, 1.3], so
    # f(c) ± 1.3 * 0.5; the disturbance adds [Bd] [-0.1, 0.1] = [1, 2] * ±0.1 = ±0.2
    enclosure = QUASI.step_enclosure(Zonotope.from_bounds(*BOX), U, D, {})
    lo, hi = enclosure.interval_hull()
    assert float(lo[0]) == pytest.approx(0.525 - 0.65 - 0.2, abs=TOL)
    assert float(hi[0]) == pytest.approx(0.525 + 0.65 + 0.2, abs=TOL)
    fixed = QUASI.step_enclosure(Zonotope.from_bounds(*BOX), U, (D[1], D[1]), {})
    lo, hi = fixed.interval_hull()
    # d = 0.1 fixed: f(c) = 0.525 + 1.5 * 0.1, J = [1.1, 1.3] (dBd/dx d = 0.1), half-width 0.5
    assert float(lo[0]) == pytest.approx(0.675 - 0.65, abs=TOL)
    assert float(hi[0]) == pytest.approx(0.675 + 0.65, abs=TOL)


def test_step_enclosure_of_an_euler_model_scales_by_the_sample_time() -> None:
    # x+ = x + 0.1 f(x): centre 0.5 + 0.1 * 0.525, J = 1 + 0.1 [0.9, 1.3] over the box and D
    # in the step enclosure (1 + 0.1 [1.0, 1.2] with d fixed at its centre), D term 0.1 * ±0.2
    euler = lpv_model(
        ("x",), [["0.5 + 0.1*x"]], [["x"]], [["1 + x"]], time="continuous", sample_time=0.1
    )
    jacobian = euler.jacobian_enclosure(BOX, {}, (U, U), D)
    assert float(jacobian.lower[0, 0]) == pytest.approx(1.09, abs=TOL)
    assert float(jacobian.upper[0, 0]) == pytest.approx(1.13, abs=TOL)
    lo, hi = euler.step_enclosure(Zonotope.from_bounds(*BOX), U, D, {}).interval_hull()
    assert float(lo[0]) == pytest.approx(0.5525 - 0.565 - 0.02, abs=TOL)
    assert float(hi[0]) == pytest.approx(0.5525 + 0.565 + 0.02, abs=TOL)


def test_step_enclosure_of_an_lti_model_is_exact() -> None:
    # x1+ = x1 + x2 + d, x2+ = x2 + u over [0, 1]^2, u = 0.5, d in [-0.1, 0.1]
    model = LPVModel.from_matrices([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]], [[1.0], [0.0]])
    start = Zonotope.from_bounds([0.0, 0.0], [1.0, 1.0])
    enclosure = model.step_enclosure(start, U, D, {})
    lo, hi = enclosure.interval_hull()
    np.testing.assert_allclose(lo, [-0.1, 0.5], atol=TOL)
    np.testing.assert_allclose(hi, [2.1, 1.5], atol=TOL)
    # the shape is kept, not only the box: (1, -1) has support 1 + 0.1 - 0.5 (x1 - x2 = x1 + d - u)
    assert enclosure.support(np.array([1.0, -1.0])) == pytest.approx(1.1 - 0.5, abs=TOL)
    undisturbed = LPVModel.from_matrices([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]])
    lo, hi = undisturbed.step_enclosure(start, U, (np.zeros(0), np.zeros(0)), {}).interval_hull()
    np.testing.assert_allclose(lo, [0.0, 0.5], atol=TOL)
    np.testing.assert_allclose(hi, [2.0, 1.5], atol=TOL)


def test_zero_order_hold_has_no_interval_jacobian() -> None:
    zoh = LPVModel(
        states=QUASI.states,
        inputs=QUASI.inputs,
        disturbances=QUASI.disturbances,
        a=QUASI.a,
        b=QUASI.b,
        bd=QUASI.bd,
        time="continuous",
        discretization="zoh",
    )
    with pytest.raises(ModelError, match="zero-order hold"):
        zoh.jacobian_enclosure(BOX, {}, (U, U), D)
    with pytest.raises(ModelError, match="zero-order hold"):
        zoh.step_enclosure(Zonotope.from_bounds(*BOX), U, D, {})


def test_condition_bounds_of_a_stack_are_per_matrix() -> None:
    # the identity (q = 0, bound 1) next to [0.5, 1.5] I (q = 0.5): each keeps its own q
    # (the same private helper tests/test_soundness_bounds.py samples)
    lo = np.stack([np.eye(2), 0.5 * np.eye(2)])
    hi = np.stack([np.eye(2), 1.5 * np.eye(2)])
    bounds = _condition_bounds(Interval(lo, hi))
    assert bounds.shape == (2,)
    assert float(bounds[0]) == pytest.approx(1.0, abs=TOL)
    # ||A||_inf <= 1.5, ||M||_inf = 1, q = 0.5: 1.5 / 0.5
    assert float(bounds[1]) == pytest.approx(3.0, abs=TOL)


# the sampled backward enclosure: A smallest at the centre of the cell or of the state box
# and different at its two corners, so that every sample (each corner and the centre,
# design §3) shows in the enclosure
RHO = Parameter("rho", 0.0, 2.0, points=2)
# A = 1 + (rho - 1)^2 over rho in [0, 2]: 2 at both corners, 1 at the centre
BY_PARAMETER = lpv_model(("x",), [["1 + (rho - 1)**2"]], [[1.0]], parameters=(RHO,))
# A = 1 + x^2 + (x - 1)^2: 6 at x = -1, 2 at x = 0 and x = 1, 1.5 at x = 0.5, 6 at x = 2
BY_STATE = lpv_model(("x",), [["1 + x**2 + (x - 1)**2"]], [[1.0]])


def _bounds(cell: dict[str, tuple[float, float]], model: object, box: object) -> list[float]:
    enclosure = sampled_backward_enclosure(model, cell, box)  # type: ignore[arg-type]
    assert enclosure.guaranteed is False and enclosure.cell == cell
    a_inv, neg_b = enclosure.a_inv, enclosure.neg_a_inv_b
    np.testing.assert_allclose(neg_b.lower, -a_inv.upper, rtol=1e-15)  # B = 1: -A^-1 B = -A^-1
    np.testing.assert_allclose(neg_b.upper, -a_inv.lower, rtol=1e-15)
    return [float(a_inv.lower[0, 0]), float(a_inv.upper[0, 0])]


def test_sampled_enclosure_hulls_the_cell_corners_and_its_centre() -> None:
    # A^-1 = 1/2 at rho = 0 and 2, 1 at the centre rho = 1 (a wrong centre, 1/3 of the sum
    # or a corner, gives less than 1)
    assert _bounds({"rho": (0.0, 2.0)}, BY_PARAMETER, None) == pytest.approx([0.5, 1.0])


def test_sampled_enclosure_hulls_the_state_box_corners_and_its_centre() -> None:
    # state box [0, 1]: A = 2, 2 at the corners, 1.5 at the centre: A^-1 in [1/2, 2/3]
    box = (np.array([0.0]), np.array([1.0]))
    assert _bounds({}, BY_STATE, box) == pytest.approx([0.5, 2 / 3])
    # corners A = 2 and 6, centre 2: each corner counts, the lower and the upper one
    for lo, hi in [(0.0, 2.0), (-1.0, 1.0)]:
        wide = (np.array([lo]), np.array([hi]))
        assert _bounds({}, BY_STATE, wide) == pytest.approx([1 / 6, 0.5]), (lo, hi)


def test_sampled_enclosure_refuses_a_singular_sample_anywhere_in_the_cell() -> None:
    # A = rho - 1 over [0, 2]: regular at both corners (the first sample), singular at the
    # centre: a ModelError, never numpy's LinAlgError
    singular = lpv_model(("x",), [["rho - 1"]], [[1.0]], parameters=(RHO,))
    with pytest.raises(ModelError, match="singular or ill-conditioned"):
        sampled_backward_enclosure(singular, {"rho": (0.0, 2.0)}, None)


def test_backward_enclosures_are_those_of_the_cells_asked_for() -> None:
    # the model's own cell is rho in [0, 2]; asked for [0, 1], the enclosure is that cell's
    (enclosure,) = BY_PARAMETER.backward_enclosures(cells=[{"rho": (0.0, 1.0)}])
    assert enclosure.cell == {"rho": (0.0, 1.0)} and enclosure.guaranteed
