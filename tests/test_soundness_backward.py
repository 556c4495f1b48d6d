"""Sampled soundness of every backward regime of :mod:`ftceval.viability.backward`.

``Pre(K) = {x : exists u in U, d in D, rho in the range: f(x, u, d, rho) in K}``: sample
``x in X, u in U, d in D`` and ``rho`` in a cell; whenever ``f(x, u, d, rho)`` is certified
inside ``K``, the computed pre-image must contain ``x`` (certified membership never
``outside``). Regimes: LTI, exogenous rho over cells, quasi-LPV with the interval-matrix form
(``_combine`` over ``backward_enclosures``), quasi-LPV with the mean-value form
(``_mean_value``), and the whole contracted operator; each with a disturbance range and with
a fixed disturbance. ``K`` is drawn around the image of a sampled point, so every example has
at least that point to check.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from ftceval.boxes import Box
from ftceval.model import LPVModel
from ftceval.sets import Zonotope, point_membership
from ftceval.viability import System, ViabilitySettings, backward_operator
from ftceval.viability.backward import BackwardOperator, _whole_or_box

from .strategies import Plant, at_most, sample_points, soundness_plants, zonotopes

PLANTS = soundness_plants()
SETTINGS = ViabilitySettings(input_pieces=4, contraction_rounds=2)
SAMPLES = 12


def _lti_plant(seed: int, disturbed: bool) -> Plant:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    a = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    while abs(np.linalg.det(a)) < 0.2:
        a = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    b = rng.standard_normal((n, 1))
    bd = 0.3 * rng.standard_normal((n, 1)) if disturbed else None
    model = LPVModel.from_matrices(a, b, bd)
    d = (np.array([-0.5]), np.array([0.5])) if disturbed else (np.zeros(0), np.zeros(0))
    return Plant(model, (-3 * np.ones(n), 3 * np.ones(n)), (-np.ones(1), np.ones(1)), d)


def _system(plant: Plant, disturbed: bool, rng: np.random.Generator) -> System:
    d_lo, d_hi = plant.disturbances
    if not disturbed:  # a fixed disturbance: D is a point
        d_lo = d_hi = rng.uniform(d_lo, d_hi)
    cells = tuple(plant.cells) if plant.model.parameters else ()
    return System(plant.model, plant.states, plant.inputs, (d_lo, d_hi), cells)


Case = tuple[Zonotope, np.ndarray, np.ndarray]


def _target_around_an_image(system: System, rng: np.random.Generator, size: float) -> Case:
    """``(K, x0, y0)``: a zonotope ``K`` with ``y0 = f(x0, u0, d0, rho0)`` well inside it
    (factors within +-0.5), for a random sample."""
    x0, y0 = _sample_step(system, rng, system.states, None)
    n = system.model.n_states
    width = system.states[1] - system.states[0]
    generators = size * width[:, None] * rng.standard_normal((n, n + 1)) / (n + 1)
    return Zonotope(y0 + generators @ rng.uniform(-0.5, 0.5, n + 1), generators), x0, y0


def _sample_step(
    system: System, rng: np.random.Generator, box: Box, near: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """``(x, f(x, u, d, rho))`` for random ``u in U, d in D``, rho in a random cell, and
    ``x`` uniform in ``box`` or (``near``) close to a given point, clipped to ``box``."""
    lo, hi = box
    if near is None:
        x = rng.uniform(lo, hi)
    else:
        x = np.clip(near + 0.05 * (hi - lo) * rng.standard_normal(lo.shape), lo, hi)
    u = rng.uniform(*system.inputs)
    d = rng.uniform(*system.disturbances)
    cells = system.cells or ({},)
    cell = cells[int(rng.integers(len(cells)))]
    params = {k: float(rng.uniform(a, b)) for k, (a, b) in cell.items()}
    return x, system.model.step(x, u, d, params)


def _corner_or_uniform(lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random corner of ``[lo, hi]`` (where enclosures are tight) or a uniform point."""
    if rng.random() < 0.5:
        return np.where(rng.random(lo.shape) < 0.5, lo, hi)
    return rng.uniform(lo, hi)


def _pre_image_samples(
    system: System, k: Zonotope, box: Box, rng: np.random.Generator, count: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """True pre-image points: ``(x, y)`` with ``y`` in ``K`` and ``x`` in ``box`` solving
    ``f(x, u, d, rho) = y`` (Newton on the model's own step, to 1e-13), for ``u``, ``d``,
    ``rho`` at corners of their boxes or uniform, ``y`` a random point of ``K``."""
    model, lo, hi = system.model, *box
    cells = system.cells or ({},)
    out = []
    for _ in range(count):
        u = _corner_or_uniform(*system.inputs, rng)
        d = _corner_or_uniform(*system.disturbances, rng)
        cell = cells[int(rng.integers(len(cells)))]
        params = {
            name: float(_corner_or_uniform(np.array(a), np.array(b), rng))
            for name, (a, b) in cell.items()
        }
        y = k.center + k.generators @ rng.uniform(-0.99, 0.99, k.n_generators)
        x = rng.uniform(lo, hi)
        for _ in range(30):
            residual = model.step(x, u, d, params) - y
            if np.max(np.abs(residual)) <= 1e-13 * (1 + np.max(np.abs(y))):
                break
            jacobian = model.jacobian_at(params, x[None, :], u[None, :], d)[0]
            x = x - np.linalg.solve(jacobian, residual)
        if np.all(x >= lo) and np.all(x <= hi):
            out.append((x, model.step(x, u, d, params)))
    return out


def _assert_contains_every_pre_image_sample(
    pre: Callable[[Zonotope], Zonotope | None],
    system: System,
    case: Case,
    rng: np.random.Generator,
    box: Box | None = None,
) -> None:
    """``x0`` and every true pre-image sample in ``box`` (default X) whose successor is
    certified inside ``K`` must not be certified outside ``pre(K)``: the operators claim
    ``Pre(K) ∩ box`` inside their result."""
    k, x0, y0 = case
    result = pre(k)
    assert result is not None
    assert point_membership(k, y0).status == "inside"
    assert point_membership(result, x0).status != "outside", (x0, y0)
    for x, y in _pre_image_samples(system, k, box or system.states, rng, SAMPLES):
        if point_membership(k, y).status == "inside":
            assert point_membership(result, x).status != "outside", (x, y)


@at_most(15)
@given(st.integers(0, 10**6), st.booleans(), st.sampled_from([0.05, 0.3]))
def test_lti_pre_image_contains_every_state_whose_successor_is_in_k(
    seed: int, disturbed: bool, size: float
) -> None:
    rng = np.random.default_rng(seed)
    system = _system(_lti_plant(seed, disturbed), True, rng)
    operator = backward_operator(system, SETTINGS)
    assert operator.lti is not None
    case = _target_around_an_image(system, rng, size)
    _assert_contains_every_pre_image_sample(operator.apply, system, case, rng)


@at_most(15)
@given(st.integers(0, 10**6), st.booleans(), st.sampled_from([0.02, 0.1, 0.3]))
def test_exogenous_cells_pre_image_contains_every_state_for_every_rho(
    seed: int, disturbed: bool, size: float
) -> None:
    rng = np.random.default_rng(seed)
    system = _system(PLANTS["exogenous_euler"], disturbed, rng)
    operator = backward_operator(system, SETTINGS)
    assert operator.lti is None and not system.model.state_dependent
    case = _target_around_an_image(system, rng, size)
    _assert_contains_every_pre_image_sample(operator.apply, system, case, rng)


QUASI_LPV = sorted(name for name, plant in PLANTS.items() if plant.model.state_dependent)


def _quasi_lpv_case(
    name: str, seed: int, disturbed: bool, size: float
) -> tuple[System, BackwardOperator, Case, np.random.Generator]:
    rng = np.random.default_rng(seed)
    system = _system(PLANTS[name], disturbed, rng)
    operator = backward_operator(system, SETTINGS)
    return system, operator, _target_around_an_image(system, rng, size), rng


def _box_around(system: System, x0: np.ndarray, fraction: float) -> Box:
    """The state box S of the quasi-LPV forms: around ``x0``, ``fraction`` of X wide, in X
    (small boxes make the enclosures tight, where a wrong one shows)."""
    lo, hi = system.states
    half = fraction * (hi - lo) / 2
    return np.maximum(x0 - half, lo), np.minimum(x0 + half, hi)


def _quasi_lpv_case_in_box(
    name: str, seed: int, disturbed: bool, size: float, fraction: float
) -> tuple[System, BackwardOperator, Case, np.random.Generator, Box]:
    """:func:`_quasi_lpv_case` with the state box S of :func:`_box_around` its point."""
    system, operator, case, rng = _quasi_lpv_case(name, seed, disturbed, size)
    return system, operator, case, rng, _box_around(system, case[1], fraction)


# a quasi-LPV plant, a seed, with or without disturbances, the goal's size, the box's fraction
QUASI_LPV_CASES = (
    st.sampled_from(QUASI_LPV),
    st.integers(0, 10**6),
    st.booleans(),
    st.sampled_from([0.02, 0.1, 0.3]),
    st.sampled_from([0.05, 0.3, 1.0]),
)


@at_most(15)
@given(*QUASI_LPV_CASES)
def test_quasi_lpv_interval_form_contains_every_pre_image_sample(
    name: str, seed: int, disturbed: bool, size: float, fraction: float
) -> None:
    system, operator, case, rng, box = _quasi_lpv_case_in_box(name, seed, disturbed, size, fraction)
    enclosures = system.model.backward_enclosures(box, list(system.cells) or None)
    u, d = system.input_zonotope(), system.disturbance_zonotope()
    _assert_contains_every_pre_image_sample(
        lambda target: operator._combine(enclosures, target, u, d), system, case, rng, box
    )


@at_most(20)
# a cell-dependent nominal step (the mean-value nominal must be hulled over the cells)
@example("state_and_parameter", 0, True, 0.02, 0.3)
@example("state_and_parameter", 6, False, 0.02, 0.3)
@given(*QUASI_LPV_CASES)
def test_quasi_lpv_mean_value_form_contains_every_pre_image_sample(
    name: str, seed: int, disturbed: bool, size: float, fraction: float
) -> None:
    system, operator, case, rng, box = _quasi_lpv_case_in_box(name, seed, disturbed, size, fraction)
    _assert_contains_every_pre_image_sample(
        lambda target: operator._mean_value(target, box), system, case, rng, box
    )


@at_most(10)
@example("state_and_parameter", 0, True, 0.02)
@given(
    st.sampled_from(QUASI_LPV),
    st.integers(0, 10**6),
    st.booleans(),
    st.sampled_from([0.02, 0.3]),
)
def test_contracted_quasi_lpv_operator_contains_every_pre_image_sample(
    name: str, seed: int, disturbed: bool, size: float
) -> None:
    system, operator, case, rng = _quasi_lpv_case(name, seed, disturbed, size)
    _assert_contains_every_pre_image_sample(operator.apply, system, case, rng)


@at_most(40)
@given(st.integers(1, 4), st.integers(1, 6), st.integers(0, 5), st.integers(0, 10**6))
def test_image_hulls_contain_every_image_of_a_member_matrix_and_point(
    n: int, count: int, extra: int, seed: int
) -> None:
    """``_image_hulls`` (the batched box hulls of ``[J_i]^-1 (K ⊕ -N_i) + x̄``) contain
    ``M (k - v) + x̄`` for sampled ``M`` in ``[J_i]^-1``, ``k`` in ``K``, ``v`` in ``N_i``,
    and equal the interval hulls of the zonotope operations they replace (Eq. (5) form).
    Fails with the radius term ``rad (|c| + |G| 1)`` dropped."""
    from ftceval.sets import IntervalMatrix
    from ftceval.viability.backward import _image_hulls, _Nominals

    rng = np.random.default_rng(seed)
    mid = rng.standard_normal((count, n, n))
    rad = 0.1 * rng.random((count, n, n))
    k = Zonotope(rng.standard_normal(n), rng.standard_normal((n, n + extra)))
    g = n + 2
    nominal = _Nominals(
        rng.standard_normal((count + 1, n)),
        rng.standard_normal((count + 1, n, g)),
        np.ones((count + 1, g), dtype=bool),
    )
    centre = rng.standard_normal(n)
    lo, hi = _image_hulls((mid - rad, mid + rad), k, nominal, centre)
    for i in range(count):
        image = IntervalMatrix(mid[i] - rad[i], mid[i] + rad[i]) @ (k + (-nominal.zonotope(i)))
        h_lo, h_hi = (image + centre).interval_hull()
        np.testing.assert_allclose(lo[i], h_lo, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(hi[i], h_hi, rtol=1e-12, atol=1e-12)
        for _ in range(10):
            member = mid[i] + rad[i] * rng.uniform(-1, 1, (n, n))
            point_k = k.center + k.generators @ rng.uniform(-1, 1, k.n_generators)
            point_v = nominal.centres[i] + nominal.generators[i] @ rng.uniform(-1, 1, g)
            y = member @ (point_k - point_v) + centre
            slack = 1e-9 * (1 + np.abs(y))
            assert np.all(lo[i] - slack <= y) and np.all(y <= hi[i] + slack)


@at_most(30)
@given(zonotopes(max_generators=5), st.integers(0, 10**6), st.sampled_from([0.3, 0.7, 1.0]))
def test_whole_or_box_contains_every_point_of_the_whole_set_in_the_box(
    whole: Zonotope, seed: int, fraction: float
) -> None:
    """:func:`_whole_or_box` of a set and a box around part of it contains every sampled
    point of the set that lies in the box (each candidate does)."""
    rng = np.random.default_rng(seed)
    lo, hi = whole.interval_hull()
    start = lo + rng.random(whole.dim) * (1 - fraction) * (hi - lo)
    lower, upper = start, start + fraction * (hi - lo)
    result = _whole_or_box(whole, lower, upper, np.ones(whole.dim))
    points = sample_points(whole, 200, seed)
    inside = points[np.all((points >= lower) & (points <= upper), axis=1)]
    for x in inside:
        assert point_membership(result, x).status != "outside", x
