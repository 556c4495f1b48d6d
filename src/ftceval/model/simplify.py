"""Exact simplification of expression trees: identically zero parts removed, so that the
names an entry reads are the names it really depends on (an LTI model written with
``+ 0*rho`` terms is LTI)."""

from __future__ import annotations

import ast

import numpy as np

from .expressions import Expression

# real functions defined (finite) for every finite real argument
_TOTAL_FUNCTIONS = frozenset({"sin", "cos", "exp", "abs", "min", "max", "tanh", "sinc"})


def is_total(node: ast.expr, partial: frozenset[str]) -> bool:
    """True when the subtree is a finite real number for every finite real value of the
    names it reads: numbers, names not in ``partial`` (definitions that may be undefined),
    ``+ - *``, powers with a non-negative integer exponent, and the functions
    ``sin cos exp abs min max tanh sinc``. Division, ``log``, ``sqrt``, ``tan`` and other powers are
    not total (they can be infinite or undefined). Conservative: False when unsure."""
    if isinstance(node, ast.Constant):
        return True
    if isinstance(node, ast.Name):
        return node.id not in partial
    if isinstance(node, ast.UnaryOp):
        return is_total(node.operand, partial)
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            exponent = node.right.value if isinstance(node.right, ast.Constant) else None
            return (
                isinstance(exponent, (int, float))
                and float(exponent).is_integer()
                and exponent >= 0
                and is_total(node.left, partial)
            )
        return isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)) and (
            is_total(node.left, partial) and is_total(node.right, partial)
        )
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return node.func.id in _TOTAL_FUNCTIONS and all(is_total(a, partial) for a in node.args)
    return False


def _is_zero(node: ast.expr, partial: frozenset[str]) -> bool:
    """True only when the subtree is 0 for every value of its names: the number 0, ``-z``,
    ``z ± z'``, ``z * x`` or ``x * z`` with ``x`` total (:func:`is_total`: ``0 * x = 0`` needs
    ``x`` finite, which a division could break), ``z ** p`` with ``p > 0``."""
    if isinstance(node, ast.Constant):
        return float(node.value) == 0.0  # type: ignore[arg-type]  # numbers only
    if isinstance(node, ast.UnaryOp):
        return _is_zero(node.operand, partial)
    if not isinstance(node, ast.BinOp):
        return False
    left, right = node.left, node.right
    if isinstance(node.op, (ast.Add, ast.Sub)):
        return _is_zero(left, partial) and _is_zero(right, partial)
    if isinstance(node.op, ast.Mult):
        return (_is_zero(left, partial) and is_total(right, partial)) or (
            _is_zero(right, partial) and is_total(left, partial)
        )
    if isinstance(node.op, ast.Pow):
        exponent = right.value if isinstance(right, ast.Constant) else None
        return isinstance(exponent, (int, float)) and exponent > 0 and _is_zero(left, partial)
    return False


def prune_tree(node: ast.expr, partial: frozenset[str]) -> ast.expr:
    """The tree with every identically zero subtree (:func:`_is_zero`) replaced by 0."""
    if _is_zero(node, partial):
        return ast.Constant(0.0)
    if isinstance(node, ast.UnaryOp):
        return ast.UnaryOp(node.op, prune_tree(node.operand, partial))
    if isinstance(node, ast.BinOp):
        right = node.right if isinstance(node.op, ast.Pow) else prune_tree(node.right, partial)
        return ast.BinOp(prune_tree(node.left, partial), node.op, right)
    if isinstance(node, ast.Call):
        return ast.Call(node.func, [prune_tree(a, partial) for a in node.args], [])
    return node


def prune_expression(
    expression: Expression, partial: frozenset[str] = frozenset()
) -> float | Expression:
    """``expression`` with its identically zero parts removed: the number it equals when it
    then reads no name, else the pruned :class:`Expression` (fewer ``names``).

    Exact, in real arithmetic: a subtree is replaced only when it is 0 for *every* value of
    its names (:func:`_is_zero`), and ``0 * x`` counts only when ``x`` is finite wherever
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
