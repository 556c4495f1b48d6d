"""What every plant form shares (the A/B/Bd matrices of Eq. (1) and ``dynamics``
expressions): the fields of a model (named variables, exogenous parameters with their grid
and cells, constants, definitions, time domain; design §2, §9), and the float evaluations
(search aids) and guaranteed enclosures built on the step map (design §7)."""

from __future__ import annotations

import ast
import itertools
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass, field
from functools import cached_property
from typing import Protocol

import numpy as np

from ..sets import IntervalMatrix, Zonotope
from .discretisation import Discretization, TimeDomain
from .expressions import Expression
from .interval import EnclosureError
from .plant import GraphEnclosure, ModelStructure, Params, StepMap, split_range


class ModelError(ValueError):
    """The model cannot be used as given (e.g. ``A`` singular at a grid point)."""


@dataclass(frozen=True)
class Parameter:
    """An exogenous scheduling parameter with its range and grid."""

    name: str
    lower: float
    upper: float
    points: int = 11
    unit: str | None = None

    def grid(self) -> np.ndarray:
        if self.points <= 1 or self.lower == self.upper:
            return (
                np.array([self.lower])
                if self.lower == self.upper
                else np.array([self.lower, self.upper])
            )
        return np.linspace(self.lower, self.upper, self.points)


@dataclass(frozen=True)
class OperatingPoint:
    """The point ``(x0, u0)`` a model in deviation variables is written around (design §9):
    the model's states and inputs are ``x - x0`` and ``u - u0``; bounds, targets, initial
    sets and faults are given for the absolute values and translated by the loader."""

    states: np.ndarray
    inputs: np.ndarray

    def sentence(self, states: tuple[str, ...], inputs: tuple[str, ...]) -> str:
        pairs = [
            *(f"{n}0 = {v:.6g}" for n, v in zip(states, self.states, strict=True)),
            *(f"{n}0 = {v:.6g}" for n, v in zip(inputs, self.inputs, strict=True)),
        ]
        return (
            f"in deviation variables around the operating point {', '.join(pairs)} (states "
            "and inputs are x - x0 and u - u0; bounds, target, initial sets and faults were "
            "given for absolute values and translated, a loss of effectiveness acting on "
            "u0 + du)"
        )


def map_sentence(model: SteppedModel, form: str, timing: bool = True) -> str:
    """The analysed map in one sentence (for reports): its form, the discretisation (unless
    ``timing`` is False: the form says it) and the operating point."""
    parts = [form]
    if not timing:
        pass
    elif model.time == "continuous":
        parts.append(
            f"discretised by forward Euler, x+ = x + T f(x, u, d) with T = {model.sample_time:g}"
        )
    else:
        parts.append("discrete time")
    if model.operating_point is not None:
        parts.append(model.operating_point.sentence(model.states, model.inputs))
    return "; ".join(parts) + "."


class FloatStep(Protocol):
    """The step evaluated in floats, vectorised over ``count`` points (search aids, never
    enclosures; design §7): what :class:`~ftceval.model.plant.StepMap` provides, and what a
    model form that evaluates its step otherwise provides instead
    (:class:`~ftceval.model.lpv.MatrixStep`)."""

    def values(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``f`` (count, n)."""

    def jacobians(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``df/dz`` (count, n, n+m+p)."""

    def linearised_point(
        self, params: Mapping[str, float], x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``f`` (n,) and ``df/dz`` (n, n+m+p) at one point."""

    @property
    def structure(self) -> ModelStructure:
        """Which variables each row of the step reads, and how."""


@dataclass(frozen=True)
class SteppedModel:
    """What every model form shares (the base of the frozen model dataclasses): the named
    variables, the parameters with their grid and cells, the constants and definitions the
    entries read, the time domain (design §2, §9), and the step map's float evaluations and
    enclosures. A model form adds what it is written with and ``step_map``. The fields after
    ``disturbances`` are keyword-only, so that a form's own fields follow the names."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    _: KW_ONLY
    parameters: tuple[Parameter, ...] = ()
    constants: Mapping[str, float] = field(default_factory=dict)
    definitions: tuple[tuple[str, Expression], ...] = ()
    time: TimeDomain = "discrete"
    discretization: Discretization = "euler"
    sample_time: float = 1.0
    units: Mapping[str, str] = field(default_factory=dict)
    operating_point: OperatingPoint | None = None

    @property
    def step_map(self) -> StepMap:
        raise NotImplementedError

    @property
    def _entry_names(self) -> frozenset[str]:
        """The names the model form's own entries read (its matrices, or its rows)."""
        raise NotImplementedError

    @cached_property
    def _names_read(self) -> frozenset[str]:
        """Names the entries read, directly or through a definition."""
        used = set(self._entry_names)
        for name, expression in reversed(self.definitions):
            if name in used:
                used |= expression.names
        return frozenset(used)

    @property
    def scheduling_parameters(self) -> tuple[str, ...]:
        """Exogenous parameters the entries read (an LPV model's after pruning identically
        zero terms): none means every grid point has the same step."""
        return tuple(p.name for p in self.parameters if p.name in self._names_read)

    def _map_of(self, rows: tuple[ast.expr, ...]) -> StepMap:
        """The step map with these ``rows`` (one expression tree per state) over this
        model's variables, scheduling parameters, constants and definitions."""
        return StepMap(
            self.states,
            self.inputs,
            self.disturbances,
            self.scheduling_parameters,
            dict(self.constants),
            self.definitions,
            rows,
        )

    @property
    def float_step(self) -> FloatStep:
        """The step in floats behind :meth:`step_batch`, :meth:`jacobians_at`,
        :meth:`linearised_point` and :attr:`structure`: the step map, unless the model form
        evaluates its step otherwise."""
        return self.step_map

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)

    @property
    def n_disturbances(self) -> int:
        return len(self.disturbances)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def parameter_grid(self) -> dict[str, np.ndarray]:
        """Cartesian product of the parameter grids: name -> values (k,)."""
        if not self.parameters:
            return {}
        grids = [p.grid() for p in self.parameters]
        mesh = np.meshgrid(*grids, indexing="ij")
        return {p.name: m.reshape(-1) for p, m in zip(self.parameters, mesh, strict=True)}

    def grid_size(self) -> int:
        return int(np.prod([len(p.grid()) for p in self.parameters])) if self.parameters else 1

    def graph_enclosure(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        cell: Mapping[str, tuple[float, float]],
    ) -> GraphEnclosure:
        """Guaranteed mean-value enclosures of one step over boxes of ``z = (x, u, d)``
        (shape (count, n+m+p)) and the parameter ``cell`` (design §7,
        :meth:`StepMap.graph_enclosure`): vectorised over the boxes, cached where they
        repeat.

        Raises:
            ModelError: for zero-order hold; EnclosureError: where a box has no finite
                enclosure.
        """
        return self.step_map.graph_enclosure(lower, upper, cell)

    def parameter_cells(self, refinement: int = 1) -> list[dict[str, tuple[float, float]]]:
        """The grid cells: consecutive grid values of every parameter, each split into
        ``refinement`` equal sub-cells (a single degenerate cell per parameter whose grid has
        one point). The cells cover the whole parameter range."""
        per_parameter = []
        for p in self.parameters:
            g = p.grid()
            pairs = (
                [(float(g[0]), float(g[0]))]
                if len(g) == 1
                else [
                    piece
                    for lo, hi in zip(g[:-1].tolist(), g[1:].tolist(), strict=True)
                    for piece in split_range(lo, hi, refinement)
                ]
            )
            per_parameter.append([(p.name, pair) for pair in pairs])
        return [dict(combo) for combo in itertools.product(*per_parameter)]

    def step_enclosure(
        self,
        x: Zonotope,
        u: np.ndarray,
        d: tuple[np.ndarray, np.ndarray],
        cell: Mapping[str, tuple[float, float]],
    ) -> Zonotope:
        """Guaranteed enclosure of ``{f(x, u, d) : x in X, d in D}`` for one step of Eq. (1)
        with a fixed input (mean-value form over the box hull of ``X`` times ``D``,
        :meth:`graph_enclosure`, design §7):

            f(x, d) ∈ [f(ĉ, u, d̂)] + [J_x](x - ĉ) + [J_d](d - d̂),

        ``ĉ, d̂`` the box centres. Exact for a map affine in ``x`` with constant ``J``; far
        tighter than boxing ``B(x) u`` when ``B`` depends on the state. Discrete or Euler.

        Raises:
            ModelError: for ZOH; EnclosureError: where an entry has no interval enclosure,
            or the enclosure over the box overflows.
        """
        lo, hi = x.interval_hull()
        d_lo, d_hi = (np.asarray(v, dtype=np.float64) for v in d)
        u = np.asarray(u, dtype=np.float64)
        graph = self.graph_enclosure(
            np.concatenate([lo, u, d_lo])[None], np.concatenate([hi, u, d_hi])[None], cell
        )
        parts = (graph.value_lo, graph.value_hi, graph.jacobian_lo, graph.jacobian_hi)
        if not all(np.all(np.isfinite(part)) for part in parts):
            raise EnclosureError("the step's enclosure over this box is not finite (overflow)")
        n, m = self.n_states, self.n_inputs
        centre: np.ndarray = graph.centre[0]
        jacobian_x = IntervalMatrix(graph.jacobian_lo[0, :, :n], graph.jacobian_hi[0, :, :n])
        shifted: Zonotope = x + (-centre[:n])
        out = Zonotope.from_bounds(graph.value_lo[0], graph.value_hi[0]) + (jacobian_x @ shifted)
        if self.n_disturbances and np.any(d_hi > d_lo):
            d_c = centre[n + m :]
            jacobian_d = IntervalMatrix(
                graph.jacobian_lo[0, :, n + m :], graph.jacobian_hi[0, :, n + m :]
            )
            out = out + (jacobian_d @ Zonotope.from_bounds(d_lo - d_c, d_hi - d_c))
        return out

    def jacobian_enclosure(
        self,
        state_box: tuple[np.ndarray, np.ndarray],
        cell: Mapping[str, tuple[float, float]],
        input_box: tuple[np.ndarray, np.ndarray],
        disturbance_box: tuple[np.ndarray, np.ndarray],
    ) -> IntervalMatrix:
        """Guaranteed enclosure of ``df/dx`` of the discrete step over the boxes: the state
        columns of :meth:`StepMap.jacobian_enclosure` (symbolic derivatives evaluated in
        interval arithmetic, cached where the boxes repeat).

        Raises:
            ModelError: for ZOH; EnclosureError: where an entry has no interval enclosure.
        """
        boxes = (state_box, input_box, disturbance_box)
        lower = np.concatenate([np.asarray(b[0], dtype=np.float64) for b in boxes])
        upper = np.concatenate([np.asarray(b[1], dtype=np.float64) for b in boxes])
        jacobian_lo, jacobian_hi = self.step_map.jacobian_enclosure(lower[None], upper[None], cell)
        n = self.n_states
        return IntervalMatrix(jacobian_lo[0, :, :n], jacobian_hi[0, :, :n])

    def jacobian_at(
        self,
        params: Mapping[str, np.ndarray | float],
        states: np.ndarray,
        inputs: np.ndarray,
        disturbance: np.ndarray,
    ) -> np.ndarray:
        """``df/dx`` of the discrete step at ``count`` points: the first part of
        :meth:`jacobians_at` (count, n, n)."""
        return self.jacobians_at(params, states, inputs, disturbance)[0]

    def step_batch(
        self,
        params: Mapping[str, np.ndarray | float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> np.ndarray:
        """One step at ``count`` points in floats, vectorised: x (count, n), u (count, m),
        d (count, p), or one row each (broadcast); result (count, n)."""
        return self.float_step.values(params, x, u, d)

    def step(
        self,
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
        params: Mapping[str, float] | None = None,
    ) -> np.ndarray:
        """One step at a point: the plant a witness is simulated on (:meth:`_point_step`)."""
        return self._point_step(params or {}, np.asarray(x), np.asarray(u), np.asarray(d))

    def _point_step(
        self, params: Mapping[str, float], x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> np.ndarray:
        """:meth:`step`: the float step at one point, unless the model form simulates its
        plant otherwise."""
        out: np.ndarray = self.step_batch(params, x[None, :], u[None, :], d[None, :])[0]
        return out

    def jacobians_at(
        self,
        params: Mapping[str, np.ndarray | float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``df/dx`` (count, n, n) and ``df/du`` (count, n, m) at ``count`` points (float
        arithmetic, vectorised; a search aid: :meth:`graph_enclosure` is the guarantee)."""
        jacobian = self.float_step.jacobians(params, x, u, d)
        n = len(self.states)
        return jacobian[:, :, :n], jacobian[:, :, n : n + len(self.inputs)]

    def linearised_point(
        self,
        params: Mapping[str, float],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The step (n,) with ``df/dx`` (n, n) and ``df/du`` (n, m) at one point, from one
        evaluation of the step map in Python floats (:meth:`StepMap.linearised_point`; a
        search aid: a witness rollout and its sensitivities)."""
        values, jacobian = self.float_step.linearised_point(params, x, u, d)
        n = len(self.states)
        return values, jacobian[:, :n], jacobian[:, n : n + len(self.inputs)]

    @property
    def structure(self) -> ModelStructure:
        """Which variables each row of the step reads, and how."""
        return self.float_step.structure
