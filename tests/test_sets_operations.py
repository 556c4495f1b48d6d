"""Soundness of every over-approximation in ``ftceval.sets``: sampled members of the true set
must lie in the computed set (certified membership, never ``outside``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.sets import IntervalMatrix, Zonotope

from .strategies import interval_matrices, sample_points, zonotope_pairs, zonotopes


@st.composite
def zonotope_and_interval_matrix(draw: st.DrawFn) -> tuple[Zonotope, IntervalMatrix]:
    z = draw(zonotopes())
    rows = draw(st.integers(1, 4))
    return z, draw(interval_matrices(rows, z.dim))


@given(zonotope_and_interval_matrix(), st.integers(0, 10**6))
def test_interval_map_contains_every_member_product(
    pair: tuple[Zonotope, IntervalMatrix], seed: int
) -> None:
    z, m = pair
    image = m @ z
    rng = np.random.default_rng(seed)
    for x in sample_points(z, 8, seed):
        for _ in range(3):
            sample = rng.uniform(m.lower, m.upper)
            corner = np.where(rng.random(m.shape) < 0.5, m.lower, m.upper)
            for matrix in (sample, corner):
                assert image.membership(matrix @ x).status != "outside"


def test_interval_map_is_exact_for_a_point_matrix() -> None:
    z = Zonotope([1.0, 2.0], [[1.0, 0.5], [0.0, 1.0]])
    m = np.array([[2.0, 1.0], [0.0, 1.0]])
    image = IntervalMatrix(m) @ z
    np.testing.assert_allclose(image.center, m @ z.center)
    np.testing.assert_allclose(image.generators, m @ z.generators)


def test_interval_matrix_validation_and_from_samples() -> None:
    with pytest.raises(ValueError, match="exceeds"):
        IntervalMatrix([[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="finite"):
        IntervalMatrix([[float("nan")]], [[0.0]])
    stack = np.array([[[1.0, -1.0]], [[3.0, 2.0]], [[2.0, 0.0]]])
    im = IntervalMatrix.from_samples(stack)
    np.testing.assert_allclose(im.lower, [[1.0, -1.0]])
    np.testing.assert_allclose(im.upper, [[3.0, 2.0]])
    np.testing.assert_allclose(im.mid, [[2.0, 0.5]])
    np.testing.assert_allclose(im.rad, [[1.0, 1.5]])
    assert all(im.contains_matrix(m) for m in stack)


@given(zonotopes(max_generators=12), st.sampled_from(["girard", "combastel"]), st.integers(1, 3))
def test_reduction_caps_generators_and_contains_the_original(
    z: Zonotope, method: str, order: int
) -> None:
    reduced = z.reduce(order, method)  # type: ignore[arg-type]
    assert reduced.n_generators <= order * z.dim
    answer = reduced.contains(z)
    assert answer.status != "not_contained", answer
    # known incompleteness: for generators of about 1e-9 the certificate LP stops at the
    # solver tolerance and the answer is "unknown" (never a wrong "not_contained")
    if np.max(np.abs(z.generators), initial=0.0) >= 1e-6:
        assert answer.status == "contained", answer
    if z.dim == 2:
        for v in z.vertices_2d():
            assert reduced.membership(v).status != "outside"


def test_reduction_rejects_bad_order_and_method() -> None:
    z = Zonotope([0.0], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError):
        z.reduce(0.5)
    with pytest.raises(ValueError):
        z.reduce(1, "nope")  # type: ignore[arg-type]
    assert z.reduce(1).n_generators == 1


@given(zonotope_pairs(), st.integers(0, 10**6))
def test_intersection_contains_every_common_member(
    pair: tuple[Zonotope, Zonotope], seed: int
) -> None:
    a, b = pair
    b = b + (a.center - b.center) * 0.7  # bring them close so that they overlap often
    result = a.intersect(b)
    # points certified inside both with a margin: a sampled corner c + G sign(xi) is off by
    # the rounding of c + G xi (relative 1e-8 for a generator of 3e-9 at c = 0.3), so only
    # points clear of both boundaries are members for certain

    def strictly_inside(z: Zonotope, p: np.ndarray) -> bool:
        return z.membership(p).norm_upper <= 1 - 1e-7

    points = [*sample_points(a, 30, seed), *sample_points(b, 30, seed + 1)]
    common = [p for p in points if strictly_inside(a, p) and strictly_inside(b, p)]
    for p in common:
        assert result.membership(p).status != "outside"


@given(zonotopes(max_generators=5), st.integers(0, 10**6))
def test_box_intersection_contains_every_member_in_the_box(z: Zonotope, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo, hi = z.interval_hull()
    cut_lo = lo + (hi - lo) * rng.uniform(0.0, 0.6, z.dim)
    cut_hi = hi - (hi - lo) * rng.uniform(0.0, 0.3, z.dim)
    result = z.intersect_bounds(cut_lo, cut_hi)
    for p in sample_points(z, 60, seed):
        if np.all(p >= cut_lo) and np.all(p <= cut_hi):
            assert result.membership(p).status != "outside"
    assert result.frobenius_radius() <= z.frobenius_radius() + 1e-12


def test_box_intersection_shrinks_and_accepts_infinite_sides() -> None:
    z = Zonotope([0.0, 0.0], [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    cut = z.intersect_bounds([-1.0, -np.inf], [1.0, np.inf])
    lo, hi = cut.interval_hull()
    assert hi[0] < 2.0 and lo[0] > -2.0  # the strip cut x (it may not clip it exactly)
    assert cut.frobenius_radius() < z.frobenius_radius()
    assert z.intersect_bounds([-np.inf, -np.inf], [np.inf, np.inf]) is z
