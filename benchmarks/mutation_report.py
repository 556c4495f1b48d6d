"""Format mutmut's results as ``build/mutation.md`` (``make mutate``, design §3).

Reads ``mutmut results --all true`` (one ``name: status`` line per mutant), the time mutmut
spent on each mutant (``durations_by_key`` in ``mutants/**/*.meta``) and, for every survivor,
its diff (``mutmut show``). ``benchmarks/mutation_equivalents.txt`` holds one line per
mutant that survived once, ``mutant-name: reason``:

- a reason that starts with ``killed by`` names the test written for it: the mutant counts
  as *killed by a new test* while it is killed, and as an unexplained survivor if it
  survives again;
- any other reason says why the mutant is equivalent (or harmless): a survivor with such a
  line counts as *explained*.

A survivor without a line is listed as UNEXPLAINED and the script exits 1 so that it is seen.
Per module it prints mutants, killed, killed by new tests, survived (unexplained), explained,
the other statuses (timeout, not checked, no tests, ...), the minutes spent and the mean
seconds per mutant run, and it estimates the time of a full run at that mean.
"""

from __future__ import annotations

import argparse
import ast
import fnmatch
import json
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

if sys.version_info >= (3, 11):
    from tomllib import loads as toml_loads
else:  # mutmut itself depends on toml before Python 3.11
    from toml import loads as toml_loads

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "benchmarks" / "mutation_equivalents.txt"
SCOPE = ROOT / "benchmarks" / "mutation_scope.toml"
MUTANTS = ROOT / "mutants"
KILL_RECORD = "killed by"
RUN = ("killed", "survived", "explained", "timeout", "suspicious")  # statuses that ran tests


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


def classify(status: str, name: str, notes: dict[str, str]) -> str:
    """``killed``, ``new test`` (killed, by a test recorded in ``notes``), ``survived``
    (unexplained, or a recorded test no longer kills it), ``explained``, or mutmut's own
    status for the rest (``timeout``, ``not checked``, ``no tests``, ...)."""
    note = notes.get(name, "")
    if status == "killed":
        return "new test" if note.startswith(KILL_RECORD) else "killed"
    if status == "survived":
        return "explained" if note and not note.startswith(KILL_RECORD) else "survived"
    return status


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f}"


def _row(label: str, c: Counter[str], seconds: float) -> str:
    main = ("killed", "new test", "survived", "explained", "timed")
    other = ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if k not in main) or "0"
    timed = c["timed"]
    mean = f"{seconds / timed:.2f}" if timed else "-"
    return (
        f"| {label} | {sum(c.values()) - timed} | {c['killed'] + c['new test']} | {c['new test']} "
        f"| {c['survived']} | {c['explained']} | {other} | {_minutes(seconds)} | {mean} |"
    )


def counts(
    results: dict[str, str], notes: dict[str, str], durations: dict[str, float]
) -> tuple[dict[str, Counter[str]], Counter[str]]:
    """Per module: the class of each mutant (:func:`classify`) and the seconds spent."""
    by_module: dict[str, Counter[str]] = {}
    seconds: Counter[str] = Counter()
    for name, status in results.items():
        module = module_of(name)
        by_module.setdefault(module, Counter())[classify(status, name, notes)] += 1
        if durations.get(name, 0.0) > 0.0:  # mutmut's forkserver runner records 0 s
            by_module[module]["timed"] += 1
            seconds[module] += durations[name]
    return by_module, seconds


def module_table(
    results: dict[str, str], notes: dict[str, str], durations: dict[str, float]
) -> list[str]:
    """The per-module table, with a total row."""
    by_module, seconds = counts(results, notes, durations)
    total = sum(by_module.values(), Counter())
    return [
        "| module | mutants | killed | by new tests | survived | explained | other "
        "| minutes | s/mutant |",
        "|---|---|---|---|---|---|---|---|---|",
        *(_row(f"`{m}`", c, seconds[m]) for m, c in sorted(by_module.items())),
        _row("**total**", total, sum(seconds.values())),
    ]


def mutated_files(pyproject: Path) -> list[Path]:
    """The source files ``[tool.mutmut]`` mutates (``only_mutate`` less ``do_not_mutate``)."""
    config = toml_loads(pyproject.read_text())["tool"]["mutmut"]
    files = sorted(
        path.relative_to(pyproject.parent)
        for source in config["source_paths"]
        for path in (pyproject.parent / source).rglob("*.py")
    )
    return [
        f
        for f in files
        if any(fnmatch.fnmatch(str(f), p) for p in config.get("only_mutate", ["*"]))
        and not any(fnmatch.fnmatch(str(f), p) for p in config.get("do_not_mutate", []))
    ]


def _functions(tree: ast.Module) -> list[tuple[str, ast.FunctionDef]]:
    """Top-level functions and methods as mutmut names them (``x_f``, ``xǁCǁm``)."""
    out = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out.append((f"x_{node.name}", node))
        elif isinstance(node, ast.ClassDef):
            out += [
                (f"xǁ{node.name}ǁ{item.name}", item)
                for item in node.body
                if isinstance(item, ast.FunctionDef)
            ]
    return out


def _decorated(function: ast.FunctionDef) -> bool:
    """A decorator other than ``staticmethod``/``classmethod``: mutmut leaves such functions
    (properties, cached properties) unmutated."""
    plain = {"staticmethod", "classmethod"}
    return any(not (isinstance(d, ast.Name) and d.id in plain) for d in function.decorator_list)


def unmutated_functions(
    results: dict[str, str], files: list[Path], excluded: list[str]
) -> dict[str, list[str]]:
    """Functions of the mutated files without a single mutant: ``scope`` (a regex of
    ``mutation_scope.toml`` matches their ``def`` or their class), ``decorated``
    (:func:`_decorated`) and ``other`` (no selected test runs them, or they hold nothing to
    mutate)."""
    have = {name.rsplit("__mutmut_", 1)[0] for name in results}
    patterns = [re.compile(p) for p in excluded]
    out: dict[str, list[str]] = {"scope": [], "decorated": [], "other": []}
    for path in files:
        source = path.read_text()
        lines = source.splitlines()
        module = ".".join(path.with_suffix("").parts[1:])
        for name, function in _functions(ast.parse(source)):
            if f"{module}.{name}" in have:
                continue
            cls = name.split("ǁ")[1] if "ǁ" in name else None
            heads = [lines[function.lineno - 1]]
            heads += [line for line in lines if cls and line.startswith(f"class {cls}")]
            if any(p.search(h) for p in patterns for h in heads):
                kind = "scope"
            else:
                kind = "decorated" if _decorated(function) else "other"
            shown = name[2:] if name.startswith("x_") else name[1:].strip("ǁ").replace("ǁ", ".")
            out[kind].append(f"{module}.{shown}")
    return out


def estimate(results: dict[str, str], durations: dict[str, float]) -> str:
    """The time of a run of every mutant at the mean time of the mutants run so far."""
    ran = [durations[n] for n in results if durations.get(n, 0.0) > 0.0]
    if not ran:
        return "No mutant has a recorded time yet."
    mean = sum(ran) / len(ran)
    return (
        f"{len(ran)} of {len(results)} mutants have a recorded time (mutmut's forkserver "
        f"runner records none), {mean:.2f} s each on average: a full run takes about "
        f"{len(results) * mean / 3600:.1f} h on one worker at that rate."
    )


def render(
    results: dict[str, str],
    notes: dict[str, str],
    diffs: dict[str, str],
    durations: dict[str, float],
    runtime: float | None = None,
) -> str:
    lines = [
        "# Mutation testing (mutmut)",
        "",
        "`make mutate`: mutants of the enclosure and certificate code, each run against the",
        "tests that call the mutated function (hypothesis profile `mutation`). Killed means a",
        "test failed (*by new tests*: a test written for that mutant, named in",
        "`benchmarks/mutation_equivalents.txt`); explained means it survived for the reason",
        "given there; minutes are the time mutmut spent on the module's mutants, s/mutant the",
        "mean over the mutants with a recorded time.",
        "",
        *module_table(results, notes, durations),
        "",
        estimate(results, durations),
        "",
    ]
    if runtime is not None:
        lines += [f"Wall-clock time of the last `make mutate`: {_minutes(runtime)} min.", ""]
    files = mutated_files(ROOT / "pyproject.toml")
    excluded = toml_loads(SCOPE.read_text())["tool"]["coverage"]["report"]["exclude_also"]
    unmutated = unmutated_functions(results, files, excluded)
    lines += [
        "## Functions without mutants",
        "",
        f"Not run by any selected test, or nothing to mutate ({len(unmutated['other'])}; "
        "mutmut mutates only the lines the selected tests run): "
        + ", ".join(f"`{name}`" for name in unmutated["other"]),
        "",
        f"Decorated, which mutmut does not mutate ({len(unmutated['decorated'])}): "
        + ", ".join(f"`{name}`" for name in unmutated["decorated"]),
        "",
        f"Out of scope, `benchmarks/mutation_scope.toml` ({len(unmutated['scope'])}): "
        + ", ".join(f"`{name}`" for name in unmutated["scope"]),
        "",
    ]
    survivors = sorted(n for n, s in results.items() if s == "survived")
    lines += [f"## Survivors ({len(survivors)})", ""]
    for name in survivors:
        note = notes.get(name, "")
        reason = note if note and not note.startswith(KILL_RECORD) else "UNEXPLAINED"
        lines += [f"### `{name}`", "", f"Reason: {reason}", "", "```diff"]
        lines += [diffs.get(name, "").strip(), "```", ""]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=ROOT / "build" / "mutation.md")
    parser.add_argument("--runtime", type=float, default=None, help="seconds of mutmut run")
    args = parser.parse_args()
    results = parse_results(_mutmut("results", "--all", "true"))
    notes = parse_equivalents(EQUIVALENTS.read_text() if EQUIVALENTS.exists() else "")
    diffs = {n: _mutmut("show", n) for n, s in results.items() if s == "survived"}
    durations = read_durations(MUTANTS)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render(results, notes, diffs, durations, args.runtime))
    print("\n".join(module_table(results, notes, durations)))
    print(estimate(results, durations))
    unexplained = [n for n in diffs if classify("survived", n, notes) == "survived"]
    print(f"{args.output}: unexplained survivors: {len(unexplained)}")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main())
