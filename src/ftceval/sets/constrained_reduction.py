"""Complexity reduction of constrained zonotopes that keeps an over-approximation
(Scott, Raimondo, Marseglia, Braatz 2016, §4; design §6).

Exact and intersections add rows and generators linearly in the number of steps; the caps
bound both. Three stages, each of which returns a set that **contains** its input:

1. *clean-up* (exact): zero generators and trivial rows are dropped.
2. *rescaling* (Scott 2016, §4.1; exact): interval propagation through the rows gives a box
   ``E ⊆ [-1, 1]^g`` that contains every feasible factor ``xi``; substituting
   ``xi = m + r xi'`` maps ``E`` onto the unit box. *Constraint elimination* (§4.2): a row
   ``i`` solved for a factor ``j`` removes both, and drops the bound ``|xi_j| <= 1`` — exact
   when row ``i`` implies that bound (its implied interval ``R_ij ⊆ [-1, 1]``), an
   over-approximation otherwise. Pivots are ranked by the excess ``(max|R_ij| - 1)^+``
   times ``||G_j||_2`` (a Hausdorff-error heuristic; any pivot is sound).
3. *generator reduction* of the lifted zonotope ``<[c; -b], [G; A]>`` (§4.3) by Girard's
   method (:func:`.reduction.reduce_order`), split back into ``<c, G, A, b>``: the lifted
   zonotope grows, the constraint ``bottom = 0`` is kept exactly, so the CZ grows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arrays import FloatArray
from .constrained import ConstrainedZonotope
from .reduction import reduce_order

# Relative outward padding of the propagated factor intervals: above the rounding error of
# the interval sums (about g * 2.2e-16 of the row's magnitude for g up to 10^4).
PROPAGATION_PAD = 1e-10
PROPAGATION_SWEEPS = 3
# Pivots smaller than this fraction of their row's largest entry are not used: eliminating
# with them would amplify rounding.
PIVOT_RATIO = 1e-3
# An implied interval that exceeds [-1, 1] by no more than this (the padding's order) counts
# as a lossless elimination in the report; soundness never depends on it.
EXACT_EXCESS = 1e-8


@dataclass(frozen=True)
class ConstraintReduction:
    """The reduced set and how it was obtained.

    ``eliminated`` rows were removed by elimination, ``exact_eliminations`` of them without
    loss (the pivot's bound was implied); ``boxed_generators`` were merged into the lifted
    box (0: stage 3 did not run). ``within_caps`` is False when the caps could not be met
    (generator reduction never goes below ``n + r`` generators).
    """

    set: ConstrainedZonotope
    max_constraints: int | None
    max_generators: int | None
    eliminated: int
    exact_eliminations: int
    boxed_generators: int
    within_caps: bool

    @property
    def exact(self) -> bool:
        """The result equals the input (up to rounding): every step was lossless."""
        return self.eliminated == self.exact_eliminations and self.boxed_generators == 0


def clean(cz: ConstrainedZonotope) -> ConstrainedZonotope:
    """Drop generators that are zero in ``G`` and ``A``, and rows ``0 = b_i`` with ``|b_i|``
    at rounding level (``<= EXACT_EXCESS`` relative: exact, or a relaxation, which contains
    the set). A zero row with a larger ``b_i`` makes the set :meth:`ConstrainedZonotope.empty`
    (it was inconsistent before rounding could matter)."""
    zero_rows = ~np.any(cz.A != 0, axis=1)
    noise = EXACT_EXCESS * (1.0 + float(np.max(np.abs(cz.b), initial=0.0)))
    if np.any(np.abs(cz.b[zero_rows]) > noise):
        return ConstrainedZonotope.empty(cz.dim)
    keep = np.any(cz.generators != 0, axis=0) | np.any(cz.A != 0, axis=0)
    if np.all(keep) and not np.any(zero_rows):
        return cz
    rows = ~zero_rows
    return ConstrainedZonotope(
        cz.center, cz.generators[:, keep], cz.A[np.ix_(rows, keep)], cz.b[rows]
    )


Implied = tuple[np.ndarray, np.ndarray, FloatArray, FloatArray]


def _implied(a: FloatArray, b: FloatArray, lo: FloatArray, hi: FloatArray) -> Implied:
    """For every non-zero ``A_ij`` (row indices ``i``, column indices ``j``): an interval
    ``[r_lo, r_hi] ⊇ {xi_j : A_i xi = b_i, xi_k in [lo_k, hi_k] for k != j}``, padded
    outward by ``PROPAGATION_PAD``. Works on the non-zeros only (the rows of a basin are
    sparse): O(nnz) time and memory. A coefficient so small that the division overflows
    gives no bound (``±inf``), never ``inf - inf = NaN``."""
    rows, cols = np.nonzero(a)
    v = a[rows, cols]
    p1, p2 = v * lo[cols], v * hi[cols]
    p_lo, p_hi = np.minimum(p1, p2), np.maximum(p1, p2)
    count = a.shape[0]
    rest_lo = np.bincount(rows, p_lo, minlength=count)[rows] - p_lo
    rest_hi = np.bincount(rows, p_hi, minlength=count)[rows] - p_hi
    size = np.abs(v) * np.maximum(np.abs(lo[cols]), np.abs(hi[cols]))
    magnitude = np.abs(b) + np.bincount(rows, size, minlength=count)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        t1, t2 = (b[rows] - rest_hi) / v, (b[rows] - rest_lo) / v
        pad = PROPAGATION_PAD * magnitude[rows] / np.abs(v)
        r_lo, r_hi = np.minimum(t1, t2) - pad, np.maximum(t1, t2) + pad
    r_lo = np.nan_to_num(r_lo, nan=-np.inf, posinf=np.inf, neginf=-np.inf)
    return rows, cols, r_lo, np.nan_to_num(r_hi, nan=np.inf, posinf=np.inf, neginf=-np.inf)


def factor_bounds(
    cz: ConstrainedZonotope, sweeps: int = PROPAGATION_SWEEPS
) -> tuple[FloatArray, FloatArray] | None:
    """A box ``[lo, hi] ⊆ [-1, 1]^g`` containing every feasible factor (Scott 2016, §4.1,
    interval propagation, ``sweeps`` sweeps), or ``None`` when the propagation proves the
    set empty (sound: the intervals are padded outward). Cost: O(nnz(A)) a sweep."""
    lo, hi = -np.ones(cz.n_generators), np.ones(cz.n_generators)
    if cz.n_constraints == 0:
        return lo, hi
    for _ in range(sweeps):
        _, cols, r_lo, r_hi = _implied(cz.A, cz.b, lo, hi)
        np.maximum.at(lo, cols, r_lo)
        np.minimum.at(hi, cols, r_hi)
        if np.any(lo > hi):
            return None
    return lo, hi


def rescale(cz: ConstrainedZonotope) -> ConstrainedZonotope:
    """The same set with its factor box shrunk to :func:`factor_bounds` (Scott 2016, §4.1;
    exact): ``<c + G m, G diag(r), A diag(r), b - A m>``, ``m``/``r`` the box's mid/radius.
    An empty set becomes :meth:`ConstrainedZonotope.empty`."""
    bounds = factor_bounds(cz)
    if bounds is None:
        return ConstrainedZonotope.empty(cz.dim)
    lo, hi = bounds
    mid, rad = (lo + hi) / 2.0, (hi - lo) / 2.0
    return ConstrainedZonotope(
        cz.center + cz.generators @ mid,
        cz.generators * rad,
        cz.A * rad,
        cz.b - cz.A @ mid,
    )


def eliminate(cz: ConstrainedZonotope, row: int, column: int) -> ConstrainedZonotope:
    """Solve row ``row`` for factor ``column`` and substitute (Scott 2016, §4.2):
    ``c + G_j b_i / a``, ``G - G_j A_i / a``, ``A - A_j A_i / a``, ``b - A_j b_i / a`` with
    ``a = A_ij``, then drop the row and the (now zero) column. Contains ``cz`` (the bound on
    ``xi_j`` is dropped); equal to it when row ``i`` implies ``|xi_j| <= 1``."""
    a = float(cz.A[row, column])
    if a == 0.0:
        raise ValueError(f"pivot A[{row}, {column}] is zero")
    a_row, b_row = cz.A[row] / a, float(cz.b[row]) / a
    g_col, a_col = cz.generators[:, column], cz.A[:, column]
    gens = cz.generators - np.outer(g_col, a_row)
    rows = cz.A - np.outer(a_col, a_row)
    offsets = cz.b - a_col * b_row
    keep_rows = np.arange(cz.n_constraints) != row
    keep_cols = np.arange(cz.n_generators) != column
    return ConstrainedZonotope(
        cz.center + g_col * b_row,
        gens[:, keep_cols],
        rows[np.ix_(keep_rows, keep_cols)],
        offsets[keep_rows],
    )


def _best_pivot(cz: ConstrainedZonotope) -> tuple[int, int, bool]:
    """The pivot of least heuristic error (see the module docstring), and whether its
    elimination is exact. Requires at least one row with a non-zero entry."""
    ones = np.ones(cz.n_generators)
    rows, cols, r_lo, r_hi = _implied(cz.A, cz.b, -ones, ones)
    excess = np.maximum(np.maximum(-r_lo, r_hi) - 1.0, 0.0)
    # a factor absent from G still matters through the other rows: never weight 0
    weight = np.maximum(np.linalg.norm(cz.generators, axis=0), 1e-12)[cols]
    error = np.where(excess <= EXACT_EXCESS, 0.0, excess * weight)
    magnitude = np.abs(cz.A[rows, cols])
    relative = magnitude / np.max(np.abs(cz.A), axis=1)[rows]
    error = np.where(relative >= PIVOT_RATIO, error, np.inf)
    # ties (e.g. every exact pivot has error 0): the largest relative pivot
    best = int(np.lexsort((-relative, error))[0])
    return int(rows[best]), int(cols[best]), bool(excess[best] <= EXACT_EXCESS)


def reduce(
    cz: ConstrainedZonotope, max_constraints: int | None = None, max_generators: int | None = None
) -> ConstraintReduction:
    """Reduce ``cz`` to at most ``max_constraints`` rows and ``max_generators`` generators
    (``None``: no cap). Soundness: the result contains ``cz``.

    Algorithm: :func:`clean`; while rows exceed the cap, :func:`rescale` and
    :func:`eliminate` the best pivot; then, if generators exceed the cap, Girard reduction of
    the lifted zonotope (which cannot go below ``n + r`` generators: ``within_caps`` says
    whether the caps were met). Cost: O(r g) per eliminated row (three propagation sweeps),
    O((n + r) g log g) for the generator stage.

    Raises:
        ValueError: for a negative cap.
    """
    if (max_constraints is not None and max_constraints < 0) or (
        max_generators is not None and max_generators < 0
    ):
        raise ValueError("reduction caps must be >= 0")
    current = clean(cz)
    eliminated = exact = 0
    while max_constraints is not None and current.n_constraints > max_constraints:
        current = rescale(current)
        if current.n_constraints == 1 and not np.any(current.A):  # proven empty
            break
        row, column, lossless = _best_pivot(current)
        current = clean(eliminate(current, row, column))
        eliminated += 1
        exact += int(lossless)
    boxed = 0
    if max_generators is not None and current.n_generators > max_generators:
        dim = current.dim
        lifted = current.lifted()
        order = max(1.0, max_generators / lifted.dim)
        kept = max(int(np.floor(order * lifted.dim)) - lifted.dim, 0)
        boxed = current.n_generators - kept
        current = ConstrainedZonotope.from_lifted(reduce_order(lifted, order), dim)
    within = (max_constraints is None or current.n_constraints <= max_constraints) and (
        max_generators is None or current.n_generators <= max_generators
    )
    return ConstraintReduction(
        current, max_constraints, max_generators, eliminated, exact, boxed, within
    )
