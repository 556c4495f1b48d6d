"""Load a scenario file: YAML with positions -> pydantic structure (:mod:`.schema`) ->
cross-field checks (:mod:`.checks`) -> :class:`~ftceval.scenario.scenario.Scenario`.

Every problem of a file is reported at once, as ``file:line:column: field.path: message``.
"""

from __future__ import annotations

import stat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..boxes import Box
from ..model import (
    DynamicsModel,
)
from .checks import (
    Collector,
    Problem,
    ScenarioError,
    check_bounds,
    check_dynamics_values,
    check_inside,
    check_magnitudes,
    check_model_values,
    check_replay_disturbance,
    check_sweep,
    check_vector,
    dedupe,
    set_box,
)
from .limits import NO_LIMITS, size_problems, with_limits, work_problems
from .models import build_model
from .scenario import Case, Model, Scenario
from .schema import (
    IDENTIFIER_PATTERN,
    TEXT_PATTERN,
    ScenarioSpec,
)
from .yaml_nodes import Document, Path, Position, YamlError, parse_yaml

MAX_FILE_BYTES = 1_000_000


def _pydantic_problems(collector: Collector, error: ValidationError) -> None:
    data = collector.document.data
    for item in error.errors():
        loc: Path = tuple(item["loc"])
        kind = item["type"]
        pattern = str(item.get("ctx", {}).get("pattern", ""))
        message = _PATTERN_MESSAGES.get(pattern, item["msg"])
        if kind in ("less_than_equal", "too_long"):
            message = _budget_message(item)
        if kind in ("missing", "extra_forbidden") and loc:
            key, present = loc[-1], kind == "extra_forbidden"
            path = (*_data_path(data, loc[:-1], _mapping_with(key, present)), key)
        else:
            path = _data_path(data, loc)
        if loc and loc[-1] == "[key]":
            path = _data_path(data, loc[:-1])
            collector.error(path, _PATTERN_MESSAGES.get(pattern, message), key=True)
        elif kind == "extra_forbidden":
            collector.error(path, f"unknown key {path[-1]!r}", key=True)
        elif kind == "missing":
            collector.error(path[:-1], f"missing required key {path[-1]!r}")
        else:
            collector.error(path, message)


def _budget_message(item: Any) -> str:
    """A budget of the schema exceeded: say which limit (scenarios/README.md, "Limits")."""
    ctx = item.get("ctx", {})
    if item["type"] == "too_long":
        return (
            f"{len(item['input'])} entries, beyond the hard limit of "
            f"{ctx.get('max_length')} (see Limits in scenarios/README.md)"
        )
    limit = ctx.get("le")
    return (
        f"{item['input']!r} is beyond the hard limit of {limit} (see Limits in scenarios/README.md)"
    )


_PATTERN_MESSAGES = {
    IDENTIFIER_PATTERN: "must be a name: letters, digits and _, not starting with a digit",
    TEXT_PATTERN: "must not contain control characters (escapes, line breaks, NUL)",
}

# pydantic's labels of union members in an error's ``loc``: they name no key of the file
_UNION_TAGS = {"str", "float", "int", "NamedVariable", "list[float]", "constrained-str"}


def _mapping_with(key: str | int, present: bool) -> Callable[[Any], bool]:
    """Accepts a mapping that has (``present``) or lacks ``key``."""
    return lambda data: isinstance(data, dict) and (key in data) == present


def _data_path(data: Any, loc: Path, accept: Callable[[Any], bool] = lambda _: True) -> Path:
    """The part of a pydantic ``loc`` that names keys and indices of ``data``.

    Union members add labels (``str``, ``list[float]``, ...) that a user's key may share, so
    each label is read as a label first and as a key if the rest of ``loc`` then does not
    resolve in ``data`` to a value that ``accept`` takes; ``loc`` minus the labels is the
    fallback.
    """
    resolved = _resolve(data, loc, accept)
    if resolved is not None:
        return resolved
    return tuple(p for p in loc if not (isinstance(p, str) and p in _UNION_TAGS))


def _resolve(data: Any, loc: Path, accept: Callable[[Any], bool]) -> Path | None:
    if not loc:
        return () if accept(data) else None
    head, rest = loc[0], loc[1:]
    if isinstance(head, str) and head in _UNION_TAGS:
        as_label = _resolve(data, rest, accept)
        if as_label is not None:
            return as_label
    if isinstance(data, dict) and isinstance(head, str) and head in data:
        inner = _resolve(data[head], rest, accept)
        return None if inner is None else (head, *inner)
    if isinstance(data, list) and isinstance(head, int) and 0 <= head < len(data):
        inner = _resolve(data[head], rest, accept)
        return None if inner is None else (head, *inner)
    return None


def _cases(c: Collector, spec: ScenarioSpec, model: Model, inputs: Box, initial: Box) -> list[Case]:
    names = list(model.inputs)
    healthy = Case(
        name="healthy",
        strategy="none",
        inputs=inputs,
        fault_inputs=inputs,
        gain=np.ones(len(names)),
        initial=initial,
        max_steps=spec.specification.max_steps,
        expect=spec.healthy.expect,
    )
    cases = [healthy]
    seen = {"healthy"}
    for k, f in enumerate(spec.faults):
        path: Path = ("faults", k)
        if f.name in seen:
            c.error((*path, "name"), f"fault name {f.name!r} is used twice (or is 'healthy')")
        seen.add(f.name)
        lower, upper = inputs.lower.copy(), inputs.upper.copy()
        gain = np.ones(len(names))
        expected_field = {
            "accommodation": "inputs",
            "reconfiguration": "removed",
            "effectiveness": "effectiveness",
        }[f.strategy]
        for other in ("inputs", "removed", "effectiveness"):
            given = getattr(f, other) is not None
            if other == expected_field and not given:
                c.error(path, f"strategy {f.strategy} needs {other!r}")
            elif other != expected_field and given:
                c.error(
                    (*path, other), f"{other!r} does not apply to strategy {f.strategy}", key=True
                )
        for name in f.inputs or {}:
            if name not in names:
                c.error(
                    (*path, "inputs", name),
                    f"unknown input {name!r} (inputs: {', '.join(names)})",
                    key=True,
                )
                continue
            lo, hi = f.inputs[name]  # type: ignore[index]
            i = names.index(name)
            if lo > hi:
                c.error((*path, "inputs", name), f"lower bound {lo:g} exceeds upper bound {hi:g}")
                continue
            if not check_magnitudes(c, (*path, "inputs", name), (lo, hi)):
                continue
            if lo < inputs.lower[i] or hi > inputs.upper[i]:
                c.warn((*path, "inputs", name), "faulty bounds are wider than the healthy ones")
            lower[i], upper[i] = lo, hi
        for j, name in enumerate(f.removed or []):
            if name not in names:
                c.error(
                    (*path, "removed", j), f"unknown input {name!r} (inputs: {', '.join(names)})"
                )
                continue
            i = names.index(name)
            lower[i] = upper[i] = 0.0
            gain[i] = 0.0
        for name, factor in (f.effectiveness or {}).items():
            if name not in names:
                c.error((*path, "effectiveness", name), f"unknown input {name!r}", key=True)
                continue
            if not 0.0 <= factor <= 1.0:
                c.error((*path, "effectiveness", name), "effectiveness must be in [0, 1]")
                continue
            i = names.index(name)
            gain[i] = factor
            lower[i], upper[i] = sorted((factor * inputs.lower[i], factor * inputs.upper[i]))
        case_initial = initial
        if f.initial is not None:
            box = set_box(c, (*path, "initial"), f.initial, model.n_states)
            case_initial = box if box is not None else initial
        if f.window is not None and f.window[0] > f.window[1]:
            c.error((*path, "window"), "window must be [start, end] with start <= end")
        if f.phase == "after" and f.initial is None:
            c.warn(
                path,
                "phase 'after' without 'initial': capture starts from the scenario's initial set",
            )
        cases.append(
            Case(
                name=f.name,
                strategy=f.strategy,
                inputs=inputs if f.phase == "after" else Box(lower, upper),
                fault_inputs=Box(lower, upper),
                gain=gain,
                initial=case_initial,
                max_steps=spec.specification.max_steps if f.max_steps is None else f.max_steps,
                expect=f.expect,
                phase=f.phase,
                window=f.window,
                description=f.description,
            )
        )
    return cases


def _shifted(box: Box, offset: np.ndarray) -> Box:
    """``box - offset`` (absolute values to deviation variables, design §9)."""
    return Box(box.lower - offset, box.upper - offset)


def _in_deviation(case: Case, x0: np.ndarray, u0: np.ndarray) -> Case:
    """A case built from absolute values, in the deviation variables of the operating point
    (design §9): every input box minus ``u0``, the initial set minus ``x0``, and the
    commanded-to-effective map ``du_eff = gain (u0 + du) - u0 = gain du + (gain - 1) u0``
    (a loss of effectiveness acts on the absolute input; a removed input delivers 0)."""
    return replace(
        case,
        inputs=_shifted(case.inputs, u0),
        fault_inputs=_shifted(case.fault_inputs, u0),
        initial=_shifted(case.initial, x0),
        input_offset=(case.gain - 1.0) * u0,
    )


def build_scenario(
    document: Document, source: str, strict: bool = False, limits: Mapping[str, int] = NO_LIMITS
) -> Scenario:
    """Validate a parsed document and build the :class:`Scenario`; ``strict`` makes every
    warning an error; ``limits`` (``--limit``, :func:`~.limits.parse_limits`) are in force
    over the file's ``analysis.limits``.

    Raises:
        ScenarioError: with every error found (warnings are kept on the scenario).
    """
    c = Collector(source, document)
    try:
        spec = ScenarioSpec.model_validate(document.data)
    except ValidationError as error:
        _pydantic_problems(c, error)
        raise ScenarioError(dedupe(c.problems)) from None
    spec = with_limits(spec, limits)
    # budgets (ftceval.scenario.limits): the sizes before any expression is compiled
    for where, message in size_problems(spec):
        c.error(where, message)
    if c.errors:
        raise ScenarioError(dedupe(c.errors))
    model = build_model(c, spec)
    if model is None:
        raise ScenarioError(dedupe(c.errors))
    for where, message in work_problems(spec, model.state_dependent):
        c.error(where, message)
    # end of budgets
    n, nu, nd = model.n_states, model.n_inputs, model.n_disturbances
    cons = spec.constraints
    states = check_bounds(
        c, ("constraints", "states"), cons.states.lower, cons.states.upper, n, "state"
    )
    inputs = check_bounds(
        c, ("constraints", "inputs"), cons.inputs.lower, cons.inputs.upper, nu, "input"
    )
    disturbances = Box(np.zeros(nd), np.zeros(nd))
    d = cons.disturbances
    if nd and d is None:
        c.error(("constraints",), "disturbances are declared: give constraints.disturbances")
    if d is not None:
        path: Path = ("constraints", "disturbances")
        if d.value is not None and (d.lower is not None or d.upper is not None):
            c.error(path, "give either value or lower/upper")
        elif d.value is not None:
            if check_vector(c, (*path, "value"), d.value, nd, "disturbance value"):
                disturbances = Box(np.array(d.value, dtype=float), np.array(d.value, dtype=float))
        elif d.lower is not None and d.upper is not None:
            box = check_bounds(c, path, d.lower, d.upper, nd, "disturbance")
            disturbances = box if box is not None else disturbances
        else:
            c.error(path, "give value, or lower with upper")
    target = set_box(c, ("target",), spec.target, n)
    initial = set_box(c, ("initial",), spec.initial, n)
    reference = np.array(spec.reference, dtype=float) if spec.reference is not None else None
    if reference is not None and reference.shape != (n,):
        c.error(("reference",), f"reference must have {n} entries")
    mpc = spec.mpc
    if mpc.Q is not None:
        check_vector(c, ("mpc", "Q"), mpc.Q, n, "Q diagonal")
    if mpc.R is not None:
        check_vector(c, ("mpc", "R"), mpc.R, nu, "R diagonal (input)")
    check_replay_disturbance(c, mpc.disturbance or [], nd)
    if states is None or inputs is None or target is None or initial is None or c.errors:
        raise ScenarioError(dedupe(c.errors))
    point = model.operating_point
    x0 = np.zeros(n) if point is None else point.states
    u0 = np.zeros(nu) if point is None else point.inputs
    if isinstance(model, DynamicsModel):
        check_dynamics_values(c, model, _shifted(states, x0), _shifted(inputs, u0), disturbances)
    else:
        analysis = spec.analysis
        shifted = _shifted(states, x0)
        check_model_values(c, model, shifted, analysis.sets, analysis.semantics)
    if c.errors:
        raise ScenarioError(dedupe(c.errors))
    check_inside(c, ("target",), target, states, "the target")
    check_inside(c, ("initial",), initial, states, "the initial set")
    cases = _cases(c, spec, model, inputs, initial)
    for k, case in enumerate(cases[1:]):
        check_inside(
            c, ("faults", k, "initial"), case.initial, states, f"fault {case.name!r} initial set"
        )
    check_sweep(c, spec, cases, model)
    if reference is None:
        reference = target.center
    elif not Box(states.lower, states.upper).contains(reference):
        c.warn(("reference",), "the reference is outside the state constraints")
    if strict:
        c.problems = [replace(p, level="error") for p in c.problems]
    if c.errors:
        raise ScenarioError(dedupe(c.errors))
    if point is not None:
        states, inputs = _shifted(states, x0), _shifted(inputs, u0)
        target, initial = _shifted(target, x0), _shifted(initial, x0)
        reference = reference - x0
        cases = [_in_deviation(case, x0, u0) for case in cases]
    return Scenario(
        name=spec.name,
        description=spec.description,
        source=source,
        model=model,
        states=states,
        inputs=inputs,
        disturbances=disturbances,
        target=target,
        initial=initial,
        reference=reference,
        max_steps=spec.specification.max_steps,
        alpha=spec.specification.alpha,
        analysis=spec.analysis,
        mpc=spec.mpc,
        cases=tuple(cases),
        warnings=tuple(str(p) for p in c.problems if p.level == "warning"),
        reference_given=spec.reference is not None,
        stay_viable=spec.specification.stay_viable,
        sweep=spec.sweep,
    )


def load_text(
    text: str, source: str = "<string>", strict: bool = False, limits: Mapping[str, int] = NO_LIMITS
) -> Scenario:
    """Parse and validate a scenario given as text (``strict``: warnings are errors;
    ``limits``: as :func:`build_scenario`). Raises :class:`ScenarioError`."""
    try:
        document = parse_yaml(text)
    except YamlError as error:
        raise ScenarioError(
            [Problem(source, issue.position, issue.path, issue.message) for issue in error.issues]
        ) from None
    return build_scenario(document, source, strict, limits)


def load_scenario(
    path: str | FsPath, strict: bool = False, limits: Mapping[str, int] = NO_LIMITS
) -> Scenario:
    """Load and validate a scenario file. Raises :class:`ScenarioError` (never a bare
    traceback for a bad file: unreadable, too large, not UTF-8, invalid)."""
    source = str(path)
    file = FsPath(path)
    try:
        if not stat.S_ISREG(file.stat().st_mode):  # a FIFO or a device would block or never end
            raise ScenarioError([Problem(source, Position(1, 1), (), "not a regular file")])
        with file.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise ScenarioError(
            [Problem(source, Position(1, 1), (), f"cannot read: {reason}")]
        ) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            [Problem(source, Position(1, 1), (), f"file larger than {MAX_FILE_BYTES} bytes")]
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            [Problem(source, Position(1, 1), (), f"not UTF-8 text: {error.reason}")]
        ) from None
    return load_text(text, source, strict, limits)


def find_scenarios(paths: Iterable[str | FsPath]) -> list[FsPath]:
    """Files as given, and ``*.yaml``/``*.yml`` below folders (recursive), sorted per folder.

    Links and special files among them are kept (dangling or looping links, FIFOs), so that
    loading reports them instead of skipping them silently.

    Raises:
        FileNotFoundError: for a path that does not exist.
    """
    found: list[FsPath] = []
    for p in paths:
        path = FsPath(p)
        if path.is_dir():
            found.extend(
                sorted(
                    f
                    for f in path.rglob("*")
                    if f.suffix in (".yaml", ".yml") and (f.is_symlink() or not f.is_dir())
                )
            )
        elif path.exists() or path.is_symlink():
            found.append(path)
        else:
            raise FileNotFoundError(str(path))
    return found
