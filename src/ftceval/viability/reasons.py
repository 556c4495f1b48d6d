"""Why a verdict holds, as data: one frozen dataclass per kind of argument (design §1).

The viability layer returns a :data:`Reason` with every case; :mod:`ftceval.report.proofs`
writes the sentence (table, Markdown, JUnit) and the ``reason_data`` JSON object from it, so
the prose lives in one place and programs read the same argument as people.

Which prover decided is part of the data:

- ``not_tolerant`` — :class:`OutsideStates` (the initial set leaves X), :class:`EmptyKernel`
  and :class:`ReferenceOutside` (certified kernel LPs, Algorithm 1), :class:`NoCapture`
  (every basin ``C_k``, ``k <= max_steps``, ruled out: per ``k`` by the backward basin, the
  LP certificate of an LTI horizon, or the forward prover, design §4, §8);
- ``tolerant`` — :class:`Witnessed` (a checked witness, design §1);
- ``inconclusive`` — :class:`Undecided`, :class:`ScanTooShort`, :class:`TimeLimit`;
- frozen scheduling — :class:`FrozenGrid` (the map of the grid points' verdicts, and the
  reason of the first point proven ``not_tolerant``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

from .steps import CaptureSteps
from .witness import Witness

VerdictName = Literal["tolerant", "not_tolerant", "inconclusive"]

Enclosures = Literal["guaranteed", "accepted", "sampled"]
"""How the backward steps were enclosed: ``guaranteed`` (interval evaluation), ``accepted``
(grid samples, opted in with ``analysis.allow_sampled_enclosures``), ``sampled`` (grid
samples: they prove nothing)."""


@dataclass(frozen=True)
class Parameter:
    """One scheduling parameter at a value, with its unit (``""``: none)."""

    name: str
    value: float
    unit: str = ""


@dataclass(frozen=True)
class Context:
    """What qualifies every argument of one analysis.

    ``initial_set``: a set (else a point) must be captured; ``scheduling``: the varying
    parameters the answer covers every sequence of (design §2; empty: none, or frozen);
    ``feedback``: the disturbance is a range, so capture is for every disturbance sequence
    with feedback; ``stay_viable``: capture must end in a viable state."""

    initial_set: bool
    scheduling: tuple[str, ...] = ()
    enclosures: Enclosures = "guaranteed"
    stay_viable: bool = False
    feedback: bool = False


@dataclass(frozen=True)
class OutsideStates:
    """The initial set is not inside X: no admissible trajectory starts there."""

    context: Context


@dataclass(frozen=True)
class EmptyKernel:
    """The over-approximated viability kernel is empty (certified LP at ``iterations``), so
    no trajectory stays in X: no viable end (``reference is None``, stay_viable) or the
    given ``reference`` cannot be held."""

    context: Context
    iterations: int
    reference: tuple[float, ...] | None


@dataclass(frozen=True)
class ReferenceOutside:
    """The given reference lies outside the over-approximated kernel (certified LP)."""

    context: Context
    reference: tuple[float, ...]


Prover = Literal["basin", "farkas", "forward"]
"""What ruled a step count ``k`` out: the over-approximated backward basin (``"basin"``:
empty, or a certified non-membership / non-containment), the certified infeasible horizon
LP of an LTI system (``"farkas"``), the forward branch-and-bound prover (``"forward"``)."""


@dataclass(frozen=True)
class NoCapture:
    """No ``k <= max_steps`` can capture: ``ruled_out[k]`` is what excluded ``k``.

    ``lower``: the proven lower bound (``None``: more than ``scanned`` steps)."""

    context: Context
    max_steps: int
    lower: int | None
    scanned: int
    ruled_out: tuple[Prover, ...]


@dataclass(frozen=True)
class Witnessed:
    """A checked witness of ``witness.steps <= max_steps`` steps, at the scheduling values
    ``parameters`` it holds constant (empty: none)."""

    context: Context
    max_steps: int
    witness: Witness
    parameters: tuple[Parameter, ...] = ()


@dataclass(frozen=True)
class Undecided:
    """Capture may be possible in ``lower <= max_steps`` steps (a basin may contain the
    start), but no checked witness within ``max_steps`` (``upper``: the shortest found past
    it). ``optimised``: witnesses were searched by trajectory optimisation (no LP), which
    stopped at ``max_steps``."""

    context: Context
    max_steps: int
    lower: int
    upper: int | None
    optimised: bool


@dataclass(frozen=True)
class ScanTooShort:
    """Every basin up to ``scanned < max_steps`` is ruled out, but the scan stopped there
    (``analysis.max_capture_steps``)."""

    context: Context
    max_steps: int
    scanned: int


@dataclass(frozen=True)
class TimeLimit:
    """The case ran out of its time limit (``seconds``) before a proof either way; proven
    so far: ``lower`` steps at least (``scanned`` set and ``lower is None``: more than
    ``scanned``; ``scanned is None``: stopped before the basin scan)."""

    seconds: float
    lower: int | None
    scanned: int | None


@dataclass(frozen=True)
class PointVerdict:
    """The verdict at one frozen grid point, its bracket and its reason."""

    parameters: tuple[Parameter, ...]
    verdict: VerdictName
    capture: CaptureSteps
    reason: Reason

    @property
    def values(self) -> dict[str, float]:
        """The grid point as ``{name: value}``."""
        return {p.name: p.value for p in self.parameters}


@dataclass(frozen=True)
class FrozenGrid:
    """Frozen scheduling (design §2): the verdict of every grid point, aggregated robustly;
    the first point proven ``not_tolerant`` (if any) names the reason."""

    points: tuple[PointVerdict, ...]

    @property
    def first_refuted(self) -> PointVerdict | None:
        return next((p for p in self.points if p.verdict == "not_tolerant"), None)


Reason: TypeAlias = (
    OutsideStates
    | EmptyKernel
    | ReferenceOutside
    | NoCapture
    | Witnessed
    | Undecided
    | ScanTooShort
    | TimeLimit
    | FrozenGrid
)
