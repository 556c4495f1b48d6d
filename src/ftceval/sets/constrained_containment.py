"""Three-valued containment ``inner ⊆ outer`` with ``outer`` a constrained zonotope and
``inner`` a box, zonotope or constrained zonotope (design §6), each answer with its evidence.

- *contained* is proven by an affine certificate (Sadraddini & Tedrake 2019, Thm. 1 for
  AH-polytopes, written for equality-constrained factor sets): a map ``eta = Gamma xi + beta``
  that sends every factor ``xi`` of ``inner`` to a factor ``eta`` of ``outer`` giving the
  same point. Sufficient, not necessary.
- in 2-D, *contained* is also proven by the certified outer polygon of ``inner``
  (:mod:`.constrained_polygon`): its vertices inside ``outer`` (convexity). Complete up to
  the LP tolerances, where the affine map is only sufficient.
- *not contained* is proven by a point of ``inner`` certified outside ``outer``: a vertex
  (inner zonotopes with few generators, or a 2-D polygon vertex, which make the test
  exact), or the maximiser of ``inner`` along a direction ``d`` with
  ``h_inner(d) > h_outer(d)`` (certified bounds).
- otherwise *unknown*.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix, identity, kron

from ._arrays import FloatArray
from .constrained import ConstrainedZonotope
from .constrained_lp import membership, support
from .constrained_polygon import polygon
from .containment import (
    NORM_TOL,
    RESIDUAL_TOL,
    VERTEX_LIMIT,
    ContainmentResult,
    ContainmentStatus,
    min_row_norm,
)
from .zonotope import Zonotope

N_RANDOM_DIRECTIONS = 16


@dataclass(frozen=True)
class AffineCertificate:
    """``eta = gamma xi + beta`` with multipliers ``m`` (n, r_in) and ``n`` (r_out, r_in):

    ``G_out gamma = G_in + m A_in``, ``G_out beta = c_in - c_out - m b_in``,
    ``A_out gamma = n A_in``, ``A_out beta = b_out - n b_in``, and every row of
    ``[gamma, beta]`` has 1-norm ``<= 1 + NORM_TOL``. For ``xi`` with ``A_in xi = b_in`` and
    ``|xi| <= 1`` this gives ``A_out eta = b_out``, ``|eta| <= 1`` and
    ``c_out + G_out eta = c_in + G_in xi``: every point of ``inner`` is in ``outer``.
    """

    gamma: FloatArray
    beta: FloatArray
    m: FloatArray
    n: FloatArray


@dataclass(frozen=True)
class ConstrainedContainment(ContainmentResult[AffineCertificate]):
    """The constrained test's answer: its certificate is an :class:`AffineCertificate`. A
    class, not a subscripted alias, so that ``isinstance`` works on it."""


def _as_constrained(value: ConstrainedZonotope | Zonotope) -> ConstrainedZonotope:
    if isinstance(value, Zonotope):
        return ConstrainedZonotope.from_zonotope(value)
    return value


def affine_certificate(
    outer: ConstrainedZonotope, inner: ConstrainedZonotope
) -> AffineCertificate | None:
    """The LP of :class:`AffineCertificate`, minimising the largest row 1-norm ``s`` of
    ``[gamma, beta]``; the certificate is returned only if it re-checks in numpy (residuals
    within ``RESIDUAL_TOL``, ``s <= 1 + NORM_TOL``). Sound, not complete.

    In matrix form, with ``L = [G_out; A_out]``, ``C = [A_in, -b_in]``, ``P = [gamma, beta]``
    and ``R = [m; n]``: ``L P - R C = [[G_in, c_in - c_out], [0, b_out]]``.
    Cost: one sparse LP with ``2 g_out (g_in + 1) + (n + r_out) r_in + 1`` variables.
    """
    g_out, g_in, r_in = outer.n_generators, inner.n_generators, inner.n_constraints
    if g_out == 0:
        return None
    dim, r_out = outer.dim, outer.n_constraints
    lifted = np.vstack([outer.generators, outer.A])
    rows = dim + r_out
    rhs = np.vstack(
        [
            np.hstack([inner.generators, (inner.center - outer.center)[:, None]]),
            np.hstack([np.zeros((r_out, g_in)), outer.b[:, None]]),
        ]
    )
    c_in = np.hstack([inner.A, -inner.b[:, None]])
    # row-major vec: vec(R C) = kron(I_rows, C') vec(R)
    free = -kron(identity(rows), csr_matrix(c_in.T), format="csr")
    solved = min_row_norm(lifted, free, rhs)
    if solved is None:
        return None
    p, r = solved[0], solved[1].reshape(rows, r_in)
    residual = float(np.max(np.abs(lifted @ p - r @ c_in - rhs), initial=0.0))
    scale = 1.0 + float(np.max(np.abs(rhs), initial=0.0)) + float(np.max(np.abs(lifted)))
    if residual > RESIDUAL_TOL * scale:
        return None
    return AffineCertificate(p[:, :g_in], p[:, g_in], r[:dim], r[dim:])


def _directions(dim: int) -> FloatArray:
    rng = np.random.default_rng(20260102)
    return np.vstack([np.eye(dim), -np.eye(dim), rng.standard_normal((N_RANDOM_DIRECTIONS, dim))])


def _vertices(inner: ConstrainedZonotope) -> FloatArray | None:
    """All sign vertices of an unconstrained ``inner`` with few generators, else ``None``."""
    if inner.n_constraints or inner.n_generators > VERTEX_LIMIT:
        return None
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=inner.n_generators)))
    return np.asarray(inner.center + signs @ inner.generators.T, dtype=np.float64)


def polygon_containment(
    outer: ConstrainedZonotope, inner: ConstrainedZonotope
) -> ConstrainedContainment:
    """2-D ``inner ⊆ outer`` by polygons: *contained* when every vertex of the certified
    outer polygon of ``inner`` is certified in ``outer``; *not contained* when a vertex of
    its inner polygon (a point of ``inner``) is certified outside; else *unknown*.
    Cost: O(edges) support LPs and one membership LP per vertex.

    Raises:
        ValueError: if the sets are not 2-D.
    """
    if inner.dim != 2 or outer.dim != 2:
        raise ValueError("polygon containment needs 2-D sets")
    shape = polygon(inner)
    for vertex in shape.vertices:
        if membership(outer, vertex).outside:
            return ConstrainedContainment("not_contained", "polygon", None, vertex)
    corners = shape.outer_vertices()
    if shape.vertices.shape[0] and not corners.shape[0]:
        return ConstrainedContainment("unknown", "polygon")
    if all(membership(outer, v).inside for v in corners):
        return ConstrainedContainment("contained", "polygon")
    return ConstrainedContainment("unknown", "polygon")


def contains(
    outer: ConstrainedZonotope, inner: ConstrainedZonotope | Zonotope
) -> ConstrainedContainment:
    """Three-valued ``inner ⊆ outer``, cheapest complete answer first.

    1. ``inner`` a point: certified membership (exact).
    2. 2-D: :func:`polygon_containment` (exact up to the tolerances), when it decides.
    3. :func:`affine_certificate`: *contained*.
    4. ``inner`` a zonotope with at most ``VERTEX_LIMIT`` generators: every vertex by
       certified membership (exact both ways: ``outer`` is convex).
    5. axes and seeded random directions: certified ``lower h_inner(d) > upper h_outer(d)``
       proves *not contained*, with the maximiser of ``inner`` as the witness point.
    6. else *unknown*.
    Cost: one certificate LP, then up to ``2^VERTEX_LIMIT`` membership LPs or ``2 (2 n + 16)``
    support LPs.
    """
    small = _as_constrained(inner)
    if small.dim != outer.dim:
        raise ValueError(f"containment of dim {small.dim} in dim {outer.dim}")
    points = _vertices(small)
    if points is not None and points.shape[0] == 1:
        answer = membership(outer, points[0])
        status: ContainmentStatus = {
            "inside": "contained",
            "outside": "not_contained",
            "unknown": "unknown",
        }[answer.status]  # type: ignore[assignment]
        witness = points[0].copy() if answer.outside else None
        return ConstrainedContainment(status, "point", None, witness)
    if small.dim == 2:
        drawn = polygon_containment(outer, small)
        if drawn.status != "unknown":
            return drawn
    certificate = affine_certificate(outer, small)
    if certificate is not None:
        return ConstrainedContainment("contained", "affine-map", certificate)
    if points is not None:
        undecided = False
        for vertex in points:
            answer = membership(outer, vertex)
            if answer.outside:
                return ConstrainedContainment("not_contained", "vertices", None, vertex)
            undecided = undecided or not answer.inside
        if not undecided:
            return ConstrainedContainment("contained", "vertices")
    scale = (
        1.0
        + float(np.max(np.abs(outer.center)))
        + float(np.max(np.abs(outer.generators), initial=0.0))
    )
    for d in _directions(outer.dim):
        low = support(small, d)
        if low.maximiser is None:
            continue
        gap = low.lower - support(outer, d).upper
        if gap > NORM_TOL * scale * float(np.linalg.norm(d)):
            return ConstrainedContainment("not_contained", "support", None, low.maximiser, d.copy())
    return ConstrainedContainment("unknown", "exhausted")
