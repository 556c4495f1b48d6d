"""The one place that calls the LP solver (HiGHS, as bundled with scipy), with a time limit and
row scaling.

Every LP of the package goes through :func:`solve_lp`, so that none can run unbounded
(a state-scaled copy of a 2-second case ran 17 CPU-minutes inside HiGHS). An LP
stopped by the limit comes back with ``x = None`` and no duals: every caller reads that as
"no certificate", i.e. ``unknown``, never as a proof either way. Callers still re-check any
certificate they do get in plain numpy (design §3: an LP status alone is never believed).

:func:`equilibrate_rows` is the row scaling (divide each constraint row by its largest
magnitude) used where the data spans many orders of magnitude; a positive row scaling
changes neither the feasible set nor the sign of a Farkas multiplier, so certificates are
mapped back and re-checked on the original, unscaled data.

:func:`linprog` is ``scipy.optimize.linprog(method="highs")`` for the arguments this package
passes, through scipy's own HiGHS bindings without scipy's per-call input cleaning and option
validation: the same solver, options and result fields, and a third of the time on the small
LPs of the set tests (measured: 1.4 ms against 4.5 ms for 14 variables and 5 rows). The
bindings are private to scipy: where an installed scipy no longer has them, :func:`linprog`
is scipy's public function (slower, and without HiGHS's Farkas ray, which callers then do
without: they fall back to their elastic LPs).

Under a case deadline (:mod:`ftceval.deadline`) each solve first checks it and gets at most
the time left: a solve cut short by it is again "no certificate", and the next check stops
the case (design §1: ``inconclusive``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any, TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeResult, OptimizeWarning
from scipy.optimize import linprog as scipy_linprog
from scipy.sparse import csc_array, issparse
from scipy.sparse import vstack as sparse_vstack

from .. import deadline
from ._arrays import FloatArray

LP_TIME_LIMIT = 20.0  # seconds of wall-clock time per LP (HiGHS ``time_limit``)
MIN_TIME_LIMIT = 1e-3  # the smallest time limit handed to HiGHS (a passed deadline leaves 0 s)
SOLVER_LIMIT_STATUS = 1  # scipy's status for "iteration or time limit reached"

Bound = tuple[float | None, float | None]

try:  # scipy's private HiGHS bindings (scipy 1.17); a scipy that moves them gets linprog
    import scipy.optimize._highspy._core as highs
except ImportError:  # pragma: no cover - depends on the installed scipy
    highs = None

# scipy's status codes (``scipy.optimize.linprog``) for the HiGHS model statuses
_STATUS = (
    {}
    if highs is None
    else {
        highs.HighsModelStatus.kOptimal: 0,
        highs.HighsModelStatus.kTimeLimit: SOLVER_LIMIT_STATUS,
        highs.HighsModelStatus.kIterationLimit: SOLVER_LIMIT_STATUS,
        highs.HighsModelStatus.kInfeasible: 2,
        highs.HighsModelStatus.kUnbounded: 3,
        highs.HighsModelStatus.kUnboundedOrInfeasible: 3,
    }
)
# what scipy's linprog(method="highs") sets besides the caller's options
_FIXED_OPTIONS: dict[str, Any] = {
    "output_flag": False,
    "log_to_console": False,
    "simplex_strategy": 1,
}


def _column_bounds(bounds: Sequence[Bound] | Bound | None, n: int) -> tuple[FloatArray, FloatArray]:
    """Lower and upper bounds per variable in scipy's conventions: ``None`` is ``x >= 0``,
    one pair applies to every variable, ``None`` in a pair is unbounded."""
    pairs = [(0.0, None)] * n if bounds is None else bounds
    if len(pairs) == 2 and not isinstance(pairs[0], (tuple, list)):
        pairs = [pairs] * n  # type: ignore[list-item]
    table = np.array(
        [[-np.inf if lo is None else lo, np.inf if hi is None else hi] for lo, hi in pairs],  # type: ignore[misc]
        dtype=np.float64,
    ).reshape(n, 2)
    return table[:, 0].copy(), table[:, 1].copy()


def _columns(
    upper_rows: Any, equality_rows: Any, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The stacked constraint matrix ``[A_ub; A_eq]`` in compressed-column form (``start``,
    ``index``, ``value``, and the row count): from dense blocks directly in numpy (no sparse
    matrix objects: their construction cost more than the solve of a small LP), sparse
    blocks through scipy."""
    blocks = [b for b in (upper_rows, equality_rows) if b is not None]
    if len(blocks) == 1 and isinstance(blocks[0], csc_array):
        return blocks[0].indptr, blocks[0].indices, blocks[0].data, int(blocks[0].shape[0])
    if any(issparse(b) for b in blocks):
        matrix = csc_array(sparse_vstack(blocks, format="csc"))
        return matrix.indptr, matrix.indices, matrix.data, int(matrix.shape[0])
    dense = np.vstack(
        [np.atleast_2d(np.asarray(b, dtype=np.float64)) for b in blocks] or [np.zeros((0, n))]
    )
    transposed = dense.T
    mask = transposed != 0
    start = np.concatenate([[0], np.cumsum(np.count_nonzero(mask, axis=1))])
    index = np.nonzero(mask)[1]
    return start, index, transposed[mask], int(dense.shape[0])


class Problem(TypedDict, total=False):
    """The rows and bounds of an LP, as scipy's ``linprog`` names them (``A_ub`` and
    ``A_eq`` dense or sparse)."""

    A_ub: Any
    b_ub: ArrayLike | None
    A_eq: Any
    b_eq: ArrayLike | None
    bounds: Sequence[Bound] | Bound | None


def linprog(
    cost: ArrayLike, *, options: Mapping[str, float | str] | None = None, **problem: Unpack[Problem]
) -> OptimizeResult:
    """``scipy.optimize.linprog(..., method="highs", options=options)`` by HiGHS directly.

    Output: ``x``, ``fun``, ``status``, ``success``, ``message`` and the ``ineqlin`` and
    ``eqlin`` marginals (scipy's signs: HiGHS's row duals) when HiGHS reports an optimum;
    otherwise ``x = None`` and no duals, as scipy, except that an infeasible LP carries
    HiGHS's Farkas ray of its rows as ``dual_ray`` when HiGHS has one (an extension: never
    a proof by itself, callers re-check it). An unknown option warns
    (``OptimizeWarning``) and is ignored, as scipy. Cost: one HiGHS solve.
    """
    if highs is None:  # the bindings moved: the public function, without ``dual_ray``
        public: dict[str, float | str | bool] = dict(options or {})
        if "presolve" in public:  # scipy's presolve is a bool
            public["presolve"] = public["presolve"] != "off"
        return scipy_linprog(cost, method="highs", options=public, **problem)
    c = np.asarray(cost, dtype=np.float64).ravel()
    n = c.size
    b_ub, b_eq = problem.get("b_ub"), problem.get("b_eq")
    b_upper = np.asarray([] if b_ub is None else b_ub, dtype=np.float64).ravel()
    b_equal = np.asarray([] if b_eq is None else b_eq, dtype=np.float64).ravel()
    start, index, value, rows = _columns(problem.get("A_ub"), problem.get("A_eq"), n)
    lower, upper = _column_bounds(problem.get("bounds"), n)
    model = highs.HighsLp()
    model.num_col_ = n
    model.num_row_ = rows
    model.col_cost_ = c
    model.col_lower_ = lower
    model.col_upper_ = upper
    model.row_lower_ = np.concatenate([np.full(b_upper.size, -np.inf), b_equal])
    model.row_upper_ = np.concatenate([b_upper, b_equal])
    model.a_matrix_.format_ = highs.MatrixFormat.kColwise
    model.a_matrix_.num_col_ = n
    model.a_matrix_.num_row_ = rows
    model.a_matrix_.start_ = start
    model.a_matrix_.index_ = index
    model.a_matrix_.value_ = value
    solver = highs._Highs()  # a fresh one: an instance's clock runs on across solves
    for key, value in {**_FIXED_OPTIONS, **(options or {})}.items():  # caller's win
        if solver.setOptionValue(key, value) != highs.HighsStatus.kOk:
            warnings.warn(
                f"Unrecognized options detected: {{{key!r}: {value!r}}}",
                OptimizeWarning,
                stacklevel=3,
            )
    solver.passModel(model)
    solver.run()
    state = solver.getModelStatus()
    status = _STATUS.get(state, 4)
    message = solver.modelStatusToString(state)
    if status != 0:
        result = OptimizeResult(x=None, fun=None, status=status, success=False, message=message)
        if state == highs.HighsModelStatus.kInfeasible:
            _, found, ray = solver.getDualRay()
            if found:
                result["dual_ray"] = np.asarray(ray, dtype=np.float64)
        return result
    solution = solver.getSolution()
    duals = np.asarray(solution.row_dual, dtype=np.float64)
    return OptimizeResult(
        x=np.asarray(solution.col_value, dtype=np.float64),
        fun=float(solver.getInfo().objective_function_value),
        status=0,
        success=True,
        message=message,
        ineqlin=OptimizeResult(marginals=duals[: b_upper.size]),
        eqlin=OptimizeResult(marginals=duals[b_upper.size :]),
    )


def solve_lp(
    cost: ArrayLike,
    *,
    options: Mapping[str, float | str] | None = None,
    time_limit: float | None = None,
    **problem: Unpack[Problem],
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
    result = linprog(cost, options=settings, **problem)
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
