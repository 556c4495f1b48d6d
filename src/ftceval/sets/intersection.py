"""Sound zonotope over-approximations of intersections (paper, Property 6.3, Eq. (27)).

For any matrix ``E``, ``Z1 ∩ Z2 ⊆ < E c1 + (I-E) c2, [E G1, (I-E) G2] >``: a point of both
sets is ``x = E x + (I-E) x`` with each part written in its own set's generators. Every choice
of ``E`` is therefore sound; the choice only decides tightness.

Size measure (documented, used to keep the best candidate): the F-radius ``||G||_F`` of the
generator matrix, which is what the closed-form ``E*`` minimises (Alamo et al. 2005).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._arrays import as_vector
from .zonotope import Zonotope


def _smallest(candidates: list[Zonotope]) -> Zonotope:
    return min(candidates, key=lambda z: (z.frobenius_radius(), z.n_generators))


def intersect(first: Zonotope, second: Zonotope) -> Zonotope:
    """Over-approximate ``first ∩ second`` by Eq. (27) with the F-radius-optimal ``E``.

    Input: two zonotopes of the same dimension.
    Output: the smallest, by F-radius, of ``first``, ``second`` and ``Ẑ(E*)`` with
    ``E* = P2 (P1 + P2)^+``, ``Pi = Gi Gi'`` (pseudo-inverse when ``P1 + P2`` is singular;
    any ``E`` is sound). The result may be non-empty when the intersection is empty: test
    emptiness with :func:`ftceval.sets.containment.is_disjoint`.
    Soundness: contains the intersection. Cost: O(n^3 + n^2 (g1 + g2)).
    """
    if first.dim != second.dim:
        raise ValueError(f"intersection of dims {first.dim} and {second.dim}")
    g1, g2 = first.generators, second.generators
    p1, p2 = g1 @ g1.T, g2 @ g2.T
    e = p2 @ np.linalg.pinv(p1 + p2)
    rest = np.eye(first.dim) - e
    combined = Zonotope(
        e @ first.center + rest @ second.center, np.hstack([e @ g1, rest @ g2])
    ).remove_zero_generators()
    return _smallest([combined, first, second])


def intersect_strip(
    zonotope: Zonotope, normal: ArrayLike, middle: float, half_width: float
) -> Zonotope:
    """Over-approximate ``Z ∩ {x : |p'x - d| <= sigma}`` (Alamo et al. 2005, §6.1).

    For any ``lambda``: ``< c + lambda (d - p'c), [(I - lambda p') G, sigma lambda] >``
    contains the intersection; ``lambda = P p / (p' P p + sigma^2)`` with ``P = G G'``
    minimises its F-radius. The smaller of that and ``Z`` itself is returned.
    """
    p = as_vector(normal, "strip normal", zonotope.dim)
    g = zonotope.generators
    pp = g @ (g.T @ p)
    denominator = float(p @ pp) + half_width**2
    if denominator <= 0.0:
        return zonotope
    lam = pp / denominator
    center = zonotope.center + lam * (middle - float(p @ zonotope.center))
    gens = np.hstack([g - np.outer(lam, p @ g), (half_width * lam).reshape(-1, 1)])
    return _smallest([Zonotope(center, gens).remove_zero_generators(), zonotope])


def intersect_bounds(zonotope: Zonotope, lower: ArrayLike, upper: ArrayLike) -> Zonotope:
    """Over-approximate ``Z ∩ [lower, upper]`` one coordinate strip at a time.

    Bounds may be ``±inf`` (that side is not constrained; a strip with an infinite side is a
    half-space and is skipped, which stays sound). Strips that do not cut the current interval
    hull are skipped. The strip result then competes (by F-radius) with the box
    ``hull(Z) ∩ [lower, upper]``, which contains the intersection too.
    Soundness: contains the intersection (each strip step does).
    Cost: O(n^2 g) per cutting strip.
    """
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    if lo.shape != (zonotope.dim,) or hi.shape != (zonotope.dim,):
        raise ValueError(f"bounds must have length {zonotope.dim}")
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise ValueError("bounds must be ordered numbers (lower <= upper, no NaN)")
    result = zonotope
    for i in range(zonotope.dim):
        if not (np.isfinite(lo[i]) and np.isfinite(hi[i])):
            continue
        h_lo, h_hi = result.interval_hull()
        if h_lo[i] >= lo[i] and h_hi[i] <= hi[i]:
            continue
        normal = np.zeros(zonotope.dim)
        normal[i] = 1.0
        result = intersect_strip(result, normal, (lo[i] + hi[i]) / 2.0, (hi[i] - lo[i]) / 2.0)
    if result is zonotope:
        return zonotope
    # Z ∩ B ⊆ hull(Z) ∩ B as well; a box is sometimes the smaller enclosure.
    h_lo, h_hi = zonotope.interval_hull()
    box_lo, box_hi = np.maximum(h_lo, lo), np.minimum(h_hi, hi)
    if np.any(box_lo > box_hi):  # empty: any zonotope is sound; keep the strip result
        return result
    return _smallest([result, Zonotope.from_bounds(box_lo, box_hi)])
