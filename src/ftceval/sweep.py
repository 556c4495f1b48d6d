"""Fault-severity sweeps: how much of an actuator can the plant lose? (design §9)

A sweep varies one fault's severity along one axis — an input's upper or lower bound, or its
effectiveness factor — and assesses the case at each value with Algorithm 3.

**Bisection with proofs on both sides.** If the faulty input box shrinks as the severity
grows (``U' ⊆ U``), every capture basin shrinks, so the *true* minimum capture steps never
decreases (design §9). Hence a ``tolerant`` proof at severity ``s`` holds for every milder
severity, and a ``not_tolerant`` proof at ``s`` for every harsher one, whatever the verdicts
in between. The sweep reports the most severe value proven ``tolerant``, the least severe
value proven ``not_tolerant``, and the honest ``inconclusive`` band between, each with its
proof; it bisects until the gaps are below ``resolution``. The nesting condition is checked:
a loss of effectiveness ``eta U`` is nested only when 0 lies in the input box; otherwise the
sweep falls back to a plain grid and says so.

**Maps.** With ``max_steps`` as a second axis, one assessment per severity (searched up to
the largest ``max_steps``) gives every cell: ``tolerant`` where ``upper <= max_steps``,
``not_tolerant`` where ``lower > max_steps``, else ``inconclusive`` — the bracket
``[lower, upper]`` does not depend on the specification.

Notebook use::

    from ftceval.scenario import load_scenario
    from ftceval.sweep import SeverityAxis, sweep_severity
    scenario = load_scenario("scenarios/pasteurization/heater-10steps.yaml")
    result = sweep_severity(scenario, SeverityAxis("P-max-500", "P", "upper", 2000, 0), 25)
    result.tolerant_up_to.value, result.not_tolerant_from.value
"""

from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from .boxes import Box
from .execution import SERIAL, Backend, Failure, Runner, open_runner
from .scenario import Case, Scenario
from .scenario.limits import validated
from .scenario.schema import SweepSpec
from .viability.evaluation import CaseResult, assess_case
from .viability.reasons import Reason, VerdictName

SeverityKind = Literal["upper", "lower", "effectiveness"]


class SweepError(ValueError):
    """The sweep cannot be run as asked (unknown fault or input, empty box)."""


@dataclass(frozen=True)
class SeverityAxis:
    """One fault's severity: ``kind`` of input ``input`` from ``mildest`` to ``harshest``.

    ``upper``/``lower``: the faulty input's upper/lower bound takes the value;
    ``effectiveness``: the input's healthy bounds are scaled by the value (1 healthy, 0 lost).
    """

    fault: str
    input: str
    kind: SeverityKind
    mildest: float
    harshest: float

    @classmethod
    def of(cls, spec: SweepSpec) -> SeverityAxis:
        """The axis of a ``sweep:`` block (or of :func:`requested_sweep`)."""
        return cls(spec.fault, spec.input, spec.kind, spec.mildest, spec.harshest)


OPTIONS = {
    "fault": "--fault",
    "input": "--input",
    "kind": "--kind",
    "mildest": "--from",
    "harshest": "--to",
    "resolution": "--resolution",
    "points": "--points",
    "max_steps": "--max-steps",
}
"""The ``ftceval sweep`` option of each field of a ``sweep:`` block."""


def requested_sweep(block: SweepSpec | None, given: Mapping[str, object]) -> SweepSpec:
    """The sweep asked for: the values ``given`` on the command line (by field name;
    ``None``: not given) over the scenario's ``sweep:`` block, checked as that block is.

    Raises:
        SweepError: the fault, input or range given nowhere, or a value that a ``sweep:``
            block could not hold (the message names the option).

    >>> requested_sweep(None, {"fault": "f", "input": "u", "mildest": 4, "harshest": 0}).gap
    0.0625
    """
    values = {} if block is None else block.model_dump()
    values |= {name: value for name, value in given.items() if value is not None}
    if any(name not in values for name in ("fault", "input", "mildest", "harshest")):
        raise SweepError(
            "give --fault, --input, --from and --to, or a sweep: block in the scenario"
        )
    return validated(
        SweepSpec,
        values,
        lambda name, reason: (
            f"{OPTIONS[name]} {values[name]}: {reason} (as sweep.{name} in a file)"
        ),
        SweepError,
    )


@dataclass(frozen=True)
class SweepPoint:
    """The assessment at one severity value (``max_steps`` as the case's) and its
    ``reason``. ``error``: the assessment failed (it raised, or its worker died); the point
    is inconclusive, proves nothing, and has no reason."""

    value: float
    verdict: VerdictName
    lower: int | None
    upper: int | None
    scanned: int
    never: bool
    reason: Reason | None
    seconds: float
    error: str | None = None

    def verdict_at(self, max_steps: int) -> VerdictName:
        """The verdict for another ``max_steps`` from the same bracket (module docstring)."""
        if self.error is not None:
            return "inconclusive"
        if self.never:
            return "not_tolerant"
        if self.upper is not None and self.upper <= max_steps:
            return "tolerant"
        if (self.lower is None and self.scanned >= max_steps) or (
            self.lower is not None and self.lower > max_steps
        ):
            return "not_tolerant"
        return "inconclusive"


@dataclass(frozen=True)
class SweepResult:
    """Points ordered from mildest to harshest, and the critical values with their proofs.

    ``tolerant_up_to``: the most severe point proven tolerant (every milder severity is
    tolerant too); ``not_tolerant_from``: the least severe point proven not tolerant (every
    harsher one is too). ``method`` is ``bisection`` or ``grid`` (nesting not given)."""

    scenario: str
    axis: SeverityAxis
    max_steps: int
    points: tuple[SweepPoint, ...]
    method: Literal["bisection", "grid"]
    tolerant_up_to: SweepPoint | None
    not_tolerant_from: SweepPoint | None
    notes: tuple[str, ...] = ()

    @property
    def band(self) -> tuple[float, float] | None:
        """The values strictly between the two proofs: the critical value lies there."""
        if self.tolerant_up_to is None or self.not_tolerant_from is None:
            return None
        return (self.tolerant_up_to.value, self.not_tolerant_from.value)


def operating_inputs(scenario: Scenario) -> np.ndarray:
    """``u0`` of the model's operating point (0 without one): the sweep's values are on
    absolute inputs, the scenario's boxes on deviations ``u - u0`` (design §9)."""
    point = scenario.model.operating_point
    return np.zeros(scenario.model.n_inputs) if point is None else point.inputs


def severity_case(scenario: Scenario, axis: SeverityAxis, value: float) -> Case:
    """The fault case of ``axis`` with the swept bound set to ``value``.

    The value is absolute (design §9): an upper or lower bound of the absolute input, an
    effectiveness factor acting on the absolute input ``u0 + du`` (the healthy absolute
    bounds scaled by it); the case's boxes are translated into the model's deviation
    variables as the loader does.

    Raises:
        SweepError: unknown fault or input, a value that empties the input box, or an
            effectiveness factor outside [0, 1].
    """
    try:
        case = scenario.case(axis.fault)
    except KeyError as error:
        raise SweepError(str(error.args[0])) from None
    names = list(scenario.model.inputs)
    if axis.input not in names:
        raise SweepError(f"unknown input {axis.input!r} (inputs: {', '.join(names)})")
    if case.phase == "after":
        raise SweepError(
            f"fault {axis.fault!r} is assessed after it clears (phase: after): its severity "
            "does not change the capture analysis, so there is nothing to sweep"
        )
    i = names.index(axis.input)
    u0 = operating_inputs(scenario)
    lower, upper = case.fault_inputs.lower + u0, case.fault_inputs.upper + u0  # absolute
    gain = case.gain.copy()
    if axis.kind == "upper":
        upper[i] = value
    elif axis.kind == "lower":
        lower[i] = value
    else:
        if not 0.0 <= value <= 1.0:
            raise SweepError(f"effectiveness factor {value:g} is outside [0, 1]")
        healthy = scenario.inputs.lower[i] + u0[i], scenario.inputs.upper[i] + u0[i]
        lower[i], upper[i] = sorted((healthy[0] * value, healthy[1] * value))
        gain[i] = value
    if lower[i] > upper[i]:
        raise SweepError(
            f"{axis.input} {axis.kind} bound {value:g} empties the input box "
            f"[{lower[i]:g}, {upper[i]:g}]"
        )
    box = Box(lower - u0, upper - u0)
    return replace(
        case,
        name=f"{axis.fault}[{axis.input}.{axis.kind}={value:g}]",
        fault_inputs=box,
        inputs=box if case.phase == "during" else case.inputs,
        gain=gain,
        input_offset=None if scenario.model.operating_point is None else (gain - 1.0) * u0,
        expect=None,
    )


def nested(scenario: Scenario, axis: SeverityAxis) -> str | None:
    """``None`` when harsher values give nested (smaller) input boxes, else why not."""
    i = list(scenario.model.inputs).index(axis.input)
    if axis.kind == "effectiveness":
        u0 = operating_inputs(scenario)[i]
        lo, hi = scenario.inputs.lower[i] + u0, scenario.inputs.upper[i] + u0
        if not lo <= 0.0 <= hi:
            return (
                f"the boxes eta*[{lo:g}, {hi:g}] of {axis.input} are not nested (0 is not in "
                "the input box, so they do not shrink towards a common point)"
            )
        if not axis.mildest >= axis.harshest:
            return "an effectiveness sweep must run from the larger factor to the smaller"
        return None
    if axis.kind == "upper" and axis.mildest < axis.harshest:
        return "an upper-bound sweep must run from the larger bound to the smaller"
    if axis.kind == "lower" and axis.mildest > axis.harshest:
        return "a lower-bound sweep must run from the smaller bound to the larger"
    return None


def planned_points(scenario: Scenario, axis: SeverityAxis, points: int) -> int | None:
    """How many points :func:`sweep_severity` will assess: the grid's ``points`` when the
    boxes are not nested, else ``None`` (a bisection chooses each probe from the last).

    Raises:
        SweepError: see :func:`severity_case`.
    """
    severity_case(scenario, axis, axis.mildest)
    return max(points, 2) if nested(scenario, axis) is not None else None


def _point(scenario: Scenario, axis: SeverityAxis, max_steps: int, value: float) -> SweepPoint:
    began = time.perf_counter()
    case = replace(severity_case(scenario, axis, value), max_steps=max_steps)
    result: CaseResult = assess_case(scenario, case)
    return SweepPoint(
        value,
        result.verdict,
        result.capture.lower,
        result.capture.upper,
        result.capture.scanned,
        result.verdict == "not_tolerant"
        and result.capture.lower is None
        and not result.capture.scanned,
        result.reason,
        time.perf_counter() - began,
    )


def _severity(axis: SeverityAxis, value: float) -> float:
    """0 at the mildest value, 1 at the harshest."""
    span = axis.harshest - axis.mildest
    return 0.0 if span == 0 else (value - axis.mildest) / span


def _critical(
    axis: SeverityAxis, points: Sequence[SweepPoint]
) -> tuple[SweepPoint | None, SweepPoint | None]:
    tolerant = [p for p in points if p.verdict == "tolerant"]
    refuted = [p for p in points if p.verdict == "not_tolerant"]
    best = max(tolerant, key=lambda p: _severity(axis, p.value), default=None)
    worst = min(refuted, key=lambda p: _severity(axis, p.value), default=None)
    return best, worst


def _next_probe(
    axis: SeverityAxis, points: Sequence[SweepPoint], resolution: float
) -> float | None:
    """The midpoint of the widest gap, next to a proof, that is still above ``resolution``:
    between the last tolerant proof and the first point after it, and between the last point
    before the first not_tolerant proof and that proof."""
    ordered = sorted(points, key=lambda p: _severity(axis, p.value))
    best, worst = _critical(axis, ordered)
    gaps: list[tuple[float, float]] = []
    for left, right in itertools.pairwise(ordered):
        if (best is not None and left is best) or (worst is not None and right is worst):
            gaps.append((left.value, right.value))
    if best is not None and worst is not None and abs(worst.value - best.value) <= resolution:
        return None
    wide = [g for g in gaps if abs(g[1] - g[0]) > resolution / 4]
    if not wide:
        return None
    start, stop = max(wide, key=lambda g: abs(g[1] - g[0]))
    return (start + stop) / 2


def sweep_severity(
    scenario: Scenario,
    axis: SeverityAxis,
    resolution: float,
    max_steps: int | None = None,
    points: int = 9,
    backend: Backend = SERIAL,
    progress: Callable[[SweepPoint], None] | None = None,
) -> SweepResult:
    """Bracket the critical severity of ``axis`` to within ``resolution`` (module docstring).

    Bisection when the nesting condition holds (:func:`nested`), else a plain grid of
    ``points`` values. Cost: one Algorithm 3 case per point, about
    ``2 + log2(range / resolution)`` points per gap when bisecting. The points run on
    ``backend`` (:mod:`ftceval.execution`): a grid in parallel, a bisection's first two
    points in parallel and then one probe at a time, each chosen from the points before, so
    the points and the result do not depend on the backend. ``progress`` is called once
    per assessed point. A point that fails is reported (:class:`SweepPoint` ``error``,
    and a note) and proves nothing.

    Raises:
        SweepError: see :func:`severity_case`; ``resolution`` must be positive.
        BackendError: the backend cannot be used (:func:`ftceval.execution.connect`).
    """
    if not resolution > 0:
        raise SweepError("resolution must be positive")
    first = severity_case(scenario, axis, axis.mildest)  # validate before any work
    severity_case(scenario, axis, axis.harshest)
    steps = first.max_steps if max_steps is None else max_steps
    why = nested(scenario, axis)
    done: list[SweepPoint] = []
    with open_runner(backend) as runner:

        def run(values: Sequence[float]) -> None:
            done.extend(_map_points(runner, scenario, axis, values, steps, progress))

        if why is not None:
            run(list(np.linspace(axis.mildest, axis.harshest, max(points, 2))))
            method: Literal["bisection", "grid"] = "grid"
            notes: tuple[str, ...] = (f"no bisection: {why}; a plain grid was assessed",)
        else:
            run([axis.mildest, axis.harshest])
            while (probe := _next_probe(axis, done, resolution)) is not None:
                run([probe])
            method, notes = "bisection", ()
    notes = (
        *notes,
        *(f"{p.value:g}: the assessment failed ({p.error})" for p in done if p.error is not None),
    )
    ordered = tuple(sorted(done, key=lambda p: _severity(axis, p.value)))
    best, worst = _critical(axis, ordered) if method == "bisection" else (None, None)
    if (
        best is not None
        and worst is not None
        and _severity(axis, best.value) >= _severity(axis, worst.value)
    ):
        # the true answer is monotone: such proofs contradict each other (a bug: report it)
        notes = (
            *notes,
            f"INCONSISTENT: tolerant proven at {best.value:g} but not_tolerant at the milder "
            f"{worst.value:g}; the critical value is not reported (please report this bug)",
        )
        best = worst = None
    return SweepResult(scenario.name, axis, steps, ordered, method, best, worst, notes)


def _map_points(
    runner: Runner,
    scenario: Scenario,
    axis: SeverityAxis,
    values: Sequence[float],
    max_steps: int,
    progress: Callable[[SweepPoint], None] | None,
) -> list[SweepPoint]:
    """The points at ``values``, in that order; a failed assessment is a failed point."""

    def as_point(value: float, result: SweepPoint | Failure) -> SweepPoint:
        if isinstance(result, SweepPoint):
            return result
        return SweepPoint(value, "inconclusive", None, None, 0, False, None, 0.0, result.error)

    def done(i: int, result: SweepPoint | Failure) -> None:
        if progress is not None:
            progress(as_point(values[i], result))

    task = functools.partial(_point, scenario, axis, max_steps)
    results = runner.map(task, values, done)
    return [as_point(v, r) for v, r in zip(values, results, strict=True)]


@dataclass(frozen=True)
class SweepMap:
    """Severity × ``max_steps``: ``verdicts[i][j]`` at ``values[i]`` and ``steps[j]``."""

    scenario: str
    axis: SeverityAxis
    values: tuple[float, ...]
    steps: tuple[int, ...]
    points: tuple[SweepPoint, ...]
    verdicts: tuple[tuple[VerdictName, ...], ...]


def sweep_map(
    scenario: Scenario,
    axis: SeverityAxis,
    values: Sequence[float],
    steps: Sequence[int],
    backend: Backend = SERIAL,
    progress: Callable[[SweepPoint], None] | None = None,
) -> SweepMap:
    """The verdict map over severity values and specifications (module docstring): one
    assessment per value, searched up to ``max(steps)``, run on ``backend`` (a failed
    point is inconclusive everywhere; its ``error`` says why).

    Raises:
        SweepError: see :func:`severity_case`.
        BackendError: the backend cannot be used (:func:`ftceval.execution.connect`).
    """
    for value in values:  # validate before any work
        severity_case(scenario, axis, value)
    with open_runner(backend) as runner:
        points = _map_points(runner, scenario, axis, list(values), max(steps), progress)
    verdicts = tuple(tuple(p.verdict_at(k) for k in steps) for p in points)
    return SweepMap(
        scenario.name, axis, tuple(float(v) for v in values), tuple(steps), tuple(points), verdicts
    )
