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
