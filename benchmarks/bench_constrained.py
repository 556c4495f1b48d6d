"""Constrained-zonotope benchmarks: exact LTI minimum capture steps from a point,
side by side — ftceval's constrained zonotopes, the naive one-LP-per-N horizon oracle, the
zonotope path (with its Farkas LP per step), ZonoOpt's exact CZ basins with its own
membership each step — plus the support ratio of the zonotope basins to the exact ones, and
the peak memory of the constrained path at n = 64.

Every method scans k = 0..N and stops at the first k whose basin contains x0 (or whose
horizon LP is feasible). The systems need more than N steps or close to it, so the scan is
long: the case that proves ``not_tolerant``. ftceval's scan first tries the certified
forward-reach exclusions (:mod:`ftceval.viability.reach`); on the default problem they rule
out every k, so no basin LP is solved: ``python bench_constrained.py --problem 2,1,0.8``
times a problem where X binds and some k need the basin LP.
"""

from __future__ import annotations

import os
import time
import tracemalloc
from collections.abc import Callable, Iterator
from functools import partial
from typing import Any

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csc_matrix
from tests.horizon import (  # the horizon LP oracle, shared with the tests
    horizon_feasible,
    predictions,
)

from ftceval.model import LPVModel
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability import (
    System,
    ViabilitySettings,
    backward_operator,
    capture_lower_bound,
    iter_capture_basins,
)
from ftceval.viability.witness import lti_impossible

Benchmark = tuple[str, Callable[[], Any], int]
# The full table (n up to 32, N = 100, medians of 5) takes hours on 2 cores, mostly the
# zonotope path at n = 16, N = 100: ``FTCEVAL_BENCH_FULL=1 make bench`` runs it; by default
# ``make bench`` stays within minutes.
FULL = os.environ.get("FTCEVAL_BENCH_FULL") == "1"
SIZES = (8, 16, 32) if FULL else (8, 16)
HORIZONS = (30, 100) if FULL else (30,)
REPEATS = 5 if FULL else 3


def lti_system(n: int, seed: int, x_box: float = 10.0) -> System:
    """``A = I + 0.05 randn``, weak inputs ``B = 0.1 randn`` (n, n/2), X = ±x_box, U = ±1."""
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    b = 0.1 * rng.standard_normal((n, max(1, n // 2)))
    m = b.shape[1]
    return System(
        LPVModel.from_matrices(a, b),
        (-x_box * np.ones(n), x_box * np.ones(n)),
        (-np.ones(m), np.ones(m)),
        (np.zeros(0), np.zeros(0)),
    )


def _problem(
    n: int, x_box: float = 10.0, start: float = 3.0, radius: float = 0.5
) -> tuple[System, Zonotope, np.ndarray]:
    """The benchmark problem: from ``start * 1`` into the box ``±radius`` through X. By
    default the target is out of reach even without X (every ``k`` is excluded by the
    forward reach of :mod:`ftceval.viability.reach`); with e.g. ``x_box = 2``, ``start =
    1``, ``radius = 0.8`` X binds, capture takes 27 steps at n = 8, and some ``k`` need
    the basin's own LP."""
    system = lti_system(n, 12, x_box)
    target = Zonotope.from_bounds(-radius * np.ones(n), radius * np.ones(n))
    return system, target, np.full(n, start)


def constrained_steps(system: System, target: Zonotope, x0: np.ndarray, steps: int) -> int | None:
    operator = backward_operator(system, ViabilitySettings(sets="constrained"))
    viable = ConstrainedZonotope.from_zonotope(system.state_zonotope())
    basins = iter_capture_basins(operator, target, viable, steps)
    return capture_lower_bound(basins, Zonotope.point(x0)).value


def zonotope_steps(system: System, target: Zonotope, x0: np.ndarray, steps: int) -> int | None:
    """Today's path: zonotope basins, rescued by the certified Farkas LP at every step."""
    operator = backward_operator(system, ViabilitySettings(max_capture_steps=steps))
    box = target.interval_hull()
    basins = iter_capture_basins(operator, target, system.state_zonotope(), steps)
    return capture_lower_bound(
        basins, Zonotope.point(x0), lambda k: lti_impossible(system, x0, k, box)
    ).value


def oracle_steps(system: System, target: Zonotope, x0: np.ndarray, steps: int) -> int | None:
    """The naive oracle: one horizon LP per k (dense predictions, inputs only), the tests'
    :func:`tests.horizon.horizon_feasible`."""
    box = target.interval_hull()
    return next((k for k in range(steps + 1) if horizon_feasible(system, x0, k, box)), None)


def zonoopt_steps(system: System, target: Zonotope, x0: np.ndarray, steps: int) -> int | None:
    """ZonoOpt 2.5: exact CZ basins by its generalized intersection and projection, its own
    ``contains_point`` each step (timing only: it was measured to answer wrongly)."""
    import zonoopt

    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    n = a.shape[0]

    def zono(z: Zonotope) -> Any:
        return zonoopt.Zono(csc_matrix(z.generators), z.center)

    joint = zonoopt.cartesian_product(zono(system.state_zonotope()), zono(system.input_zonotope()))
    r = csc_matrix(np.hstack([a, b]))
    basin = zonoopt.intersection(zono(target), zono(system.state_zonotope()))
    for k in range(steps + 1):
        if k:
            basin = zonoopt.project_onto_dims(zonoopt.intersection(joint, basin, r), list(range(n)))
        if basin.contains_point(x0):
            return k
    return None


METHODS: dict[str, Callable[[System, Zonotope, np.ndarray, int], int | None]] = {
    "constrained": constrained_steps,
    "oracle": oracle_steps,
    "zonotope": zonotope_steps,
    "zonoopt": zonoopt_steps,
}


def _have_zonoopt() -> bool:
    try:
        import zonoopt  # noqa: F401
    except ImportError:
        return False
    return True


def constrained_benchmarks() -> Iterator[Benchmark]:
    for n in SIZES:
        system, target, x0 = _problem(n)
        for steps in HORIZONS:
            for name, method in METHODS.items():
                if name == "zonoopt" and not _have_zonoopt():
                    continue

                run = partial(method, system, target, x0, steps)
                yield f"constrained/capture_steps/n{n:02d}_N{steps:03d}/{name}", run, REPEATS


def horizon_support(system: System, steps: int, target: Zonotope, d: np.ndarray) -> float:
    """The exact ``k``-step basin's support ``max d'x0`` (x0 and ``x_j`` in X for ``j < k``,
    ``x_k`` in the target, inputs in U) as one LP in ``(x0, u)`` with the predictions written
    out: the reference for the support ratios, independent of the CZ code."""
    a, b, _ = (m[0] for m in system.model.discrete_matrices({}))
    m = b.shape[1]
    t_lo, t_hi = target.interval_hull()
    rows, rhs = [], []
    for j, phi, gamma in predictions(a, b, steps):
        lo, hi = (t_lo, t_hi) if j == steps else system.states
        block = np.hstack([phi, gamma])
        rows += [block, -block]
        rhs += [hi, -lo]
    bounds = list(zip(*system.states, strict=True)) + [(-1.0, 1.0)] * (steps * m)
    result = linprog(
        -np.concatenate([d, np.zeros(steps * m)]),
        A_ub=np.vstack(rows),
        b_ub=np.concatenate(rhs),
        bounds=bounds,
        method="highs",
    )
    return float(-result.fun)


def support_ratios(sizes: tuple[int, ...] = (4, 8, 16), steps: int = 30) -> dict[str, Any]:
    """Per n, over k = 1..steps and 4 random directions: the largest ratio of the zonotope
    basins' widths ``h(d) + h(-d)`` to the exact ones (the constrained basins), and the
    largest relative gap of the constrained supports to the horizon LP (every 5th k: the
    exactness check), with viable set X and no reduction."""
    out: dict[str, Any] = {}
    for n in sizes:
        system = lti_system(n, 5)
        target = Zonotope.from_bounds(-0.5 * np.ones(n), 0.5 * np.ones(n))
        rng = np.random.default_rng(n)
        directions = rng.standard_normal((4, n))
        settings = ViabilitySettings(max_capture_steps=steps)
        zono = iter_capture_basins(
            backward_operator(system, settings), target, system.state_zonotope(), steps
        )
        exact = iter_capture_basins(
            backward_operator(system, ViabilitySettings(sets="constrained")),
            target,
            ConstrainedZonotope.from_zonotope(system.state_zonotope()),
            steps,
        )
        ratios, gaps = [], []
        for k, (z, cz) in enumerate(zip(zono, exact, strict=True)):
            if k == 0 or z is None or cz is None:
                continue
            widths = [
                (z.support(d) + z.support(-d)) / (cz.support(d).upper + cz.support(-d).upper)
                for d in directions
            ]
            ratios.append(max(widths))
            if k % 5 == 0:
                for d in directions:
                    truth = horizon_support(system, k, target, d)
                    gaps.append(abs(cz.support(d).upper - truth) / (1.0 + abs(truth)))
        out[f"n{n:02d}"] = {
            "zonotope_ratio_max": round(max(ratios), 3),
            "zonotope_ratio_at_k30": round(ratios[-1], 3),
            "constrained_vs_horizon_lp_max_rel_gap": float(f"{max(gaps):.1e}"),
        }
    return out


def peak_memory(n: int = 64 if FULL else 32, steps: int = 30) -> dict[str, float]:
    """Peak Python/numpy heap (tracemalloc) of the constrained capture-step scan (n = 64 with
    FTCEVAL_BENCH_FULL=1, else 32);
    HiGHS's own C++ allocations are not traced."""
    system, target, x0 = _problem(n)
    tracemalloc.start()
    start = time.perf_counter()
    answer = constrained_steps(system, target, x0, steps)
    seconds = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "peak_mib": round(peak / 2**20, 1),
        "seconds": round(seconds, 2),
        "steps": -1.0 if answer is None else float(answer),
    }


def ratio_rows(results: dict[str, Any]) -> Iterator[str]:
    """One line per (n, N): medians and the constrained path's ratio to the others."""
    for n in SIZES:
        for steps in HORIZONS:
            key = f"constrained/capture_steps/n{n:02d}_N{steps:03d}"
            times = {
                name: results[f"{key}/{name}"]["median_ms"]
                for name in METHODS
                if f"{key}/{name}" in results
            }
            if "constrained" not in times:
                continue
            ratios = "  ".join(
                f"cz/{name} {times['constrained'] / t:5.2f}"
                for name, t in times.items()
                if name != "constrained"
            )
            medians = "  ".join(f"{name} {t / 1e3:7.2f} s" for name, t in times.items())
            yield f"n={n:2d} N={steps:3d}: {medians}   {ratios}"


def side_by_side(
    sizes: tuple[int, ...],
    horizons: tuple[int, ...],
    methods: tuple[str, ...],
    repeats: int,
    problem: tuple[float, float, float] = (10.0, 3.0, 0.5),
) -> Iterator[str]:
    """One line per (n, N): each method's median of ``repeats`` timed runs (after a warm-up
    run; wall-clock and process CPU time), taken in turns in one process, its answer, and
    ftceval's ratios to the others, with the load average at the end.
    ``problem``: X half-width, start, target radius (:func:`_problem`)."""
    for n in sizes:
        system, target, x0 = _problem(n, *problem)
        for steps in horizons:
            samples: dict[str, list[float]] = {name: [] for name in methods}
            cpu: dict[str, list[float]] = {name: [] for name in methods}
            answers = {name: METHODS[name](system, target, x0, steps) for name in methods}
            for _ in range(repeats):
                for name in methods:
                    start, start_cpu = time.perf_counter(), time.process_time()
                    METHODS[name](system, target, x0, steps)
                    samples[name].append(time.perf_counter() - start)
                    cpu[name].append(time.process_time() - start_cpu)
            medians = {name: float(np.median(t)) for name, t in samples.items()}
            cpu_medians = {name: float(np.median(t)) for name, t in cpu.items()}
            cells = "  ".join(
                f"{k} {v:8.3f} s wall {cpu_medians[k]:8.3f} s CPU ({answers[k]})"
                for k, v in medians.items()
            )
            ratios = "  ".join(
                f"cz/{k} {medians['constrained'] / v:6.3f} wall"
                f" {cpu_medians['constrained'] / cpu_medians[k]:6.3f} CPU"
                for k, v in medians.items()
                if k != "constrained" and "constrained" in medians
            )
            load = os.getloadavg()[0]
            yield f"n={n:2d} N={steps:3d} (load {load:.1f}): {cells}   {ratios}"


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=side_by_side.__doc__)
    parser.add_argument("--sizes", default="8,16,32")
    parser.add_argument("--horizons", default="30,100")
    parser.add_argument("--methods", default="constrained,oracle,zonoopt")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--memory", type=int, default=64, help="also the peak at this n, N = 30")
    parser.add_argument(
        "--problems",
        default="2,1,0.8;10,3,0.5",
        help="X half-width, start, radius; several separated by ';' (default: X binds, "
        "capture at k = 27 / 5 for n = 8 / 16, none within N = 30 at n = 32 (at N = 100 the "
        "scan proves at k = 33 that X cannot be kept, so no k up to 100 captures); then the target "
        "out of reach)",
    )
    args = parser.parse_args()
    for problem in args.problems.split(";"):
        x_box, start, radius = (float(v) for v in problem.split(","))
        print(f"problem: X = +-{x_box:g}, x0 = {start:g} * 1, T = +-{radius:g}", flush=True)
        for row in side_by_side(
            tuple(int(v) for v in args.sizes.split(",")),
            tuple(int(v) for v in args.horizons.split(",")),
            tuple(args.methods.split(",")),
            args.repeats,
            (x_box, start, radius),
        ):
            print(row, flush=True)
    if args.memory:
        print(f"peak memory n={args.memory} N=30: {peak_memory(args.memory)}", flush=True)
