"""Choosing among sound enclosures: every candidate contains the set being enclosed; the one
with the smallest interval hull (in units of the state box) is kept."""

from __future__ import annotations

import numpy as np

from ..sets import Zonotope


def mean_width(zonotope: Zonotope, scale: np.ndarray) -> float:
    """Proportional to the mean width of the zonotope in units of ``scale`` (the state box
    widths): ``sum_i ||g_i / scale||_2``. Mean width is monotone under inclusion, so a set
    inside another never measures larger; the scaling keeps a wide, unimportant coordinate
    from hiding a tight one."""
    return float(np.sum(np.linalg.norm(zonotope.generators / scale[:, None], axis=0)))


def smallest(candidates: list[Zonotope], scale: np.ndarray) -> Zonotope:
    """The candidate of least :func:`mean_width`. Every candidate must contain the set
    being enclosed, so the choice affects tightness only."""
    return min(candidates, key=lambda z: (mean_width(z, scale), z.n_generators))


def intersect_sets(first: Zonotope, second: Zonotope, scale: np.ndarray) -> Zonotope:
    """Sound enclosure of ``first ∩ second``: the smallest (:func:`smallest`) of the two
    operands themselves, Eq. (27) with the F-radius-optimal ``E``, and the two box-strip
    intersections (each operand cut by the other's interval hull). All contain the
    intersection."""
    h1, h2 = first.interval_hull(), second.interval_hull()
    lo, hi = np.maximum(h1[0], h2[0]), np.minimum(h1[1], h2[1])
    candidates = [
        first,
        second,
        first.intersect(second),
        first.intersect_bounds(*h2),
        second.intersect_bounds(*h1),
    ]
    if np.all(lo <= hi) and (_is_box(first) or _is_box(second)):
        # a box operand: the intersection is inside (other's hull) ∩ box as well
        candidates.append(Zonotope.from_bounds(lo, hi))
    return smallest(candidates, scale)


def _is_box(z: Zonotope) -> bool:
    g = z.remove_zero_generators().generators
    return bool(np.all(np.count_nonzero(g, axis=0) <= 1))
