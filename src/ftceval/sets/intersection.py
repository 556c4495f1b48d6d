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

ROUNDING_ULPS = 8  # relative float error covered by the box added to the Eq. (27) result


def _smallest(candidates: list[Zonotope]) -> Zonotope:
    with np.errstate(over="ignore"):  # an F-radius beyond 1e308 ranks last, as it should
        return min(candidates, key=lambda z: (z.frobenius_radius(), z.n_generators))


def intersect(first: Zonotope, second: Zonotope) -> Zonotope:
    """Over-approximate ``first ∩ second`` by Eq. (27) with the F-radius-optimal ``E``.

    Input: two zonotopes of the same dimension.
    Output: the smallest, by F-radius, of ``first``, ``second`` and ``Ẑ(E*)`` with
    ``E* = P2 (P1 + P2)^+``, ``Pi = Gi Gi'`` (pseudo-inverse when ``P1 + P2`` is singular;
    any ``E`` is sound). ``E*`` does not change when both ``Gi`` are divided by one number,
    so they are first divided by their largest entry (``Pi`` of generators near 1e160
    would overflow). When ``E*`` or ``Ẑ(E*)`` still is not finite (an ill-conditioned
    backward map: "SVD did not converge", "zonotope center must be finite"), the
    candidate is dropped: the smaller operand is returned, sound but not tightened.
    The result may be non-empty when the intersection is empty: test emptiness with
    :func:`ftceval.sets.containment.is_disjoint`.
    Soundness: contains the intersection, also in floating point: a box of a few ulps of the
    operands' magnitudes is added for the rounding of ``Ẑ(E*)``. Cost: O(n^3 + n^2 (g1 + g2)).
    """
    if first.dim != second.dim:
        raise ValueError(f"intersection of dims {first.dim} and {second.dim}")
    operands = [first, second]
    combined = _optimal_combination(first, second)
    return _smallest(operands if combined is None else [combined, *operands])


def _optimal_combination(first: Zonotope, second: Zonotope) -> Zonotope | None:
    """``Ẑ(E*)`` of :func:`intersect`, or ``None`` when it cannot be computed finitely."""
    g1, g2 = first.generators, second.generators
    unit = max(float(np.max(np.abs(g1), initial=0.0)), float(np.max(np.abs(g2), initial=0.0)))
    if not (np.isfinite(unit) and unit > 0.0):
        return None
    s1, s2 = g1 / unit, g2 / unit
    p1, p2 = s1 @ s1.T, s2 @ s2.T
    try:
        e = p2 @ np.linalg.pinv(p1 + p2)
    except np.linalg.LinAlgError:
        return None
    rest = np.eye(first.dim) - e
    center = e @ first.center + rest @ second.center
    generators = np.hstack([e @ g1, rest @ g2])
    if not (np.all(np.isfinite(center)) and np.all(np.isfinite(generators))):
        return None
    # outward rounding: the products above, and ``rest`` standing for I - E, are exact only
    # up to a few ulps of |E|(|c1| + |G1| 1) + |I - E|(|c2| + |G2| 1) per row
    size = np.abs(e) @ (np.abs(first.center) + np.abs(g1).sum(axis=1))
    size += np.abs(rest) @ (np.abs(second.center) + np.abs(g2).sum(axis=1))
    rounding = ROUNDING_ULPS * np.finfo(np.float64).eps * size + np.finfo(np.float64).tiny
    if not np.all(np.isfinite(rounding)):
        return None
    generators = np.hstack([generators, np.diag(rounding)])
    return Zonotope(center, generators).remove_zero_generators()


def intersect_strip(
    zonotope: Zonotope, normal: ArrayLike, middle: float, half_width: float
) -> Zonotope:
    """Over-approximate ``Z ∩ {x : |p'x - d| <= sigma}`` (Alamo et al. 2005, §6.1).

    For any ``lambda``: ``< c + lambda (d - p'c), [(I - lambda p') G, sigma lambda] >``
    contains the intersection; ``lambda = P p / (p' P p + sigma^2)`` with ``P = G G'``
    minimises its F-radius. The smaller of that and ``Z`` itself is returned (``Z`` alone
    when that ``lambda`` overflows, e.g. generators near 1e160).
    """
    p = as_vector(normal, "strip normal", zonotope.dim)
    g = zonotope.generators
    with np.errstate(over="ignore", invalid="ignore"):
        pp = g @ (g.T @ p)
        denominator = float(p @ pp) + half_width**2
        if not (np.isfinite(denominator) and denominator > 0.0):
            return zonotope  # any lambda is sound; Z itself when the optimal one overflows
        lam = pp / denominator
        center = zonotope.center + lam * (middle - float(p @ zonotope.center))
        gens = np.hstack([g - np.outer(lam, p @ g), (half_width * lam).reshape(-1, 1)])
    if not (np.all(np.isfinite(center)) and np.all(np.isfinite(gens))):
        return zonotope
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
