"""The trajectory contractor of the forward prover (design §8): HC4 projections through the
model's step never remove an admissible input sequence (sampled trajectories of random
nonlinear systems with divisions, powers, min/max and exogenous parameters)."""

from __future__ import annotations

import ast
import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.model import LPVModel, compile_expression
from ftceval.viability import System
from ftceval.viability.prover_enclosure import TrajectoryContractor, _projectable

from .test_prover import _problem, lpv_plant


@st.composite
def rational_systems(draw: st.DrawFn) -> tuple[System, bool]:
    """Two states, one or two inputs, one disturbance; entries with quotients, squares,
    ``min``/``max``, ``sin``/``exp``, a definition ``q`` and an optional parameter ``rho``
    free per step."""
    c = [draw(st.floats(-0.5, 0.5)) for _ in range(7)]
    m = draw(st.integers(1, 2))
    with_rho = draw(st.booleans())
    names = {"x0", "x1", "q", "rho"} if with_rho else {"x0", "x1", "q"}
    rho = "rho" if with_rho else "0.3"

    def e(text: str) -> object:
        return compile_expression(text, names)

    a = (
        (e(f"1 + {c[0]}/(2 + x1**2)"), e(f"{c[1]}*sin(x0)")),
        (e(f"{c[2]}*max(x0, -0.5)"), e(f"1 - {c[3]}*{rho} + 0.1*q")),
    )
    b_rows = [[e(f"1 + {c[4]}*x1")], [e(f"{c[5]}*exp(-x0**2) + 0.5/(1 + min(x1**2, 4))")]]
    if m == 2:
        b_rows[0].append(e(f"{c[6]}*{rho} - 0.2"))
        b_rows[1].append(e("1 - 0.1*x0*x1"))
    bd = ((0.1,), (e("0.2 - 0.1*x1/(3 + x0**2)"),))
    definitions = (("q", compile_expression("x0 / (1 + x1**2)", {"x0", "x1"})),)
    model = lpv_plant(a, b_rows, bd, with_rho, definitions=definitions)
    return _problem(model, m, with_rho).system, with_rho


@settings(max_examples=40, deadline=None)
@given(
    rational_systems(),
    st.integers(1, 5),
    st.integers(0, 10**6),
    st.none() | st.floats(-0.2, 0.2),
)
def test_trajectory_contraction_keeps_every_sampled_admissible_sequence(
    drawn: tuple[System, bool], steps: int, seed: int, point: float | None
) -> None:
    """Constraint boxes hug one sampled trajectory (X_k = its state ± a small margin, the
    target ± 0.01 around its end), so the projections contract hard; that sequence (and the
    disturbances and parameters it met) must survive, inside the contracted box. With
    ``point``, D is that single value (the contractor holds it as a constant)."""
    system, with_rho = drawn
    if point is not None:
        system = dataclasses.replace(system, disturbances=(np.array([point]),) * 2)
    rng = np.random.default_rng(seed)
    m = system.model.n_inputs
    x0 = rng.uniform(-1, 1, 2)
    centre = rng.uniform(-0.5, 0.5, steps * m)
    radius = rng.uniform(0.0, 0.5, steps * m)
    lo, hi = centre - radius, centre + radius
    u = rng.uniform(lo, hi)
    path = [x0]
    for k in range(steps):
        d = rng.uniform(*system.disturbances)
        params = {"rho": float(rng.uniform(0.0, 1.0))} if with_rho else {}
        path.append(system.model.step(path[-1], u[k * m : (k + 1) * m], d, params))
    states = np.array(path[1:])
    if not np.all(np.abs(states) < 9):
        return
    margin = rng.uniform(0.0, 0.05, states.shape)
    margin[-1] = 0.01
    limits = (states - margin, states + margin)
    contractor = TrajectoryContractor.of(system)
    new_lo, new_hi, alive, (x_lo, x_hi) = contractor.contract(x0, lo[None, :], hi[None, :], limits)
    assert alive[0]
    assert np.all(new_lo[0] <= u) and np.all(u <= new_hi[0])
    assert np.all(x_lo[0] <= states) and np.all(states <= x_hi[0])  # the domains it proved
    assert np.all(lo <= new_lo[0]) and np.all(new_hi[0] <= hi)


def test_contraction_removes_a_box_that_cannot_reach_the_target() -> None:
    """``x+ = x + u`` with ``u`` in [0, 1] from 0: after two steps ``x <= 2``, so the target
    [2.5, 3] is out of reach: the box is empty after contraction, and for the target [1.5, 2]
    the first input is contracted to [0.5, 1]."""
    system = System(
        LPVModel.from_matrices(np.eye(1), np.eye(1)),
        (np.array([-10.0]), np.array([10.0])),
        (np.zeros(1), np.ones(1)),
        (np.zeros(0), np.zeros(0)),
    )
    contractor = TrajectoryContractor.of(system)
    lo, hi = np.zeros((1, 2)), np.ones((1, 2))
    far = (np.array([[-10.0], [2.5]]), np.array([[10.0], [3.0]]))
    assert not contractor.contract(np.zeros(1), lo, hi, far)[2][0]
    near = (np.array([[-10.0], [1.5]]), np.array([[10.0], [2.0]]))
    new_lo, new_hi, alive, _ = contractor.contract(np.zeros(1), lo, hi, near)
    assert alive[0]
    assert np.allclose(new_lo[0], [0.5, 0.5]) and np.allclose(new_hi[0], [1.0, 1.0])


def test_projections_stop_where_nothing_below_can_shrink() -> None:
    """``_projectable``: a projection goes through sums and products down to a variable
    with a domain, not into ``cos`` (not inverted) nor onto a name held constant."""
    tree = ast.parse("x + Ts*cos(h)*d + u*y", mode="eval").body
    marked = _projectable(tree, {"x", "u", "y", "h"})
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) in marked}
    assert names == {"x", "u", "y"}  # h only under cos, d and Ts constants
    assert id(tree) in marked
    assert _projectable(ast.parse("Ts*cos(h)", mode="eval").body, {"h"}) == set()
