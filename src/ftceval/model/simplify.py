"""Exact simplification of expression trees: identically zero parts removed, so that the
names an entry reads are the names it really depends on (an LTI model written with
``+ 0*rho`` terms is LTI)."""

from __future__ import annotations

import ast
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from .expressions import Expression

# real functions defined (finite) for every finite real argument
T = TypeVar("T")

_TOTAL_FUNCTIONS = frozenset({"sin", "cos", "exp", "abs", "min", "max", "tanh", "sinc"})


def is_total(node: ast.expr, partial: frozenset[str]) -> bool:
    """True when the subtree is a finite real number for every finite real value of the
    names it reads: numbers, names not in ``partial`` (definitions that may be undefined),
    ``+ - *``, powers with a non-negative integer exponent, and the functions
    ``sin cos exp abs min max tanh sinc``. Division, ``log``, ``sqrt``, ``tan`` and other
    powers are not total (they can be infinite or undefined). Conservative: False when
    unsure. Linear in the number of distinct nodes (shared subtrees visited once)."""
    return _Pruner(partial).total(node)


def prune_tree(node: ast.expr, partial: frozenset[str]) -> ast.expr:
    """The tree with every identically zero subtree (:meth:`_Pruner.zero`) replaced by 0;
    shared subtrees stay shared (derivative trees are DAGs with exponentially many paths)."""
    return _Pruner(partial).prune(node)


def _memo(cache: dict[int, T], node: ast.expr, compute: Callable[[ast.expr], T]) -> T:
    """``compute(node)``, computed once per node (by identity: valid while the tree is
    alive)."""
    key = id(node)
    if key not in cache:
        cache[key] = compute(node)
    return cache[key]


def _exponent(power: ast.BinOp) -> int | float | None:
    """The exponent of ``power`` when it is written as a number, else None."""
    value = power.right.value if isinstance(power.right, ast.Constant) else None
    return value if isinstance(value, (int, float)) else None


class _Pruner:
    """The three recursions, memoised by node identity (valid while the tree is alive)."""

    def __init__(self, partial: frozenset[str]) -> None:
        self.partial = partial
        self._total: dict[int, bool] = {}
        self._zero: dict[int, bool] = {}
        self._pruned: dict[int, ast.expr] = {}

    def total(self, node: ast.expr) -> bool:
        return _memo(self._total, node, self._is_total)

    def _is_total(self, node: ast.expr) -> bool:
        if isinstance(node, ast.Constant):
            return True
        if isinstance(node, ast.Name):
            return node.id not in self.partial
        if isinstance(node, ast.UnaryOp):
            return self.total(node.operand)
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, ast.Pow):
                exponent = _exponent(node)
                return (
                    exponent is not None
                    and float(exponent).is_integer()
                    and exponent >= 0
                    and self.total(node.left)
                )
            return isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)) and (
                self.total(node.left) and self.total(node.right)
            )
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return node.func.id in _TOTAL_FUNCTIONS and all(self.total(a) for a in node.args)
        return False

    def zero(self, node: ast.expr) -> bool:
        """True only when the subtree is 0 for every value of its names: the number 0,
        ``-z``, ``z ± z'``, ``z * x`` or ``x * z`` with ``x`` total (``0 * x = 0`` needs
        ``x`` finite, which a division could break), ``z ** p`` with ``p > 0``."""
        return _memo(self._zero, node, self._is_zero)

    def _is_zero(self, node: ast.expr) -> bool:
        if isinstance(node, ast.Constant):
            return float(node.value) == 0.0  # type: ignore[arg-type]  # numbers only
        if isinstance(node, ast.UnaryOp):
            return self.zero(node.operand)
        if not isinstance(node, ast.BinOp):
            return False
        left, right = node.left, node.right
        if isinstance(node.op, (ast.Add, ast.Sub)):
            return self.zero(left) and self.zero(right)
        if isinstance(node.op, ast.Mult):
            return (self.zero(left) and self.total(right)) or (
                self.zero(right) and self.total(left)
            )
        if isinstance(node.op, ast.Pow):
            exponent = _exponent(node)
            return exponent is not None and exponent > 0 and self.zero(left)
        return False

    def prune(self, node: ast.expr) -> ast.expr:
        return _memo(self._pruned, node, self._prune)

    def _prune(self, node: ast.expr) -> ast.expr:
        if self.zero(node):
            return ast.Constant(0.0)
        if isinstance(node, ast.UnaryOp):
            return ast.UnaryOp(node.op, self.prune(node.operand))
        if isinstance(node, ast.BinOp):
            right = node.right if isinstance(node.op, ast.Pow) else self.prune(node.right)
            return ast.BinOp(self.prune(node.left), node.op, right)
        if isinstance(node, ast.Call):
            return ast.Call(node.func, [self.prune(a) for a in node.args], [])
        return node


def prune_expression(
    expression: Expression, partial: frozenset[str] = frozenset()
) -> float | Expression:
    """``expression`` with its identically zero parts removed: the number it equals when it
    then reads no name, else the pruned :class:`Expression` (fewer ``names``).

    Exact, in real arithmetic: a subtree is replaced only when it is 0 for *every* value of
    its names (:meth:`_Pruner.zero`), and ``0 * x`` counts only when ``x`` is finite wherever
    the names are finite reals (:func:`is_total`; parameters, constants and states are
    finite, definitions in ``partial`` may not be). So ``1 + 0*rho`` is the number 1, while
    ``0/rho``, ``0*log(rho)`` or ``0*k`` with ``k = 1/rho`` keep their names (undefined at
    ``rho = 0``: folding them would hide that). The number is computed by the expression's
    own evaluator, so a simulation gets the same float as before. Conservative: anything
    not recognised stays as it is, which is only slower, never wrong. Cost: linear in the
    expression size (times its depth).
    """
    tree = prune_tree(expression._tree, partial)
    names = frozenset(
        n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and n.id in expression.names
    )
    pruned = Expression(expression.text, names, tree)
    if names:
        return pruned
    try:
        with np.errstate(all="ignore"):
            value = float(pruned.evaluate({}))
    except (ArithmeticError, ValueError):
        return pruned
    return value if np.isfinite(value) else pruned


__all__ = ["is_total", "prune_expression", "prune_tree"]
