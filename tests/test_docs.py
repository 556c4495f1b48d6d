"""Documentation that runs: the docstring examples of the library and the README's Python
example are executed, so a changed API cannot leave them stale."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
from pathlib import Path
from types import ModuleType

import pytest

import ftceval

ROOT = Path(__file__).resolve().parents[1]


def _modules() -> list[str]:
    names = [m.name for m in pkgutil.walk_packages(ftceval.__path__, "ftceval.")]
    return sorted(n for n in names if not n.endswith("__main__"))


def _examples(module: ModuleType) -> int:
    finder = doctest.DocTestFinder(exclude_empty=True)
    return sum(len(t.examples) for t in finder.find(module))


def test_the_library_has_runnable_examples() -> None:
    counted = sum(_examples(importlib.import_module(n)) for n in _modules())
    assert counted >= 10


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples_run(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_readme_library_example_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    readme = (ROOT / "README.md").read_text()
    start = readme.index("## Library")
    block = re.search(r"```python\n(.*?)```", readme[start:], re.S)
    assert block is not None
    monkeypatch.chdir(ROOT)
    exec(compile(block.group(1), "README.md", "exec"), {})  # our own README, not user input
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("not_tolerant 10 forward No over-approximated capture basin")
    assert "contained" in printed[1] and "outside" in printed[2]
