"""The human-readable report of ``ftceval assess``: one rich table per scenario."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..assess import FileOutcome

COLOURS = {"tolerant": "green", "not_tolerant": "red", "inconclusive": "yellow"}


def _steps(lower: int | None, upper: int | None, max_steps: int) -> Text:
    lo = "-" if lower is None else str(lower)
    hi = "-" if upper is None else str(upper)
    return Text(f"[{lo}, {hi}] / {max_steps}")


def render_table(outcomes: list[FileOutcome], console: Console) -> None:
    """Print, per scenario, one row per case with the verdict coloured and the proof
    sentence; warnings under each table; invalid files with their located errors."""
    for o in outcomes:
        if not o.ok:
            console.print(Text(f"{o.file}: invalid scenario", style="bold red"))
            for error in o.errors:
                console.print(Text(f"  {error}", style="red"))
            continue
        assert o.result is not None
        table = Table(title=Text(f"{o.name}  ({o.file})", style="bold"), show_lines=True)
        table.add_column("case", overflow="fold", max_width=24)
        table.add_column("verdict", no_wrap=True)
        table.add_column("steps / max", no_wrap=True)
        table.add_column("expect", no_wrap=True)
        table.add_column("proof", overflow="fold")
        notes = [Text(w, style="yellow") for w in o.result.warnings]
        for c in o.result.cases:
            expected = Text("")
            if c.expected is not None:
                mark = "ok" if c.as_expected else "FAIL"
                expected = Text(mark, style="green" if c.as_expected else "bold red")
            table.add_row(
                Text(f"{c.case}\n({c.strategy})"),
                Text(c.verdict, style=f"bold {COLOURS[c.verdict]}"),
                _steps(c.capture.lower, c.capture.upper, c.max_steps),
                expected,
                Text(c.proof),
            )
            notes.extend(Text(f"  {c.case}: {w}", style="yellow") for w in c.warnings)
        console.print(table)
        for note in notes:
            console.print(note)
