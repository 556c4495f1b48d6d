"""Capture basins (paper, Definition 2.2, Algorithm 2).

``C_0 = T ∩ Viab``, ``C_{k+1} = Pre(C_k) ∩ Viab`` (``every_step``: the trajectory must stay
viable at every step, as Definition 2.2 requires), or the paper's listing
``C_k = Pre^k(T) ∩ X`` (``end_only``: intersected once, at the end; weaker). Either way each
``C_k`` is a sound **over-approximation** of the set of states that can be in the target
exactly ``k`` steps later while staying viable, so a state outside ``C_k`` proves that ``k``
steps are impossible. ``None`` marks a basin proven empty (and all later ones with it, in the
``every_step`` mode).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..sets import Zonotope, intersection_membership
from .backward import BackwardOperator
from .combine import intersect_sets
from .settings import BasinMode


@dataclass(frozen=True)
class CaptureBasins:
    """``basins[k]`` over-approximates the ``k``-step capture basin (``None``: proven empty)."""

    basins: tuple[Zonotope | None, ...]
    mode: BasinMode

    def __len__(self) -> int:
        return len(self.basins)


def _cut(first: Zonotope, second: Zonotope, scale: np.ndarray) -> Zonotope | None:
    if intersection_membership(first, second).outside:
        return None
    return intersect_sets(first, second, scale)


def iter_capture_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: Zonotope,
    steps: int,
    mode: BasinMode | None = None,
) -> Iterator[Zonotope | None]:
    """Yield ``C_0 .. C_steps`` one at a time (callers that stop early save the rest)."""
    settings = operator.settings
    chosen = settings.basin if mode is None else mode
    scale = operator.system.scale
    current = _cut(target, viable, scale)
    yield current
    backward = target
    for _ in range(steps):
        if chosen == "every_step":
            if current is not None:
                nxt = _cut(operator(current), viable, scale)
                current = None if nxt is None else nxt.reduce(settings.order, settings.reduction)
        else:
            backward = operator(backward)
            current = _cut(backward, viable, scale)
        yield current


def capture_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: Zonotope,
    steps: int,
    mode: BasinMode | None = None,
) -> CaptureBasins:
    """The basins ``C_0 .. C_steps`` of ``target`` viable in ``viable`` (an over-approximated
    kernel, or X). Cost: ``steps`` backward steps and intersections, one emptiness LP each."""
    chosen = operator.settings.basin if mode is None else mode
    return CaptureBasins(
        tuple(iter_capture_basins(operator, target, viable, steps, chosen)), chosen
    )
