"""The not_tolerant certificates of a zero-order-hold model against its exact discrete
matrices (python-flint arb): scipy's ``expm`` is off by up to 1e-11 for a fast oscillator,
far above the rounding of the products, so the horizon, Farkas and reach certificates must
carry the distance of the float matrices from the exact ones (design §2-§4,
:func:`ftceval.viability.backward.forward_matrices`). Fails on the code before that."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model import LPVModel
from ftceval.viability import System
from tests.test_soundness_float import _not_excluded

flint = pytest.importorskip("flint")


def _exact_end(w: float, x0: np.ndarray, u: float, d: float) -> list:
    """``exp(M) (x0, u, d)`` for the augmented ``M = [[A, B, Bd], [0, 0, 0]]`` of
    ``x' = [[0, w], [-w, 0]] x + [0, w]' u + [w, 0]' d`` over T = 1, in arb (300 bits)."""
    flint.ctx.prec = 300
    rows = [[0.0, w, 0.0, w], [-w, 0.0, w, 0.0], [0.0] * 4, [0.0] * 4]
    exact = flint.arb_mat([[flint.arb(v) for v in row] for row in rows]).exp()
    z = [flint.arb(float(v)) for v in (*x0, u, d)]
    return [sum((exact[i, j] * z[j] for j in range(4)), flint.arb(0)) for i in range(2)]


def _outward(balls: list) -> tuple[np.ndarray, np.ndarray]:
    """Float bounds that contain the arb balls (two ulps outward of their rounded ends)."""
    lo = np.array([float(b.lower()) for b in balls])
    hi = np.array([float(b.upper()) for b in balls])
    for _ in range(2):
        lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
    return lo, hi


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from([300.0, 1000.0, 2500.0]),
    st.sampled_from([-1.0, 0.5, 1.0]),
    st.sampled_from([-0.5, 0.0, 0.5]),
    st.sampled_from([1e6, 0.0]),
)
def test_zero_order_hold_certificates_hold_every_exact_end(
    w: float, u: float, d: float, start: float
) -> None:
    # from 0 only the input columns' error shows (A's times |x0| dominates from 1e6); U and
    # D are scaled by 1e6 so that it is above the LPs' feasibility tolerance
    base = LPVModel.from_matrices([[0.0, w], [-w, 0.0]], [[0.0], [w]], [[w], [0.0]])
    model = replace(base, time="continuous", discretization="zoh", sample_time=1.0)
    system = System(
        model,
        (np.full(2, -1e7), np.full(2, 1e7)),
        (np.array([-1e6]), np.array([1e6])),
        (np.array([-5e5]), np.array([5e5])),
    )
    x0 = np.array([start, 0.0])
    _not_excluded(system, x0, 1, _outward(_exact_end(w, x0, 1e6 * u, 1e6 * d)))
