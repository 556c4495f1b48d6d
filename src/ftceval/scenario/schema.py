"""The scenario file format: pydantic v2 models, ``extra="forbid"`` everywhere.

This module checks structure and types only; the cross-field checks (shapes against the named
states, bounds order, expressions) are in :mod:`ftceval.scenario.checks`, which can point at
the exact entry. ``scenarios/README.md`` documents every field with examples.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from .limits import LimitsSpec, ceiling

Number = float
Entry = float | str
Matrix = list[list[Entry]]
PositiveInt = Annotated[int, Field(ge=1)]

# Budgets: a small file must not exhaust the machine (scenarios/README.md, "Limits"). The
# fields below are bounded by hard ceilings; the default limits under them, which a file may
# raise in analysis.limits, and their products are checked by ftceval.scenario.limits.
MAX_VARIABLES = 50
MAX_ORDER = 1000
MAX_FAULTS = 100
MAX_PARAMETERS = ceiling("parameters")
MAX_POINTS = ceiling("points")
MAX_STEPS = ceiling("max_steps")
MAX_CAPTURE_STEPS = ceiling("max_capture_steps")
MAX_ITERATIONS = ceiling("max_iterations")
MAX_HORIZON = ceiling("horizon")
MAX_WITNESS_STARTS = ceiling("witness_starts")
MAX_CELL_REFINEMENT = ceiling("cell_refinement")
MAX_INPUT_PIECES = ceiling("input_pieces")
MAX_TIME_LIMIT = 86_400.0  # seconds per case


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


IDENTIFIER_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
# no C0/C1 controls (ESC, NUL, line breaks) nor bidirectional overrides: names reach terminals
TEXT_PATTERN = r"^[^\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]*$"
Identifier = Annotated[str, Field(pattern=IDENTIFIER_PATTERN, max_length=64)]
Label = Annotated[str, Field(pattern=TEXT_PATTERN, min_length=1, max_length=200)]


class NamedVariable(Strict):
    name: Identifier
    unit: Label | None = None


Variable = Identifier | NamedVariable


class OperatingPointSpec(Strict):
    """The point a model in deviation variables is written around (design §9)."""

    states: list[float] = Field(description="x0, one value per state")
    inputs: list[float] = Field(description="u0, one value per input")


class ModelSpec(Strict):
    """The plant: ``x+ = f(x, u, d)`` (or ``x' = f``), written either as the LPV matrices of
    Eq. (1), ``A x + B u + Bd d``, or as one expression per state (``dynamics``)."""

    time: Literal["discrete", "continuous"] = "discrete"
    discretization: Literal["euler", "zoh"] | None = Field(
        None, description="required for continuous time (dynamics: euler only)"
    )
    sample_time: float | None = Field(None, gt=0)
    states: list[Variable] = Field(min_length=1, max_length=MAX_VARIABLES)
    inputs: list[Variable] = Field(min_length=1, max_length=MAX_VARIABLES)
    disturbances: list[Variable] = Field(default_factory=list, max_length=MAX_VARIABLES)
    constants: dict[Identifier, float] = Field(default_factory=dict)
    definitions: dict[Identifier, str] = Field(
        default_factory=dict,
        description="named sub-expressions, evaluated in order, usable in later entries",
    )
    A: Matrix | None = Field(None, description="with B (and Bd): the LPV form of Eq. (1)")
    B: Matrix | None = None
    Bd: Matrix | None = None
    dynamics: dict[Identifier, str] | None = Field(
        None,
        max_length=MAX_VARIABLES,
        description=(
            "instead of A/B/Bd: one expression per state, x+ (discrete time) or dx/dt "
            "(continuous time, forward Euler), over states, inputs, disturbances, parameters, "
            "constants and definitions"
        ),
    )
    operating_point: OperatingPointSpec | None = Field(
        None,
        description=(
            "the model is in deviation variables x - x0, u - u0: bounds, target, initial sets "
            "and faults are given for absolute values and translated by the operating point"
        ),
    )


class ParameterSpec(Strict):
    """An exogenous scheduling parameter: its range and the grid used over it."""

    range: tuple[float, float]
    points: PositiveInt = Field(
        11,
        le=MAX_POINTS,
        description="grid points over the range (all parameters' product: "
        "at most 10000; grid cells times analysis.cell_refinement: at most 10000)",
    )
    unit: Label | None = None


class BoundsSpec(Strict):
    lower: list[float]
    upper: list[float]


class DisturbanceSpec(Strict):
    """A fixed value, or bounds (the analysis is then robust: every d in the box)."""

    value: list[float] | None = None
    lower: list[float] | None = None
    upper: list[float] | None = None


class ConstraintsSpec(Strict):
    states: BoundsSpec
    inputs: BoundsSpec
    disturbances: DisturbanceSpec | None = None


class SetSpec(Strict):
    """A point (``point``), a box by centre and radius (scalar or per state), or by bounds."""

    point: list[float] | None = None
    center: list[float] | None = None
    radius: float | list[float] | None = None
    lower: list[float] | None = None
    upper: list[float] | None = None


Verdict = Literal["tolerant", "not_tolerant", "inconclusive"]


class FaultSpec(Strict):
    """An actuator fault and the strategy applied (paper, Section 3.2)."""

    name: Label
    description: str | None = None
    strategy: Literal["accommodation", "reconfiguration", "effectiveness"]
    inputs: dict[str, tuple[float, float]] | None = Field(
        None, description="accommodation: new [lower, upper] of these inputs"
    )
    removed: list[str] | None = Field(None, description="reconfiguration: inputs unplugged")
    effectiveness: dict[str, float] | None = Field(
        None, description="loss of effectiveness: input column scaled by this factor in [0, 1]"
    )
    window: tuple[float, float] | None = Field(None, description="seconds; used by the replay")
    phase: Literal["during", "after"] = Field(
        "during",
        description=(
            "during: capture under the faulty bounds; after: the fault has cleared at the end "
            "of its window, capture from `initial` with the healthy bounds (the paper's robot)"
        ),
    )
    initial: SetSpec | None = None
    max_steps: int | None = Field(None, ge=0, le=MAX_STEPS)
    expect: Verdict | None = None


class SpecificationSpec(Strict):
    max_steps: int = Field(ge=0, le=MAX_STEPS)
    alpha: float = Field(0.2, ge=0)
    stay_viable: bool = Field(
        False,
        description=(
            "false: capture means entering the target within max_steps with every state in X; "
            "true: also end in a viable state (Definition 2.2): basins start from the target "
            "intersected with the over-approximated kernel, and witnesses must end in a "
            "certified viable set (a box that a constant admissible input keeps invariant)"
        ),
    )


class ProverSpec(Strict):
    """The forward branch-and-bound prover of lower bounds (nonlinear and varying plants)."""

    enabled: bool = Field(
        True, description="raise the backward lower bound by forward branch and bound"
    )
    max_boxes: PositiveInt = Field(200_000, le=10_000_000, description="boxes per horizon N")
    max_seconds: float = Field(10.0, gt=0, le=3600, description="seconds per horizon N")
    lp: bool = Field(
        False,
        description=(
            "also prune by a certified joint LP over the whole trajectory with the backward "
            "basins as sets (design §8); off: on the robot it saves 22 of 1,711 boxes at "
            "N = 8 for 3-8x the time (benchmarks/bench_prover.py, variant basins_lp)"
        ),
    )


class AnalysisSpec(Strict):
    semantics: Literal["varying", "frozen"] = "varying"
    reduction: Literal["girard", "combastel"] = "girard"
    order: float = Field(20, ge=1, le=MAX_ORDER)
    max_iterations: PositiveInt = Field(100, le=MAX_ITERATIONS)
    tolerance: float = Field(1e-6, ge=0)
    basin: Literal["every_step", "end_only"] = "every_step"
    max_capture_steps: PositiveInt | None = Field(None, le=MAX_CAPTURE_STEPS)
    witness_starts: PositiveInt = Field(4, le=MAX_WITNESS_STARTS)
    cell_refinement: PositiveInt = Field(
        4,
        le=MAX_CELL_REFINEMENT,
        description="varying semantics: each grid cell is split into this many enclosure cells",
    )
    replay_witness: bool = Field(
        False, description="let a checked closed-loop MPC replay witness an inconclusive case"
    )
    input_pieces: PositiveInt = Field(
        16,
        le=MAX_INPUT_PIECES,
        description="quasi-LPV: pieces of each state-dependent input in the backward step",
    )
    allow_sampled_enclosures: bool = Field(
        False,
        description=(
            "where a backward enclosure falls back to grid samples, let it prove not_tolerant "
            "(the proof then says it rests on samples); by default such a case is inconclusive"
        ),
    )
    prover: ProverSpec = ProverSpec()
    time_limit: float | None = Field(
        None,
        gt=0,
        le=MAX_TIME_LIMIT,
        description=(
            "seconds of wall clock per case: a case still running then is inconclusive with "
            "reason 'time limit' (ftceval assess --case-time-limit overrides it)"
        ),
    )
    limits: LimitsSpec = Field(
        LimitsSpec(), description="raise the default limits (scenarios/README.md, Limits)"
    )
    sets: Literal["zonotope", "constrained"] = Field(
        "zonotope",
        description=(
            "set representation of kernels and basins: constrained zonotopes intersect exactly "
            "(exact LTI basins, any A), zonotopes over-approximate every intersection"
        ),
    )


class DisturbancePiece(Strict):
    """From ``at`` seconds on (until the next piece), the full-timeline replay's plant and
    MPC see the disturbance ``value``."""

    at: float = Field(ge=0, description="seconds from the start of the full-timeline replay")
    value: list[float] = Field(description="one value per disturbance")


class MPCSpec(Strict):
    horizon: PositiveInt = Field(10, le=MAX_HORIZON)
    Q: list[float] | None = None
    R: list[float] | None = None
    duration: float | None = Field(
        None, gt=0, description="seconds; at most 10000 sample times (model.sample_time)"
    )
    detection_delay: float = Field(
        0.0, ge=0, description="seconds between the fault onset and the MPC knowing its bounds"
    )
    # Replay only: the assessment and the replay from a case's initial state keep
    # constraints.disturbances; the full-timeline replay says when it uses this instead.
    disturbance: list[DisturbancePiece] | None = Field(
        None,
        min_length=1,
        description=(
            "full-timeline replay only: a piecewise-constant disturbance (the first piece at "
            "0 s), e.g. the robot's reference path (v_r, omega_r); the assessment keeps "
            "constraints.disturbances"
        ),
    )


class HealthySpec(Strict):
    expect: Verdict | None = None


class SweepSpec(Strict):
    """The default fault-severity sweep of ``ftceval sweep`` (its options override it)."""

    fault: str = Field(min_length=1, description="the fault whose severity varies")
    input: str = Field(min_length=1, description="the input whose bound varies")
    kind: Literal["upper", "lower", "effectiveness"] = "upper"
    mildest: float = Field(description="the mildest value of the bound (or factor)")
    harshest: float = Field(description="the harshest value of the bound (or factor)")
    resolution: float | None = Field(
        None, gt=0, description="bisection stops below this gap (default: range / 64)"
    )
    points: int = Field(9, ge=2, le=200, description="grid values of a map or a fallback")
    max_steps: tuple[int, int] | None = Field(
        None, description="[A, B]: a severity x max_steps map instead of the bisection"
    )

    @property
    def gap(self) -> float:
        """Where the bisection stops: ``resolution``, else range / 64 (1 for no range)."""
        return self.resolution or abs(self.harshest - self.mildest) / 64 or 1.0


class ScenarioSpec(Strict):
    """A whole scenario file."""

    name: Label
    description: str | None = None
    model: ModelSpec
    parameters: dict[Identifier, ParameterSpec] = Field(
        default_factory=dict, max_length=MAX_PARAMETERS
    )
    constraints: ConstraintsSpec
    faults: list[FaultSpec] = Field(default_factory=list, max_length=MAX_FAULTS)
    target: SetSpec
    initial: SetSpec
    reference: list[float] | None = None
    specification: SpecificationSpec
    analysis: AnalysisSpec = AnalysisSpec()
    mpc: MPCSpec = MPCSpec()
    healthy: HealthySpec = HealthySpec()
    sweep: SweepSpec | None = None


SCHEMA_FILE = "ftceval.schema.json"
"""The JSON Schema of :class:`ScenarioSpec`, shipped as package data next to this module
(``ftceval schema`` prints it; ``scenarios/ftceval.schema.json`` is a copy for editors)."""


def schema_text() -> str:
    """The JSON Schema generated from :class:`ScenarioSpec` (what :data:`SCHEMA_FILE` holds;
    regenerate it with ``make schema``)."""
    return json.dumps(ScenarioSpec.model_json_schema(), indent=2) + "\n"


def shipped_schema() -> str:
    """The JSON Schema as shipped in the installed package."""
    return resources.files(__package__).joinpath(SCHEMA_FILE).read_text(encoding="utf-8")
