"""The certified LP tests agree with brute force in 2-D, and their evidence re-checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from ftceval.sets import Zonotope, containment, contains, sadraddini_tedrake

from .strategies import finite, sample_points, zonotopes


def _polygon_signed_distances(vertices: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Signed distances of ``point`` to each edge line of a CCW polygon (>= 0 inside)."""
    edges = np.roll(vertices, -1, axis=0) - vertices
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 1e-9
    return np.asarray(((point - vertices) * normals).sum(axis=1)[keep] / lengths[keep])


def _full_dimensional(z: Zonotope) -> bool:
    return z.vertices_2d().shape[0] >= 3 and z.area() > 1e-3


@given(zonotopes(dim=2), st.tuples(finite, finite))
def test_point_membership_agrees_with_the_polygon(z: Zonotope, xy: tuple[float, float]) -> None:
    assume(_full_dimensional(z))
    point = np.array(xy)
    distances = _polygon_signed_distances(z.vertices_2d(), point)
    assume(np.min(np.abs(distances)) > 1e-6)
    inside = bool(np.all(distances > 0))
    answer = z.membership(point)
    assert answer.status == ("inside" if inside else "outside")
    if answer.inside:
        assert answer.factors is not None
        np.testing.assert_allclose(z.center + z.generators @ answer.factors, point, atol=1e-7)
        assert np.max(np.abs(answer.factors)) <= 1 + 1e-9
    else:  # the dual direction separates: w'x > h_Z(w)
        w = answer.direction
        assert w is not None and point @ w > z.support(w)


def _separating_axis_disjoint(a: np.ndarray, b: np.ndarray) -> tuple[bool, float]:
    """Exact disjointness of two convex polygons by the separating axis theorem, and the
    largest gap found (how far from touching)."""
    best = -np.inf
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for e in edges[np.linalg.norm(edges, axis=1) > 1e-9]:
            n = np.array([-e[1], e[0]]) / np.linalg.norm(e)
            gap = max(np.min(b @ n) - np.max(a @ n), np.min(a @ n) - np.max(b @ n))
            best = max(best, gap)
    return best > 0, best


@given(zonotopes(dim=2), zonotopes(dim=2))
def test_is_disjoint_agrees_with_the_separating_axis_theorem(a: Zonotope, b: Zonotope) -> None:
    assume(_full_dimensional(a) and _full_dimensional(b))
    disjoint, gap = _separating_axis_disjoint(a.vertices_2d(), b.vertices_2d())
    assume(abs(gap) > 1e-6)
    assert a.is_disjoint(b) == disjoint


@given(zonotopes(dim=2), zonotopes(dim=2, max_generators=4), st.floats(0.05, 1.0))
def test_containment_evidence_rechecks_against_the_polygon(
    outer: Zonotope, inner: Zonotope, shrink: float
) -> None:
    assume(_full_dimensional(outer))
    inner = Zonotope(
        outer.center + shrink * (inner.center - outer.center), shrink * inner.generators
    )
    answer = outer.contains(inner)
    polygon = outer.vertices_2d()
    if answer.contained:
        for v in sample_points(inner, 16, 0):
            assert np.min(_polygon_signed_distances(polygon, v)) > -1e-7
        if answer.method == "sadraddini-tedrake":
            gamma, beta = answer.certificate  # type: ignore[misc]
            # the certificate is for the sets without zero generators (contains drops them)
            kept_outer = outer.remove_zero_generators().generators
            kept_inner = inner.remove_zero_generators().generators
            np.testing.assert_allclose(kept_outer @ gamma, kept_inner, atol=1e-7)
            np.testing.assert_allclose(kept_outer @ beta, inner.center - outer.center, atol=1e-7)
            assert np.max(np.abs(np.hstack([gamma, beta[:, None]])).sum(axis=1)) <= 1 + 1e-9
    elif answer.not_contained:
        w = answer.witness_point
        assert w is not None
        assert inner.membership(w).status != "outside"
        assert np.min(_polygon_signed_distances(polygon, w)) < 1e-9
    else:  # unknown is allowed only when inner touches the boundary of outer (tolerance)
        assert answer.status == "unknown"
        gaps = [np.min(_polygon_signed_distances(polygon, v)) for v in inner.vertices_2d()]
        assert abs(min(gaps)) <= 1e-6, gaps


def test_containment_three_answers_on_simple_boxes() -> None:
    big = Zonotope.from_bounds([-2.0, -2.0], [2.0, 2.0])
    small = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    assert big.contains(small).contained
    assert big.contains(small).method == "sadraddini-tedrake"
    answer = small.contains(big)
    assert answer.not_contained and answer.witness_direction is not None
    assert big.contains(Zonotope.point([0.0, 0.0])).contained
    assert big.contains(Zonotope.point([3.0, 0.0])).not_contained


def test_sufficient_lp_certifies_a_square_inside_a_diamond() -> None:
    diamond = Zonotope([0.0, 0.0], [[1.0, 1.0], [1.0, -1.0]])  # |x|+|y| <= 2
    square = Zonotope.from_bounds([-0.99, -0.99], [0.99, 0.99])
    certificate = sadraddini_tedrake(diamond, square)
    assert certificate is not None
    assert diamond.contains(square).method == "sadraddini-tedrake"


def test_vertex_check_proves_containment_when_the_sufficient_lp_gives_none(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The Sadraddini–Tedrake LP is sufficient only; when it finds no certificate, the vertex
    # check must still decide both ways. Simulate its miss on cases it would certify.
    monkeypatch.setattr(containment, "sadraddini_tedrake", lambda outer, inner: None)
    diamond = Zonotope([0.0, 0.0], [[1.0, 1.0], [1.0, -1.0]])
    square = Zonotope.from_bounds([-0.99, -0.99], [0.99, 0.99])
    answer = diamond.contains(square)
    assert answer.contained and answer.method == "vertices"
    too_big = Zonotope.from_bounds([-1.01, -1.01], [1.01, 1.01])
    answer = diamond.contains(too_big)
    assert answer.not_contained and answer.witness_point is not None
    assert diamond.membership(answer.witness_point).outside


def test_degenerate_outer_set_has_no_interior() -> None:
    segment = Zonotope([0.0, 0.0], [[1.0], [0.0]])
    assert segment.contains_point([0.5, 0.0])
    assert not segment.contains_point([0.5, 1e-3])
    assert contains(segment, Zonotope.from_bounds([-0.5, 0.0], [0.5, 0.0])).contained
    assert contains(segment, Zonotope.from_bounds([-0.5, -0.1], [0.5, 0.1])).not_contained


def test_min_row_norm_finds_the_smallest_row_norm_and_refuses_above_one() -> None:
    """:func:`containment.min_row_norm` on ``L = I``: ``P = rhs`` is the only solution, so
    the LP returns it when its rows have 1-norm at most 1 and ``None`` otherwise; a free
    column lets it trade rows for ``F``."""
    rhs = np.array([[0.5, 0.25], [-0.25, 0.0]])
    solved = containment.min_row_norm(np.eye(2), containment.csr_matrix((4, 0)), rhs)
    assert solved is not None
    np.testing.assert_allclose(solved[0], rhs, atol=1e-9)
    assert solved[1].shape == (0,)
    too_big = containment.min_row_norm(np.eye(2), containment.csr_matrix((4, 0)), 3 * rhs)
    assert too_big is None
    # F enters the first row-major entry only: F = 1.5 absorbs it, the largest row 1-norm
    # drops from 2.25 to 0.75
    free = containment.csr_matrix(np.array([[1.0], [0.0], [0.0], [0.0]]))
    shifted = containment.min_row_norm(np.eye(2), free, 3 * rhs)
    assert shifted is not None
    np.testing.assert_allclose(shifted[0], [[0.0, 0.75], [-0.75, 0.0]], atol=1e-9)
    np.testing.assert_allclose(shifted[1], [1.5], atol=1e-9)


def test_a_decided_membership_raises_only_when_unknown() -> None:
    """:meth:`PointMembership.decided`: ``inside`` / ``outside`` as a bool, ``unknown``
    raises (the message :func:`contains_point` callers see)."""
    square = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    assert square.membership([0.5, 0.0]).decided() is True
    assert square.membership([2.0, 0.0]).decided() is False
    unknown = containment.PointMembership("unknown", float("inf"), 0.5)
    with pytest.raises(containment.InconclusiveTestError, match="membership undecided"):
        unknown.decided()
