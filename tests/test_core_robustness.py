"""Numerical robustness of the core, each finding against an independent truth:
LP time limits and row scaling, exactness of LTI models written with parameters, singular
A inside a parameter cell, intersections with ill-conditioned operands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import ftceval.sets.lp as lp
from ftceval.cli import app
from ftceval.model import Expression, LPVModel, compile_expression
from ftceval.model.lpv import ModelError, Parameter, prune_expression, scale_free_conditions
from ftceval.scenario import ScenarioError, load_scenario
from ftceval.sets import Zonotope, intersect, intersect_strip, point_membership
from ftceval.viability import System, assess_scenario
from ftceval.viability.evaluation import case_system
from ftceval.viability.witness import lti_impossible
from tests.strategies import lpv_model, zero_order_hold_model
from tests.test_viability import oracle_min_steps, reach_lp

DOUBLE_INTEGRATOR = (np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]))
X_BOX = (np.array([-10.0, -3.0]), np.array([10.0, 3.0]))
T_BOX = (np.array([-0.25, -0.25]), np.array([0.25, 0.25]))
NO_D = (np.zeros(0), np.zeros(0))


def scaled_double_integrator(
    scale: np.ndarray, force: float
) -> tuple[System, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The double integrator in the coordinates ``z = S x``: ``S A S^-1``, ``S B``."""
    a, b = DOUBLE_INTEGRATOR
    s = np.diag(scale)
    model = LPVModel.from_matrices(s @ a @ np.linalg.inv(s), s @ b)
    inputs = (np.array([-force]), np.array([force]))
    system = System(model, (scale * X_BOX[0], scale * X_BOX[1]), inputs, NO_D)
    return system, scale * np.array([4.0, 0.0]), (scale * T_BOX[0], scale * T_BOX[1])


# ------------------------------------------------------------------ LP limits and scaling
@pytest.mark.parametrize("force", [1.0, 0.1])
def test_farkas_exclusion_is_scale_invariant_and_matches_horizon_lp_truth(force: float) -> None:
    """States scaled by 1e5 and 1e-5: the Farkas test must rule out exactly the horizons
    that the well-scaled horizon LP (independent oracle) finds infeasible. Without row
    equilibration k = 3 (force 1) and k = 9 (force 0.1) were no longer proven."""
    a, b = DOUBLE_INTEGRATOR
    inputs = (np.array([-force]), np.array([force]))
    system, x0, target = scaled_double_integrator(np.array([1e5, 1e-5]), force)
    for k in range(13):
        feasible = reach_lp(a, b, np.array([4.0, 0.0]), X_BOX, inputs, T_BOX, k)
        assert lti_impossible(system, x0, k, target) is (not feasible), k


def test_timed_out_lp_is_no_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    """An LP stopped by its time limit gives no certificate: ``unknown``, never a proof."""
    system, x0, target = scaled_double_integrator(np.ones(2), 1.0)
    assert lti_impossible(system, x0, 3, target)  # proven with time to spare
    z = Zonotope(np.zeros(3), np.random.default_rng(0).standard_normal((3, 9)))
    assert point_membership(z, np.full(3, 0.1)).status == "inside"
    monkeypatch.setattr(lp, "LP_TIME_LIMIT", 0.0)
    assert not lti_impossible(system, x0, 3, target)
    assert point_membership(z, np.full(3, 0.1)).status == "unknown"


def test_solve_lp_strips_a_partial_solve() -> None:
    rng = np.random.default_rng(0)
    a_ub = rng.standard_normal((300, 200))
    result = lp.solve_lp(
        -np.ones(200), A_ub=a_ub, b_ub=rng.uniform(1, 2, 300), bounds=(-1, 1), time_limit=0.0
    )
    assert result.x is None and not result.success and "eqlin" not in result


def test_equilibrated_rows_have_unit_largest_entry() -> None:
    m = np.array([[1e5, -2e5], [0.0, 0.0], [3e-6, 1e-6]])
    scaled = m * lp.equilibrate_rows(m)[:, None]
    assert np.allclose(np.max(np.abs(scaled), axis=1), [1.0, 0.0, 1.0])


# ------------------------------------------------------------------ LTI written with rho
A3 = [[1.04, -0.093, 0.047], [0.152, 0.67, 0.051], [0.245, -0.06, 0.838]]
B3 = [[0.752], [0.253], [0.896]]
X3 = [3.35, 2.61, 3.08]


def lti_scenario(entry: str) -> str:
    """A 3-state LTI scenario (16-step truth) with every entry written as ``entry``."""

    def matrix(rows: list[list[float]]) -> str:
        return (
            "["
            + ", ".join("[" + ", ".join(f'"{entry.format(v)}"' for v in r) + "]" for r in rows)
            + "]"
        )

    return f"""name: lti-with-rho
model:
  time: discrete
  states: [{{name: x0}}, {{name: x1}}, {{name: x2}}]
  inputs: [{{name: u}}]
  A: {matrix(A3)}
  B: {matrix(B3)}
parameters: {{rho: {{range: [0, 1], points: 3}}}}
constraints:
  states: {{lower: [-10, -10, -10], upper: [10, 10, 10]}}
  inputs: {{lower: [-0.3], upper: [0.3]}}
target: {{center: [0, 0, 0], radius: 0.5}}
initial: {{point: {X3}}}
specification: {{max_steps: 20}}
"""


def test_lti_model_written_with_zero_rho_terms_gets_the_exact_capture_steps(
    tmp_path: Path,
) -> None:
    """``+ 0*rho`` in every entry made this LTI model go through the interval
    enclosures, [11, 16] instead of the exact [16, 16] (truth: the horizon-LP oracle)."""
    truth = oracle_min_steps(
        np.array(A3),
        np.array(B3),
        np.array(X3),
        (np.full(3, -10.0), np.full(3, 10.0)),
        (np.array([-0.3]), np.array([0.3])),
        (np.full(3, -0.5), np.full(3, 0.5)),
        30,
    )
    assert truth == 16
    path = tmp_path / "lti.yaml"
    path.write_text(lti_scenario("{} + 0*rho"))
    scenario = load_scenario(path)
    assert scenario.model.a.constant is not None and scenario.model.b.constant is not None
    assert scenario.model.scheduling_parameters == ()
    (case,) = assess_scenario(scenario).cases
    assert (case.capture.lower, case.capture.upper) == (truth, truth)
    assert case.verdict == "tolerant"


def test_a_parameter_that_really_enters_keeps_the_model_lpv(tmp_path: Path) -> None:
    path = tmp_path / "lpv.yaml"
    path.write_text(lti_scenario("{} + 0.001*rho"))
    scenario = load_scenario(path)
    assert scenario.model.scheduling_parameters == ("rho",)
    assert not case_system(scenario, scenario.cases[0], ((dict(rho=(0.0, 0.5))),)).is_lti


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1 + 0*rho", 1.0),
        ("0*rho", 0.0),
        ("rho*0 - 0*x**2 + 2", 2.0),
        ("(0*rho)**2 + 3*(0 - 0*sin(rho))", 0.0),
        ("0*exp(1000*rho) + 0.5", 0.5),
    ],
)
def test_identically_zero_terms_fold_to_the_number(text: str, expected: float) -> None:
    assert prune_expression(compile_expression(text, {"rho", "x"})) == expected


@pytest.mark.parametrize(
    ("text", "names"),
    [
        ("0/rho + 1", {"rho"}),  # undefined at rho = 0
        ("0*log(rho)", {"rho"}),
        ("0*sqrt(rho) + x", {"rho", "x"}),
        ("0*rho**-1", {"rho"}),
        ("0*rho + 2*x", {"x"}),
        ("rho - rho", {"rho"}),  # not recognised: kept, which is only slower
    ],
)
def test_terms_that_may_be_undefined_keep_their_names(text: str, names: set[str]) -> None:
    pruned = prune_expression(compile_expression(text, {"rho", "x"}))
    assert isinstance(pruned, Expression) and pruned.names == frozenset(names)


def test_zero_times_a_partial_definition_is_kept() -> None:
    """``0*k`` with ``k = 1/rho`` is undefined at rho = 0: not folded."""
    k = compile_expression("1/rho", {"rho"})
    entry = compile_expression("1 + 0*k", {"rho", "k"})
    assert isinstance(prune_expression(entry, frozenset({"k"})), Expression)
    assert prune_expression(entry) == 1.0
    model = lpv_model(
        ("x",),
        [["1 + 0*k"]],
        [[1.0]],
        parameters=(Parameter("rho", 0.0, 1.0),),
        definitions=(("k", k),),
    )
    assert model.a.constant is None


def test_pruned_entries_evaluate_as_the_original_where_it_is_defined() -> None:
    rng = np.random.default_rng(1)
    env = {"rho": rng.uniform(0.1, 2.0, 50), "x": rng.uniform(-3, 3, 50)}
    for text in ("2*x + 0*rho*x + rho", "sin(rho)*(0*x + 1) - 0*x**3", "0*x + x/rho"):
        original = compile_expression(text, {"rho", "x"})
        pruned = prune_expression(original)
        assert isinstance(pruned, Expression)
        assert np.array_equal(pruned.evaluate(env), original.evaluate(env))


# ------------------------------------------------------------------ singular A in a cell
def two_state_scenario(a: str, parameters: str = "", analysis: str = "", force: float = 1.0) -> str:
    return f"""name: probe
model:
  time: discrete
  states: [{{name: p}}, {{name: s}}]
  inputs: [{{name: f}}]
  A: {a}
  B: [[0.5], [1]]
{parameters}
constraints:
  states: {{lower: [-10, -3], upper: [10, 3]}}
  inputs: {{lower: [-{force}], upper: [{force}]}}
target: {{center: [0, 0], radius: 0.25}}
initial: {{point: [4, 0]}}
specification: {{max_steps: 8}}
{analysis}
"""


@pytest.mark.parametrize(
    ("a", "parameters", "message"),
    [
        # det A = rho: singular at rho = 0, a sub-cell corner but no grid point
        ('[["rho", 1], [0, 1]]', "parameters: {rho: {range: [-1, 1], points: 2}}", "at rho=0 "),
        # det A = rho - 0.3: singular inside a piece of the cell, at no sample
        (
            '[["rho - 0.3", 1], [0, 1]]',
            "parameters: {rho: {range: [0, 1], points: 2}}",
            r"A may be singular or ill-conditioned for rho in \[0.296875, 0.300781\]",
        ),
        # cond A = 1e10 at rho = 0.5 only, between grid points -1, 0, 1
        (
            '[["(rho - 0.5)**2 + 1e-10", 1], [0, 1]]',
            "parameters: {rho: {range: [-1, 1], points: 3}}",
            r"condition number 1e\+10 > 1e\+08\) at rho=0.5 \(grid cell rho in \[0, 1\]\)",
        ),
        # the ill-conditioned LTI A (condition number ~1e9)
        ("[[1, 1], [0, 1.0e-9]]", "", "at constant A"),
    ],
)
def test_singular_or_ill_conditioned_a_anywhere_in_a_cell_is_a_located_error(
    tmp_path: Path, a: str, parameters: str, message: str
) -> None:
    """These loaded as valid (grid points only) and then crashed with
    ``LinAlgError: Singular matrix``. Truth: det A and cond A in closed form."""
    path = tmp_path / "probe.yaml"
    path.write_text(two_state_scenario(a, parameters))
    with pytest.raises(ScenarioError, match=message) as raised:
        load_scenario(path)
    assert f"{path}:6:6: model.A: A " in str(raised.value)


def test_check_no_longer_calls_a_file_with_a_singular_cell_valid(tmp_path: Path) -> None:
    path = tmp_path / "corner.yaml"
    path.write_text(
        two_state_scenario('[["rho", 1], [0, 1]]', "parameters: {rho: {range: [-1, 1], points: 2}}")
    )
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2
    assert "corner.yaml:6:6: model.A: A is singular or ill-conditioned" in result.output
    assert "Traceback" not in result.output


def test_a_rescaling_of_the_states_is_not_refused(tmp_path: Path) -> None:
    """cond(A) = 1e10 for the double integrator with p in 1e-5 m, but the balanced
    condition number is ~2.6: a change of units, not an ill-posed model."""
    path = tmp_path / "scaled.yaml"
    path.write_text(two_state_scenario("[[1, 100000], [0, 1]]"))
    assert load_scenario(path).model.a.constant is not None


def test_regular_cells_pass_and_keep_guaranteed_enclosures(tmp_path: Path) -> None:
    """det A = 1 + rho^2 > 0: accepted, enclosures guaranteed by interval evaluation."""
    path = tmp_path / "regular.yaml"
    path.write_text(
        two_state_scenario(
            '[["1 + rho**2", "rho"], [0, 1]]', "parameters: {rho: {range: [-1, 1], points: 3}}"
        )
    )
    model = load_scenario(path).model
    assert all(e.guaranteed for e in model.backward_enclosures(None, model.parameter_cells(4)))


def test_sampled_enclosure_names_the_singular_sample_instead_of_crashing() -> None:
    """Quasi-LPV ``A = [[x, 0], [0, 1]]`` over the state box [-1, 1]^2: the interval inverse
    fails, the sampled fallback meets ``x = 0`` (the box centre). Before: LinAlgError."""
    model = lpv_model(("x", "y"), [["x", 0.0], [0.0, 1.0]], [[0.0], [1.0]])
    box = (np.full(2, -1.0), np.full(2, 1.0))
    with pytest.raises(ModelError, match=r"at x=0, y=0"):
        model.backward_enclosures(box)


def test_sampled_enclosures_say_they_are_not_guaranteed() -> None:
    """Zero-order hold has no interval form: samples only, ``guaranteed=False``."""
    model = zero_order_hold_model()
    model.check_invertible()
    assert not any(e.guaranteed for e in model.backward_enclosures())


def test_nan_matrices_have_infinite_condition_not_a_linalg_error() -> None:
    stack = np.array([[[np.nan, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]]])
    assert list(scale_free_conditions(stack)) == [np.inf, 1.0]


# ------------------------------------------------------------------ ill-conditioned intersections
def test_end_only_basins_with_an_ill_conditioned_a_stay_finite_and_sound(tmp_path: Path) -> None:
    """``basin: end_only`` with cond A = 5e7 overflowed ``P = G G'`` in the
    intersection ("zonotope center must be finite"). Truth: the horizon-LP oracle finds
    no k <= 40 (|p| falls by at most 0.015 per step from 4 to 0.25)."""
    path = tmp_path / "end-only.yaml"
    path.write_text(
        two_state_scenario(
            "[[1, 1], [0, 2.0e-8]]",
            analysis="analysis: {basin: end_only, max_capture_steps: 40}",
            force=0.01,
        )
    )
    truth = oracle_min_steps(
        np.array([[1.0, 1.0], [0.0, 2e-8]]),
        np.array([[0.5], [1.0]]),
        np.array([4.0, 0.0]),
        X_BOX,
        (np.array([-0.01]), np.array([0.01])),
        T_BOX,
        40,
    )
    assert truth is None
    with np.errstate(over="ignore"):
        (case,) = assess_scenario(load_scenario(path)).cases
    assert case.verdict == "not_tolerant" and case.capture.lower is None


def test_intersection_of_huge_and_small_zonotopes_contains_the_intersection() -> None:
    """Generators of 1e200 overflow ``G G'``; the candidate must contain the true
    intersection (here the small box, inside the huge one), never be NaN."""
    huge = Zonotope(np.zeros(2), np.array([[1e200, 1e199], [0.0, 1e200]]))
    small = Zonotope.from_bounds(np.array([-1.0, -2.0]), np.array([1.0, 2.0]))
    for result in (intersect(huge, small), intersect(small, huge)):
        assert np.all(np.isfinite(result.generators))
        assert result.contains(small).status == "contained"
    strip = intersect_strip(huge, np.array([1.0, 0.0]), 0.0, 1.0)
    assert np.all(np.isfinite(strip.generators)) and np.all(np.isfinite(strip.center))
