"""Plants written as ``f`` directly: one expression per state (``model.dynamics``), a discrete
map ``x+ = f(x, u, d)`` or a continuous-time right-hand side ``x' = f(x, u, d)`` discretised
by forward Euler, ``x+ = x + T f`` (the paper's discretisation). The A/B/Bd form of Eq. (1)
is one way of writing the same map (design §7); both forms share the step-map enclosures of
:mod:`ftceval.model.plant`.

A model whose step is exactly linear (constant Jacobian, ``f(0) = 0`` guaranteed by interval
evaluation) becomes an :class:`~ftceval.model.lpv.LPVModel` (:func:`linear_form`), so that
it gets the exact LTI backward steps.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NoReturn

import numpy as np

from .base import ModelError, SteppedModel, map_sentence
from .expressions import Expression
from .interval import EnclosureError
from .lpv import LPVModel, MatrixFunction
from .plant import StepMap


def _lpv_only(what: str) -> ModelError:
    return ModelError(
        f"{what} exists for the A/B/Bd form only; this analysis step has not been ported to "
        "models written as model.dynamics (it needs the step-map API of design §7)"
    )


def _unavailable(what: str) -> Callable[..., NoReturn]:
    """A method of the A/B/Bd form that a model written as ``dynamics`` lacks: it raises
    :func:`_lpv_only`'s error, whatever the arguments."""

    def method(self: object, *args: object, **kwargs: object) -> NoReturn:
        raise _lpv_only(what)

    return method


@dataclass(frozen=True)
class DynamicsModel(SteppedModel):
    """A plant given by ``rows``: ``f_i`` per state (discrete time) or the time derivative
    (continuous time, forward Euler with ``sample_time``). The names and attributes that
    downstream code reads are those of :class:`~ftceval.model.lpv.LPVModel`."""

    rows: tuple[Expression, ...]

    def __post_init__(self) -> None:
        if len(self.rows) != len(self.states):
            raise ModelError(f"{len(self.rows)} dynamics rows for {len(self.states)} states")
        if self.time == "continuous" and self.discretization != "euler":
            raise ModelError(
                "dynamics in continuous time are discretised by forward Euler only (zero-order "
                "hold has no closed form for a nonlinear f)"
            )

    @cached_property
    def step_map(self) -> StepMap:
        """``f`` as given (discrete) or ``x + T f`` (continuous, Euler)."""
        trees = []
        for state, row in zip(self.states, self.rows, strict=True):
            tree = row._tree
            if self.time == "continuous":
                scaled = ast.BinOp(ast.Constant(float(self.sample_time)), ast.Mult(), tree)
                tree = ast.BinOp(ast.Name(state, ast.Load()), ast.Add(), scaled)
            trees.append(tree)
        return self._map_of(tuple(trees))

    @property
    def _entry_names(self) -> frozenset[str]:
        """Names the rows read."""
        return frozenset().union(*(row.names for row in self.rows))

    @property
    def scheduling_states(self) -> tuple[str, ...]:
        """States that the Jacobian reads (where the map is not affine in the variables)."""
        return tuple(s for s in self.states if s in self.step_map.jacobian_reads)

    @property
    def state_dependent(self) -> bool:
        """Always True: a nonlinear map is handled like a quasi-LPV one downstream (a linear
        one became an LPV model, :func:`linear_form`)."""
        return True

    # -------------------------------------------- LPV-only API: not available for dynamics
    # Downstream code written for the A/B/Bd form calls these; they raise ModelError (which
    # assess reports as a model error) instead of an AttributeError, until that code uses
    # the step-map API (graph_enclosure, step_batch, jacobians_at).
    @property
    def a(self) -> MatrixFunction:
        raise _lpv_only("A")

    @property
    def b(self) -> MatrixFunction:
        raise _lpv_only("B")

    @property
    def bd(self) -> MatrixFunction:
        raise _lpv_only("Bd")

    discrete_matrices = _unavailable("discrete_matrices")
    matrix_intervals = _unavailable("matrix_intervals")
    backward_enclosures = _unavailable("backward_enclosures (the Eq. (5) step needs A^-1)")
    point_intervals = _unavailable("point_intervals")

    @property
    def _state_derivatives(self) -> tuple[tuple[MatrixFunction, ...], ...]:
        raise _lpv_only("the derivatives of A, B, Bd")

    @property
    def description_of_map(self) -> str:
        derivative = "x' = f(x, u, d)" if self.time == "continuous" else "x+ = f(x, u, d)"
        return map_sentence(self, f"{derivative} as written in model.dynamics")


ZERO = 1e-300  # |f(0)| below this counts as 0 (the outward rounding of an exact 0)


def linear_form(model: DynamicsModel) -> LPVModel | None:
    """The same map as an LTI :class:`LPVModel` when it is linear: every Jacobian entry a
    number (:attr:`ModelStructure.constant`, so the map is affine) and ``f(0) = 0``: its
    interval enclosure at 0 within ``ZERO`` over every parameter value (an offset below
    1e-300 is dropped, far below the rounding of the matrix entries) and its float value
    exactly 0 at every grid point. The matrices are the float values of the
    constant derivatives (the rounding an A/B/Bd file written with the same numbers has);
    their interval enclosure at 0 (the exact derivatives, e.g. ``1 + T a`` of Euler, which
    the floats round) is the model's :attr:`~.lpv.LPVModel.enclosure`, so that its
    ``matrix_intervals`` is a true enclosure (design §2). ``None`` when the map is not
    linear."""
    n, m, p = model.n_states, model.n_inputs, model.n_disturbances
    if not model.structure.constant.all():
        return None
    cell = {q.name: (q.lower, q.upper) for q in model.parameters}
    zero = np.zeros((1, n + m + p))
    try:
        origin = model.graph_enclosure(zero, zero, cell)
    except EnclosureError:
        return None
    # interval arithmetic rounds an exact 0 outward to subnormals: accept those, with the
    # float value exactly 0 at every grid point
    if np.any(np.abs(origin.value_lo) > ZERO) or np.any(np.abs(origin.value_hi) > ZERO):
        return None
    grid, count = model.parameter_grid(), model.grid_size()
    x, u, d = (np.zeros((count, k)) for k in (n, m, p))
    if np.any(model.step_batch(grid, x, u, d) != 0.0):
        return None
    params = {q.name: q.lower for q in model.parameters}
    jacobian = model.step_map.jacobians(params, x[:1], u[:1], d[:1])[0]

    def matrix(columns: slice) -> MatrixFunction:
        return MatrixFunction(_rows(jacobian[:, columns]))

    return LPVModel(
        states=model.states,
        inputs=model.inputs,
        disturbances=model.disturbances,
        a=matrix(slice(0, n)),
        b=matrix(slice(n, n + m)),
        bd=matrix(slice(n + m, n + m + p)),
        parameters=model.parameters,
        constants=model.constants,
        time="discrete",
        sample_time=model.sample_time,
        units=model.units,
        operating_point=model.operating_point,
        enclosure=(_rows(origin.jacobian_lo[0]), _rows(origin.jacobian_hi[0])),
        origin=(
            "model.dynamics is exactly linear (constant Jacobian, f(0) = 0): analysed as the "
            "LTI system x+ = A x + B u + Bd d with A, B, Bd its Jacobian"
            + (
                f" (forward Euler with T = {model.sample_time:g} included)"
                if model.time == "continuous"
                else ""
            )
        ),
    )


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    """A matrix as rows of floats (hashable, for a frozen model)."""
    return tuple(tuple(float(v) for v in row) for row in matrix)


__all__ = ["DynamicsModel", "linear_form"]
