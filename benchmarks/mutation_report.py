"""Format mutmut's results as ``build/mutation.md`` (``make mutate``, issue 11).

Reads ``mutmut results --all true`` (one ``name: status`` line per mutant) and, for every
survivor, its diff (``mutmut show``). Survivors are explained in
``benchmarks/mutation_equivalents.txt`` (``mutant-name: one-line reason``); a survivor
without a line there is listed as UNEXPLAINED, and the script exits 1 so that it is seen.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "benchmarks" / "mutation_equivalents.txt"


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


def module_of(name: str) -> str:
    """``ftceval.model.interval.xǁIntervalǁcos__mutmut_3`` -> ``ftceval.model.interval``."""
    return name.split(".x", 1)[0] if ".x" in name else name.rsplit(".", 1)[0]


def render(results: dict[str, str], equivalents: dict[str, str], diffs: dict[str, str]) -> str:
    counts = Counter(results.values())
    lines = [
        "# Mutation testing (mutmut)",
        "",
        "`make mutate`: mutants of the enclosure and certificate code, run against the fast",
        "soundness and set tests (hypothesis profile `mutation`). Killed means a test failed.",
        "",
        "| status | mutants |",
        "|---|---|",
        *(f"| {status} | {n} |" for status, n in sorted(counts.items())),
        f"| **total** | {len(results)} |",
        "",
        "| module | killed | survived | other |",
        "|---|---|---|---|",
    ]
    by_module: dict[str, Counter[str]] = {}
    for name, status in results.items():
        by_module.setdefault(module_of(name), Counter())[status] += 1
    for module, c in sorted(by_module.items()):
        other = sum(c.values()) - c["killed"] - c["survived"]
        lines.append(f"| `{module}` | {c['killed']} | {c['survived']} | {other} |")
    survivors = sorted(n for n, s in results.items() if s == "survived")
    lines += ["", f"## Survivors ({len(survivors)})", ""]
    for name in survivors:
        reason = equivalents.get(name, "UNEXPLAINED")
        lines += [f"### `{name}`", "", f"Reason: {reason}", "", "```diff"]
        lines += [diffs.get(name, "").strip(), "```", ""]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=ROOT / "build" / "mutation.md")
    args = parser.parse_args()
    results = parse_results(_mutmut("results", "--all", "true"))
    equivalents = parse_equivalents(EQUIVALENTS.read_text() if EQUIVALENTS.exists() else "")
    diffs = {n: _mutmut("show", n) for n, s in results.items() if s == "survived"}
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render(results, equivalents, diffs))
    unexplained = [n for n in diffs if n not in equivalents]
    print(f"{args.output}: {Counter(results.values())}; unexplained survivors: {len(unexplained)}")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main())
