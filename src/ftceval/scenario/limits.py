"""Budgets of a scenario file: a small file must not exhaust the machine.

Two tiers (``scenarios/README.md``, "Limits"):

- **limits**, with defaults a file may raise in ``analysis.limits`` (``grid_points: 50000``):
  the sizes that multiply the work (grid points, enclosure cells, input pieces, steps,
  witness starts, definitions, ...) and their product, the estimated :func:`work`;
- **hard ceilings** that protect memory and that no file can raise: a raised limit itself
  stays below its ceiling (:class:`LimitsSpec` is validated against them, and the schema's
  per-field bounds are the ceilings).

Every refusal names the limit, the value and how to raise it. The checks run before any
expression is compiled or matrix evaluated (:func:`size_problems`), and the product once the
model is known (:func:`work_problems`). A per-case wall-clock limit (``analysis.time_limit``)
bounds what the estimate cannot (design §1: such a case is ``inconclusive``).

The command line sets these budgets over every file's (``--limit``, ``--case-time-limit``,
``--prover-max-boxes``, ``--prover-max-seconds``); its values are checked by the same schema
fields as a file's (:func:`validated`) and travel with the scenario (``with_*``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

if TYPE_CHECKING:
    from .scenario import Scenario
    from .schema import ScenarioSpec

Path = tuple[str | int, ...]
Problem = tuple[Path, str]  # where in the file, and the message


@dataclass(frozen=True)
class Limit:
    """One raisable limit: its default, the hard ceiling it may be raised to, what it counts."""

    name: str
    default: int
    ceiling: int
    counts: str


LIMITS = {
    limit.name: limit
    for limit in (
        Limit("parameters", 4, 8, "scheduling parameters"),
        Limit("points", 1001, 100_001, "grid points of one parameter"),
        Limit("grid_points", 10_000, 1_000_000, "points of the parameter grid (their product)"),
        Limit("cells", 10_000, 1_000_000, "enclosure cells (grid cells x cell_refinement)"),
        Limit("cell_refinement", 64, 4096, "enclosure cells per grid cell"),
        Limit("max_steps", 500, 10_000, "steps of specification.max_steps or a fault's"),
        Limit("max_capture_steps", 1000, 20_000, "basins scanned (analysis.max_capture_steps)"),
        Limit("max_iterations", 10_000, 1_000_000, "kernel iterations"),
        Limit("witness_starts", 64, 4096, "starts of the witness search"),
        Limit("input_pieces", 256, 65_536, "pieces of each state-dependent input"),
        Limit("horizon", 200, 10_000, "MPC horizon of the replay"),
        Limit("replay_steps", 10_000, 1_000_000, "replay steps (mpc.duration / sample_time)"),
        Limit("definitions", 200, 2000, "model definitions"),
        Limit("work", 10_000_000, 100_000_000_000, "estimated work (see work() below)"),
    )
}


NO_LIMITS: Mapping[str, int] = MappingProxyType({})
"""No ``--limit`` given: the file's ``analysis.limits`` (and the defaults) alone."""


def ceiling(name: str) -> int:
    """The hard ceiling of a limit (the schema's bound on the field it limits)."""
    return LIMITS[name].ceiling


def _field(name: str) -> Any:
    limit = LIMITS[name]
    return Field(
        None,
        ge=1,
        le=limit.ceiling,
        description=f"{limit.counts}: default {limit.default}, at most {limit.ceiling}",
    )


class LimitsSpec(BaseModel):
    """``analysis.limits``: raise (or lower) a default limit, up to its hard ceiling."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    parameters: int | None = _field("parameters")
    points: int | None = _field("points")
    grid_points: int | None = _field("grid_points")
    cells: int | None = _field("cells")
    cell_refinement: int | None = _field("cell_refinement")
    max_steps: int | None = _field("max_steps")
    max_capture_steps: int | None = _field("max_capture_steps")
    max_iterations: int | None = _field("max_iterations")
    witness_starts: int | None = _field("witness_starts")
    input_pieces: int | None = _field("input_pieces")
    horizon: int | None = _field("horizon")
    replay_steps: int | None = _field("replay_steps")
    definitions: int | None = _field("definitions")
    work: int | None = _field("work")

    def of(self, name: str) -> int:
        """The limit in force: the file's value, else the default."""
        given: int | None = getattr(self, name)
        return LIMITS[name].default if given is None else given


def _beyond(limits: LimitsSpec, name: str, value: float, what: str) -> str | None:
    """The refusal of ``value`` beyond limit ``name`` (``None``: within it)."""
    allowed = limits.of(name)
    if value <= allowed:
        return None
    return (
        f"{what} beyond the limit of {allowed} (raise it with analysis.limits.{name}, up to "
        f"{LIMITS[name].ceiling}; see Limits in scenarios/README.md)"
    )


def grid_sizes(spec: ScenarioSpec) -> list[int]:
    """Grid points per parameter (a degenerate range has one, as ``Parameter.grid``)."""
    return [1 if p.range[0] == p.range[1] else max(p.points, 2) for p in spec.parameters.values()]


def enclosure_cells(sizes: list[int], refinement: int) -> int:
    """Cells of the varying semantics: every grid cell split ``refinement`` times per
    parameter (a one-point parameter: one degenerate cell)."""
    return math.prod((n - 1) * refinement if n > 1 else 1 for n in sizes)


def size_problems(spec: ScenarioSpec) -> list[Problem]:
    """Every size of ``spec`` against its limit in force. Cost: O(size of the file)."""
    limits = spec.analysis.limits
    a = spec.analysis
    checks: list[tuple[Path, str, float, str]] = [
        (("parameters",), "parameters", len(spec.parameters), f"{len(spec.parameters)} entries,"),
        (
            ("model", "definitions"),
            "definitions",
            len(spec.model.definitions),
            f"{len(spec.model.definitions)} definitions,",
        ),
        (("specification", "max_steps"), "max_steps", spec.specification.max_steps, ""),
        (("analysis", "cell_refinement"), "cell_refinement", a.cell_refinement, ""),
        (("analysis", "max_iterations"), "max_iterations", a.max_iterations, ""),
        (("analysis", "witness_starts"), "witness_starts", a.witness_starts, ""),
        (("analysis", "input_pieces"), "input_pieces", a.input_pieces, ""),
        (("mpc", "horizon"), "horizon", spec.mpc.horizon, ""),
    ]
    if a.max_capture_steps is not None:
        checks.append(
            (("analysis", "max_capture_steps"), "max_capture_steps", a.max_capture_steps, "")
        )
    checks += [
        (("faults", k, "max_steps"), "max_steps", f.max_steps, "")
        for k, f in enumerate(spec.faults)
        if f.max_steps is not None
    ]
    checks += [
        (("parameters", name, "points"), "points", p.points, "")
        for name, p in spec.parameters.items()
    ]
    problems = []
    for path, name, value, what in checks:
        message = _beyond(limits, name, value, what or f"{value} is")
        if message is not None:
            problems.append((path, message))
    return problems + list(_product_problems(spec))


def _product_problems(spec: ScenarioSpec) -> Iterator[Problem]:
    """The grid (frozen semantics: one LTI system per point) and the enclosure cells (varying
    semantics): a few parameters of a few hundred points each multiply into millions."""
    sizes = grid_sizes(spec)
    points = math.prod(sizes)
    message = _beyond(
        spec.analysis.limits,
        "grid_points",
        points,
        f"the parameter grid has {points} points ({' x '.join(map(str, sizes))}),",
    )
    if message is not None:
        yield ("parameters",), message
        return
    refinement = spec.analysis.cell_refinement
    cells = enclosure_cells(sizes, refinement)
    message = _beyond(
        spec.analysis.limits,
        "cells",
        cells,
        f"{cells} enclosure cells (grid cells x cell_refinement {refinement}),",
    )
    if spec.parameters and spec.analysis.semantics == "varying" and message is not None:
        yield ("analysis", "cell_refinement"), message
    duration, sample_time = spec.mpc.duration, spec.model.sample_time or 1.0
    if duration is not None:
        steps = duration / sample_time
        message = _beyond(
            spec.analysis.limits,
            "replay_steps",
            steps,
            f"{duration:g} s is {steps:.3g} sample times,",
        )
        if message is not None:
            yield ("mpc", "duration"), message


@dataclass(frozen=True)
class Work:
    """The estimated work of ``assess`` on a file, in backward cell-steps (one enclosure cell
    pushed one step back through one input piece) and witness trials (one start tried at
    one horizon on one frozen grid point), each weighted by the square of the number of
    states (the interval and zonotope arithmetic of a step grows at least so): the factors
    and their product."""

    states: int
    cases: int
    systems: int
    pieces: int
    steps: int
    grid_points: int
    starts: int
    sweep: int

    @property
    def total(self) -> int:
        backward = self.systems * self.pieces * self.steps
        witnesses = self.grid_points * self.starts * self.steps
        return self.cases * (backward + witnesses) * self.sweep * self.states**2

    def __str__(self) -> str:
        return (
            f"{self.cases} cases x ({self.systems} systems x {self.pieces} input pieces + "
            f"{self.grid_points} grid points x {self.starts} witness starts) x {self.steps} "
            f"steps"
            + (f" x {self.sweep} sweep values" if self.sweep > 1 else "")
            + f" x {self.states}^2 states"
        )


def work(spec: ScenarioSpec, state_dependent: bool, sweep: bool = False) -> Work:
    """The work estimate of :class:`Work`: per case (the healthy one and each fault), the
    backward systems (enclosure cells, or frozen grid points) times the input pieces (1 for
    a model whose ``B`` does not depend on the state) times the steps (kernel iterations
    plus scanned basins), and the witness search (grid points x starts x scanned steps),
    times the squared number of states.
    ``sweep``: times the assessments of the file's ``sweep`` map (or bisection). An upper
    estimate of the loops, not of their cost per step (which grows with the dimensions)."""
    a = spec.analysis
    sizes = grid_sizes(spec)
    points = math.prod(sizes)
    cells = enclosure_cells(sizes, a.cell_refinement) if spec.parameters else 1
    systems = cells if a.semantics == "varying" else points
    longest = max([spec.specification.max_steps, *(f.max_steps or 0 for f in spec.faults)])
    scanned = max(a.max_capture_steps or max(3 * spec.specification.max_steps, 20), longest)
    return Work(
        states=len(spec.model.states),
        cases=1 + len(spec.faults),
        systems=systems,
        pieces=a.input_pieces if state_dependent else 1,
        steps=a.max_iterations + scanned,
        grid_points=points,
        starts=a.witness_starts,
        sweep=_sweep_runs(spec) if sweep else 1,
    )


def _sweep_runs(spec: ScenarioSpec) -> int:
    """Assessments of the ``sweep`` block: its severity x max_steps map, or a bisection
    (log2 of range / resolution, plus the grid fallback's points)."""
    block = spec.sweep
    if block is None:
        return 1
    if block.max_steps is not None:
        return block.points * (block.max_steps[1] - block.max_steps[0] + 1)
    span = abs(block.harshest - block.mildest)
    return block.points + max(math.ceil(math.log2(max(span / block.gap, 1.0))), 1) + 2


def work_problems(spec: ScenarioSpec, state_dependent: bool) -> list[Problem]:
    """The work of ``assess`` (and of the ``sweep`` block) against the limit ``work``."""
    estimates = [(("analysis",), work(spec, state_dependent))]
    if spec.sweep is not None:
        estimates.append((("sweep",), work(spec, state_dependent, sweep=True)))
    for path, estimate in estimates:
        message = _beyond(
            spec.analysis.limits,
            "work",
            estimate.total,
            f"estimated work {estimate.total:.3g} ({estimate}) is",
        )
        if message is not None:
            return [(path, message)]
    return []


def parse_limits(texts: Iterable[str]) -> dict[str, int]:
    """``--limit NAME=VALUE`` options as a mapping, each value checked against its hard
    ceiling as in a file's ``analysis.limits``.

    Raises:
        ValueError: a malformed option, an unknown name, or a value outside ``1..ceiling``;
            the message names the limits or the ceiling.
    """
    limits: dict[str, int] = {}
    for text in texts:
        name, _, value = text.partition("=")
        name = name.strip()
        if name not in LIMITS:
            raise ValueError(f"--limit {text!r}: unknown limit (limits: {', '.join(LIMITS)})")
        try:
            limits[name] = int(value)
        except ValueError:
            raise ValueError(f"--limit {text!r}: give NAME=INTEGER") from None
    validated(
        LimitsSpec,
        limits,
        lambda name, reason: (
            f"--limit {name}={limits[name]}: {reason} (the hard ceiling of "
            f"{name} is {ceiling(name)})"
        ),
    )
    return limits


Spec = TypeVar("Spec", bound=BaseModel)


def validated(
    spec: type[Spec],
    values: Mapping[str, object],
    refusal: Callable[[str, str], str],
    error: type[ValueError] = ValueError,
) -> Spec:
    """``values`` as the schema model ``spec``: command-line values checked as a file's
    would be.

    Raises:
        ValueError: (or ``error``) ``refusal(field, reason)`` of the first field refused,
            with pydantic's reason.
    """
    try:
        return spec.model_validate(values)
    except ValidationError as refused:
        first = refused.errors()[0]
        raise error(refusal(str(first["loc"][0]), first["msg"])) from None


def with_limits(spec: ScenarioSpec, limits: Mapping[str, int]) -> ScenarioSpec:
    """``spec`` with the limits of ``limits`` (from the command line) in force over the
    file's ``analysis.limits``."""
    if not limits:
        return spec
    merged = {**spec.analysis.limits.model_dump(exclude_none=True), **limits}
    analysis = spec.analysis.model_copy(update={"limits": LimitsSpec.model_validate(merged)})
    return spec.model_copy(update={"analysis": analysis})


def with_case_time_limit(scenario: Scenario, seconds: float | None) -> Scenario:
    """``scenario`` with ``analysis.time_limit`` replaced by ``seconds`` (``None`` or 0:
    unchanged), as ``--case-time-limit`` asks: the value travels with the scenario, so it
    holds in worker processes too."""
    if not seconds:
        return scenario
    analysis = scenario.analysis.model_copy(update={"time_limit": float(seconds)})
    return replace(scenario, analysis=analysis)


@dataclass(frozen=True)
class ProverOverride:
    """A budget of the forward prover (design §8) in force over every file's
    ``analysis.prover`` (``ftceval assess --prover-max-boxes / --prover-max-seconds``);
    ``None``: the file's value. Checked at construction against the bounds of those schema
    fields, so that a value no file may hold is refused here too.

    Raises:
        ValueError: a value outside the bounds of ``analysis.prover.max_boxes`` or
            ``max_seconds``; the message names the option and the bound.

    >>> ProverOverride(max_boxes=5000).given
    {'max_boxes': 5000}
    """

    max_boxes: int | None = None
    max_seconds: float | None = None

    def __post_init__(self) -> None:
        from .schema import ProverSpec  # the schema imports this module

        given = self.given
        validated(
            ProverSpec,
            given,
            lambda name, reason: (
                f"--prover-{name.replace('_', '-')} {given[name]}: {reason} "
                f"(as analysis.prover.{name} in a file)"
            ),
        )

    @property
    def given(self) -> dict[str, int | float]:
        """The fields set, by their name in ``analysis.prover``."""
        values = {"max_boxes": self.max_boxes, "max_seconds": self.max_seconds}
        return {name: value for name, value in values.items() if value is not None}


def with_prover_budget(scenario: Scenario, budget: ProverOverride) -> Scenario:
    """``scenario`` with ``budget`` in force over its ``analysis.prover`` (nothing given:
    unchanged), and a warning that says so (with the file's values, and whether the file
    disables the prover, which a budget does not undo). The value travels with the
    scenario, so it holds in worker processes too."""
    given = budget.given
    if not given:
        return scenario
    prover = scenario.analysis.prover
    changes = ", ".join(f"{name} {getattr(prover, name)} -> {v}" for name, v in given.items())
    note = f"analysis.prover overridden on the command line: {changes}"
    if not prover.enabled:
        note += " (no effect: the file disables the prover, analysis.prover.enabled: false)"
    analysis = scenario.analysis.model_copy(update={"prover": prover.model_copy(update=given)})
    return replace(scenario, analysis=analysis, warnings=(*scenario.warnings, note))
