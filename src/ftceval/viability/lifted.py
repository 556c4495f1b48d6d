"""The lifted-graph backward step on constrained zonotopes (design §7).

For a plant ``x+ = f(z)``, ``z = (x, u, d)``, and a box ``Z = S × U × D`` with centre ``ẑ``,
a :class:`ftceval.model.GraphEnclosure` gives ``[f(ẑ)]`` and the interval Jacobian ``[J]``
over ``Z``.
By the mean-value theorem (row by row), for every ``z`` in ``Z``

    f(z) = f_m + J_m (z - ẑ) + r,   |r| <= rad([J]) |z - ẑ|max + rad([f(ẑ)])   (elementwise)

with ``J_m = mid([J])``, ``f_m = mid([f(ẑ)])``. So the graph of ``f`` over ``Z`` lies in the
zonotope ``G = {(x, u, y) : z in Z, r in R, y = f_m + J_m (z - ẑ) + r}`` and

    Pre(K) ∩ S ⊆ [I 0 0] (G ∩_{[0 0 I]} K),

exact constrained-zonotope operations after the enclosure (Scott 2016, Prop. 1): no interval
inverse, singular Jacobians are fine. The disturbance ``d`` is a factor of ``G`` that the
projection removes, so the step is the **exists-d** pre-image
``{x : ∃u ∈ U, ∃d ∈ D, f(x, u, d) ∈ K}`` (design §1: exclusions must rule out every
feedback policy), which contains the robust *for-all-d* one; for a point ``D`` both agree.
Soundness: the result contains every ``x ∈ S`` with some ``u ∈ U``, ``d ∈ D`` and
``f(x, u, d) ∈ K`` (the rounding of ``J_m (z - ẑ)`` is added to ``R``).

Tightness comes from the box (design §7): ``R`` shrinks with it. :func:`lifted_pre`
contracts each box to the hull of its own pre-image (sound: the states and inputs that map
into ``K`` from the box stay in it) and bisects the boxes whose weighted remainder is
largest along the coordinate that contributes most to it, up to a budget of boxes; the
result is a union of pieces, one per box. One vectorised enclosure call per round covers
every box.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model import GraphEnclosure
from ..sets import ConstrainedZonotope
from ..sets._arrays import FloatArray
from ..sets.constrained_reduction import PROPAGATION_PAD, PROPAGATION_SWEEPS

# Relative outward padding of the remainder radius: far above the rounding of the few float
# operations that compute it and the generators ``J_m diag(rho)`` (a few ulps each).
REMAINDER_PAD = 1e-12


GraphMap = Callable[[FloatArray, FloatArray], GraphEnclosure]
"""Boxes ``(lower, upper)`` of shape (count, N) over ``(x, u, d)`` -> their enclosure."""


@dataclass(frozen=True)
class Linearisation:
    """``f(z) ∈ value + slope (z - centre) + [-remainder, remainder]`` over each box, with
    ``radius = |z - centre|max`` and ``spread = rad([J])``; arrays with a leading box axis."""

    centre: FloatArray
    radius: FloatArray
    value: FloatArray
    slope: FloatArray
    spread: FloatArray
    remainder: FloatArray


def linearise(enclosure: GraphEnclosure, lower: FloatArray, upper: FloatArray) -> Linearisation:
    """The mean-value linearisation of design §7 over the boxes ``[lower, upper]`` (count, N).

    ``remainder = rad([J]) |z - ẑ|max + rad([f(ẑ)])`` plus the rounding of the generators
    ``slope diag(radius)`` (``REMAINDER_PAD`` relative, outward). Cost: O(count n N).
    """
    centre = enclosure.centre
    radius = np.maximum(upper - centre, centre - lower)
    radius = np.nextafter(np.maximum(radius, 0.0), np.inf)
    slope = (enclosure.jacobian_lo + enclosure.jacobian_hi) / 2
    spread = np.maximum(enclosure.jacobian_hi - slope, slope - enclosure.jacobian_lo)
    value = (enclosure.value_lo + enclosure.value_hi) / 2
    value_spread = np.maximum(enclosure.value_hi - value, value - enclosure.value_lo)
    direct = np.einsum("kij,kj->ki", spread, radius) + value_spread
    scale = np.einsum("kij,kj->ki", np.abs(slope), radius) + np.abs(value) + direct
    remainder = direct + REMAINDER_PAD * scale + 1e-300
    return Linearisation(centre, radius, value, slope, spread, remainder)


def graph_preimage(
    line: Linearisation, index: int, goal: ConstrainedZonotope, keep: int
) -> ConstrainedZonotope:
    """``[I 0] (G ∩_{[0 I]} goal)`` for box ``index``, in the first ``keep`` coordinates of
    ``z`` (``keep = n``: the states; ``n + m``: states and inputs, for contraction).

    Built directly: factors ``(xi_z, xi_r, xi_goal)``, ``z = ẑ + diag(rho) xi_z``, rows of
    ``goal`` and ``value + slope diag(rho) xi_z + diag(R) xi_r = c_goal + G_goal xi_goal``.
    Exact given the linearisation (Scott 2016, Prop. 1). Cost: O(n (N + n + g_goal)).
    """
    rho, remainder = line.radius[index], line.remainder[index]
    moving = np.flatnonzero(rho > 0)
    n_z, n = moving.size, remainder.size
    g_goal = goal.n_generators
    generators = np.zeros((keep, n_z + n + g_goal))
    rows = np.flatnonzero(moving < keep)
    generators[moving[rows], rows] = rho[moving[rows]]
    graph = line.slope[index][:, moving] * rho[moving]
    a = np.block(
        [
            [np.zeros((goal.n_constraints, n_z + n)), goal.A],
            [graph, np.diag(remainder), -goal.generators],
        ]
    )
    b = np.concatenate([goal.b, goal.center - line.value[index]])
    return ConstrainedZonotope(line.centre[index][:keep], generators, a, b)


@dataclass(frozen=True)
class LiftedSettings:
    """Budgets of :func:`lifted_pre`: ``boxes`` per pre-image of one goal piece, and
    ``rounds`` of contraction and bisection."""

    boxes: int = 16
    rounds: int = 6


def _scores(line: Linearisation, weights: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Per box: the weighted remainder, and the coordinate of ``z`` that contributes most
    to it (``sum_i rad(J_ic) rho_c / w_i``: where the Jacobian spread is largest)."""
    share = np.einsum("kic,kc,i->kc", line.spread, line.radius, 1 / weights)
    return np.sum(line.remainder / weights, axis=1), np.argmax(share, axis=1)


def _rows(line: Linearisation, goal: ConstrainedZonotope) -> tuple[FloatArray, FloatArray]:
    """The rows ``A xi = b`` of every box's :func:`graph_preimage` at once, over the factors
    ``(xi_z, xi_r, xi_goal)`` of each box: ``A`` (count, r + n, N + n + g), ``b`` (count,
    r + n). Every coordinate of ``z`` is a factor (``radius > 0`` by construction)."""
    count, n = line.remainder.shape
    width = line.centre.shape[1]
    g = goal.n_generators
    a = np.zeros((count, goal.n_constraints + n, width + n + g))
    a[:, : goal.n_constraints, width + n :] = goal.A
    a[:, goal.n_constraints :, :width] = line.slope * line.radius[:, None, :]
    diagonal = np.arange(n)
    a[:, goal.n_constraints + diagonal, width + diagonal] = line.remainder
    a[:, goal.n_constraints :, width + n :] = -goal.generators
    b = np.empty((count, goal.n_constraints + n))
    b[:, : goal.n_constraints] = goal.b
    b[:, goal.n_constraints :] = goal.center - line.value
    return a, b


def batched_factor_bounds(
    a: FloatArray, b: FloatArray, sweeps: int = PROPAGATION_SWEEPS
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """:func:`ftceval.sets.factor_bounds` (Scott 2016, §4.1: interval propagation through
    the rows, ``sweeps`` sweeps) for a batch of row systems ``a[k] xi = b[k]`` (count,
    rows, cols) at once, dense: per box a box ``[lo, hi] ⊆ [-1, 1]^cols`` containing every
    feasible factor, and the mask of boxes not proven empty (``lo <= hi`` throughout).

    Row ``i`` implies for ``xi_j`` (``a_ij != 0``) the interval ``(b_i - rest) / a_ij``,
    ``rest`` the interval sum of the other terms, padded outward by ``PROPAGATION_PAD``
    times the row's magnitude over ``|a_ij|`` (far above the rounding of the float sums); a
    division that overflows gives no bound. Sound: no feasible factor is cut. Cost:
    O(count rows cols) per sweep."""
    count, _, cols = a.shape
    lo, hi = -np.ones((count, cols)), np.ones((count, cols))
    nonzero = a != 0
    magnitude_a = np.abs(a)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        for _ in range(sweeps):
            p1, p2 = a * lo[:, None, :], a * hi[:, None, :]
            p_lo, p_hi = np.minimum(p1, p2), np.maximum(p1, p2)
            rest_lo = p_lo.sum(axis=2, keepdims=True) - p_lo
            rest_hi = p_hi.sum(axis=2, keepdims=True) - p_hi
            size = magnitude_a * np.maximum(np.abs(lo), np.abs(hi))[:, None, :]
            magnitude = np.abs(b) + size.sum(axis=2)
            t1, t2 = (b[:, :, None] - rest_hi) / a, (b[:, :, None] - rest_lo) / a
            pad = PROPAGATION_PAD * magnitude[:, :, None] / magnitude_a
            r_lo = np.where(nonzero, np.minimum(t1, t2) - pad, -np.inf)
            r_hi = np.where(nonzero, np.maximum(t1, t2) + pad, np.inf)
            # a NaN bound (inf - inf) gives no bound: fmax/fmin skip NaN
            lo = np.fmax(lo, np.fmax.reduce(r_lo, axis=1))
            hi = np.fmin(hi, np.fmin.reduce(r_hi, axis=1))
    alive = np.all(lo <= hi, axis=1)
    return lo, hi, alive


def _hulls(
    line: Linearisation, goal: ConstrainedZonotope, keep: int
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Per box, a box around the first ``keep`` coordinates of its graph pre-image (the
    :func:`propagated_hull` of :func:`graph_preimage`, all boxes in one propagation), and
    the mask of boxes whose pre-image is not proven empty."""
    a, b = _rows(line, goal)
    lo, hi, alive = batched_factor_bounds(a, b)
    rho = line.radius[:, :keep]
    centre = line.centre[:, :keep] + rho * (lo[:, :keep] + hi[:, :keep]) / 2
    spread = rho * (hi[:, :keep] - lo[:, :keep]) / 2
    pad = REMAINDER_PAD * (np.abs(centre) + spread) + 1e-300
    return centre - spread - pad, centre + spread + pad, alive


def _contract(
    line: Linearisation,
    goal: ConstrainedZonotope,
    lower: FloatArray,
    upper: FloatArray,
    keep: int,
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Each box's first ``keep`` coordinates cut to the hull of its pre-image (sound: the
    states and inputs that map into the goal from the box are in it); the mask of boxes
    whose pre-image is not proven empty."""
    hull_lo, hull_hi, alive = _hulls(line, goal, keep)
    lo, hi = lower.copy(), upper.copy()
    lo[:, :keep] = np.maximum(lo[:, :keep], hull_lo)
    hi[:, :keep] = np.minimum(hi[:, :keep], hull_hi)
    alive &= np.all(lo <= hi, axis=1)
    return lo, hi, alive


def _bisect(
    lower: FloatArray, upper: FloatArray, chosen: np.ndarray, axes: np.ndarray
) -> tuple[FloatArray, FloatArray]:
    """The boxes with the ``chosen`` ones halved along ``axes`` (both halves kept)."""
    lo_keep, hi_keep = lower[~chosen], upper[~chosen]
    lo, hi, axis = lower[chosen], upper[chosen], axes[chosen]
    middle = (lo[np.arange(len(lo)), axis] + hi[np.arange(len(hi)), axis]) / 2
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[np.arange(len(lo)), axis] = middle
    right_lo[np.arange(len(lo)), axis] = middle
    return np.vstack([lo_keep, lo, right_lo]), np.vstack([hi_keep, left_hi, hi])


def _box_key(lower: FloatArray, upper: FloatArray) -> bytes:
    return lower.tobytes() + upper.tobytes()


def _enclosed(
    graph: GraphMap,
    lower: FloatArray,
    upper: FloatArray,
    known: tuple[FloatArray, FloatArray, GraphEnclosure] | None = None,
) -> GraphEnclosure:
    """``graph(lower, upper)``, reusing the rows of ``known = (lower, upper, enclosure)``
    for the boxes that occur there unchanged: the enclosure of a box does not depend on
    the other boxes of its batch, so only the new boxes are enclosed."""
    if known is None:
        return graph(lower, upper)
    index = {_box_key(lo, hi): i for i, (lo, hi) in enumerate(zip(*known[:2], strict=True))}
    found = np.array([index.get(_box_key(lo, hi), -1) for lo, hi in zip(lower, upper, strict=True)])
    fresh = np.flatnonzero(found < 0)
    if fresh.size == len(found):
        return graph(lower, upper)
    old = known[2]
    parts = [old.centre, old.value_lo, old.value_hi, old.jacobian_lo, old.jacobian_hi]
    merged = [part[np.maximum(found, 0)] for part in parts]
    if fresh.size:
        new = graph(lower[fresh], upper[fresh])
        fields = [new.centre, new.value_lo, new.value_hi, new.jacobian_lo, new.jacobian_hi]
        for array, part in zip(merged, fields, strict=True):
            array[fresh] = part
    return GraphEnclosure(*merged)


def _lifted_boxes(
    graph: GraphMap,
    goal: ConstrainedZonotope,
    lower: FloatArray,
    upper: FloatArray,
    keep: int,
    settings: LiftedSettings,
) -> Linearisation | None:
    """The contraction and bisection loop of :func:`lifted_pre`: the linearisation over the
    final boxes, ``None`` when every box is proven to have an empty pre-image.

    Per round: each box's pre-image in ``(x, u)`` contracts the box (dropped when proven
    empty); then the boxes with the largest weighted remainder are bisected along the
    coordinate of ``z`` that contributes most to it, until ``settings.boxes``. A round that
    changes no box is a fixed point: the remaining rounds are skipped."""
    lo, hi = lower[None, :].copy(), upper[None, :].copy()
    weights = np.maximum(np.sum(np.abs(goal.generators), axis=1), 1e-9)
    enclosure = graph(lo, hi)
    for _ in range(settings.rounds):
        line = linearise(enclosure, lo, hi)
        new_lo, new_hi, alive = _contract(line, goal, lo, hi, keep)
        if not np.any(alive):
            return None
        known = (lo, hi, enclosure)
        new_lo, new_hi = new_lo[alive], new_hi[alive]
        room = settings.boxes - len(new_lo)
        unchanged = new_lo.shape == lo.shape and np.array_equal(new_lo, lo)
        if room <= 0 and unchanged and np.array_equal(new_hi, hi):
            return line
        enclosure = _enclosed(graph, new_lo, new_hi, known)
        lo, hi = new_lo, new_hi
        if room <= 0:
            continue
        score, axes = _scores(linearise(enclosure, lo, hi), weights)
        chosen = np.zeros(len(lo), dtype=bool)
        chosen[np.argsort(-score)[:room]] = True
        known = (lo, hi, enclosure)
        lo, hi = _bisect(lo, hi, chosen, axes)
        enclosure = _enclosed(graph, lo, hi, known)
    return linearise(enclosure, lo, hi)


@dataclass(frozen=True)
class LiftedPre:
    """The lifted pre-image over the final boxes of :func:`lifted_pre`: their
    linearisation ``line`` (``None``: every box proven to have an empty pre-image), the goal,
    and the number of state coordinates."""

    line: Linearisation | None
    goal: ConstrainedZonotope
    n_states: int

    def _boxes(self) -> tuple[FloatArray, FloatArray, np.ndarray]:
        if self.line is None:
            return np.zeros((0, self.n_states)), np.zeros((0, self.n_states)), np.zeros(0, bool)
        return _hulls(self.line, self.goal, self.n_states)

    @property
    def pieces(self) -> tuple[ConstrainedZonotope, ...]:
        """Pieces whose union contains the pre-image: each box's graph pre-image projected
        on ``x`` (:func:`graph_preimage`), those not proven empty."""
        alive = self._boxes()[2]
        line = self.line
        if line is None:
            return ()
        return tuple(
            graph_preimage(line, int(i), self.goal, self.n_states) for i in np.flatnonzero(alive)
        )

    @property
    def hull(self) -> tuple[FloatArray, FloatArray] | None:
        """A box around the union of :attr:`pieces` (each piece's propagated box, design §7),
        without building the pieces; ``None`` when every piece is proven empty."""
        hull_lo, hull_hi, alive = self._boxes()
        if not np.any(alive):
            return None
        return np.min(hull_lo[alive], axis=0), np.max(hull_hi[alive], axis=0)


def lifted_pre(
    graph: GraphMap,
    goal: ConstrainedZonotope,
    lower: FloatArray,
    upper: FloatArray,
    n_states: int,
    n_inputs: int,
    settings: LiftedSettings,
) -> LiftedPre:
    """The pre-image ``{x ∈ S : ∃u ∈ U, ∃d ∈ D, f(x, u, d) ∈ goal}`` for the box ``S × U × D
    = [lower, upper]`` (vectors of length N) as pieces (:attr:`LiftedPre.pieces`) or their
    box (:attr:`LiftedPre.hull`), both containing it; see the module docstring.

    Algorithm: per round, one enclosure call for the boxes that changed; each box's
    pre-image in ``(x, u)`` contracts the box (dropped when proven empty); then the boxes
    with the largest weighted remainder are bisected along their widest coordinate of ``z``
    until ``settings.boxes``. The last round's pre-images, projected on ``x``, are the
    pieces (those not proven empty). Cost: at most ``2 settings.rounds + 1`` enclosure
    calls and one batched propagation per round (:func:`batched_factor_bounds`).
    """
    line = _lifted_boxes(graph, goal, lower, upper, n_states + n_inputs, settings)
    return LiftedPre(line, goal, n_states)
