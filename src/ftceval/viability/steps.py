"""Minimum capture steps as a proven interval ``[lower, upper]`` (design §1, §4).

- **lower**: scan ``k = 0, 1, ...`` (basins are not nested: no bisection) for the first
  over-approximated basin ``C_k`` that may contain the initial condition. A ``k`` is ruled
  out only by *proof*: ``C_k`` empty, a certified non-membership of the point, or a certified
  non-containment of the box. An ``unknown`` answer stops the scan (counts as "maybe"). Since
  ``C_k`` contains the true basin, the true minimum is ``>= lower``. For an LTI system the
  forward reachable zonotope of the initial centre rules most ``k`` out without an LP on
  ``C_k`` (:mod:`.reach`); Definition 2.2 asks for the target *at* ``k``, so only its
  viability part is monotone in ``k``, and that is the part the scan may stop on. Where
  the reach LP instead finds ``x_k`` in T, its factors are a candidate input sequence; if
  it passes the witness check (:func:`.witness.verify`), the scan stops at ``k`` without
  building ``C_k``: a checked witness puts the initial set in the true basin, hence in
  ``C_k``, so the basin test could not have ruled ``k`` out (the stop is where the basin
  test would stop; any stop at an unexcluded ``k`` only lowers the bound). For exact
  (constrained) basins viable in X and a target inside X, the membership of a point in
  ``C_k`` is asked of the sparse horizon LP instead (:mod:`.horizon`, certified both ways:
  ``x0`` is in ``C_k`` iff it is feasible), without building ``C_k``; where its certificate
  also proves the viability part infeasible (X not kept for ``k`` steps), the scan ends.
- **upper**: the shortest *checked* witness (:mod:`.witness`), searched from ``lower`` up.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np

from .. import deadline
from ..boxes import Box
from ..sets import ConstrainedZonotope, Zonotope
from .backward import System
from .basin import BasinScan, CaptureBasins
from .horizon import Horizon, horizon_membership, infeasible
from .reach import ReachExclusion, reach_exclusions
from .witness import SlsqpRuns, Witness, find_witness, verify


@dataclass(frozen=True)
class LowerBound:
    """``value``: first ``k`` not ruled out (``None``: every scanned ``k`` ruled out);
    ``evidence[k]``: ``"empty"``, ``"outside"``, ``"farkas"`` (proven), or at the stop
    ``"inside"`` / ``"unknown"`` / ``"witness"`` (a checked witness for ``k``: the basin
    was not built). ``viability_lost``: the scan ended on a certificate that no trajectory
    keeps X for some ``k`` steps (the horizon LP's or the reach's), which rules out that
    ``k`` and every later one, beyond the scan too (Definition 2.2's monotone part)."""

    value: int | None
    evidence: tuple[str, ...]
    scanned: int
    viability_lost: bool = False


@dataclass(frozen=True)
class CaptureSteps:
    """``[lower, upper]`` with the scan's evidence and ``viability_lost`` (as in
    :class:`LowerBound`), and the checked witness of ``upper``."""

    lower: int | None
    upper: int | None
    scanned: int
    evidence: tuple[str, ...]
    witness: Witness | None
    viability_lost: bool = False


_END = object()


def _box(target: Zonotope) -> Box | None:
    """``target`` as a box when it is one (every generator along one axis, as
    :meth:`Zonotope.from_bounds` builds it): its interval hull is then the set itself."""
    if np.any(np.count_nonzero(target.generators, axis=0) > 1):
        return None
    return Box(*target.interval_hull())


def _through_states(basins: BasinScan[Zonotope] | BasinScan[ConstrainedZonotope]) -> bool:
    """Whether the basins are viable in X itself (not in a kernel inside it, design §4):
    only then does a trajectory that stays in X lie in every basin it passes."""
    viable, states = basins.viable, basins.operator.system.state_zonotope()
    if isinstance(viable, ConstrainedZonotope) and viable.n_constraints:
        return False
    return bool(
        np.array_equal(viable.center, states.center)
        and np.array_equal(viable.generators, states.generators)
    )


def _reach(
    basins: CaptureBasins | Iterable[Zonotope | ConstrainedZonotope | None], initial: Zonotope
) -> Iterator[tuple[ReachExclusion, bool]] | None:
    """The cheap exclusions of :mod:`.reach` for the basins of an LTI system (from the
    centre of ``initial``: a set is captured at ``k`` only if its centre is), each with
    whether the reach LP's candidate inputs pass the witness check (:func:`.witness.verify`:
    every state reachable from ``initial`` in X, the end in the box target) at that ``k``
    (never for basins viable in a kernel smaller than X, :func:`_through_states`). The
    inputs are clipped to U first: ``c_U + G_U xi`` can exceed U by the rounding of the
    centre and radius, and the check re-simulates whatever it is given. On constrained
    basins (exact: their LP decides every ``k`` left open) the reach LP stops at its first
    candidate (``lp_until_hit``), where it stalled on growing ``A^j B`` blocks."""
    if not isinstance(basins, BasinScan) or basins.operator.forward is None:
        return None
    system = basins.operator.system
    disturbances = system.disturbance_zonotope() if system.model.n_disturbances else None
    steps = reach_exclusions(
        basins.operator.forward,
        system.input_zonotope(),
        disturbances,
        initial.center,
        basins.target,
        system.states,
        lp_until_hit=isinstance(basins.viable, ConstrainedZonotope),
    )
    box = _box(basins.target) if _through_states(basins) else None
    return (
        (
            step.exclusion,
            step.inputs is not None
            and box is not None
            and verify(system, initial, np.clip(step.inputs, *system.inputs), box) is not None,
        )
        for step in steps
    )


def _horizon(
    basins: CaptureBasins | Iterable[Zonotope | ConstrainedZonotope | None], initial: Zonotope
) -> Horizon | None:
    """The horizon problem (:mod:`.horizon`) whose answer at ``k`` is the membership of the
    point ``initial`` in the exact basin ``C_k``: for constrained basins of an LTI system
    viable in X itself (:func:`_through_states`) and a target inside X (then both basin
    modes ask ``x_0 .. x_(k-1)`` in X and ``x_k`` in T). ``None`` where it is not that."""
    if not isinstance(basins, BasinScan) or basins.operator.forward is None:
        return None
    if not isinstance(basins.viable, ConstrainedZonotope) or not _through_states(basins):
        return None
    if initial.remove_zero_generators().n_generators:
        return None
    system = basins.operator.system
    t_lo, t_hi = basins.target.interval_hull()
    if np.any(t_lo < system.states[0]) or np.any(t_hi > system.states[1]):
        return None
    disturbances = system.disturbance_zonotope() if system.model.n_disturbances else None
    return Horizon(
        basins.operator.forward,
        system.input_zonotope(),
        disturbances,
        system.states,
        basins.target,
    )


def _viability_lost(horizon: Horizon, x0: np.ndarray, multipliers: np.ndarray | None) -> bool:
    """Certified by the multipliers of a ``k``-step capture exclusion, re-checked without
    the target (:func:`.horizon.infeasible`, no LP): no trajectory from ``x0`` stays in X
    for ``k`` steps, so no ``k' >= k`` is a capture step (the monotone part of
    Definition 2.2). On the n = 32 benchmark the first horizon certificate (k = 33) is one."""
    if multipliers is None:
        return False
    return infeasible(replace(horizon, target=None), x0, multipliers)


def capture_lower_bound(
    basins: CaptureBasins | Iterable[Zonotope | ConstrainedZonotope | None],
    initial: Zonotope,
    exclude: Callable[[int], bool] | None = None,
) -> LowerBound:
    """Scan the basins (in order ``k = 0, 1, ...``; an iterator is consumed only up to the
    answer) for the first that may contain ``initial`` (a point or a box).

    ``exclude(k)``, when given, is a second proof of impossibility (e.g. the certified
    Farkas test of an LTI system, :func:`ftceval.viability.witness.lti_impossible`), tried
    where the basin could not rule ``k`` out; its exclusions are recorded as ``"farkas"``.

    For the :class:`.BasinScan` of an LTI system, the forward reachable zonotope of the
    centre (:func:`.reach.reach_exclusions`) is tried first at every ``k``: where it proves
    the target out of reach, ``k`` is recorded as ``"farkas"`` (its certificate is one of the
    horizon LP) without building or testing ``C_k``; where it proves that X cannot be kept
    for ``k`` steps, so are all later ``k`` and the scan ends; where its LP's inputs pass the
    witness check, the scan stops at ``k`` (``"witness"``) without building ``C_k``. Basins
    are then built only up to the last ``k`` that needs its own LP test. Both exclusions are
    of the exact horizon LP, and a witness is a feasible point of it, so the answer never
    exceeds the true minimum; on exact (constrained) basins it is the same as without them,
    on zonotope basins it can be higher (tighter), never lower.

    For exact basins of an LTI system viable in X itself and a point (:func:`_horizon`),
    each ``k >= 1`` the reach leaves open is decided by the certified horizon LP
    (:func:`.horizon.horizon_membership`, no basin built): ruled out as ``"farkas"`` (its
    certificate is the horizon LP's), ``"inside"`` as the basin's own test would say;
    ``"unknown"`` falls back to the basin. Where the certificate of a ``k`` also proves
    that X cannot be kept for ``k`` steps (:func:`_viability_lost`), that ``k`` and every
    later one are ruled out (``"farkas"``), as by the reach's ``"states"``."""
    evidence: list[str] = []
    point = initial.remove_zero_generators().n_generators == 0
    sequence = basins.basins if isinstance(basins, CaptureBasins) else basins
    reach = _reach(basins, initial)
    horizon, x0 = _horizon(basins, initial), initial.center
    last = basins.steps if isinstance(basins, BasinScan) else None
    built = iter(sequence)
    position, basin = -1, None
    k = -1
    for k in itertools.count() if last is None else range(last + 1):
        label, witnessed = (None, False) if reach is None else next(reach)
        if label == "states" and last is not None:
            evidence += ["farkas"] * (last + 1 - k)
            return LowerBound(None, tuple(evidence), last, viability_lost=True)
        if label == "target":
            evidence.append("farkas")
            continue
        if witnessed:
            evidence.append("witness")
            return LowerBound(k, tuple(evidence), k)
        answer = "unknown"
        if horizon is not None and k > 0 and last is not None:
            decided = horizon_membership(horizon, x0, k)
            if _viability_lost(horizon, x0, decided.multipliers):
                evidence += ["farkas"] * (last + 1 - k)
                return LowerBound(None, tuple(evidence), last, viability_lost=True)
            answer = decided.status
        if answer == "outside":
            evidence.append("farkas")
            continue
        if answer == "inside":
            evidence.append(answer)
            return LowerBound(k, tuple(evidence), k)
        while position < k:
            nxt = next(built, _END)
            if nxt is _END:
                return LowerBound(None, tuple(evidence), k - 1)
            position, basin = position + 1, cast("Zonotope | ConstrainedZonotope | None", nxt)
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


@dataclass(frozen=True)
class SearchLog:
    """What the witness searches of one case (same target, margin and starts) found, for
    the next ones to reuse (:func:`shortest_witness`'s ``log``): ``outcomes`` of
    :func:`find_witness` by (system index, start centre, start generators, k), and per
    system index its SLSQP ``runs`` (:data:`.witness.SlsqpRuns`)."""

    outcomes: dict[tuple[int, bytes, bytes, int], Witness | None] = field(default_factory=dict)
    runs: dict[int, SlsqpRuns] = field(default_factory=dict)


def _logged_witness(
    log: SearchLog | None,
    index: int,
    system: System,
    start: Zonotope,
    k: int,
    target: Box,
    margin: float,
    starts: int,
    guesses: Sequence[np.ndarray],
) -> Witness | None:
    """:func:`find_witness` for ``start`` at ``k``, or the outcome ``log`` already holds for
    them (found with the warm starts of that time: a heuristic search, whose every witness
    is checked, so a reused outcome changes at most how tight an upper bound is)."""
    if log is None:
        return find_witness(system, start, k, target, margin, starts, guesses)
    key = (index, start.center.tobytes(), start.generators.tobytes(), k)
    if key not in log.outcomes:
        runs = log.runs.setdefault(index, {})
        log.outcomes[key] = find_witness(
            system, start, k, target, margin, starts, guesses, runs=runs
        )
    return log.outcomes[key]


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
    log: SearchLog | None = None,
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
    specification costs one cheap point search per ``k`` instead of one set search.
    ``log``: the outcomes of earlier searches of the same case (same target, margin and
    starts), reused and extended, so that the centre's bracket after a ``centre_first``
    scan of the set repeats none of its point searches."""
    warm = dict(warm_starts or {})
    for k in range(max(first, 0), last + 1):
        for index, system in enumerate(systems):
            deadline.check()
            guesses = list(warm.get(k, ()))
            if centre_first and initial.n_generators:
                centre = _logged_witness(
                    log,
                    index,
                    system,
                    Zonotope.point(initial.center),
                    k,
                    target,
                    margin,
                    starts,
                    guesses,
                )
                if centre is None:
                    continue
                guesses = [centre.sequences[0], *guesses]
                extended = np.vstack([centre.sequences[0], centre.sequences[0][-1:]])
                warm[k + 1] = [extended, *warm.get(k + 1, ())]
            witness = _logged_witness(
                log, index, system, initial, k, target, margin, starts, guesses
            )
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
    return CaptureSteps(
        lower.value, upper, lower.scanned, lower.evidence, witness, lower.viability_lost
    )
