"""The library entry point behind ``ftceval assess``: load scenario files, run Algorithm 3,
collect the outcomes in a stable order (whatever the backend: this process, a local
process pool or a Dask cluster, :mod:`ftceval.execution`).

Each file's outcome is independent: an invalid file gives its located errors, and an
unexpected exception while assessing one file (a bug, or a numerical breakdown the loader
could not foresee) becomes that file's one-line internal error; the other files are still
assessed and reported. A file whose worker died (killed, out of memory, a lost Dask
worker) gets an internal error the same way.

Notebook use::

    from ftceval.assess import assess_paths
    outcomes = assess_paths(["scenarios/"])
    outcomes[0].result.cases[1].verdict
"""

from __future__ import annotations

import contextlib
import functools
import signal
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from .execution import SERIAL, Backend, Failure, describe, open_runner
from .model import ModelError
from .scenario import ScenarioError, find_scenarios, load_scenario
from .scenario.limits import ProverOverride, with_case_time_limit, with_prover_budget
from .text import printable
from .viability.evaluation import ScenarioResult, assess_scenario

MAX_NUMERICAL_WARNINGS = 5  # distinct numpy/scipy warnings kept per file
DEFAULT_TIME_LIMIT = 600.0  # seconds of wall clock per file; None or 0: no limit


class TimeLimitExceeded(BaseException):
    """Raised by the alarm of :func:`_time_limit`. A BaseException, so that no ``except
    Exception`` on the way swallows it."""


@dataclass(frozen=True)
class FileOutcome:
    """One scenario file: its result, or the errors that made it fail.

    ``internal`` marks an error that is ftceval's fault, not the file's (exit code 3).
    """

    file: str
    name: str | None
    result: ScenarioResult | None
    errors: tuple[str, ...] = field(default=())
    internal: bool = False

    @property
    def ok(self) -> bool:
        return self.result is not None


def internal_error(
    path: str | Path, error: BaseException | Failure, name: str | None = None
) -> FileOutcome:
    """The outcome of a file whose assessment raised ``error`` (or failed on a worker):
    one printable line naming the file and the exception."""
    what = error.error if isinstance(error, Failure) else describe(error)
    line = f"{path}: internal error (a bug in ftceval, please report it with this file): {what}"
    return FileOutcome(str(path), name, None, (printable(line),), internal=True)


@dataclass(frozen=True)
class AssessOptions:
    """How every file of a run is assessed (:func:`assess_file`)."""

    replay: bool = False
    time_limit: float | None = DEFAULT_TIME_LIMIT
    strict: bool = False
    case_time_limit: float | None = None
    limits: Mapping[str, int] = field(default_factory=dict)
    prover: ProverOverride = field(default_factory=ProverOverride)


def assess_file(path: str | Path, options: AssessOptions = AssessOptions()) -> FileOutcome:
    """Load and assess one file with ``options``; never raises for a bad file or a failed
    computation. The fields of :class:`AssessOptions`:

    ``time_limit`` (seconds of wall clock; None or 0 for none) bounds the assessment: a file
    that runs longer gets an error naming the limit: a backstop, enforced with SIGALRM (so
    only in a main thread). ``case_time_limit`` (seconds per case; None: the scenario's
    ``analysis.time_limit``) makes a case that runs longer ``inconclusive`` with reason
    "time limit", the other cases still assessed. ``strict``: the scenario's warnings are
    errors. ``limits`` (``--limit``) are in force over the file's ``analysis.limits``,
    ``prover`` (``--prover-max-boxes``, ``--prover-max-seconds``) over its
    ``analysis.prover`` budget (the result's warnings say so).

    ``replay`` (or the scenario's ``analysis.replay_witness``) lets a checked closed-loop
    MPC replay serve as the witness of a case the witness search left inconclusive.
    Runtime warnings raised on the way (numpy's overflow, invalid value, ...) become warnings
    of the result instead of reaching the terminal; other library warnings are dropped.
    """
    time_limit = options.time_limit
    try:
        scenario = load_scenario(path, options.strict, options.limits)
    except ScenarioError as error:
        return FileOutcome(str(path), None, None, tuple(str(p) for p in error.problems))
    scenario = with_case_time_limit(scenario, options.case_time_limit)
    scenario = with_prover_budget(scenario, options.prover)
    try:
        with _time_limit(time_limit), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = assess_scenario(scenario)
            if options.replay or scenario.analysis.replay_witness:
                from .replay.witness import with_replay_witness

                cases = tuple(with_replay_witness(scenario, c) for c in result.cases)
                result = replace(result, cases=cases)
    except ModelError as error:
        line = printable(f"{path}: model: {error}")
        return FileOutcome(str(path), scenario.name, None, (line,))
    except TimeLimitExceeded:
        line = f"{path}: time limit of {time_limit:g} s exceeded (raise it with --time-limit)"
        return FileOutcome(str(path), scenario.name, None, (printable(line),))
    except Exception as error:  # one file's failure must not lose the others' results
        return internal_error(path, error, scenario.name)
    numerical = _numerical_warnings(
        [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    )
    if numerical:
        result = replace(result, warnings=(*result.warnings, *numerical))
    return FileOutcome(str(path), scenario.name, result)


@contextlib.contextmanager
def _time_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`TimeLimitExceeded` in this thread after ``seconds`` of wall clock."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum: int, frame: object) -> None:
        raise TimeLimitExceeded

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _numerical_warnings(messages: Sequence[str]) -> tuple[str, ...]:
    counts: dict[str, int] = {}
    for message in messages:
        counts[message] = counts.get(message, 0) + 1
    return tuple(
        printable(f"numerical warning during the assessment ({n}x): {message}")
        for message, n in list(counts.items())[:MAX_NUMERICAL_WARNINGS]
    )


def assess_paths(
    paths: Iterable[str | Path],
    backend: Backend = SERIAL,
    progress: Callable[[FileOutcome], None] | None = None,
    options: AssessOptions = AssessOptions(),
) -> list[FileOutcome]:
    """Assess every scenario file in ``paths`` (folders searched recursively), in file order.

    ``options`` apply to each file
    (:func:`assess_file`; the per-file time limit is not enforced on Dask workers, whose
    tasks do not run in a main thread; the per-case one is). The files
    run on ``backend`` (:mod:`ftceval.execution`); the outcomes are the same, in the same
    order. A file whose worker dies (killed, out of memory) gets an internal error, the
    others keep their results. On an interrupt (KeyboardInterrupt, SystemExit) the workers
    are stopped before the exception propagates. ``progress`` is called once per file as
    it finishes.

    Raises:
        FileNotFoundError: for a path that does not exist.
        BackendError: the backend cannot be used (:func:`ftceval.execution.connect`).
    """
    files: Sequence[Path] = find_scenarios(paths)

    def outcome(path: Path, result: FileOutcome | Failure) -> FileOutcome:
        return result if isinstance(result, FileOutcome) else internal_error(path, result)

    def done(i: int, result: FileOutcome | Failure) -> None:
        if progress is not None:
            progress(outcome(files[i], result))

    if not files:
        return []
    task = functools.partial(assess_file, options=options)
    with open_runner(backend) as runner:
        results = runner.map(task, files, done)
    return [outcome(f, r) for f, r in zip(files, results, strict=True)]
