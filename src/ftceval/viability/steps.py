"""Minimum capture steps as a proven interval ``[lower, upper]`` (design §1, §4).

- **lower**: scan ``k = 0, 1, ...`` (basins are not nested: no bisection) for the first
  over-approximated basin ``C_k`` that may contain the initial condition. A ``k`` is ruled
  out only by *proof*: ``C_k`` empty, a certified non-membership of the point, or a certified
  non-containment of the box. An ``unknown`` answer stops the scan (counts as "maybe"). Since
  ``C_k`` contains the true basin, the true minimum is ``>= lower``.
- **upper**: the shortest *checked* witness (:mod:`.witness`), searched from ``lower`` up.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .. import deadline
from ..sets import ConstrainedZonotope, Zonotope
from .backward import Box, System
from .basin import CaptureBasins
from .witness import Witness, find_witness


@dataclass(frozen=True)
class LowerBound:
    """``value``: first ``k`` not ruled out (``None``: every scanned ``k`` ruled out);
    ``evidence[k]``: ``"empty"``, ``"outside"``, ``"farkas"`` (proven), or at the stop
    ``"inside"`` / ``"unknown"``."""

    value: int | None
    evidence: tuple[str, ...]
    scanned: int


@dataclass(frozen=True)
class CaptureSteps:
    lower: int | None
    upper: int | None
    scanned: int
    evidence: tuple[str, ...]
    witness: Witness | None

    @property
    def gap(self) -> int | None:
        if self.lower is None or self.upper is None:
            return None
        return self.upper - self.lower


def capture_lower_bound(
    basins: CaptureBasins | Iterable[Zonotope | ConstrainedZonotope | None],
    initial: Zonotope,
    exclude: Callable[[int], bool] | None = None,
) -> LowerBound:
    """Scan the basins (in order ``k = 0, 1, ...``; an iterator is consumed only up to the
    answer) for the first that may contain ``initial`` (a point or a box).

    ``exclude(k)``, when given, is a second proof of impossibility (e.g. the certified
    Farkas test of an LTI system, :func:`ftceval.viability.witness.lti_impossible`), tried
    where the basin could not rule ``k`` out; its exclusions are recorded as ``"farkas"``."""
    evidence: list[str] = []
    point = initial.remove_zero_generators().n_generators == 0
    sequence = basins.basins if isinstance(basins, CaptureBasins) else basins
    k = -1
    for k, basin in enumerate(sequence):
        if basin is None:
            evidence.append("empty")
            continue
        status: str
        if point:
            status = basin.membership(initial.center).status
        else:
            status = {"contained": "inside", "not_contained": "outside", "unknown": "unknown"}[
                basin.contains(initial).status
            ]
        if status != "outside" and exclude is not None and exclude(k):
            status = "farkas"
        evidence.append(status)
        if status not in ("outside", "farkas"):
            return LowerBound(k, tuple(evidence), k)
    return LowerBound(None, tuple(evidence), k)


def shortest_witness(
    systems: Sequence[System],
    initial: Zonotope,
    target: Box,
    first: int,
    last: int,
    margin: float,
    starts: int = 4,
    certify: Callable[[System, Witness], Witness | None] | None = None,
    warm_starts: Mapping[int, Sequence[np.ndarray]] | None = None,
    centre_first: bool = False,
) -> Witness | None:
    """The shortest checked witness with ``first <= k <= last``, trying every system (e.g.
    every frozen grid point) at each ``k``; ``certify``, when given, is a further check a
    witness must pass (e.g. a viable end state): it returns the witness with its check
    sentence extended, or ``None``.

    ``warm_starts[k]``: sequences (k, m) the search starts from at ``k`` (e.g. the forward
    prover's best box). ``centre_first``: for a set, search the centre point first and the
    set only where the centre has a witness (a set is captured at ``k`` only if its centre
    is), starting the set's search from the centre's sequence; the centre's sequences also
    warm-start the next ``k`` (extended by their last input). A scan far past the
    specification costs one cheap point search per ``k`` instead of one set search."""
    warm = dict(warm_starts or {})
    for k in range(max(first, 0), last + 1):
        for system in systems:
            deadline.check()
            guesses = list(warm.get(k, ()))
            if centre_first and initial.n_generators:
                centre = find_witness(
                    system, Zonotope.point(initial.center), k, target, margin, starts, guesses
                )
                if centre is None:
                    continue
                guesses = [centre.sequences[0], *guesses]
                extended = np.vstack([centre.sequences[0], centre.sequences[0][-1:]])
                warm[k + 1] = [extended, *warm.get(k + 1, ())]
            witness = find_witness(system, initial, k, target, margin, starts, guesses)
            if witness is not None and certify is not None:
                witness = certify(system, witness)
            if witness is not None:
                return witness
    return None


def combine(lower: LowerBound, witness: Witness | None) -> CaptureSteps:
    """``[lower, upper]``; a witness shorter than a proven lower bound would be a bug."""
    upper = None if witness is None else witness.steps
    if lower.value is not None and upper is not None and upper < lower.value:
        raise AssertionError(f"witness of {upper} steps below the proven lower bound {lower.value}")
    if lower.value is None and upper is not None and upper <= lower.scanned:
        raise AssertionError(f"witness of {upper} steps where every basin up to it is empty")
    return CaptureSteps(lower.value, upper, lower.scanned, lower.evidence, witness)
