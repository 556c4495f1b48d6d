"""Plant models: safe expressions, interval enclosures, the LPV form of Eq. (1) and the step
as a map with guaranteed graph enclosures (design §7)."""

from .base import OperatingPoint, SteppedModel
from .dynamics import DynamicsModel, linear_form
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
from .plant import GraphEnclosure, MapError, ModelStructure, StepMap

FUNCTIONS_AND_CONSTANTS = FUNCTIONS | frozenset(CONSTANTS)

__all__ = [
    "FUNCTIONS_AND_CONSTANTS",
    "BackwardEnclosure",
    "DynamicsModel",
    "EnclosureError",
    "Expression",
    "ExpressionError",
    "GraphEnclosure",
    "Interval",
    "LPVModel",
    "MapError",
    "MatrixFunction",
    "ModelError",
    "ModelStructure",
    "OperatingPoint",
    "Parameter",
    "StepMap",
    "SteppedModel",
    "compile_expression",
    "linear_form",
]
