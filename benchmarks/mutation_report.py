"""Format mutmut's results as ``build/mutation.md`` (``make mutate``, design §3).

Reads ``mutmut results --all true`` (one ``name: status`` line per mutant), the time mutmut
spent on each mutant (``durations_by_key`` in ``mutants/**/*.meta``) and, for every survivor,
its diff (``mutmut show``). Survivors are explained in
``benchmarks/mutation_equivalents.txt`` (``mutant-name: one-line reason``) and counted as
*equivalent*; a survivor without a line there is listed as UNEXPLAINED, and the script exits
1 so that it is seen. Per module it prints mutants, killed, survived (unexplained),
equivalent, the other statuses (timeout, not checked, no tests, ...) and the seconds spent.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "benchmarks" / "mutation_equivalents.txt"
MUTANTS = ROOT / "mutants"


def _mutmut(*args: str) -> str:
    mutmut = Path(sys.executable).with_name("mutmut")
    done = subprocess.run(
        [str(mutmut), *args], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return done.stdout


def parse_results(text: str) -> dict[str, str]:
    """``name: status`` lines -> {name: status}."""
    out = {}
    for line in text.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and name:
            out[name] = status
    return out


def parse_equivalents(text: str) -> dict[str, str]:
    """``name: reason`` lines (``#`` comments and blank lines ignored)."""
    out = {}
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            name, _, reason = line.partition(":")
            out[name.strip()] = reason.strip()
    return out


def read_durations(root: Path) -> dict[str, float]:
    """Seconds mutmut spent on each mutant it ran, from its ``.meta`` files under ``root``."""
    out: dict[str, float] = {}
    for meta in root.rglob("*.py.meta"):
        out.update(json.loads(meta.read_text()).get("durations_by_key", {}))
    return out


def module_of(name: str) -> str:
    """``ftceval.model.interval.xǁIntervalǁcos__mutmut_3`` -> ``ftceval.model.interval``."""
    return name.split(".x", 1)[0] if ".x" in name else name.rsplit(".", 1)[0]


def classify(status: str, name: str, equivalents: dict[str, str]) -> str:
    """``killed``, ``survived`` (unexplained), ``equivalent`` (an explained survivor), or
    mutmut's own status for the rest (``timeout``, ``not checked``, ``no tests``, ...)."""
    if status == "survived":
        return "equivalent" if name in equivalents else "survived"
    return status


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f}"


def _row(label: str, c: Counter[str], seconds: float) -> str:
    main = ("killed", "survived", "equivalent")
    other = ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if k not in main) or "0"
    return (
        f"| {label} | {sum(c.values())} | {c['killed']} | {c['survived']} "
        f"| {c['equivalent']} | {other} | {_minutes(seconds)} |"
    )


def module_table(
    results: dict[str, str], equivalents: dict[str, str], durations: dict[str, float]
) -> list[str]:
    """The per-module table: mutants, killed, survived, equivalent, other, minutes spent."""
    counts: dict[str, Counter[str]] = {}
    seconds: Counter[str] = Counter()
    for name, status in results.items():
        module = module_of(name)
        counts.setdefault(module, Counter())[classify(status, name, equivalents)] += 1
        seconds[module] += durations.get(name, 0.0)
    total = sum(counts.values(), Counter())
    return [
        "| module | mutants | killed | survived | equivalent | other | minutes |",
        "|---|---|---|---|---|---|---|",
        *(_row(f"`{m}`", c, seconds[m]) for m, c in sorted(counts.items())),
        _row("**total**", total, sum(seconds.values())),
    ]


def render(
    results: dict[str, str],
    equivalents: dict[str, str],
    diffs: dict[str, str],
    durations: dict[str, float],
    runtime: float | None = None,
) -> str:
    lines = [
        "# Mutation testing (mutmut)",
        "",
        "`make mutate`: mutants of the enclosure and certificate code, each run against the",
        "tests that call the mutated function (hypothesis profile `mutation`). Killed means a",
        "test failed; equivalent means it survived for the reason given below; minutes are",
        "the time mutmut spent on the module's mutants.",
        "",
        *module_table(results, equivalents, durations),
        "",
    ]
    if runtime is not None:
        lines += [f"Wall-clock time of `mutmut run`: {_minutes(runtime)} min.", ""]
    survivors = sorted(n for n, s in results.items() if s == "survived")
    lines += [f"## Survivors ({len(survivors)})", ""]
    for name in survivors:
        reason = equivalents.get(name, "UNEXPLAINED")
        lines += [f"### `{name}`", "", f"Reason: {reason}", "", "```diff"]
        lines += [diffs.get(name, "").strip(), "```", ""]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=ROOT / "build" / "mutation.md")
    parser.add_argument("--runtime", type=float, default=None, help="seconds of mutmut run")
    args = parser.parse_args()
    results = parse_results(_mutmut("results", "--all", "true"))
    equivalents = parse_equivalents(EQUIVALENTS.read_text() if EQUIVALENTS.exists() else "")
    diffs = {n: _mutmut("show", n) for n, s in results.items() if s == "survived"}
    durations = read_durations(MUTANTS)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render(results, equivalents, diffs, durations, args.runtime))
    print("\n".join(module_table(results, equivalents, durations)))
    unexplained = [n for n in diffs if n not in equivalents]
    print(f"{args.output}: unexplained survivors: {len(unexplained)}")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main())
