"""Safe expressions, interval enclosures, discretisation and the paper's plants."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftceval.model import ExpressionError, Interval, compile_expression
from ftceval.scenario import load_scenario, load_text

from .strategies import plane_boxes, plane_samples

ROOT = Path(__file__).resolve().parent.parent

ESCAPES = [
    "__import__('os').system('true')",
    "().__class__.__bases__[0].__subclasses__()",
    "open('/etc/passwd')",
    "lambda: 1",
    "9**9**9",
    "x**x",
    "[c for c in ()]",
    "globals()",
    "sin(x=1)",
    "sin(*[1])",
    "'a' * 3",
    "x if x else 1",
    "x.real",
    "x[0]",
    "True + 1",
    "1e999",
    "(yield)",
    "f'{x}'",
    "x == 1",
    "x and 1",
]


@pytest.mark.parametrize("text", ESCAPES)
def test_evaluator_rejects_escape_attempts_without_executing(
    text: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    import builtins

    def refuse(*_: object) -> None:
        raise AssertionError("builtin was called")

    monkeypatch.setattr(builtins, "open", refuse, raising=True)
    monkeypatch.setattr(builtins, "eval", refuse, raising=True)
    monkeypatch.setattr(builtins, "exec", refuse, raising=True)
    with pytest.raises(ExpressionError):
        compile_expression(text, {"x"})


def test_evaluator_accepts_the_documented_language() -> None:
    e = compile_expression(
        "-Ts*cos(th)**2 + sqrt(abs(x))/exp(0) - log(e) + max(x, pi) * min(1, 2)", {"Ts", "th", "x"}
    )
    assert e.names == {"Ts", "th", "x"}
    value = e.evaluate({"Ts": 0.1, "th": 0.0, "x": 4.0})
    assert value == pytest.approx(-0.1 + 2.0 - 1.0 + 4.0)
    grid = e.evaluate({"Ts": 0.1, "th": np.zeros(3), "x": np.array([1.0, 4.0, 9.0])})
    assert grid.shape == (3,)


@given(
    st.sampled_from(
        [
            "x*y - y**2",
            "sin(x) + cos(y)",
            "x/(y + 4)",
            "exp(x) - y**3",
            "tan(x/3)",
            "min(x, y) * max(x, -y)",
            "sqrt(y + 3) * abs(x)",
            "log(x + 5) / (y**2 + 1)",
        ]
    ),
    plane_boxes(),
    st.integers(0, 10**6),
)
def test_interval_enclosure_contains_dense_samples(
    text: str, box: dict[str, tuple[float, float]], seed: int
) -> None:
    e = compile_expression(text, {"x", "y"})
    enclosure = e.enclose({name: Interval(*bounds) for name, bounds in box.items()})
    values = e.evaluate(plane_samples(box, 200, seed))
    assert np.all(values >= enclosure.lo) and np.all(values <= enclosure.hi)


def test_pasteurization_coefficients_match_the_paper_by_hand() -> None:
    s = load_scenario(ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml")
    by_hand = {  # the paper's polynomials evaluated by hand
        100.0: {"z_p": 2030.8915, "k_p": 0.07328536, "k_d": 0.5377155},
        600.0: {"z_p": 548.5353, "k_p": 0.01881856, "k_d": 0.884868},
    }
    for f_h, coefficients in by_hand.items():
        a, b, bd = s.model.discrete_matrices({"F_h": f_h})
        z_p, k_p, k_d = coefficients["z_p"], coefficients["k_p"], coefficients["k_d"]
        assert a[0, 0, 0] == pytest.approx(1 - 60 / z_p, rel=1e-6)
        assert b[0, 0, 0] == pytest.approx(60 * k_p / z_p, rel=1e-5)
        assert bd[0, 1, 0] == pytest.approx(60 * k_d / z_p, rel=1e-5)
        assert a[0, 0, 1] == 0 and b[0, 1, 0] == 0


ZOH_SCENARIO = """
name: lag
model:
  time: continuous
  discretization: {method}
  sample_time: 0.5
  states: [x]
  inputs: [u]
  constants: {{tau: 2.0}}
  A: [["-1/tau"]]
  B: [["1/tau"]]
constraints: {{states: {{lower: [-1], upper: [1]}}, inputs: {{lower: [-1], upper: [1]}}}}
target: {{point: [0]}}
initial: {{point: [0]}}
specification: {{max_steps: 1}}
"""


def test_discretisation_matches_closed_forms() -> None:
    zoh = load_text(ZOH_SCENARIO.format(method="zoh")).model
    a, b, _ = zoh.discrete_matrices({})
    assert a[0, 0, 0] == pytest.approx(np.exp(-0.25))
    assert b[0, 0, 0] == pytest.approx(1 - np.exp(-0.25))
    euler = load_text(ZOH_SCENARIO.format(method="euler")).model
    a, b, _ = euler.discrete_matrices({})
    assert a[0, 0, 0] == pytest.approx(1 - 0.25)
    assert b[0, 0, 0] == pytest.approx(0.25)


def test_backward_enclosures_contain_every_sampled_matrix() -> None:
    s = load_scenario(ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml")
    cells = s.model.backward_enclosures()
    assert len(cells) == 25 and all(c.guaranteed for c in cells)
    for cell in cells:
        lo, hi = cell.cell["F_h"]
        f = np.linspace(lo, hi, 9)
        a, b, bd = s.model.discrete_matrices({"F_h": f}, None, 9)
        a_inv = np.linalg.inv(a)
        for k in range(9):
            assert cell.a_inv.contains_matrix(a_inv[k])
            assert cell.neg_a_inv_b.contains_matrix(-a_inv[k] @ b[k])
            assert cell.neg_a_inv_bd.contains_matrix(-a_inv[k] @ bd[k])


def test_robot_is_quasi_lpv_and_its_step_is_the_nonlinear_plant() -> None:
    s = load_scenario(ROOT / "scenarios" / "robot" / "omega-faults.yaml")
    m = s.model
    assert m.state_dependent and set(m.scheduling_states) == {"ex", "ey", "eth"}
    x, u, d = np.array([0.5, -0.2, 0.3]), np.array([1.0, 0.5]), np.array([1.0, 0.1])
    ts = 0.1
    expected = np.array(
        [
            x[0] + ts * (u[1] * x[1] + d[0] * np.cos(x[2]) - u[0]),
            x[1] + ts * (-u[1] * x[0] + d[0] * np.sin(x[2])),
            x[2] + ts * (d[1] - u[1]),  # e_theta = theta_r - theta, Eq. (22)
        ]
    )
    np.testing.assert_allclose(m.step(x, u, d), expected)
    box = (np.array([0.4, -0.3, 0.2]), np.array([0.6, -0.1, 0.4]))
    (cell,) = m.backward_enclosures(box)
    assert cell.guaranteed
    rng = np.random.default_rng(1)
    for _ in range(50):
        xs = rng.uniform(*box)
        a, b, bd = m.discrete_matrices({}, xs[None, :])
        assert cell.neg_a_inv_b.contains_matrix(-np.linalg.inv(a[0]) @ b[0])
        assert cell.neg_a_inv_bd.contains_matrix(-np.linalg.inv(a[0]) @ bd[0])
