"""Tightness against ground truth: the pasteurization heater is two decoupled
first-order lags, so the minimum number of steps has a closed form per frozen F_h, and the
varying-F_h minimum follows from a 1-D recursion over the grid."""

from __future__ import annotations

from pathlib import Path

import pytest
from benchmarks.tightness import heater_coefficients, heater_truth

from ftceval.scenario import load_scenario
from ftceval.viability import assess_case

ROOT = Path(__file__).resolve().parent.parent
HEATER = ROOT / "scenarios" / "pasteurization"


def _closed_form(a: float, b: float, p_max: float, x0: float, low: float, cap: int) -> int | None:
    """min k with a^k x0 + b p_max (1 - a^k) / (1 - a) >= low (the upper end of the reachable
    interval; the lower end a^k x0 stays below the target)."""
    for k in range(cap + 1):
        if a**k * x0 + b * p_max * (1 - a**k) / (1 - a) >= low:
            return k
    return None


@pytest.mark.parametrize("fault", ["P-max-500", "P-max-1000"])
def test_frozen_bounds_equal_the_closed_form_at_every_grid_point(fault: str) -> None:
    path = HEATER / "heater-10steps-frozen.yaml"
    s = load_scenario(path)
    case = s.case(fault)
    result = assess_case(s, case)
    grid, a, b = heater_coefficients(path)
    p_max = float(case.inputs.upper[0])
    for point, f_h, ak, bk in zip(result.grid, grid, a, b, strict=True):
        assert point.values["F_h"] == pytest.approx(f_h)
        truth = _closed_form(ak, bk, p_max, 10.0, 19.9, 30)
        assert point.capture.upper == truth  # the LP witness is exact
        lower = point.capture.lower
        assert lower is None if truth is None else lower == truth  # and so is the lower bound


@pytest.mark.parametrize(("fault", "truth"), [("P-max-500", 16), ("P-max-1000", 6)])
def test_varying_lower_bound_brackets_the_grid_recursion(fault: str, truth: int) -> None:
    path = HEATER / "heater-10steps.yaml"
    s = load_scenario(path)
    case = s.case(fault)
    assert heater_truth(path, fault) == truth  # the best flow at every step
    result = assess_case(s, case)
    assert result.capture.lower is not None and result.capture.lower <= truth
    assert result.capture.upper == truth
    # measured: exact with cell_refinement 4 (the unrefined 20 ml/min cells gave 15 for P <= 500)
    assert result.capture.lower == truth
