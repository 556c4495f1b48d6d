"""Loading ``model.dynamics`` and ``model.operating_point``: every mistake gets its located
message (``file:line:column: field.path: message``) and exit code 2 from ``ftceval check``;
valid files give the model and the translated (deviation-variable) boxes of design §9."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.model import DynamicsModel, LPVModel
from ftceval.scenario import load_text

runner = CliRunner()

MODEL = """\
model:
  time: continuous
  discretization: euler
  sample_time: 0.1
  states: [x, v]
  inputs: [F]
  constants: {k: 2.0}
  dynamics:
    x: "v"
    v: "-k*sin(x) - 0.1*v + F"
"""
REST = """\
constraints:
  states: {lower: [-2, -3], upper: [2, 3]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - {name: weak, strategy: effectiveness, effectiveness: {F: 0.5}}
  - {name: stuck, strategy: accommodation, inputs: {F: [0.2, 0.2]}}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 30}
"""


def scenario_text(model: str = MODEL, rest: str = REST) -> str:
    return "name: t\n" + model + rest


def check(tmp_path: Path, text: str) -> tuple[int, str]:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    result = runner.invoke(app, ["check", str(path)])
    assert "Traceback" not in result.output
    return result.exit_code, result.output.replace(str(path), "FILE")


# every mistake: an edit of the valid MODEL ...
EDITED = {
    "both_forms": MODEL + "  A: [[1, 0], [0, 1]]\n  B: [[0], [1]]\n",
    "neither_form": MODEL.split("  dynamics:")[0],
    "a_without_b": MODEL.split("  dynamics:")[0] + "  A: [[1, 0], [0, 1]]\n",
    "missing_row": MODEL.replace('    v: "-k*sin(x) - 0.1*v + F"\n', ""),
    "unknown_state": MODEL + '    w: "x"\n',
    "unknown_name": MODEL.replace("-k*sin(x)", "-q*sin(x)"),
    "zoh": MODEL.replace("discretization: euler", "discretization: zoh"),
    "euler_in_discrete": MODEL.replace("time: continuous", "time: discrete"),
    "operating_point_length": MODEL + "  operating_point: {states: [0], inputs: [0]}\n",
    "operating_point_nan": MODEL + "  operating_point: {states: [0, .nan], inputs: [0]}\n",
    "nan_on_the_box": MODEL.replace('"v"', '"sqrt(x - 1)"'),
    "not_a_string": MODEL.replace('"v"', "[1, 2]"),
}
# ... and where the loader must point (line:column in the file) with what message
LOCATED = """
both_forms              9:3   give either dynamics or the matrices A/B/Bd, not both (found A, B)
neither_form            3:3   give the plant: dynamics (one expression per state), or A and B
a_without_b             3:3   B is missing: A and B go together
missing_row             10:5  no expression for state(s) v: give one per state
unknown_state           12:5  unknown state 'w' (states: x, v)
unknown_name            11:8  bad expression '-q*sin(x) - 0.1*v + F': unknown name 'q'
zoh                     4:19  zero-order hold is not available for dynamics
euler_in_discrete       4:19  discretization applies to continuous time only
operating_point_length  12:29 operating point state must have 2 entries (one per state), got 1
operating_point_nan     12:33 Input should be a finite number
nan_on_the_box          10:8  evaluates to nan
not_a_string            10:8  Input should be a valid string
"""
MISTAKES = {
    name: (EDITED[name], position, message)
    for name, position, message in (line.split(maxsplit=2) for line in LOCATED.strip().splitlines())
}
assert MISTAKES.keys() == EDITED.keys(), "a row in each table"


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_every_dynamics_mistake_is_located_and_exits_2(tmp_path: Path, name: str) -> None:
    model, position, message = MISTAKES[name]
    code, output = check(tmp_path, scenario_text(model))
    assert code == 2, output
    assert any(
        line.startswith(f"FILE:{position}:") and message in line for line in output.splitlines()
    ), output


def test_the_valid_dynamics_file_loads_as_a_dynamics_model(tmp_path: Path) -> None:
    code, output = check(tmp_path, scenario_text())
    assert code == 0, output
    scenario = load_text(scenario_text())
    model = scenario.model
    assert isinstance(model, DynamicsModel)
    assert model.description_of_map.startswith("x' = f(x, u, d) as written in model.dynamics")
    x, u = np.array([0.3, -0.2]), np.array([0.5])
    expected = x + 0.1 * np.array([x[1], -2.0 * np.sin(x[0]) - 0.1 * x[1] + u[0]])
    np.testing.assert_allclose(model.step(x, u, np.zeros(0)), expected, rtol=1e-15)


def test_definitions_of_a_dynamics_model_may_read_inputs() -> None:
    model = MODEL.replace("  dynamics:", '  definitions: {push: "2*F"}\n  dynamics:').replace(
        "+ F", "+ push/2"
    )
    scenario = load_text(scenario_text(model))
    assert isinstance(scenario.model, DynamicsModel)


def test_a_linear_dynamics_file_becomes_an_lti_model_and_says_so() -> None:
    linear = MODEL.replace("-k*sin(x)", "-k*x")
    model = load_text(scenario_text(linear)).model
    assert isinstance(model, LPVModel) and not model.state_dependent
    assert "exactly linear" in model.description_of_map
    np.testing.assert_allclose(model.a.constant, [[1, 0.1], [-0.2, 0.99]], atol=1e-15)


def test_the_operating_point_translates_bounds_targets_and_faults() -> None:
    """Design §9: absolute bounds minus the operating point; loss of effectiveness acts on
    ``u0 + du``: effective ``du`` in ``eta U - u0``, offset ``(eta - 1) u0``; a stuck input
    at an absolute value is that value minus ``u0``."""
    model = MODEL + "  operating_point: {states: [0.5, 0.0], inputs: [0.25]}\n"
    rest = REST.replace("lower: [-1], upper: [1]", "lower: [0], upper: [1]").replace(
        "{point: [0.5, 0]}", "{point: [0.6, 0]}"
    )
    rest = rest.replace("{center: [0, 0], radius: 0.1}", "{center: [0.5, 0], radius: 0.1}")
    scenario = load_text(scenario_text(model, rest))
    np.testing.assert_allclose(scenario.states.lower, [-2.5, -3])
    np.testing.assert_allclose(scenario.inputs.lower, [-0.25])
    np.testing.assert_allclose(scenario.inputs.upper, [0.75])
    np.testing.assert_allclose(scenario.target.center, [0, 0])
    np.testing.assert_allclose(scenario.initial.center, [0.1, 0])
    weak, stuck = scenario.case("weak"), scenario.case("stuck")
    np.testing.assert_allclose([weak.inputs.lower[0], weak.inputs.upper[0]], [-0.25, 0.25])
    np.testing.assert_allclose(weak.input_offset, [-0.125])
    np.testing.assert_allclose([stuck.inputs.lower[0], stuck.inputs.upper[0]], [-0.05, -0.05])
    assert "deviation variables around the operating point" in scenario.model.description_of_map


def test_shipped_dynamics_scenarios_check_clean(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[1] / "scenarios"
    for path in (root / "cstr" / "coolant-faults.yaml", root / "pendulum" / "motor-faults.yaml"):
        result = runner.invoke(app, ["check", "--strict", str(path)])
        assert result.exit_code == 0, result.output
