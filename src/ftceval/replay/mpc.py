"""A linearised (LTV) MPC solved by OSQP (paper, Eqs. (7)-(11) with the fault-adapted
constraints of Eq. (13)).

At each step the prediction model is the LPV model evaluated along the previous predicted
trajectory (shifted; at the first step, the current state held): ``x_{k+1} = A_k x_k + B_k v_k
+ w_k``. Cost ``sum_k (x_k - x_r)'Q(x_k - x_r) + (v_k - v_r)'R(v_k - v_r)`` plus a terminal
weight ``10 Q``; input bounds hard; state bounds softened with slacks penalised linearly and
quadratically, so the QP stays feasible. The QP is set up once; every step only updates its
values (same sparsity) and warm-starts. A step that OSQP does not solve is reported and its
input is not used (the previous plan's next input, or the input reference, is applied).
Because the state bounds are soft, the QP is infeasible only when input bounds cross, which
is reported as such before OSQP sees it. Likewise non-finite data (a diverging plant) is
reported without calling OSQP, whose data validation would otherwise print to the C-level
stdout; whatever OSQP still prints is captured (:func:`captured_c_stdout`) and returned in
:attr:`StepSolution.messages`, so stdout carries only the report.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import scipy.sparse as sp

SLACK_WEIGHT = 1e4


@dataclass(frozen=True)
class MPCSettings:
    horizon: int
    q: np.ndarray  # state weights (diagonal)
    r: np.ndarray  # input weights (diagonal)
    terminal: float = 10.0
    max_iter: int = 20000
    eps: float = 1e-4


@dataclass(frozen=True)
class StepSolution:
    inputs: np.ndarray  # (N, m) planned effective inputs
    states: np.ndarray  # (N, n) predicted x_1..x_N
    status: str
    iterations: int
    solve_time: float
    messages: str = ""  # what the solver printed on the C-level stdout (normally nothing)


@cache
def _libc() -> Any:
    import ctypes

    return ctypes.CDLL(None)


def _flush_c_stdio() -> None:
    _libc().fflush(None)


@contextmanager
def captured_c_stdout() -> Iterator[list[str]]:
    """Redirect file descriptor 1 into a temporary file for the duration of the block (C
    libraries print there, bypassing ``sys.stdout``); the yielded list receives the text.
    Python's and C's stdio buffers are flushed on both sides so that nothing written before
    the block is swallowed and nothing printed inside leaks out later."""
    sys.stdout.flush()
    _flush_c_stdio()
    saved = os.dup(1)
    captured: list[str] = []
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        try:
            yield captured
        finally:
            _flush_c_stdio()
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode(errors="replace")
            if text:
                captured.append(text)


def _refused(big_n: int, n: int, m: int, status: str) -> StepSolution:
    """A step OSQP is not asked to solve (its ``update`` would refuse the data)."""
    return StepSolution(np.full((big_n, m), np.nan), np.full((big_n, n), np.nan), status, 0, 0.0)


_PROBE = 1e9  # marks the dynamics entries in the constraint matrix's CSC data


class LinearMPC:
    """OSQP problem over ``z = [x_1..x_N, v_0..v_{N-1}, s_1..s_N]`` (``s`` state slacks)."""

    def __init__(self, n: int, m: int, settings: MPCSettings) -> None:
        import osqp  # lazy: only the replay needs it

        self.n, self.m, self.settings = n, m, settings
        big_n = settings.horizon
        self.nx, self.nu, self.ns = n * big_n, m * big_n, n * big_n
        total = self.nx + self.nu + self.ns
        q = np.tile(settings.q, big_n)
        q[-n:] *= settings.terminal
        self.q_x = q
        diag = np.concatenate([q, np.tile(settings.r, big_n), np.full(self.ns, 1.0)])
        p = sp.diags(2.0 * diag, format="csc")
        # dynamics rows x_{k+1} - A_k x_k - B_k v_k = w_k: every entry of every block is kept
        # in the pattern (probe values), so that updates never change the sparsity
        rows, cols = [], []
        for k in range(big_n):
            for i in range(n):
                rows.append(k * n + i)
                cols.append(k * n + i)
                if k > 0:
                    rows.extend([k * n + i] * n)
                    cols.extend((k - 1) * n + j for j in range(n))
                rows.extend([k * n + i] * m)
                cols.extend(self.nx + k * m + j for j in range(m))
        probe = sp.csc_matrix(
            (_PROBE + np.arange(len(rows), dtype=float), (rows, cols)), shape=(self.nx, total)
        )
        eye_x = sp.eye(self.nx)
        no_u = sp.csc_matrix((self.nx, self.nu))
        soft_hi = sp.hstack([eye_x, no_u, -sp.eye(self.ns)])
        soft_lo = sp.hstack([eye_x, no_u, sp.eye(self.ns)])
        inputs = sp.hstack(
            [sp.csc_matrix((self.nu, self.nx)), sp.eye(self.nu), sp.csc_matrix((self.nu, self.ns))]
        )
        slacks = sp.hstack([sp.csc_matrix((self.ns, self.nx + self.nu)), sp.eye(self.ns)])
        a = sp.vstack([probe, soft_hi, soft_lo, inputs, slacks], format="csc")
        a.sort_indices()
        self._dynamics_at = np.flatnonzero(a.data >= _PROBE)
        self._dynamics_index = (a.data[self._dynamics_at] - _PROBE).astype(np.int64)
        self._data = np.array(a.data)
        self._data[self._dynamics_at] = 0.0
        a.data = self._data.copy()
        self.solver = osqp.OSQP()
        inf = np.full(a.shape[0], np.inf)
        self.solver.setup(
            p,
            np.zeros(total),
            a,
            -inf,
            inf,
            verbose=False,
            warm_starting=True,
            max_iter=settings.max_iter,
            eps_abs=settings.eps,
            eps_rel=settings.eps,
            polishing=True,
        )

    def _dynamics_values(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        values = []
        for k in range(self.settings.horizon):
            for i in range(self.n):
                values.append(1.0)
                if k > 0:
                    values.extend(-a[k, i, :])
                values.extend(-b[k, i, :])
        return np.array(values, dtype=np.float64)

    def solve(
        self,
        x0: np.ndarray,
        a: np.ndarray,
        b: np.ndarray,
        w: np.ndarray,
        x_ref: np.ndarray,
        v_ref: np.ndarray,
        bounds: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> StepSolution:
        """One MPC step. ``a`` (N, n, n), ``b`` (N, n, m), ``w`` (N, n) along the horizon;
        ``bounds`` = (x_lo, x_hi, v_lo, v_hi), the input bounds (m,) or per step (N, m)."""
        big_n, n, m = self.settings.horizon, self.n, self.m
        x_lo, x_hi, v_lo, v_hi = bounds
        if np.any(v_lo > v_hi) or np.any(x_lo > x_hi):
            # OSQP would refuse the update and silently keep the previous data
            return _refused(
                big_n, n, m, "primal infeasible (input or state lower bound above upper bound)"
            )
        data = self._data.copy()
        data[self._dynamics_at] = self._dynamics_values(a, b)[self._dynamics_index]
        rhs = w.copy()
        rhs[0] = rhs[0] + a[0] @ x0
        lower = np.concatenate(
            [
                rhs.ravel(),
                np.full(self.nx, -np.inf),
                np.tile(x_lo, big_n),
                np.broadcast_to(v_lo, (big_n, m)).ravel(),
                np.zeros(self.ns),
            ]
        )
        upper = np.concatenate(
            [
                rhs.ravel(),
                np.tile(x_hi, big_n),
                np.full(self.nx, np.inf),
                np.broadcast_to(v_hi, (big_n, m)).ravel(),
                np.full(self.ns, np.inf),
            ]
        )
        q = np.concatenate(
            [
                -2.0 * self.q_x * np.tile(x_ref, big_n),
                -2.0 * np.tile(self.settings.r * v_ref, big_n),
                np.full(self.ns, SLACK_WEIGHT),
            ]
        )
        if not all(np.isfinite(v).all() for v in (data, rhs, q)):
            # a diverging plant: OSQP's data validation would print and keep the old data
            return _refused(big_n, n, m, "invalid data (non-finite state or model values)")
        with captured_c_stdout() as printed:
            self.solver.update(q=q, l=lower, u=upper, Ax=data)
            result = self.solver.solve(raise_error=False)
        size = self.nx + self.nu + self.ns
        x = np.asarray(result.x) if result.x is not None else np.full(size, np.nan)
        return StepSolution(
            inputs=x[self.nx : self.nx + self.nu].reshape(big_n, m),
            states=x[: self.nx].reshape(big_n, n),
            status=str(result.info.status),
            iterations=int(result.info.iter),
            solve_time=float(result.info.solve_time),
            messages="".join(printed),
        )
