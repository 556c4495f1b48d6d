"""Hypothesis strategies and fixtures: random zonotopes, interval matrices, factor samples,
interval boxes, and the small test plants of the soundness tests."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ftceval.model import DynamicsModel, LPVModel, MatrixFunction, Parameter, compile_expression
from ftceval.sets import IntervalMatrix, Zonotope

finite = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False, allow_infinity=False)


@st.composite
def zonotopes(draw: st.DrawFn, dim: int | None = None, max_generators: int = 6) -> Zonotope:
    n = draw(st.integers(1, 4)) if dim is None else dim
    g = draw(st.integers(0, max_generators))
    center = draw(arrays(np.float64, (n,), elements=finite))
    generators = draw(arrays(np.float64, (n, g), elements=finite))
    return Zonotope(center, generators)


@st.composite
def interval_matrices(draw: st.DrawFn, rows: int, cols: int) -> IntervalMatrix:
    a = draw(arrays(np.float64, (rows, cols), elements=finite))
    b = draw(arrays(np.float64, (rows, cols), elements=st.floats(0.0, 2.0)))
    return IntervalMatrix(a - b, a + b)


def sample_points(z: Zonotope, count: int, seed: int) -> np.ndarray:
    """Points of ``z``: random factors in the unit box, plus its corners' signs."""
    rng = np.random.default_rng(seed)
    factors = rng.uniform(-1.0, 1.0, size=(count, z.n_generators))
    factors[: count // 2] = np.sign(factors[: count // 2])
    return z.center + factors @ z.generators.T


@st.composite
def zonotope_pairs(draw: st.DrawFn, max_generators: int = 5) -> tuple[Zonotope, Zonotope]:
    """Two zonotopes of one (random) dimension."""
    n = draw(st.integers(1, 4))
    return (
        draw(zonotopes(dim=n, max_generators=max_generators)),
        draw(zonotopes(dim=n, max_generators=max_generators)),
    )


# ---------------------------------------------------------------- interval boxes
BOX_KINDS = ("generic", "critical", "zero", "wide", "tiny", "huge")


@st.composite
def interval_boxes(draw: st.DrawFn, kinds: tuple[str, ...] = BOX_KINDS) -> tuple[float, float]:
    """``(lo, hi)`` with ``lo <= hi``, drawn where enclosures break: generic boxes, boxes
    straddling a multiple of pi/2 (the extrema of sin/cos, the poles of tan) by a few ulp
    or a little more, boxes around 0, boxes wider than 2 pi, tiny and huge magnitudes."""
    kind = draw(st.sampled_from(kinds))
    if kind == "generic":
        lo = draw(st.floats(-50.0, 50.0))
        return lo, lo + draw(st.floats(0.0, 10.0))
    if kind == "critical":
        centre = draw(st.integers(-40, 40)) * (np.pi / 2)
        below = draw(st.sampled_from([0.0, 1e-15, 1e-9, 1e-3, 0.5]))
        above = draw(st.sampled_from([0.0, 1e-15, 1e-9, 1e-3, 0.5]))
        return centre - below * max(1.0, abs(centre)), centre + above * max(1.0, abs(centre))
    if kind == "zero":
        lo = draw(st.sampled_from([0.0, -0.0, -1e-300, -1e-8, -0.5, -3.0]))
        return lo, draw(st.sampled_from([0.0, 1e-300, 1e-8, 0.5, 3.0]))
    if kind == "wide":
        lo = draw(st.floats(-100.0, 100.0))
        return lo, lo + draw(st.floats(2 * np.pi, 30.0))
    exponent = draw(st.integers(-320, -5) if kind == "tiny" else st.integers(5, 300))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    lo = sign * float(10.0**exponent) * draw(st.floats(1.0, 9.0))
    width = abs(lo) * draw(st.sampled_from([0.0, 1e-12, 1e-3, 0.5]))
    return lo, lo + width


def box_samples(lo: float, hi: float, count: int, seed: int) -> list[float]:
    """The endpoints, their neighbouring floats inside the box, and uniform points."""
    rng = np.random.default_rng(seed)
    inner = [float(np.nextafter(lo, np.inf)), float(np.nextafter(hi, -np.inf))]
    points = [lo, hi, *(v for v in inner if lo <= v <= hi)]
    points += [float(v) for v in rng.uniform(lo, hi, count)] if np.isfinite(hi - lo) else []
    return [min(max(v, lo), hi) for v in points]


@st.composite
def plane_boxes(
    draw: st.DrawFn, x_starts: tuple[float, float] = (-2.0, 2.0), x_width: float = 1.0
) -> dict[str, tuple[float, float]]:
    """A box ``{"x": (x0, x0 + w), "y": (y0, y0 + v)}`` of the plane of the two-variable
    expression tests: ``x0`` in ``x_starts``, ``w`` up to ``x_width``, ``y0`` in [-2, 2],
    ``v`` up to 1."""
    x0, xw = draw(st.floats(*x_starts)), draw(st.floats(0, x_width))
    y0, yw = draw(st.floats(-2, 2)), draw(st.floats(0, 1))
    return {"x": (x0, x0 + xw), "y": (y0, y0 + yw)}


def plane_samples(
    box: dict[str, tuple[float, float]], count: int, seed: int
) -> dict[str, np.ndarray]:
    """Per variable of ``box``: its two ends and ``count`` uniform points (one generator,
    seeded, drawn in the box's order)."""
    rng = np.random.default_rng(seed)
    return {
        name: np.concatenate([[lo, hi], rng.uniform(lo, hi, count)])
        for name, (lo, hi) in box.items()
    }


# ---------------------------------------------------------------- small models
def lpv_model(
    states: tuple[str, ...],
    a: list[list[str | float]],
    b: list[list[str | float]],
    bd: list[list[str | float]] | None = None,
    **options: Any,
) -> LPVModel:
    """An :class:`LPVModel` from entry texts over the states, the ``parameters`` and the
    ``definitions`` of ``options`` (the model's keyword fields: also ``time``,
    ``discretization``, ``sample_time``, ...); inputs ``u0..``, disturbances ``d0..``."""
    names = (
        frozenset(states)
        | {p.name for p in options.get("parameters", ())}
        | {name for name, _ in options.get("definitions", ())}
    )

    def matrix(rows: list[list[str | float]]) -> MatrixFunction:
        return MatrixFunction(
            tuple(
                tuple(compile_expression(e, names) if isinstance(e, str) else float(e) for e in r)
                for r in rows
            )
        )

    bd_rows = bd if bd is not None else [[] for _ in states]
    return LPVModel(
        states=states,
        inputs=tuple(f"u{i}" for i in range(len(b[0]))),
        disturbances=tuple(f"d{i}" for i in range(len(bd_rows[0]))),
        a=matrix(a),
        b=matrix(b),
        bd=matrix(bd_rows),
        **options,
    )


def zero_order_hold_model() -> LPVModel:
    """``x' = (-1 - rho) x + u``, ``rho`` in [0, 1] on three grid points, discretised by exact
    zero-order hold with ``T = 0.1`` (no expression form: float steps from the matrices,
    backward enclosures from samples)."""
    return lpv_model(
        ("x",),
        [["-1 - rho"]],
        [[1.0]],
        parameters=(Parameter("rho", 0.0, 1.0, 3),),
        time="continuous",
        discretization="zoh",
        sample_time=0.1,
    )


def dynamics_model(
    rows: dict[str, str], states: tuple[str, ...] = ("x", "y"), **options: Any
) -> DynamicsModel:
    """A :class:`DynamicsModel` from one text per state over the states, the input ``u``, the
    disturbance ``d`` (present when some row reads it) and the ``constants`` of ``options``
    (the model's keyword fields)."""
    names = frozenset(states) | {"u", "d"} | set(options.get("constants", {}))
    return DynamicsModel(
        states=states,
        inputs=("u",),
        disturbances=("d",) if "d" in " ".join(rows.values()) else (),
        rows=tuple(compile_expression(rows[s], names) for s in states),
        **options,
    )


Box = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Plant:
    """A test plant of the soundness tests: the model with its boxes X, U, D and its
    parameter cells (varying semantics)."""

    model: LPVModel | DynamicsModel
    states: Box
    inputs: Box
    disturbances: Box

    @property
    def cells(self) -> list[dict[str, tuple[float, float]]]:
        return self.model.parameter_cells() if self.model.parameters else [{}]


def _box(lo: list[float], hi: list[float]) -> Box:
    return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)


def _symmetric_plant(model: LPVModel | DynamicsModel, x: float, u: float, d: float = 0.5) -> Plant:
    """The plant on X = [-x, x]^n, U = [-u, u]^m, D = [-d, d]^p."""

    def box(size: int, radius: float) -> Box:
        return np.full(size, -radius), np.full(size, radius)

    return Plant(
        model, box(model.n_states, x), box(model.n_inputs, u), box(model.n_disturbances, d)
    )


def soundness_plants() -> dict[str, Plant]:
    """Every structure the enclosures must handle: the robot's quasi-LPV ``B(x)`` and
    ``Bd(x)``; a state-dependent ``A(x)`` with sin, cos, exp; an exogenous parameter in a
    continuous-time Euler model (rational and trigonometric entries); and a quasi-LPV model
    that is also scheduled by an exogenous parameter over two cells."""
    pi = float(np.pi)
    return {
        "robot": Plant(
            lpv_model(
                ("ex", "ey", "eth"),
                [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                [[-0.1, "0.1*ey"], [0, "-0.1*ex"], [0, 0.1]],
                [["0.1*cos(eth)", 0], ["0.1*sin(eth)", 0], [0, -0.1]],
            ),
            _box([-2, -2, -pi], [2, 2, pi]),
            _box([0, -2], [3, 2]),
            _box([0.9, -0.1], [1.1, 0.1]),
        ),
        "state_dependent_a": _symmetric_plant(
            lpv_model(
                ("x", "y"),
                [["1 + 0.1*cos(y)", "0.1*x"], ["-0.1*sin(x)", "0.9 + 0.02*x*y"]],
                [["0.1*exp(0.2*y)"], [0.1]],
                [[0.05], ["0.05*cos(x)"]],
            ),
            1.0,
            1.0,
            0.5,
        ),
        "exogenous_euler": _symmetric_plant(
            lpv_model(
                ("x", "y"),
                [["-0.2*p", "0.1*p**2"], [0, "-0.1 - 0.05*sin(p)"]],
                [["0.2*p"], ["0.4/(1 + p)"]],
                [[0.1], [0]],
                parameters=(Parameter("p", 0.5, 1.5, 3),),
                time="continuous",
                sample_time=0.5,
            ),
            5.0,
            1.0,
            0.2,
        ),
        "state_and_parameter": _symmetric_plant(
            lpv_model(
                ("x", "y"),
                [[1, 0.1], ["-0.2*p", "1 - 0.1*p"]],
                [["0.1*cos(x)*(1 + 2*p)"], ["0.3*p + 0.05*y"]],
                [[0.05], [0]],
                parameters=(Parameter("p", 0.0, 1.0, 3),),
            ),
            1.0,
            1.0,
            0.2,
        ),
    }


def dynamics_plants() -> dict[str, Plant]:
    """Plants written as ``dynamics`` that use every function a mechanical or chemical model
    needs (``sinc``, ``tanh``, ``abs``, ``min``/``max``, ``exp``, ``log``, ``sqrt``)."""
    return {
        "pendulum_sinc": _symmetric_plant(
            dynamics_model({"x": "x + 0.1*y", "y": "y + 0.1*(7*x*sinc(x) - 0.2*y + u)"}), 4.0, 1.0
        ),
        "tanh_friction": _symmetric_plant(
            dynamics_model(
                {"x": "x + 0.05*y", "y": "y - 0.05*(tanh(3*y) + 0.5*y*abs(y)) + 0.05*u + d"}
            ),
            2.0,
            1.0,
        ),
        "arrhenius": _symmetric_plant(
            dynamics_model(
                {"x": "x + 0.02*(1 - x) - 0.02*exp(-2/(1.5 + 0.1*y))*x", "y": "y + 0.02*(u - y)"}
            ),
            1.0,
            1.0,
        ),
        "saturation": _symmetric_plant(
            dynamics_model(
                {
                    "x": "x + 0.1*max(min(u, 0.5), -0.5) + 0.05*sqrt(1 + x**2)",
                    "y": "y + 0.1*log(2 + x)*u",
                }
            ),
            1.0,
            2.0,
        ),
    }


def at_most(examples: int) -> settings:
    """Hypothesis settings with ``examples`` examples, or fewer when the loaded profile asks
    for fewer (the "mutation" profile of ``make mutate``)."""
    return settings(max_examples=min(examples, settings.default.max_examples))
