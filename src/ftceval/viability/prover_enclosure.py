"""Batched forward enclosures of one plant step ``x_{k+1} = f(x_k, u_k, d_k; rho)`` over
boxes of input sequences (design §8), the inner loop of :mod:`.prover`. Both model forms
(the A/B/Bd matrices of Eq. (1) and ``model.dynamics``) go through their
:class:`~ftceval.model.plant.StepMap` and its graph enclosure ``f(z) ∈ [f(ẑ)] + [J](z − ẑ)``
(design §7.1), so there is one implementation.

For a batch of input-sequence boxes ``V_b = [lo_b, hi_b]`` (each ``steps * m`` coordinates)
and one initial point ``x0``, every step computes two guaranteed enclosures of the reachable
states and keeps their intersection:

- **one step** mean value over the box ``Z_k = hull(X_k, x̂_k) × U_k × D``:
  ``[f(c_k)] + [J_k](Z_k − c_k)``, ``c_k`` its centre;
- **mean value over the whole sequence** (a centred form, first order in the box width):
  ``x_k ∈ x̂_k + [S_k] (u - û) + [r_k]`` with ``û`` the box centre, ``[S_k]`` enclosing
  ``dx_k/du`` over the box and ``[r_k]`` the rest (rounding, ``d``, ``rho``). By the mean
  value theorem row by row, with ``[J_k] = [J_x, J_u, J_d]`` the interval slope of ``f``
  over ``Z_k`` (which holds both ``(x_k, u_k, d_k)`` and ``(x̂_k, û_k, d̂)``):

      S_{k+1} = [J_x] S_k + [J_u] E_k,
      r_{k+1} = ([F_k] - x̂_{k+1}) + [J_x] r_k + [J_d] (D - d̂),

  where ``[F_k] ∋ f(x̂_k, û_k, d̂, rho)`` for every ``rho`` of the range and ``x̂_{k+1}`` its
  midpoint. The representation is linear in ``u - û``, so the prover can also *contract*
  boxes with it (interval Gauss-Seidel on ``[S_k] δ ∈ C_k - x̂_k - [r_k]``).

Exogenous parameters are free at every step in the hull of the system's cells (varying
semantics: *exists rho*; frozen: the one degenerate cell), cut into pieces by the step map.
Disturbances are free in D at every step (*exists d*). Trajectories are only followed while
they stay in the step's constraint box ``C_k`` (X before the horizon, the target at it):
each enclosure is intersected with ``C_k`` before it is used for the Jacobians of the next
step, which is sound for the question asked (trajectories that leave ``C_k`` do not count).

Soundness: ``[f(ẑ)]`` and ``[J]`` are the step map's guaranteed enclosures
(:class:`~ftceval.model.interval.Interval` arithmetic, outward rounding, library functions
widened by ``LIBRARY_ULPS``). The products and sums of the propagation work on raw
``(lo, hi)`` pairs (:class:`Bounds`) instead of :class:`Interval` objects, whose validation
on every construction dominated the run time; each dot product is rounded outward once
with Higham's bound ``|fl(x'y) - x'y| <= gamma_K |x|'|y|`` (Higham 2002, Eq. (3.5)), valid
for any summation order (numpy's pairwise sums included), plus an underflow term.

Cost per batch of ``B`` boxes: ``steps`` × (one graph enclosure of ``2B`` boxes, plus
``O(B n^2 steps m)`` array work for ``[S_k]``).
"""

from __future__ import annotations

import ast
import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..model import EnclosureError, ModelError, StepMap
from ..model.expressions import CONSTANTS, FUNCTIONS, ExpressionError
from ..model.interval import Interval
from ..rounding import UNDERFLOW, gamma
from .backward import System

Cell = Mapping[str, tuple[float, float]]


# ------------------------------------------------------------------ raw interval pairs
def down(x: np.ndarray) -> np.ndarray:
    """The next float towards -inf (covers the rounding of one operation)."""
    return np.asarray(np.nextafter(x, -np.inf), dtype=np.float64)


def up(x: np.ndarray) -> np.ndarray:
    """The next float towards +inf."""
    return np.asarray(np.nextafter(x, np.inf), dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Bounds:
    """Elementwise intervals ``[lo, hi]`` as raw arrays (no validation: results of the
    guaranteed operations below only; :func:`enclose` checks for NaN once per step)."""

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def point(cls, x: np.ndarray) -> Bounds:
        return cls(x, x)

    def __add__(self, other: Bounds) -> Bounds:
        return Bounds(down(self.lo + other.lo), up(self.hi + other.hi))

    def __sub__(self, other: Bounds) -> Bounds:
        return Bounds(down(self.lo - other.hi), up(self.hi - other.lo))

    def take(self, rows: np.ndarray | slice) -> Bounds:
        return Bounds(self.lo[rows], self.hi[rows])

    def hull(self, other: Bounds) -> Bounds:
        return Bounds(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    @property
    def magnitude(self) -> np.ndarray:
        return np.asarray(np.maximum(np.abs(self.lo), np.abs(self.hi)), dtype=np.float64)


def product_bounds(a: Bounds, b: Bounds) -> tuple[np.ndarray, np.ndarray]:
    """Elementwise float ``min``/``max`` of the four endpoint products (broadcast), *not yet
    rounded*: callers add the rounding (one ulp, or the dot-product bound)."""
    p1, p2, p3, p4 = a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi
    return (
        np.minimum(np.minimum(p1, p2), np.minimum(p3, p4)),
        np.maximum(np.maximum(p1, p2), np.maximum(p3, p4)),
    )


def multiply(a: Bounds, b: Bounds) -> Bounds:
    """Elementwise guaranteed product (rounding to nearest is monotone, so the min of the
    rounded products is the rounded min: one ulp covers it)."""
    lo, hi = product_bounds(a, b)
    return Bounds(down(lo), up(hi))


def dot(a: Bounds, b: Bounds, axis: int = -1) -> Bounds:
    """Guaranteed ``sum_axis a * b`` (broadcast): float products and sums, widened by
    ``gamma_{K+2} sum |.|`` (Higham's dot-product bound with a margin for computing the
    bound itself) plus ``K`` underflow errors, then one ulp."""
    lo, hi = product_bounds(a, b)
    count = lo.shape[axis]
    bound = gamma(count + 2)
    slack = count * UNDERFLOW
    low = np.sum(lo, axis=axis) - (bound * np.sum(np.abs(lo), axis=axis) + slack)
    high = np.sum(hi, axis=axis) + (bound * np.sum(np.abs(hi), axis=axis) + slack)
    return Bounds(down(low), up(high))


def matvec(matrix: Bounds, vector: Bounds) -> Bounds:
    """Batched ``(..., n, k) @ (..., k)``."""
    return dot(matrix, Bounds(vector.lo[..., None, :], vector.hi[..., None, :]))


def matmul(left: Bounds, right: Bounds) -> Bounds:
    """Batched ``(..., n, k) @ (..., k, p)``."""
    a = Bounds(left.lo[..., :, :, None], left.hi[..., :, :, None])
    b = Bounds(right.lo[..., None, :, :], right.hi[..., None, :, :])
    return dot(a, b, axis=-2)


def divide(a: Bounds, b: Bounds) -> Bounds:
    """Elementwise guaranteed ``a / b`` for ``b`` not containing 0."""
    q = (a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi)
    lo = np.minimum(np.minimum(q[0], q[1]), np.minimum(q[2], q[3]))
    hi = np.maximum(np.maximum(q[0], q[1]), np.maximum(q[2], q[3]))
    return Bounds(down(lo), up(hi))


# ------------------------------------------------------------------ the step over boxes
def _cell_hull(cells: Sequence[Cell]) -> dict[str, tuple[float, float]]:
    """The box hull of the parameter cells (they tile the scheduling range, design §2):
    the step map cuts it into its own pieces (``PARAMETER_PIECES``)."""
    names = {name for cell in cells for name in cell}
    return {
        name: (
            min(float(c[name][0]) for c in cells if name in c),
            max(float(c[name][1]) for c in cells if name in c),
        )
        for name in sorted(names)
    }


@dataclass(frozen=True, eq=False)
class ForwardModel:
    """The discrete step of a :class:`System`, either model form, through its
    :class:`~ftceval.model.plant.StepMap` (design §7.1): graph enclosures
    ``f(z) ∈ [f(ẑ)] + [J](z − ẑ)`` over batches of boxes of ``z = (x, u, d)``, every
    parameter of the scheduling range (the hull of the system's cells: *exists rho*).

    ``step`` is a private copy of the model's step map: the prover's boxes never repeat, so
    its enclosures are kept out of the model's shared cache (they are dropped with this
    object).
    """

    step: StepMap
    n_states: int
    n_inputs: int
    cell: Mapping[str, tuple[float, float]]
    disturbance: Bounds
    disturbance_centre: np.ndarray

    @classmethod
    def of(cls, system: System) -> ForwardModel:
        """Prepare ``system``.

        Raises:
            ModelError: for a zero-order-hold model (no expression form of its step), or a
                step without symbolic derivatives.
        """
        model = system.model
        step = dataclasses.replace(model.step_map)
        try:
            step.jacobian  # noqa: B018  (derived once, here, so that failures are located)
        except ExpressionError as error:
            raise ModelError(f"the prover needs the step's derivatives: {error}") from error
        d_lo, d_hi = (np.asarray(v, dtype=np.float64) for v in system.disturbances)
        return cls(
            step,
            model.n_states,
            model.n_inputs,
            _cell_hull(tuple(system.cells)),
            Bounds(d_lo, d_hi),
            (d_lo + d_hi) / 2,
        )

    def linearise(
        self, box: Bounds, x_hat: np.ndarray, inputs: Bounds, u_hat: np.ndarray
    ) -> Linearisation:
        """One step over the boxes ``box × inputs × D`` (B rows) and at the reference points
        ``(x_hat, u_hat, d̂)``, from one graph enclosure of the 2B stacked rows (the box
        must contain ``x_hat``: the slope ``[J]`` then covers the segment between them).

        Raises:
            EnclosureError: where some box has no finite enclosure.
        """
        count = box.lo.shape[0]
        d_lo = np.broadcast_to(self.disturbance.lo, (count, self.disturbance.lo.shape[0]))
        d_hi = np.broadcast_to(self.disturbance.hi, d_lo.shape)
        d_hat = np.broadcast_to(self.disturbance_centre, d_lo.shape)
        reference = np.concatenate([x_hat, u_hat, d_hat], axis=1)
        z = Bounds(
            np.concatenate([box.lo, inputs.lo, d_lo], axis=1),
            np.concatenate([box.hi, inputs.hi, d_hi], axis=1),
        )
        graph = self.step.graph_enclosure(
            np.concatenate([z.lo, reference]), np.concatenate([z.hi, reference]), self.cell
        )
        top, bottom = slice(0, count), slice(count, 2 * count)
        jacobian = Bounds(graph.jacobian_lo[top], graph.jacobian_hi[top])
        centre = graph.centre[top]
        offset = Bounds(down(z.lo - centre), up(z.hi - centre))
        value = Bounds(graph.value_lo[top], graph.value_hi[top])
        one_step = value + matvec(jacobian, offset)
        return Linearisation(
            one_step,
            Bounds(graph.value_lo[bottom], graph.value_hi[bottom]),
            jacobian,
            centre,
            value,
        )


@dataclass(frozen=True)
class Linearisation:
    """One step over B boxes: ``one_step`` (B, n) the mean-value enclosure of ``f`` over each
    box; ``at_reference`` (B, n) an enclosure of ``f`` at the reference point; ``jacobian``
    (B, n, n+m+p) the interval slope ``[df/dz]`` over the box; ``centre`` (B, n+m+p) the
    box's centre ``c`` and ``value`` (B, n) an enclosure of ``f(c)``: ``f(z) ∈ value +
    jacobian (z - c)`` for every ``z`` of the box."""

    one_step: Bounds
    at_reference: Bounds
    jacobian: Bounds
    centre: np.ndarray
    value: Bounds


# ------------------------------------------------------------------ one batch of boxes
@dataclass(frozen=True)
class Enclosures:
    """Forward enclosures of a batch of ``B`` input-sequence boxes over ``steps`` steps.

    ``alive[b]``: box ``b`` may hold a sequence whose trajectory stays in every ``C_k``
    (False: proven that none does). For the boxes still alive, per step ``k = 1..steps``
    (index ``k - 1``): the reference ``x_hat`` (B, steps, n), the sensitivity ``s`` (B, steps,
    n, P) and rest ``r`` (B, steps, n) of the mean-value form, and ``inside`` (B, steps, n):
    the enclosure of coordinate i at step k lies inside ``C_k`` (that row decides nothing);
    ``boxes`` (B, steps, n): the enclosure itself (one-step ∩ sequence mean value, before
    ``C_k``). ``steps_graph``: the one-step graph enclosures the steps were built from
    (:class:`StepGraphs`, index k for the step from ``x_k`` to ``x_{k+1}``).
    """

    alive: np.ndarray
    x_hat: np.ndarray
    s: Bounds
    r: Bounds
    inside: np.ndarray
    boxes: Bounds
    steps_graph: StepGraphs


@dataclass(frozen=True)
class StepGraphs:
    """Per box and step ``k = 0..steps-1`` the graph enclosure of the step from ``x_k``:
    ``domain`` (B, steps, n) a box holding ``x_k`` of every admissible trajectory, ``centre``
    (B, steps, n+m+p) the centre ``c`` of ``domain × U_k × D``, ``value`` (B, steps, n) an
    enclosure of ``f(c)`` and ``slope`` (B, steps, n, n+m+p) of ``df/dz`` over that box:
    ``x_{k+1} ∈ value + slope (z_k - c)`` (design §7.1; the joint LP of :mod:`.prover_lp`
    reads it)."""

    domain: Bounds
    centre: np.ndarray
    value: Bounds
    slope: Bounds


def _stack(*parts: Bounds) -> Bounds:
    return Bounds(
        np.concatenate([p.lo for p in parts], axis=-1),
        np.concatenate([p.hi for p in parts], axis=-1),
    )


def enclose(
    forward: ForwardModel,
    x0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
) -> Enclosures:
    """Propagate the batch ``[lo, hi]`` (B, steps*m) from ``x0`` (module docstring).

    ``limits`` (steps, n) or per box (B, steps, n) each: the constraint box ``C_k`` of
    step ``k = 1..steps``.

    Raises:
        EnclosureError: when the step has no finite enclosure over some box of the batch
            (the caller splits the batch).
    """
    n, m = forward.n_states, forward.n_inputs
    count, width = lo.shape
    steps = limits[0].shape[-2]
    lim_lo = np.broadcast_to(limits[0], (count, steps, n))
    lim_hi = np.broadcast_to(limits[1], (count, steps, n))
    centre = (lo + hi) / 2
    delta = Bounds(down(lo - centre), up(hi - centre))
    d_offset = forward.disturbance - Bounds.point(forward.disturbance_centre)

    alive = np.ones(count, dtype=bool)
    x_hat_all = np.zeros((count, steps, n))
    inside = np.zeros((count, steps, n), dtype=bool)
    boxes = Bounds(np.zeros((count, steps, n)), np.zeros((count, steps, n)))
    s_all = Bounds(np.zeros((count, steps, n, width)), np.zeros((count, steps, n, width)))
    r_all = Bounds(np.zeros((count, steps, n)), np.zeros((count, steps, n)))

    q = n + m + forward.disturbance.lo.shape[0]
    graphs = StepGraphs(
        Bounds(np.zeros((count, steps, n)), np.zeros((count, steps, n))),
        np.zeros((count, steps, q)),
        Bounds(np.zeros((count, steps, n)), np.zeros((count, steps, n))),
        Bounds(np.zeros((count, steps, n, q)), np.zeros((count, steps, n, q))),
    )
    rows = np.arange(count)
    x_hat = np.broadcast_to(np.asarray(x0, dtype=np.float64), (count, n)).copy()
    box = Bounds.point(x_hat)
    s = Bounds(np.zeros((count, n, width)), np.zeros((count, n, width)))
    r = Bounds(np.zeros((count, n)), np.zeros((count, n)))
    for k in range(steps):
        cols = slice(k * m, (k + 1) * m)
        u = Bounds(lo[rows, cols], hi[rows, cols])
        domain = box.hull(Bounds.point(x_hat))
        step = forward.linearise(domain, x_hat, u, centre[rows, cols])
        graphs.domain.lo[rows, k], graphs.domain.hi[rows, k] = domain.lo, domain.hi
        graphs.centre[rows, k] = step.centre
        graphs.value.lo[rows, k], graphs.value.hi[rows, k] = step.value.lo, step.value.hi
        graphs.slope.lo[rows, k], graphs.slope.hi[rows, k] = step.jacobian.lo, step.jacobian.hi
        j_x = Bounds(step.jacobian.lo[:, :, :n], step.jacobian.hi[:, :, :n])
        j_u = Bounds(step.jacobian.lo[:, :, n : n + m], step.jacobian.hi[:, :, n : n + m])
        j_d = Bounds(step.jacobian.lo[:, :, n + m :], step.jacobian.hi[:, :, n + m :])
        f = step.at_reference
        x_hat = (f.lo + f.hi) / 2
        s = matmul(j_x, s)
        column = Bounds(s.lo[:, :, cols], s.hi[:, :, cols]) + j_u
        s.lo[:, :, cols], s.hi[:, :, cols] = column.lo, column.hi
        d_rows = Bounds(
            np.broadcast_to(d_offset.lo, (rows.size, d_offset.lo.shape[0])),
            np.broadcast_to(d_offset.hi, (rows.size, d_offset.hi.shape[0])),
        )
        r = (f - Bounds.point(x_hat)) + matvec(_stack(j_x, j_d), _stack(r, d_rows))
        mv = Bounds.point(x_hat) + matvec(s, delta.take(rows)) + r
        lower = np.maximum(step.one_step.lo, mv.lo)
        upper = np.minimum(step.one_step.hi, mv.hi)
        s_all.lo[rows, k], s_all.hi[rows, k] = s.lo, s.hi
        r_all.lo[rows, k], r_all.hi[rows, k] = r.lo, r.hi
        if np.isnan(lower).any() or np.isnan(upper).any():
            raise EnclosureError("the forward enclosure produced NaN")
        c_lo, c_hi = lim_lo[rows, k], lim_hi[rows, k]
        inside[rows, k] = (lower >= c_lo) & (upper <= c_hi)
        boxes.lo[rows, k], boxes.hi[rows, k] = lower, upper
        lower, upper = np.maximum(lower, c_lo), np.minimum(upper, c_hi)
        x_hat_all[rows, k] = x_hat
        keep = np.all(lower <= upper, axis=1)
        alive[rows[~keep]] = False
        rows = rows[keep]
        if rows.size == 0:
            break
        box = Bounds(lower[keep], upper[keep])
        x_hat = x_hat[keep]
        s, r = s.take(keep), r.take(keep)
    return Enclosures(alive, x_hat_all, s_all, r_all, inside, boxes, graphs)


# ------------------------------------------------------------------ trajectory contraction
def _meet(a: Bounds, b: Bounds) -> Bounds:
    """``a ∩ b``, where a NaN bound of ``b`` (``inf - inf``, ``0 * inf``: nothing known)
    contracts nothing (``fmax``/``fmin`` skip NaN); ``a`` is never NaN there."""
    return Bounds(np.fmax(a.lo, b.lo), np.fmin(a.hi, b.hi))


def _quotient(a: Bounds, b: Bounds) -> Bounds:
    """``a / b`` where ``0 ∉ b``, else the whole line (no contraction)."""
    safe = (b.lo > 0) | (b.hi < 0)
    if safe.all():  # the common case (a constant, a bounded-away factor): no masking
        return divide(a, b)
    q = divide(a, Bounds(np.where(safe, b.lo, 1.0), np.where(safe, b.hi, 1.0)))
    return Bounds(np.where(safe, q.lo, -np.inf), np.where(safe, q.hi, np.inf))


def _call(name: str, args: list[Bounds]) -> Bounds:
    """A library function over raw bounds through :class:`Interval` (its outward rounding
    and ``LIBRARY_ULPS``); the whole line where it has no enclosure (sound)."""
    try:
        values = [Interval._trusted(a.lo, a.hi) for a in args]
        if name in ("min", "max"):
            out = getattr(values[0], "minimum" if name == "min" else "maximum")(values[1])
        else:
            out = getattr(values[0], name)()
    except (EnclosureError, AttributeError, FloatingPointError):
        shape = np.broadcast(args[0].lo, args[0].hi).shape
        return Bounds(np.full(shape, -np.inf), np.full(shape, np.inf))
    return Bounds(np.asarray(out.lo, dtype=np.float64), np.asarray(out.hi, dtype=np.float64))


class _Revise:
    """HC4-revise of one equation ``x+_i = f_i(x, u, d)`` over a batch (Benhamou et al.,
    "Revising hull and box consistency", ICLP 1999): a forward pass stores every node's
    interval, the root is met with the domain of ``x+_i``, and a backward pass projects the
    result onto the children (``a + b = v`` gives ``a ∈ v - b``, ``a b = v`` gives
    ``a ∈ v / b`` where ``0 ∉ b``, ...) down to the variables, whose domains shrink.
    Functions, powers and definitions are not inverted (no contraction through them: sound).
    """

    def __init__(
        self, env: dict[str, Bounds], variables: frozenset[str], free: frozenset[int]
    ) -> None:
        self.env, self.variables, self.free = env, variables, free
        self.values: dict[int, Bounds] = {}

    def forward(self, node: ast.expr) -> Bounds:
        value = self._forward(node)
        self.values[id(node)] = value
        return value

    def _forward(self, node: ast.expr) -> Bounds:
        if isinstance(node, ast.Constant):
            v = np.asarray(node.value, dtype=np.float64)  # a validated number
            return Bounds(v, v)
        if isinstance(node, ast.Name):
            if node.id in self.env:
                return self.env[node.id]
            v = np.asarray(CONSTANTS[node.id])  # pi, e: rounded, so widened by an ulp
            return Bounds(down(v), up(v))
        if isinstance(node, ast.UnaryOp):
            a = self.forward(node.operand)
            return Bounds(-a.hi, -a.lo) if isinstance(node.op, ast.USub) else a
        if isinstance(node, ast.BinOp):
            a, b = self.forward(node.left), self.forward(node.right)
            if isinstance(node.op, ast.Add):
                return a + b
            if isinstance(node.op, ast.Sub):
                return a - b
            if isinstance(node.op, ast.Mult):
                return multiply(a, b)
            if isinstance(node.op, ast.Div):
                return _quotient(a, b)
            exponent = self.values[id(node.right)]
            return _call_power(a, float(exponent.lo))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return _call(node.func.id, [self.forward(a) for a in node.args])
        raise EnclosureError(f"no interval form for {ast.dump(node)[:40]}")

    def backward(self, node: ast.expr, target: Bounds) -> None:
        if id(node) not in self.free:
            return  # reads no variable: nothing to contract
        value = _meet(self.values[id(node)], target)
        if isinstance(node, ast.Name):
            if node.id in self.variables:
                self.env[node.id] = _meet(self.env[node.id], value)
            return
        if isinstance(node, ast.UnaryOp):
            self.backward(
                node.operand,
                Bounds(-value.hi, -value.lo) if isinstance(node.op, ast.USub) else value,
            )
            return
        if not isinstance(node, ast.BinOp) or isinstance(node.op, ast.Pow):
            return
        a, b = self.values[id(node.left)], self.values[id(node.right)]
        op = type(node.op)
        if op not in _LEFT:
            return
        # each projection computed once, and only where an operand reads a variable (the
        # left one is also what the right one's projection goes through)
        left = _LEFT[op](value, b)
        if id(node.left) in self.free:
            self.backward(node.left, left)
        if id(node.right) in self.free:
            self.backward(node.right, _RIGHT[op](value, _meet(a, left)))


# HC4 projections of ``a op b = v`` (:class:`_Revise`): ``a`` from ``v`` and ``b``, then
# ``b`` from ``v`` and the projected ``a``
_LEFT: dict[type[ast.operator], Callable[[Bounds, Bounds], Bounds]] = {
    ast.Add: lambda v, b: v - b,
    ast.Sub: lambda v, b: v + b,
    ast.Mult: lambda v, b: _quotient(v, b),
    ast.Div: lambda v, b: multiply(v, b),
}
_RIGHT: dict[type[ast.operator], Callable[[Bounds, Bounds], Bounds]] = {
    ast.Add: lambda v, a: v - a,
    ast.Sub: lambda v, a: a - v,
    ast.Mult: lambda v, a: _quotient(v, a),
    ast.Div: lambda v, a: _quotient(a, v),
}


def _projectable(node: ast.expr, variables: set[str]) -> set[int]:
    """The ids of the nodes under ``node`` (itself included) through which a projection
    reaches one of ``variables`` (:attr:`TrajectoryContractor._free`)."""
    if isinstance(node, ast.Name):
        return {id(node)} if node.id in variables else set()
    if isinstance(node, ast.UnaryOp):
        below = _projectable(node.operand, variables)
        return below | {id(node)} if below else below
    if isinstance(node, ast.BinOp) and type(node.op) in _LEFT:
        below = _projectable(node.left, variables) | _projectable(node.right, variables)
        return below | {id(node)} if below else below
    return set()


def _call_power(a: Bounds, exponent: float) -> Bounds:
    try:
        out = Interval._trusted(a.lo, a.hi).power(exponent)
    except EnclosureError:
        return Bounds(np.full(a.lo.shape, -np.inf), np.full(a.lo.shape, np.inf))
    return Bounds(np.asarray(out.lo, dtype=np.float64), np.asarray(out.hi, dtype=np.float64))


@dataclass(frozen=True, eq=False)
class TrajectoryContractor:
    """Constraint propagation on the whole trajectory (design §8): the unknowns are the
    inputs ``u_0..u_{N-1}`` (the box being branched on), the states ``x_1..x_N`` (domains
    ``C_k``: X before the horizon, the target at it), the disturbances ``d_k`` (domain D:
    *exists d*) and the parameters (the hull of the cells at every step: *exists rho*);
    the constraints are the steps ``x_{k+1} = f(x_k, u_k, d_k)`` of the model's
    :class:`~ftceval.model.plant.StepMap`. Sweeps of :class:`_Revise` forward
    (``k = 0..N-1``) and backward (``k = N-1..0``) let the target constrain the early
    inputs and the start the late ones, which no forward enclosure does.

    Soundness: every projection keeps every solution of the constraints in the box (outward
    rounding throughout), so a box whose domain empties holds no admissible sequence, and
    the contracted input box holds every one the original did. Cost per sweep: one numpy
    call per node and per projection of each row, on arrays of the batch length.
    """

    rows: tuple[ast.expr, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    fixed: Mapping[str, Bounds]
    definitions: tuple[tuple[str, ast.expr], ...]
    disturbance: Bounds

    @cached_property
    def _free(self) -> frozenset[int]:
        """The nodes of the rows that the backward pass of :class:`_Revise` can carry down to
        a state, input or disturbance with a non-point domain: a variable, or a sum,
        difference, product, quotient or negation with such a child (functions and powers
        are not inverted, and a point-valued disturbance cannot shrink, so projecting onto
        them would be work without effect). Only those are projected on."""
        variables = set(self.states) | set(self.inputs) | set(self.disturbances)
        variables -= set(self.fixed)
        return frozenset(i for tree in self.rows for i in _projectable(tree, variables))

    @classmethod
    def of(cls, system: System) -> TrajectoryContractor:
        """The contractor of ``system``'s step map.

        Raises:
            ModelError: for a model without an expression form (zero-order hold), or one
                whose step reads a name that has no domain here (e.g. the time ``t``).
        """
        step = system.model.step_map
        fixed: dict[str, Bounds] = {
            k: Bounds(np.asarray(v, dtype=np.float64), np.asarray(v, dtype=np.float64))
            for k, v in step.constants.items()
        }
        cells = tuple(system.cells) or ({},)
        for name in step.parameters:
            lo = min(c[name][0] for c in cells if name in c)
            hi = max(c[name][1] for c in cells if name in c)
            fixed[name] = Bounds(np.asarray(float(lo)), np.asarray(float(hi)))
        known = set(fixed) | set(step.variables) | set(CONSTANTS) | set(FUNCTIONS)
        known |= {name for name, _ in step.definitions}
        read = {
            node.id
            for tree in (*step.rows, *(e._tree for _, e in step.definitions))
            for node in ast.walk(tree)
            if isinstance(node, ast.Name)
        }
        if read - known:
            raise ModelError(f"the step reads names without a domain: {sorted(read - known)}")
        d_lo, d_hi = (np.asarray(v, dtype=np.float64) for v in system.disturbances)
        for j, name in enumerate(step.disturbances):  # a point disturbance is a constant
            if d_lo[j] == d_hi[j]:
                fixed[name] = Bounds(np.asarray(d_lo[j]), np.asarray(d_hi[j]))
        return cls(
            tuple(step.rows),
            step.states,
            step.inputs,
            step.disturbances,
            fixed,
            tuple((name, e._tree) for name, e in step.definitions),
            Bounds(d_lo, d_hi),
        )

    def contract(
        self,
        x0: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        limits: tuple[np.ndarray, np.ndarray],
        sweeps: int = 8,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Contract the batch of input-sequence boxes ``[lo, hi]`` (B, steps*m) from ``x0``
        under the constraint boxes ``limits`` ((steps, n) or per box (B, steps, n) each),
        by up to ``sweeps`` forward and backward sweeps (fewer once the input boxes shrink
        by less than 1 %). Returns the contracted ``lo, hi``, the mask of boxes not proven
        empty, and the contracted state domains (B, steps, n) each: every admissible
        trajectory of a box has ``x_k`` in them (sound constraint boxes for its sub-boxes)."""
        count = lo.shape[0]
        steps, n = limits[0].shape[-2:]
        m, p = len(self.inputs), len(self.disturbances)
        # (step, coordinate, box): every domain a contiguous row of the batch
        x_lo = np.empty((steps + 1, n, count))
        x_hi = np.empty((steps + 1, n, count))
        x_lo[0], x_hi[0] = (np.broadcast_to(np.asarray(x0)[:, None], (n, count)),) * 2
        x_lo[1:] = np.broadcast_to(limits[0], (count, steps, n)).transpose(1, 2, 0)
        x_hi[1:] = np.broadcast_to(limits[1], (count, steps, n)).transpose(1, 2, 0)
        u_lo = lo.reshape(count, steps, m).transpose(1, 2, 0).copy()
        u_hi = hi.reshape(count, steps, m).transpose(1, 2, 0).copy()
        d_lo = np.broadcast_to(self.disturbance.lo[None, :, None], (steps, p, count)).copy()
        d_hi = np.broadcast_to(self.disturbance.hi[None, :, None], (steps, p, count)).copy()
        variables = frozenset(self.states) | frozenset(self.inputs) | frozenset(self.disturbances)
        free_d = [(j, name) for j, name in enumerate(self.disturbances) if name not in self.fixed]
        with np.errstate(all="ignore"):
            for _ in range(sweeps):
                before = np.sum(u_hi - u_lo)
                for k in (*range(steps), *reversed(range(steps))):
                    env = dict(self.fixed)
                    for j, name in enumerate(self.states):
                        env[name] = Bounds(x_lo[k, j], x_hi[k, j])
                    for j, name in enumerate(self.inputs):
                        env[name] = Bounds(u_lo[k, j], u_hi[k, j])
                    for j, name in free_d:
                        env[name] = Bounds(d_lo[k, j], d_hi[k, j])
                    revise = _Revise(env, variables, self._free)
                    for name, tree in self.definitions:
                        env[name] = revise.forward(tree)
                    for i, tree in enumerate(self.rows):
                        root = revise.forward(tree)
                        nxt = _meet(Bounds(x_lo[k + 1, i], x_hi[k + 1, i]), root)
                        x_lo[k + 1, i], x_hi[k + 1, i] = nxt.lo, nxt.hi
                        revise.backward(tree, nxt)
                    for j, name in enumerate(self.states):
                        if k > 0:  # x_0 is the given point
                            x_lo[k, j], x_hi[k, j] = env[name].lo, env[name].hi
                    for j, name in enumerate(self.inputs):
                        u_lo[k, j], u_hi[k, j] = env[name].lo, env[name].hi
                    for j, name in free_d:
                        d_lo[k, j], d_hi[k, j] = env[name].lo, env[name].hi
                after = np.sum(np.where(u_hi >= u_lo, u_hi - u_lo, 0.0))
                if not after < 0.99 * before:
                    break
        alive = (
            np.all(u_lo <= u_hi, axis=(0, 1))
            & np.all(x_lo <= x_hi, axis=(0, 1))
            & np.all(d_lo <= d_hi, axis=(0, 1))
        )
        states = (x_lo[1:].transpose(2, 0, 1).copy(), x_hi[1:].transpose(2, 0, 1).copy())
        lo_out = u_lo.transpose(2, 0, 1).reshape(count, -1)
        hi_out = u_hi.transpose(2, 0, 1).reshape(count, -1)
        return lo_out, hi_out, alive, states
