"""The plant as a map: one discrete step ``x+ = f(x, u, d; rho)`` written as expression trees,
with vectorised float evaluation (search aids) and guaranteed graph enclosures (design §7).

``z = (x, u, d)`` collects the states, inputs and disturbances (in that order, ``n + m + p``
entries); ``rho`` the exogenous parameters, given by a *cell* ``{name: (lo, hi)}`` for the
enclosures and by values for the float evaluations. Every model form (the A/B/Bd matrices of
Eq. (1), or ``dynamics`` expressions) is turned into one :class:`StepMap`, so that there is
one implementation of the enclosures, tested once.

Mean-value form (design §7): for every ``z`` in a box ``Z`` and every ``rho`` in the cell,

    f(z, rho) ∈ [f(ẑ, cell)] + [J](z − ẑ),

``ẑ`` the centre of ``Z``, ``[f(ẑ, cell)]`` the interval evaluation of ``f`` at the centre
over the cell and ``[J]`` the interval evaluation of the symbolic derivatives over ``Z`` and
the cell. ``[J]`` is an *interval slope*: for any two points ``z, z'`` of the box
``f(z') − f(z) = S (z' − z)`` with ``S ∈ [J]`` (the mean-value theorem per elementary
function, and for ``abs``/``min``/``max`` the hull of the one-sided slopes), so it also
encloses the slopes between pairs. All arithmetic is the outward-rounded interval arithmetic
of :mod:`ftceval.model.interval`, so the enclosure is guaranteed, not approximate.

Vectorised: one numpy call per expression node for a whole batch of boxes (the boxes are the
leading axis of the intervals), and each shared subtree (a definition, ``cos(eth)`` in two
derivatives) is evaluated once per batch.
"""

from __future__ import annotations

import ast
import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .expressions import CONSTANTS, Expression, derivative_tree, evaluate_trees
from .interval import EnclosureError, Interval
from .program import Program, compile_program, unique_nodes
from .simplify import is_total, prune_tree

Cell = Mapping[str, tuple[float, float]]
Params = Mapping[str, np.ndarray | float]

PARAMETER_PIECES = 256  # a parameter cell is cut into at most this many pieces (design §2)
CACHE_SIZE = 4096  # graph enclosures remembered per model (boxes repeat across steps and cases)
CACHE_BYTES = 64 * 2**20  # and at most this much memory (keys and arrays) per model


class MapError(ValueError):
    """The step map cannot be evaluated as asked (e.g. a parameter missing from the cell)."""


@dataclass(frozen=True)
class GraphEnclosure:
    """``f(z) ∈ value + jacobian (z − centre)`` for every ``z`` in the box (design §7).

    Shapes: ``centre`` (count, n+m+p) the expansion points ``ẑ = (x̂, û, d̂)``; ``value_lo``,
    ``value_hi`` (count, n) a guaranteed (outward-rounded) enclosure of ``f(ẑ)`` over the
    parameter cell; ``jacobian_lo``, ``jacobian_hi`` (count, n, n+m+p) the guaranteed
    interval Jacobian ``df/d(x, u, d)`` over the box and the cell (an interval slope: it also
    contains ``(f(z') − f(z)) / (z' − z)`` for pairs in the box). Arrays are read-only.
    """

    centre: np.ndarray
    value_lo: np.ndarray
    value_hi: np.ndarray
    jacobian_lo: np.ndarray
    jacobian_hi: np.ndarray

    @property
    def count(self) -> int:
        return int(self.centre.shape[0])


@dataclass(frozen=True)
class ModelStructure:
    """Which variable each row of ``f`` reads, and how (derived from the expressions, never
    from a scenario name). Shapes (n, n+m+p), columns in the order of ``z = (x, u, d)``.

    ``depends[i, j]``: ``f_i`` reads ``z_j`` (its symbolic derivative is not identically 0);
    ``affine[i, j]``: ``d f_i / d z_j`` does not read ``z_j`` (``f_i`` is affine in ``z_j``
    for fixed other variables); ``constant[i, j]``: ``d f_i / d z_j`` reads no variable and
    no parameter (a number, the same everywhere).
    """

    depends: np.ndarray
    affine: np.ndarray
    constant: np.ndarray


@dataclass(frozen=True, eq=False)
class StepMap:
    """The discrete step ``f`` as one expression per state (``rows``), over the names
    ``variables = states + inputs + disturbances``, the parameters, the constants and the
    definitions (evaluated in order)."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    parameters: tuple[str, ...]
    constants: Mapping[str, float]
    definitions: tuple[tuple[str, Expression], ...]
    rows: tuple[ast.expr, ...]
    _cache: _BoundedCache = field(
        default_factory=lambda: _BoundedCache(), init=False, repr=False, compare=False
    )

    @property
    def variables(self) -> tuple[str, ...]:
        return self.states + self.inputs + self.disturbances

    # ------------------------------------------------------------------ symbolic parts
    @cached_property
    def jacobian(self) -> tuple[tuple[ast.expr | None, ...], ...]:
        """``d f_i / d z_j`` as trees (``None``: identically 0), chain rule through the
        definitions, identically zero parts pruned.

        Raises:
            NotDifferentiableError: never for ``abs``/``min``/``max`` (they have slope
                hulls), only for an operation without any.
        """
        columns = []
        for name in self.variables:
            chain: dict[str, ast.expr | None] = {}
            for definition, expression in self.definitions:
                chain[definition] = derivative_tree(expression, name, chain)
            columns.append(
                [_pruned(derivative_tree(row, name, chain), self._partial) for row in self.rows]
            )
        return tuple(tuple(column[i] for column in columns) for i in range(len(self.rows)))

    @cached_property
    def _folded(self) -> tuple[tuple[ast.expr, ...], tuple[ast.expr | None, ...], dict[str, Any]]:
        """The rows and the flattened Jacobian with every constant subtree (one that reads
        only numbers and constants, like ``Ts * 1.0``) replaced by a placeholder name, and
        the placeholders' values: evaluated once, in interval and in float arithmetic.
        Products with the number 1 are dropped (exact)."""
        constant_names = frozenset(self.constants) | frozenset(CONSTANTS)
        fold = _Folder(constant_names)
        rows = tuple(fold(tree) for tree in self.rows)
        flat = tuple(None if t is None else fold(t) for row in self.jacobian for t in row)
        env: dict[str, Any] = {k: Interval.point(v) for k, v in self.constants.items()}
        floats: dict[str, Any] = dict(self.constants)
        names = list(fold.constants)
        trees = [fold.constants[n] for n in names]
        values = {
            name: (interval, value)
            for name, interval, value in zip(
                names,
                evaluate_trees(trees, env, interval=True),
                evaluate_trees(trees, floats, interval=False),
                strict=True,
            )
        }
        return rows, flat, values

    @cached_property
    def _partial(self) -> frozenset[str]:
        """Definitions that may be undefined (:func:`~ftceval.model.simplify.is_total`)."""
        partial: set[str] = set()
        for name, expression in self.definitions:
            if not is_total(expression._tree, frozenset(partial)):
                partial.add(name)
        return frozenset(partial)

    @cached_property
    def _reads(self) -> dict[str, frozenset[str]]:
        """Per definition, the variables and parameters it reads (transitively)."""
        reads: dict[str, frozenset[str]] = {}
        for name, expression in self.definitions:
            reads[name] = _expand(expression._tree, reads)
        return reads

    @cached_property
    def jacobian_reads(self) -> frozenset[str]:
        """Variables and parameters that some Jacobian entry reads (through definitions)."""
        free = set(self.variables) | set(self.parameters)
        found: set[str] = set()
        for row in self.jacobian:
            for tree in row:
                if tree is not None:
                    found |= _expand(tree, self._reads) & free
        return frozenset(found)

    @cached_property
    def jacobian_entry_reads(self) -> tuple[tuple[frozenset[str] | None, ...], ...]:
        """Per entry ``d f_i / d z_j``, the variables and parameters it reads (through the
        definitions); ``None`` where the entry is identically 0."""
        free = set(self.variables) | set(self.parameters)
        return tuple(
            tuple(None if tree is None else _expand(tree, self._reads) & free for tree in row)
            for row in self.jacobian
        )

    @cached_property
    def structure(self) -> ModelStructure:
        n, width = len(self.rows), len(self.variables)
        depends = np.zeros((n, width), dtype=bool)
        affine = np.ones((n, width), dtype=bool)
        constant = np.ones((n, width), dtype=bool)
        for i, row in enumerate(self.jacobian_entry_reads):
            for j, reads in enumerate(row):
                if reads is None:
                    continue
                depends[i, j] = True
                affine[i, j] = self.variables[j] not in reads
                constant[i, j] = not reads
        for array in (depends, affine, constant):
            array.setflags(write=False)
        return ModelStructure(depends, affine, constant)

    # ------------------------------------------------------------------ float evaluation
    @cached_property
    def _programs(self) -> tuple[_Compiled, _Compiled, _Compiled]:
        """The rows, the flattened Jacobian, and both, compiled with the definitions
        (:mod:`ftceval.model.program`)."""
        rows, flat, _ = self._folded
        definitions = [(name, expression._tree) for name, expression in self.definitions]
        return (
            _compiled(rows, definitions),
            _compiled(flat, definitions),
            _compiled((*rows, *flat), definitions),
        )

    def _float_env(
        self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> tuple[dict[str, Any], int]:
        x, u, d = (np.atleast_2d(np.asarray(v, dtype=np.float64)) for v in (x, u, d))
        count = max(x.shape[0], u.shape[0], d.shape[0])
        env: dict[str, Any] = dict(self._float_constants)
        env.update(self._checked(params))
        for values, names in ((x, self.states), (u, self.inputs), (d, self.disturbances)):
            single = values.shape[0] == 1  # numpy scalars: a fraction of an array's overhead
            for k, name in enumerate(names):
                env[name] = values[0, k] if single else values[:, k]
        return env, count

    @cached_property
    def _float_constants(self) -> dict[str, Any]:
        """The constants and the folded constant subtrees' float values (the part of every
        float environment that never changes); parameters and variables overwrite none of
        them (placeholders are not user names)."""
        env: dict[str, Any] = dict(self.constants)
        env.update({name: value for name, (_, value) in self._folded[2].items()})
        return env

    def values(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``f`` at ``count`` points (float arithmetic, vectorised): x (count, n), u (count,
        m), d (count, p) or one row each (broadcast); result (count, n)."""
        env, count = self._float_env(params, x, u, d)
        return self._programs[0].floats(env, count)

    def jacobians(self, params: Params, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``df/dz`` at ``count`` points (float arithmetic): (count, n, n+m+p)."""
        env, count = self._float_env(params, x, u, d)
        flat = self._programs[1].floats(env, count)
        return flat.reshape(count, len(self.rows), len(self.variables))

    def linearised_point(
        self, params: Mapping[str, float], x: np.ndarray, u: np.ndarray, d: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``f`` (n,) and ``df/dz`` (n, n+m+p) at one point: the one-step
        :meth:`linearised_path`, a search aid (never an enclosure)."""
        states, jacobians = self.linearised_path(params, x, np.asarray(u)[None], d)
        return states[1], jacobians[0]

    def linearised_path(
        self, params: Mapping[str, float], x0: np.ndarray, inputs: np.ndarray, d: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The states ``x_0 .. x_k`` (k+1, n) from ``x0`` under ``inputs`` (k, m) and the
        fixed ``d``, with ``df/dz`` (k, n, n+m+p) at every step, one evaluation per step in
        Python floats (:attr:`ftceval.model.program.Program.scalar`) and the environment
        built once: a witness rollout with its sensitivities, a search aid (never an
        enclosure). NaN where a point is outside the domain of some operation (where numpy
        would give inf or NaN); the next step goes on from those values.

        Raises:
            MapError: for a point whose length is not ``n + m + p``, or a missing parameter.
        """
        env = dict(self._scalar_constants)
        if self.parameters:
            env.update((name, float(value)) for name, value in self._checked(params).items())
        state = np.asarray(x0, dtype=np.float64).tolist()
        steps = np.asarray(inputs, dtype=np.float64)
        rows = steps.reshape(steps.shape[0], -1).tolist()
        rest = np.asarray(d, dtype=np.float64).tolist()
        n, width = len(self.rows), len(self.variables)
        given = len(state) + steps.size // max(steps.shape[0], 1) + len(rest)
        if steps.shape[0] and given != width:
            raise MapError(f"a point has {width} coordinates, not {given}")
        compiled = self._programs[2]
        scalar = compiled.scalar
        values = []
        for u in rows:
            env.update(zip(self.variables, [*state, *u, *rest], strict=True))
            try:
                both = scalar(env)
            except (ArithmeticError, ValueError):
                both = (np.nan,) * compiled.width
            values.append(both)
            state = list(both[:n])
        table = np.array(values, dtype=np.float64).reshape(len(values), compiled.width)
        states = np.vstack([np.asarray(x0, dtype=np.float64)[None], table[:, :n]])
        return states, table[:, n:].reshape(len(values), n, width)

    @cached_property
    def _scalar_constants(self) -> dict[str, float]:
        """:attr:`_float_constants` as Python floats (the scalar programs' environment)."""
        return {name: float(value) for name, value in self._float_constants.items()}

    # ------------------------------------------------------------------ enclosures
    def graph_enclosure(
        self, lower: np.ndarray, upper: np.ndarray, cell: Cell, remember: bool = True
    ) -> GraphEnclosure:
        """The mean-value enclosure of ``f`` over each box ``[lower[k], upper[k]]`` (shape
        (count, n+m+p)) and every ``rho`` in ``cell`` (module docstring, design §7). A cell
        wider than a point is cut into at most ``PARAMETER_PIECES`` pieces and the results
        hulled (interval evaluation overestimates in proportion to the width). Results are
        remembered per model (``CACHE_SIZE`` entries, ``CACHE_BYTES`` of memory; not with
        ``remember=False``, for boxes that never repeat): a box that repeats costs a
        dictionary lookup.
        Cost: one numpy call per expression node on arrays of ``count x pieces``.

        Raises:
            EnclosureError: where some box has no finite enclosure (a division by an interval
                containing 0, ``log`` of a non-positive interval, ...).
            MapError: for a cell that lacks a parameter the map reads.
        """
        lower, upper = self._boxes(lower, upper)
        box_key = _key(lower, upper, cell)
        cached = self._cache.get(b"graph|" + box_key)
        if isinstance(cached, GraphEnclosure):
            return cached
        centre = np.asarray((lower + upper) / 2, dtype=np.float64)
        centre = np.clip(centre, lower, upper)  # (lo + hi) / 2 can overflow to inf
        pieces = self._parameter_pieces(cell)
        try:
            value, jacobian = self._graph_parts(pieces, lower, upper, centre, box_key)
        except EnclosureError:
            # the parts the graph does not need (the rows over the boxes, the Jacobian at the
            # centres) may have no enclosure where the graph has one: each part on its own
            jacobian = self.jacobian_enclosure(lower, upper, cell, remember)
            value = self._enclose(self._programs[0], pieces, centre, centre)
        out = GraphEnclosure(_frozen(centre), _frozen(value.lo), _frozen(value.hi), *jacobian)
        if remember:
            self._cache.put(b"jacobian|" + box_key, jacobian)
            self._cache.put(b"graph|" + box_key, out)
        return out

    def _graph_parts(
        self,
        pieces: dict[str, Interval],
        lower: np.ndarray,
        upper: np.ndarray,
        centre: np.ndarray,
        box_key: bytes,
    ) -> tuple[Interval, tuple[np.ndarray, np.ndarray]]:
        """``[f(ẑ)]`` at the centres and ``[J]`` over the boxes from one run of the program
        of both (:attr:`_programs`) over the centres and the boxes stacked: each root is the
        same instruction sequence on the same operands as in its own program, so the same
        enclosure, at one program run instead of two (the overhead of a run, not the size
        of the batch, dominates small batches). A Jacobian the cache holds is reused."""
        count, n = lower.shape[0], len(self.rows)
        shape = (count, n, len(self.variables))
        known = self._cache.get(b"jacobian|" + box_key)
        if isinstance(known, tuple):
            return self._enclose(self._programs[0], pieces, centre, centre), known
        both = self._enclose(
            self._programs[2],
            pieces,
            np.concatenate([centre, lower]),
            np.concatenate([centre, upper]),
        )
        value = Interval._trusted(both.lo[:count, :n], both.hi[:count, :n])
        jacobian = (
            _frozen(both.lo[count:, n:].reshape(shape)),
            _frozen(both.hi[count:, n:].reshape(shape)),
        )
        return value, jacobian

    def jacobian_enclosure(
        self, lower: np.ndarray, upper: np.ndarray, cell: Cell, remember: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """The interval Jacobian ``df/dz`` over each box and the cell alone (the part of
        :meth:`graph_enclosure` that does not need ``f`` at the centre): read-only arrays
        (count, n, n+m+p), cached likewise.

        Raises:
            EnclosureError, MapError: as :meth:`graph_enclosure`.
        """
        lower, upper = self._boxes(lower, upper)
        key = b"jacobian|" + _key(lower, upper, cell)
        cached = self._cache.get(key)
        if isinstance(cached, tuple):
            return cached
        jacobian = self._enclose(self._programs[1], self._parameter_pieces(cell), lower, upper)
        shape = (lower.shape[0], len(self.rows), len(self.variables))
        out = (_frozen(jacobian.lo.reshape(shape)), _frozen(jacobian.hi.reshape(shape)))
        if remember:
            self._cache.put(key, out)
        return out

    def range_enclosure(
        self, lower: np.ndarray, upper: np.ndarray, cell: Cell
    ) -> tuple[np.ndarray, np.ndarray]:
        """A guaranteed enclosure of ``f`` over each box and the cell by plain interval
        evaluation of the rows (no mean-value form: tighter than :meth:`graph_enclosure`
        on wide boxes of a bounded function such as ``cos``): (count, n) each, not cached.

        Raises:
            EnclosureError, MapError: as :meth:`graph_enclosure`.
        """
        lower, upper = self._boxes(lower, upper)
        value = self._enclose(self._programs[0], self._parameter_pieces(cell), lower, upper)
        return np.asarray(value.lo), np.asarray(value.hi)

    def _boxes(self, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lower = np.atleast_2d(np.asarray(lower, dtype=np.float64))
        upper = np.atleast_2d(np.asarray(upper, dtype=np.float64))
        if lower.shape != upper.shape or lower.shape[1] != len(self.variables):
            raise MapError(f"boxes must have shape (count, {len(self.variables)})")
        if np.any(~(lower <= upper)):
            raise EnclosureError("box with lower > upper or NaN")
        return lower, upper

    def _enclose(
        self,
        compiled: _Compiled,
        pieces: dict[str, Interval],
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> Interval:
        """Interval values of the compiled trees (``None`` = 0) over the boxes and parameter
        pieces, hulled over the pieces: an Interval of shape (count, len(trees))."""
        count = lower.shape[0]
        # the definitions are compiled into the program
        env = dict(self._interval_constants)
        env.update(pieces)
        for k, name in enumerate(self.variables):
            env[name] = Interval._trusted(lower[None, :, k], upper[None, :, k])
        values = compiled.program.run(env, interval=True)
        width = max((p.lo.shape[0] for p in pieces.values()), default=1)
        # every root broadcast into one (roots, pieces, boxes) array per bound, then one
        # reduction over the pieces each (not two numpy calls per root)
        stacked = np.empty((2, len(values), width, count))
        for k, value in enumerate(values):
            stacked[0, k] = value.lo
            stacked[1, k] = value.hi
        lo = np.zeros((count, compiled.width))
        hi = np.zeros((count, compiled.width))
        lo[:, compiled.columns] = stacked[0].min(axis=1).T
        hi[:, compiled.columns] = stacked[1].max(axis=1).T
        return Interval._trusted(lo, hi)

    @cached_property
    def _interval_constants(self) -> dict[str, Interval]:
        """The constants as point intervals and the folded constant subtrees' enclosures:
        the part of every interval environment that never changes (parameters and
        variables overwrite none of them)."""
        env = interval_environment(self.constants, {})
        env.update({name: interval for name, (interval, _) in self._folded[2].items()})
        return env

    def _parameter_pieces(self, cell: Cell) -> dict[str, Interval]:
        """The cell's parameters as intervals of shape (pieces, 1): the cell cut into at most
        ``PARAMETER_PIECES`` boxes (shared among the parameters it spans)."""
        missing = [p for p in self.parameters if p not in cell]
        if missing:
            raise MapError(f"the cell gives no range for parameter(s) {', '.join(missing)}")
        wide = [p for p in self.parameters if cell[p][0] < cell[p][1]]
        per_parameter = max(1, int(PARAMETER_PIECES ** (1 / max(len(wide), 1))))
        splits = [
            split_range(*cell[p], per_parameter) if p in wide else [cell[p]]
            for p in self.parameters
        ]
        combos = list(itertools.product(*splits))
        return {
            name: Interval(
                np.array([c[i][0] for c in combos])[:, None],
                np.array([c[i][1] for c in combos])[:, None],
            )
            for i, name in enumerate(self.parameters)
        }

    def _checked(self, params: Params) -> Params:
        missing = [p for p in self.parameters if p not in params]
        if missing:
            raise MapError(f"no value for parameter(s) {', '.join(missing)}")
        return params


# ---------------------------------------------------------------------- building blocks
Cached = GraphEnclosure | tuple[np.ndarray, np.ndarray]


def _size(key: bytes, value: Cached) -> int:
    arrays = (
        (value.centre, value.value_lo, value.value_hi, value.jacobian_lo, value.jacobian_hi)
        if isinstance(value, GraphEnclosure)
        else value
    )
    return len(key) + sum(a.nbytes for a in arrays)


class _BoundedCache:
    """Enclosures by key, the oldest dropped first past ``CACHE_SIZE`` entries or
    ``CACHE_BYTES`` bytes (a long run over many boxes stays within a fixed memory)."""

    def __init__(self) -> None:
        self.entries: dict[bytes, Cached] = {}
        self.bytes = 0

    def get(self, key: bytes) -> Cached | None:
        return self.entries.get(key)

    def put(self, key: bytes, value: Cached) -> None:
        if key in self.entries:  # replaced: its bytes are counted once
            self.bytes -= _size(key, self.entries.pop(key))
        size = _size(key, value)
        while self.entries and (len(self.entries) >= CACHE_SIZE or self.bytes + size > CACHE_BYTES):
            oldest = next(iter(self.entries))
            self.bytes -= _size(oldest, self.entries.pop(oldest))
        if size <= CACHE_BYTES:
            self.entries[key] = value
            self.bytes += size


@dataclass(frozen=True)
class _Compiled:
    """A :class:`~ftceval.model.program.Program` of the trees that are not ``None`` (zero),
    with the column of each output among ``width`` trees."""

    program: Program
    columns: np.ndarray
    width: int

    @cached_property
    def scalar(self) -> Callable[[Mapping[str, float]], tuple[float, ...]]:
        """All ``width`` values at one point in Python floats (zero trees give 0.0):
        :meth:`~ftceval.model.program.Program.scalar_function`."""
        return self.program.scalar_function(self.columns.tolist(), self.width)

    def floats(self, env: Mapping[str, Any], count: int) -> np.ndarray:
        """Float values (count, width); zero trees give 0."""
        out = np.zeros((count, self.width))
        with np.errstate(all="ignore"):
            values = self.program.run(env, interval=False)
        if count == 1 and not any(isinstance(v, np.ndarray) for v in values):
            out[0, self.columns] = values  # one point, numpy scalars: one assignment
            return out
        for k, value in zip(self.columns, values, strict=True):
            out[:, k] = value
        return out


def _compiled(
    trees: Sequence[ast.expr | None], definitions: Sequence[tuple[str, ast.expr]]
) -> _Compiled:
    columns = _frozen_indices([k for k, tree in enumerate(trees) if tree is not None])
    present = [tree for tree in trees if tree is not None]
    return _Compiled(compile_program(present, definitions), columns, len(trees))


class _Folder:
    """Rewrites trees bottom-up into a DAG in which equal subtrees are one node (the
    evaluator's memo then computes each once per batch). Constant subtrees become
    placeholder names (``#k``, which no user name can be) collected in ``constants``;
    ``a * 1`` and ``1 * a`` become ``a``."""

    def __init__(self, constant_names: frozenset[str]) -> None:
        self.constant_names = constant_names
        self.constants: dict[str, ast.expr] = {}
        self._memo: dict[int, tuple[ast.expr, bool]] = {}
        self._shared: dict[tuple[Any, ...], ast.expr] = {}

    def __call__(self, tree: ast.expr) -> ast.expr:
        node, constant = self._visit(tree)
        return self._placeholder(node) if constant and not _leaf(node) else node

    def _placeholder(self, node: ast.expr) -> ast.expr:
        name = f"#{len(self.constants)}"
        self.constants[name] = node
        return ast.Name(name, ast.Load())

    def _visit(self, node: ast.expr) -> tuple[ast.expr, bool]:
        key = id(node)
        if key not in self._memo:
            rewritten, constant = self._rewrite(node)
            # equal subtrees become one node (sin(eth) of a row and of a derivative)
            shared = self._shared.setdefault(_signature(rewritten), rewritten)
            self._memo[key] = (shared, constant)
        return self._memo[key]

    def _rewrite(self, node: ast.expr) -> tuple[ast.expr, bool]:
        if isinstance(node, ast.Constant):
            return node, True
        if isinstance(node, ast.Name):
            return node, node.id in self.constant_names
        if isinstance(node, ast.UnaryOp):
            operand, constant = self._visit(node.operand)
            return ast.UnaryOp(node.op, operand), constant
        if isinstance(node, ast.BinOp):
            (left, lc), (right, rc) = self._visit(node.left), self._visit(node.right)
            if lc and rc:
                return ast.BinOp(left, node.op, right), True
            if isinstance(node.op, ast.Mult) and _is_one(left):
                return right, False
            if isinstance(node.op, ast.Mult) and _is_one(right):
                return left, False
            left = self._placeholder(left) if lc and not _leaf(left) else left
            if not isinstance(node.op, ast.Pow):
                right = self._placeholder(right) if rc and not _leaf(right) else right
            return ast.BinOp(left, node.op, right), False
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            visited = [self._visit(a) for a in node.args]
            if all(c for _, c in visited):
                return ast.Call(node.func, [a for a, _ in visited], []), True
            arguments = [self._placeholder(a) if c and not _leaf(a) else a for a, c in visited]
            return ast.Call(node.func, arguments, []), False
        return node, False


def _signature(node: ast.expr) -> tuple[Any, ...]:
    """A key equal for equal nodes whose children are already shared (so linear in the
    size of the DAG, not of the tree it unfolds to)."""
    if isinstance(node, ast.Constant):
        return ("number", repr(node.value))
    if isinstance(node, ast.Name):
        return ("name", node.id)
    if isinstance(node, ast.UnaryOp):
        return ("unary", type(node.op).__name__, id(node.operand))
    if isinstance(node, ast.BinOp):
        return ("binary", type(node.op).__name__, id(node.left), id(node.right))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return ("call", node.func.id, *(id(a) for a in node.args))
    return ("other", id(node))


def _leaf(node: ast.expr) -> bool:
    return isinstance(node, (ast.Constant, ast.Name))


def _is_one(node: ast.expr) -> bool:
    return isinstance(node, ast.Constant) and node.value == 1.0


def _pruned(tree: ast.expr | None, partial: frozenset[str]) -> ast.expr | None:
    """``tree`` with identically zero parts removed; ``None`` when all of it is 0."""
    if tree is None:
        return None
    pruned = prune_tree(tree, partial)
    zero = isinstance(pruned, ast.Constant) and float(pruned.value) == 0.0  # type: ignore[arg-type]
    return None if zero else pruned


def _expand(tree: ast.expr, reads: Mapping[str, frozenset[str]]) -> frozenset[str]:
    """Names a tree reads, definitions replaced by what they read; each shared subtree is
    visited once (derivative trees are DAGs with exponentially many paths)."""
    found: set[str] = set()
    for node in unique_nodes(tree, ast.iter_child_nodes):  # type: ignore[arg-type]
        if isinstance(node, ast.Name):
            found |= reads.get(node.id, {node.id})
    return frozenset(found)


def _frozen_indices(indices: Sequence[int]) -> np.ndarray:
    out = np.array(indices, dtype=np.intp)
    out.setflags(write=False)
    return out


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.ascontiguousarray(array, dtype=np.float64)
    out.setflags(write=False)
    return out


def _key(lower: np.ndarray, upper: np.ndarray, cell: Cell) -> bytes:
    parts = [lower.shape[0].to_bytes(8, "little"), lower.tobytes(), upper.tobytes()]
    parts += [repr(sorted((k, float(a), float(b)) for k, (a, b) in cell.items())).encode()]
    return b"|".join(parts)


def interval_environment(
    constants: Mapping[str, float],
    bound: Mapping[str, Interval],
    definitions: Sequence[tuple[str, Expression]] = (),
) -> dict[str, Interval]:
    """The environment expressions are enclosed in: the constants as point intervals, then
    the ``bound`` names (parameters, states, ...), then every definition enclosed in order
    over what precedes it.

    Raises:
        EnclosureError: where a definition has no finite enclosure.
    """
    env: dict[str, Interval] = {k: Interval.point(v) for k, v in constants.items()}
    env.update(bound)
    for name, expression in definitions:
        env[name] = expression.enclose(env)
    return env


def split_range(lo: float, hi: float, pieces: int) -> list[tuple[float, float]]:
    """``[lo, hi]`` cut into ``pieces`` equal pieces whose ends are exactly ``lo`` and ``hi``."""
    if lo == hi:
        return [(lo, hi)]
    edges = np.linspace(lo, hi, pieces + 1)
    edges[0], edges[-1] = lo, hi
    return list(zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True))


# ---------------------------------------------------------------------- the LPV form
def linear_rows(
    states: Sequence[str],
    columns: Sequence[tuple[Sequence[str], Sequence[Sequence[float | Expression]]]],
    euler_step: float | None,
) -> tuple[ast.expr, ...]:
    """The rows of ``f`` for Eq. (1): ``sum_j A_ij x_j + sum_l B_il u_l + sum_k Bd_ik d_k``
    (``columns`` pairs names with matrix entries), or, for forward Euler with sample time
    ``T = euler_step``, ``x_i + T (...)``. Zero entries are left out; a unit entry is the
    name itself (no rounding)."""
    out = []
    for i, state in enumerate(states):
        terms: list[ast.expr] = []
        for names, matrix in columns:
            for j, name in enumerate(names):
                term = _times(matrix[i][j], ast.Name(name, ast.Load()))
                if term is not None:
                    terms.append(term)
        row = _sum(terms)
        if euler_step is not None:
            scaled = ast.BinOp(ast.Constant(float(euler_step)), ast.Mult(), row)
            row = ast.BinOp(ast.Name(state, ast.Load()), ast.Add(), scaled)
        out.append(row)
    return tuple(out)


def _times(entry: float | Expression, name: ast.expr) -> ast.expr | None:
    if isinstance(entry, Expression):
        return ast.BinOp(entry._tree, ast.Mult(), name)
    if entry == 0.0:
        return None
    if entry == 1.0:
        return name
    if entry == -1.0:
        return ast.UnaryOp(ast.USub(), name)
    return ast.BinOp(ast.Constant(float(entry)), ast.Mult(), name)


def _sum(terms: Sequence[ast.expr]) -> ast.expr:
    if not terms:
        return ast.Constant(0.0)
    total = terms[0]
    for term in terms[1:]:
        total = ast.BinOp(total, ast.Add(), term)
    return total


__all__ = [
    "CACHE_BYTES",
    "CACHE_SIZE",
    "PARAMETER_PIECES",
    "GraphEnclosure",
    "MapError",
    "ModelStructure",
    "StepMap",
    "interval_environment",
    "linear_rows",
    "split_range",
]
