"""The viability kernel (paper, Definition 2.1, Algorithm 1).

``K_0 = X``, ``K_{t+1} = K_t ∩ Pre(K_t)``, reduced at every step. By induction the true
kernel ``Viab(X)`` is inside every ``K_t`` (``Viab ⊆ Pre(Viab) ⊆ Pre(K_t)``), so each iterate
— and the result, wherever it stops — is a sound **over-approximation** of the kernel.

On constrained zonotopes (``settings.sets == "constrained"``) the intersections are exact:
``K_{t+1} = Pre(K_t) ∩ X`` (:meth:`.BackwardOperator.within`). That is Algorithm 1's
``K_t ∩ Pre(K_t)`` without its row growth: by induction ``K_t = Pre(K_{t-1}) ∩ X`` and
``K_t ⊆ K_{t-1}``, so ``K_t ∩ Pre(K_t) = X ∩ Pre(K_{t-1}) ∩ Pre(K_t) = X ∩ Pre(K_t)``; and for
any enclosure of ``Pre`` it still contains ``Viab`` (``Viab ⊆ X ∩ Pre(Viab)``). For an LTI
system ``K_t`` is then exactly the ``t``-step viable set, and a certified
``K_t ⊆ K_{t+1} ⊕ tol B`` (with ``K_{t+1} ⊆ K_t``) makes it the kernel up to ``tol``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .. import deadline
from ..sets import (
    ConstrainedZonotope,
    Polygon,
    Polytope,
    Zonotope,
    affine_certificate,
    intersection_membership,
    polygon,
    polytope,
)
from .backward import BackwardOperator
from .combine import intersect_sets, smallest

POLYTOPE_MAX_DIM = 4  # above, the stop test is the affine-map LP

KernelStop = Literal["converged", "empty", "max_iterations"]


@dataclass(frozen=True)
class KernelResult:
    """Over-approximated viability kernel with how Algorithm 1 stopped.

    ``kernel`` is ``None`` when ``stop == "empty"``: the kernel is proven empty (certified
    disjointness of ``K_t`` and ``Pre(K_t)``, or certified emptiness of a constrained
    ``K_t``). With ``settings.sets == "constrained"``, ``constrained`` is the kernel itself
    and ``kernel`` a zonotope that contains it (its rows eliminated, Scott 2016 §4.2), for
    callers that need a zonotope; :attr:`viable` is the tighter of the two. ``reduced``:
    some constrained iterate hit the row or generator caps and was reduced (still sound,
    no longer exact).
    """

    kernel: Zonotope | None
    stop: KernelStop
    iterations: int
    generators: int
    constrained: ConstrainedZonotope | None = None
    reduced: bool = False

    @property
    def viable(self) -> Zonotope | ConstrainedZonotope | None:
        """The kernel in the representation it was computed in (``None``: proven empty)."""
        return self.kernel if self.constrained is None else self.constrained

    @property
    def empty(self) -> bool:
        return self.kernel is None


def _converged(previous: Zonotope, current: Zonotope, tolerance: float, scale: np.ndarray) -> bool:
    """``previous ⊆ current ⊕ tolerance * scale * B``: the iteration has stopped shrinking."""
    if current is previous:
        return True
    bloat = Zonotope(current.center, np.hstack([current.generators, np.diag(tolerance * scale)]))
    return bloat.contains(previous).contained


def viability_kernel(
    operator: BackwardOperator, max_iterations: int | None = None, tolerance: float | None = None
) -> KernelResult:
    """Algorithm 1 on ``operator.system``: over-approximation of ``Viab(X)``.

    Stops on proven emptiness, on convergence (the new iterate contains the previous one up
    to ``tolerance`` times the width of X per coordinate: both-way containment, since the
    iterates shrink by construction), or at the iteration cap. Cost per iteration: one
    backward step, three intersections, one emptiness LP and one containment LP.
    """
    settings = operator.settings
    cap = settings.max_iterations if max_iterations is None else max_iterations
    tol = settings.tolerance if tolerance is None else tolerance
    if settings.sets == "constrained":
        return _constrained_kernel(operator, cap, tol)
    x = operator.system.state_zonotope()
    scale = operator.system.scale
    current = x
    for iteration in range(1, cap + 1):
        deadline.check()
        pre = operator(current)
        if intersection_membership(current, pre).outside:
            return KernelResult(None, "empty", iteration, 0)
        nxt = intersect_sets(current, pre, scale).reduce(settings.order, settings.reduction)
        if _converged(current, nxt, tol, scale):
            return KernelResult(nxt, "converged", iteration, nxt.n_generators)
        current = nxt
    return KernelResult(current, "max_iterations", cap, current.n_generators)


N_PROBE_DIRECTIONS = 16


def _probe_directions(dim: int) -> np.ndarray:
    """Seeded random directions, then the axes, each with both signs."""
    rng = np.random.default_rng(20261213)
    probes = np.vstack([rng.standard_normal((N_PROBE_DIRECTIONS, dim)), np.eye(dim)])
    return np.vstack([probes, -probes])


@dataclass(frozen=True)
class _Probe:
    """What the shrink probe knows of the current iterate: its verified lower supports
    along the probe directions computed so far, the probe direction to try first (the last
    one along which an iterate shrank), and ``hint``, a direction to try before all (for an
    LTI step, ``A' e`` for the last shrink direction ``e``: where ``K_t`` shrank along
    ``e``, ``Pre(K_t)`` shrinks along ``A' e``, since ``h_Pre(K)(A' e) = h_K(e) + h_-BU(e)``
    up to the intersection with X)."""

    lower: dict[int, float]
    first: int = 0
    hint: np.ndarray | None = None


def _sticks_out(
    previous: ConstrainedZonotope,
    current: ConstrainedZonotope,
    probe: _Probe,
    tolerance: float,
    scale: np.ndarray,
    forward: np.ndarray | None,
) -> tuple[bool, bool, _Probe]:
    """Certified ``previous ⊄ current ⊕ tolerance * scale * B`` along a probe direction: a
    verified point of ``previous`` (its lower support, remembered from the iteration
    before where possible) beyond the dual bound of ``current``. Returns ``(sticks out,
    current proven empty, the probe for current)``; ``forward`` is the LTI ``A`` for the
    next hint. One or two support LPs per direction tried while the iterates shrink,
    usually only the first direction: cheap next to the containment test, which it spares."""
    directions = _probe_directions(current.dim)
    order: list[int | None] = [probe.first]
    order += [i for i in range(len(directions)) if i != probe.first]
    if probe.hint is not None:
        order.insert(0, None)
    seen: dict[int, float] = {}
    for i in order:
        d = probe.hint if i is None else directions[i]
        assert d is not None
        now = current.support(d)
        if now.upper == -np.inf:
            return False, True, _Probe({})
        if i is not None:
            seen[i] = now.lower
        before = probe.lower[i] if i in probe.lower else previous.support(d).lower
        if before > now.upper + tolerance * float(np.abs(d) @ scale):
            hint = None if forward is None else forward.T @ d
            if hint is not None and not np.any(hint):
                hint = None
            return True, False, _Probe(seen, probe.first if i is None else i, hint)
    return False, False, _Probe(seen, probe.first)


def _constrained_converged(
    previous: ConstrainedZonotope, current: ConstrainedZonotope, tolerance: float, scale: np.ndarray
) -> bool:
    """``previous ⊆ current ⊕ tolerance * scale * B``, certified by the affine-map LP
    (sufficient only: an affine map of the factors must exist, which can lag the true
    convergence by some iterations; an uncertified step just continues)."""
    bloat = current + Zonotope(np.zeros(current.dim), np.diag(tolerance * scale))
    return affine_certificate(bloat, previous) is not None


def _outline(cz: ConstrainedZonotope) -> Polygon | Polytope | None:
    """The certified outline of an iterate (``None``: proven empty): its polygon in 2-D,
    else its polytope (3 or 4 dimensions): verified points inside, certified half-spaces
    around."""
    if cz.dim == 2:
        shape = polygon(cz)
        return None if shape.vertices.shape[0] == 0 else shape
    return None if cz.emptiness().empty else polytope(cz)


def _outlines_converged(
    previous: Polygon | Polytope, current: Polygon | Polytope, tolerance: float, scale: np.ndarray
) -> bool:
    """``K_t ⊆ K_{t+1} ⊕ tolerance * scale * B`` from the outlines of both iterates, no LP:
    every vertex of the certified *outer* outline of ``K_t`` lies in the convex hull of the
    verified points of ``K_{t+1}`` (inside ``K_{t+1}``) grown by the box. Sound (the outer
    outline contains ``K_t``); complete up to the outline tolerances. Cost: one convex hull
    of ``2^n v`` points."""
    corners = previous.outer_vertices()
    radius = tolerance * scale
    if current.vertices.shape[0] == 0 or corners.shape[0] == 0 or np.any(radius <= 0):
        return False
    signs = np.array(list(itertools.product((1.0, -1.0), repeat=radius.size)))
    grown = (current.vertices[:, None, :] + signs[None, :, :] * radius).reshape(-1, radius.size)
    from scipy.spatial import ConvexHull  # qhull is loaded where it is used

    hull = ConvexHull(grown)
    inside = corners @ hull.equations[:, :-1].T + hull.equations[:, -1] <= 0.0
    return bool(np.all(inside))


def _constrained_kernel(operator: BackwardOperator, cap: int, tol: float) -> KernelResult:
    """Algorithm 1 with exact intersections (module docstring). Cost per iteration: one
    backward step and, while the iterates shrink, about one support LP (:func:`_sticks_out`
    finds the shrink and certifies emptiness or not); only where no probe shrinks, the
    stop test: in 2 to 4 dimensions the outlines of both iterates (a polygon or polytope:
    O(vertices + facets) support LPs each, the previous one kept), otherwise one emptiness
    LP and one affine-map containment LP (which grows with the product of the iterates'
    generators: on the 3-D delay example it hit its 20 s limit at every iteration)."""
    system = operator.system
    x = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    current, reduced = x, False
    probe = _Probe({})
    shape: Polygon | Polytope | None = None
    for iteration in range(1, cap + 1):
        deadline.check()
        step = operator.within(current, x)
        reduced = reduced or not step.exact
        nxt = step.set
        forward = None if operator.forward is None else operator.forward[0]
        shrinks, empty, probe = _sticks_out(current, nxt, probe, tol, system.scale, forward)
        if empty:
            return KernelResult(None, "empty", iteration, 0, None, reduced)
        if not shrinks:
            if 2 <= x.dim <= POLYTOPE_MAX_DIM:
                outline = _outline(nxt)
                if outline is None:
                    return KernelResult(None, "empty", iteration, 0, None, reduced)
                before, shape = shape or _outline(current), outline
                converged = before is not None and _outlines_converged(
                    before, shape, tol, system.scale
                )
            else:
                if nxt.emptiness().empty:
                    return KernelResult(None, "empty", iteration, 0, None, reduced)
                converged = _constrained_converged(current, nxt, tol, system.scale)
            if converged:
                return _constrained_result(operator, nxt, "converged", iteration, reduced)
        else:
            shape = None
        current = nxt
    return _constrained_result(operator, current, "max_iterations", cap, reduced)


def _constrained_result(
    operator: BackwardOperator,
    kernel: ConstrainedZonotope,
    stop: KernelStop,
    iterations: int,
    reduced: bool,
) -> KernelResult:
    """The result with a zonotope enclosure of ``kernel``: the smaller of X and the
    zonotope left after eliminating every row (both contain the kernel)."""
    system = operator.system
    eliminated = kernel.reduce(max_constraints=0).set.zonotope_part()
    enclosure = smallest([eliminated, system.state_zonotope()], system.scale)
    return KernelResult(enclosure, stop, iterations, kernel.n_generators, kernel, reduced)
