"""The LPV model ``x(t+1) = A(rho) x + B(rho) u + Bd(rho) d`` (paper, Eq. (1)).

``rho`` collects the exogenous scheduling parameters (each with a range and a grid) and, for a
quasi-LPV model, the states that appear in the entries (design §2). Continuous-time models
are made discrete by :mod:`ftceval.model.discretisation`; the step in floats is evaluated
from the discrete matrices (:class:`MatrixStep`, zero-order hold included).

The backward step (Eq. (4)/(5)) needs enclosures of ``A^-1``, ``-A^-1 B`` and ``-A^-1 Bd``
over a parameter box: :meth:`LPVModel.backward_enclosures` gives one per grid *cell*
(between consecutive grid points), each guaranteed by interval evaluation of the entries
where that is possible (:mod:`ftceval.model.enclosures`), and says when it had to fall back
to grid samples. Whether ``A`` is invertible at all is :mod:`ftceval.model.checks`.

This module also re-exports names that moved to those modules, for code that imports them
from here.
"""

from __future__ import annotations

import ast
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..sets import IntervalMatrix
from .base import ModelError, Parameter, SteppedModel, map_sentence
from .checks import (
    BALANCED_CONDITION_LIMIT,
    CONDITION_LIMIT,
    check_invertible,
    condition_bounds,
    norm_condition_bounds,
    scale_free_conditions,
)
from .discretisation import (
    Discretization,
    TimeDomain,
    euler,
    euler_intervals,
    zero_order_hold,
    zero_order_hold_intervals,
)
from .enclosures import (
    BackwardEnclosure,
    hull,
    interval_backward_enclosure,
    interval_inverse,
    interval_inverses,
    sampled_backward_enclosure,
)
from .expressions import EnclosureError, Expression, derivative, derivative_tree
from .interval import Interval
from .plant import (
    ModelStructure,
    Params,
    StepMap,
    interval_environment,
    linear_rows,
    split_range,
)
from .simplify import is_total, prune_expression

Entry = float | Expression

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
class LPVModel(SteppedModel):
    """A (quasi-)LPV model with named states, inputs and disturbances: the step map is
    ``A x + B u + Bd d`` (Eq. (1)), one way of writing ``f`` (design §7)."""

    a: MatrixFunction
    b: MatrixFunction
    bd: MatrixFunction
    origin: str | None = None
    """How the matrices were obtained when not written as A/B/Bd (e.g. a linear
    ``model.dynamics``), for :attr:`description_of_map`."""
    enclosure: tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]] | None = None
    """Guaranteed bounds (lower rows, upper rows) of the exact discrete ``[A B Bd]`` where
    the float entries are only their rounded values (a linear ``model.dynamics``: its interval
    Jacobian), for :meth:`matrix_intervals`; ``None``: the entries are the data."""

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
    @property
    def _entry_names(self) -> frozenset[str]:
        """Names the (pruned) matrices read."""
        return self.a.names | self.b.names | self.bd.names

    @property
    def scheduling_states(self) -> tuple[str, ...]:
        """States that appear in the matrices (quasi-LPV scheduling), directly or through
        a definition."""
        return tuple(s for s in self.states if s in self._names_read)

    @property
    def state_dependent(self) -> bool:
        return bool(self.scheduling_states)

    @property
    def zero_order_hold(self) -> bool:
        """Continuous time discretised by exact zero-order hold (``expm`` per point: no
        expression form, no interval form; design §2)."""
        return self.time == "continuous" and self.discretization == "zoh"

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
        if self.discretization == "euler":
            return euler(a, b, bd, t)
        return zero_order_hold(a, np.concatenate([b, bd], axis=2), t, self.n_inputs)

    def _point_step(
        self, params: Mapping[str, float], x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> np.ndarray:
        """One step of Eq. (1) at a point: the (nonlinear) plant for a quasi-LPV model, as
        matrix products (as witnesses were always checked; :meth:`step_batch` may differ
        from it in the last bit)."""
        a, b, bd = self.discrete_matrices(params, x[None, :], 1)
        return np.asarray(a[0] @ x + b[0] @ u + bd[0] @ d, dtype=np.float64)

    @property
    def description_of_map(self) -> str:
        """The analysed map in one sentence, for reports."""
        if self.origin is not None:
            return map_sentence(self, self.origin, timing=False)
        if self.zero_order_hold:
            return "x' = A x + B u + Bd d as given, discretised by exact zero-order hold."
        return map_sentence(self, "x+ = A x + B u + Bd d as given in model.A/B/Bd (Eq. (1))")

    # ------------------------------------------------------------------ the step as a map
    @cached_property
    def step_map(self) -> StepMap:
        """The discrete step ``f(x, u, d) = A x + B u + Bd d`` (Euler: ``x + T (...)``) as
        expression trees (:class:`~ftceval.model.plant.StepMap`, design §7).

        Raises:
            ModelError: for zero-order hold (``expm`` has no expression form).
        """
        if self.zero_order_hold:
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
        return self._map_of(rows)

    @cached_property
    def float_step(self) -> MatrixStep:
        """:class:`MatrixStep`: the step in floats from the discrete matrices."""
        return MatrixStep(self)

    def check_invertible(self, state_box: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """:func:`ftceval.model.checks.check_invertible` of this model.

        Raises:
            ModelError: where ``A`` is singular or ill-conditioned.
        """
        check_invertible(self, state_box)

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
                out.append(interval_backward_enclosure(self, cell, state_box))
            except (EnclosureError, ModelError):
                out.append(sampled_backward_enclosure(self, cell, state_box))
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

    @cached_property
    def _matrix_interval_cache(self) -> dict[tuple[tuple[str, float], ...], tuple[Interval, ...]]:
        """:meth:`matrix_intervals` per parameter point (computed once per verify before)."""
        return {}

    def matrix_intervals(self, params: Mapping[str, float]) -> tuple[Interval, Interval, Interval]:
        """Guaranteed enclosures of the exact discrete ``A, B, Bd`` at a parameter point of a
        model that does not depend on the state (design §2): the float matrices of
        :meth:`discrete_matrices` are these up to rounding (Euler's ``I + T A``, entry
        expressions, ``expm``), which the witness check and the not_tolerant side must
        bound. Zero-order hold by :func:`~.discretisation.zero_order_hold_intervals`; a model
        with an :attr:`enclosure` returns that. Cached per point.

        Raises:
            ModelError: for a state-dependent model; EnclosureError: where an entry has no
            finite enclosure.
        """
        if self.state_dependent:
            raise ModelError("this model depends on the state: no matrices at a point")
        key = tuple(sorted((name, float(v)) for name, v in params.items()))
        cache = self._matrix_interval_cache
        if key not in cache:
            cache[key] = self._matrix_intervals(params)
        a, b, bd = cache[key]
        return a, b, bd

    def _matrix_intervals(self, params: Mapping[str, float]) -> tuple[Interval, Interval, Interval]:
        """:meth:`matrix_intervals`, not cached."""
        if self.enclosure is not None:
            lo, hi = (np.array(side, dtype=np.float64) for side in self.enclosure)
            n, m = self.n_states, self.n_inputs
            columns = (slice(0, n), slice(n, n + m), slice(n + m, lo.shape[1]))
            a, b, bd = (Interval(lo[:, c], hi[:, c]) for c in columns)
            return a, b, bd
        cell = {name: (float(v), float(v)) for name, v in params.items()}
        if not self.zero_order_hold:
            return self._discrete_intervals(cell, None)
        env = interval_environment(
            self.constants, {k: Interval(lo, hi) for k, (lo, hi) in cell.items()}, self.definitions
        )
        a, b, bd = (f.enclose(env, 1) for f in (self.a, self.b, self.bd))
        inputs = Interval(
            np.concatenate([b.lo, bd.lo], axis=-1), np.concatenate([b.hi, bd.hi], axis=-1)
        )
        ad, b_d, bd_d = zero_order_hold_intervals(a, inputs, self.sample_time, self.n_inputs)
        return tuple(Interval(m.lo[0], m.hi[0]) for m in (ad, b_d, bd_d))  # type: ignore[return-value]

    def point_intervals(
        self, x: np.ndarray, cell: Mapping[str, tuple[float, float]]
    ) -> tuple[IntervalMatrix, IntervalMatrix, IntervalMatrix]:
        """``A(x), B(x), Bd(x)`` at a point, as rounding-safe interval matrices."""
        a, b, bd = self._discrete_intervals(cell, (x, x))
        return tuple(IntervalMatrix(m.lo, m.hi) for m in (a, b, bd))  # type: ignore[return-value]

    def interval_inverse(self, matrix: IntervalMatrix) -> IntervalMatrix:
        """:func:`interval_inverse` (kept as a method for callers holding a model)."""
        return interval_inverse(matrix)

    def _state_intervals(
        self, state_box: tuple[np.ndarray, np.ndarray] | None
    ) -> dict[str, Interval]:
        if state_box is None:
            return {}
        return {
            name: Interval(state_box[0][k], state_box[1][k]) for k, name in enumerate(self.states)
        }

    def _piece_intervals(
        self,
        cell: Mapping[str, tuple[float, float]],
        state_box: tuple[np.ndarray, np.ndarray] | None,
    ) -> tuple[list[tuple[tuple[float, float], ...]], Interval, Interval, Interval]:
        """Interval evaluation of the discrete ``A``, ``B``, ``Bd`` over ``MAX_PIECES`` pieces
        of the cell (shared among the parameters), vectorised: the pieces (one
        ``(lo, hi)`` per parameter) and intervals with a leading piece axis."""
        if self.zero_order_hold:
            raise ModelError("zero-order hold has no interval form: use grid samples")
        per_parameter = max(1, int(MAX_PIECES ** (1 / max(len(cell), 1))))
        combos = list(
            itertools.product(*[split_range(lo, hi, per_parameter) for lo, hi in cell.values()])
        ) or [()]
        count = len(combos)
        bound = {
            name: Interval([c[i][0] for c in combos], [c[i][1] for c in combos])
            for i, name in enumerate(cell)
        }
        env = interval_environment(
            self.constants, {**bound, **self._state_intervals(state_box)}, self.definitions
        )
        a, b, bd = (f.enclose(env, count) for f in (self.a, self.b, self.bd))
        if self.time == "continuous":
            a, b, bd = euler_intervals(a, b, bd, self.sample_time)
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
        return hull(a), hull(b), hull(bd)


@dataclass(frozen=True, eq=False)
class MatrixStep:
    """The step of an LPV model in floats (search aids, design §7): the values are
    ``A x + B u + Bd d`` from the discrete matrices (:meth:`LPVModel.discrete_matrices`), for
    every discretisation; the derivatives are the step map's. Zero-order hold has no step map
    (``expm`` has no expression form), but a model using it is LTI per parameter value (a
    state-dependent one cannot use it): ``df/dz`` is then the discrete ``[A, B, Bd]``, dense,
    constant when no parameter schedules the matrices."""

    model: LPVModel

    def values(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """One step of Eq. (1) at ``count`` points: x (count, n), u (count, m), d (count, p)
        or one row each (broadcast); result (count, n)."""
        model = self.model
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        count = x.shape[0]
        u = np.broadcast_to(np.asarray(u, dtype=np.float64), (count, model.n_inputs))
        d = np.broadcast_to(np.asarray(d, dtype=np.float64), (count, model.n_disturbances))
        a, b, bd = model.discrete_matrices(params, x, count)
        return np.asarray(
            np.einsum("kij,kj->ki", a, x)
            + np.einsum("kij,kj->ki", b, u)
            + np.einsum("kij,kj->ki", bd, d),
            dtype=np.float64,
        )

    def jacobians(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``df/dz`` (count, n, n+m+p)."""
        if not self.model.zero_order_hold:
            return self.model.step_map.jacobians(params, x, u, d)
        count = np.atleast_2d(np.asarray(x)).shape[0]
        return np.concatenate(self.model.discrete_matrices(params, None, count), axis=2)

    def linearised_point(
        self, params: Mapping[str, float], x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``f`` (n,) and ``df/dz`` (n, n+m+p) at one point (zero-order hold: the matrix
        product :meth:`LPVModel.step`)."""
        if not self.model.zero_order_hold:
            return self.model.step_map.linearised_point(params, x, u, d)
        jacobian = self.jacobians(params, x[None, :], u[None, :], d[None, :])[0]
        return self.model.step(x, u, d, params), jacobian

    @cached_property
    def structure(self) -> ModelStructure:
        """Which variables each row of the step reads, and how."""
        model = self.model
        if not model.zero_order_hold:
            return model.step_map.structure
        shape = (model.n_states, model.n_states + model.n_inputs + model.n_disturbances)
        constant = np.full(shape, not model.scheduling_parameters)
        return ModelStructure(np.ones(shape, dtype=bool), np.ones(shape, dtype=bool), constant)


# moved to .checks; the old private names stay for tests that import them from here
_condition_bounds = condition_bounds
_norm_condition_bounds = norm_condition_bounds

__all__ = [
    "BALANCED_CONDITION_LIMIT",
    "CONDITION_LIMIT",
    "MAX_PIECES",
    "BackwardEnclosure",
    "Discretization",
    "LPVModel",
    "MatrixFunction",
    "MatrixStep",
    "ModelError",
    "Parameter",
    "TimeDomain",
    "interval_inverse",
    "interval_inverses",
    "prune_expression",
    "scale_free_conditions",
]
