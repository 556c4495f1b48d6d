"""Safe arithmetic expressions for matrix entries: parsed with :mod:`ast`, checked against a
whitelist, never passed to ``eval``.

Allowed: numbers, names given by the caller (constants, parameters, states, ``t``), ``pi``
and ``e``, the operators ``+ - * / **``, unary ``+``/``-``, parentheses, and the functions
``sin cos tan exp log sqrt abs tanh sinc min max`` with positional arguments (``sinc(x)``
is ``sin(x)/x``, 1 at 0). Anything else —
attribute access, subscripts, lambdas, comprehensions, keyword arguments, strings, unknown
names — is an :class:`ExpressionError` naming what was found, raised before anything runs.
The exponent of ``**`` must be a number literal with ``|p| <= MAX_EXPONENT``, so that
``9**9**9`` is refused instead of computed.

A compiled :class:`Expression` evaluates vectorised over numpy arrays (whole grids at once)
and over :class:`~ftceval.model.interval.Interval` boxes (guaranteed enclosures).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .interval import EnclosureError, Interval

MAX_LENGTH = 500
MAX_EXPONENT = 16
MAX_DEPTH = 40
MAX_LISTED_NAMES = 20  # an unknown-name message lists at most this many known names

CONSTANTS = {"pi": math.pi, "e": math.e}


class ExpressionError(ValueError):
    """An expression is not in the allowed language. ``column`` is 0-based in the text."""

    def __init__(self, message: str, column: int | None = None) -> None:
        super().__init__(message)
        self.column = column


def _sinc(x: Any) -> Any:
    """``sin(x) / x``, 1 at 0 (floats; the interval form is :meth:`Interval.sinc`)."""
    x = np.asarray(x, dtype=np.float64)
    safe = np.where(x == 0, 1.0, x)
    return np.where(x == 0, 1.0, np.sin(safe) / safe)[()]


def _sinc_slope(x: Any) -> Any:
    """sinc'(x) in floats, by its series near 0 (the closed form cancels there)."""
    x = np.asarray(x, dtype=np.float64)
    safe = np.where(np.abs(x) < 1e-3, 1.0, x)
    closed = (safe * np.cos(safe) - np.sin(safe)) / safe**2
    return np.where(np.abs(x) < 1e-3, -x / 3 + x**3 / 30, closed)[()]


def _interval_only(name: str) -> Callable[[Interval], Interval]:
    def apply(x: Interval) -> Interval:
        return getattr(x, name)()  # type: ignore[no-any-return]

    return apply


_UNARY: dict[str, tuple[Callable[[Any], Any], Callable[[Interval], Interval]]] = {
    "sin": (np.sin, _interval_only("sin")),
    "cos": (np.cos, _interval_only("cos")),
    "tan": (np.tan, _interval_only("tan")),
    "exp": (np.exp, _interval_only("exp")),
    "log": (np.log, _interval_only("log")),
    "sqrt": (np.sqrt, _interval_only("sqrt")),
    "abs": (np.abs, _interval_only("abs")),
    "tanh": (np.tanh, _interval_only("tanh")),
    "sinc": (_sinc, _interval_only("sinc")),
}
_BINARY_FUNCTIONS = {"min", "max"}
FUNCTIONS = frozenset(_UNARY) | _BINARY_FUNCTIONS


def _slope_sign(x: Interval) -> Interval:
    """The hull of the slopes of ``abs`` over ``x``: ``(|a'| - |a|) / (a' - a)`` for ``a,
    a'`` in ``x`` is 1 where ``x >= 0``, -1 where ``x <= 0``, in [-1, 1] otherwise."""
    lo = np.where(x.lo >= 0, 1.0, -1.0)
    hi = np.where(x.hi <= 0, -1.0, 1.0)
    return Interval._trusted(np.minimum(lo, hi), np.maximum(lo, hi))


# functions that only derivative trees call (never a user: not in FUNCTIONS)
_INTERNAL: dict[str, tuple[Callable[[Any], Any], Callable[[Interval], Interval]]] = {
    "_slope_sign": (np.sign, _slope_sign),
    "_sinc_slope": (_sinc_slope, _interval_only("sinc_slope")),
}


@dataclass(frozen=True)
class Expression:
    """A validated expression. ``names`` are the free variables it reads."""

    text: str
    names: frozenset[str]
    _tree: ast.expr

    def evaluate(self, env: Mapping[str, Any]) -> Any:
        """Value over numbers or numpy arrays (broadcast); ``env`` must bind every name."""
        return _evaluate(self._tree, env, False, {})

    def enclose(self, env: Mapping[str, Interval]) -> Interval:
        """Guaranteed enclosure over interval arguments.

        Raises:
            EnclosureError: where interval evaluation has no finite enclosure (e.g. a
                division by an interval containing 0).
        """
        value = _evaluate(self._tree, env, True, {})
        return value if isinstance(value, Interval) else Interval(value)

    @property
    def is_constant(self) -> bool:
        return not self.names


def _check(node: ast.AST, allowed: frozenset[str], depth: int, names: set[str]) -> None:
    column = getattr(node, "col_offset", None)
    if depth > MAX_DEPTH:
        raise ExpressionError("expression is nested too deeply", column)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"only numbers are allowed, found {node.value!r}", column)
        try:
            finite = math.isfinite(float(node.value))
        except OverflowError:
            finite = False
        if not finite:
            raise ExpressionError("numbers must be finite (at most about 1.8e308)", column)
        return
    if isinstance(node, ast.Name):
        if node.id in CONSTANTS or node.id in allowed:
            if node.id in allowed:
                names.add(node.id)
            return
        if node.id in FUNCTIONS:
            raise ExpressionError(f"function {node.id!r} must be called", column)
        raise ExpressionError(f"unknown name {node.id!r} (known: {_known(allowed)})", column)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        _check(node.operand, allowed, depth + 1, names)
        return
    if isinstance(node, ast.BinOp) and isinstance(
        node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
    ):
        if isinstance(node.op, ast.Pow):
            exponent = _literal_number(node.right)
            if exponent is None:
                raise ExpressionError("the exponent of ** must be a number literal", column)
            if abs(exponent) > MAX_EXPONENT:
                raise ExpressionError(f"exponent {exponent:g} exceeds {MAX_EXPONENT}", column)
            _check(node.left, allowed, depth + 1, names)
            return
        _check(node.left, allowed, depth + 1, names)
        _check(node.right, allowed, depth + 1, names)
        return
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            what = node.func.id if isinstance(node.func, ast.Name) else type(node.func).__name__
            allowed_functions = ", ".join(sorted(FUNCTIONS))
            raise ExpressionError(
                f"call of {what!r} is not allowed (functions: {allowed_functions})", column
            )
        if node.keywords:
            raise ExpressionError("keyword arguments are not allowed", column)
        expected = 2 if node.func.id in _BINARY_FUNCTIONS else 1
        if len(node.args) != expected or any(isinstance(a, ast.Starred) for a in node.args):
            raise ExpressionError(f"{node.func.id} takes {expected} positional argument(s)", column)
        for argument in node.args:
            _check(argument, allowed, depth + 1, names)
        return
    raise ExpressionError(f"{type(node).__name__} is not allowed in an expression", column)


def _known(allowed: frozenset[str]) -> str:
    """The known names, at most :data:`MAX_LISTED_NAMES` of them."""
    names = sorted(allowed | set(CONSTANTS))
    shown = ", ".join(names[:MAX_LISTED_NAMES])
    more = len(names) - MAX_LISTED_NAMES
    return f"{shown} and {more} more" if more > 0 else shown


def _literal_number(node: ast.expr) -> float | None:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _literal_number(node.operand)
        return None if inner is None else (-inner if isinstance(node.op, ast.USub) else inner)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        if isinstance(node.value, bool):
            return None
        return float(node.value)
    return None


def compile_expression(text: str, allowed_names: frozenset[str] | set[str]) -> Expression:
    """Parse and validate ``text``; nothing is evaluated.

    Raises:
        ExpressionError: on a syntax error or anything outside the whitelist.
    """
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        column = None if error.offset is None else error.offset - 1
        raise ExpressionError(f"syntax error: {error.msg}", column) from None
    names: set[str] = set()
    _check(tree.body, frozenset(allowed_names), 0, names)
    return Expression(text, frozenset(names), tree.body)


def _evaluate(node: ast.expr, env: Mapping[str, Any], interval: bool, memo: dict[int, Any]) -> Any:
    """Value of ``node``, each shared subtree evaluated once.

    Derivative trees share subtrees (the chain rule reuses a definition's derivative), so a
    tree walk would be exponential in the number of chained definitions; ``memo`` (keyed by
    node identity, valid while the tree is alive) keeps it linear in the number of distinct
    nodes.
    """
    key = id(node)
    if key not in memo:
        memo[key] = _evaluate_node(node, env, interval, memo)
    return memo[key]


def _evaluate_node(
    node: ast.expr, env: Mapping[str, Any], interval: bool, memo: dict[int, Any]
) -> Any:
    if isinstance(node, ast.Constant):
        # numpy scalars: 1/0 is inf (checked where it matters), not a ZeroDivisionError
        value = np.float64(node.value)  # type: ignore[arg-type]  # numbers only, see _check
        return Interval.point(value) if interval else value
    if isinstance(node, ast.Name):
        if node.id in env:
            return env[node.id]
        value = np.float64(CONSTANTS[node.id])
        return Interval.point(value) if interval else value
    if isinstance(node, ast.UnaryOp):
        operand = _evaluate(node.operand, env, interval, memo)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.BinOp):
        left = _evaluate(node.left, env, interval, memo)
        if isinstance(node.op, ast.Pow):
            exponent = _literal_number(node.right)
            assert exponent is not None  # checked at compile time
            if interval:
                return _as_interval(left).power(exponent)
            return np.power(left, exponent)
        right = _evaluate(node.right, env, interval, memo)
        if interval:
            left, right = _as_interval(left), _as_interval(right)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        return left / right
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        arguments = [_evaluate(a, env, interval, memo) for a in node.args]
        name = node.func.id
        if name in _BINARY_FUNCTIONS:
            if interval:
                a, b = (_as_interval(v) for v in arguments)
                return a.minimum(b) if name == "min" else a.maximum(b)
            return (np.minimum if name == "min" else np.maximum)(*arguments)
        point_function, interval_function = _UNARY.get(name) or _INTERNAL[name]
        if interval:
            return interval_function(_as_interval(arguments[0]))
        return point_function(arguments[0])
    raise ExpressionError(f"{type(node).__name__} is not allowed")  # unreachable after _check


@dataclass(frozen=True)
class Cost:
    """What evaluating an expression costs once the definitions it reads are expanded.

    ``depth``: nesting depth (the recursion depth of evaluation and differentiation grows
    with it); ``degree``: a polynomial-degree estimate (``*`` and ``/`` add degrees, ``**p``
    multiplies by ``|p|``, functions keep their argument's), which repeated squaring
    ``d_k = d_{k-1} * d_{k-1}`` doubles at every definition.
    """

    depth: int
    degree: float


def expression_cost(expression: Expression, definitions: Mapping[str, Cost]) -> Cost:
    """The :class:`Cost` of ``expression``; names in ``definitions`` cost what they map to,
    other names (states, parameters, constants) are of depth 1 and degree 1. Linear in the
    size of the expression's own tree."""
    return _cost(expression._tree, definitions)


def _cost(node: ast.expr, definitions: Mapping[str, Cost]) -> Cost:
    if isinstance(node, ast.Constant):
        return Cost(1, 0.0)
    if isinstance(node, ast.Name):
        return definitions.get(node.id, Cost(1, 0.0 if node.id in CONSTANTS else 1.0))
    if isinstance(node, ast.UnaryOp):
        inner = _cost(node.operand, definitions)
        return Cost(inner.depth + 1, inner.degree)
    if isinstance(node, ast.BinOp):
        left = _cost(node.left, definitions)
        if isinstance(node.op, ast.Pow):
            exponent = abs(_literal_number(node.right) or 0.0)
            return Cost(left.depth + 1, left.degree * exponent)
        right = _cost(node.right, definitions)
        depth = max(left.depth, right.depth) + 1
        if isinstance(node.op, (ast.Mult, ast.Div)):
            return Cost(depth, left.degree + right.degree)
        return Cost(depth, max(left.degree, right.degree))
    if isinstance(node, ast.Call):
        arguments = [_cost(a, definitions) for a in node.args]
        return Cost(max(a.depth for a in arguments) + 1, max(a.degree for a in arguments))
    raise ExpressionError(f"{type(node).__name__} is not allowed")  # unreachable after _check


def _as_interval(value: Any) -> Interval:
    return value if isinstance(value, Interval) else Interval.point(value)


def evaluate_trees(trees: Sequence[ast.expr], env: Mapping[str, Any], interval: bool) -> list[Any]:
    """Values of several trees over one environment, every shared subtree (a definition's
    derivative, ``cos(eth)`` in two rows) evaluated once for all of them. Interval results
    are :class:`Interval`; constant trees give scalars (broadcast by the caller)."""
    memo: dict[int, Any] = {}
    return [_evaluate(tree, env, interval, memo) for tree in trees]


__all__ = [
    "FUNCTIONS",
    "Cost",
    "EnclosureError",
    "Expression",
    "ExpressionError",
    "compile_expression",
    "evaluate_trees",
    "expression_cost",
]


# ------------------------------------------------------------------ symbolic derivatives
class NotDifferentiableError(ExpressionError):
    """The expression uses a function without a derivative or slope hull.

    ``abs``, ``min`` and ``max`` are differentiated by the hull of their slopes (an internal
    function that is 1, -1 or [-1, 1] over an interval), which is what a mean-value
    enclosure needs (design §7): ``f(z') - f(z) = S (z' - z)`` with ``S`` in the interval
    evaluation of the derivative over any box holding ``z`` and ``z'``."""


def _num(value: float) -> ast.expr:
    return ast.Constant(value)


def _mul(a: ast.expr | None, b: ast.expr | None) -> ast.expr | None:
    if a is None or b is None:
        return None
    return ast.BinOp(a, ast.Mult(), b)


def _add(a: ast.expr | None, b: ast.expr | None, subtract: bool = False) -> ast.expr | None:
    if b is None:
        return a
    if a is None:
        return ast.UnaryOp(ast.USub(), b) if subtract else b
    return ast.BinOp(a, ast.Sub() if subtract else ast.Add(), b)


def _call(name: str, argument: ast.expr) -> ast.expr:
    return ast.Call(ast.Name(name, ast.Load()), [argument], [])


def _d(node: ast.expr, name: str, chain: Mapping[str, ast.expr | None]) -> ast.expr | None:
    """d node / d name as a tree (``None`` for an identically zero derivative)."""
    if isinstance(node, ast.Constant):
        return None
    if isinstance(node, ast.Name):
        if node.id == name:
            return _num(1.0)
        return chain.get(node.id)
    if isinstance(node, ast.UnaryOp):
        inner = _d(node.operand, name, chain)
        if inner is None or isinstance(node.op, ast.UAdd):
            return inner
        return ast.UnaryOp(ast.USub(), inner)
    if isinstance(node, ast.BinOp):
        left, right = node.left, node.right
        dl = _d(left, name, chain)
        if isinstance(node.op, ast.Pow):
            p = _literal_number(right)
            assert p is not None
            if p == 0:
                return None
            base = ast.BinOp(left, ast.Pow(), _num(p - 1)) if p != 1 else _num(1.0)
            return _mul(_mul(_num(p), base), dl)
        dr = _d(right, name, chain)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            return _add(dl, dr, subtract=isinstance(node.op, ast.Sub))
        if isinstance(node.op, ast.Mult):
            return _add(_mul(dl, right), _mul(left, dr))
        # quotient rule: (dl r - l dr) / r^2
        numerator = _add(_mul(dl, right), _mul(left, dr), subtract=True)
        if numerator is None:
            return None
        return ast.BinOp(numerator, ast.Div(), ast.BinOp(right, ast.Pow(), _num(2.0)))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        function = node.func.id
        argument = node.args[0]
        inner = _d(argument, name, chain)
        if function in ("min", "max"):
            return _min_max_slope(function, node.args[0], node.args[1], name, chain)
        if inner is None:
            return None
        if function == "abs":
            return _mul(_call("_slope_sign", argument), inner)
        if function in _INTERNAL:
            raise NotDifferentiableError(f"{function} is not differentiable")
        outer = _outer_derivative(function, argument)
        return _mul(outer, inner)
    raise ExpressionError(f"cannot differentiate {type(node).__name__}")


def _min_max_slope(
    function: str,
    a: ast.expr,
    b: ast.expr,
    name: str,
    chain: Mapping[str, ast.expr | None],
) -> ast.expr | None:
    """Slopes of ``min``/``max`` from ``min(a, b) = (a + b - |a - b|) / 2`` (and ``+`` for
    ``max``): ``(da + db -+ s (da - db)) / 2`` with ``s`` the slope sign of ``a - b``."""
    da, db = _d(a, name, chain), _d(b, name, chain)
    if da is None and db is None:
        return None
    sign = _call("_slope_sign", ast.BinOp(a, ast.Sub(), b))
    spread = _mul(sign, _add(da, db, subtract=True))
    total = _add(_add(da, db), spread, subtract=function == "min")
    assert total is not None
    return ast.BinOp(_num(0.5), ast.Mult(), total)


def _outer_derivative(function: str, a: ast.expr) -> ast.expr:
    """f'(a) for the differentiable unary functions."""
    if function == "sin":
        return _call("cos", a)
    if function == "cos":
        return ast.UnaryOp(ast.USub(), _call("sin", a))
    if function == "tan":
        return ast.BinOp(_num(1.0), ast.Div(), ast.BinOp(_call("cos", a), ast.Pow(), _num(2.0)))
    if function == "exp":
        return _call("exp", a)
    if function == "log":
        return ast.BinOp(_num(1.0), ast.Div(), a)
    if function == "tanh":
        return ast.BinOp(_num(1.0), ast.Sub(), ast.BinOp(_call("tanh", a), ast.Pow(), _num(2.0)))
    if function == "sinc":
        return _call("_sinc_slope", a)
    return ast.BinOp(_num(0.5), ast.Div(), _call("sqrt", a))  # sqrt


def derivative(
    expression: Expression, name: str, chain: Mapping[str, ast.expr | None] | None = None
) -> Expression | None:
    """Symbolic ``d expression / d name`` (``None`` when identically zero).

    ``chain`` maps intermediate names (definitions) to their own derivative trees, for the
    chain rule. The result is an :class:`Expression` over the same names, evaluable on
    numbers and intervals like any other.

    ``abs``, ``min`` and ``max`` get slope hulls (:class:`NotDifferentiableError`).
    """
    tree = _d(expression._tree, name, chain or {})
    if tree is None:
        return None
    # no ast.fix_missing_locations: it walks shared subtrees once per path (exponential in
    # chained definitions), and the evaluator needs no source locations
    return Expression(f"d({expression.text})/d{name}", expression.names | {name}, tree)


def derivative_tree(
    expression: Expression | ast.expr, name: str, chain: Mapping[str, ast.expr | None]
) -> ast.expr | None:
    """The raw tree of :func:`derivative` (of an expression or a tree), to build ``chain``
    for later definitions."""
    tree = expression._tree if isinstance(expression, Expression) else expression
    return _d(tree, name, chain)
