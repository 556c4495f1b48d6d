"""The ``model`` block of a scenario file compiled into a model (design §2, §9): matrices
``A(rho, x)``, ``B``, ``Bd`` of safe expressions (an :class:`~ftceval.model.LPVModel`), or
``dynamics: {x: "f(x, u, d, rho)"}`` (a :class:`~ftceval.model.DynamicsModel`; exactly
linear dynamics become an LTI :class:`~ftceval.model.LPVModel`), with constants,
definitions, parameters and the operating point. Every problem is recorded on the
:class:`~.checks.Collector`, located at its field.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import (
    FUNCTIONS_AND_CONSTANTS,
    DynamicsModel,
    Expression,
    ExpressionError,
    LPVModel,
    MatrixFunction,
    OperatingPoint,
    Parameter,
    compile_expression,
    linear_form,
)
from ..model.expressions import Cost, expression_cost
from .checks import Collector, check_cost, check_vector
from .scenario import Model
from .schema import ModelSpec, ScenarioSpec
from .yaml_nodes import Path


def _names(variables: Iterable[Any]) -> list[str]:
    return [v if isinstance(v, str) else v.name for v in variables]


def _units(variables: Iterable[Any]) -> dict[str, str]:
    return {v.name: v.unit for v in variables if not isinstance(v, str) and v.unit}


def _matrix(
    c: Collector,
    path: Path,
    rows: list[list[float | str]],
    shape: tuple[int, int],
    allowed: frozenset[str],
    costs: dict[str, Cost],
    what: str,
) -> MatrixFunction | None:
    if len(rows) != shape[0] or any(len(r) != shape[1] for r in rows):
        lengths = [len(r) for r in rows]
        c.error(
            path, f"{what} must be {shape[0]}x{shape[1]}, got {len(rows)} rows of lengths {lengths}"
        )
        return None
    entries: list[tuple[float | Expression, ...]] = []
    ok = True
    for i, row in enumerate(rows):
        out_row: list[float | Expression] = []
        for j, entry in enumerate(row):
            if isinstance(entry, str):
                try:
                    compiled = compile_expression(entry, allowed)
                except ExpressionError as error:
                    column = (
                        f" (at character {error.column + 1})" if error.column is not None else ""
                    )
                    c.error((*path, i, j), f"bad expression {_shown(entry)}: {error}{column}")
                    ok = False
                    continue
                if not check_cost(c, (*path, i, j), expression_cost(compiled, costs)):
                    ok = False
                    continue
                out_row.append(_constant(compiled) if compiled.is_constant else compiled)
            else:
                out_row.append(float(entry))
        entries.append(tuple(out_row))
    return MatrixFunction(tuple(entries)) if ok else None


def _shown(text: str, limit: int = 60) -> str:
    """``repr`` of a user's text, shortened for a one-line message."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


def _constant(expression: Expression) -> float:
    """The value of a constant entry; non-finite values are caught with the grid check."""
    with np.errstate(all="ignore"):
        return float(expression.evaluate({}))


def build_model(c: Collector, spec: ScenarioSpec) -> Model | None:
    m: ModelSpec = spec.model
    states, inputs, disturbances = _names(m.states), _names(m.inputs), _names(m.disturbances)
    declared: dict[str, Path] = {}
    path: Path
    for group, names in (
        ("states", states),
        ("inputs", inputs),
        ("disturbances", disturbances),
    ):
        for k, name in enumerate(names):
            path = ("model", group, k)
            if name in declared:
                c.error(path, f"name {name!r} is declared twice")
            declared[name] = path
    for name in list(m.constants) + list(spec.parameters):
        path = ("model", "constants", name) if name in m.constants else ("parameters", name)
        if name in declared:
            c.error(path, f"name {name!r} is already used", key=True)
        declared[name] = path
    for name, path in declared.items():
        if name in FUNCTIONS_AND_CONSTANTS or name == "t":
            c.error(path, f"name {name!r} is reserved (a function, a constant or time)")
    if m.time == "continuous" and (m.discretization is None or m.sample_time is None):
        c.error(("model",), "a continuous-time model needs discretization and sample_time")
    if m.time == "discrete" and m.discretization is not None:
        c.error(("model", "discretization"), "discretization applies to continuous time only")
    written_as = _model_form(c, m)
    if written_as is None:
        return None
    # the LPV matrices' columns are the inputs and disturbances; dynamics read them by name
    variables = frozenset(inputs) | frozenset(disturbances) if written_as == "dynamics" else set()
    allowed = frozenset(m.constants) | frozenset(spec.parameters) | frozenset(states) | variables
    definitions: list[tuple[str, Expression]] = []
    costs: dict[str, Cost] = {}
    for name, text in m.definitions.items():
        path = ("model", "definitions", name)
        if name in declared or name in FUNCTIONS_AND_CONSTANTS or name == "t":
            c.error(path, f"name {name!r} is already used or reserved", key=True)
            continue
        try:
            expression = compile_expression(text, allowed)
        except ExpressionError as error:
            c.error(path, f"bad expression {_shown(text)}: {error}")
            continue
        finally:
            allowed = allowed | {name}
        cost = expression_cost(expression, costs)
        accepted = check_cost(c, path, cost)
        if accepted:
            definitions.append((name, expression))
        # a refused definition counts as a plain name: its dependants are not refused again
        costs[name] = cost if accepted else Cost(1, 1.0)
    parameters = []
    for name, p in spec.parameters.items():
        if p.range[0] > p.range[1]:
            c.error(
                ("parameters", name, "range"), "range must be [lower, upper] with lower <= upper"
            )
        parameters.append(Parameter(name, p.range[0], p.range[1], p.points, p.unit))
    point = _operating_point(c, m, len(states), len(inputs))
    units = {**_units(m.states), **_units(m.inputs), **_units(m.disturbances)}
    units.update({k: v.unit for k, v in spec.parameters.items() if v.unit})
    common: dict[str, Any] = {
        "states": tuple(states),
        "inputs": tuple(inputs),
        "disturbances": tuple(disturbances),
        "parameters": tuple(parameters),
        "constants": dict(m.constants),
        "definitions": tuple(definitions),
        "time": m.time,
        "discretization": m.discretization or "euler",
        "sample_time": m.sample_time or 1.0,
        "units": units,
        "operating_point": point,
    }
    parts = _Declared(allowed, costs, common)
    if written_as == "dynamics":
        return _dynamics_model(c, spec, parts)
    return _lpv_model(c, spec, parts)


def _model_form(c: Collector, m: ModelSpec) -> str | None:
    """``"dynamics"`` or ``"matrices"``: exactly one form, A and B together."""
    matrices = [k for k in ("A", "B", "Bd") if getattr(m, k) is not None]
    if m.dynamics is not None and matrices:
        c.error(
            ("model", "dynamics"),
            f"give either dynamics or the matrices A/B/Bd, not both (found {', '.join(matrices)})",
            key=True,
        )
        return None
    if m.dynamics is not None:
        if m.time == "continuous" and m.discretization == "zoh":
            c.error(
                ("model", "discretization"),
                "zero-order hold is not available for dynamics (no closed form for a nonlinear "
                "f): use euler, or give the discrete map with time: discrete",
            )
            return None
        return "dynamics"
    missing = [k for k in ("A", "B") if getattr(m, k) is None]
    if len(missing) == 2:
        c.error(("model",), "give the plant: dynamics (one expression per state), or A and B")
        return None
    if missing:
        c.error(("model",), f"{missing[0]} is missing: A and B go together")
        return None
    return "matrices"


def _operating_point(c: Collector, m: ModelSpec, n: int, nu: int) -> OperatingPoint | None:
    point = m.operating_point
    if point is None:
        return None
    path: Path = ("model", "operating_point")
    ok = check_vector(c, (*path, "states"), point.states, n, "operating point state")
    ok = check_vector(c, (*path, "inputs"), point.inputs, nu, "operating point input") and ok
    if not ok:
        return None
    return OperatingPoint(np.array(point.states, dtype=float), np.array(point.inputs, dtype=float))


def _warn_unused_parameters(c: Collector, spec: ScenarioSpec, used: set[str]) -> None:
    for name in spec.parameters:
        if name not in used:
            c.warn(("parameters", name), f"parameter {name!r} appears in no matrix or dynamics")


def _read_through(definitions: Iterable[tuple[str, Expression]], used: set[str]) -> set[str]:
    for _, expression in reversed(list(definitions)):
        used |= expression.names
    return used


@dataclass(frozen=True)
class _Declared:
    """What both model forms are built from: the names an expression may use, their costs,
    and the keyword arguments common to :class:`LPVModel` and :class:`DynamicsModel`."""

    allowed: frozenset[str]
    costs: dict[str, Cost]
    common: dict[str, Any]


def _lpv_model(c: Collector, spec: ScenarioSpec, declared: _Declared) -> LPVModel | None:
    m, allowed, costs, common = spec.model, declared.allowed, declared.costs, declared.common
    n, nu, nd = len(common["states"]), len(common["inputs"]), len(common["disturbances"])
    assert m.A is not None and m.B is not None  # _model_form
    a = _matrix(c, ("model", "A"), m.A, (n, n), allowed, costs, "A")
    b = _matrix(c, ("model", "B"), m.B, (n, nu), allowed, costs, "B")
    if nd and m.Bd is None:
        c.error(("model",), "disturbances are declared: give Bd")
        return None
    if not nd and m.Bd is not None:
        c.error(("model", "Bd"), "Bd is given but no disturbances are declared")
        return None
    bd = (
        _matrix(c, ("model", "Bd"), m.Bd, (n, nd), allowed, costs, "Bd")
        if m.Bd is not None
        else MatrixFunction(tuple(() for _ in range(n)))
    )
    if a is None or b is None or bd is None or c.errors:
        return None
    _warn_unused_parameters(
        c, spec, _read_through(common["definitions"], set(a.names | b.names | bd.names))
    )
    model = LPVModel(a=a, b=b, bd=bd, **common)
    if model.state_dependent and m.time == "continuous" and m.discretization == "zoh":
        c.error(
            ("model", "discretization"),
            "zero-order hold is not supported for a quasi-LPV model (states appear in the "
            "matrices): use euler, or discretise by hand and give time: discrete",
        )
        return None
    return model


def _dynamics_model(c: Collector, spec: ScenarioSpec, declared: _Declared) -> Model | None:
    """One compiled expression per state; a model that is exactly linear becomes an LTI
    :class:`LPVModel` (:func:`~ftceval.model.linear_form`)."""
    dynamics, common = spec.model.dynamics, declared.common
    assert dynamics is not None  # _model_form
    states = common["states"]
    rows: dict[str, Expression] = {}
    for name, text in dynamics.items():
        path: Path = ("model", "dynamics", name)
        if name not in states:
            c.error(path, f"unknown state {name!r} (states: {', '.join(states)})", key=True)
            continue
        try:
            compiled = compile_expression(text, declared.allowed)
        except ExpressionError as error:
            column = f" (at character {error.column + 1})" if error.column is not None else ""
            c.error(path, f"bad expression {_shown(text)}: {error}{column}")
            continue
        if check_cost(c, path, expression_cost(compiled, declared.costs)):
            rows[name] = compiled
    missing = [s for s in states if s not in dynamics]
    if missing:
        c.error(
            ("model", "dynamics"),
            f"no expression for state(s) {', '.join(missing)}: give one per state",
        )
    if c.errors:
        return None
    used: set[str] = set()
    for row in rows.values():
        used |= row.names
    _warn_unused_parameters(c, spec, _read_through(common["definitions"], used))
    model = DynamicsModel(rows=tuple(rows[s] for s in states), **common)
    try:
        linear = linear_form(model)
    except ExpressionError as error:  # a derivative that cannot be formed
        c.error(("model", "dynamics"), str(error))
        return None
    return model if linear is None else linear
