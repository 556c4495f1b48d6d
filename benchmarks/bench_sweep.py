"""Sweep benchmarks: the heater's severity bisection (sequential by nature: each probe
depends on the last) and a 9-value severity x max_steps map on each execution backend:
this process, 2 local processes, and a 2-worker Dask LocalCluster on the loopback
interface (started in the untimed warm-up run, as an existing cluster would be; each timed
run connects a client). The Dask row is left out when distributed is not installed."""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Iterator
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.execution import Backend
from ftceval.scenario import load_scenario
from ftceval.sweep import SeverityAxis, sweep_map, sweep_severity

Benchmark = tuple[str, Callable[[], Any], int]
ROOT = Path(__file__).resolve().parent.parent


def sweep_benchmarks() -> Iterator[Benchmark]:
    heater = load_scenario(ROOT / "scenarios" / "pasteurization" / "heater-10steps.yaml")
    axis = SeverityAxis("P-max-500", "P", "upper", 2000.0, 0.0)
    values = list(np.linspace(2000.0, 0.0, 9))
    steps = list(range(1, 21))

    def heater_map(backend: Callable[[], Backend]) -> Callable[[], Any]:
        return lambda: sweep_map(heater, axis, values, steps, backend())

    yield "sweep/heater_bisection_25W", lambda: sweep_severity(heater, axis, 25.0), 1
    for jobs in (1, 2):
        yield f"sweep/heater_map_9x20_jobs{jobs}", heater_map(lambda jobs=jobs: Backend(jobs)), 1
    if find_spec("distributed") is None:
        return
    with contextlib.ExitStack() as stack:

        @functools.cache
        def scheduler() -> str:
            from distributed import LocalCluster

            cluster = LocalCluster(
                n_workers=2,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            return str(stack.enter_context(cluster).scheduler_address)

        yield "sweep/heater_map_9x20_dask2", heater_map(lambda: Backend(dask=scheduler())), 1
