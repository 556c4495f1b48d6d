"""The shipped scenarios as the tests read them."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# the double integrator in its zonotope form (the shipped file asks for constrained sets,
# whose kernel costs several times more: the tests that append settings or limits to it
# want the quick form)
DOUBLE_INTEGRATOR = (
    (ROOT / "scenarios" / "examples" / "double-integrator.yaml")
    .read_text()
    .replace("analysis: {sets: constrained}\n", "")
)
