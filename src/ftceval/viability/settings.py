"""Settings of the viability algorithms: a small frozen value, nothing global."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ..sets import ReductionMethod

Semantics = Literal["varying", "frozen"]
BasinMode = Literal["every_step", "end_only"]
SetRepresentation = Literal["zonotope", "constrained"]


@dataclass(frozen=True)
class ViabilitySettings:
    """How kernels and basins are computed (each field's docstring says what it sets)."""

    reduction: ReductionMethod = "girard"
    """The order reduction applied after every backward step (sound)."""
    order: float = 20
    """The zonotope order the reduction keeps."""
    max_iterations: int = 100
    """Algorithm 1 stops after this many iterations at the most (or at ``tolerance``)."""
    tolerance: float = 1e-6
    """Algorithm 1 stops when the new kernel contains the previous one bloated by this
    fraction of the state box."""
    basin: BasinMode = "every_step"
    """``every_step`` (Definition 2.2: ``C_{k+1} = Pre(C_k) ∩ Viab``) or ``end_only`` (the
    paper's Algorithm 2 listing: ``Pre^k(T) ∩ X``; weaker, still sound)."""
    max_capture_steps: int = 30
    """How far capture steps are scanned."""
    contraction_rounds: int = 4
    """Quasi-LPV: how often the scheduling state box is re-derived from the pre-image
    (range -> Pre -> hull ∩ X -> range)."""
    witness_starts: int = 4
    """Starting points of the trajectory optimisation (quasi-LPV models)."""
    input_pieces: int = 16
    """Quasi-LPV: the inputs whose ``B`` column depends on the state are split into this
    many pieces in the mean-value backward step."""
    witness_margin: float = 1e-6
    """Witnesses are searched with the target and the state and input bounds shrunk by
    this fraction of their widths, so that the re-simulated trajectory is strictly inside."""
    sets: SetRepresentation = "zonotope"
    """``zonotope`` (Eq. (27) intersections, over-approximated) or ``constrained``
    (constrained zonotopes, design §6: exact intersections, exact LTI steps for any ``A``)."""
    constraint_cap: int = 4000
    """For ``constrained``: the rows a kernel iterate or basin may keep; above them (or
    above ``generator_cap``) the set is reduced (sound, reported)."""
    generator_cap: int = 8000
    """For ``constrained``: the generators a kernel iterate or basin may keep."""
