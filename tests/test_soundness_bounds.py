"""Sampled soundness of the remaining bound functions: factor bounds of constrained
zonotopes, the prover's interval products, the guaranteed condition-number bounds of the
regularity check, and the proven lower bound of a frozen case."""

from __future__ import annotations

import textwrap

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model.interval import Interval
from ftceval.model.lpv import _condition_bounds, _norm_condition_bounds
from ftceval.report.document import case_bound
from ftceval.scenario import load_text
from ftceval.sets import ConstrainedZonotope, factor_bounds
from ftceval.viability import assess_scenario
from ftceval.viability.prover_enclosure import Bounds, product_bounds

seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(max_examples=60, deadline=None)
@given(seeds)
def test_factor_bounds_contain_every_feasible_factor(seed: int) -> None:
    rng = np.random.default_rng(seed)
    g, rows = int(rng.integers(2, 7)), int(rng.integers(1, 4))
    a = rng.normal(size=(rows, g)) * (rng.random((rows, g)) < 0.7)
    feasible = rng.uniform(-1, 1, size=(5, g))  # b from the first: it is feasible
    b = a @ feasible[0]
    cz = ConstrainedZonotope(np.zeros(2), rng.normal(size=(2, g)), a, b)
    bounds = factor_bounds(cz)
    assert bounds is not None  # a feasible factor exists: never "empty"
    lo, hi = bounds
    assert np.all(lo <= feasible[0]) and np.all(feasible[0] <= hi)


@settings(max_examples=100, deadline=None)
@given(seeds)
def test_product_bounds_contain_every_float_product_of_members(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-8, 8)
    ends = np.sort(rng.normal(size=(2, 2, 6)) * scale, axis=1)
    a, b = Bounds(ends[0, 0], ends[0, 1]), Bounds(ends[1, 0], ends[1, 1])
    lo, hi = product_bounds(a, b)
    for _ in range(20):
        x = rng.uniform(a.lo, a.hi)
        y = rng.uniform(b.lo, b.hi)
        # float multiplication is monotone in each argument: fl(x y) lies between the
        # rounded endpoint products (callers widen for the rounding of those)
        assert np.all(lo <= x * y) and np.all(x * y <= hi)


@settings(max_examples=60, deadline=None)
@given(seeds, st.floats(min_value=1e-6, max_value=0.2))
def test_condition_bounds_exceed_the_condition_of_every_member(seed: int, width: float) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 5))
    mid = rng.normal(size=(1, n, n)) + 3 * np.eye(n)
    rad = width * np.abs(rng.normal(size=(1, n, n)))
    plain = _norm_condition_bounds(mid, rad)[0]
    scale_free = _condition_bounds(Interval(mid - rad, mid + rad))[0]
    assert scale_free <= plain * (1 + 1e-9)  # Interval() rounds its ends outward
    for _ in range(30):
        member = mid[0] + rad[0] * rng.uniform(-1, 1, size=(n, n))
        condition = np.linalg.norm(member, np.inf) * np.linalg.norm(np.linalg.inv(member), np.inf)
        assert condition <= plain * (1 + 1e-9)


def test_condition_bounds_are_infinite_when_a_singular_matrix_is_inside() -> None:
    mid = np.array([[[1.0, 0.0], [0.0, 0.05]]])
    rad = np.array([[[0.0, 0.0], [0.0, 0.1]]])  # contains diag(1, 0)
    assert np.isinf(_condition_bounds(Interval(mid - rad, mid + rad))[0])


def test_case_bound_of_a_frozen_case_is_its_worst_grid_point() -> None:
    # x+ = a x + u, u in [-1, 1], from 0 into [4, 5]; a = 1 needs 4 steps, a = 2 needs 3.
    scenario = load_text(
        textwrap.dedent(
            """
            name: frozen-pair
            model: {states: [x], inputs: [u], A: [[a]], B: [[1]]}
            parameters: {a: {range: [1, 2], points: 2}}
            constraints: {states: {lower: [-10], upper: [10]}, inputs: {lower: [-1], upper: [1]}}
            target: {lower: [4], upper: [5]}
            initial: {point: [0]}
            specification: {max_steps: 5}
            analysis: {semantics: frozen}
            """
        )
    )
    case = assess_scenario(scenario).cases[0]
    assert [p.capture.lower for p in case.grid] == [4, 3]
    bound = case_bound(case)
    assert (bound.kind, bound.value) == ("basin", 4)
