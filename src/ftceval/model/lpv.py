"""The LPV model ``x(t+1) = A(rho) x + B(rho) u + Bd(rho) d`` (paper, Eq. (1)).

``rho`` collects the exogenous scheduling parameters (each with a range and a grid) and, for a
quasi-LPV model, the states that appear in the entries (design §2). Continuous-time models
are discretised by forward Euler (``A = I + T Ac``, ``B = T Bc``) or exact zero-order hold
(``expm`` of the block matrix, per point).

The backward step (Eq. (4)/(5)) needs enclosures of ``A^-1``, ``-A^-1 B`` and ``-A^-1 Bd``
over a parameter box: :meth:`LPVModel.backward_enclosures` gives one per grid *cell*
(between consecutive grid points), each guaranteed by interval evaluation of the entries
where that is possible, and says when it had to fall back to grid samples.
"""

from __future__ import annotations

import ast
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
import scipy.linalg

from ..sets import IntervalMatrix
from .base import ModelError as ModelError
from .base import OperatingPoint, SteppedModel, map_sentence
from .base import Parameter as Parameter
from .expressions import EnclosureError, Expression, derivative, derivative_tree
from .interval import Interval
from .plant import ModelStructure, StepMap, linear_rows, split_range
from .simplify import is_total, prune_expression

Entry = float | Expression
TimeDomain = Literal["discrete", "continuous"]
Discretization = Literal["euler", "zoh"]

CONDITION_LIMIT = 1e12  # a midpoint matrix is not inverted above this condition number
# Models are refused above this scale-free condition number of A (the smaller of cond(A) and
# cond of the balanced A, see scale_free_conditions): one step of A^-1 then
# loses more than half of the 16 digits, and the intersections (pinv) and certified LP tests
# (tolerances ~1e-9) work on rounding noise within a few steps (a condition number of 9e8 broke
# end_only basins). Balancing keeps a mere rescaling of the states acceptable.
BALANCED_CONDITION_LIMIT = 1e8
MAX_PIECES = 256  # interval evaluation splits each parameter cell into this many pieces


@dataclass(frozen=True)
class MatrixFunction:
    """A matrix whose entries are numbers or compiled expressions."""

    entries: tuple[tuple[Entry, ...], ...]

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.entries), len(self.entries[0]) if self.entries else 0)

    @property
    def names(self) -> frozenset[str]:
        found: set[str] = set()
        for row in self.entries:
            for entry in row:
                if isinstance(entry, Expression):
                    found |= entry.names
        return frozenset(found)

    @cached_property
    def constant(self) -> np.ndarray | None:
        """The numeric matrix when no entry is an expression (evaluated once), else None."""
        if any(isinstance(e, Expression) for row in self.entries for e in row):
            return None
        return np.array(self.entries, dtype=np.float64).reshape(self.shape)

    def pruned(self, partial: frozenset[str] = frozenset()) -> MatrixFunction:
        """The same matrix with identically zero sub-expressions removed and entries that
        then read no name replaced by their number (:func:`prune_expression`), so that
        :attr:`names` and :attr:`constant` see what the entries really depend on."""
        return MatrixFunction(
            tuple(
                tuple(prune_expression(e, partial) if isinstance(e, Expression) else e for e in row)
                for row in self.entries
            )
        )

    def evaluate(self, env: Mapping[str, np.ndarray | float], count: int) -> np.ndarray:
        """Values at ``count`` points (env arrays of length ``count`` or scalars): (count, r, c)."""
        if self.constant is not None:
            return np.repeat(self.constant[None], count, axis=0)
        rows, cols = self.shape
        out = np.empty((count, rows, cols))
        for i, row in enumerate(self.entries):
            for j, entry in enumerate(row):
                value = entry.evaluate(env) if isinstance(entry, Expression) else entry
                out[:, i, j] = np.broadcast_to(np.asarray(value, dtype=np.float64), (count,))
        return out

    def enclose(self, env: Mapping[str, Interval], count: int) -> Interval:
        """Guaranteed enclosures over ``count`` boxes: an Interval of shape (count, r, c)."""
        rows, cols = self.shape
        lo, hi = np.empty((count, rows, cols)), np.empty((count, rows, cols))
        for i, row in enumerate(self.entries):
            for j, entry in enumerate(row):
                if isinstance(entry, Expression):
                    value = entry.enclose(env)
                    lo[:, i, j] = np.broadcast_to(value.lo, (count,))
                    hi[:, i, j] = np.broadcast_to(value.hi, (count,))
                else:
                    lo[:, i, j] = hi[:, i, j] = entry
        return Interval(lo, hi)


@dataclass(frozen=True)
class BackwardEnclosure:
    """Enclosures of the backward-step matrices over one parameter cell (Eq. (5)).

    ``guaranteed`` is True when they come from interval evaluation (sound for every ``rho``
    in the cell), False when from samples (they bound the samples only).
    """

    a_inv: IntervalMatrix
    neg_a_inv_b: IntervalMatrix
    neg_a_inv_bd: IntervalMatrix
    guaranteed: bool
    cell: dict[str, tuple[float, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class LPVModel(SteppedModel):
    """A (quasi-)LPV model with named states, inputs and disturbances: the step map is
    ``A x + B u + Bd d`` (Eq. (1)), one way of writing ``f`` (design §7)."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    a: MatrixFunction
    b: MatrixFunction
    bd: MatrixFunction
    parameters: tuple[Parameter, ...] = ()
    constants: Mapping[str, float] = field(default_factory=dict)
    definitions: tuple[tuple[str, Expression], ...] = ()
    time: TimeDomain = "discrete"
    discretization: Discretization = "euler"
    sample_time: float = 1.0
    units: Mapping[str, str] = field(default_factory=dict)
    operating_point: OperatingPoint | None = None
    origin: str | None = None
    """How the matrices were obtained when not written as A/B/Bd (e.g. a linear
    ``model.dynamics``), for :attr:`description_of_map`."""

    def __post_init__(self) -> None:
        """Normalise the entries once (:func:`prune_expression`): an LTI model written with
        ``+ 0*rho`` terms is LTI (it got [2, 13] instead of the exact [13, 13] before)."""
        definitions: list[tuple[str, Expression]] = []
        partial: set[str] = set()
        for name, expression in self.definitions:
            pruned = prune_expression(expression, frozenset(partial))
            if not isinstance(pruned, Expression):
                pruned = Expression(expression.text, frozenset(), ast.Constant(pruned))
            if not is_total(pruned._tree, frozenset(partial)):
                partial.add(name)
            definitions.append((name, pruned))
        object.__setattr__(self, "definitions", tuple(definitions))
        for matrix in ("a", "b", "bd"):
            object.__setattr__(self, matrix, getattr(self, matrix).pruned(frozenset(partial)))

    @classmethod
    def from_matrices(
        cls,
        a: np.ndarray,
        b: np.ndarray,
        bd: np.ndarray | None = None,
    ) -> LPVModel:
        """A discrete-time LTI model from numeric matrices (states ``x0..``, inputs ``u0..``,
        disturbances ``d0..``): the notebook shortcut."""
        a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
        n, m = b.shape
        bd = np.zeros((n, 0)) if bd is None else np.atleast_2d(np.asarray(bd, float))

        def function(matrix: np.ndarray) -> MatrixFunction:
            return MatrixFunction(tuple(tuple(float(v) for v in row) for row in matrix))

        return cls(
            states=tuple(f"x{i}" for i in range(n)),
            inputs=tuple(f"u{i}" for i in range(m)),
            disturbances=tuple(f"d{i}" for i in range(bd.shape[1])),
            a=function(a),
            b=function(b),
            bd=function(bd),
        )

    # ------------------------------------------------------------------ structure
    @cached_property
    def _matrix_names(self) -> frozenset[str]:
        """Names the (pruned) matrices read, directly or through a definition."""
        used = set(self.a.names | self.b.names | self.bd.names)
        for name, expression in reversed(self.definitions):
            if name in used:
                used |= expression.names
        return frozenset(used)

    @property
    def scheduling_states(self) -> tuple[str, ...]:
        """States that appear in the matrices (quasi-LPV scheduling), directly or through
        a definition."""
        return tuple(s for s in self.states if s in self._matrix_names)

    @property
    def scheduling_parameters(self) -> tuple[str, ...]:
        """Exogenous parameters the matrices really depend on (after pruning identically
        zero terms): none means every grid point has the same, LTI, matrices."""
        return tuple(p.name for p in self.parameters if p.name in self._matrix_names)

    @property
    def state_dependent(self) -> bool:
        return bool(self.scheduling_states)

    # ------------------------------------------------------------------ point evaluation
    def _env(
        self, params: Mapping[str, np.ndarray | float], states: np.ndarray | None
    ) -> dict[str, np.ndarray | float]:
        env: dict[str, np.ndarray | float] = dict(self.constants)
        env.update(params)
        if states is not None:
            for k, name in enumerate(self.states):
                env[name] = states[..., k]
        for name, expression in self.definitions:
            env[name] = expression.evaluate(env)
        return env

    def discrete_matrices(
        self,
        params: Mapping[str, np.ndarray | float],
        states: np.ndarray | None = None,
        count: int = 1,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Discrete-time ``A, B, Bd`` at ``count`` points: shapes (count, n, n), (count, n, m),
        (count, n, q). ``states`` (count, n) is needed for quasi-LPV models."""
        if self.state_dependent and states is None:
            raise ModelError("this model depends on the state: pass states")
        env = self._env(params, states)
        a = self.a.evaluate(env, count)
        b = self.b.evaluate(env, count)
        bd = self.bd.evaluate(env, count)
        if self.time == "discrete":
            return a, b, bd
        t = self.sample_time
        n = self.n_states
        if self.discretization == "euler":
            return np.eye(n) + t * a, t * b, t * bd
        return _zoh(a, np.concatenate([b, bd], axis=2), t, self.n_inputs)

    def step(
        self,
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
        params: Mapping[str, float] | None = None,
    ) -> np.ndarray:
        """One step of Eq. (1) at a point: the (nonlinear) plant for a quasi-LPV model
        (matrix products as witnesses were always checked; :meth:`step_batch` may differ
        from it in the last bit)."""
        a, b, bd = self.discrete_matrices(params or {}, np.asarray(x)[None, :], 1)
        return np.asarray(a[0] @ x + b[0] @ u + bd[0] @ d, dtype=np.float64)

    @property
    def description_of_map(self) -> str:
        """The analysed map in one sentence, for reports."""
        if self.origin is not None:
            return map_sentence(self, self.origin, timing=False)
        if self.time == "continuous" and self.discretization == "zoh":
            form = "x' = A x + B u + Bd d as given, discretised by exact zero-order hold"
        else:
            form = "x+ = A x + B u + Bd d as given in model.A/B/Bd (Eq. (1))"
        if self.time == "continuous" and self.discretization == "zoh":
            return form + "."
        return map_sentence(self, form)

    # ------------------------------------------------------------------ the step as a map
    @cached_property
    def step_map(self) -> StepMap:
        """The discrete step ``f(x, u, d) = A x + B u + Bd d`` (Euler: ``x + T (...)``) as
        expression trees (:class:`~ftceval.model.plant.StepMap`, design §7).

        Raises:
            ModelError: for zero-order hold (``expm`` has no expression form).
        """
        if self.time == "continuous" and self.discretization == "zoh":
            raise ModelError("zero-order hold has no interval form")
        rows = linear_rows(
            self.states,
            [
                (self.states, self.a.entries),
                (self.inputs, self.b.entries),
                (self.disturbances, self.bd.entries),
            ],
            self.sample_time if self.time == "continuous" else None,
        )
        return StepMap(
            self.states,
            self.inputs,
            self.disturbances,
            self.scheduling_parameters,
            dict(self.constants),
            self.definitions,
            rows,
        )

    def step_batch(
        self,
        params: Mapping[str, np.ndarray | float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> np.ndarray:
        """One step of Eq. (1) at ``count`` points in floats, vectorised: x (count, n), u
        (count, m), d (count, p) or (p,); result (count, n), from the discrete matrices
        (so zero-order hold too)."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        count = x.shape[0]
        u = np.broadcast_to(np.asarray(u, dtype=np.float64), (count, self.n_inputs))
        d = np.broadcast_to(np.asarray(d, dtype=np.float64), (count, self.n_disturbances))
        a, b, bd = self.discrete_matrices(params, x, count)
        return np.asarray(
            np.einsum("kij,kj->ki", a, x)
            + np.einsum("kij,kj->ki", b, u)
            + np.einsum("kij,kj->ki", bd, d),
            dtype=np.float64,
        )

    def jacobians_at(
        self,
        params: Mapping[str, np.ndarray | float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`SteppedModel.jacobians_at`; zero-order hold (never state-dependent):
        the discrete ``A`` and ``B``."""
        if self.time == "continuous" and self.discretization == "zoh":
            count = np.atleast_2d(np.asarray(x)).shape[0]
            a, b, _ = self.discrete_matrices(params, None, count)
            return a, b
        return super().jacobians_at(params, x, u, d)

    def linearised_at(
        self,
        params: Mapping[str, np.ndarray | float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`SteppedModel.linearised_at`; zero-order hold: :meth:`step_batch` and
        the discrete ``A`` and ``B``."""
        if self.time == "continuous" and self.discretization == "zoh":
            return (self.step_batch(params, x, u, d), *self.jacobians_at(params, x, u, d))
        return super().linearised_at(params, x, u, d)

    @property
    def structure(self) -> ModelStructure:
        """As :meth:`SteppedModel.structure`. Zero-order hold (LTI per parameter value, since
        a state-dependent model cannot use it): affine in everything, dense, constant when no
        parameter schedules the matrices."""
        if self.time == "continuous" and self.discretization == "zoh":
            shape = (self.n_states, self.n_states + self.n_inputs + self.n_disturbances)
            constant = np.full(shape, not self.scheduling_parameters)
            return ModelStructure(np.ones(shape, dtype=bool), np.ones(shape, dtype=bool), constant)
        return self.step_map.structure

    def check_invertible(self, state_box: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Raise :class:`ModelError` where ``A`` is singular or ill-conditioned, at a grid
        point or anywhere in a grid cell.

        1. Every grid point: the scale-free condition number of ``A``
           (:func:`scale_free_conditions`, so a mere rescaling of the states is not refused)
           must be at most ``BALANCED_CONDITION_LIMIT``.
        2. Every grid cell, when the entries have an interval form (discrete or Euler): the
           cell is cut into ``MAX_PIECES`` pieces and each piece's interval matrix must pass
           the sufficient regularity test (Neumann/Rohn: ``|| |I - M mid| + |M| rad ||_inf
           < 1``), which proves that *no* matrix of the piece is singular, with a
           guaranteed bound on the scale-free condition number at most the limit
           (:func:`_condition_bounds`). A piece that fails is reported with its parameter
           values, and with the sampled value where ``A`` is (numerically) singular if one
           of its corners or its centre is. Sound in the direction that matters: a model
           that passes has an invertible ``A`` at every parameter value of the range; a
           model refused may, rarely, be regular with a too-wide enclosure (refine the
           grid).
           Entries without interval form over a piece (a pole) are left to the sampled
           enclosures, which say they are not guaranteed.

        Quasi-LPV models are checked with the states in ``state_box`` (default: at 0).
        Cost: ``MAX_PIECES`` interval evaluations and ``n x n`` inversions per cell.
        """
        grid = self.parameter_grid()
        count = self.grid_size()
        states = None
        if self.state_dependent:
            point = np.zeros(self.n_states) if state_box is None else _box_centre(state_box)
            states = np.repeat(point[None, :], count, axis=0)
        a, _, _ = self.discrete_matrices(grid, states, count)
        conditions = scale_free_conditions(a)
        for k in range(count):
            if conditions[k] > BALANCED_CONDITION_LIMIT:
                where = _values({n: float(v[k]) for n, v in grid.items()}) or "constant A"
                raise ModelError(_ill_conditioned(conditions[k], where))
        if self.time == "continuous" and self.discretization == "zoh":
            return  # expm(Ac T) is invertible for every Ac; its conditioning is sampled above
        box = state_box
        if self.state_dependent and box is None:
            box = (np.zeros(self.n_states), np.zeros(self.n_states))
        for cell in self.parameter_cells():
            if any(lo < hi for lo, hi in cell.values()) or self.state_dependent:
                self._check_cell_regular(cell, box)

    def _check_cell_regular(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> None:
        """Step 2 of :meth:`check_invertible` for one cell."""
        try:
            pieces, a, _, _ = self._piece_intervals(cell, state_box)
        except EnclosureError:
            return
        bounds = _condition_bounds(a)
        failed = np.flatnonzero(~(bounds <= BALANCED_CONDITION_LIMIT))
        if failed.size == 0:
            return
        piece = {n: pieces[int(failed[0])][i] for i, n in enumerate(cell)}
        span = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in cell.items())
        samples = _corners_and_centre(piece)
        params = {n: np.array([p[n] for p in samples]) for n in piece}
        states = None
        if self.state_dependent and state_box is not None:
            states = np.repeat(_box_centre(state_box)[None, :], len(samples), axis=0)
        values, _, _ = self.discrete_matrices(params, states, len(samples))
        conditions = scale_free_conditions(values)
        worst = int(np.argmax(conditions))
        if conditions[worst] > BALANCED_CONDITION_LIMIT:
            raise ModelError(
                f"{_ill_conditioned(conditions[worst], _values(samples[worst]))} (grid cell {span})"
            )
        where = ", ".join(f"{n} in [{lo:.6g}, {hi:.6g}]" for n, (lo, hi) in piece.items())
        reason = (
            "the interval regularity test fails there"
            if np.isinf(bounds[failed[0]])
            else f"guaranteed condition bound {bounds[failed[0]]:.3g}"
        )
        raise ModelError(
            f"A may be singular or ill-conditioned for {where} (grid cell {span}): {reason} "
            f"(largest sampled condition number {conditions[worst]:.3g}); refine the "
            "parameter grid if A is in fact well-conditioned"
        )

    # ------------------------------------------------------------------ enclosures
    def backward_enclosures(
        self,
        state_box: tuple[np.ndarray, np.ndarray] | None = None,
        cells: Sequence[Mapping[str, tuple[float, float]]] | None = None,
    ) -> list[BackwardEnclosure]:
        """Enclosures of ``A^-1``, ``-A^-1 B``, ``-A^-1 Bd`` per parameter cell.

        ``state_box`` bounds the states for a quasi-LPV model (the range of the scheduling
        states in the pre-image: the caller's responsibility, see
        :mod:`ftceval.viability.backward`). Guaranteed by interval arithmetic when the model
        is discrete or Euler-discretised; with ZOH, or when interval evaluation has no finite
        enclosure (e.g. a denominator whose enclosure contains 0), the cell falls back to
        sampled matrices (cell corners and centre, state-box corners and centre) and is
        marked ``guaranteed=False``.
        """
        if self.state_dependent and state_box is None:
            raise ModelError("a quasi-LPV model needs the state box of the pre-image")
        chosen: list[Mapping[str, tuple[float, float]]] = list(
            cells if cells is not None else self.parameter_cells()
        ) or [{}]
        out = []
        for cell in chosen:
            try:
                out.append(self._interval_enclosure(cell, state_box))
            except (EnclosureError, ModelError):
                out.append(self._sampled_enclosure(cell, state_box))
        return out

    @cached_property
    def _state_derivatives(
        self,
    ) -> tuple[tuple[MatrixFunction, MatrixFunction, MatrixFunction], ...]:
        """Per state ``j``: ``dA/dx_j``, ``dB/dx_j``, ``dBd/dx_j`` (symbolic, chain rule
        through the definitions)."""
        out = []
        for state in self.states:
            chain: dict[str, object] = {}
            for name, expression in self.definitions:
                chain[name] = derivative_tree(expression, state, chain)  # type: ignore[arg-type]

            def diff(f: MatrixFunction, state: str = state, chain: dict = chain) -> MatrixFunction:  # type: ignore[type-arg]
                rows = []
                for row in f.entries:
                    rows.append(
                        tuple(
                            (derivative(e, state, chain) or 0.0)
                            if isinstance(e, Expression)
                            else 0.0
                            for e in row
                        )
                    )
                return MatrixFunction(tuple(rows))

            out.append((diff(self.a), diff(self.b), diff(self.bd)))
        return tuple(out)

    def point_intervals(
        self, x: np.ndarray, cell: Mapping[str, tuple[float, float]]
    ) -> tuple[IntervalMatrix, IntervalMatrix, IntervalMatrix]:
        """``A(x), B(x), Bd(x)`` at a point, as rounding-safe interval matrices."""
        a, b, bd = self._discrete_intervals(cell, (x, x))
        return tuple(IntervalMatrix(m.lo, m.hi) for m in (a, b, bd))  # type: ignore[return-value]

    def interval_inverse(self, matrix: IntervalMatrix) -> IntervalMatrix:
        """:func:`interval_inverse` (kept as a method for callers holding a model)."""
        return interval_inverse(matrix)

    def _interval_env(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> dict[str, Interval]:
        env: dict[str, Interval] = {k: Interval.point(v) for k, v in self.constants.items()}
        env.update({k: Interval(lo, hi) for k, (lo, hi) in cell.items()})
        if state_box is not None:
            for k, name in enumerate(self.states):
                env[name] = Interval(state_box[0][k], state_box[1][k])
        for name, expression in self.definitions:
            env[name] = expression.enclose(env)
        return env

    def _piece_intervals(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> tuple[list[tuple[tuple[float, float], ...]], Interval, Interval, Interval]:
        """Interval evaluation of the discrete ``A``, ``B``, ``Bd`` over ``MAX_PIECES`` pieces
        of the cell (shared among the parameters), vectorised: the pieces (one
        ``(lo, hi)`` per parameter) and intervals with a leading piece axis."""
        if self.time == "continuous" and self.discretization == "zoh":
            raise ModelError("zero-order hold has no interval form: use grid samples")
        per_parameter = max(1, int(MAX_PIECES ** (1 / max(len(cell), 1))))
        combos = list(
            itertools.product(*[split_range(lo, hi, per_parameter) for lo, hi in cell.values()])
        ) or [()]
        count = len(combos)
        env: dict[str, Interval] = {k: Interval.point(v) for k, v in self.constants.items()}
        for i, name in enumerate(cell):
            env[name] = Interval([c[i][0] for c in combos], [c[i][1] for c in combos])
        if state_box is not None:
            for k, name in enumerate(self.states):
                env[name] = Interval(state_box[0][k], state_box[1][k])
        for name, expression in self.definitions:
            env[name] = expression.enclose(env)
        a, b, bd = (f.enclose(env, count) for f in (self.a, self.b, self.bd))
        if self.time == "continuous":
            t = Interval(self.sample_time)
            a = Interval(np.eye(self.n_states)) + t * a
            b, bd = t * b, t * bd
        return combos, a, b, bd

    def _discrete_intervals(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> tuple[Interval, Interval, Interval]:
        """Interval evaluation of the discrete ``A``, ``B``, ``Bd`` over the cell: the hull
        of :meth:`_piece_intervals`.

        Interval arithmetic overestimates in proportion to the width (a quartic in F_h whose
        terms cancel is hundreds of units too wide over a 20 ml/min cell), hence the pieces.
        """
        _, a, b, bd = self._piece_intervals(cell, state_box)
        return _hull(a), _hull(b), _hull(bd)

    def _interval_enclosure(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> BackwardEnclosure:
        """Guaranteed inverse and products over the interval matrices of the cell."""
        a, b, bd = self._discrete_intervals(cell, state_box)
        a_inv = _interval_inverse(a)
        neg_b = -_interval_matmul(a_inv, b)
        neg_bd = -_interval_matmul(a_inv, bd)
        return BackwardEnclosure(
            IntervalMatrix(a_inv.lo, a_inv.hi),
            IntervalMatrix(neg_b.lo, neg_b.hi),
            IntervalMatrix(neg_bd.lo, neg_bd.hi),
            guaranteed=True,
            cell=dict(cell),
        )

    def _sampled_enclosure(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> BackwardEnclosure:
        """Enclosures of the sampled backward matrices (cell corners and centre, state-box
        corners and centre): they bound the samples only, ``guaranteed=False``.

        Raises:
            ModelError: naming the sample where ``A`` is singular, ill-conditioned or not
                finite (never numpy's ``LinAlgError``).
        """
        names = list(cell)
        parameter_points = list(itertools.product(*[sorted(set(cell[n])) for n in names]))
        parameter_points.append(tuple((cell[n][0] + cell[n][1]) / 2 for n in names))
        if state_box is not None:
            lo, hi = state_box
            state_points = [np.array(c) for c in itertools.product(*zip(lo, hi, strict=True))]
            state_points.append((lo + hi) / 2)
        else:
            state_points = [np.zeros(self.n_states)]
        combos = list(itertools.product(parameter_points, state_points))
        count = len(combos)
        params = {n: np.array([c[0][i] for c in combos]) for i, n in enumerate(names)}
        states = np.array([c[1] for c in combos]) if self.state_dependent else None
        a, b, bd = self.discrete_matrices(params, states, count)
        conditions = scale_free_conditions(a)
        worst = int(np.argmax(conditions))
        if conditions[worst] > BALANCED_CONDITION_LIMIT:
            where = {n: float(params[n][worst]) for n in names}
            if states is not None:
                where.update({n: float(v) for n, v in zip(self.states, states[worst], strict=True)})
            span = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in cell.items())
            raise ModelError(f"{_ill_conditioned(conditions[worst], _values(where))} ({span})")
        a_inv = np.linalg.inv(a)
        return BackwardEnclosure(
            IntervalMatrix.from_samples(a_inv),
            IntervalMatrix.from_samples(-a_inv @ b),
            IntervalMatrix.from_samples(-a_inv @ bd),
            guaranteed=False,
            cell=dict(cell),
        )


def _hull(values: Interval) -> Interval:
    """Hull over the leading (pieces) axis."""
    return Interval(values.lo.min(axis=0), values.hi.max(axis=0))


def _zoh(
    a: np.ndarray, b: np.ndarray, t: float, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation per point: ``expm([[A, B], [0, 0]] T)``."""
    count, n, _ = a.shape
    k = b.shape[2]
    ad, bd_all = np.empty_like(a), np.empty_like(b)
    for i in range(count):
        block = np.zeros((n + k, n + k))
        block[:n, :n], block[:n, n:] = a[i], b[i]
        e = scipy.linalg.expm(block * t)
        ad[i], bd_all[i] = e[:n, :n], e[:n, n:]
    return ad, bd_all[:, :, :m], bd_all[:, :, m:]


def _interval_matmul(left: Interval, right: Interval) -> Interval:
    """Interval matrix product (rounded outward at every operation)."""
    n, k = left.lo.shape
    _, m = right.lo.shape
    total = Interval.point(np.zeros((n, m)))
    for j in range(k):
        column = Interval._trusted(left.lo[:, j : j + 1], left.hi[:, j : j + 1])
        row = Interval._trusted(right.lo[j : j + 1, :], right.hi[j : j + 1, :])
        total = total + column * row
    return total


def _neumann(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M ≈ mid^-1``, ``Fb = |I - M mid| + |M| rad`` and ``q = ||Fb||_inf`` for a stack of
    interval matrices ``mid ± rad`` (leading axes); ``q = inf`` (and ``M = Fb = nan``) where
    ``mid`` is not finite or too ill-conditioned to invert (condition above
    ``CONDITION_LIMIT``). For every ``A`` in the interval, ``|I - M A| <= Fb`` entrywise, so
    ``q < 1`` proves every such ``A`` invertible (Rohn's sufficient regularity condition, in
    the infinity norm)."""
    n = mid.shape[-1]
    flat_mid, flat_rad = mid.reshape(-1, n, n), rad.reshape(-1, n, n)
    m = np.full_like(flat_mid, np.nan)
    f_bound = np.full_like(flat_mid, np.nan)
    q = np.full(flat_mid.shape[0], np.inf)
    usable = (_conditions(flat_mid) <= CONDITION_LIMIT) & np.all(np.isfinite(flat_rad), axis=(1, 2))
    if np.any(usable):
        m[usable] = np.linalg.inv(flat_mid[usable])
        f_bound[usable] = (
            np.abs(np.eye(n) - m[usable] @ flat_mid[usable]) + np.abs(m[usable]) @ flat_rad[usable]
        )
        q[usable] = np.max(np.sum(f_bound[usable], axis=2), axis=1)
    q[~np.isfinite(q)] = np.inf
    shape = mid.shape[:-2]
    return m.reshape(mid.shape), f_bound.reshape(mid.shape), q.reshape(shape)


def _balance(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``D^-1 [mid ± rad] D`` per matrix of a stack, ``D`` from balancing the midpoint
    (:func:`scipy.linalg.matrix_balance`, LAPACK ``gebal`` without permutation): powers of
    2, so the scaling is exact. Non-finite midpoints are left as they are."""
    scaled_mid, scaled_rad = np.array(mid), np.array(rad)
    for k, matrix in enumerate(mid):
        if np.all(np.isfinite(matrix)):
            _, (scale, _) = scipy.linalg.matrix_balance(matrix, permute=False, separate=True)
            similarity = scale[None, :] / scale[:, None]  # entry a_ij d_j / d_i
            scaled_mid[k], scaled_rad[k] = matrix * similarity, rad[k] * similarity
    return scaled_mid, scaled_rad


def _norm_condition_bounds(mid: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """Guaranteed upper bounds on the infinity-norm condition number of every matrix of each
    interval ``mid ± rad`` of a stack; ``inf`` where the regularity test fails.
    ``||A||_inf <= || |mid| + rad ||_inf`` and, by the Neumann series of :func:`_neumann`,
    ``||A^-1||_inf <= ||M||_inf / (1 - q)`` when ``q < 1`` (which also proves every ``A`` of
    the interval invertible: Rohn's sufficient regularity condition)."""
    m, _, q = _neumann(mid, rad)
    out = np.full(q.shape, np.inf)
    regular = q < 1.0
    norm_a = np.max(np.sum(np.abs(mid) + rad, axis=2), axis=1)
    norm_m = np.max(np.sum(np.abs(m), axis=2), axis=1)
    out[regular] = norm_a[regular] * norm_m[regular] / (1.0 - q[regular])
    return out


def _condition_bounds(a: Interval) -> np.ndarray:
    """Guaranteed upper bounds, one per interval matrix of a stack ``(count, n, n)``, on the
    scale-free condition number (the smaller of the plain and the balanced one,
    :func:`_balance`) of every matrix in it; ``inf`` where the interval may contain a
    singular matrix. Balancing runs only where the plain bound exceeds the limit.
    Cost: one inversion per matrix, plus one balancing and inversion where needed."""
    mid, rad = (a.lo + a.hi) / 2, (a.hi - a.lo) / 2
    out = _norm_condition_bounds(mid, rad)
    high = out > BALANCED_CONDITION_LIMIT
    if np.any(high):
        out[high] = np.minimum(out[high], _norm_condition_bounds(*_balance(mid[high], rad[high])))
    return out


def _conditions(a: np.ndarray) -> np.ndarray:
    """2-norm condition numbers of a stack (leading axes), ``inf`` for a matrix with a
    non-finite entry or whose SVD fails (numpy raises ``LinAlgError`` on NaN)."""
    n = a.shape[-1]
    flat = a.reshape(-1, n, n)
    out = np.full(flat.shape[0], np.inf)
    finite = np.all(np.isfinite(flat), axis=(1, 2))
    if np.any(finite):
        try:
            with np.errstate(all="ignore"):
                out[finite] = np.linalg.cond(flat[finite])
        except np.linalg.LinAlgError:
            pass  # keep inf: no usable SVD
    out[~np.isfinite(out)] = np.inf
    return out.reshape(a.shape[:-2])


def scale_free_conditions(a: np.ndarray) -> np.ndarray:
    """Condition numbers of a stack ``(count, n, n)``, each the smaller of ``cond(A)`` and
    ``cond(D^-1 A D)`` with ``D`` from balancing (:func:`_balance`); ``inf`` where ``A`` has
    a non-finite entry. A diagonal similarity is a rescaling of the states, which changes
    ``cond(A)`` but not how well the backward step is posed: the 1e5-scaled double
    integrator has ``cond(A) = 1e10`` and a balanced condition number of about 2.6."""
    out = _conditions(a)
    high = out > BALANCED_CONDITION_LIMIT
    if np.any(high):
        balanced, _ = _balance(a[high], np.zeros_like(a[high]))
        out[high] = np.minimum(out[high], _conditions(balanced))
    return np.asarray(out, dtype=np.float64)


def interval_inverse(matrix: IntervalMatrix) -> IntervalMatrix:
    """Guaranteed enclosure of the inverses of every matrix in ``matrix``.

    Raises:
        ModelError: when the interval may contain a singular matrix.
    """
    inverse = _interval_inverse(Interval(matrix.lower, matrix.upper))
    return IntervalMatrix(inverse.lo, inverse.hi)


def interval_inverses(lower: np.ndarray, upper: np.ndarray) -> list[IntervalMatrix]:
    """:func:`interval_inverse` of every interval matrix ``[lower[k], upper[k]]`` of a stack
    (count, n, n), in one vectorised computation (the input pieces of a mean-value step).

    Raises:
        ModelError: when some interval may contain a singular matrix.
    """
    inverse = _interval_inverse(Interval(lower, upper))
    return [IntervalMatrix(lo, hi) for lo, hi in zip(inverse.lo, inverse.hi, strict=True)]


def _interval_inverse(a: Interval) -> Interval:
    """Guaranteed enclosure of ``{A^-1 : A in [A]}`` (second-order Neumann bound), for one
    interval matrix or a stack of them (leading axes).

    With ``M ≈ mid(A)^-1`` and ``F = I - M A``, entrywise ``|F| <= |I - M mid| + |M| rad =: Fb``
    and ``q = ||Fb||_inf`` (:func:`_neumann`). If ``q < 1``, ``A^-1 = M + F M + F^2 (I - F)^-1
    M``, so entrywise ``|A^-1 - M| <= Fb |M| + q^2 / (1 - q) ||M||_inf``. Exact structure is
    kept where it matters: a diagonal interval ``A`` gets zero off-diagonal first-order terms.

    Raises:
        ModelError: when ``q >= 1`` for some matrix (it may contain a singular matrix).
    """
    m, f_bound, q = _neumann((a.lo + a.hi) / 2, (a.hi - a.lo) / 2)
    if not np.all(q < 1.0):
        raise ModelError("interval A may be singular over the cell")
    norm_m = np.max(np.sum(np.abs(m), axis=-1), axis=-1)
    second = (q * q / (1.0 - q) * norm_m)[..., None, None]
    spread = f_bound @ np.abs(m) + second
    spread = np.nextafter(spread * (1 + 1e-12), np.inf)
    return Interval.rounded(np.asarray(m - spread), np.asarray(m + spread))


def _values(point: Mapping[str, float]) -> str:
    return ", ".join(f"{n}={v:.6g}" for n, v in point.items())


def _ill_conditioned(condition: float, where: str) -> str:
    return (
        f"A is singular or ill-conditioned (condition number {condition:.3g} > "
        f"{BALANCED_CONDITION_LIMIT:g}) at {where}"
    )


def _box_centre(box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    return np.asarray((box[0] + box[1]) / 2, dtype=np.float64)


def _corners_and_centre(piece: Mapping[str, tuple[float, float]]) -> list[dict[str, float]]:
    names = list(piece)
    corners = [
        dict(zip(names, c, strict=True))
        for c in itertools.product(*[sorted(set(piece[n])) for n in names])
    ]
    return [*corners, {n: (lo + hi) / 2 for n, (lo, hi) in piece.items()}]
