"""Expression DAGs compiled once into a flat instruction list (design §7: one numpy call per
expression node for a whole batch of boxes).

The tree evaluator of :mod:`ftceval.model.expressions` walks the tree recursively and
dispatches on the node type at every node and every call; for the small arrays of a witness
rollout (one point per step) that Python overhead is most of the cost. A :class:`Program`
does the walk once: each distinct node (by identity, so a subtree shared by several roots is
one instruction) becomes one instruction ``slot = function(slot_a[, slot_b])`` in
topological order, with the function already chosen for float or interval arithmetic.

Running a program performs *the same operations in the same order* as
:func:`~ftceval.model.expressions.evaluate_trees` on the same trees (the same numpy
functions in float mode, the same outward-rounded :class:`Interval` methods in interval
mode), so its interval results are the same guaranteed enclosures and its float results
the same numbers. Definitions are compiled in: a name bound to a definition reads that
definition's instruction, evaluated once per run.

Cost: compiling is linear in the number of distinct nodes; a run is one Python-level call
per instruction.

For a single point in floats (a witness rollout: one point per step, thousands of steps per
search) even one numpy call per instruction dominates: :attr:`Program.scalar` is the same
instruction list emitted once as Python source over Python floats (``math`` functions,
inline operators), a search aid whose library functions may differ from numpy's in the last
ulp and which raises ``ArithmeticError``/``ValueError`` where numpy would return inf or NaN.
It never enters an enclosure.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from .expressions import _BINARY_FUNCTIONS, _INTERNAL, _UNARY, CONSTANTS, _literal_number
from .interval import Interval

Function = Callable[..., Any]


def _as_interval(value: Any) -> Interval:
    return value if isinstance(value, Interval) else Interval.point(value)


def _interval_binary(name: str) -> Function:
    method = getattr(Interval, name)

    def apply(a: Any, b: Any) -> Interval:
        return method(_as_interval(a), _as_interval(b))  # type: ignore[no-any-return]

    return apply


def _interval_power(exponent: float) -> Function:
    def apply(a: Any) -> Interval:
        return _as_interval(a).power(exponent)

    return apply


def _float_power(exponent: float) -> Function:
    def apply(a: Any) -> Any:
        return np.power(a, exponent)

    return apply


def _interval_unary(function: Callable[[Interval], Interval]) -> Function:
    def apply(a: Any) -> Interval:
        return function(_as_interval(a))

    return apply


def _identity(a: Any) -> Any:
    return a


_OPERATORS: dict[type, tuple[Function, str]] = {
    ast.Add: (operator.add, "__add__"),
    ast.Sub: (operator.sub, "__sub__"),
    ast.Mult: (operator.mul, "__mul__"),
    ast.Div: (operator.truediv, "__truediv__"),
}
_MIN_MAX: dict[str, tuple[Function, str]] = {
    "min": (np.minimum, "minimum"),
    "max": (np.maximum, "maximum"),
}


def _scalar_sinc(x: float) -> float:
    """``sin(x) / x``, 1 at 0 (Python floats)."""
    return 1.0 if x == 0.0 else math.sin(x) / x


def _scalar_sinc_slope(x: float) -> float:
    """sinc'(x) in Python floats, by its series near 0 (as the numpy form)."""
    if abs(x) < 1e-3:
        return -x / 3 + x**3 / 30
    return (x * math.cos(x) - math.sin(x)) / x**2


def _scalar_sign(x: float) -> float:
    return float((x > 0.0) - (x < 0.0))


# the functions a scalar program calls, by the expression's function name
_SCALAR_FUNCTIONS: dict[str, Function] = {
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "exp": math.exp,
    "log": math.log,
    "sqrt": math.sqrt,
    "abs": abs,
    "tanh": math.tanh,
    "sinc": _scalar_sinc,
    "min": min,
    "max": max,
    "_slope_sign": _scalar_sign,
    "_sinc_slope": _scalar_sinc_slope,
}


def _scalar_power(exponent: float) -> Function:
    def apply(a: float) -> float:
        return math.pow(a, exponent)

    return apply


class Instruction(NamedTuple):
    """``slots.append(function(slots[a]))`` (``b < 0``) or ``function(slots[a], slots[b])``,
    with ``function`` given for float (``point``) and interval arithmetic; ``scalar`` is the
    same operation on Python floats (:attr:`Program.scalar`)."""

    point: Function
    interval: Function
    a: int
    b: int = -1
    scalar: Function = _identity


@dataclass(frozen=True, eq=False)
class Program:
    """The roots' values from an environment, by a flat instruction list.

    ``leaves``: per leading slot, the name read from the environment (``None``: the number
    in ``numbers`` at the same index). ``outputs``: the slot of each root."""

    leaves: tuple[str | None, ...]
    numbers: tuple[float, ...]
    code: tuple[Instruction, ...]
    outputs: tuple[int, ...]

    def run(self, env: Mapping[str, Any], interval: bool) -> list[Any]:
        """The roots' values: numbers or arrays (``interval=False``, numpy broadcasting) or
        :class:`Interval` (``interval=True``, outward rounded). ``env`` binds every leaf name
        except ``pi`` and ``e``; constant roots give scalars (broadcast by the caller).

        Raises:
            EnclosureError: in interval mode, where an operation has no finite enclosure.
        """
        slots: list[Any] = []
        for name, value in zip(self.leaves, self._fixed_leaves[interval], strict=True):
            if name is not None and name in env:
                slots.append(env[name])
            elif value is None:
                raise KeyError(name)
            else:
                slots.append(value)
        append = slots.append
        if interval:
            for _, f, a, b, _ in self.code:
                append(f(slots[a]) if b < 0 else f(slots[a], slots[b]))
        else:
            for f, _, a, b, _ in self.code:
                append(f(slots[a]) if b < 0 else f(slots[a], slots[b]))
        return [slots[k] for k in self.outputs]

    @cached_property
    def _fixed_leaves(self) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """The value of every leaf that the environment does not bind (a number, ``pi``,
        ``e``), in floats and as point intervals (built once, not per run); ``None`` for a
        name that must come from the environment."""
        values = [
            np.float64(number if name is None else CONSTANTS[name])
            if name is None or name in CONSTANTS
            else None
            for name, number in zip(self.leaves, self.numbers, strict=True)
        ]
        points = [None if v is None else Interval.point(_read_only(v)) for v in values]
        return tuple(values), tuple(points)

    @cached_property
    def scalar(self) -> Callable[[Mapping[str, float]], tuple[float, ...]]:
        """The roots' values at one point in Python floats: ``scalar(env)`` with ``env``
        binding every leaf name (except ``pi`` and ``e``) to a float (module docstring: a
        search aid, not an enclosure). :meth:`scalar_function` with one output per root."""
        return self.scalar_function(range(len(self.outputs)), len(self.outputs))

    def scalar_function(
        self, columns: Sequence[int], width: int
    ) -> Callable[[Mapping[str, float]], tuple[float, ...]]:
        """As :attr:`scalar`, the value of root ``i`` at position ``columns[i]`` of a tuple of
        ``width`` values, 0.0 elsewhere (the zero trees of a Jacobian): one loop over the
        instructions with their :attr:`Instruction.scalar` functions (no generated code)."""
        leaves = tuple(
            (name, float(number) if name is None else CONSTANTS.get(name))
            for name, number in zip(self.leaves, self.numbers, strict=True)
        )
        code = tuple((step.scalar, step.a, step.b) for step in self.code)
        placed = tuple(zip(columns, self.outputs, strict=True))

        def scalar(env: Mapping[str, float]) -> tuple[float, ...]:
            slots: list[Any] = [
                value if name is None else env[name] if value is None else env.get(name, value)
                for name, value in leaves
            ]
            append = slots.append
            for function, x, y in code:
                append(function(slots[x]) if y < 0 else function(slots[x], slots[y]))
            values = [0.0] * width
            for column, slot in placed:
                values[column] = slots[slot]
            return tuple(values)

        return scalar


def _read_only(value: np.float64) -> np.ndarray:
    """A 0-d array of ``value`` that no in-place operation can change (it is shared by
    every run)."""
    out = np.array(value)
    out.setflags(write=False)
    return out


def compile_program(
    roots: Sequence[ast.expr], definitions: Sequence[tuple[str, ast.expr]] = ()
) -> Program:
    """The :class:`Program` of ``roots``; a name in ``definitions`` (evaluated in order, each
    reading earlier ones) is compiled in, other names are leaves read from the environment.
    Only what the roots reach is compiled."""
    return _Compiler(dict(definitions)).program(roots)


def unique_nodes(
    root: ast.expr, children: Callable[[ast.expr], Iterable[ast.expr]], seen: set[int] | None = None
) -> Iterator[ast.expr]:
    """Every node reachable from ``root`` through ``children``, each once (by identity,
    also across calls sharing ``seen``): derivative trees are DAGs with exponentially many
    paths, and deeper than Python's recursion."""
    visited = set() if seen is None else seen
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in visited:
            continue
        visited.add(id(node))
        yield node
        stack.extend(children(node))


class _Compiler:
    def __init__(self, definitions: dict[str, ast.expr]) -> None:
        self.definitions = definitions
        self.leaves: list[str | None] = []
        self.numbers: list[float] = []
        self.code: list[Instruction] = []
        self.nodes: dict[int, int] = {}
        self.names: dict[str, int] = {}

    def program(self, roots: Sequence[ast.expr]) -> Program:
        # leaves first (their slots are filled before the code runs): a first pass collects
        # them, the second emits the instructions
        seen: set[int] = set()
        for root in roots:
            self._collect(root, seen)
        outputs = tuple(self._emit(root) for root in roots)
        return Program(tuple(self.leaves), tuple(self.numbers), tuple(self.code), outputs)

    def _collect(self, node: ast.expr, seen: set[int]) -> None:
        for current in unique_nodes(node, self._operands, seen):  # leaves have no operands
            if isinstance(current, ast.Constant):
                self.nodes[id(current)] = self._leaf(None, float(current.value))  # type: ignore[arg-type]
            elif isinstance(current, ast.Name) and not (
                current.id in self.definitions or current.id in self.names
            ):
                self.names[current.id] = self._leaf(current.id, 0.0)

    def _leaf(self, name: str | None, number: float) -> int:
        self.leaves.append(name)
        self.numbers.append(number)
        return len(self.leaves) - 1

    def _emit(self, node: ast.expr) -> int:
        """The slot of ``node``, emitting its instruction (after its operands') once.
        Iterative post-order: derivative DAGs can be deeper than Python's recursion."""
        stack: list[tuple[ast.expr, bool]] = [(node, False)]
        while stack:
            current, ready = stack.pop()
            if id(current) in self.nodes:
                continue
            operands = self._operands(current)
            if not ready:
                stack.append((current, True))
                stack.extend((o, False) for o in operands if id(o) not in self.nodes)
                continue
            self.nodes[id(current)] = self._instruction(current, operands)
        return self.nodes[id(node)]

    def _operands(self, node: ast.expr) -> list[ast.expr]:
        if isinstance(node, ast.Name):
            return [self.definitions[node.id]] if node.id in self.definitions else []
        if isinstance(node, ast.UnaryOp):
            return [node.operand]
        if isinstance(node, ast.BinOp):
            return [node.left] if isinstance(node.op, ast.Pow) else [node.left, node.right]
        if isinstance(node, ast.Call):
            return list(node.args)
        return []

    def _instruction(self, node: ast.expr, operands: list[ast.expr]) -> int:
        if isinstance(node, ast.Name):
            if node.id not in self.definitions:
                return self.names[node.id]
            return self.nodes[id(self.definitions[node.id])]
        slots = [self.nodes[id(o)] for o in operands]
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.UAdd):
                step = Instruction(_identity, _identity, slots[0])
            else:
                step = Instruction(operator.neg, operator.neg, slots[0], scalar=operator.neg)
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            exponent = _literal_number(node.right)
            assert exponent is not None  # checked at compile time
            step = Instruction(
                _float_power(exponent),
                _interval_power(exponent),
                slots[0],
                scalar=_scalar_power(float(exponent)),
            )
        elif isinstance(node, ast.BinOp):
            point, method = _OPERATORS[type(node.op)]
            step = Instruction(point, _interval_binary(method), slots[0], slots[1], point)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            name = node.func.id
            if name in _BINARY_FUNCTIONS:
                point, method = _MIN_MAX[name]
                scalar = _SCALAR_FUNCTIONS[name]
                step = Instruction(point, _interval_binary(method), slots[0], slots[1], scalar)
            else:
                point, enclose = _UNARY.get(name) or _INTERNAL[name]
                scalar = _SCALAR_FUNCTIONS[name]
                step = Instruction(point, _interval_unary(enclose), slots[0], scalar=scalar)
        else:
            raise TypeError(f"{type(node).__name__} cannot be compiled")  # unreachable
        self.code.append(step)
        return len(self.leaves) + len(self.code) - 1


__all__ = ["Instruction", "Program", "compile_program"]
