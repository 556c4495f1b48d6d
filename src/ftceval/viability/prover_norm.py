"""Norm bounds along a trajectory for a group of states whose rows are affine in them
(design §8), a pruning test of the forward prover (:mod:`.prover`).

Structure, derived from the expressions alone (:meth:`NormGroup.of`): a group ``S`` of at
least two states such that no entry ``d f_i / d x_j`` (``i, j ∈ S``) reads a state of
``S``. Then, with ``w = (x_rest, u, d, rho)`` the other variables, the rows of ``S`` are

    f_S(x, u, d) = M(w) x_S + g(w),   M_ij = d f_i / d x_j,   g(w) = f_S(x_S = 0, w)

(the mean-value theorem along the segment from ``x_S = 0``, whose slope does not depend on
``x_S``). For the robot's tracking error (Kanayama's model) ``S = (e_x, e_y)``,
``M = I + Ts omega J`` with ``J`` skew and ``g = Ts (v_r cos e_theta - v, v_r sin
e_theta)``: a rotation-like part that an interval box of ``(e_x, e_y)`` cannot follow (a
box rotated by an uncertain angle grows), but that keeps the norm. Over a box of ``w``,

    s |x_S| - |g| <= |f_S| <= ||M|| |x_S| + |g|,   also |f_S| >= |g| - ||M|| |x_S|,

with ``s <= sigma_min(M)`` and ``||M||_2`` bounded rigorously from ``A = M^T M``: every
entry ``A_ij = sum_k M_ki M_kj`` is enclosed both by plain interval evaluation of its
expression and by its mean-value form around the box centre (the symbolic derivative of
the product: where ``M``'s off-diagonal terms cancel, e.g. ``Ts omega - Ts omega``, the
form gives their sum exactly 0 where plain intervals give ``[-2 Ts |omega|, 2 Ts |omega|]``),
and the intersection is used; Gershgorin's theorem for the symmetric ``A`` then gives
``lambda_min(A) >= min_i (A_ii - sum_{j != i} |A_ij|)`` and ``lambda_max(A) <= max_i (A_ii +
sum_{j != i} |A_ij|)``. ``|g|`` is bounded by the interval enclosure of ``g`` over the box.

Along a trajectory from ``x_0``, ``rho_k = |x_{k,S}|`` then lies in intervals computed
forward from ``rho_0 = |x_{0,S}|``, each met with the norms of the box domain of ``x_k``
(X, the target at the horizon, the basin hulls, what the contractor proved): an empty
interval proves that no trajectory of the input box stays in its domains
(:func:`norm_alive`). For the robot's second E0 this excludes N <= 9 on the first box
(``|x_0| = 3.45`` cannot shrink by more than ``Ts max |g|`` per step, and the target's
norms are at most 0.071).

Soundness: outward rounding throughout (:mod:`.prover_enclosure`'s raw bounds, the step
map's interval arithmetic); an enclosure that fails (a division by an interval holding 0)
prunes nothing. Cost per batch of B boxes and N steps: one graph and one range enclosure
of the ``|S| (|S| + 1) / 2`` entries of ``A`` and one range enclosure of the step, each on
``B N`` boxes, then ``O(B N |S|^2)`` array work.
"""

from __future__ import annotations

import ast
import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model import EnclosureError, StepMap
from .prover_enclosure import Bounds, dot, down, matvec, up

MAX_STATES = 12  # groups are searched among the subsets of at most this many states


@dataclass(frozen=True, eq=False)
class NormGroup:
    """A group ``S`` (indices ``states``) of at least two states whose rows are affine in
    ``x_S`` (module docstring), with ``gram``: a step map over the same names whose rows are
    the entries ``A_ij = (M^T M)_ij`` for the pairs ``pairs`` (``i <= j``, positions in
    ``S``), and ``step``: the model's step map (for ``g``)."""

    states: tuple[int, ...]
    pairs: tuple[tuple[int, int], ...]
    gram: StepMap
    step: StepMap

    @staticmethod
    def of(step: StepMap) -> NormGroup | None:
        """The largest such group of ``step`` (the first of the largest size in the order
        of the states), or ``None`` where there is none (or more than ``MAX_STATES``
        states to search)."""
        return _group_of(step)


@lru_cache(maxsize=16)
def _group_of(step: StepMap) -> NormGroup | None:
    n = len(step.states)
    if n > MAX_STATES:
        return None
    reads = step.jacobian_entry_reads
    for size in range(n, 1, -1):
        for group in itertools.combinations(range(n), size):
            names = {step.states[j] for j in group}
            if all(not ((reads[i][j] or frozenset()) & names) for i in group for j in group):
                return _built(step, group)
    return None


def _built(step: StepMap, group: tuple[int, ...]) -> NormGroup:
    """The group with its Gram step map (module docstring)."""
    entries = [[step.jacobian[i][j] for j in group] for i in group]  # M[a][b], a row of S
    pairs = tuple((a, b) for a in range(len(group)) for b in range(a, len(group)))
    rows: list[ast.expr] = []
    for a, b in pairs:
        terms = [
            _product(left, right)
            for left, right in ((row[a], row[b]) for row in entries)
            if left is not None and right is not None
        ]
        total: ast.expr = terms[0] if terms else ast.Constant(0.0)
        for term in terms[1:]:
            total = ast.BinOp(total, ast.Add(), term)
        rows.append(total)
    gram = StepMap(
        step.states,
        step.inputs,
        step.disturbances,
        step.parameters,
        step.constants,
        step.definitions,
        tuple(rows),
    )
    return NormGroup(group, pairs, gram, step)


def _product(left: ast.expr, right: ast.expr) -> ast.expr:
    """``left * right``, as a square where both are the same entry (an interval square is
    never negative; a product of an interval with itself may be)."""
    if left is right:
        return ast.BinOp(left, ast.Pow(), ast.Constant(2.0))
    return ast.BinOp(left, ast.Mult(), right)


def singular_value_bounds(
    group: NormGroup, lower: np.ndarray, upper: np.ndarray, cell: Mapping[str, tuple[float, float]]
) -> tuple[np.ndarray, np.ndarray]:
    """Per box of ``z = (x, u, d)`` (count, n+m+p): ``s <= sigma_min(M(z))`` and
    ``||M(z)||_2 <= top`` for every ``z`` of the box and ``rho`` of the cell, by Gershgorin
    on the enclosed ``A = M^T M`` (module docstring). ``s`` is 0 where nothing positive is
    proven.

    Raises:
        EnclosureError: where some entry has no finite enclosure over a box.
    """
    graph = group.gram.graph_enclosure(lower, upper, cell, remember=False)
    slope = Bounds(graph.jacobian_lo, graph.jacobian_hi)
    offset = Bounds(down(lower - graph.centre), up(upper - graph.centre))
    centred = Bounds(graph.value_lo, graph.value_hi) + matvec(slope, offset)
    plain_lo, plain_hi = group.gram.range_enclosure(lower, upper, cell)
    a_lo, a_hi = np.fmax(centred.lo, plain_lo), np.fmin(centred.hi, plain_hi)
    size = len(group.states)
    count = lower.shape[0]
    diag_lo, diag_hi = np.zeros((count, size)), np.zeros((count, size))
    off = np.zeros((count, size))  # sum_{j != i} |A_ij|, rounded up
    for column, (a, b) in enumerate(group.pairs):
        if a == b:
            diag_lo[:, a], diag_hi[:, a] = a_lo[:, column], a_hi[:, column]
            continue
        magnitude = np.maximum(np.abs(a_lo[:, column]), np.abs(a_hi[:, column]))
        off[:, a] = up(off[:, a] + magnitude)
        off[:, b] = up(off[:, b] + magnitude)
    with np.errstate(invalid="ignore"):
        least = np.min(down(diag_lo - off), axis=1)
        most = np.max(up(diag_hi + off), axis=1)
        s = np.where(least > 0, down(np.sqrt(np.where(least > 0, least, 0.0))), 0.0)
        top = up(np.sqrt(most))
    return np.nan_to_num(s, nan=0.0), np.where(np.isnan(top), np.inf, top)


def offset_norm_bounds(
    group: NormGroup,
    lower: np.ndarray,
    upper: np.ndarray,
    cell: Mapping[str, tuple[float, float]],
    pieces: int = 4,
) -> Bounds:
    """Per box of ``z`` (count, n+m+p) whose ``x_S`` part is 0: ``[min |g|, max |g|]`` over
    the box and the cell, ``g = f_S(x_S = 0, w)``, from the interval enclosure of ``g`` on
    ``pieces`` equal slices of the box along its widest state coordinate outside ``S`` (the
    components of ``g`` share it, e.g. ``cos`` and ``sin`` of one heading: their squares
    are largest at different points, which slices tell apart).

    Raises:
        EnclosureError: where ``g`` has no finite enclosure over some slice.
    """
    count = lower.shape[0]
    others = [j for j in range(len(group.step.states)) if j not in group.states]
    lo, hi = np.repeat(lower, pieces, axis=0), np.repeat(upper, pieces, axis=0)
    if others and pieces > 1:
        spread = (upper - lower)[:, others]
        column = np.asarray(others)[np.argmax(spread, axis=1)]
        rows = np.arange(count * pieces)
        a, b = lower[np.arange(count), column], upper[np.arange(count), column]
        cuts = a[:, None] + (b - a)[:, None] * np.linspace(0.0, 1.0, pieces + 1)[None, :]
        cuts[:, -1] = b  # the last slice ends exactly at the box's bound
        chosen = np.repeat(column, pieces)
        lo[rows, chosen] = cuts[:, :-1].ravel()
        hi[rows, chosen] = cuts[:, 1:].ravel()
    g_lo, g_hi = group.step.range_enclosure(lo, hi, cell)
    norms = _norm_range(g_lo[:, list(group.states)], g_hi[:, list(group.states)])
    return Bounds(
        norms.lo.reshape(count, pieces).min(axis=1), norms.hi.reshape(count, pieces).max(axis=1)
    )


def _norm_range(lo: np.ndarray, hi: np.ndarray) -> Bounds:
    """``[min |x|, max |x|]`` over the boxes ``[lo, hi]`` (..., k), rounded outward."""
    gap = np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))
    far = np.maximum(np.abs(lo), np.abs(hi))
    low = dot(Bounds(gap, gap), Bounds(gap, gap)).lo
    high = dot(Bounds(far, far), Bounds(far, far)).hi
    return Bounds(down(np.sqrt(np.maximum(low, 0.0))), up(np.sqrt(high)))


def norm_alive(
    group: NormGroup,
    cell: Mapping[str, tuple[float, float]],
    disturbance: Bounds,
    x0: np.ndarray,
    inputs: Bounds,
    states: Bounds,
    pieces: int = 4,
) -> np.ndarray:
    """Per box (B,): whether some trajectory from ``x0`` may keep the norm of ``x_S``
    consistent with the state domains (``False``: proven that no trajectory of the box
    stays in them; module docstring). ``inputs`` (B, N, m) the input boxes per step,
    ``states`` (B, N, n) the domains of ``x_1 .. x_N``. Sound; an enclosure that fails
    keeps every box."""
    count, steps, n = states.lo.shape
    point = np.broadcast_to(np.asarray(x0, dtype=np.float64), (count, 1, n))
    x_lo = np.concatenate([point, states.lo[:, :-1]], axis=1)
    x_hi = np.concatenate([point, states.hi[:, :-1]], axis=1)
    group_cols = list(group.states)
    x_lo[:, :, group_cols] = 0.0  # g = f_S(x_S = 0, w); M reads no x_S
    x_hi[:, :, group_cols] = 0.0
    p = disturbance.lo.shape[0]
    z_lo = np.concatenate(
        [x_lo, inputs.lo, np.broadcast_to(disturbance.lo, (count, steps, p))], axis=2
    ).reshape(count * steps, -1)
    z_hi = np.concatenate(
        [x_hi, inputs.hi, np.broadcast_to(disturbance.hi, (count, steps, p))], axis=2
    ).reshape(count * steps, -1)
    try:
        with np.errstate(all="ignore"):
            s, top = singular_value_bounds(group, z_lo, z_hi, cell)
            g = offset_norm_bounds(group, z_lo, z_hi, cell, pieces)
    except EnclosureError:
        return np.ones(count, dtype=bool)
    s, top = s.reshape(count, steps), top.reshape(count, steps)
    g_least, g_most = g.lo.reshape(count, steps), g.hi.reshape(count, steps)
    domain = _norm_range(states.lo[:, :, group_cols], states.hi[:, :, group_cols])
    start = _norm_range(point[:, 0, group_cols], point[:, 0, group_cols])
    rho_lo, rho_hi = start.lo, start.hi
    alive = np.ones(count, dtype=bool)
    with np.errstate(all="ignore"):
        for k in range(steps):
            grown = up(top[:, k] * rho_hi)
            shrunk = down(down(s[:, k] * rho_lo) - g_most[:, k])
            opposed = down(g_least[:, k] - grown)
            low = np.fmax(np.fmax(shrunk, opposed), 0.0)
            high = up(grown + g_most[:, k])
            rho_lo = np.fmax(low, domain.lo[:, k])
            rho_hi = np.fmin(np.where(np.isnan(high), np.inf, high), domain.hi[:, k])
            alive &= ~(rho_lo > rho_hi)
    return alive
