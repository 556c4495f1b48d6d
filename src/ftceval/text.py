"""Text from a user, made safe for a terminal: one line, no control sequences.

Scenario files and file names can carry ESC/OSC sequences, NUL, newlines or bidirectional
overrides; printed raw they recolour a terminal, retitle it, or forge a
``file:line:col: message`` line. Every user-provided string that reaches a terminal goes
through :func:`printable`; JSON keeps the raw text (its encoder escapes it).
"""

from __future__ import annotations


def printable(text: str) -> str:
    """``text`` with every non-printable character (controls, line breaks, format
    characters such as U+202E) replaced by its Python escape, e.g. ``\\x1b`` or ``\\n``."""
    if text.isprintable():
        return text
    return "".join(
        ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in text
    )
