"""Capture basins (paper, Definition 2.2, Algorithm 2).

``C_0 = T ∩ Viab``, ``C_{k+1} = Pre(C_k) ∩ Viab`` (``every_step``: the trajectory must stay
viable at every step, as Definition 2.2 requires), or the paper's listing
``C_k = Pre^k(T) ∩ X`` (``end_only``: intersected once, at the end; weaker). Either way each
``C_k`` is a sound **over-approximation** of the set of states that can be in the target
exactly ``k`` steps later while staying viable, so a state outside ``C_k`` proves that ``k``
steps are impossible. ``None`` marks a basin proven empty (and all later ones with it, in the
``every_step`` mode).

The basins take the representation of the viability set: a :class:`ConstrainedZonotope`
``Viab`` gives constrained basins with exact intersections (design §6),
``C_{k+1} = Pre(C_k) ∩ Viab`` by :meth:`.BackwardOperator.within`; for an LTI system they are
then the exact Definition 2.2 basins (up to the reduction caps). The ``end_only`` mode on
constrained zonotopes intersects with X at every step (``Pre`` of a bounded set need not be
bounded for a singular ``A``) and with ``Viab`` at the end: inside the paper's listing set,
and still containing every Definition 2.2 basin.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from .. import deadline
from ..sets import ConstrainedZonotope, Zonotope, factor_bounds, intersection_membership
from .backward import BackwardOperator
from .combine import intersect_sets
from .settings import BasinMode

BasinSet = TypeVar("BasinSet", bound=Zonotope | ConstrainedZonotope)


@dataclass(frozen=True)
class CaptureBasins:
    """``basins[k]`` over-approximates the ``k``-step capture basin (``None``: proven empty)."""

    basins: tuple[Zonotope | ConstrainedZonotope | None, ...]
    mode: BasinMode

    def __len__(self) -> int:
        return len(self.basins)


def _cut(first: Zonotope, second: Zonotope, scale: np.ndarray) -> Zonotope | None:
    if intersection_membership(first, second).outside:
        return None
    return intersect_sets(first, second, scale)


@dataclass(frozen=True)
class BasinScan(Generic[BasinSet]):
    """The basins ``C_0 .. C_steps`` as a lazy sequence that knows how it is built: each
    iteration yields them one at a time (callers that stop early save the rest), in the
    representation of ``viable``; :func:`.steps.capture_lower_bound` reads ``operator`` to
    add the cheap exclusions of an LTI system (:mod:`.reach`) and to skip building basins
    it does not need to test."""

    operator: BackwardOperator
    target: Zonotope
    viable: Zonotope | ConstrainedZonotope
    steps: int
    mode: BasinMode

    def __iter__(self) -> Iterator[BasinSet | None]:
        if isinstance(self.viable, ConstrainedZonotope):
            basins: Iterator[Any] = _constrained_basins(
                self.operator, self.target, self.viable, self.steps, self.mode
            )
        else:
            basins = _zonotope_basins(
                self.operator, self.target, self.viable, self.steps, self.mode
            )
        return basins


class SharedBasins:
    """The basins of a :class:`BasinScan`, built once and remembered: every iteration
    yields those already built, then builds on. The basins depend only on the operator, the
    target and the viable set, so the cases of a scenario that share them (e.g. a fault
    assessed after it cleared, under the healthy input bounds, from another initial set)
    build each ``C_k`` once. Iterations may interleave; a step stopped by an exception (the
    per-case time limit, :mod:`ftceval.deadline`) leaves the basins built before it, and
    the next step asked restarts the scan past them (rebuilding them on the way)."""

    def __init__(self, scan: BasinScan[Any]) -> None:
        self._scan = scan
        self._built: list[Zonotope | ConstrainedZonotope | None] = []
        self._source: Iterator[Zonotope | ConstrainedZonotope | None] | None = None
        self._ended = False

    def __iter__(self) -> Iterator[Zonotope | ConstrainedZonotope | None]:
        k = 0
        while k < len(self._built) or self._advance():
            yield self._built[k]
            k += 1

    def _advance(self) -> bool:
        """Build the next basin; ``False`` past ``C_steps``."""
        if self._ended:
            return False
        if self._source is None:
            self._source = itertools.islice(iter(self._scan), len(self._built), None)
        try:
            self._built.append(next(self._source))
        except StopIteration:
            self._ended = True
            return False
        except BaseException:
            self._source = None  # a generator that raised is closed
            raise
        return True


def iter_capture_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: BasinSet,
    steps: int,
    mode: BasinMode | None = None,
) -> BasinScan[BasinSet]:
    """The basins ``C_0 .. C_steps``, lazily (:class:`BasinScan`), in the representation of
    ``viable`` (a zonotope ``viable`` keeps the zonotope path)."""
    chosen = operator.settings.basin if mode is None else mode
    return BasinScan(operator, target, viable, steps, chosen)


def _scan(
    first: BasinSet | None,
    goal: BasinSet,
    every_step: Callable[[BasinSet], BasinSet | None],
    pre: Callable[[BasinSet], BasinSet | None],
    cut: Callable[[BasinSet], BasinSet | None],
    steps: int,
    chosen: BasinMode,
) -> Iterator[BasinSet | None]:
    """The basins from ``C_0 = first`` (module docstring), in either mode: ``every_step``
    maps ``C_k`` to ``C_{k+1}``; ``end_only`` carries ``Pre^k(goal)`` by ``pre`` and cuts
    each with ``cut``. ``None`` (proven empty) stays ``None``."""
    current: BasinSet | None = first
    backward: BasinSet | None = goal
    yield current
    for _ in range(steps):
        deadline.check()
        if chosen == "every_step":
            current = None if current is None else every_step(current)
        else:
            backward = None if backward is None else pre(backward)
            current = None if backward is None else cut(backward)
        yield current


def _zonotope_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: Zonotope,
    steps: int,
    chosen: BasinMode,
) -> Iterator[Zonotope | None]:
    """The basins on zonotopes: Eq. (27) intersections, reduced after every step."""
    settings, scale = operator.settings, operator.system.scale

    def cut(backward: Zonotope) -> Zonotope | None:
        return _cut(backward, viable, scale)

    def every_step(current: Zonotope) -> Zonotope | None:
        nxt = cut(operator(current))
        return None if nxt is None else nxt.reduce(settings.order, settings.reduction)

    yield from _scan(cut(target), target, every_step, operator, cut, steps, chosen)


def _nonempty(cz: ConstrainedZonotope) -> ConstrainedZonotope | None:
    """``None`` when one sweep of interval propagation through the rows proves ``cz``
    empty (Scott 2016, §4.1; sound, O(r g), no LP). Emptiness it misses is still proven
    downstream: a point or set in an empty basin is certified ``outside`` by the membership
    LP, which the capture scan solves anyway — one LP per step instead of two."""
    return None if factor_bounds(cz, sweeps=1) is None else cz


def _constrained_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: ConstrainedZonotope,
    steps: int,
    chosen: BasinMode,
) -> Iterator[ConstrainedZonotope | None]:
    """The basins on constrained zonotopes (module docstring). Cost per step: one backward
    step and one propagation sweep, both linear in the current rows times generators."""
    goal = ConstrainedZonotope.from_zonotope(target)
    states = ConstrainedZonotope.from_zonotope(operator.system.state_zonotope())
    yield from _scan(
        _nonempty(goal.intersect(viable)),
        goal,
        lambda current: _nonempty(operator.within(current, viable).set),
        lambda backward: _nonempty(operator.within(backward, states).set),
        lambda backward: _nonempty(backward.intersect(viable)),
        steps,
        chosen,
    )


def capture_basins(
    operator: BackwardOperator,
    target: Zonotope,
    viable: Zonotope | ConstrainedZonotope,
    steps: int,
    mode: BasinMode | None = None,
) -> CaptureBasins:
    """The basins ``C_0 .. C_steps`` of ``target`` viable in ``viable`` (an over-approximated
    kernel, or X). Cost: ``steps`` backward steps and intersections, one emptiness LP each."""
    chosen = operator.settings.basin if mode is None else mode
    return CaptureBasins(
        tuple(iter_capture_basins(operator, target, viable, steps, chosen)), chosen
    )
