"""A closed-loop replay as a witness for ``tolerant`` (used by ``assess --replay``).

The MPC's applied inputs, from the case's initial state until the target is entered, are
replayed *open loop* and checked like any other witness (:func:`ftceval.viability.verify`):
inside the case's bounds, the trajectory (or, for an initial set, its guaranteed enclosure)
within the state constraints, the end inside the target, and with
``specification.stay_viable`` a certified viable end state
(:func:`ftceval.viability.witness.viable_end`), as for the analysis' own witnesses. Only
runs whose fault acts from the start (the analysis' setting) are used.
"""

from __future__ import annotations

from dataclasses import replace

from ..scenario import Case, Scenario
from ..viability import CaseResult, Witness, verify
from ..viability.evaluation import case_system, witnessed
from ..viability.steps import LowerBound, combine
from ..viability.witness import viable_end
from .closed_loop import replay_case, replay_parameters


def replay_witness(scenario: Scenario, case: Case) -> Witness | None:
    """The replay's inputs as a checked witness, or ``None``."""
    run = replay_case(scenario, case, start="analysis")
    if run.clock > 0.0 or run.steps_after_onset is None:
        return None
    steps = run.steps_after_onset
    params = replay_parameters(scenario)
    # one degenerate cell holding every parameter at the value the replay used
    system = case_system(
        scenario, case, ({k: (v, v) for k, v in params.items()},) if params else ()
    )
    inputs = run.inputs[:steps]
    target = scenario.target
    check = verify(system, case.initial.zonotope(), inputs, target)
    if check is None:
        return None
    witness = Witness(
        steps,
        (case.initial.zonotope(),),
        (inputs,),
        params,
        run.states[: steps + 1],
        "closed-loop MPC replay (OSQP), replayed open loop",
        check,
    )
    if not scenario.stay_viable:
        return witness
    viable = viable_end(system, witness, target)
    return None if viable is None else replace(witness, check=f"{check}, {viable}")


def with_replay_witness(scenario: Scenario, result: CaseResult) -> CaseResult:
    """Upgrade an ``inconclusive`` case whose replay is a checked witness within
    ``max_steps``; any other result is returned unchanged."""
    if result.verdict != "inconclusive" or result.grid:
        return result
    case = scenario.case(result.case)
    witness = replay_witness(scenario, case)
    if witness is None or witness.steps > case.max_steps:
        return result
    capture = result.capture
    lower = LowerBound(capture.lower, capture.evidence, capture.scanned)
    steps = combine(lower, witness)  # raises if the replay beat a proven lower bound
    return witnessed(scenario, result, steps)
