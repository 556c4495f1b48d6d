"""Cheap certified exclusions of capture steps for an LTI system from a point: the forward
reachable zonotope without state constraints (design §4, §6).

From ``x0``, the states reachable in exactly ``k`` steps with inputs in ``U`` and
disturbances in ``D``, *ignoring X*, form the zonotope

``Z_k = A^k x0 ⊕ A^(k-1) [B Bd] (U × D) ⊕ ... ⊕ [B Bd] (U × D)``

(one new generator block per step, the old ones unchanged). Every trajectory of the
``k``-step capture problem (Definition 2.2: states in X, ``x_k`` in T) ends in ``Z_k``, so

- ``Z_k ∩ T = ∅`` proves that ``x0`` is in no ``k``-step capture basin (``"target"``);
- ``Z_j ∩ X = ∅`` proves that no trajectory stays in X for ``j`` steps, hence none is
  captured at any ``k >= j`` (``"states"``, the monotone part of Definition 2.2: the
  ``j``-step viable sets are nested).

Both are relaxations of the horizon LP (its Farkas certificates with zero multipliers on
the dropped rows), so they never exclude a ``k`` the exact basin admits; they may fail to
exclude one it rules out (then the caller solves the basin's LP).

Where the elastic LP below finds ``x_k`` in T, its factors are an input sequence that
brings ``x0`` into T at ``k`` ignoring X: a *candidate* witness (:attr:`Reach.inputs`),
unchecked here. The LP is solved with T shrunk by :data:`TARGET_SHRINK` so that the
candidate's end state lies inside T by more than its rounding; a direction it returns is
re-checked against the full T, so the shrink never makes an exclusion unsound (at worst a
``k`` whose gap is below the shrink is left to the basin's LP).

Certificates (design §3: no LP status is believed): ``Z_k ∩ T = ∅`` by a direction ``w``
with ``|w'(t - c_k)| > (1 + NORM_TOL) ||[G_k G_T]'w||_1`` plus the rounding bound below
(``T = <t, G_T>``), tried first with the previous step's ``w`` and then with the best
coordinate axis (both closed form: the axis test is that of the interval hulls), otherwise
taken from the elastic membership LP of ``t - c_k`` in ``<0, [G_k G_T]>`` (``n`` rows);
``Z_j ∩ X = ∅`` by a coordinate of the interval hull of ``Z_j`` outside X (no LP).
Rounding: ``c_k`` and the blocks are computed in floating point; ``e_k`` bounds the
distance of the true ``Z_k`` from the computed one per coordinate by the standard a-priori
bound ``|fl(M v) - M v| <= gamma |M| |v|`` (``gamma = 2 (p + 2) u``, ``p`` the inner
dimension, ``u`` the unit roundoff) carried through the steps with ``|A|``; the hull
radius is summed upward (:func:`_upward_sum`), since a plain running sum loses terms.
That bound carries its errors through powers of ``|A|``, whose spectral radius can exceed
``rho(A)`` by far (1.59 against 1.14 on the n = 16 benchmark: from k = 76 on it swamped
every gap). A direction the slack refuses is therefore re-checked a second way: its
backward multipliers ``lambda_j = A'lambda_(j+1)`` are a Farkas certificate of the horizon
problem, re-checked in outward-rounded arithmetic on the original ``A, B``, U, T with
a-posteriori bounds per product and the rounding residuals bounded over X
(:func:`.horizon.infeasible`): valid for the capture problem, whose states lie in X.
Cost per step: one ``n x n`` times ``n x (m + q)`` product, ``O(n^2)`` for the bounds, a
dot product per generator for the closed-form check, at most one LP with ``n`` rows, and
where the slack refuses, ``O(k n^2)`` per re-checked direction.

With ``lp_until_hit`` (for exact basins, whose own LP decides every ``k`` the reach leaves
open), the elastic LP stops at the first ``k`` where it finds ``x_k`` in T: later steps try
only the closed-form certificates. Once ``Z_k`` meets T the LP rarely excludes again, and
its columns ``A^j [B Bd]`` grow like ``rho(A)^j``: at n = 32 (``rho = 1.34``) the dual
simplex took 0.3-9.7 s per step on 32 rows from k = 33 on (column spread 1e4 to 1e12),
excluded nothing, and at k = 100 no solver certified it. Skipping an exclusion is always
sound: the ``k`` goes to the basin's LP.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import partial
from typing import Literal

import numpy as np

from .. import deadline
from ..boxes import Box
from ..rounding import UNDERFLOW, UNIT_ROUNDOFF
from ..sets import NORM_TOL, Zonotope
from ..sets.constrained_lp import elastic_membership
from .horizon import (
    ForwardMatrices,
    Horizon,
    Matrices,
    backward_multipliers,
    infeasible,
    magnitude,
    step_error,
)

ReachExclusion = Literal["target", "states"] | None

# Relative shrink of T in the elastic LP: the candidate's x_k is then inside T by 1e-8 of
# its radius, far above the rounding of a re-simulation (about k n u |x|).
TARGET_SHRINK = 1e-8


@dataclass(frozen=True)
class Reach:
    """What the forward reach says about one ``k``: ``exclusion`` (``"target"``,
    ``"states"`` or ``None``) and, where ``k`` is not excluded and the elastic LP found
    ``x_k`` in T, ``inputs`` (k, m): the input sequence of its factors, whose trajectory
    from ``x0`` ignoring X and with the disturbance factors the LP chose ends in T shrunk
    by :data:`TARGET_SHRINK`. Unchecked: a caller must re-check it as a witness
    (:func:`ftceval.viability.witness.verify`) before it proves anything."""

    exclusion: ReachExclusion
    inputs: np.ndarray | None = field(default=None, repr=False)


def _separates(
    w: np.ndarray, generators: np.ndarray, offset: np.ndarray, slack: np.ndarray
) -> bool:
    """``|w'r| - |w|'slack > (1 + NORM_TOL) ||M'w||_1``: no ``xi`` with ``||xi||_inf <= 1``
    solves ``M xi = r + e`` for any ``|e| <= slack``. The products' underflow (absolute, which
    the relative tolerance misses at subnormal scale) is bounded by ``UNDERFLOW`` each."""
    gap = abs(float(w @ offset)) - float(np.abs(w) @ slack)
    underflow = (offset.size + generators.size + 2) * UNDERFLOW
    return gap > (1.0 + NORM_TOL) * float(np.sum(np.abs(generators.T @ w))) + underflow


def _best_axis(
    generators: np.ndarray, offset: np.ndarray, slack: float | np.ndarray = 0.0
) -> np.ndarray:
    """The coordinate ``± e_i`` along which the interval hulls of ``Z_k`` and ``T`` are
    farthest apart (relative to ``slack``)."""
    gap = np.abs(offset) - slack - (1.0 + NORM_TOL) * np.sum(np.abs(generators), axis=1)
    best = int(np.argmax(gap))
    w = np.zeros(offset.size)
    w[best] = 1.0 if offset[best] >= 0 else -1.0
    return w


def _certified(
    generators: np.ndarray,
    offset: np.ndarray,
    slack: np.ndarray,
    problem: Horizon,
    x0: np.ndarray,
    steps: int,
    w: np.ndarray,
) -> bool:
    """Whether ``w`` proves that no trajectory of ``steps`` steps reaches T: by
    :func:`_separates` on the computed ``Z_k`` with its a-priori rounding slack, else by
    the horizon identity of its backward multipliers re-checked on the original data
    (:func:`.horizon.infeasible`; no error carried through ``|A|^k``)."""
    if _separates(w, generators, offset, slack):
        return True
    return steps > 0 and infeasible(problem, x0, backward_multipliers(problem.forward[0], w, steps))


def _axis(generators: np.ndarray, offset: np.ndarray, slack: np.ndarray) -> np.ndarray | None:
    """The coordinate ``± e_i`` that separates best (the interval hulls of ``Z_k`` and ``T``
    are disjoint along it), if it passes :func:`_separates`; ``None`` otherwise. No LP."""
    w = _best_axis(generators, offset, slack)
    return w if _separates(w, generators, offset, slack) else None


def _upward_sum(radius: np.ndarray, block: np.ndarray) -> np.ndarray:
    """``radius + Σ_j |block_ij|`` rounded upward: the row sums carry a relative error of at
    most ``p u`` (``p`` terms), the addition one more rounding, so the running hull radius
    never falls below the true one however many steps are added (a plain running sum loses
    terms below half an ulp of the total)."""
    terms = np.sum(np.abs(block), axis=1)
    terms = terms * (1.0 + 2.0 * (block.shape[1] + 1) * UNIT_ROUNDOFF)
    return np.asarray(np.nextafter(radius + terms, np.inf), dtype=np.float64)


def _inputs(factors: np.ndarray, inputs: Zonotope, steps: int) -> np.ndarray:
    """The input sequence (steps, m) of the drive factors (``steps`` blocks of equal
    width): the block ``A^j drive`` multiplies the factors of ``u_(steps-1-j)`` (its first
    ``inputs.n_generators`` columns; the rest are the disturbance's)."""
    width = factors.size // steps if steps else inputs.n_generators
    per_step = factors.reshape(steps, width)[::-1, : inputs.n_generators]
    return np.asarray(inputs.center + per_step @ inputs.generators.T, dtype=np.float64)


def reach_exclusions(
    forward: ForwardMatrices | Matrices,
    inputs: Zonotope,
    disturbances: Zonotope | None,
    x0: np.ndarray,
    target: Zonotope,
    states: Box,
    lp_until_hit: bool = False,
) -> Iterator[Reach]:
    """Yield, for ``k = 0, 1, 2, ...``, a :class:`Reach` whose exclusion is ``"target"``
    (``Z_k ∩ T = ∅`` certified), ``"states"`` (no trajectory stays in X for ``k`` steps:
    every later ``k`` is ``"states"`` too) or ``None`` (not excluded here; then perhaps a
    candidate input sequence). Lazy: a caller that stops early pays only for the steps it
    read. ``lp_until_hit``: no elastic LP after the first ``k`` it finds ``x_k`` in T.
    Soundness and cost: module docstring."""
    a, b, bd = forward
    n = a.shape[0]
    drive = b @ inputs.generators
    shift = b @ inputs.center
    inner = n + b.shape[1]
    if disturbances is not None and disturbances.dim:
        drive = np.hstack([drive, bd @ disturbances.generators])
        shift = shift + bd @ disturbances.center
        inner += bd.shape[1]
    gamma = 2.0 * (inner + 2) * UNIT_ROUNDOFF
    abs_a = np.abs(a)
    shift_error = gamma * (np.abs(b) @ np.abs(inputs.center))
    if disturbances is not None and disturbances.dim:
        shift_error = shift_error + gamma * (np.abs(bd) @ np.abs(disturbances.center))
    drive_error = gamma * (np.abs(b) @ np.sum(np.abs(inputs.generators), axis=1))
    if disturbances is not None and disturbances.dim:
        drive_error = drive_error + gamma * (
            np.abs(bd) @ np.sum(np.abs(disturbances.generators), axis=1)
        )
    x_lo, x_hi = states
    problem = Horizon(forward, inputs, disturbances, states, target)
    centre = np.asarray(x0, dtype=np.float64)
    data_error = step_error(
        forward,
        np.maximum(np.maximum(np.abs(x_lo), np.abs(x_hi)), np.abs(centre)),
        magnitude(inputs),
        magnitude(disturbances) if disturbances is not None and disturbances.dim else None,
    )
    shift_error = shift_error + data_error
    centre_error = np.zeros(n)
    block, block_error = drive, drive_error
    blocks: list[np.ndarray] = [target.generators]
    radius = np.zeros(n)
    blocks_error = np.zeros(n)
    direction: np.ndarray | None = None
    use_lp = True
    while True:
        deadline.check()
        slack = centre_error + blocks_error + gamma * (np.abs(centre) + radius)
        if np.any(centre + radius + slack < x_lo) or np.any(centre - radius - slack > x_hi):
            while True:
                yield Reach("states")
        generators = np.hstack(blocks)
        offset = target.center - centre
        slack_t = slack + gamma * np.abs(target.center)
        steps = len(blocks) - 1
        separates = partial(_certified, generators, offset, slack_t, problem, x0, steps)
        if direction is None or not separates(direction):
            direction = _axis(generators, offset, slack_t)
            if direction is None and steps > 0:
                axis = _best_axis(generators, offset)
                direction = axis if separates(axis) else None
        candidate = None
        if direction is None and use_lp:
            shrunk = generators.copy()
            shrunk[:, : target.n_generators] *= 1.0 - TARGET_SHRINK
            answer = elastic_membership(shrunk, offset)
            found = answer.direction if answer.outside else None
            if found is not None and separates(found):
                direction = found
            elif answer.factors is not None:
                factors = answer.factors[target.n_generators :]
                candidate = _inputs(factors, inputs, steps)
                use_lp = not lp_until_hit
        yield Reach("target") if direction is not None else Reach(None, candidate)
        # one step: c <- A c + shift, one new block A^k drive, bounds carried with |A|
        centre_error = abs_a @ centre_error + gamma * (abs_a @ np.abs(centre)) + shift_error
        centre = a @ centre + shift
        blocks.append(block)
        radius = _upward_sum(radius, block)
        blocks_error = blocks_error + block_error
        block_error = abs_a @ block_error + gamma * (abs_a @ np.sum(np.abs(block), axis=1))
        block = a @ block
