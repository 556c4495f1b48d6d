"""The 2-D polygon of a constrained zonotope (of a projection on two coordinates), traced by
support LPs with exact edges, never by sampling points (design §6).

Algorithm (vertex walking between support points): the maximisers along the four axis
directions are points of the boundary in counter-clockwise order. For two consecutive points
``p, q`` the support LP in the outward normal ``n`` of the segment either certifies it as an
edge (``upper h(n) <= n'p + tol``) or returns a new boundary point strictly beyond it, which
is inserted; each LP therefore finds a vertex or certifies an edge, O(edges) LPs in all.

Soundness: every vertex is a verified maximiser (a point of the set, rows within
``RESIDUAL_TOL``), so the polygon is inside the set; every edge is certified by a dual
bound, so the set is inside the polygon grown by ``gap`` (0 up to ``tol`` when all edges
were certified).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arrays import FloatArray
from .constrained import ConstrainedZonotope
from .constrained_lp import emptiness, support
from .containment import InconclusiveTestError

EDGE_TOL = 1e-9
MAX_LPS = 400


@dataclass(frozen=True)
class Polygon:
    """Counter-clockwise ``vertices`` (k, 2) (points of the set), the ``area`` (shoelace),
    ``gap``: the largest certified distance (along an edge normal) by which the set may
    extend beyond the drawn polygon (``<= EDGE_TOL`` scale when every edge was certified),
    ``lps`` used, and the certified half-planes ``normals @ x <= offsets`` (one per support
    LP) whose intersection contains the set."""

    vertices: FloatArray
    area: float
    gap: float
    lps: int
    normals: FloatArray
    offsets: FloatArray

    def outer_vertices(self) -> FloatArray:
        """Vertices of the certified outer polygon ``{x : normals @ x <= offsets}``: every
        pairwise intersection of the boundary lines that satisfies all half-planes (up to
        rounding). O(h^3) for ``h`` half-planes; the set is in their convex hull."""
        n, h = self.normals, self.offsets
        i, j = np.triu_indices(n.shape[0], 1)
        det = n[i, 0] * n[j, 1] - n[i, 1] * n[j, 0]
        ok = np.abs(det) > 1e-12
        i, j, det = i[ok], j[ok], det[ok]
        x = (h[i] * n[j, 1] - h[j] * n[i, 1]) / det
        y = (n[i, 0] * h[j] - n[j, 0] * h[i]) / det
        points = np.stack([x, y], axis=1)
        slack = 1e-9 * (1.0 + np.max(np.abs(points), axis=1, initial=0.0))
        feasible = np.all(points @ n.T <= h[None, :] + slack[:, None], axis=1)
        return np.asarray(points[feasible], dtype=np.float64)


def _maximiser(
    cz: ConstrainedZonotope, d: FloatArray, planes: list[tuple[FloatArray, float]]
) -> FloatArray:
    answer = support(cz, d)
    planes.append((d, answer.upper))
    if answer.maximiser is None:
        raise InconclusiveTestError(f"no verified support point in direction {d}")
    return answer.maximiser


def _shoelace(vertices: FloatArray) -> float:
    x, y = vertices[:, 0], vertices[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)


def _without_repeats(points: list[FloatArray], tol: float) -> FloatArray:
    """Drop repeated and collinear points of a closed CCW walk."""
    kept: list[FloatArray] = []
    for p in points:
        if not kept or np.max(np.abs(p - kept[-1])) > tol:
            kept.append(p)
    if len(kept) > 1 and np.max(np.abs(kept[0] - kept[-1])) <= tol:
        kept.pop()
    changed = len(kept) > 2
    while changed and len(kept) > 2:
        changed = False
        for i in range(len(kept)):
            a, b, c = kept[i - 1], kept[i], kept[(i + 1) % len(kept)]
            cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if abs(cross) <= tol * (1.0 + float(np.max(np.abs(c - a)))):
                kept.pop(i)
                changed = True
                break
    return np.array(kept, dtype=np.float64).reshape(-1, 2)


def polygon(cz: ConstrainedZonotope) -> Polygon:
    """The polygon of a 2-D CZ (see the module docstring). An empty set gives no vertices.

    Raises:
        ValueError: if ``cz`` is not 2-D.
        InconclusiveTestError: if a support LP gives no verified point, or emptiness
            cannot be decided.
    """
    if cz.dim != 2:
        raise ValueError(f"polygon needs a 2-D set, got dim {cz.dim}")
    status = emptiness(cz).status
    if status == "empty":
        return Polygon(np.zeros((0, 2)), 0.0, 0.0, 1, np.zeros((0, 2)), np.zeros(0))
    if status == "unknown":
        raise InconclusiveTestError("emptiness of the set to draw is undecided")
    axes = [np.array(v, dtype=np.float64) for v in ((1, 0), (0, 1), (-1, 0), (0, -1))]
    planes: list[tuple[FloatArray, float]] = []
    points = [_maximiser(cz, d, planes) for d in axes]
    lps = 5
    scale = 1.0 + float(np.max(np.abs(points)))
    tol = EDGE_TOL * scale
    gap = 0.0
    walk = list(points)
    i = 0
    while i < len(walk):
        p, q = walk[i], walk[(i + 1) % len(walk)]
        edge = q - p
        length = float(np.linalg.norm(edge))
        if length <= tol:
            i += 1
            continue
        normal = np.array([edge[1], -edge[0]]) / length
        if lps >= MAX_LPS:
            upper = support(cz, normal).upper
            planes.append((normal, upper))
            gap = max(gap, upper - float(normal @ p))
            i += 1
            continue
        point = _maximiser(cz, normal, planes)
        upper = planes[-1][1]
        lps += 1
        if float(normal @ point) > float(normal @ p) + tol:
            walk.insert(i + 1, point)
            continue
        gap = max(gap, upper - float(normal @ p))
        i += 1
    vertices = _without_repeats(walk, tol)
    area = _shoelace(vertices) if vertices.shape[0] >= 3 else 0.0
    normals = np.array([d for d, _ in planes], dtype=np.float64)
    offsets = np.array([u for _, u in planes], dtype=np.float64)
    return Polygon(vertices, area, max(gap, 0.0), lps, normals, offsets)
