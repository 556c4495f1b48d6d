"""Rerun mutants of ``make mutate`` under another hypothesis profile (design §3).

``make mutate`` runs the tests under the cheap ``mutation`` profile (``tests/conftest.py``).
A mutant that survives there may be killed by the full ``ci`` profile of ``make test``; this
script counts those (what the cheaper profile loses). For each mutant (default: every
survivor of ``mutmut results``) it runs the tests that mutmut mapped to the mutated function
(``mutants/mutmut-stats.json``), plus ``--also`` tests (new ones, which mutmut maps only at
its next run; with ``--only`` the ``--also`` tests alone: does a new test kill the mutant),
from this checkout against the mutated code of ``mutants/``, with the mutant switched on by
``MUTANT_UNDER_TEST`` and the profile chosen by ``FTCEVAL_HYPOTHESIS_PROFILE``, stopping at
the first failing test, in a fork of one process that has collected the tests (as mutmut's
forkserver runs them). It prints one ``name: killed|survived|timeout|error (seconds)`` line
per mutant and the totals, and exits 1 if some mutant is killed (the cheaper profile lost
it), 2 if the ``--also`` tests fail without a mutant (they would "kill" every mutant).

Usage: ``python benchmarks/mutation_recheck.py [--profile ci] [--output FILE] [--also TEST ...]
[--only] [NAME ...]``
(run after ``make mutate``, with the venv's python).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from mutation_report import MUTANTS, ROOT, _mutmut, parse_results, toml_loads

# pytest's exit codes, and the end of a mutant stopped by SIGALRM after TIMEOUT seconds (a
# mutant that loops): anything else is an error
STATUS = {0: "survived", 1: "killed", -signal.SIGALRM: "timeout"}
TIMEOUT = 600


def covering_tests(stats: dict[str, list[str]], name: str) -> list[str]:
    """The tests mutmut runs for ``name`` (those that call the mutated function)."""
    return sorted(stats.get(name.partition("__mutmut_")[0], []))


def warm_up(profile: str, pytest_args: list[str], test_files: list[str]) -> None:
    """Import the mutated package and collect the tests once in this process, as mutmut's
    forkserver does (no test runs here: a test run would fill the module-level caches of
    the models, which would then answer for every mutant)."""
    os.environ.update({"FTCEVAL_HYPOTHESIS_PROFILE": profile, "OPENBLAS_NUM_THREADS": "1"})
    os.chdir(ROOT)
    sys.path[:0] = [str(MUTANTS / "src"), str(ROOT)]
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
        pytest.main(["--collect-only", "-qqq", *pytest_args, *test_files])


def rerun(name: str, tests: list[str], pytest_args: list[str]) -> tuple[str, float]:
    """Status of one mutant (its tests in a fork of the warmed process) and its seconds."""
    start = time.perf_counter()
    child = os.fork()
    if child == 0:
        os.environ["MUTANT_UNDER_TEST"] = name
        signal.alarm(TIMEOUT)
        sys.stdout = sys.stderr = open(os.devnull, "w")  # noqa: SIM115 (the child exits)
        os._exit(int(pytest.main([*pytest_args, *tests])))
    _, status = os.waitpid(child, 0)
    code = os.waitstatus_to_exitcode(status)
    return STATUS.get(code, f"error {code}"), time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("names", nargs="*", help="mutants (default: every survivor)")
    parser.add_argument("--profile", default="ci", help="hypothesis profile (default ci)")
    parser.add_argument("--output", type=Path, help="also write the lines to this file")
    parser.add_argument("--also", nargs="*", default=[], help="tests to run for every mutant")
    parser.add_argument("--only", action="store_true", help="run the --also tests alone")
    args = parser.parse_args()
    names = args.names or sorted(
        n for n, s in parse_results(_mutmut("results", "--all", "true")).items() if s == "survived"
    )
    stats = json.loads((MUTANTS / "mutmut-stats.json").read_text())
    tests = stats["tests_by_mangled_function_name"]
    config = toml_loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    pytest_args = config["pytest_add_cli_args"]
    selection = [] if args.only else config["pytest_add_cli_args_test_selection"]
    warm_up(args.profile, pytest_args, [*selection, *args.also])
    clean, _ = rerun("", args.also, pytest_args) if args.also else ("survived", 0.0)
    if clean != "survived":  # a test that fails unmutated would "kill" every mutant
        print(f"the --also tests fail without a mutant ({clean})", file=sys.stderr)
        return 2
    lines, totals = [], Counter[str]()
    for name in names:
        covering = [] if args.only else covering_tests(tests, name)
        status, seconds = rerun(name, [*covering, *args.also], pytest_args)
        totals[status] += 1
        lines.append(f"{name}: {status} ({seconds:.1f} s)")
        print(lines[-1], flush=True)
    summary = f"profile {args.profile}: " + ", ".join(f"{k} {v}" for k, v in sorted(totals.items()))
    print(summary)
    if args.output:
        args.output.write_text("\n".join([*lines, summary]) + "\n")
    return 1 if totals["killed"] else 0


if __name__ == "__main__":
    sys.exit(main())
