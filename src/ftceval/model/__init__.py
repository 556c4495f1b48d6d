"""LPV models: safe expressions, interval enclosures, discretisation (paper, Eq. (1))."""

from .expressions import (
    CONSTANTS,
    FUNCTIONS,
    EnclosureError,
    Expression,
    ExpressionError,
    compile_expression,
)
from .interval import Interval
from .lpv import BackwardEnclosure, LPVModel, MatrixFunction, ModelError, Parameter

FUNCTIONS_AND_CONSTANTS = FUNCTIONS | frozenset(CONSTANTS)

__all__ = [
    "FUNCTIONS_AND_CONSTANTS",
    "BackwardEnclosure",
    "EnclosureError",
    "Expression",
    "ExpressionError",
    "Interval",
    "LPVModel",
    "MatrixFunction",
    "ModelError",
    "Parameter",
    "compile_expression",
]
