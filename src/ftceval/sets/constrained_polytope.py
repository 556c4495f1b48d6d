"""The polytope of a constrained zonotope in 3 or 4 dimensions, traced by support LPs with
certified facets (design §6): the n-D counterpart of :mod:`.constrained_polygon`.

Algorithm (facet certification of the inner hull): start from the maximisers along the
``± e_i``; then, while the convex hull of the points found has a facet not yet certified,
solve the support LP in its outward normal ``a``: either a verified maximiser lies beyond
the facet (``a'x > b + tol``: a new point, and the hull is rebuilt) or the dual bound
certifies the facet (``upper h(a) <= b + tol``). Every LP finds a vertex or certifies a
facet, so the cost is O(vertices + facets) LPs, capped by :data:`MAX_LPS`.

Soundness: every point is a verified maximiser (a point of the set, rows within
``RESIDUAL_TOL``), so their hull is inside the set; every support LP records a certified
half-space ``a'x <= upper h(a)``, so the set is inside their intersection (whether or not
every facet was certified before the cap).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ._arrays import FloatArray
from .constrained import ConstrainedZonotope
from .constrained_lp import support

if TYPE_CHECKING:
    from scipy.spatial import ConvexHull

FACET_TOL = 1e-9
MAX_LPS = 600
MIN_DIM, MAX_DIM = 3, 4


@dataclass(frozen=True)
class Polytope:
    """``vertices`` (k, n): verified points of the set (their hull is inside it); the
    certified half-spaces ``normals @ x <= offsets`` (their intersection contains it);
    ``complete``: every facet of the hull of ``vertices`` was certified (within
    ``FACET_TOL`` scale), so the two polytopes agree up to that tolerance; ``lps`` used."""

    vertices: FloatArray
    normals: FloatArray
    offsets: FloatArray
    complete: bool
    lps: int

    def outer_vertices(self) -> FloatArray:
        """Vertices of the certified outer polytope ``{x : normals @ x <= offsets}``, which
        contains the set, by half-space intersection around the centroid of ``vertices``
        (strictly inside when the points span R^n). No vertices (shape (0, n)) when the
        points are degenerate or qhull fails: no outer polytope is claimed then."""
        dim = self.vertices.shape[1]
        none = np.zeros((0, dim))
        if self.vertices.shape[0] <= dim:
            return none
        centre = self.vertices.mean(axis=0)
        slack = self.offsets - self.normals @ centre
        if np.any(slack <= 0):
            return none
        from scipy.spatial import HalfspaceIntersection, QhullError  # only where outlines are drawn

        try:
            cut = HalfspaceIntersection(np.hstack([self.normals, -self.offsets[:, None]]), centre)
        except QhullError:
            return none
        return np.asarray(cut.intersections, dtype=np.float64)


def _hull(points: FloatArray) -> ConvexHull | None:
    from scipy.spatial import ConvexHull, QhullError  # qhull is loaded where it is used

    try:
        return ConvexHull(points)
    except QhullError:  # fewer than n + 1 affinely independent points: a flat set
        return None


def polytope(cz: ConstrainedZonotope) -> Polytope:
    """The polytope of a non-empty ``cz`` of dimension 3 or 4 (module docstring). A flat set
    (its points span less than R^n), an LP without a verified maximiser or the LP cap give
    an incomplete result, still sound both ways.

    Raises:
        ValueError: if ``cz`` is not of dimension 3 or 4.
    """
    dim = cz.dim
    if not MIN_DIM <= dim <= MAX_DIM:
        raise ValueError(f"polytope needs a set of dimension {MIN_DIM}..{MAX_DIM}, got {dim}")
    normals: list[FloatArray] = []
    offsets: list[float] = []
    points: list[FloatArray] = []

    def probe(d: FloatArray) -> FloatArray | None:
        answer = support(cz, d)
        normals.append(d)
        offsets.append(answer.upper)
        return answer.maximiser

    for d in np.vstack([np.eye(dim), -np.eye(dim)]):
        found = probe(d)
        if found is None:
            return _result(points, normals, offsets, False, dim)
        points.append(found)
    certified: set[tuple[float, ...]] = set()
    scale = 1.0 + float(np.max(np.abs(points)))
    tol = FACET_TOL * scale
    while len(normals) < MAX_LPS:
        hull = _hull(np.array(points))
        if hull is None:
            return _result(points, normals, offsets, False, dim)
        fresh = []
        for equation in hull.equations:
            key = tuple(np.round(equation / scale, 10))
            if key not in certified:
                fresh.append((key, equation))
        if not fresh:
            return _result(points, normals, offsets, True, dim)
        for key, equation in fresh:
            if len(normals) >= MAX_LPS:
                break
            normal, bound = equation[:-1], -float(equation[-1])
            found = probe(normal)
            if found is None:
                return _result(points, normals, offsets, False, dim)
            if float(normal @ found) > bound + tol:
                points.append(found)
            elif offsets[-1] <= bound + tol:
                certified.add(key)
    return _result(points, normals, offsets, False, dim)


def _result(
    points: list[FloatArray],
    normals: list[FloatArray],
    offsets: list[float],
    complete: bool,
    dim: int,
) -> Polytope:
    return Polytope(
        np.array(points, dtype=np.float64).reshape(-1, dim),
        np.array(normals, dtype=np.float64).reshape(-1, dim),
        np.array(offsets, dtype=np.float64),
        complete,
        len(normals),
    )
