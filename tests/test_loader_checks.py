"""The loader's cross-field checks (:mod:`ftceval.scenario.checks`): a singular ``A`` is
accepted exactly where the constrained-zonotope step needs no inverse, and the ``sweep``
block's ``max_steps`` follows the limit in force."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.scenario import ScenarioError, load_text
from ftceval.scenario.checks import Collector, check_bounds
from ftceval.scenario.yaml_nodes import parse_yaml
from ftceval.viability import assess_scenario

from .shipped import DOUBLE_INTEGRATOR

SINGULAR = DOUBLE_INTEGRATOR.replace("A: [[1, 1], [0, 1]]", "A: [[1, 1], [0, 0]]")
CONSTRAINED = "specification: {max_steps: 8}\nanalysis: {sets: constrained}"


def _with(text: str, analysis: str) -> str:
    return text.replace("specification: {max_steps: 8}", analysis)


def test_a_singular_a_is_a_located_error_on_zonotopes() -> None:
    with pytest.raises(ScenarioError) as error:
        load_text(SINGULAR, "di.yaml")
    (problem,) = error.value.problems
    assert (problem.path, problem.position.line) == (("model", "A"), 9)
    assert "singular" in problem.message and "analysis.sets: constrained" in problem.message


def test_a_singular_a_is_accepted_and_assessed_on_constrained_zonotopes() -> None:
    result = assess_scenario(load_text(_with(SINGULAR, CONSTRAINED), "di.yaml"))
    cases = {c.case: c for c in result.cases}
    # x+ = (p + s + f/2, f): from p = 4 with |f| <= 1 the position moves at most 1.5 per
    # step after the first, so the target |p| <= 0.25 needs 4 steps; a witness shows 4
    assert (cases["healthy"].verdict, cases["healthy"].capture.lower) == ("tolerant", 4)
    assert cases["healthy"].capture.upper == 4
    # |f| <= 0.1: at most 0.15 per step, 25 steps at least (the scan cap is 24)
    assert cases["weak-actuator"].verdict == "not_tolerant"
    p, s, steps = 4.0, 0.0, 0
    while abs(p) > 0.25:  # the fastest descent, f = -0.1 throughout
        p, s, steps = p + s - 0.05, -0.1, steps + 1
    assert steps > 24


def test_a_singular_a_with_a_varying_parameter_stays_an_error() -> None:
    varying = SINGULAR.replace("A: [[1, 1], [0, 0]]", "A: [[1, 1], [0, rho]]").replace(
        "constraints:", "parameters: {rho: {range: [0, 1], points: 3}}\nconstraints:"
    )
    with pytest.raises(ScenarioError, match=r"model\.A: .*singular"):
        load_text(_with(varying, CONSTRAINED), "di.yaml")
    frozen = "specification: {max_steps: 8}\nanalysis: {sets: constrained, semantics: frozen}"
    assert load_text(_with(varying, frozen), "di.yaml").model.parameters


def test_sweep_max_steps_follows_the_limit_in_force() -> None:
    sweep = DOUBLE_INTEGRATOR.replace("resolution: 0.02}", "max_steps: [599, 600], points: 2}")
    with pytest.raises(ScenarioError, match=r"sweep\.max_steps: .*B <= 500 .*limits\.max_steps"):
        load_text(sweep, "di.yaml")
    raised = _with(sweep, "specification: {max_steps: 8}\nanalysis: {limits: {max_steps: 600}}")
    assert load_text(raised, "di.yaml").sweep is not None


def test_the_cross_field_checks_live_where_the_schema_says() -> None:
    """``schema.py`` names ``ftceval.scenario.checks`` as the home of the cross-field checks."""
    import ftceval.scenario.checks as checks
    import ftceval.scenario.schema as schema

    assert "ftceval.scenario.checks" in (schema.__doc__ or "")
    assert callable(checks.check_model_values) and np.isfinite(checks.MAX_MAGNITUDE)


@pytest.mark.parametrize(
    ("lower", "upper", "bad"),
    [([0.0, -1.0], [1.0, 1.0], []), ([2.0, -1.0], [1.0, 1.0], [0]), ([0.0, 3.0], [0.0, 1.0], [1])],
)
def test_check_bounds_locates_every_inverted_pair(
    lower: list[float], upper: list[float], bad: list[int]
) -> None:
    """``check_bounds``: a box where every lower bound is at most its upper bound (a point is
    allowed), otherwise one located error per inverted coordinate and no box."""
    document = parse_yaml("states: {lower: [0, 0], upper: [1, 1]}\n")
    collector = Collector("x.yaml", document)
    box = check_bounds(collector, ("states",), lower, upper, 2, "state")
    assert [p.path for p in collector.errors] == [("states", "lower", i) for i in bad]
    if bad:
        assert box is None
        assert all("exceeds upper bound" in p.message for p in collector.errors)
    else:
        assert box is not None
        assert np.array_equal(box.lower, lower) and np.array_equal(box.upper, upper)
