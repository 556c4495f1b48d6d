"""Packaging: what a user installing ftceval gets besides the code."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import ftceval

ROOT = Path(__file__).resolve().parent.parent


def test_python_dash_m_runs_the_command_line() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ftceval", "--version"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0
    assert ftceval.__version__ in done.stdout


def test_the_package_is_typed_and_licensed() -> None:
    assert (Path(ftceval.__file__).parent / "py.typed").is_file()
    assert "MIT License" in (ROOT / "LICENSE").read_text()
    assert re.search(r'^license = "MIT"$', (ROOT / "pyproject.toml").read_text(), re.M)


def test_the_json_schema_is_package_data_printed_by_the_schema_command() -> None:
    packaged = Path(ftceval.__file__).parent / "scenario" / "ftceval.schema.json"
    assert packaged.is_file()
    assert "scenario/ftceval.schema.json" in (ROOT / "pyproject.toml").read_text()
    done = subprocess.run(
        [sys.executable, "-m", "ftceval", "schema"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0 and done.stdout == packaged.read_text()


FOREIGN = ("NO" + "TES", "../" + "shared", "../" + "paper")  # spelt apart: not found here
ISSUE = re.compile(r"\b[Ii]ssue #?[0-9]+")  # the issues live outside the repository
TEXT = {".py", ".md", ".yaml", ".toml", ".cff"}


def test_nothing_in_the_repository_cites_files_outside_it() -> None:
    """Docstrings and comments cite ``docs/design.md`` (design §N), never the developers'
    notes or the issue tracker."""
    files = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "Makefile", ROOT / "pyproject.toml"]
    for folder in ("src", "tests", "benchmarks", "docs", "scenarios"):
        files += sorted(p for p in (ROOT / folder).rglob("*") if p.suffix in TEXT)
    offenders = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in files
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if any(word in line for word in FOREIGN) or ISSUE.search(line)
    ]
    assert offenders == []
