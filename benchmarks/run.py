"""ftceval benchmarks: ``make bench`` runs this and writes the figures to a JSON file.

Each benchmark reports the median and minimum wall time over repeats, in milliseconds.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_constrained import constrained_benchmarks, peak_memory, ratio_rows, support_ratios
from bench_prover import prover_figures
from bench_replay import osqp_figures, replay_benchmarks
from bench_sets import set_benchmarks
from bench_sweep import sweep_benchmarks
from bench_viability import viability_benchmarks
from tightness import tightness


def timed(function: Callable[[], Any], repeats: int = 7) -> dict[str, float]:
    """Median and minimum wall time of ``function()`` in milliseconds."""
    function()  # warm-up
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append((time.perf_counter() - start) * 1e3)
    return {"median_ms": statistics.median(samples), "min_ms": min(samples)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=Path("build/bench.json"))
    parser.add_argument("--only", default="", help="run only benchmarks whose name contains this")
    args = parser.parse_args()
    results: dict[str, Any] = {}
    groups = [
        set_benchmarks,
        viability_benchmarks,
        replay_benchmarks,
        sweep_benchmarks,
        constrained_benchmarks,
    ]
    for group in groups:
        for name, function, repeats in group():
            if args.only and args.only not in name:
                continue
            figures = timed(function, repeats)
            results[name] = figures
            median, best = figures["median_ms"], figures["min_ms"]
            print(f"{name:60s} median {median:10.3f} ms   min {best:10.3f} ms")
    if not args.only or "replay" in args.only:
        figures = osqp_figures()
        results["replay/osqp_per_step"] = figures
        print(
            f"{'replay/osqp_per_step':60s} median {figures['osqp_solve_ms_median']:10.3f} ms"
            f"   max {figures['osqp_solve_ms_max']:10.3f} ms   ({figures['steps']:.0f} steps)"
        )
    if not args.only or "constrained" in args.only:
        for row in ratio_rows(results):
            print(f"{'constrained/ratio':28s} {row}")
        results["constrained/support_ratio"] = support_ratios()
        results["constrained/peak_memory_N30"] = peak_memory()
        for key in ("constrained/support_ratio", "constrained/peak_memory_N30"):
            print(f"{key:60s} {results[key]}")
    if not args.only or "tightness" in args.only:
        results["tightness"] = tightness()
        for case, row in results["tightness"].items():
            print(f"{'tightness/' + case:60s} {row}")
    if not args.only or "prover" in args.only:
        results["prover"] = prover_figures()
    report = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "benchmarks": results,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
