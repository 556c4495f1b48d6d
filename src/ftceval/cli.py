"""Command-line interface: a thin layer over the library API.

Only this module prints or exits. Heavy libraries (numpy, scipy, matplotlib, osqp) are
imported inside the commands, so ``ftceval --help`` starts fast.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from typing import Annotated, Any, Literal

import typer

from . import __version__

app = typer.Typer(
    name="ftceval",
    help=(
        "Prove whether an MPC-controlled LPV plant with faulty actuators can still reach its "
        "target in time (viability kernels and capture basins on zonotopes)."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"ftceval {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """ftceval: actuator fault-tolerance evaluation with viability theory."""


EXIT_OK, EXIT_UNEXPECTED, EXIT_INVALID, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _fail_usage(message: str) -> typer.Exit:
    from .text import printable

    typer.echo(printable(f"ftceval: {message}"), err=True)
    return typer.Exit(EXIT_INVALID)


def _emit(text: str) -> None:
    """Write the report to stdout; a closed or failing stdout is an error (exit 2), never a
    report silently lost."""
    import contextlib
    import os
    import sys

    if sys.stdout is None:
        raise _fail_usage("stdout is closed: the report cannot be written (use --output)")
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except OSError as error:
        # keep the interpreter's final flush from failing again on the same stream
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise _fail_usage(f"cannot write the report to stdout: {error.strerror or error}") from None


def _check_target(path: str) -> None:
    """Refuse an output file that cannot be written, before any computation."""
    import os
    from pathlib import Path

    target = Path(path)
    folder = target.parent
    if target.is_dir():
        raise _fail_usage(f"{path} is a folder, not a file")
    if not folder.is_dir():
        raise _fail_usage(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK) or (
        target.exists() and not os.access(target, os.W_OK)
    ):
        raise _fail_usage(f"cannot write {path}: permission denied")


def _write_atomic(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename:
    a failure (full disk, ...) leaves any previous file intact and is an error (exit 2)."""
    import os
    import tempfile
    from pathlib import Path

    target = Path(path)
    handle = tempfile.NamedTemporaryFile(  # noqa: SIM115  (closed below, then renamed)
        "w", dir=target.parent, prefix=f".{target.name}.", suffix=".tmp", delete=False
    )
    try:
        with handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(handle.name, _file_mode(target))
        os.replace(handle.name, target)
    except OSError as error:
        Path(handle.name).unlink(missing_ok=True)
        raise _fail_usage(f"cannot write {path}: {error.strerror or error}") from None


def _file_mode(target: Any) -> int:
    """The mode a plain ``open(target, "w")`` would give: the existing file's, else 0o666
    minus the umask (a temporary file is created 0o600)."""
    import os
    import stat

    if target.exists():
        return stat.S_IMODE(target.stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _json(data: Any) -> str:
    """Indented JSON in which a non-finite float (never valid JSON) is ``null``."""
    import json
    import math

    def finite(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: finite(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [finite(v) for v in value]
        return value

    return json.dumps(finite(data), indent=2, allow_nan=False) + "\n"


def _rendered(render: Callable[[Any], None], to_terminal: bool) -> str:
    """What ``render(console)`` prints, as text (coloured when it goes to a terminal)."""
    import io

    from rich.console import Console

    buffer = io.StringIO()
    width = Console().width if to_terminal else 160
    render(Console(file=buffer, width=width, force_terminal=to_terminal))
    return buffer.getvalue()


@contextlib.contextmanager
def _guard(file: str) -> Iterator[None]:
    """Around the computation on a loaded scenario (replay, plot): a figure that cannot be
    written is exit 2, any other exception one line naming the file and exit 3, runtime
    warnings one note on stderr instead of numpy's raw lines."""
    import warnings

    from .text import printable

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        except (typer.Exit, KeyboardInterrupt):
            raise
        except OSError as error:
            where = error.filename or "the output"
            raise _fail_usage(f"cannot write {where}: {error.strerror}") from None
        except Exception as error:
            typer.echo(_internal(file, error), err=True)
            raise typer.Exit(EXIT_INTERNAL) from None
    numerical = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if numerical:
        first = numerical[0].message
        note = f"ftceval: note: {len(numerical)} numerical warning(s) on the way, first: {first}"
        typer.echo(printable(note), err=True)


def _internal(file: str, error: BaseException) -> str:
    from .assess import internal_error

    return internal_error(file, error).errors[0]


def _cap_jobs(jobs: int) -> int:
    """At most one process per CPU: more only competes for the same cores."""
    import os

    cpus = os.cpu_count() or 1
    if jobs > cpus:
        typer.echo(f"ftceval: note: --jobs {jobs} lowered to {cpus} (the number of CPUs)", err=True)
    return min(jobs, cpus)


def _backend(jobs: int, dask: str | None) -> Any:
    """The :class:`ftceval.execution.Backend` of ``--jobs`` and ``--dask`` (an empty
    address, e.g. an exported empty FTCEVAL_DASK_SCHEDULER, means none)."""
    from .execution import Backend

    if dask is None or not dask.strip():
        return Backend(jobs=_cap_jobs(jobs))
    if jobs > 1:
        raise _fail_usage(
            "--jobs and --dask (or FTCEVAL_DASK_SCHEDULER) exclude each other: "
            "the cluster's workers run the tasks"
        )
    return Backend(dask=dask.strip())


@contextlib.contextmanager
def _progress(label: str, total: int | None) -> Iterator[Callable[[Any], None] | None]:
    """A bar of items done / total (``?`` when unknown) on stderr, only when stderr is a
    terminal and not in CI; never on stdout. Yields the callback to call per item."""
    import os
    import sys

    if not sys.stderr.isatty() or os.environ.get("CI"):
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(label, total=total)
        yield lambda _: bar.advance(task)


STRICT_HELP = "Treat warnings (e.g. an implausible Euler step) as errors."
DASK_HELP = (
    "Run on the Dask cluster whose scheduler is at this address, e.g. tcp://host:8786 "
    "(needs pip install 'ftceval[dask]', and ftceval on the workers)."
)
DASK_ENV = "FTCEVAL_DASK_SCHEDULER"  # ftceval.execution.DASK_ENV (not imported: fast --help)
PATHS = typer.Argument(help="Scenario files, or folders searched recursively for *.yaml / *.yml.")
SCENARIO = typer.Argument(metavar="SCENARIO", help="A scenario file.")
JOBS = typer.Option("--jobs", "-j", min=1, help="Parallel processes (at most the CPU count).")
STRICT = typer.Option("--strict", help=STRICT_HELP)
DASK = typer.Option("--dask", envvar=DASK_ENV, help=DASK_HELP)
LIMIT = typer.Option(
    "--limit",
    metavar="NAME=VALUE",
    help="Raise (or lower) one limit of analysis.limits, e.g. grid_points=50000, over the "
    "file's value, up to its hard ceiling (repeatable; see Limits in scenarios/README.md).",
)


def _limits(texts: list[str] | None) -> dict[str, int]:
    """The ``--limit`` options, or a usage error (exit 2) naming what is wrong."""
    from .scenario.limits import parse_limits

    try:
        return parse_limits(texts or [])
    except ValueError as error:
        raise _fail_usage(str(error)) from None


CASE_TIME_LIMIT = typer.Option(
    "--case-time-limit",
    min=0.0,
    help="Seconds of wall clock per case (default: the scenario's analysis.time_limit, else "
    "none): a case still running then is inconclusive with reason 'time limit'; the other "
    "cases are assessed as usual.",
)
PROVER_MAX_BOXES = typer.Option(
    "--prover-max-boxes",
    metavar="BOXES",
    help="Boxes per horizon of the forward prover, in force over max_boxes of every file's "
    "analysis.prover (within the same bounds); the report's warnings note it.",
)
PROVER_MAX_SECONDS = typer.Option(
    "--prover-max-seconds",
    metavar="SECONDS",
    help="Seconds per horizon of the forward prover, in force over max_seconds of every "
    "file's analysis.prover (within the same bounds; a case time limit still cuts it short).",
)


OUTPUT = typer.Option("--output", "-o", help="Write the report to this file.")
FIGURE = typer.Option("--plot", help="Also write the figure (png, svg or pdf).")
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _alternatives(choices: Sequence[str]) -> str:
    """``a, b or c``."""
    return f"{', '.join(choices[:-1])} or {choices[-1]}" if len(choices) > 1 else choices[0]


def _format(*choices: str) -> Any:
    """The ``--format`` option of a command with these ``choices``; :func:`_one_of` checks
    the value."""
    return typer.Option("--format", "-f", help=f"{_alternatives(choices)}.")


def _one_of(option: str, value: str, choices: Sequence[str]) -> None:
    """Refuse a value of ``option`` outside ``choices`` (exit 2)."""
    if value not in choices:
        raise _fail_usage(f"{option} must be {_alternatives(choices)}")


def _figure_target(option: str, path: str) -> None:
    """Refuse a figure file that is not png, svg or pdf, or cannot be written (exit 2),
    before any computation."""
    from pathlib import Path

    if Path(path).suffix.lower() not in FIGURE_SUFFIXES:
        raise _fail_usage(f"{option} must end in {_alternatives(FIGURE_SUFFIXES)}")
    _check_target(path)


def _prover_override(max_boxes: int | None, max_seconds: float | None) -> Any:
    """The ``--prover-max-*`` options as a :class:`ftceval.scenario.limits.ProverOverride`,
    or a usage error (exit 2) naming the option and the bound it breaks."""
    from .scenario.limits import ProverOverride

    try:
        return ProverOverride(max_boxes, max_seconds)
    except ValueError as error:
        raise _fail_usage(str(error)) from None


@app.command()
def check(
    paths: Annotated[list[str], PATHS],
    strict: Annotated[bool, STRICT] = False,
    limit: Annotated[list[str] | None, LIMIT] = None,
) -> None:
    """Validate scenario files without computing anything.

    Prints one line per problem as FILE:LINE:COLUMN: FIELD: MESSAGE (warnings are marked)
    and a summary. Exit code 0 when every file is valid, 2 otherwise (3 when ftceval itself
    failed on a file: a bug, reported with the file's name).
    """
    from .scenario import ScenarioError, find_scenarios, load_scenario

    limits = _limits(limit)
    try:
        files = find_scenarios(paths)
    except FileNotFoundError as error:
        raise _fail_usage(f"no such file or folder: {error}") from None
    if not files:
        raise _fail_usage("no scenario files found")
    invalid = internal = 0
    lines: list[str] = []
    for file in files:
        try:
            scenario = load_scenario(file, strict, limits)
        except ScenarioError as error:
            invalid += 1
            lines.extend(str(problem) for problem in error.problems)
            continue
        except Exception as error:  # a bug: say so, name the file, go on with the others
            internal += 1
            lines.append(_internal(str(file), error))
            continue
        lines.extend(scenario.warnings)
    _emit("".join(f"{line}\n" for line in lines))
    typer.echo(f"{len(files) - invalid - internal} valid, {invalid + internal} invalid", err=True)
    raise typer.Exit(EXIT_INTERNAL if internal else EXIT_INVALID if invalid else EXIT_OK)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the scenario format.

    Editors complete and check scenario files with it: save it (e.g. as
    scenarios/ftceval.schema.json) and start a scenario with the line
    `# yaml-language-server: $schema=../ftceval.schema.json`.
    """
    from .scenario.schema import shipped_schema

    _emit(shipped_schema())


FORMATS = ("table", "json", "junit", "markdown")
FAIL_ON = ("not_tolerant", "inconclusive")
REPLAY_FORMATS = ("table", "json")
STARTS = ("timeline", "analysis")
PLOT_KINDS = ("sets", "replay", "all")
SWEEP_FORMATS = ("table", "json", "csv")


@app.command()
def assess(
    paths: Annotated[list[str], PATHS],
    output_format: Annotated[str, _format(*FORMATS)] = "table",
    output: Annotated[str | None, OUTPUT] = None,
    jobs: Annotated[int, JOBS] = 1,
    fail_on: Annotated[
        list[str] | None,
        typer.Option(
            "--fail-on", help="Also exit 1 when this verdict appears (not_tolerant, inconclusive)."
        ),
    ] = None,
    replay: Annotated[
        bool,
        typer.Option(
            "--replay",
            help="Let a checked closed-loop MPC replay witness a case left inconclusive.",
        ),
    ] = False,
    time_limit: Annotated[
        float,
        typer.Option(
            "--time-limit",
            min=0.0,
            help="Seconds of wall clock per file (0: none); a file over it is an error. "
            "A backstop: --case-time-limit makes a slow case inconclusive instead.",
        ),
    ] = 600.0,  # ftceval.assess.DEFAULT_TIME_LIMIT (not imported: --help stays fast)
    case_time_limit: Annotated[float | None, CASE_TIME_LIMIT] = None,
    limit: Annotated[list[str] | None, LIMIT] = None,
    prover_max_boxes: Annotated[int | None, PROVER_MAX_BOXES] = None,
    prover_max_seconds: Annotated[float | None, PROVER_MAX_SECONDS] = None,
    strict: Annotated[bool, STRICT] = False,
    dask: Annotated[str | None, DASK] = None,
    sets_out: Annotated[
        str | None,
        typer.Option(
            "--sets-out",
            help="Also write each scenario's kernels and basins as JSON into this folder.",
        ),
    ] = None,
) -> None:
    """Decide, for the healthy plant and each fault, whether the target is reachable in time.

    Runs the paper's Algorithm 3 on every case: viability kernel under the faulty bounds,
    capture basins, capture_steps = [lower, upper], and a verdict with what proves it:
    not_tolerant (an over-approximated basin misses the initial state), tolerant (a witness
    re-checked on the model), or inconclusive.

    Exit codes: 0 every file valid and every `expect` met; 1 an expectation failed (or a
    --fail-on verdict appeared); 2 invalid input or usage, or the report could not be
    written; 3 ftceval failed on a file (a bug: that file is reported as an error, the
    others as usual); 130 interrupted (SIGINT or SIGTERM; the workers are stopped).
    """
    import sys

    from .assess import AssessOptions, assess_paths
    from .execution import BackendError
    from .scenario import find_scenarios

    _one_of("--format", output_format, FORMATS)
    bad = [v for v in fail_on or [] if v not in FAIL_ON]
    if bad:
        raise _fail_usage(f"--fail-on takes {' or '.join(FAIL_ON)}, not {', '.join(bad)}")
    if output:
        _check_target(output)
    elif sys.stdout is None:
        raise _fail_usage("stdout is closed: the report cannot be written (use --output)")
    options = AssessOptions(
        replay,
        time_limit,
        strict,
        case_time_limit,
        _limits(limit),
        _prover_override(prover_max_boxes, prover_max_seconds),
    )
    backend = _backend(jobs, dask)
    try:
        with _interruptible(backend), _progress("assessing", len(find_scenarios(paths))) as bar:
            outcomes = assess_paths(paths, backend, bar, options)
    except FileNotFoundError as error:
        raise _fail_usage(f"no such file or folder: {error}") from None
    except BackendError as error:
        raise _fail_usage(str(error)) from None
    if not outcomes:
        raise _fail_usage("no scenario files found")
    if sets_out:
        from .report.sets_export import write_sets

        try:
            write_sets(outcomes, sets_out)
        except OSError as error:
            raise _fail_usage(f"--sets-out: {error}") from None
    failing = frozenset(fail_on or [])
    text = _report(outcomes, output_format, failing, output is None and sys.stdout.isatty())
    if output:
        _write_atomic(output, text)
    else:
        _emit(text)
    cases = [c for o in outcomes if o.result for c in o.result.cases]
    if any(o.internal for o in outcomes):
        raise typer.Exit(EXIT_INTERNAL)
    if any(not o.ok for o in outcomes):
        raise typer.Exit(EXIT_INVALID)
    if any(c.as_expected is False for c in cases) or any(c.verdict in failing for c in cases):
        raise typer.Exit(EXIT_UNEXPECTED)
    raise typer.Exit(EXIT_OK)


def _report(outcomes: Any, output_format: str, failing: frozenset[str], terminal: bool) -> str:
    """The assessment report in ``output_format``, importing only that format's module
    (rich only for the table)."""
    if output_format == "json":
        from .report.document import to_document

        return _json(to_document(outcomes))
    if output_format == "junit":
        from .report.junit import to_junit

        return to_junit(outcomes, failing)
    if output_format == "markdown":
        from .report.document import to_document
        from .report.markdown import to_markdown

        return to_markdown(to_document(outcomes))
    from .report.table import render_table

    return _rendered(lambda console: render_table(outcomes, console), terminal)


def _interrupt(signum: int, frame: Any) -> None:
    """SIGTERM handled like SIGINT: unwind, stop the workers, exit 130."""
    raise KeyboardInterrupt


@contextlib.contextmanager
def _interruptible(backend: Any) -> Iterator[None]:
    """SIGINT or SIGTERM during the block: the backend's workers are stopped (local
    processes killed, Dask tasks cancelled) on the way out, then exit 130."""
    import os
    import signal
    import sys

    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    except KeyboardInterrupt:
        typer.echo("ftceval: interrupted", err=True)
        if backend.jobs > 1:
            # the killed pool's manager thread would print a traceback from the interpreter's
            # exit handlers (threading._shutdown): leave without them, streams flushed
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_INTERRUPTED)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    finally:
        signal.signal(signal.SIGTERM, previous)


def _load_or_exit(path: str, limits: dict[str, int] | None = None) -> Any:
    from .scenario import ScenarioError, load_scenario

    try:
        return load_scenario(path, limits=limits or {})
    except ScenarioError as error:
        for problem in error.problems:
            typer.echo(str(problem), err=True)
        raise typer.Exit(EXIT_INVALID) from None


@app.command()
def replay(
    scenario_file: Annotated[str, SCENARIO],
    fault: Annotated[
        str | None, typer.Option("--fault", help="Only this fault (and the healthy run).")
    ] = None,
    output_format: Annotated[str, _format(*REPLAY_FORMATS)] = "table",
    plot_file: Annotated[str | None, FIGURE] = None,
    detection_delay: Annotated[
        float | None,
        typer.Option(
            "--detection-delay",
            min=0.0,
            help="Seconds until the MPC knows the faulty bounds (default: mpc.detection_delay).",
        ),
    ] = None,
    start: Annotated[
        str,
        typer.Option(
            "--start",
            help="timeline (healthy run, fault window, recovery) or analysis (from E0).",
        ),
    ] = "timeline",
) -> None:
    """Simulate the closed loop under the linearised MPC (OSQP), healthy run and faults.

    Reports, per run, the step at which the target is entered after the capture clock starts
    (fault onset, or its end for phase: after), the closed-loop cost J and the check
    J_f <= (1 + alpha) J_0, state-constraint violations, divergence, and the solver
    statistics. Stdout carries only the report (JSON is strict: no NaN).
    """
    _one_of("--format", output_format, REPLAY_FORMATS)
    _one_of("--start", start, STARTS)
    if plot_file:
        _figure_target("--plot", plot_file)
    scenario = _load_or_exit(scenario_file)
    with _guard(scenario_file):
        text = _replay_report(
            scenario,
            fault,
            detection_delay,
            "analysis" if start == "analysis" else "timeline",
            output_format,
            plot_file,
        )
    _emit(text)


def _replay_report(
    scenario: Any,
    fault: str | None,
    detection_delay: float | None,
    start: Literal["timeline", "analysis"],
    output_format: str,
    plot_file: str | None,
) -> str:
    """The replay's report text (and figure, when asked), built by :mod:`.report.replay`."""
    import sys

    from .replay import replay_scenario
    from .report import render_replay_table, replay_document, to_json

    try:
        results = replay_scenario(scenario, fault, detection_delay, start)
    except KeyError as error:
        raise _fail_usage(str(error.args[0])) from None
    if plot_file:
        from .plot import plot_replay, save

        save(plot_replay(scenario, results), plot_file)
    document = replay_document(scenario, results)
    if output_format == "json":
        return to_json(document)
    return _rendered(lambda console: render_replay_table(document, console), sys.stdout.isatty())


@app.command()
def plot(
    scenario_file: Annotated[str, SCENARIO],
    out: Annotated[str, typer.Option("--out", "-o", help="Output file: .png, .svg or .pdf.")],
    fault: Annotated[
        str | None, typer.Option("--fault", help="Only this case (a fault name or healthy).")
    ] = None,
    dims: Annotated[str, typer.Option("--dims", help="Two state indices, e.g. 0,1.")] = "0,1",
    kind: Annotated[str, typer.Option("--kind", help="sets, replay or all.")] = "sets",
) -> None:
    """Draw the viability kernel and capture basins (sets), the closed-loop replay, or both.

    `all` writes two files: OUT with `-sets` and `-replay` before the extension.
    """
    from pathlib import Path

    from .plot import plot_replay, plot_sets, save
    from .replay import replay_scenario
    from .text import printable
    from .viability.evaluation import case_sets

    _one_of("--kind", kind, PLOT_KINDS)
    targets = {"sets": [out], "replay": [out]}.get(kind) or [
        str(Path(out).with_stem(Path(out).stem + "-sets")),
        str(Path(out).with_stem(Path(out).stem + "-replay")),
    ]
    for target in targets:
        _figure_target("--out", target)
    try:
        pair = tuple(int(v) for v in dims.split(","))
    except ValueError:
        raise _fail_usage("--dims takes two integers, e.g. 0,1") from None
    scenario = _load_or_exit(scenario_file)
    if len(pair) != 2 or not all(0 <= d < scenario.model.n_states for d in pair):
        raise _fail_usage(f"--dims needs two state indices in 0..{scenario.model.n_states - 1}")
    cases = [c for c in scenario.cases if fault is None or c.name == fault]
    if not cases:
        raise _fail_usage(f"no case {fault!r} (cases: {', '.join(c.name for c in scenario.cases)})")
    with _guard(scenario_file):
        if kind in ("sets", "all"):
            sets = [case_sets(scenario, c) for c in cases]
            save(plot_sets(scenario, cases, sets, (pair[0], pair[1])), targets[0])
        if kind in ("replay", "all"):
            results = replay_scenario(scenario, None if fault is None else fault)
            save(plot_replay(scenario, results), targets[-1])
    _emit("".join(f"{printable(t)}\n" for t in targets))


def _steps_range(text: str | None) -> tuple[int, int] | None:
    """``--max-steps A:B`` as ``(A, B)``, or a usage error (exit 2)."""
    if text is None:
        return None
    try:
        first, last = (int(v) for v in text.split(":"))
    except ValueError:
        raise _fail_usage("--max-steps takes A:B, e.g. 1:20") from None
    if not 0 <= first <= last <= 1000:
        raise _fail_usage("--max-steps needs 0 <= A <= B <= 1000")
    return first, last


# the options of a sweep (each one left out: the value of the scenario's sweep: block)
SWEPT_FAULT = typer.Option("--fault", help="The fault whose severity varies.")
SWEPT_INPUT = typer.Option("--input", help="The input whose bound varies.")
MILDEST = typer.Option("--from", help="The mildest value of the bound (or factor).")
HARSHEST = typer.Option("--to", help="The harshest value of the bound (or factor).")
SEVERITY_KIND = typer.Option(
    "--kind",
    help="upper or lower (that bound of the input), or effectiveness (factor); default upper.",
)
RESOLUTION = typer.Option("--resolution", help="Bisection stops below this gap (default range/64).")
MAX_STEPS_MAP = typer.Option(
    "--max-steps",
    help="A:B for a severity x max_steps map (grid of --points values), else the case's.",
)
POINTS = typer.Option("--points", help="Grid values of a map or a fallback grid (default 9).")


@app.command()
def sweep(
    scenario_file: Annotated[str, SCENARIO],
    fault: Annotated[str | None, SWEPT_FAULT] = None,
    input_name: Annotated[str | None, SWEPT_INPUT] = None,
    mildest: Annotated[float | None, MILDEST] = None,
    harshest: Annotated[float | None, HARSHEST] = None,
    kind: Annotated[str | None, SEVERITY_KIND] = None,
    resolution: Annotated[float | None, RESOLUTION] = None,
    max_steps: Annotated[str | None, MAX_STEPS_MAP] = None,
    points: Annotated[int | None, POINTS] = None,
    output_format: Annotated[str, _format(*SWEEP_FORMATS)] = "table",
    output: Annotated[str | None, OUTPUT] = None,
    plot_file: Annotated[str | None, FIGURE] = None,
    jobs: Annotated[int, JOBS] = 1,
    dask: Annotated[str | None, DASK] = None,
    case_time_limit: Annotated[float | None, CASE_TIME_LIMIT] = None,
    limit: Annotated[list[str] | None, LIMIT] = None,
) -> None:
    """How much of an actuator can the plant lose? Bracket the critical fault severity.

    The true minimum capture steps never decrease as the faulty input box shrinks, so the
    sweep bisects: it reports the most severe value proven tolerant and the least severe
    value proven not_tolerant, each with its proof, and the inconclusive band between. Where
    the boxes are not nested (an effectiveness factor with 0 outside the input box) a plain
    grid is assessed instead, and the report says so. With --max-steps A:B the verdict map
    over severity x max_steps is computed (one assessment per value). Options left out are
    taken from the scenario's `sweep:` block.

    The points run in this process, on --jobs local processes or on a Dask cluster
    (--dask); the report is the same. A point whose assessment fails is reported as such
    (inconclusive, its proof says why) and the exit code is 3.
    """
    import io
    import json

    import numpy as np
    from rich.console import Console

    from .execution import BackendError
    from .report.sweep import render_sweep, sweep_csv, sweep_document
    from .sweep import (
        SeverityAxis,
        SweepError,
        planned_points,
        requested_sweep,
        sweep_map,
        sweep_severity,
    )

    _one_of("--format", output_format, SWEEP_FORMATS)
    if output:
        _check_target(output)
    if plot_file:
        _figure_target("--plot", plot_file)
    from .scenario.limits import with_case_time_limit

    scenario = with_case_time_limit(_load_or_exit(scenario_file, _limits(limit)), case_time_limit)
    try:
        request = requested_sweep(
            scenario.sweep,
            {
                "fault": fault,
                "input": input_name,
                "kind": kind,
                "mildest": mildest,
                "harshest": harshest,
                "resolution": resolution,
                "points": points,
                "max_steps": _steps_range(max_steps),
            },
        )
    except SweepError as error:
        raise _fail_usage(str(error)) from None
    axis = SeverityAxis.of(request)
    first_last = request.max_steps
    steps = None if first_last is None else list(range(first_last[0], first_last[1] + 1))
    backend = _backend(jobs, dask)
    result: Any
    with _interruptible(backend), _guard(scenario_file):
        try:
            if steps is None:
                planned = planned_points(scenario, axis, request.points)
                with _progress("sweeping", planned) as advance:
                    result = sweep_severity(
                        scenario,
                        axis,
                        request.gap,
                        points=request.points,
                        backend=backend,
                        progress=advance,
                    )
            else:
                values = list(np.linspace(axis.mildest, axis.harshest, request.points))
                with _progress("sweeping", len(values)) as advance:
                    result = sweep_map(scenario, axis, values, steps, backend, advance)
        except (SweepError, BackendError) as error:
            raise _fail_usage(str(error)) from None
        if plot_file:
            from .plot import save
            from .plot.sweep import plot_sweep, plot_sweep_map

            save(plot_sweep(result) if steps is None else plot_sweep_map(result), plot_file)
    if output_format == "json":
        text = json.dumps(sweep_document(result), indent=2, allow_nan=False) + "\n"
    elif output_format == "csv" or steps is not None:
        text = sweep_csv(result)
    else:
        console = Console(file=io.StringIO(), width=100, force_terminal=False)
        render_sweep(result, console)
        text = console.file.getvalue()  # type: ignore[attr-defined]
    if output:
        _write_atomic(output, text)
    else:
        _emit(text)
    failed = [p for p in result.points if p.error is not None]
    if failed:
        typer.echo(f"ftceval: {len(failed)} point(s) failed, see their proofs", err=True)
        raise typer.Exit(EXIT_INTERNAL)
