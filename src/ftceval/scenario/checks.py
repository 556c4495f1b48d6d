"""Cross-field checks of a scenario file, and the located problems they report.

:mod:`ftceval.scenario.schema` checks structure and types; the checks here need several
fields at once: vector lengths against the named states, inputs and disturbances, bound
order, sets given in exactly one form, expression costs, the model's values on the
constraint boxes (finite, ``A`` invertible unless the constrained-zonotope step needs no
inverse, forward Euler plausible), and the ``sweep`` block against the faults. Each check
records :class:`Problem` s on a :class:`Collector`, located at the file position of the
field (``file:line:column: field.path: message``), so that every problem of a file is
reported at once.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..boxes import Box
from ..model import DynamicsModel, LPVModel, ModelError
from ..model.expressions import Cost
from ..text import printable
from .limits import ceiling
from .scenario import Case, Model
from .schema import DisturbancePiece, ScenarioSpec, SetSpec
from .yaml_nodes import Document, Path, Position

MAX_MAGNITUDE = 1e12  # numbers beyond this overflow the set arithmetic: rescale the units
MAX_EXPANDED_DEPTH = 100  # nesting with the definitions expanded (evaluation recursion)
MAX_DEGREE = 64  # polynomial-degree estimate of an entry (repeated squaring doubles it)
EULER_STIFFNESS = 2.0  # sample_time * max|eig(A_c)| beyond which forward Euler is suspect


@dataclass(frozen=True)
class Problem:
    """One error or warning, located in the file."""

    source: str
    position: Position
    path: Path
    message: str
    level: str = "error"

    def __str__(self) -> str:
        where = ".".join(str(p) for p in self.path)
        prefix = f"{self.source}:{self.position.line}:{self.position.column}"
        label = "" if self.level == "error" else f"{self.level}: "
        return printable(f"{prefix}: {label}{where + ': ' if where else ''}{self.message}")


class ScenarioError(ValueError):
    """A scenario file is invalid; ``problems`` lists every error found."""

    def __init__(self, problems: list[Problem]) -> None:
        super().__init__("\n".join(str(p) for p in problems))
        self.problems = problems


@dataclass
class Collector:
    """The problems found in one file, located through its parsed ``document``."""

    source: str
    document: Document
    problems: list[Problem] = field(default_factory=list)

    def locate(self, path: Path, key: bool = False) -> Position:
        if key and path in self.document.keys:
            return self.document.keys[path]
        for cut in range(len(path), -1, -1):
            if path[:cut] in self.document.values:
                return self.document.values[path[:cut]]
        return Position(1, 1)

    def error(self, path: Path, message: str, key: bool = False) -> None:
        self.problems.append(Problem(self.source, self.locate(path, key), path, message))

    def warn(self, path: Path, message: str) -> None:
        self.problems.append(Problem(self.source, self.locate(path), path, message, "warning"))

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.level == "error"]


def dedupe(problems: list[Problem]) -> list[Problem]:
    """``problems`` without repeats, in order."""
    seen, out = set(), []
    for p in problems:
        key = (p.position, p.path, p.message)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def check_vector(
    c: Collector, path: Path, values: list[float] | None, length: int, what: str
) -> bool:
    if values is None:
        return False
    if len(values) != length:
        c.error(
            path, f"{what} must have {length} entries (one per {_kind(what)}), got {len(values)}"
        )
        return False
    return check_magnitudes(c, path, values)


def check_magnitudes(c: Collector, path: Path, values: Iterable[float]) -> bool:
    """Numbers within :data:`MAX_MAGNITUDE`: 1e300 is finite, but its square is not."""
    for k, v in enumerate(values):
        if abs(v) > MAX_MAGNITUDE:
            c.error((*path, k), f"{v:g} is beyond the limit of {MAX_MAGNITUDE:g} in magnitude")
            return False
    return True


def _kind(what: str) -> str:
    return "input" if "input" in what else "disturbance" if "disturbance" in what else "state"


def check_bounds(
    c: Collector, path: Path, lower: list[float], upper: list[float], length: int, what: str
) -> Box | None:
    ok = check_vector(c, (*path, "lower"), lower, length, f"{what} lower bound")
    ok = check_vector(c, (*path, "upper"), upper, length, f"{what} upper bound") and ok
    if not ok:
        return None
    bad = [i for i in range(length) if lower[i] > upper[i]]
    for i in bad:
        c.error((*path, "lower", i), f"lower bound {lower[i]:g} exceeds upper bound {upper[i]:g}")
    return None if bad else Box(np.array(lower, dtype=float), np.array(upper, dtype=float))


def set_box(c: Collector, path: Path, spec: SetSpec, n: int) -> Box | None:
    forms = [
        name
        for name, present in (
            ("point", spec.point is not None),
            ("center/radius", spec.center is not None or spec.radius is not None),
            ("lower/upper", spec.lower is not None or spec.upper is not None),
        )
        if present
    ]
    if len(forms) != 1:
        c.error(path, "give exactly one of: point, center with radius, lower with upper")
        return None
    if spec.point is not None:
        if not check_vector(c, (*path, "point"), spec.point, n, "point"):
            return None
        p = np.array(spec.point, dtype=float)
        return Box(p, p.copy())
    if spec.lower is not None or spec.upper is not None:
        if spec.lower is None or spec.upper is None:
            c.error(path, "lower and upper go together")
            return None
        return check_bounds(c, path, spec.lower, spec.upper, n, "set")
    if spec.center is None or spec.radius is None:
        c.error(path, "center and radius go together")
        return None
    if not check_vector(c, (*path, "center"), spec.center, n, "center"):
        return None
    radius = (
        np.broadcast_to(np.array(spec.radius, dtype=float), (n,))
        if isinstance(spec.radius, float | int)
        else np.array(spec.radius, dtype=float)
    )
    if radius.shape != (n,):
        c.error((*path, "radius"), f"radius must be a number or {n} numbers")
        return None
    if np.any(radius < 0):
        c.error((*path, "radius"), "radius must be >= 0")
        return None
    if not check_magnitudes(c, (*path, "radius"), radius.tolist()):
        return None
    center = np.array(spec.center, dtype=float)
    return Box(center - radius, center + radius)


def check_cost(c: Collector, path: Path, cost: Cost) -> bool:
    """Refuse an expression whose evaluation would recurse too deeply or blow up."""
    if cost.depth > MAX_EXPANDED_DEPTH:
        c.error(
            path,
            f"nested {cost.depth} levels deep with its definitions expanded, beyond the limit "
            f"of {MAX_EXPANDED_DEPTH} (shorten the chain of definitions)",
        )
        return False
    if cost.degree > MAX_DEGREE:
        c.error(
            path,
            f"degree about {cost.degree:.3g} with its definitions expanded, beyond the limit "
            f"of {MAX_DEGREE} (products of definitions multiply degrees)",
        )
        return False
    return True


def check_replay_disturbance(c: Collector, pieces: list[DisturbancePiece], nd: int) -> None:
    """``mpc.disturbance``: one value per disturbance, pieces from 0 s in increasing time."""
    for k, piece in enumerate(pieces):
        path: Path = ("mpc", "disturbance", k)
        check_vector(c, (*path, "value"), piece.value, nd, "disturbance value")
        if k == 0 and piece.at != 0:
            c.error((*path, "at"), "the first piece must start at 0 s")
        if k > 0 and piece.at <= pieces[k - 1].at:
            c.error((*path, "at"), "pieces must start at increasing times")


def needs_no_inverse(model: LPVModel, sets: str, semantics: str) -> bool:
    """Whether the backward step never inverts ``A``: constrained zonotopes (the step of
    design §5 with the forward matrices) on systems that are LTI, i.e. matrices that read
    no state and either no scheduling parameter or one frozen grid point each (design §2)."""
    frozen = semantics == "frozen" or not model.scheduling_parameters
    return sets == "constrained" and not model.state_dependent and frozen


def check_model_values(
    c: Collector, model: LPVModel, states: Box, sets: str = "zonotope", semantics: str = "varying"
) -> None:
    """Every matrix entry finite and at most :data:`MAX_MAGNITUDE` at every grid point, ``A``
    invertible there (unless :func:`needs_no_inverse` with ``analysis.sets`` and
    ``analysis.semantics``), forward Euler plausible. Quasi-LPV models are evaluated with the states
    at 0 (as :meth:`LPVModel.check_invertible`) and at the lower, centre and upper corner of
    the state constraints. Grid points only: a pole between them is not seen here (the
    enclosures say where they had to fall back to samples)."""
    grid = model.parameter_grid()
    count = model.grid_size()
    state_points = (
        [np.zeros(model.n_states), states.lower, states.center, states.upper]
        if model.state_dependent
        else [None]
    )
    with np.errstate(all="ignore"):
        for point in state_points:
            states_at = None if point is None else np.tile(point, (count, 1))
            env = model._env(grid, states_at)  # the same environment the matrices will see
            for what, function in (("A", model.a), ("B", model.b), ("Bd", model.bd)):
                values = function.evaluate(env, count)
                bad = ~np.isfinite(values) | (np.abs(values) > MAX_MAGNITUDE)
                for k, i, j in np.argwhere(bad)[:1]:
                    where = _where(grid, k, model, point)
                    c.error(
                        ("model", what, int(i), int(j)),
                        f"evaluates to {values[k, i, j]:g}{where}: entries must be finite and "
                        f"at most {MAX_MAGNITUDE:g} in magnitude",
                    )
        if c.errors:
            return
        try:
            model.check_invertible()
        except (ModelError, np.linalg.LinAlgError) as error:
            if not needs_no_inverse(model, sets, semantics):
                c.error(("model", "A"), f"{error}{_SINGULAR_HINT}")
                return
        if model.time == "continuous" and model.discretization == "euler":
            _check_euler(c, model, grid, count, state_points)


_SINGULAR_HINT = (
    " (a singular A is accepted with analysis.sets: constrained when the matrices read no "
    "state and no varying scheduling parameter)"
)


def _where(grid: dict[str, np.ndarray], k: int, model: Model, point: Any) -> str:
    parts = [f"{name}={float(values[k]):g}" for name, values in grid.items()]
    if point is not None:
        parts += [f"{name}={float(v):g}" for name, v in zip(model.states, point, strict=True)]
    return f" at {', '.join(parts)}" if parts else ""


def _check_euler(
    c: Collector,
    model: LPVModel,
    grid: dict[str, np.ndarray],
    count: int,
    state_points: list[Any],
) -> None:
    """The Euler warning (:func:`_warn_euler`) for the continuous ``A`` at the points."""
    worst = 0.0
    for point in state_points:
        states_at = None if point is None else np.tile(point, (count, 1))
        continuous = model.a.evaluate(model._env(grid, states_at), count)
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(continuous)))))
    _warn_euler(c, model.sample_time, worst, "use zoh or a smaller sample_time")


def _warn_euler(c: Collector, sample_time: float, worst: float, remedy: str) -> None:
    """Warn when ``T * max|eig(A_c)| > EULER_STIFFNESS``: forward Euler is then unstable or
    steps far past the fastest time constant, and every verdict describes that artefact."""
    ratio = sample_time * worst
    if ratio > EULER_STIFFNESS:
        c.warn(
            ("model", "sample_time"),
            f"forward Euler with sample_time {sample_time:g} steps {ratio:.3g} times past "
            f"the fastest time constant (T * max|eig(A)| > {EULER_STIFFNESS:g}): the "
            f"discretised model may be unstable; {remedy}",
        )


def check_dynamics_values(
    c: Collector, model: DynamicsModel, states: Box, inputs: Box, disturbances: Box
) -> None:
    """``f`` finite and at most :data:`MAX_MAGNITUDE` at every grid point with the states,
    inputs and disturbances at their lower, centre and upper corners (a NaN from ``sqrt`` or
    ``log`` of a negative number, a division by zero), and the Euler warning from the
    continuous Jacobian ``(df/dx - I) / T`` there. Samples only: the enclosures say where
    they have no finite form."""
    grid = model.parameter_grid()
    count = model.grid_size()
    corners = [(b.lower, b.center, b.upper) for b in (states, inputs, disturbances)]
    worst = 0.0
    with np.errstate(all="ignore"):
        for x, u, d in zip(*corners, strict=True):
            tiled = [np.tile(v, (count, 1)) for v in (x, u, d)]
            values = model.step_batch(grid, *tiled)
            bad = ~np.isfinite(values) | (np.abs(values) > MAX_MAGNITUDE)
            for k, i in np.argwhere(bad)[:1]:
                where = _where(grid, int(k), model, x)
                c.error(
                    ("model", "dynamics", model.states[int(i)]),
                    f"evaluates to {values[k, i]:g}{where} (inputs {_vector(u)}, disturbances "
                    f"{_vector(d)}): f must be finite and at most {MAX_MAGNITUDE:g} in magnitude "
                    "on the constraint boxes",
                )
            if model.time == "continuous" and not bad.any():
                jacobian, _ = model.jacobians_at(grid, *tiled)
                continuous = (jacobian - np.eye(model.n_states)) / model.sample_time
                if np.all(np.isfinite(continuous)):
                    worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(continuous)))))
    if not c.errors and model.time == "continuous":
        _warn_euler(c, model.sample_time, worst, "use a smaller sample_time")


def _vector(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def check_inside(c: Collector, path: Path, box: Box, states: Box, what: str) -> None:
    if np.any(box.lower < states.lower) or np.any(box.upper > states.upper):
        c.warn(path, f"{what} is not inside the state constraints")


def check_sweep(c: Collector, spec: ScenarioSpec, cases: list[Case], model: Model) -> None:
    """The ``sweep`` block names a fault and an input that exist, with a sane range (its
    ``max_steps`` within the limit in force, :mod:`.limits`)."""
    sweep = spec.sweep
    if sweep is None:
        return
    names = [case.name for case in cases[1:]]
    if sweep.fault not in names:
        c.error(("sweep", "fault"), f"unknown fault {sweep.fault!r} (faults: {', '.join(names)})")
    if sweep.input not in model.inputs:
        c.error(
            ("sweep", "input"), f"unknown input {sweep.input!r} (inputs: {', '.join(model.inputs)})"
        )
    allowed = spec.analysis.limits.of("max_steps")
    if sweep.max_steps is not None and not 0 <= sweep.max_steps[0] <= sweep.max_steps[1] <= allowed:
        c.error(
            ("sweep", "max_steps"),
            f"max_steps needs 0 <= A <= B <= {allowed} (the limit max_steps: raise it with "
            f"analysis.limits.max_steps, up to {ceiling('max_steps')})",
        )
