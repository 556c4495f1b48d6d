"""Plant models: safe expressions (``expressions``, compiled by ``program``), interval
arithmetic (``interval``), the step as a map with guaranteed graph enclosures (``plant``,
design §7), what every model form shares (``base``), the LPV form of Eq. (1) (``lpv``) with
its discretisation (``discretisation``), backward-step enclosures (``enclosures``) and
invertibility checks (``checks``), and models written as ``dynamics`` (``dynamics``)."""

from .base import ModelError, OperatingPoint, Parameter, SteppedModel
from .dynamics import DynamicsModel, linear_form
from .enclosures import BackwardEnclosure
from .expressions import (
    CONSTANTS,
    FUNCTIONS,
    EnclosureError,
    Expression,
    ExpressionError,
    compile_expression,
)
from .interval import Interval
from .lpv import LPVModel, MatrixFunction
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
