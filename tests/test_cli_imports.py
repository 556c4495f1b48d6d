"""What ``ftceval assess -f json`` loads: the report's JSON module only, neither rich (the
table) nor the replay modules nor the process pool's (``--jobs 1``), so that the import
of a one-file assessment is what the analysis needs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBE = """
import json, sys
from ftceval.cli import app
try:
    app(["assess", sys.argv[1], "-f", "json", "-o", sys.argv[2]])
except SystemExit as stop:
    code = stop.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def test_a_json_assessment_loads_neither_rich_nor_replay_nor_the_process_pool(
    tmp_path: Path,
) -> None:
    scenario = ROOT / "tests" / "analysis-scenarios" / "bilinear.yaml"
    report = tmp_path / "report.json"
    done = subprocess.run(
        [sys.executable, "-c", PROBE, str(scenario), str(report)],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(ROOT / "src"), "OPENBLAS_NUM_THREADS": "1"},
    )
    probe = json.loads(done.stdout.splitlines()[-1])
    assert probe["code"] == 0
    assert json.loads(report.read_text())["scenarios"][0]["status"] == "ok"
    loaded = set(probe["modules"])
    unwanted = {"rich", "ftceval.replay", "ftceval.report.table", "concurrent.futures.process"}
    assert not unwanted & loaded
    assert "ftceval.report.document" in loaded
