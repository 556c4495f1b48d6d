"""The one place that calls the LP solver (scipy's HiGHS), with a time limit and row scaling.

Every LP of the package goes through :func:`solve_lp`, so that none can run unbounded
(a state-scaled copy of a 2-second case ran 17 CPU-minutes inside HiGHS). An LP
stopped by the limit comes back with ``x = None`` and no duals: every caller reads that as
"no certificate", i.e. ``unknown``, never as a proof either way. Callers still re-check any
certificate they do get in plain numpy (design §3: an LP status alone is never believed).

:func:`equilibrate_rows` is the row scaling (divide each constraint row by its largest
magnitude) used where the data spans many orders of magnitude; a positive row scaling
changes neither the feasible set nor the sign of a Farkas multiplier, so certificates are
mapped back and re-checked on the original, unscaled data.

Under a case deadline (:mod:`ftceval.deadline`) each solve first checks it and gets at most
the time left: a solve cut short by it is again "no certificate", and the next check stops
the case (design §1: ``inconclusive``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeResult, linprog

from .. import deadline
from ._arrays import FloatArray

LP_TIME_LIMIT = 20.0  # seconds of wall-clock time per LP (HiGHS ``time_limit``)
MIN_TIME_LIMIT = 1e-3  # the smallest time limit handed to HiGHS (a passed deadline leaves 0 s)
SOLVER_LIMIT_STATUS = 1  # scipy's status for "iteration or time limit reached"

Bound = tuple[float | None, float | None]


def solve_lp(
    cost: ArrayLike,
    *,
    A_ub: Any = None,
    b_ub: ArrayLike | None = None,
    A_eq: Any = None,
    b_eq: ArrayLike | None = None,
    bounds: Sequence[Bound] | Bound | None = None,
    options: Mapping[str, float] | None = None,
    time_limit: float | None = None,
) -> OptimizeResult:
    """``min cost'x`` s.t. ``A_ub x <= b_ub``, ``A_eq x = b_eq``, ``bounds`` by HiGHS, stopped
    after ``time_limit`` seconds (default :data:`LP_TIME_LIMIT`, read at call time) or at
    the case deadline, whichever comes first.

    Output: scipy's result; when the solver hit its time (or iteration) limit, a result with
    ``x = None``, ``success = False``, ``status = 1`` and no ``eqlin``/``ineqlin`` duals, so
    that no caller can take a partial solve for a certificate. Soundness: the caller's, from
    re-checking whatever certificate it reads. Cost: one HiGHS solve, at most ``time_limit``.

    Raises:
        DeadlineExceeded: the case deadline has passed before the solve.
    """
    deadline.check()
    own = float(LP_TIME_LIMIT if time_limit is None else time_limit)
    left = deadline.remaining()
    settings = dict(options or {})
    settings["time_limit"] = own if left is None else max(min(own, left), MIN_TIME_LIMIT)
    result = linprog(
        cost,
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=bounds,
        method="highs",
        options=settings,
    )
    if result.status == SOLVER_LIMIT_STATUS:
        return OptimizeResult(
            x=None, status=result.status, success=False, message=str(result.message)
        )
    return result


def equilibrate_rows(matrix: FloatArray) -> FloatArray:
    """Positive row scales ``r`` with ``max_j |r_i M_ij| = 1`` (1 for an all-zero row).

    Dividing the rows of a constraint system (and its right-hand side) by their largest
    magnitude keeps the feasible set and keeps HiGHS's absolute tolerances meaningful when the
    data spans many orders of magnitude. Cost: O(size of ``matrix``).
    """
    largest = np.max(np.abs(matrix), axis=1, initial=0.0)
    scales: FloatArray = np.ones_like(largest)
    usable = np.isfinite(largest) & (largest > 0)
    scales[usable] = 1.0 / largest[usable]
    return scales
