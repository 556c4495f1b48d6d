"""Fuzzing the budgets: hostile ``analysis.limits`` and ``analysis.time_limit`` values on every
shipped scenario, through ``ftceval check``.

Property: exit code 0 or 2, never a traceback; every line printed is one located, printable
message about the file, and a refused limit is named with how to raise it or as a hard one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from ftceval.scenario.limits import LIMITS
from tests.test_input_fuzz import check_located

ROOT = Path(__file__).resolve().parent.parent
DATA = [yaml.safe_load(p.read_text()) for p in sorted((ROOT / "scenarios").rglob("*.yaml"))]
VALUES: list[Any] = [0, -1, 1, 2, 10**6, 10**12, 10**400, 1.5, float("nan"), "many", None, []]


@st.composite
def budgets(draw: st.DrawFn) -> str:
    data = yaml.safe_load(yaml.safe_dump(draw(st.sampled_from(DATA))))
    analysis = data.setdefault("analysis", {})
    names = draw(st.lists(st.sampled_from([*LIMITS, "unknown"]), max_size=3, unique=True))
    analysis["limits"] = {name: draw(st.sampled_from(VALUES)) for name in names}
    if draw(st.booleans()):
        analysis["time_limit"] = draw(st.sampled_from([*VALUES, 0.001, 1e9]))
    return yaml.safe_dump(data, allow_unicode=True, width=10_000)


@settings(max_examples=25, deadline=None)
@given(text=budgets())
def test_hostile_limits_get_located_one_line_messages_never_a_traceback(text: str) -> None:
    for line in check_located(text, "budget.yaml"):
        if "beyond the" in line:
            assert "raise it with analysis.limits." in line or "hard limit" in line, line
