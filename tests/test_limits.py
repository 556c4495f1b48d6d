"""Budgets a file can raise (``analysis.limits``) under hard ceilings, and the cap on their
product, the estimated work (ftceval.scenario.limits)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.scenario import ScenarioError, ScenarioSpec, load_scenario, load_text
from ftceval.scenario.limits import LIMITS, LimitsSpec, work

from .shipped import DOUBLE_INTEGRATOR

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "scenarios").rglob("*.yaml"))
MALFORMED = ROOT / "tests" / "malformed"
DOUBLE = DOUBLE_INTEGRATOR
runner = CliRunner()


def _messages(text: str) -> list[str]:
    with pytest.raises(ScenarioError) as error:
        load_text(text, "f.yaml")
    return [str(p) for p in error.value.problems]


def test_every_default_is_below_its_ceiling_and_the_schema_bounds_are_the_ceilings() -> None:
    for limit in LIMITS.values():
        assert 1 <= limit.default <= limit.ceiling, limit
    fields = ScenarioSpec.model_json_schema()["$defs"]
    assert fields["SpecificationSpec"]["properties"]["max_steps"]["maximum"] == (
        LIMITS["max_steps"].ceiling
    )
    assert set(LimitsSpec.model_fields) == set(LIMITS)


def test_a_size_beyond_its_default_names_the_limit_and_raising_it_accepts_the_file() -> None:
    text = DOUBLE.replace("specification: {max_steps: 8}", "specification: {max_steps: 600}")
    (message,) = _messages(text)
    assert "specification.max_steps: 600 is beyond the limit of 500" in message
    assert "raise it with analysis.limits.max_steps" in message
    raised = text + "analysis: {limits: {max_steps: 600, work: 100000000}}\n"
    assert load_text(raised, "f.yaml").max_steps == 600


def test_a_raised_limit_is_itself_capped_by_its_hard_ceiling() -> None:
    text = DOUBLE + "analysis: {limits: {grid_points: 1000000000}}\n"
    (message,) = _messages(text)
    assert "analysis.limits.grid_points: 1000000000 is beyond the hard limit of 1000000" in (
        message
    )


def test_factors_within_their_limits_but_a_product_beyond_the_work_limit_are_refused() -> None:
    text = (MALFORMED / "limit-work-product.yaml").read_text()
    (message,) = _messages(text)
    assert "estimated work 5.85e+08" in message and "analysis.limits.work" in message
    spec = ScenarioSpec.model_validate(yaml.safe_load(text))
    factors = work(spec, state_dependent=False)
    limits = spec.analysis.limits
    assert factors.systems <= limits.of("cells") and factors.grid_points <= limits.of("points")
    raised = text.replace("witness_starts: 64}", "witness_starts: 64, limits: {work: 10**9}}")
    assert load_text(raised.replace("10**9", "1000000000"), "f.yaml").name == "work-product"


def test_the_shipped_scenarios_are_far_within_the_default_work() -> None:
    for path in SHIPPED:
        spec = ScenarioSpec.model_validate(yaml.safe_load(path.read_text()))
        estimate = work(spec, load_scenario(path).model.state_dependent, sweep=True)
        assert estimate.total * 1.5 < LIMITS["work"].default, (path, str(estimate))


def test_a_file_that_ran_for_minutes_in_the_loader_is_refused_at_once() -> None:
    began = time.perf_counter()
    result = runner.invoke(app, ["check", str(MALFORMED / "work-23-states-9801-cells.yaml")])
    assert result.exit_code == 2 and "estimated work" in result.output
    assert time.perf_counter() - began < 60  # took minutes before the work cap


def test_enclosure_cells_count_grid_cells_times_refinement() -> None:
    from ftceval.scenario.limits import enclosure_cells

    assert enclosure_cells([26], 4) == 25 * 4
    assert enclosure_cells([3, 5], 2) == (2 * 2) * (4 * 2)
    assert enclosure_cells([1, 5], 3) == 1 * 12  # a one-point parameter: one degenerate cell
