"""Zonotopes and constrained zonotopes as JSON values, losslessly (design §3, §6).

A set is one JSON object::

    {"type": "zonotope", "center": [c_1, ..., c_n],
     "generators": [[G_11, ..., G_1g], ..., [G_n1, ..., G_ng]]}
    {"type": "constrained_zonotope", "center": [...], "generators": [...],
     "A": [[A_11, ..., A_1g], ..., [A_r1, ..., A_rg]], "b": [b_1, ..., b_r]}

for ``<c, G> = {c + G xi : |xi|_inf <= 1}`` and ``<c, G, A, b>`` (the same with
``A xi = b``). ``generators`` has one row per state (``g = 0``: rows are empty lists, the
set is the point ``c``); ``A`` has one row per constraint and ``g`` columns (``r = 0``: ``A``
and ``b`` are empty lists). Numbers are JSON floats written with Python's ``repr``, which
reads back to the same binary64 value, so :func:`set_from_json` returns exactly the set that
:func:`set_to_json` was given; NaN and infinities are refused both ways (the set classes
never hold them). Cost: linear in the number of entries.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from .constrained import ConstrainedZonotope
from .zonotope import Zonotope

SetValue = Zonotope | ConstrainedZonotope


def set_document(value: SetValue) -> dict[str, Any]:
    """``value`` as a JSON-ready mapping (module docstring); floats kept exactly."""
    document: dict[str, Any] = {
        "type": "zonotope" if isinstance(value, Zonotope) else "constrained_zonotope",
        "center": [float(v) for v in value.center],
        "generators": [[float(v) for v in row] for row in value.generators],
    }
    if isinstance(value, ConstrainedZonotope):
        document["A"] = [[float(v) for v in row] for row in value.A]
        document["b"] = [float(v) for v in value.b]
    return document


def _matrix(rows: Any, columns: int, name: str) -> np.ndarray:
    """A list of equal-length rows as an (r, columns) array; ``[]`` is (0, columns)."""
    if not isinstance(rows, list) or not all(isinstance(row, list) for row in rows):
        raise ValueError(f"{name} must be a list of rows")
    if any(len(row) != columns for row in rows):
        raise ValueError(f"every row of {name} must have {columns} entries")
    return np.array(rows, dtype=np.float64).reshape(len(rows), columns)


def set_from_document(document: Any) -> SetValue:
    """The set a :func:`set_document` mapping describes.

    Raises:
        ValueError: an unknown ``type``, missing keys, ragged rows, shapes that do not
            match, or non-finite numbers.
    """
    if not isinstance(document, dict) or document.get("type") not in (
        "zonotope",
        "constrained_zonotope",
    ):
        raise ValueError('a set must be an object with "type" zonotope or constrained_zonotope')
    try:
        center, rows = document["center"], document["generators"]
    except KeyError as missing:
        raise ValueError(f"a set needs {missing}") from None
    if not isinstance(rows, list) or len(rows) != len(center):
        raise ValueError("generators must have one row per entry of the center")
    columns = len(rows[0]) if rows and isinstance(rows[0], list) else 0
    generators = _matrix(rows, columns, "generators")
    if document["type"] == "zonotope":
        return Zonotope(np.array(center, dtype=np.float64), generators)
    try:
        a_rows, b = document["A"], document["b"]
    except KeyError as missing:
        raise ValueError(f"a constrained zonotope needs {missing}") from None
    if not isinstance(b, list) or not isinstance(a_rows, list) or len(a_rows) != len(b):
        raise ValueError("A must have one row per entry of b")
    return ConstrainedZonotope(
        np.array(center, dtype=np.float64),
        generators,
        _matrix(a_rows, generators.shape[1], "A"),
        np.array(b, dtype=np.float64),
    )


def set_to_json(value: SetValue) -> str:
    """``value`` as JSON text (strict: no NaN or Infinity)."""
    return json.dumps(set_document(value), allow_nan=False)


def _refuse(name: str) -> Any:
    raise ValueError(f"non-finite number {name} in a set")


def set_from_json(text: str) -> SetValue:
    """The set in JSON ``text`` written by :func:`set_to_json`.

    Raises:
        ValueError: malformed JSON or a malformed set (see :func:`set_from_document`).
    """
    return set_from_document(json.loads(text, parse_constant=_refuse))
