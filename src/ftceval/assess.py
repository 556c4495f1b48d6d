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
from dataclasses import dataclass, field, replace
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


def assess_file(path: str | Path, replay: bool = False) -> FileOutcome:
    """Load and assess one file; an invalid file gives its errors, never an exception.

    ``replay`` (or the scenario's ``analysis.replay_witness``) lets a checked closed-loop
    MPC replay serve as the witness of a case the witness search left inconclusive.
    """
    try:
        scenario = load_scenario(path)
    except ScenarioError as error:
        return FileOutcome(str(path), None, None, tuple(str(p) for p in error.problems))
    result = assess_scenario(scenario)
    if replay or scenario.analysis.replay_witness:
        from .replay.witness import with_replay_witness

        cases = tuple(with_replay_witness(scenario, c) for c in result.cases)
        result = replace(result, cases=cases)
    return FileOutcome(str(path), scenario.name, result)


def assess_paths(
    paths: Iterable[str | Path],
    jobs: int = 1,
    progress: Callable[[FileOutcome], None] | None = None,
    replay: bool = False,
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
            outcomes.append(assess_file(f, replay))
            if progress:
                progress(outcomes[-1])
        return outcomes
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for outcome in pool.map(assess_file, files, [replay] * len(files)):
            outcomes.append(outcome)
            if progress:
                progress(outcome)
    return outcomes
