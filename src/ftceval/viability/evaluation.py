"""Algorithm 3 of the paper: the fault-tolerance verdict of every case of a scenario.

For the healthy plant and each fault (with its strategy already applied to the input
bounds): the viability kernel under those bounds (Algorithm 1), whether the reference is in
it, the capture basins viable in it (Algorithm 2), ``capture_steps = [lower, upper]``, and a
verdict with the argument that proves it (a :data:`~.reasons.Reason`; the sentences are
written by :mod:`ftceval.report.proofs`), design §1:

- ``not_tolerant``: proven by an over-approximation — the kernel is empty, or the reference
  is outside it, or no basin ``C_k`` with ``k <= max_steps`` contains the initial condition;
- ``tolerant``: proven by a checked witness of at most ``max_steps`` steps;
- ``inconclusive``: neither.

Scheduling semantics: *varying* (the paper's reading) answers for every rho sequence when it
proves ``not_tolerant``; its witnesses hold rho at one grid value, which the proof names.
*frozen* answers per grid point (an LTI system each) and aggregates robustly.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import deadline
from ..boxes import Box
from ..model import EnclosureError, ModelError
from ..scenario import Case, Scenario
from ..sets import ConstrainedZonotope, Zonotope
from .backward import BackwardOperator, System, backward_operator
from .basin import BasinScan, SharedBasins, iter_capture_basins
from .kernel import KernelResult, viability_kernel
from .prover import BasinHulls, ForwardBound, ProverBudget, forward_lower_bound
from .reasons import (
    Context,
    EmptyKernel,
    Enclosures,
    FrozenGrid,
    NoCapture,
    OutsideStates,
    Parameter,
    PointVerdict,
    Prover,
    Reason,
    ReferenceOutside,
    ScanTooShort,
    TimeLimit,
    Undecided,
    VerdictName,
    Witnessed,
)
from .settings import ViabilitySettings
from .steps import (
    CaptureSteps,
    LowerBound,
    SearchLog,
    capture_lower_bound,
    combine,
    shortest_witness,
)
from .witness import Witness, lti_impossible, viable_end


@dataclass(frozen=True)
class CaseResult:
    """One case's answer: the verdict, the bracket ``capture`` of minimum capture steps,
    and the ``reason`` that proves the verdict (design §1)."""

    case: str
    strategy: str
    semantics: str
    kernel: KernelResult
    reference_achievable: bool | None
    capture: CaptureSteps
    max_steps: int
    verdict: VerdictName
    reason: Reason
    expected: str | None
    seconds: float
    warnings: tuple[str, ...] = ()
    basin_mode: str = "every_step"
    prover: ProverFigures | None = None

    @property
    def as_expected(self) -> bool | None:
        return None if self.expected is None else self.expected == self.verdict

    @property
    def grid(self) -> tuple[PointVerdict, ...]:
        """The frozen grid points (empty unless frozen scheduling decided per point)."""
        return self.reason.points if isinstance(self.reason, FrozenGrid) else ()

    @property
    def timed_out(self) -> bool:
        return isinstance(self.reason, TimeLimit)


@dataclass(frozen=True)
class ScenarioResult:
    source: str
    name: str
    cases: tuple[CaseResult, ...]
    warnings: tuple[str, ...] = field(default=())


@dataclass(frozen=True)
class Analysis:
    """What the analysis of a case proves (:func:`_verdict` for one system; a frozen grid
    aggregated; a case stopped by its time limit)."""

    kernel: KernelResult
    reference_achievable: bool | None
    capture: CaptureSteps
    verdict: VerdictName
    reason: Reason
    warnings: tuple[str, ...]
    prover: ProverFigures | None = None


@dataclass(frozen=True)
class HorizonFigures:
    """The forward prover's work at one horizon N (design §8): its ``status``
    (``proved_impossible`` / ``found`` / ``budget_exhausted``), the boxes and seconds of
    every point tried, whether the deciding point was the ``centre`` of the initial set
    (else a corner), and a ``note`` (a witness probe settled N, a horizon skipped)."""

    steps: int
    status: str
    boxes: int
    seconds: float
    centre: bool
    note: str


@dataclass(frozen=True)
class ProverFigures:
    """What the forward prover did for a case (design §8): its ``method`` and per-horizon
    figures, and the bracket ``[centre_lower, centre_upper]`` of the minimum capture steps
    of the centre of the initial set alone (``None`` for the initial set a point, whose
    bracket is the case's): a lower bound the prover proved at the centre (or the basins),
    an upper bound from a checked witness of the centre (or of the whole set)."""

    method: str
    horizons: tuple[HorizonFigures, ...]
    centre_lower: int | None = None
    centre_upper: int | None = None

    @property
    def centre(self) -> bool:
        """Whether the centre's bracket was computed."""
        return self.centre_lower is not None


def settings_for(scenario: Scenario) -> ViabilitySettings:
    a = scenario.analysis
    cap = a.max_capture_steps or max(3 * scenario.max_steps, 20)
    return ViabilitySettings(
        reduction=a.reduction,
        order=a.order,
        max_iterations=a.max_iterations,
        tolerance=a.tolerance,
        basin=a.basin,
        max_capture_steps=max(cap, max(c.max_steps for c in scenario.cases)),
        witness_starts=a.witness_starts,
        input_pieces=a.input_pieces,
        sets=a.sets,
    )


def parameters_of(values: dict[str, float], scenario: Scenario) -> tuple[Parameter, ...]:
    """Scheduling values with their units, as the reasons name them."""
    units = scenario.model.units
    return tuple(Parameter(k, float(v), units.get(k, "")) for k, v in values.items())


def context_of(scenario: Scenario, case: Case, enclosures: Enclosures = "guaranteed") -> Context:
    """What qualifies every argument about ``case`` (:class:`~.reasons.Context`)."""
    varying = scenario.analysis.semantics == "varying"
    return Context(
        initial_set=not case.initial.is_point,
        scheduling=tuple(scenario.model.parameter_names) if varying else (),
        enclosures=enclosures,
        stay_viable=scenario.stay_viable,
        feedback=bool(np.any(scenario.disturbances.lower != scenario.disturbances.upper)),
    )


def witnessed(scenario: Scenario, result: CaseResult, capture: CaptureSteps) -> CaseResult:
    """``result`` made ``tolerant`` by the checked witness of ``capture``, of at most
    ``max_steps`` steps (design §1), e.g. a closed-loop replay's inputs."""
    witness = capture.witness
    if witness is None or capture.upper is None or capture.upper > result.max_steps:
        raise ValueError("a tolerant verdict needs a checked witness within max_steps")
    reason = Witnessed(
        context_of(scenario, scenario.case(result.case)),
        result.max_steps,
        witness,
        parameters_of(dict(witness.parameters), scenario),
    )
    return replace(result, capture=capture, verdict="tolerant", reason=reason)


def basin_domain(
    scenario: Scenario, system: System, kernel: KernelResult, settings: ViabilitySettings
) -> Zonotope | ConstrainedZonotope | None:
    """``V`` of design §4, the set every basin is intersected with: X (capture through X,
    the default) or the over-approximated kernel (``stay_viable``; ``None``: empty), in the
    set representation of ``settings.sets`` (the basins take the representation of V)."""
    if scenario.stay_viable:
        return kernel.viable
    states = system.state_zonotope()
    if settings.sets == "constrained":
        return ConstrainedZonotope.from_zonotope(states)
    return states


def _snapped(
    lower: np.ndarray, upper: np.ndarray, states: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """The initial box, with bounds that exceed X by at most 4 ulps (rounding of
    ``center ± radius``) moved onto X's bounds, so that rounding alone never makes a set
    "outside X"."""
    slack = 4 * np.spacing(np.abs(states[0]) + np.abs(states[1]) + 1.0)
    lo = np.where((lower < states[0]) & (states[0] - lower <= slack), states[0], lower)
    hi = np.where((upper > states[1]) & (upper - states[1] <= slack), states[1], upper)
    return np.minimum(lo, hi), np.maximum(lo, hi)


def _outside_states(
    box: tuple[np.ndarray, np.ndarray], states: tuple[np.ndarray, np.ndarray]
) -> bool:
    """Whether the initial *box* leaves X: its own bounds, not the hull of its float
    zonotope (which may stick out of the box by an ulp where the midpoint rounds)."""
    return bool(np.any(box[0] < states[0]) or np.any(box[1] > states[1]))


@dataclass(frozen=True)
class _Backward:
    """The backward analysis of one system: its operator, viability kernel and the scan of
    its capture basins in ``V`` (:func:`basin_domain`; ``None``: ``V`` proven empty): for a
    quasi-LPV system the basins as they are built (:class:`.SharedBasins`), for an LTI
    system a :class:`.BasinScan`, built per case only as far as its exclusions need
    (:func:`.capture_lower_bound`). The cases of a scenario with the same system share it
    (:data:`BackwardCache`; design §4: the kernel and the basins depend on the system, the
    target and ``V`` only)."""

    operator: BackwardOperator
    kernel: KernelResult
    basins: BasinScan[Any] | SharedBasins | None


BackwardCache = dict[tuple[Any, ...], _Backward]
"""The :class:`_Backward` of each system of one scenario, by its input bounds and settings
(the scenario fixes the rest of the system: X, D, the scheduling cells, the target)."""


def _backward(
    scenario: Scenario, system: System, settings: ViabilitySettings, cache: BackwardCache | None
) -> _Backward:
    """The :class:`_Backward` of ``system`` in ``scenario``, from ``cache`` where it holds
    it (and added to it)."""
    key = (system.inputs[0].tobytes(), system.inputs[1].tobytes(), settings)
    if cache is not None and key in cache:
        return cache[key]
    operator = backward_operator(system, settings)
    kernel = viability_kernel(operator)
    domain = basin_domain(scenario, system, kernel, settings)
    scan = (
        None
        if domain is None
        else iter_capture_basins(
            operator, scenario.target.zonotope(), domain, settings.max_capture_steps
        )
    )
    basins = scan if scan is None or system.is_lti else SharedBasins(scan)
    made = _Backward(operator, kernel, basins)
    if cache is not None:
        cache[key] = made
    return made


def _verdict(
    scenario: Scenario,
    case: Case,
    system: System,
    settings: ViabilitySettings,
    witness_systems: Sequence[System],
    cache: BackwardCache | None = None,
) -> Analysis:
    """One case's verdict under the semantics of the README table (design §1, §4).

    Capture means: every point of the initial set reaches the target at one common step
    ``k <= max_steps`` (the paper's ``E0 ⊆ C_k``), each with its own inputs, with every
    state in X (for a disturbance range: for every disturbance
    sequence, with feedback); ``specification.stay_viable`` adds a viable end state. The
    kernel is always computed; it decides only with ``stay_viable`` or a given reference.
    """
    backward_analysis = _backward(scenario, system, settings, cache)
    operator, kernel = backward_analysis.operator, backward_analysis.kernel
    warnings = list(operator.notes)
    if kernel.stop == "max_iterations":
        warnings.append(
            f"viability kernel: iteration cap {kernel.iterations} reached (still sound)"
        )
    initial_box = _snapped(case.initial.lower, case.initial.upper, system.states)
    initial = Zonotope.from_bounds(*initial_box)
    never = CaptureSteps(None, None, 0, (), None)
    # Sampled enclosures prove nothing unless accepted: neither the kernel nor the basins.
    proven = operator.guaranteed or scenario.analysis.allow_sampled_enclosures
    enclosures: Enclosures = (
        "guaranteed" if operator.guaranteed else "accepted" if proven else "sampled"
    )
    context = context_of(scenario, case, enclosures)
    if _outside_states(initial_box, system.states):
        capture = replace(never, evidence=("outside_states",))
        reason: Reason = OutsideStates(context)
        return Analysis(kernel, None, capture, "not_tolerant", reason, tuple(warnings))
    if not operator.guaranteed:
        warnings.append(
            "the backward enclosures rest on grid samples: "
            + (
                "not_tolerant proofs hold for the sampled scheduling values only "
                "(analysis.allow_sampled_enclosures)"
                if proven
                else "they prove nothing, neither kernel nor basins (set "
                "analysis.allow_sampled_enclosures to accept samples)"
            )
        )
    viable = kernel.viable
    reference = tuple(float(v) for v in scenario.reference)
    if viable is None and proven and (scenario.stay_viable or scenario.reference_given):
        held = None if scenario.stay_viable else reference
        reason = EmptyKernel(context, kernel.iterations, held)
        return Analysis(kernel, False, never, "not_tolerant", reason, tuple(warnings))
    if viable is None:
        warnings.append(
            "the viability kernel is empty: no trajectory stays in X forever; capture within "
            "max_steps is still assessed (specification.stay_viable is false)"
        )
    achievable: bool | None = None
    if viable is not None and scenario.reference_given:
        membership = viable.membership(scenario.reference)
        if membership.outside and proven:
            reason = ReferenceOutside(context, reference)
            return Analysis(kernel, False, never, "not_tolerant", reason, tuple(warnings))
        achievable = True if membership.inside else None
    target = scenario.target
    hulls = BasinHulls((), system.model.n_states)  # the forward prover meets these (design §8)
    scan = backward_analysis.basins
    if proven and scan is not None:
        # the forward prover (non-LTI only) meets the basins the scan consumes; an LTI scan
        # stays a BasinScan, whose cheap reach exclusions capture_lower_bound reads
        basins = scan if system.is_lti else (hulls := BasinHulls(scan, system.model.n_states))
        exclude = None
        if system.is_lti:  # exact for LTI: a certified infeasible horizon LP rules k out too

            def exclude(k: int) -> bool:
                return lti_impossible(system, initial.center, k, target)

        lower = capture_lower_bound(basins, initial, exclude)
    else:
        lower = LowerBound(0, ("sampled",), 0)
    deadline.note(_Proven(kernel, lower))
    # LTI witnesses are one LP per k: search up to the cap for an informative upper bound.
    # Trajectory optimisation is costlier: search only as far as the specification needs.
    last = settings.max_capture_steps if system_is_lti(witness_systems) else case.max_steps
    log = SearchLog()  # the searches below share their outcomes (the centre's bracket)

    def search_from(start: Zonotope) -> Callable[..., Witness | None]:
        return functools.partial(
            shortest_witness,
            witness_systems,
            start,
            target,
            margin=settings.witness_margin,
            starts=settings.witness_starts,
            certify=_certify_viable(target) if scenario.stay_viable else None,
            log=log,
        )

    search = search_from(initial)
    prover = not system.is_lti and scenario.analysis.prover.enabled
    witness = None
    forward_scan: ForwardBound | None = None
    warm: dict[int, list[np.ndarray]] = {}
    searched: set[int] = set()  # horizons the witness search already probed
    if prover and lower.value is not None:
        # With the forward prover, a horizon within the specification that the prover does
        # not settle cheaply is first probed by the witness search (one horizon), and the
        # prover spends its budget only where that finds nothing (design §8).
        backward = lower.value
        probes: dict[int, Witness | None] = {}

        def probe(k: int, best: np.ndarray | None) -> bool:
            if k > last or k in probes:
                return False
            probes[k] = search(k, k, warm_starts={} if best is None else {k: [best]})
            return probes[k] is not None

        # the backward bound first, alone (the common case where it is the truth)
        if not probe(backward, None):
            lower, warm, forward_scan = _forward(
                system,
                initial,
                target,
                lower,
                settings.max_capture_steps,
                scenario,
                warnings,
                hulls if operator.guaranteed else None,
                probe,
            )
        witness = next((w for w in probes.values() if w is not None), None)
        searched = set(probes)
        if witness is None and lower.value is not None and lower.value <= last:
            first = _unsearched(lower.value, searched)
            witness = search(first, last, warm_starts=warm) if first <= last else None
        elif witness is None and backward + 1 <= last:
            # a not_tolerant the prover alone decides: every horizon it excluded within the
            # specification gets a witness search, as a cross-check (design §8)
            unprobed = [k for k in range(backward + 1, last + 1) if k not in searched]
            for k in unprobed:
                _guard_forward_exclusions(search(k, k, warm_starts=warm))
    elif lower.value is not None and lower.value <= last:
        witness = search(lower.value, last)
    if witness is None and lower.value is not None and _search_past_spec(scenario, witness_systems):
        # an upper bound past the specification still narrows the bracket (design §1)
        first = _unsearched(max(lower.value, case.max_steps + 1), searched)
        witness = search(first, settings.max_capture_steps, warm_starts=warm, centre_first=True)
    capture = combine(lower, witness)
    verdict, reason = _capture_verdict(
        scenario, case, capture, context, not system_is_lti(witness_systems)
    )
    figures = None
    if prover and lower.value is not None:
        point = _within_time(search_from(Zonotope.point(initial.center)))
        centre = _centre_bracket(initial, capture, forward_scan, hulls.sets, point)
        figures = _figures(forward_scan, initial, centre)
    return Analysis(kernel, achievable, capture, verdict, reason, tuple(warnings), figures)


def _figures(
    scan: ForwardBound | None, initial: Zonotope, centre: tuple[int, int | None] | None
) -> ProverFigures:
    """The :class:`ProverFigures` of a case from the prover's ``scan`` (``None``: the
    witness probe at the backward bound settled the case before the prover ran)."""
    horizons = () if scan is None else scan.horizons
    return ProverFigures(
        "" if scan is None else scan.method,
        tuple(
            HorizonFigures(
                h.steps,
                h.status,
                h.boxes,
                h.seconds,
                bool(np.array_equal(h.start, initial.center)),
                h.note,
            )
            for h in horizons
        ),
        *(centre or (None, None)),
    )


def _centre_bracket(
    initial: Zonotope,
    capture: CaptureSteps,
    scan: ForwardBound | None,
    basins: Sequence[Zonotope | ConstrainedZonotope | None],
    search: Callable[..., Witness | None],
) -> tuple[int, int | None] | None:
    """``[lower, upper]`` of the minimum capture steps of the centre of ``initial`` alone
    (``None`` for a point: the case's bracket is the centre's). Lower: the first ``k``
    whose basin may hold the centre (``basins``: those the case's scan consumed), raised
    by each next horizon of the prover's ``scan`` that it proved impossible *at the
    centre*; upper: the set's witness (it brings the centre in too),
    lowered by a checked witness of the centre alone (``search(first, last)``) between
    the two, searched only where the set has one (a bounded search)."""
    if initial.remove_zero_generators().n_generators == 0:
        return None
    found = capture_lower_bound(basins, Zonotope.point(initial.center))
    lower = found.value if found.value is not None else found.scanned + 1
    for h in () if scan is None else scan.horizons:  # consecutive N from scan.first
        if h.steps < lower:
            continue
        centre = np.array_equal(h.start, initial.center)
        if h.steps > lower or h.status != "proved_impossible" or not centre:
            break
        lower = h.steps + 1
    if capture.upper is not None and lower > capture.upper:  # the set's witness holds it
        raise AssertionError(f"the centre's lower bound {lower} exceeds a witness's steps")
    if capture.upper is None or lower == capture.upper:
        return lower, capture.upper
    witness = search(lower, capture.upper - 1)
    return lower, capture.upper if witness is None else witness.steps


def _within_time(search: Callable[..., Witness | None]) -> Callable[..., Witness | None]:
    """``search``, finding nothing (``None``) where the case's time limit passes during it:
    for a search after the verdict is decided (the centre's bracket, which a set's witness
    bounds already), so that the limit costs a tighter bracket, not the verdict."""

    def bounded(*args: Any, **kwargs: Any) -> Witness | None:
        try:
            return search(*args, **kwargs)
        except deadline.DeadlineExceeded:
            return None

    return bounded


def _unsearched(first: int, searched: set[int]) -> int:
    """The first horizon from ``first`` on that the witness search has not probed yet (a
    probe starts from the prover's best box as it was then)."""
    while first in searched:
        first += 1
    return first


def _guard_forward_exclusions(witness: Witness | None) -> None:
    """A checked witness at a horizon the forward prover excluded is a bug in the prover
    (design §8: two provers that disagree): fail loudly rather than report a wrong
    ``not_tolerant`` (the witness search is the cross-check the prover skips by starting
    the search from its bound)."""
    if witness is not None:
        raise AssertionError(
            f"a checked witness of {witness.steps} steps where the forward prover excluded it"
        )


def _search_past_spec(scenario: Scenario, systems: Sequence[System]) -> bool:
    """Whether trajectory optimisation goes on past ``max_steps`` (LTI witnesses already
    scan to the cap): when the scenario sets ``analysis.max_capture_steps`` itself."""
    return not system_is_lti(systems) and scenario.analysis.max_capture_steps is not None


def _forward(
    system: System,
    initial: Zonotope,
    target: Box,
    lower: LowerBound,
    last: int,
    scenario: Scenario,
    warnings: list[str],
    hulls: BasinHulls | None = None,
    witness: Callable[[int, np.ndarray | None], bool] | None = None,
) -> tuple[LowerBound, dict[int, list[np.ndarray]], ForwardBound | None]:
    """The backward lower bound raised by the forward prover (design §8), scanning
    ``lower.value .. last - 1`` (``last``: a witness's length, or past the scan cap): the
    steps it proves impossible are recorded as ``"forward"``. The prover's figures (boxes,
    seconds per N) go into the warnings list as a note. Also returned: per N, the sequences
    the prover found or ended nearest the target with (warm starts of a witness search).
    ``witness(N, best)``: a witness search at N from the prover's ``best`` sequence, asked
    before the prover spends its budget on N (:func:`~.prover.forward_lower_bound`); and
    the prover's scan itself (``None`` where it did not run)."""
    assert lower.value is not None
    if last <= lower.value:
        if witness is not None:
            witness(lower.value, None)
        return lower, {}, None
    spec = scenario.analysis.prover
    left = deadline.remaining()
    seconds = spec.max_seconds if left is None else min(spec.max_seconds, left)
    budget = ProverBudget(max_boxes=spec.max_boxes, max_seconds=seconds, lp=spec.lp)
    boxes, sets = ((), ()) if hulls is None else (hulls.boxes, hulls.sets if spec.lp else ())
    try:
        bound = forward_lower_bound(
            system, initial, target, lower.value, last - 1, budget, boxes, sets, witness
        )
    except (ModelError, EnclosureError) as error:
        warnings.append(f"forward prover not applicable: {error}")
        return lower, {}, None
    figures = ", ".join(
        f"N={h.steps}: {h.status} ({h.note or f'{h.boxes} boxes'}, {h.seconds:.2f} s)"
        for h in bound.horizons
    )
    warnings.append(f"forward prover ({bound.method}): {figures}")
    warm = {
        h.steps: [s]
        for h in bound.horizons
        for s in (h.inputs if h.inputs is not None else h.best,)
        if s is not None
    }
    new = bound.lower
    if new is not None and new <= lower.value:
        return lower, warm, bound
    head = () if lower.evidence == ("sampled",) else lower.evidence[: lower.value]
    if new is None:  # every N below ``last`` proven impossible: ``last`` itself is open
        evidence = head + ("forward",) * (last - lower.value) + ("unknown",)
        return LowerBound(last, evidence, last), warm, bound
    raised = LowerBound(new, head + ("forward",) * (new - lower.value) + ("unknown",), new)
    return raised, warm, bound


def _certify_viable(target: Box) -> Callable[[System, Witness], Witness | None]:
    def certify(system: System, witness: Witness) -> Witness | None:
        check = viable_end(system, witness, target)
        return None if check is None else replace(witness, check=f"{witness.check}, {check}")

    return certify


def ruled_out_by(evidence: Sequence[str]) -> tuple[Prover, ...]:
    """What excluded each step count of a scan (:data:`~.reasons.Prover`), in order, up to
    the first ``k`` nothing excluded."""
    provers: dict[str, Prover] = {
        "empty": "basin",
        "outside": "basin",
        "farkas": "farkas",
        "forward": "forward",
    }
    out: list[Prover] = []
    for status in evidence:
        if status not in provers:
            break
        out.append(provers[status])
    return tuple(out)


def _capture_verdict(
    scenario: Scenario,
    case: Case,
    capture: CaptureSteps,
    context: Context,
    optimised: bool,
) -> tuple[VerdictName, Reason]:
    """The verdict and its reason from ``[lower, upper]`` (README semantics table).

    ``optimised``: the witnesses come from trajectory optimisation (not LTI LPs)."""
    n = case.max_steps
    beyond_scan = capture.lower is None and capture.scanned >= n
    if beyond_scan or (capture.lower is not None and capture.lower > n):
        ruled_out = ruled_out_by(capture.evidence)
        return "not_tolerant", NoCapture(context, n, capture.lower, capture.scanned, ruled_out)
    if capture.upper is not None and capture.upper <= n and capture.witness is not None:
        w = capture.witness
        parameters = parameters_of(dict(w.parameters), scenario)
        return "tolerant", Witnessed(context, n, w, parameters)
    if capture.lower is None:
        return "inconclusive", ScanTooShort(context, n, capture.scanned)
    return "inconclusive", Undecided(context, n, capture.lower, capture.upper, optimised)


def system_is_lti(systems: Sequence[System]) -> bool:
    return all(s.is_lti for s in systems)


def frozen_systems(scenario: Scenario, case: Case) -> list[System]:
    """One LTI system per grid point (frozen semantics, design §2), for ``case``."""
    model = scenario.model
    grid = model.parameter_grid()
    if not grid:
        return [case_system(scenario, case, ())]
    count = model.grid_size()
    return [
        case_system(scenario, case, ({k: (float(v[i]), float(v[i])) for k, v in grid.items()},))
        for i in range(count)
    ]


def case_system(
    scenario: Scenario, case: Case, cells: tuple[dict[str, tuple[float, float]], ...] = ()
) -> System:
    """The :class:`System` of one case: the scenario's X and D, the case's input bounds,
    scheduled over ``cells`` (a frozen grid point is one degenerate cell)."""
    return System(
        scenario.model,
        scenario.states,
        case.inputs,
        scenario.disturbances,
        cells,
    )


def varying_cells(scenario: Scenario) -> tuple[dict[str, tuple[float, float]], ...]:
    """The parameter cells the varying semantics ranges over (design §2); empty without
    exogenous parameters."""
    model = scenario.model
    if not model.parameters:
        return ()
    return tuple(model.parameter_cells(scenario.analysis.cell_refinement))


def _robust(values: Sequence[int | None]) -> int | None:
    """Worst case over the grid; ``None`` (beyond the scan) as soon as one point is."""
    known = [v for v in values if v is not None]
    return None if len(known) < len(values) else max(known)


def _assess_frozen(
    scenario: Scenario, case: Case, settings: ViabilitySettings, began: float
) -> CaseResult:
    """Frozen semantics: one LTI analysis per grid point, aggregated robustly (tolerant only
    if every point is, not_tolerant as soon as one point is proven not tolerant)."""
    points: list[PointVerdict] = []
    warnings: list[str] = []
    kernels: list[tuple[KernelResult, bool | None]] = []
    for system in frozen_systems(scenario, case):
        analysis = _verdict(scenario, case, system, settings, [system])
        kernels.append((analysis.kernel, analysis.reference_achievable))
        warnings.extend(n for n in analysis.warnings if n not in warnings)
        point = parameters_of(system.parameter_point, scenario)
        points.append(PointVerdict(point, analysis.verdict, analysis.capture, analysis.reason))
    verdicts = [p.verdict for p in points]
    overall: VerdictName = (
        "tolerant"
        if all(v == "tolerant" for v in verdicts)
        else "not_tolerant"
        if "not_tolerant" in verdicts
        else "inconclusive"
    )
    worst = max(points, key=lambda p: -1 if p.capture.lower is None else p.capture.lower)
    capture = replace(
        worst.capture,
        lower=_robust([p.capture.lower for p in points]),
        upper=_robust([p.capture.upper for p in points]),
        witness=None,
    )
    alive = [k for k, _ in kernels if not k.empty]
    kernel_summary = KernelResult(
        alive[0].kernel if alive else None,
        max((k.stop for k in alive), key=["converged", "max_iterations"].index)
        if alive
        else "empty",
        max(k.iterations for k, _ in kernels),
        max(k.generators for k, _ in kernels),
    )
    flags = [a for _, a in kernels]
    reference = False if all(a is False for a in flags) else True if all(flags) else None
    grid = FrozenGrid(tuple(points))
    analysis = Analysis(kernel_summary, reference, capture, overall, grid, tuple(warnings))
    return _result(case, "frozen", analysis, time.perf_counter() - began, settings.basin)


def _result(
    case: Case, semantics: str, analysis: Analysis, seconds: float, basin: str
) -> CaseResult:
    """The :class:`CaseResult` of ``case`` from what its analysis proved."""
    return CaseResult(
        case.name,
        case.strategy,
        semantics,
        analysis.kernel,
        analysis.reference_achievable,
        analysis.capture,
        case.max_steps,
        analysis.verdict,
        analysis.reason,
        case.expect,
        seconds,
        analysis.warnings,
        basin,
        analysis.prover,
    )


# ------------------------------------------------------------------- the per-case time limit
@dataclass(frozen=True)
class _Proven:
    """What a case had proven when its deadline passed: the kernel and the lower bound."""

    kernel: KernelResult
    lower: LowerBound


def assess_case(
    scenario: Scenario,
    case: Case,
    settings: ViabilitySettings | None = None,
    cache: BackwardCache | None = None,
) -> CaseResult:
    """Algorithm 3 for one case of ``scenario``, within ``analysis.time_limit`` seconds of
    wall clock (design §1): a case that runs out of time is ``inconclusive`` with reason
    ``"time limit"`` and the bounds proven before the stop. ``cache``: the backward
    analyses of the cases of ``scenario`` assessed before, shared where the system is the
    same (:class:`_Backward`; the varying semantics)."""
    seconds = scenario.analysis.time_limit
    began = time.perf_counter()
    try:
        with deadline.limit(seconds):
            return _assess_case(scenario, case, settings, cache)
    except deadline.DeadlineExceeded as stop:
        proven = stop.progress if isinstance(stop.progress, _Proven) else None
        return _timed_out(scenario, case, stop.seconds, proven, time.perf_counter() - began)


def _timed_out(
    scenario: Scenario, case: Case, seconds: float, proven: _Proven | None, elapsed: float
) -> CaseResult:
    """The ``inconclusive`` result of a case stopped by its time limit: the lower bound of
    the last completed basin scan (of one frozen grid point: a lower bound of the worst
    point too), no witness; without a scan, no bound and X as the kernel enclosure. Even a
    lower bound beyond ``max_steps`` stays ``inconclusive`` here: the proof sentence states
    it, the verdict only says the case did not finish."""
    system = case_system(scenario, case)
    kernel = (
        proven.kernel
        if proven is not None
        else KernelResult(system.state_zonotope(), "max_iterations", 0, 0)
    )
    capture = (
        combine(proven.lower, None) if proven is not None else CaptureSteps(None, None, 0, (), None)
    )
    reason = TimeLimit(seconds, capture.lower, None if proven is None else capture.scanned)
    note = f"time limit: stopped after {elapsed:.3g} s (limit {seconds:g} s)"
    analysis = Analysis(kernel, None, capture, "inconclusive", reason, (note,))
    return _result(case, scenario.analysis.semantics, analysis, elapsed, scenario.analysis.basin)


# ------------------------------------------------------------------------------------------
def _assess_case(
    scenario: Scenario,
    case: Case,
    settings: ViabilitySettings | None = None,
    cache: BackwardCache | None = None,
) -> CaseResult:
    """Algorithm 3 for one case of ``scenario`` (``cache``: :func:`assess_case`)."""
    chosen = settings or settings_for(scenario)
    if chosen.max_capture_steps < case.max_steps:  # e.g. a sweep's case: scan far enough
        chosen = replace(chosen, max_capture_steps=case.max_steps)
    began = time.perf_counter()
    model = scenario.model
    if scenario.analysis.semantics == "frozen" and model.parameters:
        return _assess_frozen(scenario, case, chosen, began)
    system = case_system(scenario, case, varying_cells(scenario))
    analysis = _verdict(scenario, case, system, chosen, frozen_systems(scenario, case), cache)
    elapsed = time.perf_counter() - began
    return _result(case, scenario.analysis.semantics, analysis, elapsed, chosen.basin)


@dataclass(frozen=True)
class CaseSets:
    """The sets of one case for plotting: the over-approximated kernel and basins."""

    kernel: KernelResult
    basins: tuple[Zonotope | ConstrainedZonotope | None, ...]


def case_sets(
    scenario: Scenario, case: Case, steps: int | None = None, grid_point: int | None = None
) -> CaseSets:
    """Kernel and basins ``C_0..C_steps`` of ``case`` (varying semantics over the cells, or
    the frozen grid point ``grid_point``), for plots and notebooks, in the scenario's set
    representation (``analysis.sets``: the figures draw constrained sets exactly)."""
    settings = settings_for(scenario)
    model = scenario.model
    if grid_point is not None and model.parameters:
        system = frozen_systems(scenario, case)[grid_point]
    else:
        system = case_system(scenario, case, varying_cells(scenario))
    operator = backward_operator(system, settings)
    kernel = viability_kernel(operator)
    count = case.max_steps if steps is None else steps
    domain = basin_domain(scenario, system, kernel, settings)
    if domain is None:  # proven empty
        return CaseSets(kernel, ())
    basins = tuple(iter_capture_basins(operator, scenario.target.zonotope(), domain, count))
    return CaseSets(kernel, basins)


def assess_scenario(
    scenario: Scenario, settings: ViabilitySettings | None = None
) -> ScenarioResult:
    """Algorithm 3 for every case (healthy first, then each fault in file order)."""
    done: dict[tuple[Any, ...], CaseResult] = {}
    cache: BackwardCache = {}  # e.g. the healthy bounds of faults assessed after they cleared
    results = []
    for case in scenario.cases:
        # cases whose analysis is identical (e.g. a transient fault assessed after it cleared
        # has the healthy bounds) are computed once
        key = (
            tuple(case.inputs.lower),
            tuple(case.inputs.upper),
            tuple(case.initial.lower),
            tuple(case.initial.upper),
            case.max_steps,
        )
        if key in done:
            first = done[key]
            results.append(
                replace(
                    first,
                    case=case.name,
                    strategy=case.strategy,
                    expected=case.expect,
                    seconds=0.0,
                    warnings=(*first.warnings, f"same analysis as {first.case!r}"),
                )
            )
            continue
        done[key] = assess_case(scenario, case, settings, cache)
        results.append(done[key])
    return ScenarioResult(scenario.source, scenario.name, tuple(results), scenario.warnings)
