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

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..model import GraphEnclosure
from ..sets import ConstrainedZonotope, factor_bounds
from ..sets._arrays import FloatArray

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


def propagated_hull(cz: ConstrainedZonotope) -> tuple[FloatArray, FloatArray] | None:
    """A box containing ``cz`` from interval propagation through its rows (Scott 2016,
    §4.1; no LP, sound), ``None`` when propagation proves it empty."""
    bounds = factor_bounds(cz)
    if bounds is None:
        return None
    lo, hi = bounds
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    centre = cz.center + cz.generators @ mid
    spread = np.abs(cz.generators) @ half
    pad = REMAINDER_PAD * (np.abs(centre) + spread) + 1e-300
    return centre - spread - pad, centre + spread + pad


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


def _contract(
    pieces: Sequence[ConstrainedZonotope | None],
    lower: FloatArray,
    upper: FloatArray,
    keep: int,
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Each box's first ``keep`` coordinates cut to the hull of its pre-image (sound: the
    states and inputs that map into the goal from the box are in it); the mask of boxes
    whose pre-image is not proven empty."""
    lo, hi = lower.copy(), upper.copy()
    alive = np.zeros(len(pieces), dtype=bool)
    for i, piece in enumerate(pieces):
        hull = None if piece is None else propagated_hull(piece)
        if hull is None:
            continue
        new_lo, new_hi = np.maximum(lo[i, :keep], hull[0]), np.minimum(hi[i, :keep], hull[1])
        if np.any(new_lo > new_hi):
            continue
        lo[i, :keep], hi[i, :keep] = new_lo, new_hi
        alive[i] = True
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


def lifted_pre(
    graph: GraphMap,
    goal: ConstrainedZonotope,
    lower: FloatArray,
    upper: FloatArray,
    n_states: int,
    n_inputs: int,
    settings: LiftedSettings,
) -> tuple[ConstrainedZonotope, ...]:
    """Pieces whose union contains ``{x ∈ S : ∃u ∈ U, ∃d ∈ D, f(x, u, d) ∈ goal}`` for the
    box ``S × U × D = [lower, upper]`` (vectors of length N), see the module docstring.

    Algorithm: per round, one enclosure call for every box; each box's pre-image in
    ``(x, u)`` contracts the box (dropped when proven empty); then the boxes with the
    largest weighted remainder are bisected along their widest coordinate of ``z`` until
    ``settings.boxes``. The last round's pre-images, projected on ``x``, are the pieces.
    Cost: ``settings.rounds`` enclosure calls and one propagation sweep per box and round.
    """
    keep = n_states + n_inputs
    lo, hi = lower[None, :].copy(), upper[None, :].copy()
    weights = np.maximum(np.sum(np.abs(goal.generators), axis=1), 1e-9)
    for _ in range(settings.rounds):
        line = linearise(graph(lo, hi), lo, hi)
        pieces = [graph_preimage(line, i, goal, keep) for i in range(len(lo))]
        lo, hi, alive = _contract(pieces, lo, hi, keep)
        if not np.any(alive):
            return ()
        lo, hi = lo[alive], hi[alive]
        room = settings.boxes - len(lo)
        if room <= 0:
            continue
        line = linearise(graph(lo, hi), lo, hi)
        score, axes = _scores(line, weights)
        chosen = np.zeros(len(lo), dtype=bool)
        chosen[np.argsort(-score)[:room]] = True
        lo, hi = _bisect(lo, hi, chosen, axes)
    line = linearise(graph(lo, hi), lo, hi)
    out = []
    for i in range(len(lo)):
        piece = graph_preimage(line, i, goal, n_states)
        if propagated_hull(piece) is not None:
            out.append(piece)
    return tuple(out)
