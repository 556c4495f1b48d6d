"""Reports of assessment outcomes: JSON (for programs), JUnit XML (for CI), Markdown, rich
tables."""

from .document import case_document, summary, to_document
from .junit import to_junit
from .markdown import to_markdown
from .table import render_table

__all__ = ["case_document", "render_table", "summary", "to_document", "to_junit", "to_markdown"]
