"""The human-readable report of ``ftceval assess``: one compact rich table per scenario (it
fits 80 columns), each case's proof as a numbered note under it, then the warnings."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..assess import FileOutcome
from ..text import printable
from .document import capture_steps_document, centre_text, steps_text
from .proofs import proof_text

COLOURS = {"tolerant": "green", "not_tolerant": "red", "inconclusive": "yellow"}


def render_table(outcomes: list[FileOutcome], console: Console) -> None:
    """Print, per scenario, one row per case with the verdict coloured, ``[lower, upper] /
        max`` (``>N``: every basin up to N ruled out; ``never``: proven impossible) and a note
        number; the proofs as numbered notes; warnings; invalid files with their located
        errors. Every user-provided string goes through :func:`~ftceval.text.printable` and
    :class:`~rich.text.Text` (no control sequences, no markup)."""
    for o in outcomes:
        if not o.ok:
            console.print(Text(printable(f"{o.file}: invalid scenario"), style="bold red"))
            for error in o.errors:
                console.print(Text(printable(f"  {error}"), style="red"))
            continue
        assert o.result is not None
        table = Table(title=Text(printable(f"{o.name}  ({o.file})"), style="bold"))
        table.add_column("case", overflow="fold", ratio=1)
        table.add_column("verdict", no_wrap=True)
        table.add_column("steps / max", no_wrap=True)
        table.add_column("expect", no_wrap=True)
        table.add_column("proof", no_wrap=True, justify="right")
        proofs = []
        notes = [Text(printable(w), style="yellow") for w in o.result.warnings]
        for number, c in enumerate(o.result.cases, start=1):
            expected = Text("")
            if c.expected is not None:
                mark = "ok" if c.as_expected else "FAIL"
                expected = Text(mark, style="green" if c.as_expected else "bold red")
            table.add_row(
                Text(printable(f"{c.case} ({c.strategy})")),
                Text(c.verdict, style=f"bold {COLOURS[c.verdict]}"),
                Text(f"{steps_text(capture_steps_document(c))} / {c.max_steps}"),
                expected,
                Text(f"[{number}]"),
            )
            sentence = f"[{number}] {c.case}: {proof_text(c.reason)}{centre_text(c)}"
            proofs.append(Text(printable(sentence)))
            notes.extend(Text(printable(f"  {c.case}: {w}"), style="yellow") for w in c.warnings)
        console.print(table)
        for proof in proofs:
            console.print(proof)
        for note in notes:
            console.print(note)
