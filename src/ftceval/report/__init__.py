"""Reports of assessment outcomes: JSON (for programs), JUnit XML (for CI), Markdown, rich
tables.

Each name is imported from its module when first asked for (PEP 562): a JSON report loads
neither rich nor the replay modules."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .document import case_document, steps_text, summary, to_document, to_json
    from .junit import to_junit
    from .markdown import to_markdown
    from .replay import render_replay_table, replay_document
    from .table import render_table

_MODULES = {
    "case_document": "document",
    "steps_text": "document",
    "summary": "document",
    "to_document": "document",
    "to_json": "document",
    "to_junit": "junit",
    "to_markdown": "markdown",
    "render_replay_table": "replay",
    "replay_document": "replay",
    "render_table": "table",
}

__all__ = [
    "case_document",
    "render_replay_table",
    "render_table",
    "replay_document",
    "steps_text",
    "summary",
    "to_document",
    "to_json",
    "to_junit",
    "to_markdown",
]


def __getattr__(name: str) -> Any:
    if name not in _MODULES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{_MODULES[name]}", __name__), name)
