"""A wall-clock deadline for one case, without signals (design §1: a case that runs out of
time is ``inconclusive``, never a guess).

:func:`limit` opens a deadline for the code it wraps (a context variable, so nested limits
take the earlier end and threads or other contexts are unaffected); the loops that can run
long call :func:`check` once per iteration, and solvers that take a time limit of their own
ask :func:`remaining`. Stopping is always sound: whatever was proven before the stop stays
proven (a computation records it with :func:`note`, the exception carries the last note),
and what was not yet proven is simply not claimed.

Outside any :func:`limit`, :func:`check` does nothing and :func:`remaining` is ``None``.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from contextvars import ContextVar

_END: ContextVar[float | None] = ContextVar("ftceval_deadline_end", default=None)
_LIMIT: ContextVar[float] = ContextVar("ftceval_deadline_seconds", default=0.0)
_NOTE: ContextVar[object] = ContextVar("ftceval_deadline_note", default=None)


class DeadlineExceeded(Exception):
    """The deadline of the enclosing :func:`limit` has passed.

    ``seconds``: the limit that was exceeded. ``progress``: the last :func:`note` made under
    this deadline (``None``: none), i.e. what the computation had proven when it stopped.
    """

    def __init__(self, seconds: float, progress: object = None) -> None:
        super().__init__(f"time limit of {seconds:g} s reached")
        self.seconds = seconds
        self.progress = progress


@contextlib.contextmanager
def limit(seconds: float | None) -> Iterator[None]:
    """Run the body under a deadline ``seconds`` from now (``None`` or 0: no new deadline).
    An enclosing deadline that ends earlier stays in force."""
    if not seconds:
        yield
        return
    end = time.monotonic() + seconds
    current = _END.get()
    if current is not None and current <= end:
        yield
        return
    tokens = (_END.set(end), _LIMIT.set(seconds), _NOTE.set(None))
    try:
        yield
    finally:
        _END.reset(tokens[0])
        _LIMIT.reset(tokens[1])
        _NOTE.reset(tokens[2])


def note(progress: object) -> None:
    """Record what is proven so far under the current deadline (a no-op without one): a
    :class:`DeadlineExceeded` raised later carries it."""
    if _END.get() is not None:
        _NOTE.set(progress)


def remaining() -> float | None:
    """Seconds left before the deadline (at least 0), or ``None`` without a deadline."""
    end = _END.get()
    return None if end is None else max(end - time.monotonic(), 0.0)


def check() -> None:
    """Raise :class:`DeadlineExceeded` when the deadline has passed. Cost: one clock read.

    Raises:
        DeadlineExceeded: the deadline of the enclosing :func:`limit` has passed.
    """
    end = _END.get()
    if end is not None and time.monotonic() >= end:
        raise DeadlineExceeded(_LIMIT.get(), _NOTE.get())
