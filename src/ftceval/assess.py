"""The library entry point behind ``ftceval assess``: load scenario files, run Algorithm 3,
collect the outcomes in a stable order (whatever the parallelism).

Notebook use::

    from ftceval.assess import assess_paths
    outcomes = assess_paths(["scenarios/"])
    outcomes[0].result.cases[1].verdict
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from .scenario import ScenarioError, find_scenarios, load_scenario
from .viability.evaluation import ScenarioResult, assess_scenario


@dataclass(frozen=True)
class FileOutcome:
    """One scenario file: its result, or the located errors that made it invalid."""

    file: str
    name: str | None
    result: ScenarioResult | None
    errors: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return self.result is not None


def assess_file(path: str | Path) -> FileOutcome:
    """Load and assess one file; an invalid file gives its errors, never an exception."""
    try:
        scenario = load_scenario(path)
    except ScenarioError as error:
        return FileOutcome(str(path), None, None, tuple(str(p) for p in error.problems))
    return FileOutcome(str(path), scenario.name, assess_scenario(scenario))


def assess_paths(
    paths: Iterable[str | Path],
    jobs: int = 1,
    progress: Callable[[FileOutcome], None] | None = None,
) -> list[FileOutcome]:
    """Assess every scenario file in ``paths`` (folders searched recursively), in file order.

    ``jobs > 1`` uses a process pool; the outcomes are the same, in the same order.

    Raises:
        FileNotFoundError: for a path that does not exist.
    """
    files: Sequence[Path] = find_scenarios(paths)
    outcomes: list[FileOutcome] = []
    if jobs <= 1 or len(files) <= 1:
        for f in files:
            outcomes.append(assess_file(f))
            if progress:
                progress(outcomes[-1])
        return outcomes
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for outcome in pool.map(assess_file, files):
            outcomes.append(outcome)
            if progress:
                progress(outcome)
    return outcomes
