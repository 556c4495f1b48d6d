"""The proof sentences and the ``reason_data`` JSON object, written from one structured
:data:`~ftceval.viability.reasons.Reason` (design §1). Every report (table, Markdown, JSON,
JUnit, sweeps) takes its prose from :func:`proof_text`, so the formats cannot disagree.

``reason_data`` (JSON)::

    {"kind": "no_capture", "decided_by": ["basin", "forward"],
     "context": {"initial_set": true, "scheduling": [], "enclosures": "guaranteed",
                 "stay_viable": false, "feedback": false},
     "max_steps": 5, "lower": 8, "scanned": 8, "ruled_out": ["basin", ..., "forward"]}

``kind`` is one of :data:`KINDS`; ``decided_by`` names what proved the verdict: ``states``
(the initial set leaves X), ``kernel`` (certified kernel LPs), ``basin`` (backward capture
basins), ``farkas`` (the certified infeasible horizon LP of an LTI system), ``forward`` (the
forward branch-and-bound prover), ``witness`` (a checked witness); empty when nothing did.
The other keys are the fields of the reason's dataclass; a witness appears as its ``steps``,
``method`` and ``check`` (the full witness is the case's ``witness`` key).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import fields, is_dataclass
from typing import Any

from ..viability.reasons import (
    Context,
    EmptyKernel,
    FrozenGrid,
    NoCapture,
    OutsideStates,
    Parameter,
    PointVerdict,
    Reason,
    ReferenceOutside,
    ScanTooShort,
    TimeLimit,
    Undecided,
    Witnessed,
)
from ..viability.witness import Witness

KINDS: dict[type, str] = {
    OutsideStates: "outside_states",
    EmptyKernel: "empty_kernel",
    ReferenceOutside: "reference_outside",
    NoCapture: "no_capture",
    Witnessed: "witness",
    Undecided: "undecided",
    ScanTooShort: "scan_too_short",
    TimeLimit: "time_limit",
    FrozenGrid: "frozen_grid",
}


def _vector(values: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def parameters_text(parameters: Sequence[Parameter]) -> str:
    """``F_h = 100 ml/min, T = 2``"""
    return ", ".join(f"{p.name} = {p.value:g}{' ' + p.unit if p.unit else ''}" for p in parameters)


def _start(context: Context) -> str:
    return "initial set" if context.initial_set else "initial point"


def _no_basin_contains(steps: int, context: Context) -> str:
    return (
        f"No over-approximated capture basin C_k with k <= {steps} contains the {_start(context)}"
    )


def _every_sequence(context: Context) -> str:
    names = ", ".join(context.scheduling)
    return f", for every admissible {names} sequence" if names else ""


def _samples(context: Context) -> str:
    """The qualifier of a kernel proof that rests on accepted grid samples."""
    if context.enclosures == "guaranteed":
        return ""
    return " (resting on grid samples: analysis.allow_sampled_enclosures)"


def _viable(context: Context) -> str:
    return ", ending in a viable state" if context.stay_viable else ""


@functools.singledispatch
def _sentence(reason: object) -> str:
    raise TypeError(f"no sentence for {type(reason).__name__}")  # a new Reason kind needs one


@_sentence.register
def _outside_states(r: OutsideStates) -> str:
    return (
        f"The {_start(r.context)} is not inside the state constraints X: no admissible "
        "trajectory starts there (never capturable)."
    )


@_sentence.register
def _empty_kernel(r: EmptyKernel) -> str:
    held = (
        "none ends in a viable state (specification.stay_viable)"
        if r.reference is None
        else f"the reference {_vector(r.reference)} cannot be held"
    )
    return (
        f"The viability kernel under these bounds is empty (certified LP, iteration "
        f"{r.iterations}): no trajectory stays in the state constraints"
        f"{_every_sequence(r.context)}, so {held}{_samples(r.context)}."
    )


@_sentence.register
def _reference_outside(r: ReferenceOutside) -> str:
    return (
        f"The reference {_vector(r.reference)} lies outside the over-approximated viability "
        f"kernel (certified LP): it is not achievable{_every_sequence(r.context)}"
        f"{_samples(r.context)}."
    )


@_sentence.register
def _no_capture(r: NoCapture) -> str:
    c = r.context
    needed = (
        f"at least {r.lower} steps are needed"
        if r.lower is not None
        else f"more than {r.scanned} steps are needed"
    )
    if c.initial_set:  # design §1: the whole set at one common step k
        needed += " for the whole set at one common step"
    also = " or has a certified infeasible horizon LP" if "farkas" in r.ruled_out else ""
    if "forward" in r.ruled_out:
        also += " or is ruled out by the forward branch-and-bound prover"
    feedback = (
        ", whatever feedback policy is used against the disturbance range" if c.feedback else ""
    )
    samples = (
        " (the backward enclosures rest on grid samples, accepted by "
        "analysis.allow_sampled_enclosures: proven for the sampled values only)"
        if c.enclosures == "accepted"
        else ""
    )
    return (
        f"{_no_basin_contains(r.max_steps, c)}{also} (certified LP tests): {needed} to reach "
        f"the target through X{_viable(c)}{feedback}{_every_sequence(c)}{samples}."
    )


@_sentence.register
def _witnessed(r: Witnessed) -> str:
    who = "every point of the initial set" if r.context.initial_set else "the initial point"
    held = f" with {parameters_text(r.parameters)} held constant" if r.parameters else ""
    w = r.witness
    return (
        f"A witness brings {who} into the target in {w.steps} steps (<= {r.max_steps})"
        f" through X{_viable(r.context)}{held}: {w.method}, {w.check}."
    )


@_sentence.register
def _undecided(r: Undecided) -> str:
    n = r.max_steps
    upper = "none found" if r.upper is None else f"{r.upper} steps"
    if r.upper is None and r.optimised:
        upper = f"none found up to {n} steps by trajectory optimisation"
    why = (
        "the backward enclosures rest on grid samples, so they prove no lower bound "
        "(analysis.allow_sampled_enclosures accepts them); "
        if r.context.enclosures == "sampled"
        else ""
    )
    return (
        f"Capture may be possible in {r.lower} <= {n} steps ({why}over-approximated "
        f"basins), but no checked witness within {n} steps (shortest: {upper})."
    )


@_sentence.register
def _scan_too_short(r: ScanTooShort) -> str:
    return (
        f"{_no_basin_contains(r.scanned, r.context)}, but the scan stops below max_steps = "
        f"{r.max_steps} (analysis.max_capture_steps)."
    )


def _proven_so_far(r: TimeLimit) -> str:
    if r.scanned is None:
        return "no bound (stopped before the basin scan)"
    if r.lower is None:
        return f"more than {r.scanned} steps"
    return f"at least {r.lower} steps"


@_sentence.register
def _time_limit(r: TimeLimit) -> str:
    return (
        f"Time limit of {r.seconds:g} s per case reached (analysis.time_limit, or "
        f"--case-time-limit) before a proof either way; proven so far: {_proven_so_far(r)}."
    )


def grid_map(points: Sequence[PointVerdict]) -> str:
    """The tolerance map: runs of equal verdicts along one parameter, else counts."""
    if points and len(points[0].parameters) == 1:
        name = points[0].parameters[0].name
        runs: list[tuple[str, float, float]] = []
        for p in points:
            value = p.parameters[0].value
            if runs and runs[-1][0] == p.verdict:
                runs[-1] = (p.verdict, runs[-1][1], value)
            else:
                runs.append((p.verdict, value, value))
        return f"{name}: " + ", ".join(f"{v} in [{a:g}, {b:g}]" for v, a, b in runs)
    counts = {
        v: sum(p.verdict == v for p in points) for v in ("tolerant", "not_tolerant", "inconclusive")
    }
    return ", ".join(f"{k}: {c}" for k, c in counts.items() if c) + " grid points"


@_sentence.register
def _frozen_grid(r: FrozenGrid) -> str:
    bad = r.first_refuted
    at = f" At {parameters_text(bad.parameters)}: {proof_text(bad.reason)}" if bad else ""
    return f"Frozen scheduling, per grid point: {grid_map(r.points)}.{at}"


def proof_text(reason: Reason) -> str:
    """The sentence that states ``reason`` (one per kind, module docstring).

    >>> from ftceval.viability.reasons import Context, NoCapture
    >>> print(proof_text(NoCapture(Context(initial_set=False), 5, 8, 8, ("basin",) * 8)))
    No over-approximated capture basin C_k with k <= 5 contains the initial point (certified
    LP tests): at least 8 steps are needed to reach the target through X.
    """
    return _sentence(reason)


def decided_by(reason: Reason) -> list[str]:
    """What proved the verdict (module docstring); the worst grid point's for a frozen grid."""
    if isinstance(reason, OutsideStates):
        return ["states"]
    if isinstance(reason, EmptyKernel | ReferenceOutside):
        return ["kernel"]
    if isinstance(reason, NoCapture):
        return list(dict.fromkeys(reason.ruled_out))
    if isinstance(reason, Witnessed):
        return ["witness"]
    if isinstance(reason, FrozenGrid):
        bad = reason.first_refuted
        return [] if bad is None else decided_by(bad.reason)
    return []


def _value(value: Any) -> Any:
    """A field of a reason as JSON (tuples as lists, dataclasses as objects)."""
    if isinstance(value, Witness):
        return {"steps": value.steps, "method": value.method, "check": value.check}
    if isinstance(value, PointVerdict):
        return {
            "parameters": _value(value.parameters),
            "verdict": value.verdict,
            "reason": reason_document(value.reason),
        }
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _value(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, tuple | list):
        return [_value(v) for v in value]
    return value


def reason_document(reason: Reason) -> dict[str, Any]:
    """``reason`` as the ``reason_data`` JSON object (module docstring)."""
    body = {f.name: _value(getattr(reason, f.name)) for f in fields(reason)}
    return {"kind": KINDS[type(reason)], "decided_by": decided_by(reason), **body}
