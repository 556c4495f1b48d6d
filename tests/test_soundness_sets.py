"""Golden values for what sampled soundness cannot pin: which generators an order
reduction keeps (both choices are sound; only one is Girard's or Combastel's), and exact
support values, hulls and memberships of small sets computed by hand.

The reduction fixture is CORA's ``unitTests/contSet/zonotope/testLong_zonotope_reduce.m``
(TUMcps/CORA): the zonotope and the published results rounded to 3 decimals, compared as
CORA's ``compareMatrices`` does (the same columns in any order).
"""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.sets import IntervalMatrix, Zonotope, point_membership, reduce_order

CORA_CENTER = [-1.3, 2.9, 4 - 2, 3.2]
# fmt: off
CORA_GENERATORS = [
    [0.243, 0.319, 0.022, -0.276, 0.088, -0.019, -0.223, 0.335, -0.517, -0.521, -0.104, 0.659,
     -0.369, -0.051, -0.746, 0.093, -0.247, 0.119, 0.206, -0.030],
    [-0.436, 0.675, -0.060, -0.209, -0.204, -0.045, -0.008, 0.340, -0.474, 0.252, 0.003, 0.037,
     0.817, 0.235, 0.256, 0.019, 0.214, -0.646, 0.739, -0.693],
    [0.259, 0.474, 0.067, -0.760, 0.370, 0.060, -0.042, -0.265, -0.003, -0.153, 0.053, -0.637,
     -0.214, -0.202, -0.093, 0.013, 0.256, -0.636, -0.191, -0.157],
    [0.589, -0.198, -0.087, 0.371, -0.462, 0.059, 0.162, 0.024, 0.652, 0.757, 0.105, -0.317,
     0.260, -0.370, -0.103, 0.104, -0.075, 0.058, 0.054, -0.644],
]
BOX_OF_ALL = [
    [-1.300, 5.187, 0.000, 0.000, 0.000],
    [2.900, 0.000, 6.362, 0.000, 0.000],
    [2.000, 0.000, 0.000, 4.905, 0.000],
    [3.200, 0.000, 0.000, 0.000, 5.451],
]
CORA_EXPECTED = {
    ("girard", 1): BOX_OF_ALL,
    ("combastel", 1): BOX_OF_ALL,
    ("girard", 3): [
        [-1.300, -0.030, -0.369, -0.276, -0.521, 0.243, 0.319,
         0.659, -0.517, 2.253, 0.000, 0.000, 0.000],
        [2.900, -0.693, 0.817, -0.209, 0.252, -0.436, 0.675,
         0.037, -0.474, 0.000, 2.769, 0.000, 0.000],
        [2.000, -0.157, -0.214, -0.760, -0.153, 0.259, 0.474,
         -0.637, -0.003, 0.000, 0.000, 2.248, 0.000],
        [3.200, -0.644, 0.260, 0.371, 0.757, 0.589, -0.198,
         -0.317, 0.652, 0.000, 0.000, 0.000, 1.663],
    ],
    ("combastel", 3): [
        [-1.300, 0.319, -0.276, 0.119, -0.369, -0.517, -0.030,
         -0.521, 0.659, 2.377, 0.000, 0.000, 0.000],
        [2.900, 0.675, -0.209, -0.646, 0.817, -0.474, -0.693,
         0.252, 0.037, 0.000, 2.559, 0.000, 0.000],
        [2.000, 0.474, -0.760, -0.636, -0.214, -0.003, -0.157,
         -0.153, -0.637, 0.000, 0.000, 1.871, 0.000],
        [3.200, -0.198, 0.371, 0.058, 0.260, 0.652, -0.644,
         0.757, -0.317, 0.000, 0.000, 0.000, 2.194],
    ],
}
# fmt: on


def _same_columns(actual: np.ndarray, expected: np.ndarray, tol: float = 1.5e-3) -> bool:
    """CORA's ``compareMatrices``: every column of each matrix is a column of the other
    (up to ``tol``, the published values are rounded to 3 decimals)."""
    if actual.shape != expected.shape:
        return False

    def covered(a: np.ndarray, b: np.ndarray) -> bool:
        return all(np.min(np.max(np.abs(b - col[:, None]), axis=0)) <= tol for col in a.T)

    return covered(actual, expected) and covered(expected, actual)


@pytest.mark.parametrize(("method", "order"), sorted(CORA_EXPECTED))
def test_reduction_matches_cora_published_matrices(method: str, order: int) -> None:
    z = Zonotope(CORA_CENTER, CORA_GENERATORS)
    reduced = reduce_order(z, order, method)  # type: ignore[arg-type]
    np.testing.assert_allclose(reduced.center, CORA_CENTER)
    actual = np.hstack([reduced.center[:, None], reduced.generators])
    expected = np.array(CORA_EXPECTED[(method, order)])
    # the centre column first, then the generators as a set
    assert _same_columns(actual[:, 1:], expected[:, 1:]), np.round(actual, 3)


def test_girard_boxes_the_generators_closest_to_the_axes() -> None:
    # scores ||g||_1 - ||g||_inf: (2, 0) -> 0, (1, 1) -> 1, (1, 0.5) -> 0.5, (0, 3) -> 0; order
    # 1.5 in 2-D keeps 3 - 2 = 1 generator, (1, 1), and boxes the rest: (2+1+0, 0+0.5+3)
    z = Zonotope([0.0, 0.0], [[2.0, 1.0, 1.0, 0.0], [0.0, 1.0, 0.5, 3.0]])
    reduced = reduce_order(z, 1.5, "girard")
    np.testing.assert_allclose(reduced.generators, [[1.0, 3.0, 0.0], [1.0, 0.0, 3.5]])
    # Combastel keeps the longest, (0, 3), and boxes (2, 0), (1, 1), (1, 0.5): (4, 1.5)
    combastel = reduce_order(z, 1.5, "combastel")
    np.testing.assert_allclose(combastel.generators, [[0.0, 4.0, 0.0], [3.0, 0.0, 1.5]])


HEXAGON = Zonotope([1.0, 2.0], [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])


@pytest.mark.parametrize(
    ("direction", "value"),
    [
        ([1.0, 0.0], 1.0 + 1.0 + 0.0 + 1.0),
        ([0.0, 1.0], 2.0 + 0.0 + 1.0 + 1.0),
        ([1.0, 1.0], 3.0 + 1.0 + 1.0 + 2.0),
        ([1.0, -1.0], -1.0 + 1.0 + 1.0 + 0.0),
        ([-2.0, 0.5], -1.0 + 2.0 + 0.5 + 1.5),
    ],
)
def test_support_of_a_hexagon_equals_the_hand_computed_value(
    direction: list[float], value: float
) -> None:
    # h(d) = d'c + sum_i |d'g_i|
    assert HEXAGON.support(direction) == pytest.approx(value, abs=1e-15)


def test_hull_vertices_and_boundary_membership_of_a_hexagon() -> None:
    lo, hi = HEXAGON.interval_hull()
    np.testing.assert_array_equal(lo, [-1.0, 0.0])
    np.testing.assert_array_equal(hi, [3.0, 4.0])
    vertices = {tuple(v) for v in np.round(HEXAGON.vertices_2d(), 12)}
    assert vertices == {(-1.0, 0.0), (1.0, 0.0), (3.0, 2.0), (3.0, 4.0), (1.0, 4.0), (-1.0, 2.0)}
    assert HEXAGON.area() == pytest.approx(12.0)  # 4 * (1 + 1 + 1)
    for v in vertices:  # vertices are inside (norm exactly 1), a step outward is outside
        assert point_membership(HEXAGON, v).status == "inside"
        outward = np.array(v) + 1e-6 * (np.array(v) - HEXAGON.center)
        assert point_membership(HEXAGON, outward).status == "outside"
    # the edge midpoint between (1, 0) and (3, 2): inside at norm 1; (2, 0.9) is outside
    assert point_membership(HEXAGON, [2.0, 1.0]).status == "inside"
    assert point_membership(HEXAGON, [2.0, 0.9]).status == "outside"


def test_contains_matrix_is_the_elementwise_bound_check_with_tolerance() -> None:
    # the oracle of the matrix soundness tests: it must be able to say no
    m = IntervalMatrix([[0.0, 1.0]], [[1.0, 2.0]])
    assert m.contains_matrix([[0.5, 1.5]]) and m.contains_matrix([[0.0, 2.0]])
    assert not m.contains_matrix([[1.5, 1.5]])
    assert not m.contains_matrix([[0.5, 2.5]])
    assert not m.contains_matrix([[-0.1, 2.1]])
    assert not m.contains_matrix([[1.05, 1.5]])
    assert m.contains_matrix([[1.05, 1.5]], tol=0.1)


def test_from_samples_of_one_matrix_is_that_matrix() -> None:
    single = IntervalMatrix.from_samples([[[1.0, -2.0], [3.0, 4.0]]])
    np.testing.assert_array_equal(single.lower, [[1.0, -2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(single.upper, single.lower)


def test_negated_interval_matrix_swaps_and_negates_the_bounds() -> None:
    m = -IntervalMatrix([[1.0, -2.0]], [[3.0, 4.0]])
    np.testing.assert_array_equal(m.lower, [[-3.0, -4.0]])
    np.testing.assert_array_equal(m.upper, [[-1.0, 2.0]])


def test_reduction_defaults_to_girard_and_keeps_a_zonotope_at_the_cap() -> None:
    z = Zonotope([0.0, 0.0], [[2.0, 1.0, 1.0, 0.0], [0.0, 1.0, 0.5, 3.0]])
    default = reduce_order(z, 1.5)
    np.testing.assert_array_equal(default.generators, reduce_order(z, 1.5, "girard").generators)
    assert reduce_order(z, 2.0) is z  # 4 generators = 2 * dim: nothing to reduce
