"""Sweep benchmarks: the heater's severity bisection (sequential by nature) and a 9-value
severity x max_steps map with 1 and 2 processes."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.scenario import load_scenario
from ftceval.sweep import SeverityAxis, sweep_map, sweep_severity

Benchmark = tuple[str, Callable[[], Any], int]
ROOT = Path(__file__).resolve().parent.parent


def sweep_benchmarks() -> Iterator[Benchmark]:
    heater = load_scenario(ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml")
    axis = SeverityAxis("P-max-500", "P", "upper", 2000.0, 0.0)
    values = list(np.linspace(2000.0, 0.0, 9))
    yield "sweep/heater_bisection_25W", lambda: sweep_severity(heater, axis, 25.0), 1
    for jobs in (1, 2):
        yield (
            f"sweep/heater_map_9x20_jobs{jobs}",
            lambda jobs=jobs: sweep_map(heater, axis, values, list(range(1, 21)), jobs),
            1,
        )
