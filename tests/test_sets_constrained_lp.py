"""Certified tests on constrained zonotopes (support, interval hull, emptiness, containment),
the over-approximating reduction and the 2-D polygon, against sampled members and brute
force."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull

from ftceval.sets import ConstrainedZonotope, Zonotope, affine_certificate, polygon, polytope
from ftceval.sets.constrained_lp import dual_norm_bound, elastic_membership, emptiness

from .test_sets_constrained import FAST, assert_member, constrained_zonotopes, members


@given(constrained_zonotopes(max_rows=3), st.integers(0, 10**6))
@FAST
def test_support_bounds_every_member_and_is_attained(cz: ConstrainedZonotope, seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = members(cz, 10, seed)
    for d in rng.standard_normal((4, cz.dim)):
        answer = cz.support(d)
        scale = 1e-7 * (1 + np.max(np.abs(points)))
        assert np.max(points @ d) <= answer.upper + scale
        assert answer.lower <= answer.upper + 1e-12
        assert answer.upper - answer.lower <= scale  # tight: primal and dual agree
        assert answer.maximiser is not None
        assert_member(cz, answer.maximiser)


@given(constrained_zonotopes(max_rows=3), st.integers(0, 10**6))
@FAST
def test_interval_hull_contains_every_member_and_is_tight(
    cz: ConstrainedZonotope, seed: int
) -> None:
    lo, hi = cz.interval_hull()
    points = members(cz, 10, seed)
    tol = 1e-7 * (1 + np.max(np.abs(points)))
    assert np.all(points >= lo - tol) and np.all(points <= hi + tol)
    z_lo, z_hi = cz.zonotope_part().interval_hull()
    assert np.all(lo >= z_lo - tol) and np.all(hi <= z_hi + tol)
    for i in range(cz.dim):
        e = np.eye(cz.dim)[i]
        assert cz.support(e).lower == pytest.approx(hi[i], abs=tol)


@given(constrained_zonotopes(max_rows=3))
@FAST
def test_constructed_sets_are_certified_nonempty(cz: ConstrainedZonotope) -> None:
    answer = cz.emptiness()
    assert answer.nonempty and answer.factors is not None
    np.testing.assert_allclose(cz.A @ answer.factors, cz.b, atol=1e-7)


@given(constrained_zonotopes(), st.floats(0.05, 3.0))
@FAST
def test_shifted_beyond_the_hull_is_certified_empty(cz: ConstrainedZonotope, gap: float) -> None:
    lo, hi = cz.interval_hull()
    shift = np.zeros(cz.dim)
    shift[0] = hi[0] - lo[0] + gap
    answer = cz.intersect(cz + shift).emptiness()
    assert answer.empty and answer.direction is not None


# --------------------------------------------------------------------------- containment
@given(constrained_zonotopes(max_rows=2), st.data())
@FAST
def test_containment_answers_are_proven(cz: ConstrainedZonotope, data: st.DataObject) -> None:
    seed = data.draw(st.integers(0, 10**6))
    point = members(cz, 3, seed)[-1]
    radius = data.draw(arrays(np.float64, (cz.dim,), elements=st.floats(0.0, 1.0)))
    inner = Zonotope.from_bounds(point - radius, point + radius)
    answer = cz.contains(inner)
    corners = inner.center + np.array(
        [[s * r for s, r in zip(signs, radius, strict=True)] for signs in _signs(cz.dim)]
    )
    if answer.contained:
        for v in corners:
            assert_member(cz, v)
    elif answer.not_contained:
        assert answer.witness_point is not None
        assert cz.membership(answer.witness_point).status == "outside"
    # the exact (vertex) method never leaves a box of <= 8 generators undecided
    assert answer.status != "unknown"


def _signs(dim: int) -> list[tuple[float, ...]]:
    return list(itertools.product((-1.0, 1.0), repeat=dim))


@given(constrained_zonotopes(max_rows=2), st.floats(0.0, 0.5))
@FAST
def test_a_set_is_contained_in_itself_grown(cz: ConstrainedZonotope, grow: float) -> None:
    outer = cz + Zonotope.from_bounds(-grow * np.ones(cz.dim), grow * np.ones(cz.dim))
    certificate = affine_certificate(outer, cz)
    assert certificate is not None
    assert outer.contains(cz).contained


def test_containment_of_a_constrained_set_is_refuted_by_support() -> None:
    box = ConstrainedZonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    half = box.intersect_halfspace([1.0, 0.0], 0.0)
    assert box.contains(half).contained
    answer = half.contains(box.intersect_halfspace([0.0, 1.0], 0.0))
    assert answer.not_contained and answer.witness_point is not None
    assert half.membership(answer.witness_point).outside


# --------------------------------------------------------------------------- reduction
@given(constrained_zonotopes(max_generators=8, max_rows=4), st.data())
@FAST
def test_reduction_meets_the_caps_and_contains_the_input(
    cz: ConstrainedZonotope, data: st.DataObject
) -> None:
    rows = data.draw(st.integers(0, cz.n_constraints))
    generators = data.draw(st.integers(cz.dim + rows, cz.dim + rows + 8))
    reduced = cz.reduce(rows, generators)
    assert reduced.within_caps
    assert reduced.set.n_constraints <= rows and reduced.set.n_generators <= generators
    for x in members(cz, 10, data.draw(st.integers(0, 10**6))):
        assert_member(reduced.set, x)
    if reduced.exact and reduced.set.n_constraints == 0:
        # lossless to a zonotope: supports agree
        for d in np.eye(cz.dim):
            assert reduced.set.support(d).upper == pytest.approx(cz.support(d).upper, abs=1e-7)


def test_exact_elimination_of_an_implied_row() -> None:
    # x = xi1 + xi2 with the row xi1 - xi2 = 0: the segment [-2, 2]; eliminating is exact
    cz = ConstrainedZonotope([0.0], [[1.0, 1.0]], [[1.0, -1.0]], [0.0])
    reduced = cz.reduce(0)
    assert reduced.exact and reduced.set.n_constraints == 0
    assert reduced.set.support([1.0]).upper == pytest.approx(2.0)
    assert reduced.set.support([-1.0]).upper == pytest.approx(2.0)


def test_reduction_rejects_negative_caps() -> None:
    with pytest.raises(ValueError):
        ConstrainedZonotope([0.0], [[1.0]]).reduce(-1)


# --------------------------------------------------------------------------- polygon
def _signed_distances(vertices: np.ndarray, point: np.ndarray) -> np.ndarray:
    edges = np.roll(vertices, -1, axis=0) - vertices
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for a CCW polygon
    lengths = np.linalg.norm(normals, axis=1)
    return np.asarray(((point - vertices) * normals).sum(axis=1) / lengths)


@given(constrained_zonotopes(dim=2, max_rows=2), st.integers(0, 10**6))
@FAST
def test_polygon_has_member_vertices_and_contains_every_member(
    cz: ConstrainedZonotope, seed: int
) -> None:
    shape = polygon(cz)
    vertices = shape.vertices
    scale = 1 + np.max(np.abs(vertices))
    assert shape.gap <= 1e-8 * scale
    for v in vertices:
        assert_member(cz, v)
    if vertices.shape[0] >= 3:
        e1 = np.roll(vertices, -1, axis=0) - vertices
        e2 = np.roll(e1, -1, axis=0)
        cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        assert np.all(cross > 0)  # strictly convex, counter-clockwise
        for x in members(cz, 10, seed):
            assert np.max(_signed_distances(vertices, x)) <= 1e-7 * scale
        assert shape.area <= cz.zonotope_part().area() + 1e-7 * scale**2


@given(st.floats(0.0, np.pi / 2))
@settings(max_examples=6, deadline=None)
def test_polygon_of_two_rotated_squares_is_the_octagon(angle: float) -> None:
    assume(0.05 < angle < np.pi / 2 - 0.05)
    box = ConstrainedZonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    octagon = box.intersect(rotation @ box)
    assert octagon.vertices_2d().shape == (8, 2)
    assert octagon.area() < 4.0
    assert octagon.area() == pytest.approx(_clip_area(rotation), rel=1e-9)


def _clip_area(rotation: np.ndarray) -> float:
    """Area of the square ∩ rotated square by Sutherland–Hodgman clipping (brute force)."""
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    poly = [p for p in (rotation @ square.T).T]
    for i in range(4):
        a, b = square[i], square[(i + 1) % 4]
        inward = np.array([-(b - a)[1], (b - a)[0]])
        kept: list[np.ndarray] = []
        for j in range(len(poly)):
            p, q = poly[j], poly[(j + 1) % len(poly)]
            sp, sq = inward @ (p - a), inward @ (q - a)
            if sp >= 0:
                kept.append(p)
            if sp * sq < 0:
                kept.append(p + (q - p) * sp / (sp - sq))
        poly = kept
    v = np.array(poly)
    return float(
        abs(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(v[:, 1], np.roll(v[:, 0], -1))) / 2
    )


def test_polygon_of_an_empty_set_has_no_vertices() -> None:
    assert ConstrainedZonotope.empty(2).vertices_2d().shape == (0, 2)
    assert ConstrainedZonotope.empty(2).area() == 0.0


# --------------------------------------------------------------------------- polytope
def _in_hull(points: np.ndarray, x: np.ndarray, tol: float) -> bool:
    hull = ConvexHull(points)
    return bool(np.all(hull.equations[:, :-1] @ x + hull.equations[:, -1] <= tol))


@given(st.integers(3, 4), st.integers(0, 10**6), st.data())
@FAST
def test_polytope_has_member_vertices_and_certified_faces_around_every_member(
    dim: int, seed: int, data: st.DataObject
) -> None:
    cz = data.draw(constrained_zonotopes(dim=dim, max_generators=7, max_rows=2))
    shape = polytope(cz)
    scale = 1.0 + float(np.max(np.abs(shape.vertices), initial=0.0))
    for v in shape.vertices:
        assert_member(cz, v)
    points = members(cz, 12, seed)
    for x in points:
        assert np.all(shape.normals @ x <= shape.offsets + 1e-7 * scale)
    corners = shape.outer_vertices()
    if corners.shape[0] == 0:  # a flat set: no outer polytope is claimed
        return
    assert np.all(corners @ shape.normals.T <= shape.offsets + 1e-7 * scale)
    for x in points:
        assert _in_hull(corners, x, 1e-7 * scale)
    if shape.complete:  # inner and outer polytopes agree: members are in the vertices' hull
        for x in points:
            assert _in_hull(shape.vertices, x, 1e-6 * scale)


def test_polytope_of_a_cube_cut_by_a_plane_is_the_half_cube() -> None:
    cube = ConstrainedZonotope.from_bounds(-np.ones(3), np.ones(3))
    half = cube.intersect_halfspace(np.ones(3), 0.0)
    shape = polytope(half)
    assert shape.complete
    volume = ConvexHull(shape.vertices).volume
    assert volume == pytest.approx(4.0, rel=1e-9)  # x + y + z <= 0 halves the cube
    assert ConvexHull(shape.outer_vertices()).volume == pytest.approx(4.0, rel=1e-6)


def test_polytope_refuses_other_dimensions() -> None:
    with pytest.raises(ValueError, match="dimension"):
        polytope(ConstrainedZonotope.from_bounds(-np.ones(2), np.ones(2)))


# a point exactly in <0, M> (r = M xi0 in floating point and in rationals, |xi0|_inf = 1) on
# which HiGHS's feasibility LP answers "infeasible" with a ray that passes a plain floating-
# point ratio test: found by an adversarial review (the old check made it "outside")
NEAR_RANK_ONE = np.array(
    [
        [37748735.0, -12582915.0, 25165823.0],
        [-37748738.0, 12582915.0, -25165822.0],
        [25165826.0, -8388611.0, 16777213.0],
        [-12582911.0, 4194304.0, -8388607.0],
    ]
)


def _exact_ratio(m: np.ndarray, r: np.ndarray, w: np.ndarray) -> Fraction:
    wq = [Fraction(v) for v in w.tolist()]
    numerator = abs(sum(a * Fraction(b) for a, b in zip(wq, r.tolist(), strict=True)))
    columns = [
        abs(sum(wq[i] * Fraction(m[i, j]) for i in range(m.shape[0]))) for j in range(m.shape[1])
    ]
    denominator = sum(columns)
    return Fraction(10**9) if denominator == 0 else numerator / denominator


def test_a_ray_that_rounding_makes_look_valid_proves_nothing() -> None:
    xi0 = np.array([0.5, -1.0, 0.5])
    r = NEAR_RANK_ONE @ xi0
    exact = [
        sum(Fraction(a) * Fraction(b) for a, b in zip(row, xi0, strict=True))
        for row in NEAR_RANK_ONE
    ]
    assert exact == [Fraction(v) for v in r.tolist()]  # the point is exactly inside
    assert elastic_membership(NEAR_RANK_ONE, r).status != "outside"
    # a set whose feasible factors are the one point (1, -1), a vertex of the factor box
    a = np.array(
        [
            [float.fromhex("-0x1.0000004000000p-6"), float.fromhex("-0x1.8000000000000p-32")],
            [float.fromhex("-0x1.7fffff8000000p-7"), 0.0],
        ]
    )
    cz = ConstrainedZonotope(np.zeros(2), np.eye(2), a, a @ np.array([1.0, -1.0]))
    assert emptiness(cz).status != "empty"
    assert cz.membership(np.array([1.0, -1.0])).status != "outside"


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 5), st.integers(1, 6))
def test_dual_norm_bound_never_exceeds_the_exact_ratio(seed: int, rows: int, columns: int) -> None:
    """Near-rank-one ``M`` (rows nearly cancelling), ``r`` exactly ``M xi0``, random ``w``: the
    guaranteed bound is at most the exact rational ``|w'r| / ||M'w||_1``."""
    rng = np.random.default_rng(seed)
    base = rng.standard_normal(columns)
    m = np.outer(rng.integers(-4, 5, rows), base) + rng.standard_normal((rows, columns)) * 2.0 ** (
        -rng.integers(10, 52)
    )
    m = m * 2.0 ** rng.integers(-30, 30)
    r = m @ rng.uniform(-1, 1, columns)
    w = rng.standard_normal(rows)
    assert Fraction(dual_norm_bound(m, r, w)) <= _exact_ratio(m, r, w)
