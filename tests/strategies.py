"""Hypothesis strategies for sets: random zonotopes, interval matrices, factor samples."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ftceval.sets import IntervalMatrix, Zonotope

finite = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False, allow_infinity=False)


@st.composite
def zonotopes(draw: st.DrawFn, dim: int | None = None, max_generators: int = 6) -> Zonotope:
    n = draw(st.integers(1, 4)) if dim is None else dim
    g = draw(st.integers(0, max_generators))
    center = draw(arrays(np.float64, (n,), elements=finite))
    generators = draw(arrays(np.float64, (n, g), elements=finite))
    return Zonotope(center, generators)


@st.composite
def interval_matrices(draw: st.DrawFn, rows: int, cols: int) -> IntervalMatrix:
    a = draw(arrays(np.float64, (rows, cols), elements=finite))
    b = draw(arrays(np.float64, (rows, cols), elements=st.floats(0.0, 2.0)))
    return IntervalMatrix(a - b, a + b)


def sample_points(z: Zonotope, count: int, seed: int) -> np.ndarray:
    """Points of ``z``: random factors in the unit box, plus its corners' signs."""
    rng = np.random.default_rng(seed)
    factors = rng.uniform(-1.0, 1.0, size=(count, z.n_generators))
    factors[: count // 2] = np.sign(factors[: count // 2])
    return z.center + factors @ z.generators.T


@st.composite
def zonotope_pairs(draw: st.DrawFn, max_generators: int = 5) -> tuple[Zonotope, Zonotope]:
    """Two zonotopes of one (random) dimension."""
    n = draw(st.integers(1, 4))
    return (
        draw(zonotopes(dim=n, max_generators=max_generators)),
        draw(zonotopes(dim=n, max_generators=max_generators)),
    )


# ---------------------------------------------------------------- interval boxes (issue 11)
BOX_KINDS = ("generic", "critical", "zero", "wide", "tiny", "huge")


@st.composite
def interval_boxes(draw: st.DrawFn, kinds: tuple[str, ...] = BOX_KINDS) -> tuple[float, float]:
    """``(lo, hi)`` with ``lo <= hi``, drawn where enclosures break: generic boxes, boxes
    straddling a multiple of pi/2 (the extrema of sin/cos, the poles of tan) by a few ulp
    or a little more, boxes around 0, boxes wider than 2 pi, tiny and huge magnitudes."""
    kind = draw(st.sampled_from(kinds))
    if kind == "generic":
        lo = draw(st.floats(-50.0, 50.0))
        return lo, lo + draw(st.floats(0.0, 10.0))
    if kind == "critical":
        centre = draw(st.integers(-40, 40)) * (np.pi / 2)
        below = draw(st.sampled_from([0.0, 1e-15, 1e-9, 1e-3, 0.5]))
        above = draw(st.sampled_from([0.0, 1e-15, 1e-9, 1e-3, 0.5]))
        return centre - below * max(1.0, abs(centre)), centre + above * max(1.0, abs(centre))
    if kind == "zero":
        lo = draw(st.sampled_from([0.0, -0.0, -1e-300, -1e-8, -0.5, -3.0]))
        return lo, draw(st.sampled_from([0.0, 1e-300, 1e-8, 0.5, 3.0]))
    if kind == "wide":
        lo = draw(st.floats(-100.0, 100.0))
        return lo, lo + draw(st.floats(2 * np.pi, 30.0))
    exponent = draw(st.integers(-320, -5) if kind == "tiny" else st.integers(5, 300))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    lo = sign * float(10.0**exponent) * draw(st.floats(1.0, 9.0))
    width = abs(lo) * draw(st.sampled_from([0.0, 1e-12, 1e-3, 0.5]))
    return lo, lo + width


def box_samples(lo: float, hi: float, count: int, seed: int) -> list[float]:
    """The endpoints, their neighbouring floats inside the box, and uniform points."""
    rng = np.random.default_rng(seed)
    inner = [float(np.nextafter(lo, np.inf)), float(np.nextafter(hi, -np.inf))]
    points = [lo, hi, *(v for v in inner if lo <= v <= hi)]
    points += [float(v) for v in rng.uniform(lo, hi, count)] if np.isfinite(hi - lo) else []
    return [min(max(v, lo), hi) for v in points]
