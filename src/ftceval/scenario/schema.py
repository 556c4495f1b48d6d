"""The scenario file format: pydantic v2 models, ``extra="forbid"`` everywhere.

This module checks structure and types only; the cross-field checks (shapes against the named
states, bounds order, expressions) are in :mod:`ftceval.scenario.checks`, which can point at
the exact entry. ``scenarios/README.md`` documents every field with examples.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

Number = float
Entry = float | str
Matrix = list[list[Entry]]
PositiveInt = Annotated[int, Field(ge=1)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class NamedVariable(Strict):
    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    unit: str | None = None


Variable = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")] | NamedVariable


class ModelSpec(Strict):
    """The plant in LPV form, Eq. (1): ``x+ = A x + B u + Bd d`` (or ``x' = ...``)."""

    time: Literal["discrete", "continuous"] = "discrete"
    discretization: Literal["euler", "zoh"] | None = Field(
        None, description="required for continuous time"
    )
    sample_time: float | None = Field(None, gt=0)
    states: list[Variable] = Field(min_length=1)
    inputs: list[Variable] = Field(min_length=1)
    disturbances: list[Variable] = Field(default_factory=list)
    constants: dict[str, float] = Field(default_factory=dict)
    definitions: dict[str, str] = Field(
        default_factory=dict,
        description="named sub-expressions, evaluated in order, usable in later entries",
    )
    A: Matrix
    B: Matrix
    Bd: Matrix | None = None


class ParameterSpec(Strict):
    """An exogenous scheduling parameter: its range and the grid used over it."""

    range: tuple[float, float]
    points: PositiveInt = 11
    unit: str | None = None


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

    name: str = Field(min_length=1)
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
    max_steps: int | None = Field(None, ge=0)
    expect: Verdict | None = None


class SpecificationSpec(Strict):
    max_steps: int = Field(ge=0)
    alpha: float = Field(0.2, ge=0)


class AnalysisSpec(Strict):
    semantics: Literal["varying", "frozen"] = "varying"
    reduction: Literal["girard", "combastel"] = "girard"
    order: float = Field(20, ge=1)
    max_iterations: PositiveInt = 100
    tolerance: float = Field(1e-6, ge=0)
    basin: Literal["every_step", "end_only"] = "every_step"
    max_capture_steps: PositiveInt | None = None
    witness_starts: PositiveInt = 4
    cell_refinement: PositiveInt = Field(
        4, description="varying semantics: each grid cell is split into this many enclosure cells"
    )
    replay_witness: bool = Field(
        False, description="let a checked closed-loop MPC replay witness an inconclusive case"
    )
    input_pieces: PositiveInt = Field(
        16, description="quasi-LPV: pieces of each state-dependent input in the backward step"
    )
    sets: Literal["zonotope", "constrained"] = Field(
        "zonotope",
        description=(
            "set representation of kernels and basins: constrained zonotopes intersect exactly "
            "(exact LTI basins, any A), zonotopes over-approximate every intersection"
        ),
    )


class MPCSpec(Strict):
    horizon: PositiveInt = 10
    Q: list[float] | None = None
    R: list[float] | None = None
    duration: float | None = Field(None, gt=0)
    detection_delay: float = Field(
        0.0, ge=0, description="seconds between the fault onset and the MPC knowing its bounds"
    )


class HealthySpec(Strict):
    expect: Verdict | None = None


class ScenarioSpec(Strict):
    """A whole scenario file."""

    name: str = Field(min_length=1)
    description: str | None = None
    model: ModelSpec
    parameters: dict[str, ParameterSpec] = Field(default_factory=dict)
    constraints: ConstraintsSpec
    faults: list[FaultSpec] = Field(default_factory=list)
    target: SetSpec
    initial: SetSpec
    reference: list[float] | None = None
    specification: SpecificationSpec
    analysis: AnalysisSpec = AnalysisSpec()
    mpc: MPCSpec = MPCSpec()
    healthy: HealthySpec = HealthySpec()
