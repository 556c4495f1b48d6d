"""``ftceval assess --sets-out DIR``: the kernel and capture basins of every case as JSON.

One file per assessed scenario, ``DIR/<scenario name>.json`` (characters other than letters,
digits, ``.``, ``_`` and ``-`` replaced by ``_``; ``-2``, ``-3`` ... appended when two
scenarios share a name)::

    {"format": "ftceval-sets", "version": 1,
     "scenario": "robot-omega-faults", "source": "scenarios/robot/omega-faults.yaml",
     "states": ["ex", "ey", "eth"], "representation": "zonotope" | "constrained",
     "semantics": "varying" | "frozen", "basin": "every_step" | "end_only",
     "cases": [{"case": "healthy", "parameters": null | {"F_h": 100.0},
                "kernel": SET | null, "kernel_stop": "converged", "kernel_iterations": 3,
                "basins": [SET | null, ...]}]}

``basins[k]`` is the over-approximated capture basin ``C_k`` (design §4, Algorithm 2) for
``k = 0 .. max_steps`` of the case; ``null`` is a set proven empty (and ``kernel: null`` a
kernel proven empty, after which there are no basins). ``SET`` is the object of
:mod:`ftceval.sets.io` (``center``, ``generators`` and, for constrained zonotopes, ``A`` and
``b``), read back exactly by :func:`ftceval.sets.io.set_from_document`. With frozen
semantics each grid point of the scheduling parameters is one entry (``parameters`` names
it); with varying semantics one entry per case covers the whole range. The sets are those of
the assessment's settings (representation, reduction, order, basin mode), recomputed: every
one is an over-approximation, so a point outside a basin is proven not capturable in ``k``
steps; a point inside proves nothing.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..assess import FileOutcome
from ..scenario import Case, Scenario, load_scenario
from ..sets.io import set_document
from ..viability import evaluation
from ..viability.backward import System, backward_operator
from ..viability.basin import iter_capture_basins
from ..viability.kernel import viability_kernel

SETS_FORMAT = "ftceval-sets"
SETS_VERSION = 1


def _systems(scenario: Scenario, case: Case) -> list[tuple[dict[str, float] | None, System]]:
    """The systems the assessment analyses: one per grid point (frozen), else one."""
    model = scenario.model
    if scenario.analysis.semantics == "frozen" and model.parameters:
        grid = model.parameter_grid()
        systems = evaluation.frozen_systems(scenario, case)
        return [
            ({k: float(v[i]) for k, v in grid.items()}, system) for i, system in enumerate(systems)
        ]
    return [(None, evaluation.case_system(scenario, case, evaluation.varying_cells(scenario)))]


def case_entries(scenario: Scenario, case: Case) -> list[dict[str, Any]]:
    """The kernel and basins ``C_0 .. C_max_steps`` of ``case`` (module docstring)."""
    settings = evaluation.settings_for(scenario)
    entries = []
    for parameters, system in _systems(scenario, case):
        operator = backward_operator(system, settings)
        kernel = viability_kernel(operator)
        domain = evaluation.basin_domain(scenario, system, kernel, settings)
        basins = (
            ()
            if domain is None
            else iter_capture_basins(operator, scenario.target.zonotope(), domain, case.max_steps)
        )
        entries.append(
            {
                "case": case.name,
                "parameters": parameters,
                "kernel": None if kernel.viable is None else set_document(kernel.viable),
                "kernel_stop": kernel.stop,
                "kernel_iterations": kernel.iterations,
                "basins": [None if b is None else set_document(b) for b in basins],
            }
        )
    return entries


def sets_document(scenario: Scenario) -> dict[str, Any]:
    """Every case's sets (module docstring)."""
    return {
        "format": SETS_FORMAT,
        "version": SETS_VERSION,
        "scenario": scenario.name,
        "source": scenario.source,
        "states": list(scenario.model.states),
        "representation": scenario.analysis.sets,
        "semantics": scenario.analysis.semantics,
        "basin": scenario.analysis.basin,
        "cases": [entry for case in scenario.cases for entry in case_entries(scenario, case)],
    }


def write_sets(outcomes: Sequence[FileOutcome], directory: str) -> list[Path]:
    """One JSON file per successfully assessed scenario in ``directory`` (created if
    missing); returns the paths written. Floats are written with ``repr`` (exact), and a
    non-finite number raises ``ValueError`` instead of being written.

    Raises:
        OSError: the directory or a file cannot be written.
    """
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for outcome in outcomes:
        if outcome.result is None:
            continue
        scenario = load_scenario(outcome.file)
        base = re.sub(r"[^A-Za-z0-9._-]", "_", scenario.name).lstrip(".") or "scenario"
        stem, count = base, 1
        while folder / f"{stem}.json" in written:
            count += 1
            stem = f"{base}-{count}"
        path = folder / f"{stem}.json"
        text = json.dumps(sets_document(scenario), allow_nan=False)
        path.write_text(text + "\n", encoding="utf-8")
        written.append(path)
    return written
