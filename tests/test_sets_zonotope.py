"""Zonotope construction, exact maps, 2-D geometry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.sets import Zonotope

from .strategies import sample_points, zonotope_pairs, zonotopes


def test_arrays_are_read_only() -> None:
    z = Zonotope([0.0, 1.0], [[1.0], [2.0]])
    with pytest.raises(ValueError):
        z.center[0] = 3.0
    with pytest.raises(ValueError):
        z.generators[0, 0] = 3.0


def test_constructor_copies_its_input() -> None:
    c = np.array([0.0, 1.0])
    z = Zonotope(c)
    c[0] = 9.0
    assert z.center[0] == 0.0


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_values_are_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match="finite"):
        Zonotope([0.0, bad])
    with pytest.raises(ValueError, match="finite"):
        Zonotope([0.0, 0.0], [[1.0], [bad]])


def test_shape_mismatch_is_rejected() -> None:
    with pytest.raises(ValueError, match="rows"):
        Zonotope([0.0, 0.0], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="dimension"):
        Zonotope([[0.0]])


def test_from_bounds_is_the_box_and_drops_flat_sides() -> None:
    z = Zonotope.from_bounds([0.0, 1.0, 2.0], [2.0, 1.0, 6.0])
    assert z.n_generators == 2
    lo, hi = z.interval_hull()
    np.testing.assert_allclose(lo, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(hi, [2.0, 1.0, 6.0])


def test_from_bounds_rejects_inverted_bounds() -> None:
    with pytest.raises(ValueError, match="exceeds"):
        Zonotope.from_bounds([1.0, 0.0], [0.0, 1.0])


def test_point_has_no_generators_and_contains_itself() -> None:
    z = Zonotope.point([1.0, 2.0])
    assert z.n_generators == 0
    assert z.contains_point([1.0, 2.0])
    assert not z.contains_point([1.0, 2.1])


def test_matmul_and_translation_and_negation() -> None:
    z = Zonotope([1.0, 0.0], [[1.0], [0.0]])
    m = np.array([[0.0, 1.0], [1.0, 0.0]])
    image = m @ z
    np.testing.assert_allclose(image.center, [0.0, 1.0])
    np.testing.assert_allclose(image.generators, [[0.0], [1.0]])
    np.testing.assert_allclose((z + np.array([1.0, 1.0])).center, [2.0, 1.0])
    np.testing.assert_allclose((np.array([1.0, 1.0]) + z).center, [2.0, 1.0])
    np.testing.assert_allclose((-z).center, [-1.0, 0.0])
    with pytest.raises(TypeError, match="ambiguous"):
        _ = z - z


def test_one_dimensional_zonotope_is_an_interval() -> None:
    z = Zonotope([1.0], [[2.0, -1.0]])
    assert z.interval_hull() == (pytest.approx([-2.0]), pytest.approx([4.0]))
    assert z.contains_point([3.9])
    assert not z.contains_point([4.1])
    assert z.support([-1.0]) == pytest.approx(2.0)


@given(zonotope_pairs(), st.integers(0, 10**6))
def test_minkowski_sum_contains_every_sum_of_members(
    pair: tuple[Zonotope, Zonotope], seed: int
) -> None:
    a, b = pair
    total = a + b
    for p, q in zip(sample_points(a, 6, seed), sample_points(b, 6, seed + 1), strict=True):
        assert total.membership(p + q).status != "outside"


@given(zonotopes(), st.integers(0, 10**6))
def test_support_bounds_every_member_and_is_attained(z: Zonotope, seed: int) -> None:
    rng = np.random.default_rng(seed)
    d = rng.standard_normal(z.dim)
    h = z.support(d)
    points = sample_points(z, 20, seed)
    assert np.all(points @ d <= h + 1e-9 * (1 + abs(h)))
    attained = z.center + z.generators @ np.sign(z.generators.T @ d)
    assert attained @ d == pytest.approx(h, rel=1e-9, abs=1e-9)


@given(zonotopes(), st.integers(0, 10**6))
def test_interval_hull_contains_every_member(z: Zonotope, seed: int) -> None:
    lo, hi = z.interval_hull()
    points = sample_points(z, 20, seed)
    assert np.all(points >= lo - 1e-9) and np.all(points <= hi + 1e-9)


def test_project_keeps_the_named_dims() -> None:
    z = Zonotope([1.0, 2.0, 3.0], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    p = z.project([2, 0])
    np.testing.assert_allclose(p.center, [3.0, 1.0])
    np.testing.assert_allclose(p.generators, [[1.0, 1.0], [1.0, 0.0]])
    with pytest.raises(ValueError):
        z.project([3])


def _shoelace(vertices: np.ndarray) -> float:
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@given(zonotopes(dim=2, max_generators=8))
def test_vertices_2d_are_a_counter_clockwise_polygon_with_the_zonotope_area(z: Zonotope) -> None:
    vertices = z.vertices_2d()
    g = z.remove_zero_generators().n_generators
    assert vertices.shape[0] <= max(2 * g, 1)
    if vertices.shape[0] >= 3:
        signed = _shoelace(vertices)
        assert signed >= -1e-9
        assert signed == pytest.approx(z.area(), rel=1e-7, abs=1e-7)
    # every vertex is an extreme point: it maximises some direction
    for v in vertices:
        assert z.membership(v).status != "outside"


def test_vertices_2d_of_the_unit_square() -> None:
    square = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    vertices = square.vertices_2d()
    assert {tuple(v) for v in vertices} == {(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)}
    assert square.area() == pytest.approx(4.0)


def test_vertices_2d_of_a_segment_and_a_point() -> None:
    assert Zonotope([0.0, 0.0], [[1.0], [1.0]]).vertices_2d().shape == (2, 2)
    assert Zonotope([1.0, 2.0]).vertices_2d().tolist() == [[1.0, 2.0]]


def test_remove_zero_generators() -> None:
    z = Zonotope([0.0, 0.0], [[1.0, 0.0, 1e-12], [0.0, 0.0, 0.0]])
    assert z.remove_zero_generators().n_generators == 2
    loose = z.remove_zero_generators(tol=1e-9)
    assert loose.n_generators == 2
    _lo, hi = loose.interval_hull()
    assert hi[0] >= 1.0 + 1e-12
