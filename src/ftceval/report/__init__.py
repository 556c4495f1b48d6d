"""Reports of assessment outcomes: JSON (for programs), JUnit XML (for CI), Markdown, rich
tables."""

from .document import case_document, steps_text, summary, to_document, to_json
from .junit import to_junit
from .markdown import to_markdown
from .replay import render_replay_table, replay_document
from .table import render_table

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
