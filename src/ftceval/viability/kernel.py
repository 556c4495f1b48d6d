"""The viability kernel (paper, Definition 2.1, Algorithm 1).

``K_0 = X``, ``K_{t+1} = K_t ∩ Pre(K_t)``, reduced at every step. By induction the true
kernel ``Viab(X)`` is inside every ``K_t`` (``Viab ⊆ Pre(Viab) ⊆ Pre(K_t)``), so each iterate
— and the result, wherever it stops — is a sound **over-approximation** of the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..sets import Zonotope, intersection_membership
from .backward import BackwardOperator
from .combine import intersect_sets

KernelStop = Literal["converged", "empty", "max_iterations"]


@dataclass(frozen=True)
class KernelResult:
    """Over-approximated viability kernel with how Algorithm 1 stopped.

    ``kernel`` is ``None`` when ``stop == "empty"``: the kernel is proven empty (certified
    disjointness of ``K_t`` and ``Pre(K_t)``).
    """

    kernel: Zonotope | None
    stop: KernelStop
    iterations: int
    generators: int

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
    x = operator.system.state_zonotope()
    scale = operator.system.scale
    current = x
    for iteration in range(1, cap + 1):
        pre = operator(current)
        if intersection_membership(current, pre).outside:
            return KernelResult(None, "empty", iteration, 0)
        nxt = intersect_sets(current, pre, scale).reduce(settings.order, settings.reduction)
        if _converged(current, nxt, tol, scale):
            return KernelResult(nxt, "converged", iteration, nxt.n_generators)
        current = nxt
    return KernelResult(current, "max_iterations", cap, current.n_generators)
