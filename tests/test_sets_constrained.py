"""Exact operations of ``ConstrainedZonotope``: every sampled member of the true set is a
member of the computed one (certified LP, never ``outside``), and where the operation is exact
a sampled point certified outside the true set is outside the result too."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.linalg import null_space

from ftceval.sets import ConstrainedZonotope, Zonotope, factor_bounds, point_membership
from ftceval.sets.constrained_containment import ConstrainedContainment
from ftceval.sets.containment import ContainmentResult, ZonotopeContainment

from .strategies import finite, zonotopes

FAST = settings(max_examples=25, deadline=None)
# entries well away from the LP tolerances (|v| = 0 or >= 0.01): exactness is checked on
# sampled points, so a 1e-9 coefficient would put every point at the tolerance boundary
scaled = st.one_of(st.just(0.0), st.floats(0.01, 5.0), st.floats(-5.0, -0.01))


@st.composite
def constrained_zonotopes(
    draw: st.DrawFn, dim: int | None = None, max_generators: int = 5, max_rows: int = 2
) -> ConstrainedZonotope:
    """A non-empty CZ: random ``<c, G>`` with rows ``A xi = A xi0`` for an interior ``xi0``."""
    n = draw(st.integers(1, 3)) if dim is None else dim
    g = draw(st.integers(1, max_generators))
    r = draw(st.integers(0, min(max_rows, g)))
    center = draw(arrays(np.float64, (n,), elements=finite))
    gens = draw(arrays(np.float64, (n, g), elements=scaled))
    a = draw(arrays(np.float64, (r, g), elements=scaled))
    xi0 = draw(arrays(np.float64, (g,), elements=st.floats(-0.9, 0.9)))
    return ConstrainedZonotope(center, gens, a, a @ xi0)


def feasible_factors(cz: ConstrainedZonotope, count: int, seed: int) -> np.ndarray:
    """Factors ``xi`` with ``A xi = b``, ``|xi| <= 1``: from a feasible one (found by the
    emptiness LP) along random null-space directions of ``A``, half of them to the box's
    boundary (boundary points of the set)."""
    answer = cz.emptiness()
    assert answer.nonempty and answer.factors is not None
    xi0 = np.clip(answer.factors, -1.0, 1.0)
    basis = null_space(cz.A) if cz.n_constraints else np.eye(cz.n_generators)
    rng = np.random.default_rng(seed)
    out = [xi0]
    for k in range(count - 1):
        if basis.shape[1] == 0:  # a single feasible factor
            out.append(xi0)
            continue
        v = basis @ rng.standard_normal(basis.shape[1])
        with np.errstate(divide="ignore", over="ignore"):
            steps = np.concatenate([(1 - xi0) / v, (-1 - xi0) / v])
        t_max = float(np.min(steps[steps > 0], initial=0.0))
        t_min = float(np.max(steps[steps < 0], initial=0.0))
        t = t_max if k % 2 else rng.uniform(t_min, t_max)
        out.append(np.clip(xi0 + t * v, -1.0, 1.0))
    return np.array(out)


def members(cz: ConstrainedZonotope, count: int = 8, seed: int = 0) -> np.ndarray:
    """Points of ``cz`` (rows), see :func:`feasible_factors`."""
    return cz.center + feasible_factors(cz, count, seed) @ cz.generators.T


def assert_member(cz: ConstrainedZonotope, x: np.ndarray) -> None:
    assert cz.membership(x).status != "outside", (cz, x)


@st.composite
def cz_pairs(draw: st.DrawFn) -> tuple[ConstrainedZonotope, ConstrainedZonotope]:
    n = draw(st.integers(1, 3))
    return draw(constrained_zonotopes(dim=n)), draw(constrained_zonotopes(dim=n))


# --------------------------------------------------------------------------- construction
def test_validation_rejects_bad_shapes_and_nan() -> None:
    with pytest.raises(ValueError, match="shape"):
        ConstrainedZonotope([0.0, 0.0], np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        ConstrainedZonotope([0.0], [[1.0, 2.0]], [[1.0]], [0.0])
    with pytest.raises(ValueError, match="finite"):
        ConstrainedZonotope([0.0], [[1.0]], [[np.nan]], [0.0])
    cz = ConstrainedZonotope([0.0], [[1.0]])
    assert cz.n_constraints == 0 and cz.n_generators == 1
    with pytest.raises(ValueError):
        cz.center[0] = 1.0  # read-only


@given(zonotopes(max_generators=5), st.integers(0, 10**6))
@FAST
def test_zonotope_converts_losslessly(z: Zonotope, seed: int) -> None:
    cz = ConstrainedZonotope.from_zonotope(z)
    rng = np.random.default_rng(seed)
    for d in rng.standard_normal((4, z.dim)):
        answer = cz.support(d)
        assert answer.lower == pytest.approx(z.support(d)) == answer.upper
    np.testing.assert_allclose(cz.lifted().generators, z.generators)


# --------------------------------------------------------------------------- exact maps
@given(constrained_zonotopes(), st.data())
@FAST
def test_linear_map_contains_every_mapped_member(
    cz: ConstrainedZonotope, data: st.DataObject
) -> None:
    rows = data.draw(st.integers(1, 3))
    m = data.draw(arrays(np.float64, (rows, cz.dim), elements=scaled))
    image = m @ cz
    for x in members(cz):
        assert_member(image, m @ x)


@pytest.mark.parametrize(
    ("operation", "combine"),
    [
        (lambda z, y: z + y, lambda x, w: x + w),
        (lambda z, y: z.cartesian_product(y), lambda x, w: np.concatenate([x, w])),
    ],
    ids=["minkowski_sum", "cartesian_product"],
)
@given(cz_pairs())
@FAST
def test_sum_and_product_contain_every_combination_of_members(
    operation: Callable[[ConstrainedZonotope, ConstrainedZonotope], ConstrainedZonotope],
    combine: Callable[[np.ndarray, np.ndarray], np.ndarray],
    pair: tuple[ConstrainedZonotope, ConstrainedZonotope],
) -> None:
    """``Z + Y`` contains ``x + w`` and ``Z × Y`` contains ``(x, w)`` for members ``x``
    of ``Z`` and ``w`` of ``Y``."""
    z, y = pair
    result = operation(z, y)
    assert result.dim == combine(z.center, y.center).size
    for x, w in zip(members(z, 6, 1), members(y, 6, 2), strict=True):
        assert_member(result, combine(x, w))


@given(constrained_zonotopes(dim=3), st.integers(0, 2))
@FAST
def test_projection_contains_every_projected_member(cz: ConstrainedZonotope, drop: int) -> None:
    dims = [i for i in range(3) if i != drop]
    shadow = cz.project(dims)
    for x in members(cz):
        assert_member(shadow, x[dims])


@given(constrained_zonotopes())
@FAST
def test_negation_is_the_point_reflection(cz: ConstrainedZonotope) -> None:
    for x in members(cz):
        assert_member(-cz, -x)


# --------------------------------------------------------------------------- intersections
def _assert_cut_decides_like(
    cut: ConstrainedZonotope, y: ConstrainedZonotope, points: np.ndarray, images: np.ndarray
) -> None:
    """Each point of the first operand is in ``cut`` exactly when its image is in ``y``
    (checked where ``y``'s membership is certified)."""
    for x, image in zip(points, images, strict=True):
        status = y.membership(image).status
        if status == "inside":
            assert_member(cut, x)
        elif status == "outside":
            assert cut.membership(x).status == "outside"


@given(cz_pairs(), st.integers(0, 10**6))
@FAST
def test_intersection_is_exact_on_sampled_points(
    pair: tuple[ConstrainedZonotope, ConstrainedZonotope], seed: int
) -> None:
    z, y = pair
    y = y + (members(z, 1, seed)[0] - y.center) * 0.5  # make the operands overlap often
    points = members(z, 10, seed)
    _assert_cut_decides_like(z.intersect(y), y, points, points)


@given(constrained_zonotopes(), st.data())
@FAST
def test_generalized_intersection_is_exact_on_sampled_points(
    z: ConstrainedZonotope, data: st.DataObject
) -> None:
    y = data.draw(constrained_zonotopes(dim=2))
    r = data.draw(arrays(np.float64, (2, z.dim), elements=scaled))
    seed = data.draw(st.integers(0, 10**6))
    y = y + (r @ members(z, 1, seed)[0] - y.center) * 0.5
    points = members(z, 10, seed)
    _assert_cut_decides_like(z.generalized_intersection(y, r), y, points, points @ r.T)


@given(constrained_zonotopes(), st.data())
@FAST
def test_strip_and_halfspace_intersections_are_exact(
    cz: ConstrainedZonotope, data: st.DataObject
) -> None:
    h = data.draw(arrays(np.float64, (cz.dim,), elements=scaled))
    assume(np.linalg.norm(h) > 1e-3)
    points = members(cz, 12, data.draw(st.integers(0, 10**6)))
    values = points @ h
    lower, upper = sorted(
        data.draw(st.sampled_from(list(values)))
        + np.array([0.0, 1.0]) * data.draw(st.floats(0.0, 3.0))
    )
    for cut, lo, hi in (
        (cz.intersect_strip(h, lower, upper), lower, upper),
        (cz.intersect_halfspace(h, upper), -np.inf, upper),
    ):
        margin = 1e-6 * (1 + np.max(np.abs(values)))
        for x, v in zip(points, values, strict=True):
            if lo + margin < v < hi - margin or v in (lo, hi):
                assert_member(cut, x)
            elif v < lo - margin or v > hi + margin:
                assert cut.membership(x).status == "outside"


@given(constrained_zonotopes(), st.data())
@FAST
def test_box_intersection_is_exact(cz: ConstrainedZonotope, data: st.DataObject) -> None:
    points = members(cz, 12, data.draw(st.integers(0, 10**6)))
    mid = points[0]
    half = data.draw(arrays(np.float64, (cz.dim,), elements=st.floats(0.0, 2.0)))
    lo, hi = mid - half, mid + half
    cut = cz.intersect_bounds(lo, hi)
    for x in points:
        inside = np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
        outside = np.any(x < lo - 1e-6) or np.any(x > hi + 1e-6)
        if inside:
            assert_member(cut, x)
        elif outside:
            assert cut.membership(x).status == "outside"


def test_disjoint_intersection_is_certified_empty() -> None:
    box = ConstrainedZonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    assert box.intersect(box + np.array([2.5, 0.0])).is_empty()
    assert not box.intersect(box + np.array([1.5, 0.0])).is_empty()
    assert box.intersect_halfspace([1.0, 0.0], -2.0).is_empty()
    assert box.intersect_strip([0.0, 1.0], -5.0, 5.0) is box
    assert ConstrainedZonotope.empty(3).is_empty()


def test_factor_bounds_of_a_tiny_coefficient_give_no_bound_instead_of_nan() -> None:
    """A row coefficient so small that dividing by it overflows: the propagation learns
    nothing from it (no NaN, no warning) and still bounds the factors every feasible
    point has (``xi_2 = 0.5 - 1e-310 xi_1``)."""
    cz = ConstrainedZonotope([0.0], [[1.0, 1.0]], [[1e-310, 1.0]], [0.5])
    with np.errstate(all="raise"):
        lo, hi = factor_bounds(cz)
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    assert lo[0] == -1.0 and hi[0] == 1.0 and lo[1] <= 0.5 <= hi[1]


def test_point_membership_refuses_a_constrained_zonotope() -> None:
    """The zonotope test would ignore the equality rows (here ``xi_1 = 1``: only the point
    1 is in the set, yet 0 is inside the zonotope part): it refuses, and the constrained
    zonotope's own test answers."""
    cz = ConstrainedZonotope(np.zeros(1), np.ones((1, 1)), np.ones((1, 1)), np.ones(1))
    with pytest.raises(TypeError, match="ConstrainedZonotope"):
        point_membership(cz, [0.0])  # type: ignore[arg-type]
    assert cz.membership([0.0]).outside and cz.membership([1.0]).inside


def test_containment_results_are_classes_that_isinstance_accepts() -> None:
    """``ConstrainedContainment`` and ``ZonotopeContainment`` were subscripted aliases of
    ``ContainmentResult``, on which ``isinstance`` raised."""
    box = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
    cz = ConstrainedZonotope.from_zonotope(box)
    answer = cz.contains(Zonotope.point([0.5, 0.0]))
    assert isinstance(answer, ConstrainedContainment) and answer.contained
    assert isinstance(answer, ContainmentResult)
    assert isinstance(box.contains(Zonotope.point([2.0, 0.0])), ZonotopeContainment)
