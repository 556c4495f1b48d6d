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
    """How kernels and basins are computed.

    - ``reduction``/``order``: order reduction after every backward step (sound).
    - ``max_iterations``/``tolerance``: Algorithm 1 stops at the cap, or when the new kernel
      contains the previous one bloated by ``tolerance`` (relative to the state box).
    - ``basin``: ``every_step`` (Definition 2.2: ``C_{k+1} = Pre(C_k) ∩ Viab``) or
      ``end_only`` (the paper's Algorithm 2 listing: ``Pre^k(T) ∩ X``; weaker, still sound).
    - ``max_capture_steps``: how far capture steps are scanned.
    - ``contraction_rounds``: for a quasi-LPV model, how often the scheduling state box is
      re-derived from the pre-image (range -> Pre -> hull ∩ X -> range).
    - ``input_pieces``: for a quasi-LPV model, the inputs whose ``B`` column depends on the
      state are split into this many pieces in the mean-value backward step.
    - ``witness_starts``: starting points of the trajectory optimisation (quasi-LPV models).
    - ``witness_margin``: witnesses are searched with the target and the state and input
      bounds shrunk by this fraction of their widths, so that the re-simulated trajectory
      is strictly inside.
    - ``sets``: ``zonotope`` (Eq. (27) intersections, over-approximated) or ``constrained``
      (constrained zonotopes, design §6: exact intersections, exact LTI steps for any ``A``).
    - ``constraint_cap``/``generator_cap``: for ``constrained``, the rows and generators a
      kernel iterate or basin may keep; above them the set is reduced (sound, reported).
    """

    reduction: ReductionMethod = "girard"
    order: float = 20
    max_iterations: int = 100
    tolerance: float = 1e-6
    basin: BasinMode = "every_step"
    max_capture_steps: int = 30
    contraction_rounds: int = 4
    witness_starts: int = 4
    input_pieces: int = 16
    witness_margin: float = 1e-6
    sets: SetRepresentation = "zonotope"
    constraint_cap: int = 4000
    generator_cap: int = 8000
