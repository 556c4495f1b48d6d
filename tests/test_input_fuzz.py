"""Fuzzing the scenario loader: hypothesis-driven mutations of every shipped
scenario, of the kinds an attacker tried (hostile values, unknown and label-like keys,
missing keys, raw YAML snippets), through ``ftceval check``.

Property: exit code 0 or 2, never a traceback, and every line printed is one located,
printable message about the mutated file.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Any

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ftceval.cli import app

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "scenarios").rglob("*.yaml"))
TEXTS = [p.read_text() for p in SHIPPED]
DATA = [yaml.safe_load(t) for t in TEXTS]
runner = CliRunner()

HOSTILE_VALUES: list[Any] = [
    "abc",
    -1,
    0,
    1e308,
    -1e308,
    float("nan"),
    float("inf"),
    10**400,
    None,
    True,
    [],
    {},
    [[[[]]]],
    "1/0",
    "sqrt(-1)",
    "log(0)",
    "9**9**9",
    "1e999",
    "x" * 600,
    "__import__('os').system('true')",
    "\x1b]0;pwn\x07\x1b[31m",
    "a\nfake.yaml:1:1: forged",
    "\x00",
    "\u202e",
    "(" * 300,
    "d0*d0",
    2**70,
    1000000000,
    [1e300, 1e300],
]
HOSTILE_KEYS = ["str", "float", "list[float]", "NamedVariable", "model", "\x1b[2J", "a\nb", "0"]
SNIPPETS = [
    "!!int abc",
    "!!float 1e",
    "!!bool maybe",
    "!!python/object/apply:os.system ['true']",
    "[" * 200,
    "*undefined",
    "&a [1, 2]",
    "{",
    "\t",
    "'unterminated",
    "9" * 5000,
    "? [a]: 1",
]
LINE = re.compile(r"^(?P<file>[^\n]+?):\d+:\d+: ")


def _paths(data: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value in ``data``."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.extend(_paths(v, (*prefix, i)))
    return out


def _copy(data: Any) -> Any:
    return yaml.safe_load(yaml.safe_dump(data))


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for part in path[:-1]:
        data = data[part]
    return data


@st.composite
def mutants(draw: st.DrawFn) -> str:
    k = draw(st.integers(0, len(DATA) - 1))
    kind = draw(st.sampled_from(["value", "delete", "key", "snippet"]))
    if kind == "snippet":
        lines = TEXTS[k].splitlines()
        at = draw(st.integers(0, len(lines) - 1))
        line = lines[at]
        cut = draw(st.integers(0, len(line)))
        lines[at] = line[:cut] + draw(st.sampled_from(SNIPPETS)) + line[cut:]
        return "\n".join(lines) + "\n"
    data = _copy(DATA[k])
    paths = [p for p in _paths(data) if p]
    path = draw(st.sampled_from(paths))
    parent = _parent(data, path)
    if kind == "value":
        parent[path[-1]] = draw(st.sampled_from(HOSTILE_VALUES))
    elif kind == "delete":
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[draw(st.sampled_from(HOSTILE_KEYS))] = draw(st.sampled_from(HOSTILE_VALUES))
    else:
        parent.append(draw(st.sampled_from(HOSTILE_VALUES)))
    return yaml.safe_dump(data, allow_unicode=True, width=10_000)


@settings(max_examples=100, deadline=None)
@given(text=mutants())
def test_mutated_shipped_scenarios_get_located_one_line_messages_never_a_traceback(
    text: str,
) -> None:
    check_located(text, "mutant.yaml")


def check_located(text: str, name: str) -> list[str]:
    """``ftceval check`` on ``text`` as the file ``name``: exit 0 or 2, no traceback, every
    line of the report ``file:line:col: ...`` about that file and printable; returns the
    lines."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_text(text)
        result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code in (0, 2), (result.output, text[:2000])
    assert result.exception is None or isinstance(result.exception, SystemExit), text[:2000]
    assert "Traceback" not in result.output
    lines = result.stdout.splitlines()
    for line in lines:
        match = LINE.match(line)
        assert match and match.group("file") == str(path), (line, text[:2000])
        assert line.isprintable(), line
    return lines
