"""Viability benchmarks: varying-mode basins, frozen exact capture steps, scaling, and the
assessment of the shipped nonlinear scenarios."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ftceval.model import LPVModel, MatrixFunction, Parameter, compile_expression
from ftceval.scenario import load_scenario
from ftceval.sets import Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    assess_scenario,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
    shortest_witness,
)
from ftceval.viability.witness import lti_impossible

Benchmark = tuple[str, Callable[[], Any], int]
ROOT = Path(__file__).resolve().parent.parent


def _lpv_system(n: int, m: int, seed: int) -> System:
    """A(rho) = A0 + rho A1, B(rho) = B0 + rho B1, rho in [0, 1] on a 3-point grid."""
    rng = np.random.default_rng(seed)
    a0 = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    a1 = 0.01 * rng.standard_normal((n, n))
    b0 = 0.05 * rng.standard_normal((n, m))  # weak inputs: basins grow over many steps
    b1 = 0.005 * rng.standard_normal((n, m))

    def entries(base: np.ndarray, slope: np.ndarray) -> MatrixFunction:
        return MatrixFunction(
            tuple(
                tuple(
                    compile_expression(f"{float(x)!r} + {float(y)!r}*rho", {"rho"})
                    for x, y in zip(r, s, strict=True)
                )
                for r, s in zip(base, slope, strict=True)
            )
        )

    model = LPVModel(
        states=tuple(f"x{i}" for i in range(n)),
        inputs=tuple(f"u{i}" for i in range(m)),
        disturbances=(),
        a=entries(a0, a1),
        b=entries(b0, b1),
        bd=MatrixFunction(tuple(() for _ in range(n))),
        parameters=(Parameter("rho", 0.0, 1.0, 3),),
    )
    return System(
        model,
        (-10 * np.ones(n), 10 * np.ones(n)),
        (-np.ones(m), np.ones(m)),
        (np.zeros(0), np.zeros(0)),
        tuple(model.parameter_cells()),
    )


def _lti_system(n: int, seed: int) -> System:
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    b = rng.standard_normal((n, max(1, n // 2)))  # reachable: 9 steps from x0 = 1.5 (n = 16)
    model = LPVModel.from_matrices(a, b)
    m = b.shape[1]
    return System(
        model,
        (-10 * np.ones(n), 10 * np.ones(n)),
        (-np.ones(m), np.ones(m)),
        (np.zeros(0), np.zeros(0)),
    )


def varying_basins(system: System, steps: int, order: float = 20) -> Callable[[], Any]:
    settings = ViabilitySettings(order=order, max_capture_steps=steps)
    operator = backward_operator(system, settings)  # enclosures are computed once
    n = system.model.n_states
    target = Zonotope.from_bounds(-0.1 * np.ones(n), 0.1 * np.ones(n))
    probe = np.full(n, 0.05)

    def run() -> Any:
        # every basin, each followed by a certified membership test
        statuses = []
        for basin in iter_capture_basins(operator, target, system.state_zonotope(), steps):
            statuses.append(None if basin is None else basin.membership(probe).status)
        return statuses

    return run


def frozen_capture_steps(system: System, steps: int) -> Callable[[], Any]:
    settings = ViabilitySettings(max_capture_steps=steps)
    n = system.model.n_states
    target_box = (-0.5 * np.ones(n), 0.5 * np.ones(n))
    target = Zonotope.from_bounds(*target_box)
    x0 = Zonotope.point(np.full(n, 1.5))

    def run() -> Any:
        operator = backward_operator(system, settings)
        basins = iter_capture_basins(operator, target, system.state_zonotope(), steps)
        lower = capture_lower_bound(
            basins, x0, lambda k: lti_impossible(system, x0.center, k, target_box)
        )
        if lower.value is None:
            return lower
        witness = shortest_witness([system], x0, target_box, lower.value, steps, 1e-6)
        assert witness is not None and witness.steps == lower.value == 9  # exact
        return witness

    return run


def shipped_assessment(path: Path) -> Callable[[], Any]:
    """The assessment of a shipped scenario, loading included (the ``ftceval assess FILE``
    work without the process start): the nonlinear ones time the witness rollouts (compiled
    step programs) and the lifted-graph backward steps."""

    def run() -> Any:
        return assess_scenario(load_scenario(path))

    return run


def viability_benchmarks() -> Iterator[Benchmark]:
    for name in ("robot/omega-faults", "cstr/coolant-faults", "pendulum/motor-faults"):
        yield (
            f"viability/shipped_assessment/{name.split('/')[0]}",
            shipped_assessment(ROOT / "scenarios" / f"{name}.yaml"),
            1,
        )
    yield (
        "viability/varying_basin/n20_m10_steps50_order20",
        varying_basins(_lpv_system(20, 10, 1), 50),
        3,
    )
    yield (
        "viability/frozen_capture_steps/n16_steps30",
        frozen_capture_steps(_lti_system(16, 2), 30),
        5,
    )
    for n in (2, 5, 10, 20, 50):
        yield (
            f"viability/varying_basin_scaling/n{n:02d}_steps10",
            varying_basins(_lpv_system(n, max(1, n // 2), 3), 10),
            3,
        )
    for steps in (10, 50, 100):
        yield (
            f"viability/varying_basin_scaling/n05_steps{steps:03d}",
            varying_basins(_lpv_system(5, 2, 4), steps),
            3,
        )


SHIPPED = tuple(sorted((ROOT / "scenarios").glob("*/*.yaml")))


def _kernel_summary(case: Any, states: tuple[np.ndarray, np.ndarray]) -> str:
    """``iterations/stop``, with ``<X`` when the kernel is certified to be strictly smaller
    than X: its upper support bound in some sign direction (``d`` in {-1, 0, 1}^n) is below
    X's by more than 1e-6 of ``|d|'`` times X's widths."""
    kernel = case.kernel
    if kernel.empty:
        return f"{kernel.iterations}/empty"
    viable, widths = kernel.viable, states[1] - states[0]
    inside = False
    for d in itertools.product((-1.0, 0.0, 1.0), repeat=widths.size):
        direction = np.array(d)
        if not np.any(direction):
            continue
        bound = viable.support(direction)
        upper = bound if isinstance(bound, float) else bound.upper
        box = float(np.maximum(direction * states[0], direction * states[1]).sum())
        if upper < box - 1e-6 * float(np.abs(direction) @ widths):
            inside = True
            break
    return f"{kernel.iterations}/{kernel.stop}{' <X' if inside else ''}"


def representation_rows(repeats: int = 3) -> Iterator[str]:
    """Every shipped scenario assessed with ``sets: zonotope`` and ``sets: constrained``
    (in this process, one case after another, as ``--jobs 1``): the median CPU time of
    ``repeats`` runs (single-threaded BLAS: CPU time does not count the waits of a loaded
    machine), and per case its bracket, verdict and kernel (:func:`_kernel_summary`)."""
    import dataclasses
    import time

    from ftceval.viability.evaluation import settings_for

    for path in SHIPPED:
        scenario = load_scenario(path)
        for sets in ("zonotope", "constrained"):
            settings = dataclasses.replace(settings_for(scenario), sets=sets)
            samples, result = [], None
            try:
                for _ in range(repeats):
                    start = time.process_time()
                    result = assess_scenario(scenario, settings)
                    samples.append(time.process_time() - start)
            except (ValueError, np.linalg.LinAlgError) as error:
                yield f"{path.stem:24s} {sets:11s} not assessed: {error}"[:160]
                continue
            assert result is not None
            states = (scenario.states.lower, scenario.states.upper)
            cases = "  ".join(
                f"{c.case}: [{c.capture.lower}, {c.capture.upper}] {c.verdict}"
                f" K {_kernel_summary(c, states)}"
                for c in result.cases
            )
            yield f"{path.stem:24s} {sets:11s} {float(np.median(samples)):7.2f} s CPU  {cases}"


if __name__ == "__main__":
    import sys

    # python bench_viability.py [REPEATS [NAME]]: the table of representation_rows
    if len(sys.argv) > 2:
        SHIPPED = tuple(p for p in SHIPPED if sys.argv[2] in p.stem)
    for row in representation_rows(int(sys.argv[1]) if len(sys.argv) > 1 else 3):
        print(row, flush=True)
