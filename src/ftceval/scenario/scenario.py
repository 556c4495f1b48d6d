"""The validated scenario: plain immutable values built from a checked scenario file.

A :class:`Scenario` holds the model (LPV matrices or ``dynamics`` expressions), the
constraint boxes, and one :class:`Case` per analysis (the healthy plant and each fault),
already translated into what the viability algorithms need: the effective input bounds,
the initial set, the allowed steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..boxes import Box
from ..model import DynamicsModel, LPVModel
from .schema import AnalysisSpec, MPCSpec, SweepSpec, Verdict

Model = LPVModel | DynamicsModel
"""The two forms of a scenario's model: matrices (LPV) or ``dynamics`` expressions."""

Strategy = Literal["none", "accommodation", "reconfiguration", "effectiveness"]


@dataclass(frozen=True)
class Case:
    """One analysis of Algorithm 3: the healthy plant or one fault with its strategy.

    ``fault_inputs`` are the *effective* bounds of ``B``'s input while the fault acts
    (accommodation: the new bounds; reconfiguration: removed inputs fixed at 0; loss of
    effectiveness: bounds scaled by the factor); ``gain`` is the factor between the commanded
    and the effective input (1 healthy, 0 removed), used by the replay. ``inputs`` are the
    bounds the capture analysis uses: ``fault_inputs`` for ``phase="during"``, the healthy
    bounds for ``phase="after"`` (the fault has cleared; ``initial`` is where it left the
    state).
    """

    name: str
    strategy: Strategy
    inputs: Box
    fault_inputs: Box
    gain: np.ndarray
    initial: Box
    max_steps: int
    expect: Verdict | None
    phase: Literal["during", "after"] = "during"
    window: tuple[float, float] | None = None
    description: str | None = None
    input_offset: np.ndarray | None = None
    """With an operating point (design §9): the effective input is ``gain * du + offset``
    with ``offset = (gain - 1) u0`` (``None``: 0, the effective input is ``gain * u``)."""


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str | None
    source: str
    model: Model
    states: Box
    inputs: Box
    disturbances: Box
    target: Box
    initial: Box
    reference: np.ndarray
    max_steps: int
    alpha: float
    analysis: AnalysisSpec
    mpc: MPCSpec
    cases: tuple[Case, ...]
    warnings: tuple[str, ...] = field(default=())
    reference_given: bool = True
    """Whether the file sets ``reference`` (else it is the target centre, used by the MPC
    replay only: capture does not depend on a set-point nobody chose)."""
    stay_viable: bool = False
    """``specification.stay_viable``: capture must also end in a viable state."""
    sweep: SweepSpec | None = None
    """The file's default fault-severity sweep (``ftceval sweep``)."""

    def case(self, name: str) -> Case:
        for c in self.cases:
            if c.name == name:
                return c
        known = ", ".join(c.name for c in self.cases)
        raise KeyError(f"no case {name!r} in scenario {self.name!r} (cases: {known})")
