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

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .. import deadline
from ..sets import (
    ConstrainedZonotope,
    Zonotope,
    affine_certificate,
    intersection_membership,
    polygon_containment,
)
from .backward import BackwardOperator
from .combine import intersect_sets, smallest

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


def _sticks_out(
    previous: ConstrainedZonotope, current: ConstrainedZonotope, tolerance: float, scale: np.ndarray
) -> bool:
    """Certified ``previous ⊄ current ⊕ tolerance * scale * B`` along a probe direction
    (seeded random ones, then the axes): a verified point of ``previous`` beyond the dual
    bound of ``current``. Two support LPs per direction, stopping at the first found: cheap
    next to the containment LP, which it spares while the iterates still shrink."""
    rng = np.random.default_rng(20261213)
    probes = np.vstack(
        [rng.standard_normal((N_PROBE_DIRECTIONS, current.dim)), np.eye(current.dim)]
    )
    for d in np.vstack([probes, -probes]):
        slack = tolerance * float(np.abs(d) @ scale)
        if previous.support(d).lower > current.support(d).upper + slack:
            return True
    return False


def _constrained_converged(
    previous: ConstrainedZonotope, current: ConstrainedZonotope, tolerance: float, scale: np.ndarray
) -> bool:
    """``previous ⊆ current ⊕ tolerance * scale * B``, certified: in 2-D by polygons
    (complete up to the LP tolerances), otherwise by the affine-map LP after the cheap
    :func:`_sticks_out` (sufficient only: an affine map of the factors must exist, which can
    lag the true convergence by some iterations; an uncertified step just continues)."""
    bloat = current + Zonotope(np.zeros(current.dim), np.diag(tolerance * scale))
    if current.dim == 2:
        return polygon_containment(bloat, previous).contained
    if _sticks_out(previous, current, tolerance, scale):
        return False
    return affine_certificate(bloat, previous) is not None


def _constrained_kernel(operator: BackwardOperator, cap: int, tol: float) -> KernelResult:
    """Algorithm 1 with exact intersections (module docstring). Cost per iteration: one
    backward step, one emptiness LP and one containment LP (which grows with the iterates'
    generators: that LP is the price of a certified stop)."""
    system = operator.system
    x = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    current, reduced = x, False
    for iteration in range(1, cap + 1):
        deadline.check()
        step = operator.within(current, x)
        reduced = reduced or not step.exact
        nxt = step.set
        if nxt.emptiness().empty:
            return KernelResult(None, "empty", iteration, 0, None, reduced)
        if _constrained_converged(current, nxt, tol, system.scale):
            return _constrained_result(operator, nxt, "converged", iteration, reduced)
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
