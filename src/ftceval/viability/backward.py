"""The backward reachable set ``Pre(K) = {x : ∃u ∈ U, A(rho) x + B(rho) u + Bd(rho) d ∈ K}``
over one step (paper, Eq. (4)/(5), Definition 2.3 with t = 1).

A :class:`BackwardOperator` is built once per system and scheduling semantics and applied
to zonotopes. Four regimes:

- **LTI** (one frozen grid point, no state in the matrices):
  ``[A^-1] (K (+) (-B) U (+) (-Bd) D (+) box(p))`` with ``[A^-1]`` a guaranteed interval
  inverse of the float ``A``, and ``box(p)`` the pad of
  :meth:`BackwardOperator._goal_pad` (design §3): the
  float ``A, B, Bd`` are not the exact discrete matrices (Euler's ``I + T A``, ``expm``
  round; design §2), and the set operations round.
- **exogenous rho over cells** (varying semantics): per grid cell, interval matrices that
  enclose the backward matrices for every rho in the cell
  (:meth:`ftceval.model.LPVModel.backward_enclosures`). The result is the Eq. (5) zonotope
  over the hull of all cells, intersected with the box hull of the per-cell zonotopes:
  both contain ``Pre(K)`` for every rho in the range, and the box removes most of the
  wrapping that a single interval enclosure over the whole range adds (design §3).
- **quasi-LPV** (states in the matrices): the enclosures are taken over a state box ``S``
  that must contain every state of interest of the pre-image. We start from ``S = X`` and
  contract: ``S <- hull(Pre_S(K)) ∩ X`` while it shrinks (``contraction_rounds``). Each
  round is sound: ``Pre(K) ∩ X ⊆ Pre_S(K)`` whenever ``Pre(K) ∩ X ⊆ S``, and the new box
  keeps that property. Taking ``S`` from ``K`` alone would be unsound (the pre-image is
  not inside ``K``).

- **lifted graph** (design §7; quasi-LPV models, with the model's graph enclosure): the box hull
  of the lifted-graph pre-image (:func:`.lifted.lifted_pre`, pieces over a bisected
  ``X × U × D``) is a sound box around ``Pre(K) ∩ X``. It starts the contraction of the
  quasi-LPV regime (a smaller ``S`` tightens its interval and mean-value enclosures) and
  cuts its result; on constrained zonotopes the cut is exact. Both are over-approximations,
  so their intersection is one.

Disturbances enter through ``Bd`` as a zonotope ``D`` (a point for a fixed value). The
Minkowski sum computes the *exists-d* pre-image, which contains the robust (*for-all-d*)
one: over-approximations stay over-approximations for either reading.

Soundness: every result contains the true ``Pre(K) ∩ X`` (for the LTI regime: up to the
pad, ``Pre(K)`` of the float matrices). The result is reduced to the configured order.

On constrained zonotopes (``settings.sets == "constrained"``, :meth:`BackwardOperator.within`)
the step returns ``Pre(K) ∩ S`` for a viability set ``S``: for LTI systems with any ``A``,
singular included (design §6), exact for the float matrices, and padded by
:meth:`BackwardOperator._goal_pad` so that it contains the exact one; and for the other
regimes the zonotope step above on a zonotope enclosure of ``K`` with the intersection with
``S`` exact.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..boxes import Box
from ..model import BackwardEnclosure, DynamicsModel, EnclosureError, LPVModel, ModelError
from ..model.enclosures import interval_inverse, interval_inverse_bounds
from ..rounding import UNDERFLOW, difference_up, gamma
from ..sets import ConstrainedZonotope, ConstraintReduction, IntervalMatrix, Zonotope
from .combine import smallest
from .horizon import ForwardMatrices, magnitude, step_error
from .lifted import GraphMap, LiftedSettings, lifted_pre
from .settings import ViabilitySettings


@dataclass(frozen=True)
class System:
    """What the viability algorithms need: the model, the boxes X, U, D, and the scheduling.

    ``cells`` are the parameter cells the scheduling ranges over (varying semantics: the grid
    cells; frozen: one degenerate cell, the grid point). Empty for a model without exogenous
    parameters.
    """

    model: LPVModel | DynamicsModel
    states: Box
    inputs: Box
    disturbances: Box
    cells: tuple[Mapping[str, tuple[float, float]], ...] = ()

    @property
    def is_lti(self) -> bool:
        """No state in the matrices, and one frozen grid point or no parameter they read."""
        frozen = len(self.cells) <= 1 and all(
            lo == hi for cell in self.cells for lo, hi in cell.values()
        )
        return not self.model.state_dependent and (frozen or not self.model.scheduling_parameters)

    @property
    def parameter_point(self) -> dict[str, float]:
        """The grid point of a frozen system (the lower corner of the first cell otherwise)."""
        return {k: v[0] for k, v in (self.cells[0].items() if self.cells else ())}

    @property
    def scale(self) -> np.ndarray:
        """Widths of the state box: the unit in which set sizes are compared."""
        return np.asarray(np.maximum(self.states[1] - self.states[0], 1e-12), dtype=np.float64)

    def state_zonotope(self) -> Zonotope:
        return Zonotope.from_bounds(*self.states)

    def input_zonotope(self) -> Zonotope:
        return Zonotope.from_bounds(*self.inputs)

    def disturbance_zonotope(self) -> Zonotope:
        return Zonotope.from_bounds(*self.disturbances)


def _image(enclosure: BackwardEnclosure, k: Zonotope, u: Zonotope, d: Zonotope) -> Zonotope:
    """Eq. (5) with interval matrices: ``[A^-1] K (+) [-A^-1 B] U (+) [-A^-1 Bd] D``."""
    out = (enclosure.a_inv @ k) + (enclosure.neg_a_inv_b @ u)
    if d.dim:
        out = out + (enclosure.neg_a_inv_bd @ d)
    return out


def _hull_matrices(enclosures: Sequence[BackwardEnclosure]) -> BackwardEnclosure:
    first = enclosures[0]
    a_inv, neg_b, neg_bd = first.a_inv, first.neg_a_inv_b, first.neg_a_inv_bd
    for e in enclosures[1:]:
        a_inv, neg_b, neg_bd = (
            a_inv.hull(e.a_inv),
            neg_b.hull(e.neg_a_inv_b),
            neg_bd.hull(e.neg_a_inv_bd),
        )
    return BackwardEnclosure(a_inv, neg_b, neg_bd, all(e.guaranteed for e in enclosures))


def _whole_or_box(
    whole: Zonotope, lower: np.ndarray, upper: np.ndarray, scale: np.ndarray
) -> Zonotope:
    """The smallest (:func:`smallest`) of ``whole``, ``whole`` cut to the box
    ``[lower, upper]`` and that box: a pre-image enclosure when ``whole`` and the box each
    contain the pre-image (the cells' union, design §3). Cost: one strip intersection."""
    candidates = [whole, whole.intersect_bounds(lower, upper), Zonotope.from_bounds(lower, upper)]
    return smallest(candidates, scale)


@dataclass(frozen=True)
class BackwardOperator:
    """``Pre`` for one system; build with :func:`backward_operator`."""

    system: System
    settings: ViabilitySettings
    lti: IntervalMatrix | None = None
    """LTI with a regular ``A``: a guaranteed enclosure of the inverse of the float ``A``."""
    forward: ForwardMatrices | None = None
    cell_enclosures: tuple[BackwardEnclosure, ...] = ()
    guaranteed: bool = True
    notes: tuple[str, ...] = field(default=())
    graphs: tuple[GraphMap, ...] = ()

    def __call__(self, k: Zonotope) -> Zonotope:
        return self.apply(k)

    def within(self, k: ConstrainedZonotope, viable: ConstrainedZonotope) -> ConstraintReduction:
        """``Pre(K) ∩ S`` on constrained zonotopes, reduced to ``settings.constraint_cap``
        and ``settings.generator_cap`` (the reduction report says whether it stayed exact).

        - LTI (design §6): ``[I 0] ((S × U) ∩_[A B] (K ⊕ -Bd D ⊕ box(p)))``, for any ``A``;
          the Minkowski sum with ``-Bd D`` is the *exists-d* pre-image, as in :meth:`apply`,
          and ``box(p)`` (:meth:`_goal_pad`) covers the data error of the float matrices
          and the rounding of the step's products.
        - otherwise: :meth:`apply` on the zonotope enclosure of ``K`` (its rows eliminated,
          Scott 2016 §4.2), which contains ``Pre(K) ∩ X``, intersected exactly with ``S``
          and, for a quasi-LPV model, with the lifted-graph box of ``K`` itself
          (:meth:`lifted_hull`; empty when that proves ``Pre(K) ∩ X`` empty).
        Soundness: contains ``Pre(K) ∩ S``. Cost (LTI): O((r + n)(g + n + m)) to build; the
        result has ``n + r_S`` more rows and ``g_S + m`` more generators than ``K``.
        """
        settings = self.settings
        if self.forward is not None:
            a, b, bd = self.forward
            goal = k
            disturbances = self.system.disturbance_zonotope()
            if self.system.model.n_disturbances:
                goal = k + (-disturbances.linear_map(bd))
            joint = viable.cartesian_product(self.system.input_zonotope())
            goal = goal + _pad_box(self._goal_pad(magnitude(viable.zonotope_part()), goal.center))
            lifted = joint.generalized_intersection(goal, np.hstack([a, b]))
            step = lifted.project(range(self.system.model.n_states))
        else:
            enclosure = k.reduce(max_constraints=0).set.zonotope_part()
            state_dependent = self.system.model.state_dependent
            box = self.lifted_hull(k) if state_dependent else self.system.states
            if box is None:
                step = ConstrainedZonotope.empty(self.system.model.n_states)
            else:
                zonotope = (
                    self._contracted(enclosure, box) if state_dependent else self.apply(enclosure)
                )
                step = ConstrainedZonotope.from_zonotope(zonotope).intersect(viable)
                step = step.intersect_bounds(*box)
        return step.reduce(settings.constraint_cap, settings.generator_cap)

    def lifted_hull(self, k: ConstrainedZonotope) -> Box | None:
        """A box around ``Pre(K) ∩ X`` from the lifted graph (design §7): the hull of the
        pieces of :func:`.lifted.lifted_pre` over ``X × U × D`` (:attr:`.lifted.LiftedPre.hull`,
        its default budget), every parameter cell; ``None`` when every piece is proven
        empty (``Pre(K) ∩ X = ∅``). ``X`` itself (no cut) without graph maps or where the
        model has no guaranteed enclosure (zero-order hold, a box without a finite
        enclosure). Sound: every piece contains its part of the pre-image; the hulls come
        from interval propagation."""
        system = self.system
        if not self.graphs:
            return system.states
        lower = np.concatenate([system.states[0], system.inputs[0], system.disturbances[0]])
        upper = np.concatenate([system.states[1], system.inputs[1], system.disturbances[1]])
        budget = LiftedSettings()
        model = system.model
        try:
            hulls = [
                lifted_pre(graph, k, lower, upper, model.n_states, model.n_inputs, budget).hull
                for graph in self.graphs
            ]
        except (ModelError, EnclosureError):
            return system.states
        boxes = [h for h in hulls if h is not None]
        if not boxes:
            return None
        lo = np.maximum(np.min([b[0] for b in boxes], axis=0), system.states[0])
        hi = np.minimum(np.max([b[1] for b in boxes], axis=0), system.states[1])
        return None if np.any(lo > hi) else Box(lo, hi)

    def apply(self, k: Zonotope) -> Zonotope:
        """``Pre(K)`` (over-approximated, reduced), see the module docstring.

        Raises:
            ModelError: for an LTI system with singular ``A`` (use :meth:`within`).
        """
        u, d = self.system.input_zonotope(), self.system.disturbance_zonotope()
        if self.lti is None and self.forward is not None:
            raise ModelError("A is singular: the zonotope backward step needs A^-1")
        if self.lti is not None and self.forward is not None:
            _, b, bd = self.forward
            goal = k + (-u.linear_map(b))
            if d.dim and self.system.model.n_disturbances:
                goal = goal + (-d.linear_map(bd))
            x_lo, x_hi = self.system.states
            states = np.maximum(np.abs(x_lo), np.abs(x_hi))
            goal = goal + _pad_box(self._goal_pad(states, goal.center))
            out = self.lti @ goal
            # the rounding of mid c, mid G and the wrap (Higham's bound, doubled as above),
            # which also covers [mid -+ rad] missing [lo, hi] by the rounding of mid and rad
            count = 2 * (self.system.model.n_states + 2)
            size = (np.abs(self.lti.mid) + self.lti.rad) @ magnitude(goal)
            rounding = np.nextafter(gamma(count) * size + count * UNDERFLOW, np.inf)
            return (out + _pad_box(rounding)).reduce(self.settings.order, self.settings.reduction)
        if not self.system.model.state_dependent:
            return self._combine(self.cell_enclosures, k, u, d)
        lifted = self.lifted_hull(ConstrainedZonotope.from_zonotope(k))
        if lifted is None:  # Pre(K) ∩ X is empty: any set outside X contains it
            x_lo, x_hi = self.system.states
            return Zonotope.point(x_hi + (x_hi - x_lo) + 1.0)
        return self._contracted(k, lifted)

    def _goal_pad(self, states: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """The pad ``p`` of the LTI goal (design §3): ``x`` (``|x| <= states``) with ``u`` in
        U and ``d`` in D reaches K in the exact step only if ``A x + B u`` lies in the
        computed ``K ⊕ -Bd D ⊕ box(p)`` (``A, B, Bd`` the floats), where

        ``p = E + gamma_K (|A| |x| + |B| |u| + |Bd| |d| + |c|)``.

        Derivation: the exact step is ``A x + B u + Bd d + e`` with ``|e| <= E``
        (:func:`.horizon.step_error`, the matrices' distance from the exact ones times the
        magnitudes); the computed ``-Bd D`` and ``K``'s sum with it differ from the exact
        ones by at most ``gamma_(q+1) (|c_K| + |Bd| (|c_D| + |G_D| 1))`` at any point of the
        set (Higham's ``|fl(M v) - M v| <= gamma_p |M| |v|``, one more rounding for the
        centre's sum), and the generalised intersection's row ``fl([A B] G) xi - G_goal eta
        = fl(c_goal - fl([A B] c))`` differs from the exact one by at most ``gamma_(n+m+1)
        (|[A B]| (|c| + |G| 1) + |c_goal|)``. ``box(p)`` adds the free factors that absorb
        all three; ``K = 2 (n + m + q) + 4`` doubles the inner length for the rounding of
        the bound itself, with an underflow term per product. For the zonotope step
        :meth:`apply` the same pad on ``K ⊕ -B U ⊕ -Bd D`` covers the data error and the
        sums' rounding (the intersection row is not formed there)."""
        system, forward = self.system, self.forward
        assert forward is not None
        model = system.model
        inputs = magnitude(system.input_zonotope())
        disturbances = magnitude(system.disturbance_zonotope()) if model.n_disturbances else None
        count = 2 * (model.n_states + model.n_inputs + model.n_disturbances) + 4
        a, b, bd = forward
        scaled = (gamma(count) * np.abs(a), gamma(count) * np.abs(b), gamma(count) * np.abs(bd))
        rounding = ForwardMatrices(a, b, bd, scaled)
        total = (
            step_error(forward, states, inputs, disturbances)
            + step_error(rounding, states, inputs, disturbances)
            + gamma(count) * np.abs(centre)
        )
        return np.asarray(np.nextafter(total * (1.0 + gamma(4)), np.inf), dtype=np.float64)

    def _combine(
        self,
        enclosures: Sequence[BackwardEnclosure],
        k: Zonotope,
        u: Zonotope,
        d: Zonotope,
    ) -> Zonotope:
        if len(enclosures) == 1:
            return _image(enclosures[0], k, u, d).reduce(
                self.settings.order, self.settings.reduction
            )
        whole = _image(_hull_matrices(enclosures), k, u, d)
        hulls = [_image(e, k, u, d).interval_hull() for e in enclosures]
        w_lo, w_hi = whole.interval_hull()
        lower = np.maximum(np.min([h[0] for h in hulls], axis=0), w_lo)
        upper = np.minimum(np.max([h[1] for h in hulls], axis=0), w_hi)
        return _whole_or_box(whole, lower, upper, self.system.scale).reduce(
            self.settings.order, self.settings.reduction
        )

    @functools.cached_property
    def _input_pieces(self) -> list[Box]:
        """:func:`_input_pieces` of the system (the same for every step)."""
        return _input_pieces(self.system.model, self.system.inputs, self.settings.input_pieces)

    def _mean_value(self, k: Zonotope, box: Box) -> Zonotope | None:
        """Pre-image by the mean-value form, input box split into pieces.

        For ``x`` in the box ``S`` and ``x̄`` its centre, ``f(x, u, d) = f(x̄, u, d) +
        J (x - x̄)`` with ``J`` in the interval Jacobian over ``S``, the input piece and D.
        So ``f(x, u, d) ∈ K`` gives ``x ∈ x̄ + [J]^-1 (K (+) -f(x̄, U_i, D))``. Splitting the
        inputs whose ``B`` column depends on the state keeps ``[J]`` narrow (the bilinear
        ``Ts ω e_y`` of the robot). The union over pieces is enclosed by its box hull and by
        the same formula with the hull of the inverses; the pieces' images are needed only
        for that box hull, which :func:`_image_hulls` computes for all of them at once.
        ``None`` if some ``[J]`` may be singular or the model has no interval form
        (zero-order hold): the caller falls back to interval matrices (or samples).
        """
        model = self.system.model
        centre: np.ndarray = (box[0] + box[1]) / 2
        d_lo, d_hi = self.system.disturbances
        pieces = self._input_pieces
        n = model.n_states
        lower, upper = _stacked_boxes(box, pieces, self.system.disturbances)
        whole_u = Box(self.system.inputs[0], self.system.inputs[1])
        hulls, inverses, points = [], [], []
        cells = list(self.system.cells) or [{}]
        for cell in cells:
            try:  # df/dx over the state box and each input piece, all pieces in one call
                jacobian_lo, jacobian_hi = model.step_map.jacobian_enclosure(lower, upper, cell)
                nominal = _nominals(model, centre, [*pieces, whole_u], Box(d_lo, d_hi), cell)
                # one vectorised inverse for every piece
                inverse = interval_inverse_bounds(jacobian_lo[:, :, :n], jacobian_hi[:, :, :n])
            except (ModelError, EnclosureError):  # e.g. zero-order hold: no interval form
                return None
            points.append(nominal.zonotope(len(pieces)))
            if len(pieces) == 1 and len(cells) == 1:
                j_inv = IntervalMatrix(inverse[0][0], inverse[1][0])
                return (j_inv @ (k + (-points[0]))) + centre
            hulls.append(_image_hulls(inverse, k, nominal, centre))
            inverses.append(inverse)
        lower = np.min([h[0] for h in hulls], axis=(0, 1))
        upper = np.max([h[1] for h in hulls], axis=(0, 1))
        hull_inverse = IntervalMatrix(
            np.min([i[0] for i in inverses], axis=(0, 1)),
            np.max([i[1] for i in inverses], axis=(0, 1)),
        )
        # the nominal step at the centre must cover every cell too: hull of the cells' boxes
        nominal_lo = np.min([z.interval_hull()[0] for z in points], axis=0)
        nominal_hi = np.max([z.interval_hull()[1] for z in points], axis=0)
        whole_nominal = (
            points[0] if len(points) == 1 else Zonotope.from_bounds(nominal_lo, nominal_hi)
        )
        whole = (hull_inverse @ (k + (-whole_nominal))) + centre
        return _whole_or_box(whole, lower, upper, self.system.scale)

    def _contracted(self, k: Zonotope, box: Box) -> Zonotope:
        """The quasi-LPV regime from the state box ``box ⊇ Pre(K) ∩ X`` (module
        docstring), contracted while it shrinks; the result is cut to the last box (both
        contain ``Pre(K) ∩ X``)."""
        model, x_lo, x_hi = self.system.model, *self.system.states
        u, d = self.system.input_zonotope(), self.system.disturbance_zonotope()
        cells = list(self.system.cells) or None
        result = None
        for _ in range(max(1, self.settings.contraction_rounds)):
            candidates = []
            if isinstance(model, LPVModel):  # Eq. (5) with interval matrices needs A, B, Bd
                candidates.append(self._combine(model.backward_enclosures(box, cells), k, u, d))
            mean_value = self._mean_value(k, box)
            if mean_value is not None:
                candidates.append(mean_value.reduce(self.settings.order, self.settings.reduction))
            if not candidates:  # no enclosure at all: the box itself contains Pre(K) ∩ X
                candidates.append(Zonotope.from_bounds(*box))
            result = smallest(candidates, self.system.scale)
            h_lo, h_hi = result.interval_hull()
            new_lo, new_hi = np.maximum(h_lo, box[0]), np.minimum(h_hi, box[1])
            if np.any(new_lo > new_hi):
                break  # Pre(K) misses X: the caller's intersection proves emptiness
            width = np.maximum(box[1] - box[0], 1e-300)
            shrink = float(np.max(1 - (new_hi - new_lo) / width))
            box = Box(new_lo, new_hi)
            if shrink < 0.01:
                break
        assert result is not None
        if np.all(box[0] <= box[1]) and (np.any(box[0] > x_lo) or np.any(box[1] < x_hi)):
            result = smallest(
                [result, result.intersect_bounds(*box), Zonotope.from_bounds(*box)],
                self.system.scale,
            )
        return result


@dataclass(frozen=True)
class _Nominals:
    """Zonotopes ``<centres[i], generators[i][:, keep[i]]>`` (stacked: (count, n),
    (count, n, g), (count, g)); the columns not kept are zero (a side of zero width)."""

    centres: np.ndarray
    generators: np.ndarray
    keep: np.ndarray

    def zonotope(self, index: int) -> Zonotope:
        return Zonotope(self.centres[index], self.generators[index][:, self.keep[index]])


def _nominals(
    model: LPVModel | DynamicsModel,
    x: np.ndarray,
    inputs: Sequence[Box],
    disturbances: Box,
    cell: Mapping[str, tuple[float, float]],
) -> _Nominals:
    """Zonotopes containing ``{f(x, u, d) : u in U_i, d in D}`` for the fixed state ``x``, one
    per input box: the graph enclosure over ``{x} × U_i × D`` (design §7), whose state
    columns multiply 0, so ``value ⊕ [J_u](U_i − û) ⊕ [J_d](D − d̂)``; the interval matrix
    acts on the box ``U_i − û`` as in Eq. (5) (mid part exact, radius part a box)."""
    n = model.n_states
    lower, upper = _stacked_boxes(Box(x, x), inputs, disturbances)
    graph = model.graph_enclosure(lower, upper, cell)
    value_centre = (graph.value_lo + graph.value_hi) / 2.0
    value_radius = (graph.value_hi - graph.value_lo) / 2.0
    value = _diagonal(value_radius)
    if lower.shape[1] == n:
        return _Nominals(value_centre, value, value_radius > 0)
    # z - ẑ rounded outward: the box <rest_centre, diag(rest_radius)>
    rest_lo = np.nextafter(lower[:, n:] - graph.centre[:, n:], -np.inf)
    rest_hi = np.nextafter(upper[:, n:] - graph.centre[:, n:], np.inf)
    rest_centre, rest_radius = (rest_lo + rest_hi) / 2.0, (rest_hi - rest_lo) / 2.0
    j_lo, j_hi = graph.jacobian_lo[:, :, n:], graph.jacobian_hi[:, :, n:]
    mid, rad = (j_lo + j_hi) / 2.0, (j_hi - j_lo) / 2.0
    wrap = np.einsum("kij,kj->ki", rad, np.abs(rest_centre) + rest_radius)
    centres = value_centre + np.einsum("kij,kj->ki", mid, rest_centre)
    generators = np.concatenate([value, mid * rest_radius[:, None, :], _diagonal(wrap)], axis=2)
    keep = np.concatenate([value_radius > 0, rest_radius > 0, wrap > 0], axis=1)
    return _Nominals(centres, generators, keep)


def _stacked_boxes(
    states: Box, inputs: Sequence[Box], disturbances: Box
) -> tuple[np.ndarray, np.ndarray]:
    """The boxes ``states × inputs[i] × disturbances`` of ``z = (x, u, d)``, stacked:
    (len(inputs), n+m+p) lower and upper bounds (``inputs`` not empty)."""
    count = len(inputs)

    def side(k: int) -> np.ndarray:
        x, d = (np.asarray(box[k], dtype=np.float64) for box in (states, disturbances))
        u = np.array([piece[k] for piece in inputs], dtype=np.float64).reshape(count, -1)
        return np.hstack(
            [np.broadcast_to(x, (count, x.size)), u, np.broadcast_to(d, (count, d.size))]
        )

    return side(0), side(1)


def _diagonal(vectors: np.ndarray) -> np.ndarray:
    """``diag(v)`` of every row ``v`` of ``vectors`` (count, n) -> (count, n, n)."""
    count, n = vectors.shape
    out = np.zeros((count, n, n))
    out[:, np.arange(n), np.arange(n)] = vectors
    return out


def _image_hulls(
    inverse: tuple[np.ndarray, np.ndarray], k: Zonotope, nominal: _Nominals, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Interval hulls (count, n) of ``[J_i]^-1 (K ⊕ -N_i) + x̄`` for every piece ``i`` (the
    interval matrix acting as in Eq. (5): ``mid c ± (|mid G| 1 + rad (|c| + |G| 1))``,
    with ``c``, ``G`` the centre and generators of ``K ⊕ -N_i``); the inverses and
    nominals of the pieces are stacked, the last nominal (all of U) is not used."""
    lo, hi = inverse
    mid, rad = (lo + hi) / 2.0, (hi - lo) / 2.0
    count = mid.shape[0]
    offset = k.center - nominal.centres[:count]
    spread_k = np.sum(np.abs(mid @ k.generators), axis=2)
    spread_n = np.sum(np.abs(mid @ nominal.generators[:count]), axis=2)
    size = np.sum(np.abs(k.generators), axis=1) + np.sum(np.abs(nominal.generators[:count]), axis=2)
    wrap = np.einsum("kij,kj->ki", rad, np.abs(offset) + size)
    image = np.einsum("kij,kj->ki", mid, offset) + centre
    radius = spread_k + spread_n + wrap
    return image - radius, image + radius


def _input_pieces(model: LPVModel | DynamicsModel, inputs: Box, pieces: int) -> list[Box]:
    """Split the inputs on which the step's input slope varies (``B`` column depending on the
    state, or ``f`` not affine in the input) into ``pieces`` intervals."""
    lo, hi = inputs
    n = model.n_states
    constant = model.structure.constant
    split = [
        i for i in range(model.n_inputs) if hi[i] > lo[i] and not bool(np.all(constant[:, n + i]))
    ]
    if not split:
        return [Box(lo, hi)]
    per_input = max(1, round(pieces ** (1 / len(split))))
    edges = {i: np.linspace(lo[i], hi[i], per_input + 1) for i in split}
    out = []
    for combo in itertools.product(range(per_input), repeat=len(split)):
        p_lo, p_hi = lo.copy(), hi.copy()
        for i, k in zip(split, combo, strict=True):
            p_lo[i], p_hi[i] = edges[i][k], edges[i][k + 1]
        out.append(Box(p_lo, p_hi))
    return out


def backward_operator(system: System, settings: ViabilitySettings) -> BackwardOperator:
    """Prepare ``Pre`` for ``system``: exact LTI matrices, or cached cell enclosures.

    For LTI systems the forward matrices ``A, B, Bd`` are kept for the constrained-zonotope
    step; the inverse is needed only by the zonotope step, so a singular ``A`` is accepted
    with ``settings.sets == "constrained"``.

    Raises:
        numpy.linalg.LinAlgError: (a ``ValueError``) for an LTI system whose ``A`` is
            singular (:func:`_singular`: exactly, on its float entries, or for LAPACK)
            unless ``settings.sets == "constrained"``; ``np.linalg.inv`` alone returns a
            meaningless inverse for some exactly singular matrices.
    """
    model = system.model
    if system.is_lti:
        forward = forward_matrices(system)
        a = forward.a
        guaranteed = forward.radii is not None
        notes = () if guaranteed else (_UNBOUNDED_MATRICES,)
        try:
            if _singular(a):
                raise np.linalg.LinAlgError("exactly singular")
            inverse = interval_inverse(IntervalMatrix(a, a))
        except (np.linalg.LinAlgError, ModelError) as error:
            if settings.sets != "constrained":
                raise np.linalg.LinAlgError(
                    f"A is singular ({error}): the zonotope backward step needs a "
                    "guaranteed A^-1 (A too ill-conditioned for one counts as singular); "
                    "constrained zonotopes (analysis.sets: constrained) take a singular A"
                ) from error
            return BackwardOperator(
                system, settings, forward=forward, guaranteed=guaranteed, notes=notes
            )
        return BackwardOperator(
            system, settings, lti=inverse, forward=forward, guaranteed=guaranteed, notes=notes
        )
    if model.state_dependent:
        guaranteed = True  # graph enclosures are guaranteed (they raise where they cannot be)
        if isinstance(model, LPVModel):
            probe = model.backward_enclosures(system.states, list(system.cells) or None)
            guaranteed = all(e.guaranteed for e in probe)
        return BackwardOperator(
            system,
            settings,
            guaranteed=guaranteed,
            notes=_notes(guaranteed),
            graphs=_graphs(system),
        )
    enclosures = tuple(model.backward_enclosures(None, list(system.cells) or None))
    guaranteed = all(e.guaranteed for e in enclosures)
    return BackwardOperator(
        system,
        settings,
        cell_enclosures=enclosures,
        guaranteed=guaranteed,
        notes=_notes(guaranteed),
    )


_UNBOUNDED_MATRICES = (
    "the discrete matrices have no guaranteed enclosure (an entry without a finite interval "
    "value): not_tolerant is proven for their floating-point values only"
)


def forward_matrices(system: System) -> ForwardMatrices:
    """The float discrete ``A, B, Bd`` of an LTI system at its grid point, with bounds of
    ``|M_exact - M|`` from the guaranteed enclosures
    :meth:`~ftceval.model.LPVModel.matrix_intervals` (design §2): ``max(hi - M, M - lo)``
    rounded up. ``radii`` is ``None`` where the model has no finite enclosure."""
    model, point = system.model, system.parameter_point
    a_f, b_f, bd_f = (m[0] for m in model.discrete_matrices(point))
    floats = (a_f, b_f, bd_f)
    try:
        enclosed = model.matrix_intervals(point)
    except (EnclosureError, ModelError):
        return ForwardMatrices(*floats)
    a, b, bd = (
        np.maximum(difference_up(e.hi, m), difference_up(m, e.lo))
        for e, m in zip(enclosed, floats, strict=True)
    )
    finite = all(np.all(np.isfinite(r)) for r in (a, b, bd))
    return ForwardMatrices(*floats, radii=(a, b, bd) if finite else None)


def _pad_box(pad: np.ndarray) -> Zonotope:
    """``box(pad)`` centred at 0: one generator per nonzero entry."""
    return Zonotope(np.zeros(pad.size), np.diag(pad)[:, pad > 0])


def _singular(a: np.ndarray) -> bool:
    """Whether the square ``a`` is singular in exact arithmetic on its float entries.

    A float inverse ``M`` proves most matrices regular: ``||I - M A||_inf < 1`` makes ``M A``
    and so ``A`` invertible, and the product's rounding is bounded by Higham's
    ``gamma_n |M| |A|`` (doubled, with the underflow of as many products, for the rounding
    of the bound itself). Only where that fails (singular or ill-conditioned), Gaussian
    elimination in rational arithmetic decides (cost O(n^3) operations on fractions). A
    non-finite entry is not singular here (the inverse reports it)."""
    n = a.shape[0]
    if not np.all(np.isfinite(a)):
        return False
    with np.errstate(all="ignore"):
        try:
            m = np.linalg.inv(a)
        except np.linalg.LinAlgError:
            m = np.full_like(a, np.nan)
        residual = np.abs(np.eye(n) - m @ a) + 2 * gamma(n + 1) * (np.abs(m) @ np.abs(a))
        contraction = float(np.max(residual.sum(axis=1))) * (1 + 2 * gamma(n)) + n * UNDERFLOW
    if contraction < 1.0:
        return False
    rows = [[Fraction(float(v)) for v in row] for row in a]
    for column in range(len(rows)):
        pivot = next((r for r in range(column, len(rows)) if rows[r][column] != 0), None)
        if pivot is None:
            return True
        rows[column], rows[pivot] = rows[pivot], rows[column]
        head = rows[column]
        for r in range(column + 1, len(rows)):
            factor = rows[r][column] / head[column]
            rows[r] = [x - factor * y for x, y in zip(rows[r], head, strict=True)]
    return False


def _graphs(system: System) -> tuple[GraphMap, ...]:
    """The model's graph enclosure (design §7), one map per parameter cell."""
    enclose = system.model.graph_enclosure
    return tuple(functools.partial(enclose, cell=cell) for cell in (list(system.cells) or [{}]))


def _notes(guaranteed: bool) -> tuple[str, ...]:
    if guaranteed:
        return ()
    return (
        "some backward-step enclosures come from grid samples, not interval evaluation: "
        "they bound the samples only, so not_tolerant is proven for the sampled scheduling "
        "values, not between them",
    )
