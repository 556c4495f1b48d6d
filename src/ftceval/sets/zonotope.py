"""The zonotope ``<c, G> = {c + G xi : ||xi||_inf <= 1}`` (paper, Appendix, Definition 6.2).

A :class:`Zonotope` is an immutable value: its arrays are read-only and every operation returns
a new zonotope. Operations that are exact say so; those that over-approximate say in which
direction (they always *contain* the true set). The order reduction, intersection and LP tests
live in their own modules (:mod:`.reduction`, :mod:`.intersection`, :mod:`.containment`) and are
reachable here as methods.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..rounding import difference_up
from ._arrays import FloatArray, GeneratorShape, as_matrix, as_vector

if TYPE_CHECKING:
    from .containment import PointMembership, ZonotopeContainment

ReductionMethod = Literal["girard", "combastel"]


@dataclass(frozen=True, eq=False, init=False)
class Zonotope(GeneratorShape):
    """A zonotope ``<c, G>`` with centre ``c`` (n,) and generator matrix ``G`` (n, g).

    ``g = 0`` is allowed: the zonotope is then the single point ``c``.

    >>> import numpy as np
    >>> box = Zonotope.from_bounds([-1, -1], [1, 1])
    >>> box.support([1, 1])
    2.0
    >>> box.membership([2.0, 0.0]).status  # certified by a primal/dual LP pair
    'outside'
    >>> lower, upper = (np.array([[1, 1], [0, 1]]) @ box).interval_hull()
    >>> lower.tolist(), upper.tolist()
    ([-2.0, -1.0], [2.0, 1.0])

    Raises:
        ValueError: on NaN/Inf entries or shapes that do not match.
    """

    center: FloatArray
    generators: FloatArray

    def __init__(self, center: ArrayLike, generators: ArrayLike | None = None) -> None:
        c = as_vector(center, "zonotope center")
        if generators is None:
            g = np.zeros((c.shape[0], 0))
            g.setflags(write=False)
        else:
            g = np.asarray(generators, dtype=np.float64)
            if g.ndim == 2 and g.shape[1] == 0 and g.shape[0] == c.shape[0]:
                g = g.copy()
                g.setflags(write=False)
            else:
                g = as_matrix(generators, "zonotope generators")
        if g.shape[0] != c.shape[0]:
            raise ValueError(
                f"zonotope generators must have {c.shape[0]} rows (the centre's length), "
                f"got shape {g.shape}"
            )
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "generators", g)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_bounds(cls, lower: ArrayLike, upper: ArrayLike) -> Zonotope:
        """The box ``[lower, upper]`` as a zonotope that contains it in exact arithmetic: the
        centre is the float midpoint, each radius the least float that reaches both bounds
        from it (:func:`ftceval.rounding.difference_up`), so a side is at most an ulp wider
        than the box where ``(lower + upper) / 2`` is not a float, and exact where it is.
        Zero-width sides give no generator.

        >>> box = Zonotope.from_bounds([0.1], [0.7])  # 0.4 - 0.3 rounds below 0.1
        >>> bool(box.center[0] - box.generators[0, 0] <= 0.1)
        True

        Raises:
            ValueError: if a lower bound exceeds its upper bound, or the lengths differ.
        """
        lo = as_vector(lower, "lower bound")
        hi = as_vector(upper, "upper bound", lo.shape[0])
        if np.any(lo > hi):
            bad = [int(i) for i in np.flatnonzero(lo > hi)]
            raise ValueError(f"lower bound exceeds upper bound at index {bad}")
        centre = np.where(lo == hi, lo, 0.5 * lo + 0.5 * hi)  # no overflow near the float max
        radius = np.maximum(difference_up(hi, centre), difference_up(centre, lo))
        keep = lo < hi
        return cls(centre, np.diag(radius)[:, keep])

    @classmethod
    def point(cls, x: ArrayLike) -> Zonotope:
        """The singleton ``{x}``."""
        return cls(x)

    # ----------------------------------------------------------------- properties
    def __repr__(self) -> str:
        return f"Zonotope(dim={self.dim}, n_generators={self.n_generators})"

    # ----------------------------------------------------------------- exact maps
    def linear_map(self, matrix: ArrayLike) -> Zonotope:
        """Image ``M <c, G> = <M c, M G>`` (Property 6.1; exact). ``M`` may be rectangular."""
        m = as_matrix(matrix, "linear map")
        if m.shape[1] != self.dim:
            raise ValueError(f"linear map has {m.shape[1]} columns, zonotope has dim {self.dim}")
        return Zonotope(m @ self.center, m @ self.generators)

    def __rmatmul__(self, matrix: ArrayLike) -> Zonotope:
        return self.linear_map(matrix)

    def __add__(self, other: Zonotope | ArrayLike) -> Zonotope:
        """Minkowski sum with a zonotope (Definition 6.1; exact) or translation by a vector."""
        if isinstance(other, Zonotope):
            if other.dim != self.dim:
                raise ValueError(f"Minkowski sum of dims {self.dim} and {other.dim}")
            return Zonotope(
                self.center + other.center, np.hstack([self.generators, other.generators])
            )
        shift = as_vector(other, "translation", self.dim)
        return Zonotope(self.center + shift, self.generators)

    __radd__ = __add__

    def __sub__(self, other: ArrayLike) -> Zonotope:
        """Translation by ``-v``. (``Z1 - Z2`` is ambiguous between Minkowski sum with ``-Z2``
        and Pontryagin difference, so it is refused: write ``Z1 + (-Z2)``.)"""
        if isinstance(other, Zonotope):
            raise TypeError("Z1 - Z2 is ambiguous; write Z1 + (-Z2) for the Minkowski sum")
        return self + (-as_vector(other, "translation", self.dim))

    def __neg__(self) -> Zonotope:
        """Point reflection ``-Z = <-c, G>`` (generators are sign-symmetric)."""
        return Zonotope(-self.center, self.generators)

    def project(self, dims: Sequence[int]) -> Zonotope:
        """Projection on the coordinates ``dims`` (exact)."""
        index = list(dims)
        if not index or any(not 0 <= i < self.dim for i in index):
            raise ValueError(f"projection dims {index} out of range for dim {self.dim}")
        return Zonotope(self.center[index], self.generators[index, :])

    def remove_zero_generators(self, tol: float = 0.0) -> Zonotope:
        """Drop generators whose infinity norm is ``<= tol`` (exact for ``tol = 0``; for
        ``tol > 0`` the dropped ones are boxed into the centre's neighbourhood, so the result
        still contains ``Z``)."""
        norms = np.max(np.abs(self.generators), axis=0) if self.n_generators else np.zeros(0)
        keep = norms > tol
        if tol == 0.0 or not np.any(~keep):
            return Zonotope(self.center, self.generators[:, keep])
        boxed = np.sum(np.abs(self.generators[:, ~keep]), axis=1)
        extra = np.diag(boxed)[:, boxed > 0]
        return Zonotope(self.center, np.hstack([self.generators[:, keep], extra]))

    # ----------------------------------------------------------------- bounds
    def radius(self) -> FloatArray:
        """Half-widths of the interval hull, ``|G| 1`` (Definition 6.3)."""
        return np.asarray(np.sum(np.abs(self.generators), axis=1), dtype=np.float64)

    def interval_hull(self) -> tuple[FloatArray, FloatArray]:
        """The smallest box containing ``Z``: ``c -/+ |G| 1`` (Definition 6.3; exact)."""
        r = self.radius()
        return self.center - r, self.center + r

    def support(self, direction: ArrayLike) -> float:
        """Support function ``h_Z(d) = d'c + ||G' d||_1`` (exact)."""
        d = as_vector(direction, "direction", self.dim)
        return float(d @ self.center + np.sum(np.abs(d @ self.generators)))

    def frobenius_radius(self) -> float:
        """``||G||_F``, the size measure the F-radius-optimal intersection minimises."""
        return float(np.linalg.norm(self.generators))

    # ----------------------------------------------------------------- 2-D geometry
    def vertices_2d(self) -> FloatArray:
        """Vertices of a 2-D zonotope, counter-clockwise, shape (k, 2), ``k <= 2 g``.

        Algorithm: orient every generator into the upper half plane, sort by angle
        (O(g log g)), and walk the boundary from the lowest vertex ``c - sum(g)`` adding
        ``2 g_i`` in angle order, then subtracting them. No convex hull is computed. Parallel
        generators are merged first, so the polygon has no collinear repeated vertices.
        """
        if self.dim != 2:
            raise ValueError(f"vertices_2d needs a 2-D zonotope, got dim {self.dim}")
        g = self.remove_zero_generators().generators
        if g.shape[1] == 0:
            return self.center.reshape(1, 2).copy()
        flip = (g[1] < 0) | ((g[1] == 0) & (g[0] < 0))
        g = np.where(flip, -g, g)
        angles = np.arctan2(g[1], g[0])
        order = np.argsort(angles, kind="stable")
        g, angles = g[:, order], angles[order]
        # merge parallel generators (same angle) so that vertices are distinct
        merged: list[FloatArray] = []
        last_angle = None
        for k in range(g.shape[1]):
            if last_angle is not None and abs(angles[k] - last_angle) < 1e-12:
                merged[-1] = merged[-1] + g[:, k]
            else:
                merged.append(g[:, k].copy())
                last_angle = float(angles[k])
        steps = np.array(merged).T
        start = self.center - np.sum(steps, axis=1)
        walk = np.hstack([2.0 * steps, -2.0 * steps])
        points = start[:, None] + np.cumsum(walk, axis=1)
        vertices = np.roll(points, 1, axis=1).T
        # generators negligible against the set's size (relative 1e-12) would give repeated
        # vertices; those are dropped, which moves the polygon by at most that much
        scale = 1.0 + float(np.max(np.abs(vertices)))
        step = np.max(np.abs(vertices - np.roll(vertices, 1, axis=0)), axis=1)
        distinct = step > 1e-12 * scale
        if not np.any(distinct):
            return self.center.reshape(1, 2).copy()
        return np.asarray(vertices[distinct], dtype=np.float64)

    def area(self) -> float:
        """Area of a 2-D zonotope: ``4 * sum_{i<j} |det(g_i, g_j)|`` (exact)."""
        if self.dim != 2:
            raise ValueError(f"area needs a 2-D zonotope, got dim {self.dim}")
        g = self.generators
        det = np.abs(np.outer(g[0], g[1]) - np.outer(g[1], g[0]))
        return float(2.0 * np.sum(det))  # the full matrix counts each pair twice

    # ----------------------------------------------------------------- delegated operations
    def reduce(self, order: float, method: ReductionMethod = "girard") -> Zonotope:
        """Order reduction to at most ``order * dim`` generators; the result contains ``Z``.
        See :func:`ftceval.sets.reduction.reduce_order`."""
        from .reduction import reduce_order

        return reduce_order(self, order, method)

    def intersect(self, other: Zonotope) -> Zonotope:
        """Sound over-approximation of ``Z ∩ other`` (Eq. (27)).
        See :func:`ftceval.sets.intersection.intersect`."""
        from .intersection import intersect

        return intersect(self, other)

    def intersect_bounds(self, lower: ArrayLike, upper: ArrayLike) -> Zonotope:
        """Sound over-approximation of ``Z ∩ [lower, upper]``, strip by strip.
        See :func:`ftceval.sets.intersection.intersect_bounds`."""
        from .intersection import intersect_bounds

        return intersect_bounds(self, lower, upper)

    def membership(self, x: ArrayLike) -> PointMembership:
        """Three-valued, certified point membership. See :func:`.containment.point_membership`."""
        from .containment import point_membership

        return point_membership(self, x)

    def contains_point(self, x: ArrayLike) -> bool:
        """Exact point membership by LP (up to the documented tolerance).
        See :func:`ftceval.sets.containment.contains_point`."""
        from .containment import contains_point

        return contains_point(self, x)

    def is_disjoint(self, other: Zonotope) -> bool:
        """Exact emptiness test of ``Z ∩ other`` by LP.
        See :func:`ftceval.sets.containment.is_disjoint`."""
        from .containment import is_disjoint

        return is_disjoint(self, other)

    def contains(self, inner: Zonotope) -> ZonotopeContainment:
        """Three-valued containment ``inner ⊆ Z`` with certificate or witness.
        See :func:`ftceval.sets.containment.contains`."""
        from .containment import contains

        return contains(self, inner)
