"""Sampled soundness of the witness check's paths (``viability.witness``): every state that
the exact dynamics (rational arithmetic on the same float data) reach from a sampled point of
the start, under sampled disturbances, lies in the box the check computed for that step. The
check behind every ``tolerant`` (design §1) must hold against rounding, not only up to it."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.sets import Zonotope
from ftceval.viability import System
from ftceval.viability.witness import _enclosed_path, _lti_path, _padded_hull, _point_path

from .strategies import lpv_model

WIDE = (np.full(2, -1e6), np.full(2, 1e6))


def _inside(point: list[Fraction], box: tuple[np.ndarray, np.ndarray]) -> bool:
    return all(Fraction(lo) <= x <= Fraction(hi) for x, lo, hi in zip(point, *box, strict=True))


def _matvec(matrix: np.ndarray, vector: list[Fraction]) -> list[Fraction]:
    return [
        sum((Fraction(a) * x for a, x in zip(row, vector, strict=True)), Fraction(0))
        for row in matrix
    ]


floats = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(floats, min_size=4, max_size=4),
    st.lists(floats, min_size=2, max_size=2),
    st.lists(floats, min_size=2, max_size=2),
    st.lists(floats, min_size=2, max_size=2),
    st.lists(st.floats(0.0, 0.5), min_size=2, max_size=2),
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    st.floats(0.0, 0.3),
    st.integers(0, 2**32 - 1),
)
def test_the_lti_path_contains_every_exact_trajectory(
    a: list[float],
    b: list[float],
    bd: list[float],
    centre: list[float],
    radius: list[float],
    inputs: list[float],
    spread: float,
    seed: int,
) -> None:
    matrix, drive, push = np.reshape(a, (2, 2)), np.reshape(b, (2, 1)), np.reshape(bd, (2, 1))
    model = LPVModel.from_matrices(matrix.tolist(), drive.tolist(), push.tolist())
    d_lo, d_hi = np.array([0.1 - spread]), np.array([0.1 + spread])
    system = System(model, WIDE, (np.array([-1.0]), np.array([1.0])), (d_lo, d_hi))
    start = Zonotope(np.array(centre), np.diag(radius))
    sequence = np.reshape(inputs, (-1, 1))
    hulls = _lti_path(system, start, sequence)
    assert hulls is not None
    rng = np.random.default_rng(seed)
    for _ in range(8):
        xi = rng.choice([-1.0, 1.0, 0.0, rng.uniform(-1, 1)], size=2)
        x = [
            Fraction(c) + Fraction(r) * Fraction(s)
            for c, r, s in zip(centre, radius, xi, strict=True)
        ]
        # hulls[0] is the start as the scenario gives it (its float hull): no arithmetic yet
        for u, hull in zip(sequence, hulls[1:], strict=True):
            d = Fraction(float(rng.choice([d_lo[0], d_hi[0], rng.uniform(d_lo[0], d_hi[0])])))
            ax = _matvec(matrix, x)
            x = [
                p + Fraction(q) * Fraction(u[0]) + Fraction(r) * d
                for p, q, r in zip(ax, b, bd, strict=True)
            ]
            assert _inside(x, hull)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(floats, min_size=2, max_size=2),
    st.lists(st.lists(floats, min_size=3, max_size=3), min_size=2, max_size=2),
    st.lists(st.floats(0.0, 1e3), min_size=2, max_size=2),
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
)
def test_a_padded_hull_contains_the_zonotope_and_the_radius(
    centre: list[float], generators: list[list[float]], radius: list[float], xi: list[float]
) -> None:
    lo, hi = _padded_hull(np.array(centre), np.array(generators), np.array(radius))
    for sign in (-1, 1):
        point = [
            Fraction(c)
            + sum((Fraction(g) * Fraction(s) for g, s in zip(row, xi, strict=True)), Fraction(0))
            + sign * Fraction(r)
            for c, row, r in zip(centre, generators, radius, strict=True)
        ]
        assert _inside(point, (lo, hi))


def _bilinear() -> System:
    """``x+ = x + 0.1 y + 0.1 y u``, ``y+ = -0.1 x + y + 0.05 x u``: state-dependent B."""
    model = lpv_model(("x", "y"), [[1.0, 0.1], [-0.1, 1.0]], [["0.1*y"], ["0.05*x"]])
    return System(model, WIDE, (np.array([-1.0]), np.array([1.0])), (np.zeros(0), np.zeros(0)))


def _bilinear_step(x: list[Fraction], u: float) -> list[Fraction]:
    f = Fraction
    return [
        x[0] + f(0.1) * x[1] + f(0.1) * x[1] * f(u),
        f(-0.1) * x[0] + x[1] + f(0.05) * x[0] * f(u),
    ]


@settings(max_examples=40, deadline=None)
@given(
    st.lists(floats, min_size=2, max_size=2),
    st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=6),
)
def test_the_point_path_contains_the_exact_trajectory(
    start: list[float], inputs: list[float]
) -> None:
    hulls = _point_path(_bilinear(), np.array(start), np.reshape(inputs, (-1, 1)), np.zeros(0))
    assert hulls is not None
    x = [Fraction(v) for v in start]
    assert _inside(x, hulls[0])
    for u, hull in zip(inputs, hulls[1:], strict=True):
        x = _bilinear_step(x, u)
        assert _inside(x, hull)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(floats, min_size=2, max_size=2),
    st.floats(0.0, 0.2),
    st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=5),
    st.integers(0, 2**32 - 1),
)
def test_the_enclosed_path_contains_every_exact_trajectory_of_the_set(
    centre: list[float], radius: float, inputs: list[float], seed: int
) -> None:
    start = Zonotope(np.array(centre), radius * np.eye(2))
    hulls = _enclosed_path(_bilinear(), start, np.reshape(inputs, (-1, 1)))
    assert hulls is not None
    rng = np.random.default_rng(seed)
    for _ in range(8):
        xi = rng.choice([-1.0, 1.0, rng.uniform(-1, 1)], size=2)
        x = [Fraction(c) + Fraction(radius) * Fraction(s) for c, s in zip(centre, xi, strict=True)]
        for u, hull in zip(inputs, hulls[1:], strict=True):
            x = _bilinear_step(x, u)
            assert _inside(x, hull)
