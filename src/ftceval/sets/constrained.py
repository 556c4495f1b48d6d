"""The constrained zonotope ``<c, G, A, b> = {c + G xi : ||xi||_inf <= 1, A xi = b}``
(Scott, Raimondo, Marseglia, Braatz, Automatica 69, 2016, Definition 3; design §6).

A :class:`ConstrainedZonotope` is an immutable value like :class:`.Zonotope` (a zonotope is a
CZ with no constraint rows, and converts losslessly). Every operation in this module is
**exact** and closed-form (Scott 2016, Proposition 1 and Eq. (13)): linear map, Minkowski
sum, Cartesian product, intersection, generalized intersection, strip and half-space
intersection, projection. The LP tests (emptiness, membership, support, interval hull,
containment), the reduction and the 2-D polygon live in their own modules and are reachable
here as methods.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ._arrays import FloatArray, GeneratorShape, as_vector
from .zonotope import Zonotope

if TYPE_CHECKING:
    from .constrained_containment import ConstrainedContainment
    from .constrained_lp import Emptiness, Support
    from .constrained_reduction import ConstraintReduction
    from .containment import PointMembership


def _frozen(matrix: FloatArray) -> FloatArray:
    out = np.array(matrix, dtype=np.float64)
    out.setflags(write=False)
    return out


def _matrix(value: ArrayLike | None, rows: int, cols: int | None, name: str) -> FloatArray:
    """A finite (rows, cols) float matrix; ``None`` or an empty input is the empty matrix."""
    if value is None:
        return _frozen(np.zeros((rows, cols or 0)))
    array = np.asarray(value, dtype=np.float64)
    if array.size == 0 and cols is not None:
        array = np.zeros((rows, cols))
    if array.ndim != 2:
        raise ValueError(f"{name} must have 2 dimension(s), got shape {array.shape}")
    if array.shape[0] != rows or (cols is not None and array.shape[1] != cols):
        raise ValueError(f"{name} must have shape ({rows}, {cols}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or Inf)")
    return _frozen(array)


@dataclass(frozen=True, eq=False, init=False)
class ConstrainedZonotope(GeneratorShape):
    """``<c, G, A, b>`` with centre ``c`` (n,), generators ``G`` (n, g), constraint rows
    ``A`` (r, g) and ``b`` (r,).

    ``g = 0`` is the point ``c`` (if no row is violated); ``r = 0`` is the zonotope ``<c, G>``.
    A CZ may be empty (no ``xi`` in the unit box solves ``A xi = b``): test it with
    :meth:`emptiness`.

    An intersection a zonotope cannot represent (design §6):

    >>> half = ConstrainedZonotope.from_bounds([-1, -1], [1, 1]).intersect_halfspace([1, 1], 0.0)
    >>> half.n_constraints, half.is_empty()
    (1, False)
    >>> half.contains_point([-0.9, 0.5]), half.contains_point([0.9, 0.9])
    (True, False)
    >>> half.support([1, 1]).upper
    0.0

    Raises:
        ValueError: on NaN/Inf entries or shapes that do not match.
    """

    center: FloatArray
    generators: FloatArray
    A: FloatArray
    b: FloatArray

    def __init__(
        self,
        center: ArrayLike,
        generators: ArrayLike | None = None,
        A: ArrayLike | None = None,
        b: ArrayLike | None = None,
    ) -> None:
        c = as_vector(center, "constrained zonotope center")
        n = c.shape[0]
        g = _matrix(generators, n, None if generators is not None else 0, "generators")
        rhs = as_vector(np.zeros(0) if b is None else b, "constraint vector b")
        a = _matrix(A, rhs.shape[0], g.shape[1], "constraint matrix A")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "generators", g)
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "b", rhs)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_zonotope(cls, zonotope: Zonotope) -> ConstrainedZonotope:
        """``<c, G>`` as ``<c, G, [], []>`` (exact, lossless)."""
        return cls(zonotope.center, zonotope.generators)

    @classmethod
    def from_bounds(cls, lower: ArrayLike, upper: ArrayLike) -> ConstrainedZonotope:
        """The box ``[lower, upper]`` (exact). See :meth:`.Zonotope.from_bounds`."""
        return cls.from_zonotope(Zonotope.from_bounds(lower, upper))

    @classmethod
    def empty(cls, dim: int) -> ConstrainedZonotope:
        """An empty set of dimension ``dim``: the infeasible row ``0 = 1``."""
        return cls(np.zeros(dim), np.zeros((dim, 1)), np.zeros((1, 1)), np.ones(1))

    # ----------------------------------------------------------------- properties
    @property
    def n_constraints(self) -> int:
        """Number of equality rows ``r``."""
        return int(self.A.shape[0])

    def __repr__(self) -> str:
        return (
            f"ConstrainedZonotope(dim={self.dim}, n_generators={self.n_generators}, "
            f"n_constraints={self.n_constraints})"
        )

    def lifted(self) -> Zonotope:
        """The lifted zonotope ``<[c; -b], [G; A]>`` (Scott 2016, §4.3): ``x`` is in the CZ
        iff ``[x; 0]`` is in it. Exact; used by membership, containment and reduction."""
        return Zonotope(
            np.concatenate([self.center, -self.b]), np.vstack([self.generators, self.A])
        )

    @classmethod
    def from_lifted(cls, lifted: Zonotope, dim: int) -> ConstrainedZonotope:
        """Inverse of :meth:`lifted`: the first ``dim`` rows are the set, the others the
        constraint rows. For a zonotope containing ``lifted()``, the result contains the CZ
        (the lifted constraint ``bottom = 0`` is kept exactly)."""
        c, g = lifted.center, lifted.generators
        return cls(c[:dim], g[:dim], g[dim:], -c[dim:])

    def zonotope_part(self) -> Zonotope:
        """``<c, G>``, the CZ without its rows: contains the CZ (over-approximation, free)."""
        return Zonotope(self.center, self.generators)

    # ----------------------------------------------------------------- exact maps
    def linear_map(self, matrix: ArrayLike) -> ConstrainedZonotope:
        """``R <c, G, A, b> = <R c, R G, A, b>`` (Scott 2016, Prop. 1; exact). ``R`` may be
        rectangular (``R = [I 0]`` is a projection)."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.ndim != 2 or m.shape[1] != self.dim:
            raise ValueError(f"linear map of shape {m.shape} on a set of dim {self.dim}")
        return ConstrainedZonotope(m @ self.center, m @ self.generators, self.A, self.b)

    def __rmatmul__(self, matrix: ArrayLike) -> ConstrainedZonotope:
        return self.linear_map(matrix)

    def __add__(self, other: ConstrainedZonotope | Zonotope | ArrayLike) -> ConstrainedZonotope:
        """Minkowski sum (Scott 2016, Prop. 1; exact): concatenate ``G``, block-diagonal
        ``A``, stack ``b``. A vector is a translation."""
        if isinstance(other, Zonotope):
            other = ConstrainedZonotope.from_zonotope(other)
        if isinstance(other, ConstrainedZonotope):
            if other.dim != self.dim:
                raise ValueError(f"Minkowski sum of dims {self.dim} and {other.dim}")
            return ConstrainedZonotope(
                self.center + other.center,
                np.hstack([self.generators, other.generators]),
                _block_diagonal(self.A, other.A),
                np.concatenate([self.b, other.b]),
            )
        shift = as_vector(other, "translation", self.dim)
        return ConstrainedZonotope(self.center + shift, self.generators, self.A, self.b)

    __radd__ = __add__

    def __neg__(self) -> ConstrainedZonotope:
        """Point reflection ``-Z = <-c, -G, A, b>`` (a CZ is not symmetric in ``xi``)."""
        return self.linear_map(-np.eye(self.dim))

    def cartesian_product(self, other: ConstrainedZonotope | Zonotope) -> ConstrainedZonotope:
        """``Z × Y`` (exact): stacked centres, block-diagonal ``G`` and ``A``."""
        y = _as_constrained(other)
        return ConstrainedZonotope(
            np.concatenate([self.center, y.center]),
            _block_diagonal(self.generators, y.generators),
            _block_diagonal(self.A, y.A),
            np.concatenate([self.b, y.b]),
        )

    def project(self, dims: Sequence[int]) -> ConstrainedZonotope:
        """Projection on the coordinates ``dims`` (exact)."""
        index = list(dims)
        if not index or any(not 0 <= i < self.dim for i in index):
            raise ValueError(f"projection dims {index} out of range for dim {self.dim}")
        return ConstrainedZonotope(self.center[index], self.generators[index, :], self.A, self.b)

    # ----------------------------------------------------------------- exact intersections
    def generalized_intersection(
        self, other: ConstrainedZonotope | Zonotope, matrix: ArrayLike | None = None
    ) -> ConstrainedZonotope:
        """``Z ∩_R Y = {z in Z : R z in Y}`` (Scott 2016, Prop. 1, Eq. (13); exact):
        ``<c_z, [G_z 0], [[A_z 0], [0 A_y], [R G_z, -G_y]], [b_z; b_y; c_y - R c_z]>``.
        ``R = None`` is the identity (plain intersection). Cost: O((r_z + r_y + m) (g_z + g_y)).
        """
        y = _as_constrained(other)
        r = np.eye(self.dim) if matrix is None else np.asarray(matrix, dtype=np.float64)
        if r.ndim != 2 or r.shape != (y.dim, self.dim):
            raise ValueError(f"R must have shape ({y.dim}, {self.dim}), got {r.shape}")
        g_z, g_y = self.n_generators, y.n_generators
        a = np.vstack(
            [
                np.hstack([self.A, np.zeros((self.n_constraints, g_y))]),
                np.hstack([np.zeros((y.n_constraints, g_z)), y.A]),
                np.hstack([r @ self.generators, -y.generators]),
            ]
        )
        b = np.concatenate([self.b, y.b, y.center - r @ self.center])
        gens = np.hstack([self.generators, np.zeros((self.dim, g_y))])
        return ConstrainedZonotope(self.center, gens, a, b)

    def intersect(self, other: ConstrainedZonotope | Zonotope) -> ConstrainedZonotope:
        """``Z ∩ Y`` (exact): :meth:`generalized_intersection` with ``R = I``."""
        return self.generalized_intersection(other)

    def intersect_strip(self, normal: ArrayLike, lower: float, upper: float) -> ConstrainedZonotope:
        """``Z ∩ {x : lower <= h'x <= upper}`` (exact; bounds may be infinite, a half-space).

        Algorithm: the bounds are clipped to the range ``h'c ± ||G'h||_1`` of the zonotope
        part (padded by 1e-12 relative for rounding), which contains every ``h'x`` of the
        set; if nothing is cut, ``Z`` itself;
        otherwise one row ``h'G xi - s xi_s = m - h'c`` and one slack generator ``xi_s``
        (``m``, ``s``: midpoint and half-width of the clipped bounds; Raghuraman & Koeln 2022
        use the same slack for a half-space). An empty clip gives :meth:`empty`.
        """
        h = as_vector(normal, "strip normal", self.dim)
        if np.isnan(lower) or np.isnan(upper) or lower > upper:
            raise ValueError(f"strip bounds must be ordered numbers, got [{lower}, {upper}]")
        middle = float(h @ self.center)
        # the range of h'x over the zonotope part, padded for the rounding of its two sums:
        # an unpadded clip can invert by one ulp and wrongly declare a boundary set empty
        spread = float(np.sum(np.abs(h @ self.generators)))
        spread += 1e-12 * (abs(middle) + spread) + 1e-300
        lo, hi = max(lower, middle - spread), min(upper, middle + spread)
        if lo > hi:
            return ConstrainedZonotope.empty(self.dim)
        if lo <= middle - spread and hi >= middle + spread:
            return self
        mid, half = (lo + hi) / 2.0, (hi - lo) / 2.0
        g = self.n_generators
        a = np.vstack(
            [
                np.hstack([self.A, np.zeros((self.n_constraints, 1))]),
                np.hstack([h @ self.generators, [-half]]).reshape(1, g + 1),
            ]
        )
        gens = np.hstack([self.generators, np.zeros((self.dim, 1))])
        return ConstrainedZonotope(self.center, gens, a, np.concatenate([self.b, [mid - middle]]))

    def intersect_halfspace(self, normal: ArrayLike, offset: float) -> ConstrainedZonotope:
        """``Z ∩ {x : h'x <= f}`` (exact). See :meth:`intersect_strip`."""
        return self.intersect_strip(normal, -np.inf, offset)

    def intersect_bounds(self, lower: ArrayLike, upper: ArrayLike) -> ConstrainedZonotope:
        """``Z ∩ [lower, upper]`` (exact), one strip per coordinate that cuts (bounds may be
        ``±inf``). Cost: at most ``n`` rows and ``n`` generators more."""
        lo = np.asarray(lower, dtype=np.float64)
        hi = np.asarray(upper, dtype=np.float64)
        if lo.shape != (self.dim,) or hi.shape != (self.dim,):
            raise ValueError(f"bounds must have length {self.dim}")
        result = self
        for i in range(self.dim):
            result = result.intersect_strip(np.eye(self.dim)[i], float(lo[i]), float(hi[i]))
        return result

    # ----------------------------------------------------------------- delegated operations
    def emptiness(self) -> Emptiness:
        """Certified emptiness test. See :func:`.constrained_lp.emptiness`."""
        from .constrained_lp import emptiness

        return emptiness(self)

    def is_empty(self) -> bool:
        """Whether the set is empty (certified both ways).
        See :func:`.constrained_lp.is_empty`."""
        from .constrained_lp import is_empty

        return is_empty(self)

    def membership(self, x: ArrayLike) -> PointMembership:
        """Certified three-valued point membership. See :func:`.constrained_lp.membership`."""
        from .constrained_lp import membership

        return membership(self, x)

    def contains_point(self, x: ArrayLike) -> bool:
        """Point membership, certified both ways. See :func:`.constrained_lp.contains_point`."""
        from .constrained_lp import contains_point

        return contains_point(self, x)

    def support(self, direction: ArrayLike) -> Support:
        """Certified bounds on the support function. See :func:`.constrained_lp.support`."""
        from .constrained_lp import support

        return support(self, direction)

    def interval_hull(self) -> tuple[FloatArray, FloatArray]:
        """A box containing the set, tight to the LP tolerances (``2 n`` support LPs).
        See :func:`.constrained_lp.interval_hull`."""
        from .constrained_lp import interval_hull

        return interval_hull(self)

    def contains(self, inner: ConstrainedZonotope | Zonotope) -> ConstrainedContainment:
        """Three-valued ``inner ⊆ Z`` with its certificate.
        See :func:`.constrained_containment.contains`."""
        from .constrained_containment import contains

        return contains(self, inner)

    def reduce(
        self, max_constraints: int | None = None, max_generators: int | None = None
    ) -> ConstraintReduction:
        """Over-approximating reduction to the caps. See :func:`.constrained_reduction.reduce`."""
        from .constrained_reduction import reduce

        return reduce(self, max_constraints, max_generators)

    def vertices_2d(self) -> FloatArray:
        """Vertices of a 2-D CZ, counter-clockwise. See :func:`.constrained_polygon.polygon`."""
        from .constrained_polygon import polygon

        return polygon(self).vertices

    def area(self) -> float:
        """Area of a 2-D CZ. See :func:`.constrained_polygon.polygon`."""
        from .constrained_polygon import polygon

        return polygon(self).area


def _block_diagonal(first: FloatArray, second: FloatArray) -> FloatArray:
    (r1, c1), (r2, c2) = first.shape, second.shape
    return np.block([[first, np.zeros((r1, c2))], [np.zeros((r2, c1)), second]])


def _as_constrained(value: ConstrainedZonotope | Zonotope) -> ConstrainedZonotope:
    if isinstance(value, Zonotope):
        return ConstrainedZonotope.from_zonotope(value)
    return value
