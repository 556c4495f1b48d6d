"""A Markdown table of the verdicts (``ftceval assess --format markdown``), rendered from the
JSON document so that the two can never disagree."""

from __future__ import annotations

from typing import Any

from .document import steps_text


def to_markdown(document: dict[str, Any]) -> str:
    header = "| scenario | case | verdict | capture steps [lower, upper] | max steps | expected |"
    lines = [header + " proof |", "|---|---|---|---|---|---|---|"]
    for scenario in document["scenarios"]:
        if scenario["status"] != "ok":
            lines.append(
                f"| {scenario['file']} | — | invalid | | | | {'; '.join(scenario['errors'])} |"
            )
            continue
        for case in scenario["cases"]:
            expected = case["expected"] or ""
            if case["as_expected"] is False:
                expected += " (FAILED)"
            proof = case["proof"].replace("|", "\\|")
            steps = steps_text(case["capture_steps"])
            lines.append(
                f"| {scenario['name']} | {case['case']} | **{case['verdict']}** | "
                f"{steps} | {case['max_steps']} | {expected} | {proof} |"
            )
    return "\n".join(lines) + "\n"
