"""``ftceval.sets.lp.linprog`` (HiGHS through scipy's bindings) against
``scipy.optimize.linprog(method="highs")``: the same status, optimum, primal and duals on
random LPs with inequality and equality rows, dense or sparse, every kind of bound."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix

from ftceval.sets import lp

BOUND_KINDS = ("default", "one pair", "per variable")


def _bounds(kind: str, rng: np.random.Generator, n: int) -> object:
    if kind == "default":
        return None
    if kind == "one pair":
        return (-1.0, 2.0)
    return [
        (
            None if rng.random() < 0.3 else -rng.random(),
            None if rng.random() < 0.3 else rng.random(),
        )
        for _ in range(n)
    ]


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 8),
    upper_rows=st.integers(0, 6),
    equality_rows=st.integers(0, 3),
    kind=st.sampled_from(BOUND_KINDS),
    sparse=st.booleans(),
)
def test_linprog_answers_as_scipys_linprog(
    seed: int, n: int, upper_rows: int, equality_rows: int, kind: str, sparse: bool
) -> None:
    rng = np.random.default_rng(seed)
    cost = rng.standard_normal(n)
    a_ub = rng.standard_normal((upper_rows, n)) if upper_rows else None
    b_ub = rng.uniform(-0.5, 2.0, upper_rows) if upper_rows else None
    a_eq = rng.standard_normal((equality_rows, n)) if equality_rows else None
    b_eq = rng.uniform(-0.5, 0.5, equality_rows) if equality_rows else None
    if sparse:
        a_ub = None if a_ub is None else csr_matrix(a_ub)
        a_eq = None if a_eq is None else csr_matrix(a_eq)
    bounds = _bounds(kind, rng, n)
    ours = lp.linprog(
        cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=bounds, options=lp_options()
    )
    theirs = scipy.optimize.linprog(
        cost,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=bounds,
        method="highs",
        options=lp_options(),
    )
    assert ours.status == theirs.status
    assert ours.success == theirs.success
    if theirs.status != 0:
        assert ours.x is None and "eqlin" not in ours
        return
    np.testing.assert_allclose(ours.fun, theirs.fun, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ours.x, theirs.x, atol=1e-7)
    np.testing.assert_allclose(ours.ineqlin.marginals, theirs.ineqlin.marginals, atol=1e-7)
    np.testing.assert_allclose(ours.eqlin.marginals, theirs.eqlin.marginals, atol=1e-7)


def lp_options() -> dict[str, float]:
    return {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


@pytest.mark.parametrize("kind", BOUND_KINDS)
def test_column_bounds_follow_scipys_conventions(kind: str) -> None:
    lower, upper = lp._column_bounds(_bounds(kind, np.random.default_rng(1), 3), 3)  # type: ignore[arg-type]
    if kind == "default":
        assert lower.tolist() == [0.0] * 3 and upper.tolist() == [np.inf] * 3
    elif kind == "one pair":
        assert lower.tolist() == [-1.0] * 3 and upper.tolist() == [2.0] * 3
    else:
        assert lower.shape == upper.shape == (3,) and np.all(lower <= upper)


def test_without_scipys_private_bindings_the_public_linprog_answers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A scipy that moved ``_highspy`` gets ``scipy.optimize.linprog`` (no ``dual_ray``), and
    the membership certificates then come from the elastic LP: same answers."""
    from ftceval.sets import ConstrainedZonotope

    strip = ConstrainedZonotope(np.zeros(2), np.eye(2), np.array([[1.0, 1.0]]), np.array([0.5]))
    fast = [strip.contains_point(p) for p in ([0.25, 0.25], [0.9, 0.9], [1.0, -0.5])]
    monkeypatch.setattr(lp, "highs", None)
    result = lp.linprog([1.0, 1.0], A_ub=[[-1.0, -1.0]], b_ub=[-1.0], bounds=(0.0, None))
    assert result.status == 0 and result.fun == pytest.approx(1.0)
    assert "dual_ray" not in lp.linprog([1.0], A_eq=[[0.0]], b_eq=[1.0])
    slow = [strip.contains_point(p) for p in ([0.25, 0.25], [0.9, 0.9], [1.0, -0.5])]
    assert fast == slow == [True, False, True]
