"""Tests that kill surviving mutants (make mutate) of ``ftceval.sets.containment``: exact
answers, norms, evidence and tolerance edges of the certified LP tests (design §3), on sets
small enough to compute by hand."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ftceval.sets import Zonotope, containment, contains, sadraddini_tedrake
from ftceval.sets.containment import (
    NORM_TOL,
    InconclusiveTestError,
    PointMembership,
    contains_point,
    intersection_membership,
    is_disjoint,
    point_membership,
    zonotope_norm_membership,
)

SQUARE = Zonotope.from_bounds([-1.0, -1.0], [1.0, 1.0])
DIAMOND = Zonotope([0.0, 0.0], [[1.0, 1.0], [1.0, -1.0]])  # |x| + |y| <= 2
UNKNOWN = PointMembership("unknown", 2.0, 0.5)


def test_membership_inside_the_square_reports_its_factors_and_norm() -> None:
    answer = zonotope_norm_membership(np.eye(2), np.array([0.5, -0.25]))
    assert answer.status == "inside" and answer.inside and not answer.outside
    np.testing.assert_allclose(answer.factors, [0.5, -0.25], atol=1e-12)
    assert answer.norm_upper == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_membership_outside_an_axis_is_proven_by_that_axis(sign: float) -> None:
    answer = zonotope_norm_membership(np.eye(2), np.array([0.5, 3.0 * sign]))
    assert answer.status == "outside" and answer.outside and not answer.inside
    assert answer.norm_upper == np.inf and answer.factors is None
    assert answer.norm_lower == pytest.approx(3.0)
    np.testing.assert_array_equal(answer.direction, [0.0, sign])


def test_membership_outside_the_diamond_is_proven_by_the_dual_direction() -> None:
    answer = zonotope_norm_membership(DIAMOND.generators, np.array([1.5, 1.5]))
    assert answer.status == "outside"
    assert answer.norm_lower == pytest.approx(1.5, rel=1e-9)
    assert answer.norm_upper == pytest.approx(1.5, rel=1e-9)
    np.testing.assert_allclose(answer.direction, np.array([1.0, 1.0]) / np.sqrt(2), atol=1e-9)
    # the evidence re-checks: w'x > h_Z(w)
    assert answer.direction @ [1.5, 1.5] > DIAMOND.support(answer.direction)
    mirrored = zonotope_norm_membership(DIAMOND.generators, np.array([-1.5, -1.5]))
    np.testing.assert_allclose(mirrored.direction, -np.array([1.0, 1.0]) / np.sqrt(2), atol=1e-9)


def test_membership_off_the_range_of_a_segment_is_proven_by_the_residual_direction() -> None:
    segment = np.array([[1.0], [1.0]])
    answer = zonotope_norm_membership(segment, np.array([0.5, 0.6]))
    assert answer.status == "outside" and answer.norm_lower > 1e12
    np.testing.assert_allclose(answer.direction, np.array([-1.0, 1.0]) / np.sqrt(2), atol=1e-9)
    on_it = zonotope_norm_membership(segment, np.array([0.5, 0.5]))
    assert on_it.inside and on_it.norm_upper == pytest.approx(0.5)


def test_membership_in_a_point_set() -> None:
    none = np.zeros((2, 0))
    answer = zonotope_norm_membership(none, np.zeros(2))
    assert answer.inside and answer.norm_upper == answer.norm_lower == 0.0
    assert answer.factors.shape == (0,)
    away = zonotope_norm_membership(none, np.array([3.0, 4.0]))
    assert away.outside and away.norm_upper == away.norm_lower == np.inf
    np.testing.assert_allclose(away.direction, [0.6, 0.8])
    # the residual tolerance is RESIDUAL_TOL * (1 + |r| + max|G|)
    assert zonotope_norm_membership(none, np.array([0.5e-9, 0.0])).inside
    assert zonotope_norm_membership(none, np.array([1.5e-9, 0.0])).outside


def test_membership_tolerance_at_the_boundary() -> None:
    assert zonotope_norm_membership(np.eye(2), np.array([1.0 + 0.5e-9, 0.0])).inside
    beyond = zonotope_norm_membership(np.eye(2), np.array([1.0 + 5e-9, 0.0]))
    assert beyond.outside and beyond.norm_lower == pytest.approx(1.0 + 5e-9, rel=1e-15)
    # a tiny coordinate (within the residual tolerance) proves nothing on its own axis
    tiny_axis = zonotope_norm_membership(np.array([[1.0], [1e-12]]), np.array([0.5, 1e-10]))
    assert tiny_axis.inside


def test_point_membership_reads_the_point_relative_to_the_centre() -> None:
    shifted = Zonotope([10.0, 0.0], np.eye(2))
    assert point_membership(shifted, [10.5, 0.5]).inside
    assert point_membership(shifted, [0.5, 0.5]).outside
    with pytest.raises(ValueError):
        point_membership(shifted, [1.0, 2.0, 3.0])


def test_the_lp_tolerances_are_options_highs_knows() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert zonotope_norm_membership(DIAMOND.generators, np.array([0.5, 0.5])).inside
        assert sadraddini_tedrake(DIAMOND, SQUARE.linear_map(0.9 * np.eye(2))) is not None


def test_undecided_answers_raise(monkeypatch: pytest.MonkeyPatch) -> None:
    assert contains_point(SQUARE, [0.5, 0.5]) is True
    assert contains_point(SQUARE, [1.5, 0.5]) is False
    assert is_disjoint(SQUARE, SQUARE + np.array([3.0, 0.0])) is True
    assert is_disjoint(SQUARE, SQUARE + np.array([1.0, 0.0])) is False
    monkeypatch.setattr(containment, "point_membership", lambda z, x: UNKNOWN)
    monkeypatch.setattr(containment, "intersection_membership", lambda a, b: UNKNOWN)
    with pytest.raises(InconclusiveTestError, match="membership undecided"):
        contains_point(SQUARE, [0.5, 0.5])
    with pytest.raises(InconclusiveTestError, match="disjointness undecided"):
        is_disjoint(SQUARE, SQUARE)
    assert contains(SQUARE, Zonotope.point([0.0, 0.0])).status == "unknown"


def test_intersection_membership_separates_disjoint_sets() -> None:
    answer = intersection_membership(SQUARE, SQUARE + np.array([3.0, 0.5]))
    assert answer.outside
    np.testing.assert_array_equal(answer.direction, [1.0, 0.0])
    assert intersection_membership(SQUARE, SQUARE + np.array([1.5, 0.5])).inside
    with pytest.raises(ValueError, match="dims 2 and 1"):
        intersection_membership(SQUARE, Zonotope.point([0.0]))
    with pytest.raises(ValueError, match="dim 1 in dim 2"):
        contains(SQUARE, Zonotope.point([0.0]))


def test_point_inner_sets_are_decided_by_membership() -> None:
    inside = contains(SQUARE, Zonotope([0.5, 0.5], np.zeros((2, 3))))
    assert (inside.status, inside.method, inside.witness_point) == ("contained", "point", None)
    outside = contains(SQUARE, Zonotope.point([2.0, 0.0]))
    assert (outside.status, outside.method) == ("not_contained", "point")
    np.testing.assert_array_equal(outside.witness_point, [2.0, 0.0])
    np.testing.assert_array_equal(outside.witness_direction, [1.0, 0.0])


def test_support_proof_of_non_containment_has_a_witness_vertex_outside() -> None:
    inner = Zonotope.from_bounds([0.0, 0.0], [1.5, 0.5])
    answer = contains(SQUARE, inner)
    assert (answer.status, answer.method) == ("not_contained", "support")
    np.testing.assert_array_equal(answer.witness_direction, [1.0, 0.0])
    assert answer.witness_point[0] == 1.5
    assert SQUARE.membership(answer.witness_point).outside
    assert inner.membership(answer.witness_point).inside


@pytest.mark.parametrize(
    ("centre", "gap", "proves"),
    [
        # h_inner - h_outer = gap along -e1, scale |d| (1 + max|c| + max r) = 2 + |c|
        (0.0, 2.5e-9, True),  # 1.25e-9 > NORM_TOL
        (0.0, 1.5e-9, False),  # 0.75e-9
        (0.5, 2.8e-9, True),  # 1.12e-9
        (100.0, 1.5e-7, True),  # 1.47e-9
        (100.0, 3e-9, False),  # the same absolute gap is below tolerance next to a centre at 100
    ],
)
def test_support_gap_is_relative_to_the_scale_of_the_outer_set(
    centre: float, gap: float, proves: bool
) -> None:
    shift = np.array([centre, 0.0])
    inner = Zonotope.from_bounds([-1.0 - gap, -1.0], [1.0, 1.0]) + shift
    answer = contains(SQUARE + shift, inner)
    assert answer.not_contained
    assert (answer.method == "support") is proves
    if proves:
        np.testing.assert_array_equal(answer.witness_direction, [-1.0, 0.0])


def test_equal_sets_are_certified_by_the_sufficient_lp() -> None:
    answer = contains(DIAMOND, DIAMOND)
    assert answer.contained and answer.method == "sadraddini-tedrake"
    gamma, beta = answer.certificate  # type: ignore[misc]
    np.testing.assert_allclose(DIAMOND.generators @ gamma, DIAMOND.generators, atol=1e-9)
    np.testing.assert_allclose(beta, [0.0, 0.0], atol=1e-9)
    assert np.max(np.sum(np.abs(np.hstack([gamma, beta[:, None]])), axis=1)) <= 1 + NORM_TOL


def test_sufficient_lp_certificate_shapes_and_refusals() -> None:
    inner = Zonotope([0.25, 0.0], [[0.5, 0.0, 0.1], [0.0, 0.5, 0.1]])
    gamma, beta = sadraddini_tedrake(DIAMOND, inner)  # type: ignore[misc]
    assert gamma.shape == (2, 3) and beta.shape == (2,)
    np.testing.assert_allclose(DIAMOND.generators @ gamma, inner.generators, atol=1e-9)
    np.testing.assert_allclose(DIAMOND.generators @ beta, inner.center, atol=1e-9)
    assert np.max(np.sum(np.abs(np.hstack([gamma, beta[:, None]])), axis=1)) <= 1 + NORM_TOL
    assert sadraddini_tedrake(SQUARE, DIAMOND) is None  # not contained: s = 2 > 1
    assert sadraddini_tedrake(Zonotope.point([0.0, 0.0]), Zonotope.point([0.0, 0.0])) is None
    # G_in is not in the range of G_out: no certificate
    assert sadraddini_tedrake(Zonotope([0.0, 0.0], [[1.0], [0.0]]), SQUARE) is None
    slightly_big = SQUARE.linear_map((1.0 + 5e-9) * np.eye(2))
    assert sadraddini_tedrake(SQUARE, slightly_big) is None


@pytest.mark.parametrize("generators", [8, 9])
def test_vertex_check_runs_up_to_the_vertex_limit(
    monkeypatch: pytest.MonkeyPatch, generators: int
) -> None:
    monkeypatch.setattr(containment, "sadraddini_tedrake", lambda outer, inner: None)
    angles = np.linspace(0.0, np.pi, generators, endpoint=False)
    inner = Zonotope([0.0, 0.0], 0.05 * np.vstack([np.cos(angles), np.sin(angles)]))
    answer = contains(SQUARE, inner)
    if generators <= containment.VERTEX_LIMIT:
        assert (answer.status, answer.method) == ("contained", "vertices")
    else:
        assert (answer.status, answer.method) == ("unknown", "exhausted")


def test_an_undecided_vertex_leaves_containment_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(containment, "sadraddini_tedrake", lambda outer, inner: None)
    real = containment.point_membership
    calls = []

    def first_vertex_undecided(z: Zonotope, x: np.ndarray) -> PointMembership:
        calls.append(x)
        return UNKNOWN if len(calls) == 1 else real(z, x)

    monkeypatch.setattr(containment, "point_membership", first_vertex_undecided)
    answer = contains(DIAMOND, SQUARE.linear_map(0.5 * np.eye(2)))
    assert (answer.status, answer.method) == ("unknown", "exhausted")


def test_maximiser_check_proves_non_containment_beyond_the_vertex_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the support test misses it (pretend), the maximisers along the directions find it
    monkeypatch.setattr(containment, "_support_gap", lambda outer, inner, d: 0.0)
    angles = np.linspace(0.0, np.pi, 10, endpoint=False)
    inner = Zonotope([0.9, 0.0], 0.05 * np.vstack([np.cos(angles), np.sin(angles)]))
    answer = contains(SQUARE, inner)
    assert (answer.status, answer.method) == ("not_contained", "maximiser")
    assert SQUARE.membership(answer.witness_point).outside
    assert inner.membership(answer.witness_point).inside
    assert answer.witness_direction is not None


def test_sufficient_lp_certificate_is_relative_to_the_outer_centre() -> None:
    outer = DIAMOND + np.array([3.0, -1.0])
    inner = Zonotope([3.25, -1.0], 0.5 * np.eye(2))
    gamma, beta = sadraddini_tedrake(outer, inner)  # type: ignore[misc]
    np.testing.assert_allclose(outer.generators @ beta, [0.25, 0.0], atol=1e-9)
    np.testing.assert_allclose(outer.generators @ gamma, inner.generators, atol=1e-9)
    assert contains(outer, inner).method == "sadraddini-tedrake"
    # the same inner set far from the outer centre is not certified
    assert sadraddini_tedrake(outer, inner + np.array([-3.0, 1.0])) is None


def test_intersection_membership_is_relative_to_the_first_centre() -> None:
    far = SQUARE + np.array([5.0, 5.0])
    assert intersection_membership(far, far + np.array([1.5, 0.0])).inside
    assert is_disjoint(far, far + np.array([1.5, 0.0])) is False


def test_sufficient_lp_minimises_the_row_sums_over_redundant_generators() -> None:
    # G_out = [I, I, (1, 1)]: many Gamma, beta solve the equalities; the LP's minimum
    # max_i sum_j |[Gamma, beta]_ij| is 0.5 (the unit box centred at (0.5, 0.5))
    outer = Zonotope([0.0, 0.0], np.hstack([np.eye(2), np.eye(2), [[1.0], [1.0]]]))
    inner = Zonotope([0.5, 0.5], np.eye(2))
    gamma, beta = sadraddini_tedrake(outer, inner)  # type: ignore[misc]
    rows = np.sum(np.abs(np.hstack([gamma, beta[:, None]])), axis=1)
    assert float(np.max(rows)) == pytest.approx(0.5, abs=1e-9)
    np.testing.assert_allclose(outer.generators @ gamma, inner.generators, atol=1e-9)
    np.testing.assert_allclose(outer.generators @ beta, inner.center, atol=1e-9)


def test_sufficient_lp_residual_tolerance_grows_with_the_data() -> None:
    # generators of magnitude 1e4: the LP's residual (about 2e-12) is above RESIDUAL_TOL /
    # scale but far below RESIDUAL_TOL * scale (the tolerance is relative to the data)
    rng = np.random.default_rng(2)
    g = rng.standard_normal((3, 5)) * 1e4
    outer = Zonotope(rng.standard_normal(3) * 1e4, g)
    inner = Zonotope(
        outer.center + g @ rng.uniform(-0.1, 0.1, 5), g @ rng.uniform(-0.1, 0.1, (5, 4))
    )
    assert sadraddini_tedrake(outer, inner) is not None


def test_vertex_check_finds_the_one_vertex_outside(monkeypatch: pytest.MonkeyPatch) -> None:
    # only the (-1, -1) vertex (-1.02, -1.02) of the inner box leaves the diamond
    monkeypatch.setattr(containment, "_support_gap", lambda outer, inner, d: 0.0)
    monkeypatch.setattr(containment, "sadraddini_tedrake", lambda outer, inner: None)
    inner = Zonotope([-0.5, -0.5], 0.52 * np.eye(2))
    answer = contains(DIAMOND, inner)
    assert (answer.status, answer.method) == ("not_contained", "vertices")
    np.testing.assert_allclose(answer.witness_point, [-1.02, -1.02])
    w = answer.witness_direction
    assert w is not None and w @ answer.witness_point > DIAMOND.support(w)


def test_point_membership_checks_the_length_of_the_point() -> None:
    with pytest.raises(ValueError):
        point_membership(SQUARE, [0.5])  # would broadcast against the centre


def test_the_centre_has_norm_zero_and_proves_nothing_outside() -> None:
    answer = zonotope_norm_membership(DIAMOND.generators, np.zeros(2))
    assert answer.inside
    assert answer.norm_upper == pytest.approx(0.0, abs=1e-12)
    assert answer.norm_lower == pytest.approx(0.0, abs=1e-12)


def test_an_exact_separating_direction_proves_an_infinite_norm() -> None:
    # r = (0.25, 0.75) is off the range of G = (1, 1): residual (-0.25, 0.25), G'w = 0 exactly
    answer = zonotope_norm_membership(np.array([[1.0], [1.0]]), np.array([0.25, 0.75]))
    assert answer.outside and answer.norm_lower == np.inf
    np.testing.assert_allclose(answer.direction, np.array([-1.0, 1.0]) / np.sqrt(2))
