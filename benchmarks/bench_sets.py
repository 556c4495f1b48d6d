"""Set-core benchmarks: each operation at dim 3, 10 and 50 with order 5."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ftceval.sets import IntervalMatrix, Zonotope

Benchmark = tuple[str, Callable[[], Any], int]


def _random_zonotope(rng: np.random.Generator, n: int, order: int) -> Zonotope:
    return Zonotope(rng.standard_normal(n), rng.standard_normal((n, order * n)))


def set_benchmarks() -> Iterator[Benchmark]:
    rng = np.random.default_rng(0)
    for n in (3, 10, 50):
        z = _random_zonotope(rng, n, 5)
        other = _random_zonotope(rng, n, 5)
        m = rng.standard_normal((n, n))
        im = IntervalMatrix(m - 0.01, m + 0.01)
        box_lo, box_hi = z.interval_hull()
        lo, hi = box_lo * 0.5, box_hi * 0.5
        inside = z.center + z.generators @ rng.uniform(-0.5, 0.5, z.n_generators)
        small = Zonotope(z.center, 0.01 * rng.standard_normal((n, n)))
        label = f"sets/dim{n:02d}/order5"
        yield f"{label}/linear_map", lambda z=z, m=m: z.linear_map(m), 50
        yield f"{label}/minkowski_sum", lambda z=z, o=other: z + o, 50
        yield f"{label}/interval_matrix_map", lambda z=z, im=im: im @ z, 50
        yield f"{label}/reduce_girard_to_order2", lambda z=z: z.reduce(2, "girard"), 50
        yield f"{label}/reduce_combastel_to_order2", lambda z=z: z.reduce(2, "combastel"), 50
        yield f"{label}/intersect", lambda z=z, o=other: z.intersect(o), 20
        yield f"{label}/intersect_bounds", lambda z=z, lo=lo, hi=hi: z.intersect_bounds(lo, hi), 20
        yield f"{label}/contains_point", lambda z=z, x=inside: z.contains_point(x), 20
        yield f"{label}/is_disjoint", lambda z=z, o=other: z.is_disjoint(o), 20
        if n <= 10:  # the Sadraddini–Tedrake LP has 2 g_out (g_in + 1) variables
            yield f"{label}/contains_zonotope", lambda z=z, s=small: z.contains(s), 5
