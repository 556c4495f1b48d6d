"""Where the independent pieces of a run are computed: in this process, on a local process
pool, or on an existing Dask distributed cluster. Sweeps (one piece per severity value) and
folder assessments (one piece per file) share this one interface.

Whatever the backend, :meth:`Runner.map` returns one result per item **in the items'
order**, and a task that raises, or whose worker dies, becomes a :class:`Failure` in its
place while the other tasks still finish. The tasks are pure functions of their
arguments, so a report does not depend on where it was computed (except timings).

Dask is an optional extra (``pip install 'ftceval[dask]'``): ``distributed`` is imported
only when a scheduler address is given, so the CLI starts without it.

Notebook use::

    from ftceval.execution import Backend, open_runner
    with open_runner(Backend(dask="tcp://scheduler:8786")) as runner:
        squares = runner.map(abs, [-1, -2, 3])
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

if TYPE_CHECKING:  # the pool's modules (multiprocessing) load only when a pool starts
    from concurrent.futures import Future, ProcessPoolExecutor

T = TypeVar("T")
R = TypeVar("R")

DASK_ENV = "FTCEVAL_DASK_SCHEDULER"  # the scheduler address when --dask is not given
CONNECT_TIMEOUT = 5.0  # seconds to reach the scheduler before giving up


class BackendError(RuntimeError):
    """The backend cannot be used: the Dask extra is missing, the scheduler is unreachable,
    or its workers run another ftceval."""


@dataclass(frozen=True)
class Backend:
    """``dask``: a scheduler address (``tcp://host:8786``), else ``jobs`` local processes
    (1: this process)."""

    jobs: int = 1
    dask: str | None = None

    def __post_init__(self) -> None:
        if self.jobs < 1:
            raise ValueError("jobs must be at least 1")
        if self.dask is not None and self.jobs > 1:
            raise ValueError("a Dask backend and local processes exclude each other")


SERIAL = Backend()  # in this process, one item after the other


@dataclass(frozen=True)
class Failure:
    """A task that raised, or whose worker died: ``error`` is one line, the exception's
    type and first message line."""

    error: str


Done = Callable[[int, Any], None]  # (index of the item, its result or Failure), on completion


class Runner(Protocol):
    """Runs ``function`` on every item; results (or :class:`Failure`) in the items' order.
    ``done`` is called once per item as it completes (in completion order)."""

    def map(
        self, function: Callable[[T], R], items: Sequence[T], done: Done | None = None
    ) -> list[R | Failure]: ...


def describe(error: BaseException) -> str:
    """``Type: first line of the message`` (or just the type)."""
    detail = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return type(error).__name__ + (f": {detail}" if detail else "")


def attempt(function: Callable[[T], R], item: T) -> R | Failure:
    """``function(item)``, or the :class:`Failure` it raised (run where the task runs, so
    that a failing item never takes the others down). Interrupts still propagate."""
    try:
        return function(item)
    except Exception as error:
        return Failure(describe(error))


@contextlib.contextmanager
def open_runner(backend: Backend) -> Iterator[Runner]:
    """A runner for ``backend``, open for several ``map`` calls (a bisection's rounds reuse
    one pool or one scheduler connection) and closed on exit.

    Raises:
        BackendError: see :func:`connect`.
    """
    if backend.dask is not None:
        client = connect(backend.dask)
        try:
            yield _DaskRunner(client)
        finally:
            client.close()
    elif backend.jobs > 1:
        runner = _PoolRunner(backend.jobs)
        try:
            yield runner
        finally:
            runner.close()
    else:
        yield _SerialRunner()


class _SerialRunner:
    def map(
        self, function: Callable[[T], R], items: Sequence[T], done: Done | None = None
    ) -> list[R | Failure]:
        results: list[R | Failure] = []
        for i, item in enumerate(items):
            results.append(attempt(function, item))
            if done is not None:
                done(i, results[-1])
        return results


class _PoolRunner:
    """Up to ``jobs`` processes, started at the first map of more than one item. A worker
    that dies breaks the pool: its unfinished items fail, and the next map starts a new one."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self.pool: ProcessPoolExecutor | None = None
        self.size = 0

    def map(
        self, function: Callable[[T], R], items: Sequence[T], done: Done | None = None
    ) -> list[R | Failure]:
        wanted = min(self.jobs, len(items))
        if self.pool is None and wanted <= 1:
            return _SerialRunner().map(function, items, done)
        from concurrent.futures import ProcessPoolExecutor, as_completed

        if self.pool is None or self.size < wanted:
            self.close()
            self.pool, self.size = ProcessPoolExecutor(max_workers=wanted), wanted
        futures = {self.pool.submit(attempt, function, item): i for i, item in enumerate(items)}
        results: list[R | Failure] = [Failure("not run")] * len(items)
        broken = False
        try:
            for future in as_completed(futures):
                result, lost = _pool_result(future)
                broken |= lost
                results[futures[future]] = result
                if done is not None:
                    done(futures[future], result)
        except BaseException:  # an interrupt must not leave workers computing
            stop_pool(self.pool)
            self.pool = None
            raise
        if broken:
            self.close()
        return results

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
            self.pool = None


def _pool_result(future: Future[Any]) -> tuple[Any, bool]:
    """The task's result, or a Failure and True when the pool broke (a worker died)."""
    try:
        return future.result(), False
    except Exception as error:  # BrokenProcessPool: the worker died with this item
        return Failure(describe(error)), True


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and kill the running workers (an interrupted run must
    not leave processes computing for minutes)."""
    # ProcessPoolExecutor has no public way to stop running workers before Python 3.14; take
    # them before shutdown, which forgets them
    running = list((pool._processes or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in running:
        process.kill()


class _DaskRunner:
    """Tasks on a Dask cluster. The scheduler retries a task whose worker died on another
    worker (``distributed.scheduler.allowed-failures``), then reports it as a failure."""

    def __init__(self, client: Any) -> None:
        self.client = client

    def map(
        self, function: Callable[[T], R], items: Sequence[T], done: Done | None = None
    ) -> list[R | Failure]:
        from distributed import as_completed as dask_completed

        futures = [self.client.submit(attempt, function, item, pure=False) for item in items]
        index = {future.key: i for i, future in enumerate(futures)}
        results: list[R | Failure] = [Failure("not run")] * len(items)
        try:
            for future in dask_completed(futures, loop=self.client.loop):
                i = index[future.key]
                results[i] = _dask_result(future)
                if done is not None:
                    done(i, results[i])
        except BaseException:  # an interrupt must not leave the cluster computing
            self.client.cancel(futures)
            raise
        return results


def _dask_result(future: Any) -> Any:
    try:
        return future.result()
    except Exception as error:  # KilledWorker, CancelledError, a lost scheduler
        return Failure(describe(error))


def connect(address: str) -> Any:
    """A ``distributed.Client`` connected to the scheduler at ``address`` within
    :data:`CONNECT_TIMEOUT` seconds, whose workers (if any yet) run this ftceval version.

    Raises:
        BackendError: ``distributed`` is not installed, the address is malformed or the
            scheduler unreachable, or a worker cannot import ftceval or runs another version.
    """
    try:
        import distributed
    except ImportError:
        raise BackendError(
            "--dask needs the optional dependency distributed: pip install 'ftceval[dask]'"
        ) from None
    try:
        client = distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, ValueError, TypeError) as error:
        raise BackendError(
            f"cannot reach the Dask scheduler at {address!r} within {CONNECT_TIMEOUT:g} s: "
            f"{describe(error)}"
        ) from None
    try:
        _check_workers(client)
    except BaseException:
        client.close()
        raise
    return client


def _check_workers(client: Any) -> None:
    """Every worker must import ftceval at this version: another version could give other
    verdicts, and results must not depend on where they were computed."""
    from . import __version__

    try:
        versions: dict[str, str] = client.run(worker_version)
    except Exception as error:
        raise BackendError(
            f"the Dask workers cannot run ftceval ({describe(error)}): install ftceval "
            f"{__version__} on every worker"
        ) from None
    other = sorted(f"{worker} ({v})" for worker, v in versions.items() if v != __version__)
    if other:
        raise BackendError(
            f"Dask workers run another ftceval than {__version__}: {', '.join(other)}"
        )


def worker_version() -> str:
    """The ftceval version a worker imports (run on each worker by :func:`connect`)."""
    from . import __version__

    return __version__
