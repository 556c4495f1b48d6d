"""A forward branch-and-bound prover of capture-step lower bounds (design §8).

Claim for a point ``x0``, a target box T and a horizon N: *no* input sequence in ``U^N``
brings ``x0`` into T at step N while the states ``x_0 .. x_{N-1}`` stay in X, for any
disturbance sequence in D and any scheduling sequence in the parameter range (*exists d,
exists rho*: the exclusion then also holds for feedback policies and for every realisation
of d and rho). This is the question the capture basin ``C_N`` answers (design §4), asked
forward and independently of the backward sets: two provers that agree are worth more
than one.

*Meet in the middle*: a trajectory that reaches T at step N has ``x_k`` in ``C_{N-k}`` for
every k, ``C_j`` the backward capture basins (over-approximations, design §4), so where the
caller gives their interval hulls (``basins[j]`` for ``C_j``, :class:`BasinHulls`) they
confine the states ``x_k`` from the start. The lower bound then rests on both provers (the
method string says so); every ``C_j`` is sound on its own, so the bound is as sound as
either.

Algorithm (interval branch and bound over the input-sequence box, Moore/Hansen style). A
search box is an input-sequence box together with its *state domains*: boxes ``x_k`` that
every admissible trajectory of the box lies in (``C_k``: X before the horizon, the target
at it, each met with its basin hull; then what propagation proved, inherited by the
sub-boxes):

1. take a batch of boxes from a stack (depth first: memory stays small) and *propagate
   constraints* over the whole trajectory (:class:`.prover_enclosure.TrajectoryContractor`:
   HC4 projections through the model's step, states ``x_1..x_N`` as unknowns with the box's
   state domains): the target then bounds the early inputs and the start the late ones,
   and a row that is affine in an input (the robot's heading, ``e_theta + Ts (omega_r -
   omega)``; its ``v`` in ``e_x``) is inverted exactly; boxes whose domains empty are
   discarded, the others keep their contracted state domains; where the model has a group
   of states whose rows are affine in them, boxes whose norm bounds contradict the
   domains (:func:`.prover_norm.norm_alive`) are discarded too;
2. enclose the trajectories of every box (:func:`.prover_enclosure.enclose`: a one-step
   mean-value enclosure ∩ a mean-value form over the whole sequence, both guaranteed, for
   either model form through its step map); discard boxes whose enclosure leaves a state
   domain;
3. *contract* the rest: the mean-value form ``x_k ∈ x̂_k + [S_k] δ + [r_k]`` is linear in
   ``δ = u - û``, so every constraint row ``C_{k,i}`` gives, for each coordinate j with
   ``0 ∉ [S_k]_{ij}``, ``δ_j ∈ (C_{k,i} - x̂_{k,i} - [r_{k,i}] - Σ_{l≠j} [S]_{il} Δ_l) / [S]_{ij}``
   (interval Gauss-Seidel, Jacobi sweep). This is the structure the model exposes, derived
   from the expressions and nothing else: an input that enters linearly through a
   coefficient of fixed sign is bounded by that sign without any split (the robot's
   ``omega`` sum that decides its heading, its ``v`` that decides ``e_x``), and a coordinate
   that depends on few inputs contracts them strongly. A box that contracts by at least
   ``contraction_gain`` in some coordinate is enclosed again as it is;
4. optionally (``ProverBudget.lp``) try the box first by the certified joint LP of
   :mod:`.prover_lp` (all mean-value and step-graph rows at once, the basins as sets);
   otherwise split it at the midpoint of the coordinate of largest *smear*
   ``w_j Σ |[S_k]_{ij}| / halfwidth(C_{k,i})`` over the undecided rows (the input whose
   uncertainty moves the undecided states most), or at the trajectory domain of a state
   that the norm bounds read (:func:`splittable_states`, the robot's heading at some step)
   where its float smear, times :attr:`ProverBudget.state_preference`, is larger;
5. near the target, candidate sequences (centres of surviving boxes whose reference ends
   in T, Gauss-Newton iterates from the nearest ones) are re-simulated on the model
   (:func:`.witness.simulate`, disturbance at the centre of D, parameters at the system's
   point) and checked against every bound: ``found``.

A group of states whose rows are affine in them (the robot's position error) also gets
norm bounds along the trajectory (:mod:`.prover_norm`, step 1): a rotation-like step
keeps the norm, which no interval box follows.

Measured (``benchmarks/bench_prover.py``, robot second E0 centre, boxes per N, the basins
``C_0..C_6`` of the assessment): with the norm bounds N = 6..9 are each excluded on the
first box and N = 10 in 1,697 boxes (1.8 CPU-s; 4,519 without the heading splits of
:func:`splittable_states`; the mean-value enclosure discards none of them there and
pauses, :attr:`ProverBudget.idle_pause`), N = 11 not within 4,000,000 (1,972 CPU-s on a
loaded machine); without the norm bounds N = 7 takes 77 boxes and N = 8 more than 3,000.
The true minimum is 12.

When U is a single point (a stuck or removed actuator) there is one sequence, and
:func:`fixed_input_exclusions` decides every horizon from one enclosure of its trajectory.

Three answers: ``proved_impossible`` (no box left: a proof), ``found`` (a checked point
sequence: N is not excluded, and for a fixed disturbance and no exogenous parameter it is
a point witness), ``budget_exhausted`` (neither, within :class:`ProverBudget`). For a set
(:func:`forward_lower_bound`) the centre and the corners are tried: one point that cannot
be captured in N steps excludes N for the set.

Soundness: only ``proved_impossible`` is a claim about all sequences, and it rests on the
enclosures being guaranteed (outward rounding throughout, see :mod:`.prover_enclosure`);
contraction never removes a feasible sequence. Cost: exponential in the worst case, bounded
by the budget; see ``benchmarks/bench_prover.py`` for the robot figures.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np

from .. import deadline
from ..boxes import Box
from ..model import EnclosureError, ModelError
from ..sets import ConstrainedZonotope, Zonotope
from .backward import System
from .prover_enclosure import (
    Bounds,
    Enclosures,
    ForwardModel,
    TrajectoryContractor,
    divide,
    dot,
    down,
    enclose,
    multiply,
    up,
)
from .prover_lp import BasinRows, prune, relaxation
from .prover_norm import NormGroup, norm_alive
from .witness import simulate

ProverStatus = Literal["proved_impossible", "found", "budget_exhausted"]
WITNESSED = "a checked witness of the witness search"
METHOD = "forward branch and bound over the input sequence (interval and mean-value enclosures)"


@dataclass(frozen=True)
class ProverBudget:
    """How much work one horizon may take, and how batches are formed.

    - ``max_boxes``/``max_seconds``: per horizon N (shared by the points of a set); the
      answer is ``budget_exhausted`` when either runs out.
    - ``batch``: boxes enclosed together (numpy arrays of this length).
    - ``sweeps``: Jacobi sweeps of the mean-value contraction per enclosure.
    - ``propagation``: forward-backward sweeps of the trajectory constraint propagation
      (:class:`.prover_enclosure.TrajectoryContractor`) per batch (two: the robot's N = 8
      takes 1,711 boxes in 1.8 CPU-s, eight sweeps 1,496 in 2.9 s, one 2,252 in 1.5 s).
    - ``contraction_gain``: a box whose contraction shrank some coordinate by at least this
      fraction of its width is enclosed again instead of split.
    - ``max_corners``: a set is tried at its centre and, if it has at most this many
      generators, at its ``2^g`` corners.
    - ``norms``: boxes are also pruned by the norm bounds of a group of states whose rows
      are affine in them (:mod:`.prover_norm`), where the model has one.
    - ``quick_boxes``: :func:`forward_lower_bound` first tries each horizon with this many
      boxes, and asks its ``witness`` probe before it spends the rest.
    - ``projection_floor``, ``projection_margin``: :func:`forward_lower_bound` does not
      start a horizon whose work, projected from the growth over the two before (each
      decided in at least ``projection_floor`` boxes), exceeds ``projection_margin`` times
      ``max_boxes`` (the robot's 74 -> 1,711 boxes project 39,600 for N = 9).
    - ``lp``: boxes that the interval tests keep and that would be split are first tried
      by the certified joint LP (:mod:`.prover_lp`). Off by default: on the shipped plants
      it saves 1-15 % of the boxes and costs more time than it saves
      (``benchmarks/bench_prover.py``).
    - ``idle_pause``: after ``c >= 2`` batches in a row whose mean-value enclosure
      discarded and contracted nothing (the constraint propagation and the norm bounds
      decided alone), the next ``min(2^(c-2), idle_pause)`` batches skip it and are split
      by the float sensitivities at their centres instead (:func:`_sensitivity_split`); 0
      never skips. Skipping a test is sound (fewer discards). The robot's second E0 at
      N = 10: the enclosure discards none of 4,871 boxes and takes 40 % of the time; with
      the pause 4,025 boxes, 1.8 CPU-s instead of 4.5. (A pause after one idle batch
      costs the robot without its norm bounds 3,989 boxes at N = 8 instead of 1,711;
      after two, 1,793.)
    - ``state_preference``: the search may also bisect the domain of a state in which the
      step is not affine (:func:`splittable_states`) at some step ``x_k``; such a split is
      chosen where the state's float smear times this factor beats every input's (0:
      never). The smear is linear and does not see that a halved heading also narrows,
      through the contractor's inversion of its affine row, every input that leads to
      it, hence the factor. The robot's second E0 at N = 10 (with its norm bounds): 1,697
      boxes with 100, 2,241 with 10, 5,419 with 3, 4,519 with 0 (input splits only).
    """

    max_boxes: int = 200_000
    max_seconds: float = 30.0
    batch: int = 2048
    sweeps: int = 3
    propagation: int = 2
    contraction_gain: float = 0.2
    max_corners: int = 4
    lp: bool = False
    quick_boxes: int = 8
    norms: bool = True
    projection_floor: int = 16
    projection_margin: float = 4.0
    idle_pause: int = 16
    state_preference: float = 100.0


def splittable_states(system: System, norm: NormGroup | None) -> np.ndarray:
    """The states (n,) whose domains along the trajectory the search may bisect besides the
    inputs (:attr:`ProverBudget.state_preference`, design §8): where the model has a norm
    group (:mod:`.prover_norm`), the states outside it that its rows read and are not
    affine in, e.g. the robot's heading, whose cosine and sine its position rows read. The
    norm bounds enclose the group's offset ``|g|`` over these domains, so a halved heading
    tightens them at every later step at once, and the contractor carries the split back to
    the inputs that lead to it (it inverts the heading's affine row). Without a norm group
    there are none: the contractor alone gains less from them than from input splits (the
    robot without its norm bounds at N = 7: 77 boxes with input splits only, 1,838 with
    state splits preferred). A split of a state domain is sound like one of an input: every
    trajectory of the box lies in one of the halves."""
    n = system.model.n_states
    if norm is None:
        return np.zeros(n, dtype=bool)
    structure = system.model.structure
    rows = list(norm.states)
    read = np.any(structure.depends[rows, :n] & ~structure.affine[rows, :n], axis=0)
    read[rows] = False
    return np.asarray(read)


@dataclass(frozen=True)
class ProverResult:
    """The answer for one point and one horizon.

    ``inputs`` (steps, m) and ``trajectory`` (steps+1, n): the checked sequence when
    ``found``. ``best``: for ``budget_exhausted``, the centre (steps, m) of the box left
    whose reference trajectory ended nearest the target (a warm start for a witness search).
    ``note``: how the answer came about when not by the search itself (a witness of the
    witness search, a horizon skipped by projection: :func:`forward_lower_bound`).
    """

    status: ProverStatus
    steps: int
    start: np.ndarray
    boxes: int
    seconds: float
    inputs: np.ndarray | None = None
    trajectory: np.ndarray | None = None
    best: np.ndarray | None = None
    note: str = ""


@dataclass(frozen=True)
class ForwardBound:
    """The scan ``first..last`` of :func:`forward_lower_bound`.

    ``lower``: the first N not proven impossible (``None``: every N up to ``last`` is), so
    the true minimum capture steps is ``>= lower`` (``> last`` for ``None``).
    ``horizons``: per N scanned, the deciding result (for an excluded N, the point that was
    proven uncapturable; at ``lower``, the centre's result), with ``boxes`` and ``seconds``
    of all the work at that N (every point tried).
    """

    lower: int | None
    first: int
    last: int
    horizons: tuple[ProverResult, ...]
    method: str = field(default=METHOD)

    @property
    def boxes(self) -> int:
        return sum(h.boxes for h in self.horizons)

    @property
    def seconds(self) -> float:
        return sum(h.seconds for h in self.horizons)


# ------------------------------------------------------------------ constraints per step
class BasinHulls:
    """Pass the capture basins ``C_0, C_1, ...`` through (to whoever scans them, e.g.
    :func:`~ftceval.viability.steps.capture_lower_bound`), remembering each one consumed;
    :attr:`boxes` are their interval hulls, for :func:`forward_lower_bound` (*meet in the
    middle*, module docstring), computed only when asked (a constrained zonotope's hull
    costs ``2 n`` LPs). An empty basin (``None``) gives the empty box ``[inf, -inf]``."""

    def __init__(self, basins: Iterable[Zonotope | ConstrainedZonotope | None], n: int) -> None:
        self._basins, self._n = basins, n
        self._seen: list[Zonotope | ConstrainedZonotope | None] = []

    def __iter__(self) -> Iterator[Zonotope | ConstrainedZonotope | None]:
        for basin in self._basins:
            self._seen.append(basin)
            yield basin

    @property
    def sets(self) -> tuple[Zonotope | ConstrainedZonotope | None, ...]:
        """The basins consumed so far, as sets (for the joint LP, :mod:`.prover_lp`)."""
        return tuple(self._seen)

    @cached_property
    def boxes(self) -> tuple[Box, ...]:
        """The hulls of the basins consumed so far (fixed at the first call)."""
        empty = Box(np.full(self._n, np.inf), np.full(self._n, -np.inf))
        return tuple(empty if b is None else _outward_hull(b) for b in self._seen)


def _outward_hull(basin: Zonotope | ConstrainedZonotope) -> Box:
    """The basin's interval hull, rounded outward for a zonotope (``c ± Σ|G|`` in floating
    point is off by at most ``p u (|c| + Σ|G|)``, ``p`` generators): the prover treats it as a
    hard bound. A constrained zonotope's hull comes from certified LPs."""
    lo, hi = basin.interval_hull()
    if isinstance(basin, Zonotope):
        pad = 2.0 * (basin.n_generators + 2) * np.finfo(np.float64).eps * (np.abs(lo) + np.abs(hi))
        lo, hi = np.nextafter(lo - pad, -np.inf), np.nextafter(hi + pad, np.inf)
    return Box(lo, hi)


def _limits(
    system: System, target: Box, steps: int, basins: Sequence[Box] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """``C_k`` for k = 1..steps: X before the horizon, the target at it, each met with the
    box ``basins[steps - k]`` where given (module docstring, *meet in the middle*)."""
    x_lo, x_hi = (np.asarray(v, dtype=np.float64) for v in system.states)
    lo = np.tile(x_lo, (steps, 1))
    hi = np.tile(x_hi, (steps, 1))
    lo[-1], hi[-1] = target[0], target[1]
    for left, (b_lo, b_hi) in enumerate(basins[:steps]):
        lo[steps - 1 - left] = np.maximum(lo[steps - 1 - left], b_lo)
        hi[steps - 1 - left] = np.minimum(hi[steps - 1 - left], b_hi)
    return lo, hi


def _inside(x: np.ndarray, box: Box) -> bool:
    return bool(np.all(x >= box[0]) and np.all(x <= box[1]))


# ------------------------------------------------------------------ contraction and split
def _contract(
    enclosures: Enclosures,
    lo: np.ndarray,
    hi: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
    sweeps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``sweeps`` Jacobi sweeps of interval Gauss-Seidel on the mean-value rows that are not
    yet decided (module docstring, step 3), each on the box the previous one left (the
    mean-value form stays valid on any sub-box: same centre, same ``[S]``, ``[r]``).
    Returns the contracted ``lo, hi`` and the mask of boxes that stay non-empty. Sound:
    every feasible sequence of a box stays in it."""
    non_empty = np.ones(lo.shape[0], dtype=bool)
    rows = np.flatnonzero(~np.all(enclosures.inside, axis=0).ravel())
    if rows.size == 0:
        return lo, hi, non_empty
    steps, n = enclosures.inside.shape[1:]
    ks, js = np.unravel_index(rows, (steps, n))
    s = Bounds(enclosures.s.lo[:, ks, js, :], enclosures.s.hi[:, ks, js, :])  # (B, R, P)
    r = Bounds(enclosures.r.lo[:, ks, js], enclosures.r.hi[:, ks, js])  # (B, R)
    bound = Bounds(limits[0][:, ks, js], limits[1][:, ks, js])
    residual = bound - Bounds.point(enclosures.x_hat[:, ks, js]) - r  # (B, R)
    mignitude = np.where((s.lo > 0) | (s.hi < 0), np.minimum(np.abs(s.lo), np.abs(s.hi)), 0.0)
    usable = mignitude > 1e-12
    divisor = Bounds(np.where(usable, s.lo, 1.0), np.where(usable, s.hi, 1.0))
    centre = (lo + hi) / 2
    new_lo, new_hi = lo, hi
    for _ in range(sweeps):
        safe_hi = np.maximum(new_hi, new_lo)  # emptied boxes: keep the arithmetic finite
        delta = Bounds(down(new_lo - centre)[:, None, :], up(safe_hi - centre)[:, None, :])
        terms = multiply(s, delta)
        total = dot(s, delta)
        # the sum without term j, from the rounded total: total.lo <= the true sum, so
        # fl_down(total.lo - t_j) <= the true sum of the others (and likewise upward)
        rest = Bounds(down(total.lo[..., None] - terms.lo), up(total.hi[..., None] - terms.hi))
        q = Bounds(residual.lo[..., None], residual.hi[..., None]) - rest
        ratio = divide(q, divisor)
        d_lo = np.max(np.where(usable, ratio.lo, -np.inf), axis=1)
        d_hi = np.min(np.where(usable, ratio.hi, np.inf), axis=1)
        if np.isnan(d_lo).any() or np.isnan(d_hi).any():
            break  # no further contraction rather than a guess
        new_lo = np.maximum(new_lo, down(centre + d_lo))
        new_hi = np.minimum(new_hi, up(centre + d_hi))
        non_empty = np.all(new_lo <= new_hi, axis=1)
    return new_lo, new_hi, non_empty


def _split_coordinate(
    enclosures: Enclosures, lo: np.ndarray, hi: np.ndarray, limits: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """Per box, the coordinate of largest smear over the undecided rows (module docstring,
    step 4); the widest coordinate where no undecided row depends on any."""
    width = hi - lo
    halfwidth = np.maximum((limits[1] - limits[0]) / 2, 1e-300)  # (B, steps, n)
    weight = np.where(enclosures.inside, 0.0, 1.0 / halfwidth)  # (B, steps, n)
    magnitude = enclosures.s.magnitude
    smear = np.einsum("bkip,bki->bp", magnitude, weight) * width
    undecided = np.any(smear > 0, axis=1)
    return np.asarray(np.where(undecided, np.argmax(smear, axis=1), np.argmax(width, axis=1)))


@dataclass(frozen=True)
class _Boxes:
    """A batch of search boxes: input sequences ``[lo, hi]`` (B, steps*m) and, per box, the
    state domains ``[x_lo, x_hi]`` (B, steps, n) that every admissible trajectory of the box
    lies in (``C_k`` at first, then what the contractor proved)."""

    lo: np.ndarray
    hi: np.ndarray
    x_lo: np.ndarray
    x_hi: np.ndarray

    def __len__(self) -> int:
        return int(self.lo.shape[0])

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self.x_lo, self.x_hi

    def take(self, rows: np.ndarray | slice) -> _Boxes:
        return _Boxes(self.lo[rows], self.hi[rows], self.x_lo[rows], self.x_hi[rows])

    @staticmethod
    def join(parts: list[_Boxes]) -> _Boxes:
        if len(parts) == 1:
            return parts[0]
        return _Boxes(*(np.concatenate([getattr(p, f) for p in parts]) for f in _BOX_FIELDS))

    def bisect(self, coordinate: np.ndarray) -> _Boxes:
        """Both halves of every box at ``coordinate``: below ``steps*m`` an input of the
        sequence, split at its midpoint (the state domains are shared); from ``steps*m`` on
        the state domain ``(k, i)`` at ``steps*m + k*n + i``, split at its midpoint (the
        input box is shared). Either way every trajectory of the box lies in a half."""
        rows = np.arange(len(self))
        width = self.lo.shape[1]
        count, steps, n = self.x_lo.shape
        on_input = coordinate < width
        x_lo, x_hi = self.x_lo.reshape(count, steps * n), self.x_hi.reshape(count, steps * n)
        left_in, right_in = self.hi.copy(), self.lo.copy()
        left_x, right_x = x_hi.copy(), x_lo.copy()
        r_in, c_in = rows[on_input], coordinate[on_input]
        middle = (self.lo[r_in, c_in] + self.hi[r_in, c_in]) / 2
        left_in[r_in, c_in], right_in[r_in, c_in] = middle, middle
        r_x, c_x = rows[~on_input], coordinate[~on_input] - width
        middle = (x_lo[r_x, c_x] + x_hi[r_x, c_x]) / 2
        left_x[r_x, c_x], right_x[r_x, c_x] = middle, middle
        shape = (count, steps, n)
        return _Boxes(
            np.concatenate([self.lo, right_in]),
            np.concatenate([left_in, self.hi]),
            np.concatenate([self.x_lo, right_x.reshape(shape)]),
            np.concatenate([left_x.reshape(shape), self.x_hi]),
        )


_BOX_FIELDS = ("lo", "hi", "x_lo", "x_hi")


# ------------------------------------------------------------------ the search
@dataclass
class _Search:
    """Mutable state of one branch-and-bound run (local to :func:`prove_unreachable`)."""

    stack: list[_Boxes]
    boxes: int = 0
    best: np.ndarray | None = None
    best_distance: float = np.inf
    stuck: bool = False  # a box left undecided has no width to split: no proof can follow
    idle: int = 0  # batches in a row whose mean-value enclosure decided nothing
    paused: int = 0  # batches left that skip the mean-value enclosure

    def settle(self, useful: bool, pause: int) -> None:
        """Count a batch whose enclosure was ``useful`` (discarded or contracted a box) or
        not, and pause the enclosure accordingly (:attr:`ProverBudget.idle_pause`)."""
        self.idle = 0 if useful else self.idle + 1
        self.paused = min(2 ** (self.idle - 2), pause) if self.idle >= 2 else 0

    def nearer(self, distance: np.ndarray, centres: np.ndarray) -> None:
        """Remember the centre (steps, m) of the box whose reference trajectory ended
        nearest the target (``distance`` per box, in target half-widths), if nearer."""
        if distance.size and float(np.min(distance)) < self.best_distance:
            nearest = int(np.argmin(distance))
            self.best_distance = float(distance[nearest])
            self.best = centres[nearest]

    def split(self, boxes: _Boxes, coordinate: np.ndarray) -> None:
        """Push both halves of ``boxes`` at ``coordinate``; a box of zero width (a point
        sequence: a stuck actuator, or a fully split box) has no halves, and the search is
        ``stuck`` instead of pushing copies of it until the budget runs out."""
        if len(boxes) and np.any(np.all(boxes.hi <= boxes.lo, axis=1)):
            self.stuck = True
            return
        self.push(boxes.bisect(coordinate))

    def pop(self, batch: int) -> _Boxes:
        """Up to ``batch`` boxes from the top of the stack (depth first)."""
        taken: list[_Boxes] = []
        count = 0
        while self.stack and count < batch:
            boxes = self.stack.pop()
            if count + len(boxes) > batch:
                keep = batch - count
                self.stack.append(boxes.take(slice(keep, None)))
                boxes = boxes.take(slice(0, keep))
            taken.append(boxes)
            count += len(boxes)
        return _Boxes.join(taken)

    def push(self, boxes: _Boxes) -> None:
        if len(boxes):
            self.stack.append(boxes)


def _simulate_batch(
    system: System, x0: np.ndarray, inputs: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Float trajectories (B, steps+1, n) of the model for inputs (B, steps, m), disturbance
    at the centre of D, parameters at the system's point, with the sensitivity of the last
    state ``dx_N/du`` (B, n, steps*m) by the forward recursion ``S <- J S + B E_k``
    (:meth:`~ftceval.model.SteppedModel.jacobians_at`) and, where ``weights`` (B, steps, n)
    of ``x_1 .. x_N`` are given, the weighted influences (zeros without) by the backward
    recursion ``L_N = 0``, ``g_k = w_{k+1} + L_{k+1}``, ``L_k = |J_k|^T g_k``: of the
    inputs, ``|B_k|^T g_k`` (B, steps*m), and of the states ``x_1 .. x_N``, ``L_k`` (B,
    steps, n): how much a change of each moves the weighted later states. A search aid
    only (:func:`_check` re-simulates whatever it proposes, and a split at any coordinate
    is sound)."""
    count, steps, m = inputs.shape
    n = x0.shape[0]
    model = system.model
    d = np.mean(system.disturbances, axis=0)
    params: dict[str, np.ndarray | float] = {
        k: np.full(count, v) for k, v in system.parameter_point.items()
    }
    x = np.broadcast_to(x0, (count, n)).astype(np.float64)
    sensitivity = np.zeros((count, n, steps * m))
    on_inputs, on_states = np.zeros((count, steps * m)), np.zeros((count, steps, n))
    path, slopes = [x], []
    with np.errstate(all="ignore"):
        for k in range(steps):
            jacobian, b = model.jacobians_at(params, x, inputs[:, k], d[None, :])
            sensitivity = np.einsum("bij,bjp->bip", jacobian, sensitivity)
            sensitivity[:, :, k * m : (k + 1) * m] += b
            slopes.append((np.abs(jacobian), np.abs(b)))
            x = model.step_batch(params, x, inputs[:, k], d[None, :])
            path.append(x)
        if weights is not None:
            later = np.zeros((count, n))
            for k in range(steps - 1, -1, -1):
                g = weights[:, k] + later
                on_inputs[:, k * m : (k + 1) * m] = np.einsum("bip,bi->bp", slopes[k][1], g)
                later = np.einsum("bij,bi->bj", slopes[k][0], g)
                if k:
                    on_states[:, k - 1] = later
    return np.stack(path, axis=1), sensitivity, (on_inputs, on_states)


def _centre_rollout(
    system: System, x0: np.ndarray, boxes: _Boxes
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The centres (B, steps, m) of ``boxes``, their float trajectories and the influences
    of :func:`_simulate_batch` weighted by ``1 / halfwidth`` of the boxes' state domains."""
    count, steps = len(boxes), boxes.x_lo.shape[1]
    centres = ((boxes.lo + boxes.hi) / 2).reshape(count, steps, -1)
    halfwidth = np.maximum((boxes.x_hi - boxes.x_lo) / 2, 1e-300)
    path, _, influence = _simulate_batch(system, x0, centres, 1.0 / halfwidth)
    return centres, path, influence


def _float_split(
    boxes: _Boxes,
    influence: tuple[np.ndarray, np.ndarray],
    splittable: np.ndarray,
    preference: float,
) -> np.ndarray:
    """Per box, the coordinate of largest float smear (influence times width, as in step
    4 of the module docstring) for :meth:`_Boxes.bisect`, over the inputs and the domains
    of the ``splittable`` states (n,) of ``x_1 .. x_{N-1}``, the latter's smear times
    ``preference`` (:attr:`ProverBudget.state_preference`); the widest input where no
    coordinate has a positive smear."""
    count, steps, n = boxes.x_lo.shape
    with np.errstate(invalid="ignore"):
        on_inputs = influence[0] * (boxes.hi - boxes.lo)
        on_states = influence[1] * np.where(splittable, boxes.x_hi - boxes.x_lo, 0.0)
        smear = np.concatenate([on_inputs, on_states.reshape(count, steps * n) * preference], 1)
    smear = np.nan_to_num(smear, nan=0.0, posinf=0.0)
    undecided = np.any(smear > 0, axis=1)
    widest = np.argmax(boxes.hi - boxes.lo, axis=1)
    return np.asarray(np.where(undecided, np.argmax(smear, axis=1), widest))


def _sensitivity_split(
    system: System,
    x0: np.ndarray,
    boxes: _Boxes,
    target: Box,
    search: _Search,
    splittable: np.ndarray | None = None,
    preference: float = 0.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Split ``boxes`` without their mean-value enclosure (:attr:`ProverBudget.idle_pause`):
    at the coordinate of largest float smear at the box centre (:func:`_float_split`, the
    influences of :func:`_simulate_batch` weighted by ``1 / halfwidth(domain_{k,i})`` over
    every row of the box's state domains), among the inputs and the domains of the
    ``splittable`` states (none where not given), their smear times ``preference``.
    Returns a checked sequence (steps, m) and its trajectory where the centre of a box is
    one, else ``None`` after pushing the halves; updates the search's ``best`` box."""
    centres, path, influence = _centre_rollout(system, x0, boxes)
    t_c = (target[0] + target[1]) / 2
    scale = np.maximum((target[1] - target[0]) / 2, 1e-12)
    distance = np.nan_to_num(np.max(np.abs(path[:, -1] - t_c) / scale, axis=1), nan=np.inf)
    search.nearer(distance, centres)
    for b in np.flatnonzero(distance <= 1.0)[:4]:
        checked = _check(system, x0, centres[b], target)
        if checked is not None:
            return np.asarray(centres[b]), checked
    n = boxes.x_lo.shape[2]
    chosen = np.zeros(n, dtype=bool) if splittable is None else splittable
    search.split(boxes, _float_split(boxes, influence, chosen, preference))
    return None


def _candidates(
    system: System,
    x0: np.ndarray,
    enclosures: Enclosures,
    lo: np.ndarray,
    hi: np.ndarray,
    target: Box,
    iterations: int = 2,
    starts: int = 8,
    reach: float = 4.0,
) -> np.ndarray:
    """Point sequences worth re-simulating, (C, steps, m): the centres of the boxes whose
    reference trajectory ends in the target, and Gauss-Newton iterates from the ``starts``
    whose reference ends nearest the target centre, within ``reach`` target half-widths
    (``u <- clip(u + pinv(dx_N/du) (t_c - x_N))`` to ``U^N``, free to leave the box);
    only those whose float trajectory meets every bound. Far from the target (the proof
    phase) nothing is simulated."""
    steps = enclosures.x_hat.shape[1]
    m = system.model.n_inputs
    alive = np.flatnonzero(enclosures.alive)
    t_c = (target[0] + target[1]) / 2
    scale = np.maximum((target[1] - target[0]) / 2, 1e-12)
    miss = np.max(np.abs(enclosures.x_hat[alive, -1] - t_c) / scale, axis=1)
    order = np.argsort(miss)
    chosen = alive[order[miss[order] <= reach][:starts]]
    proposals = [((lo + hi) / 2)[alive[miss <= 1.0]].reshape(-1, steps, m)]
    if chosen.size == 0 and proposals[0].shape[0] == 0:
        return np.zeros((0, steps, m))
    u_lo, u_hi = (np.tile(v, steps) for v in system.inputs)
    u = ((lo + hi) / 2)[chosen].reshape(-1, steps, m)
    for _ in range(iterations if chosen.size else 0):
        path, sensitivity, _ = _simulate_batch(system, x0, u)
        with np.errstate(all="ignore"):
            step = np.einsum("bpn,bn->bp", np.linalg.pinv(sensitivity), t_c - path[:, -1])
        flat = np.clip(u.reshape(u.shape[0], -1) + np.nan_to_num(step), u_lo, u_hi)
        u = flat.reshape(-1, steps, m)
        proposals.append(u)
    inputs = np.concatenate(proposals)
    path, _, _ = _simulate_batch(system, x0, inputs)
    x_lo, x_hi = system.states
    ok = np.all((path >= x_lo) & (path <= x_hi), axis=(1, 2))
    ok &= np.all((path[:, -1] >= target[0]) & (path[:, -1] <= target[1]), axis=1)
    return inputs[ok]


def _check(system: System, x0: np.ndarray, inputs: np.ndarray, target: Box) -> np.ndarray | None:
    """The trajectory of ``inputs`` re-simulated on the model if it satisfies every bound
    (inputs in U, states in X at every step, the last in the target), else ``None``."""
    if not _inside(inputs, system.inputs):
        return None
    path = simulate(system, x0, inputs, np.mean(system.disturbances, axis=0))
    if not np.all(np.isfinite(path)) or not all(_inside(x, system.states) for x in path):
        return None
    return path if _inside(path[-1], target) else None


def prove_unreachable(
    system: System,
    x0: np.ndarray,
    steps: int,
    target: Box,
    budget: ProverBudget | None = None,
    basins: Sequence[Box] = (),
    basin_sets: Sequence[Zonotope | ConstrainedZonotope | None] = (),
    checkpoint: Callable[[np.ndarray | None], str | None] | None = None,
) -> ProverResult:
    """Decide whether ``x0`` can be brought into ``target`` in exactly ``steps`` steps
    through X (module docstring): ``proved_impossible`` / ``found`` / ``budget_exhausted``.
    ``checkpoint``, where given, is called once the search has used ``quick_boxes`` boxes
    undecided, with the centre (steps, m) of the box nearest the target so far: a sentence
    (why the rest is not worth it) ends the search at once, ``budget_exhausted`` with that
    ``note``.
    ``basins[j]``, where given: a box holding every state from which the target can be
    reached in exactly ``j`` steps through X (the hull of an over-approximated ``C_j``);
    ``basin_sets[j]``, where given, that over-approximation itself (for the joint LP).

    Raises:
        ModelError: for a zero-order-hold model (no interval form), or a step without
            symbolic derivatives.
    """
    chosen = budget or ProverBudget()
    began = time.perf_counter()
    point = np.asarray(x0, dtype=np.float64)
    m = system.model.n_inputs
    empty = np.zeros((0, m))

    def result(
        status: ProverStatus, boxes: int, note: str = "", **extra: np.ndarray | None
    ) -> ProverResult:
        seconds = time.perf_counter() - began
        return ProverResult(status, steps, point, boxes, seconds, **extra, note=note)

    if steps == 0:
        if _inside(point, target):
            return result("found", 0, inputs=empty, trajectory=point[None, :])
        return result("proved_impossible", 0)
    if not _inside(point, system.states):
        return result("proved_impossible", 0)
    forward = ForwardModel.of(system)
    try:
        contractor: TrajectoryContractor | None = TrajectoryContractor.of(system)
    except ModelError:
        contractor = None  # the mean-value enclosure alone still decides
    norm = NormGroup.of(system.model.step_map) if chosen.norms else None
    limits = _limits(system, target, steps, basins)
    if np.any(limits[0] > limits[1]):  # some basin hull misses X or the target
        return result("proved_impossible", 0)
    u_lo, u_hi = (np.asarray(v, dtype=np.float64) for v in system.inputs)
    root = _Boxes(
        np.tile(u_lo, steps)[None, :], np.tile(u_hi, steps)[None, :], *(c[None] for c in limits)
    )
    search = _Search([root])
    splittable = splittable_states(system, norm) & (chosen.state_preference > 0)
    joint = _Joint(
        point,
        forward.disturbance,
        tuple(None if b is None else BasinRows.of(b) for b in basin_sets),
    )
    centre_t = (target[0] + target[1]) / 2
    scale_t = np.maximum((target[1] - target[0]) / 2, 1e-12)
    while search.stack:
        deadline.check()
        out_of_budget = search.boxes >= chosen.max_boxes
        if search.stuck or out_of_budget or time.perf_counter() - began > chosen.max_seconds:
            return result("budget_exhausted", search.boxes, best=search.best)
        if checkpoint is not None and search.boxes >= chosen.quick_boxes:
            note, checkpoint = checkpoint(search.best), None
            if note:
                return result("budget_exhausted", search.boxes, best=search.best, note=note)
        boxes = search.pop(chosen.batch)
        search.boxes += len(boxes)
        if contractor is not None:
            lo, hi, consistent, states = contractor.contract(
                point, boxes.lo, boxes.hi, boxes.limits, chosen.propagation
            )
            boxes = _Boxes(lo, hi, *states).take(consistent)
            if len(boxes) == 0:
                continue
        if norm is not None:
            per_step = Bounds(*(b.reshape(len(boxes), steps, m) for b in (boxes.lo, boxes.hi)))
            boxes = boxes.take(
                norm_alive(
                    norm, forward.cell, forward.disturbance, point, per_step, Bounds(*boxes.limits)
                )
            )
            if len(boxes) == 0:
                continue
        if search.paused:
            search.paused -= 1
            checked = _sensitivity_split(
                system, point, boxes, target, search, splittable, chosen.state_preference
            )
            if checked is not None:
                return result("found", search.boxes, inputs=checked[0], trajectory=checked[1])
            continue
        lo, hi = boxes.lo, boxes.hi
        try:
            enclosures = enclose(forward, point, lo, hi, boxes.limits)
        except EnclosureError:
            if len(boxes) > 1:  # one bad box must not stop the others: halve the batch
                half = len(boxes) // 2
                search.boxes -= len(boxes)
                search.push(boxes.take(slice(half, None)))
                search.push(boxes.take(slice(0, half)))
            else:
                search.split(boxes, np.argmax(hi - lo, axis=1))
            continue
        for inputs in _candidates(system, point, enclosures, lo, hi, target)[:4]:
            path = _check(system, point, inputs, target)
            if path is not None:
                return result("found", search.boxes, inputs=inputs, trajectory=path)
        alive = enclosures.alive
        if not np.any(alive):
            continue
        distance = np.max(np.abs(enclosures.x_hat[:, -1] - centre_t) / scale_t, axis=1)
        search.nearer(np.where(alive, distance, np.inf), ((lo + hi) / 2).reshape(-1, steps, m))
        useful = _branch(search, enclosures, boxes, chosen, joint, system, splittable)
        search.settle(useful or not np.all(alive), chosen.idle_pause)
    if search.stuck:  # an undecided box was dropped unsplit: nothing is proven
        return result("budget_exhausted", search.boxes, best=search.best)
    return result("proved_impossible", search.boxes)


@dataclass(frozen=True)
class _Joint:
    """What the joint LP (:mod:`.prover_lp`) needs besides a box: the start ``x0``, the
    disturbance box and the basins ``C_j`` as rows."""

    x0: np.ndarray
    disturbance: Bounds
    basins: tuple[BasinRows | None, ...]


def _lp_discards(
    enclosures: Enclosures, boxes: _Boxes, contracted: _Boxes, rows: np.ndarray, joint: _Joint
) -> np.ndarray:
    """Per box ``rows[i]``: whether the joint LP of its enclosures (over the contracted
    box, around the centre they were built at) is certified infeasible."""
    centre = (boxes.lo + boxes.hi) / 2
    out = np.zeros(rows.size, dtype=bool)
    for i, b in enumerate(rows):
        relax = relaxation(
            enclosures,
            b,
            joint.x0,
            centre[b],
            Bounds(down(contracted.lo[b] - centre[b]), up(contracted.hi[b] - centre[b])),
            (boxes.x_lo[b], boxes.x_hi[b]),
            joint.disturbance,
            joint.basins,
        )
        out[i] = prune(relax).infeasible
    return out


def _branch(
    search: _Search,
    enclosures: Enclosures,
    boxes: _Boxes,
    budget: ProverBudget,
    joint: _Joint,
    system: System,
    splittable: np.ndarray,
) -> bool:
    """Contract the surviving boxes, then push them back whole (contracted enough) or,
    unless the joint LP discards them, bisected: at the input of largest interval smear
    (:func:`_split_coordinate`), or at the domain of a ``splittable`` state where its float
    smear beats every input's (:func:`_float_split`). Returns whether the contraction (or
    the LP) emptied, discarded or shrank some box (:meth:`_Search.settle`)."""
    lo, hi = boxes.lo, boxes.hi
    new_lo, new_hi, non_empty = _contract(enclosures, lo, hi, boxes.limits, budget.sweeps)
    alive = enclosures.alive & non_empty
    coordinate = _split_coordinate(enclosures, lo, hi, boxes.limits)
    if np.any(splittable):
        influence = _centre_rollout(system, joint.x0, boxes)[2]
        best = _float_split(boxes, influence, splittable, budget.state_preference)
        coordinate = np.where(best >= lo.shape[1], best, coordinate)
    width = hi - lo
    shrink = np.max(
        np.where(width > 0, 1 - (new_hi - new_lo) / np.where(width > 0, width, 1.0), 0.0), axis=1
    )
    again = alive & (shrink >= budget.contraction_gain)
    split = alive & ~again
    contracted = _Boxes(new_lo, new_hi, boxes.x_lo, boxes.x_hi)
    useful = bool(np.any(again) or np.any(enclosures.alive & ~non_empty))
    if budget.lp and np.any(split):
        rows = np.flatnonzero(split)
        discarded = _lp_discards(enclosures, boxes, contracted, rows, joint)
        split[rows[discarded]] = False
        useful = useful or bool(np.any(discarded))
    search.split(contracted.take(split), coordinate[split])
    search.push(contracted.take(again))
    return useful


def fixed_input_exclusions(
    system: System, x0: np.ndarray, target: Box, last: int, basins: Sequence[Box] = ()
) -> frozenset[int]:
    """The horizons ``1 <= N <= last`` proven impossible from ``x0`` when U is a point (a
    stuck or removed actuator: ``U^N`` is one sequence), all from one enclosure of its
    trajectory (:func:`.prover_enclosure.enclose`, X as every step's constraint box): N is
    impossible when the enclosure of ``x_N`` misses ``T ∩ basins[0]``, that of some ``x_k``
    (``k < N``) misses ``X ∩ basins[N-k]``, or X alone emptied it at some ``k < N``.

    Sound for the claim of :func:`prove_unreachable`: the enclosure of ``x_k`` holds every
    trajectory that stays in X before k, which every admissible one for ``N >= k`` does.
    Cost: one enclosure of ``last`` steps, instead of one per horizon. An enclosure that
    fails (:class:`~ftceval.model.EnclosureError`) excludes nothing."""
    x_lo, x_hi = (np.asarray(v, dtype=np.float64) for v in system.states)
    limits = (np.tile(x_lo, (last, 1)), np.tile(x_hi, (last, 1)))
    inputs = np.tile(np.asarray(system.inputs[0], dtype=np.float64), last)[None, :]
    try:
        enclosures = enclose(ForwardModel.of(system), x0, inputs, inputs, limits)
    except EnclosureError:
        return frozenset()
    lo, hi = enclosures.boxes.lo[0], enclosures.boxes.hi[0]  # (last, n): x_1 .. x_last
    left_x = np.any((lo > x_hi) | (hi < x_lo), axis=1)
    died = int(np.argmax(left_x)) + 1 if np.any(left_x) else last + 1  # x_died leaves X

    def misses(k: int, box: Box) -> bool:
        return bool(np.any((lo[k - 1] > box[1]) | (hi[k - 1] < box[0])))

    excluded = set()
    for steps in range(1, last + 1):
        if died < steps:
            excluded.add(steps)
            continue
        at_end = [target, *basins[:1]]
        before = [(k, basins[steps - k]) for k in range(1, steps) if steps - k < len(basins)]
        if any(misses(steps, box) for box in at_end) or any(misses(k, b) for k, b in before):
            excluded.add(steps)
    return frozenset(excluded)


def _fixed_inputs(system: System) -> bool:
    """Whether U is a single point (every input stuck or removed)."""
    u_lo, u_hi = (np.asarray(v, dtype=np.float64) for v in system.inputs)
    return bool(np.all(u_lo == u_hi))


def _points(initial: Zonotope, max_corners: int) -> list[np.ndarray]:
    """The centre, then the corners ``c + G s`` (``s`` in ``{-1, 1}^g``) when ``g`` is small."""
    z = initial.remove_zero_generators()
    points = [z.center]
    if 0 < z.n_generators <= max_corners:
        points += [
            z.center + z.generators @ np.array(signs)
            for signs in itertools.product((-1.0, 1.0), repeat=z.n_generators)
        ]
    return points


def _projected(history: Sequence[int], floor: int) -> float | None:
    """The boxes the next horizon would take by the growth of the last two (``b_N ≈
    b_{N-1}^2 / max(b_{N-2}, floor)``), or ``None`` when the last is below ``floor`` (a
    horizon decided in a handful of boxes says nothing about the growth). A horizon
    before it decided in fewer than ``floor`` boxes counts as ``floor``: the robot's
    second E0 takes 1 box at N = 9 and 1,697 at N = 10, so N = 11 is projected at about
    180,000 boxes (a run of 4,000,000 did not end it)."""
    if not history or history[-1] < floor:
        return None
    before = max(history[-2], floor) if len(history) > 1 else floor
    return history[-1] * (history[-1] / before)


def _attempt(
    system: System,
    points: Sequence[np.ndarray],
    steps: int,
    target: Box,
    budget: ProverBudget,
    basins: tuple[Sequence[Box], Sequence[Zonotope | ConstrainedZonotope | None]],
    fixed: dict[int, frozenset[int]],
    last: int,
    checkpoint: Callable[[np.ndarray | None], str | None],
) -> tuple[ProverResult | None, int, ProverResult]:
    """One attempt at excluding ``steps`` for the set: the points in turn, sharing
    ``budget``, until one is proven unable (``fixed``: per point, the horizons that
    :func:`fixed_input_exclusions` excludes when U is a point, filled on first use);
    ``checkpoint`` is passed to the first search that reaches ``quick_boxes``
    (:func:`prove_unreachable`). Returns the deciding result (``None``: none proven), the
    boxes used and the centre's result."""
    began = time.perf_counter()
    used = 0
    centre_result: ProverResult | None = None
    pending = [checkpoint]

    def once(best: np.ndarray | None) -> str | None:
        return pending.pop()(best) if pending else None

    for i, point in enumerate(points):
        if _fixed_inputs(system) and i not in fixed:
            fixed[i] = fixed_input_exclusions(system, point, target, last, basins[0])
        if steps in fixed.get(i, ()):
            outcome = ProverResult(
                "proved_impossible", steps, point, 1, time.perf_counter() - began
            )
        else:
            left = dataclasses.replace(
                budget,
                max_boxes=max(budget.max_boxes - used, 1),
                max_seconds=max(budget.max_seconds - (time.perf_counter() - began), 0.0),
            )
            outcome = prove_unreachable(
                system, point, steps, target, left, *basins, checkpoint=once
            )
        used += outcome.boxes
        centre_result = centre_result or outcome
        if outcome.status == "proved_impossible":
            return outcome, used, centre_result
        if outcome.note or (outcome.status == "budget_exhausted" and used >= budget.max_boxes):
            break
    assert centre_result is not None
    return None, used, centre_result


def forward_lower_bound(
    system: System,
    initial: Zonotope,
    target: Box,
    first: int,
    last: int,
    budget: ProverBudget | None = None,
    basins: Sequence[Box] = (),
    basin_sets: Sequence[Zonotope | ConstrainedZonotope | None] = (),
    witness: Callable[[int, np.ndarray | None], bool] | None = None,
) -> ForwardBound:
    """Scan ``N = first..last`` upward (basins are not nested: no bisection) and return the
    first N that no tried point of ``initial`` is proven unable to reach ``target`` in.

    Each N is first tried with ``quick_boxes``; where that decides nothing, ``witness(N,
    best)``, where given, is asked (``best``: the prover's sequence nearest the target so
    far, a warm start): ``True`` (a checked witness of N steps exists, so N cannot be
    excluded) ends the scan at N without the rest of the prover's work (``found``, with
    the result's ``note`` saying so). Otherwise, a horizon whose projected work
    (:func:`_projected`, from the two before) exceeds ``projection_margin`` times
    ``max_boxes`` is not attempted: ``budget_exhausted`` at once, with the projection in
    the result's ``note``.

    Sound lower bound on the minimum capture steps *provided* every N below ``first`` is
    already excluded (the caller's backward bound, or ``first = 0``) and every
    ``basins[j]`` holds the over-approximated basin ``C_j`` (:func:`prove_unreachable`).

    Raises:
        ModelError: for a zero-order-hold model (no interval form).
    """
    chosen = budget or ProverBudget()
    method = METHOD
    if basins:
        method += (
            f", every x_k confined to the interval hull of the backward basin C_(N-k) "
            f"(given for N - k <= {len(basins) - 1}): both provers"
        )
    if chosen.lp:
        method += ", boxes pruned by a certified joint LP over the trajectory"
        method += " with the basins as sets" if basin_sets else ""
    horizons: list[ProverResult] = []
    points = _points(initial, chosen.max_corners)
    fixed: dict[int, frozenset[int]] = {}  # per point, U a point: the horizons excluded
    history: list[int] = []  # boxes per horizon proven impossible
    for steps in range(max(first, 0), last + 1):
        began = time.perf_counter()
        notes: list[str] = []

        def checkpoint(
            best: np.ndarray | None, steps: int = steps, notes: list[str] = notes
        ) -> str | None:
            if witness is not None and witness(steps, best):
                notes.append(WITNESSED)
                return WITNESSED
            projected = _projected(history, chosen.projection_floor)
            if projected is not None and projected > chosen.projection_margin * chosen.max_boxes:
                return f"skipped: projected {projected:,.0f} boxes > budget {chosen.max_boxes:,}"
            return None

        deciding, used, centre_result = _attempt(
            system, points, steps, target, chosen, (basins, basin_sets), fixed, last, checkpoint
        )
        if notes:  # the witness search settled N
            seconds = time.perf_counter() - began
            found = ProverResult("found", steps, points[0], used, seconds, note=WITNESSED)
            return ForwardBound(steps, first, last, (*horizons, found), method)
        elapsed = time.perf_counter() - began
        if deciding is None:
            assert centre_result is not None
            horizons.append(dataclasses.replace(centre_result, boxes=used, seconds=elapsed))
            return ForwardBound(steps, first, last, tuple(horizons), method)
        horizons.append(dataclasses.replace(deciding, boxes=used, seconds=elapsed))
        history.append(used)
    return ForwardBound(None, first, last, tuple(horizons), method)
