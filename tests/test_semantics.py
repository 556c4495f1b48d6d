"""What a verdict means (README, "What a verdict means"): the red team's findings, each as a
regression test against an independent truth (closed forms, exhaustive disturbance
sequences, explicit feedback laws), never against ftceval itself."""

from __future__ import annotations

import itertools
import textwrap

import numpy as np

from ftceval.report.proofs import proof_text
from ftceval.scenario import load_text
from ftceval.viability import assess_scenario
from ftceval.viability.evaluation import CaseResult


def _assess(text: str) -> CaseResult:
    scenario = load_text(textwrap.dedent(text))
    return assess_scenario(scenario).cases[0]


# x+ = x + u + d, |u| <= 1, |d| <= 0.2, target |x| <= 0.5, x0 = 3.
DISTURBED = """
    name: disturbed-integrator
    model:
      states: [x]
      inputs: [u]
      disturbances: [w]
      A: [[1]]
      B: [[1]]
      Bd: [[1]]
    constraints:
      states: {lower: [-10], upper: [10]}
      inputs: {lower: [-1], upper: [1]}
      disturbances: {lower: [-0.2], upper: [0.2]}
    target: {lower: [-0.5], upper: [0.5]}
    initial: {point: [3]}
    specification: {max_steps: 5}
"""


def _feedback_reaches(x0: float, disturbances: tuple[float, ...]) -> bool:
    """The feedback law u = clip(-x, -1, 1) under one disturbance sequence (4 steps)."""
    x = x0
    for d in disturbances:
        x = x + float(np.clip(-x, -1.0, 1.0)) + d
    return abs(x) <= 0.5


def test_disturbance_range_is_read_with_feedback_not_open_loop() -> None:
    # Truth: 4 steps. The feedback law captures in 4 steps for every disturbance sequence (all
    # extreme ones and random ones checked here); in 3, d = +0.2 throughout leaves
    # x3 >= 3 - 3 + 0.6 > 0.5 whatever the policy. Open loop, the spread 0.2 k of the
    # disturbance never fits the target: the old open-loop Farkas LP proved "never".
    extremes = itertools.product((-0.2, 0.2), repeat=4)
    rng = np.random.default_rng(0)
    randoms = (tuple(rng.uniform(-0.2, 0.2, 4)) for _ in range(500))
    assert all(_feedback_reaches(3.0, d) for d in itertools.chain(extremes, randoms))
    case = _assess(DISTURBED)
    assert case.verdict != "not_tolerant"
    assert case.capture.lower is not None and case.capture.lower <= 4


# x+ = 2 x + u, |u| <= 1, X = [-10, 10]: the viability kernel is [-1, 1].
UNSTABLE = """
    name: unstable
    model:
      states: [x]
      inputs: [u]
      A: [[2]]
      B: [[1]]
    constraints:
      states: {lower: [-10], upper: [10]}
      inputs: {lower: [-1], upper: [1]}
    target: {lower: [5], upper: [6]}
    initial: {point: [3]}
    specification: {max_steps: 20}
"""


def test_capture_does_not_need_a_viable_target_by_default() -> None:
    # Truth: u = -0.5 gives x1 = 5.5 in the target: 1 step, every state in X.
    case = _assess(UNSTABLE)
    assert case.verdict == "tolerant"
    assert (case.capture.lower, case.capture.upper) == (1, 1)


def test_the_default_reference_does_not_decide_capture() -> None:
    # No reference in the file: the target centre 5.5 (outside the kernel [-1, 1]) must not
    # make the case not_tolerant; a reference the user sets does.
    assert _assess(UNSTABLE).reference_achievable is None
    given = _assess(UNSTABLE + "    reference: [5.5]\n")
    assert given.verdict == "not_tolerant"
    assert "reference" in proof_text(given.reason)


def test_stay_viable_uses_the_kernel_on_both_sides() -> None:
    # Truth: the target [5, 6] misses the kernel [-1, 1]: no viable capture, ever.
    viable = UNSTABLE.replace("{max_steps: 20}", "{max_steps: 20, stay_viable: true}")
    case = _assess(viable)
    assert case.verdict == "not_tolerant"
    # Target [0.5, 0.8] holds admissible equilibria (u = -x): from 0.85, u in [-1, -0.9]
    # lands in it.
    inside = viable.replace("{lower: [5], upper: [6]}", "{lower: [0.5], upper: [0.8]}")
    inside = inside.replace("{point: [3]}", "{point: [0.85]}")
    case = _assess(inside)
    assert case.verdict == "tolerant"
    assert (case.capture.lower, case.capture.upper) == (1, 1)
    assert "invariant" in proof_text(case.reason)


def test_a_witness_that_ends_in_a_non_viable_state_does_not_prove_stay_viable() -> None:
    # From 0.9 into [0.95, 1.5]: x1 = 1.8 + u. The target above 1 is not viable (an
    # equilibrium u = -x needs |x| <= 1); the witness LP ends at the most central point 1.225,
    # which the equilibrium check must refuse (truth: tolerant via an end in [0.95, 1], so a
    # tolerant verdict is allowed only with a certified viable end).
    text = UNSTABLE.replace("{lower: [5], upper: [6]}", "{lower: [0.95], upper: [1.5]}")
    text = text.replace("{point: [3]}", "{point: [0.9]}")
    text = text.replace("{max_steps: 20}", "{max_steps: 1, stay_viable: true}")
    case = _assess(text)
    assert case.verdict != "tolerant" or "invariant" in proof_text(case.reason)
    if case.verdict == "tolerant":
        end = case.capture.witness.trajectory[-1]  # type: ignore[union-attr]
        assert abs(end[0]) <= 1.0  # an equilibrium u = -x needs |x| <= 1


def _integrators(n: int, radius: list[float], target: float) -> str:
    eye = [[1 if i == j else 0 for j in range(n)] for i in range(n)]
    return f"""
    name: integrators
    model:
      states: [{", ".join(f"x{i}" for i in range(n))}]
      inputs: [{", ".join(f"u{i}" for i in range(n))}]
      A: {eye}
      B: {eye}
    constraints:
      states: {{lower: {[-5] * n}, upper: {[5] * n}}}
      inputs: {{lower: {[-1] * n}, upper: {[1] * n}}}
    target: {{center: {[0] * n}, radius: {target}}}
    initial: {{center: {[0] * n}, radius: {radius}}}
    specification: {{max_steps: 3}}
"""


def test_every_point_of_a_set_is_captured_with_its_own_inputs() -> None:
    # Five generators: u = -x0 captures every point of the unit box in 1 step; no single
    # sequence can (the box is wider than the target). The old rule (one sequence for more
    # than four generators) found no witness at all.
    case = _assess(_integrators(5, [1.0] * 5, 0.25))
    assert case.verdict == "tolerant"
    assert (case.capture.lower, case.capture.upper) == (1, 1)
    witness = case.capture.witness
    assert witness is not None and len(witness.sequences) == 2**5
    for start, inputs in zip(witness.starts, witness.sequences, strict=True):
        assert np.all(np.abs(start.center + inputs.sum(axis=0)) <= 0.25)


def test_a_large_set_is_covered_by_pieces_with_a_sequence_each() -> None:
    # Seven generators, wide along x0 only: pieces of x0-radius <= 0.25 each get one sequence.
    case = _assess(_integrators(7, [1.0] + [0.01] * 6, 0.3))
    assert case.verdict == "tolerant"
    witness = case.capture.witness
    assert witness is not None and 1 < len(witness.starts) <= 16
    lo = min(float(s.interval_hull()[0][0]) for s in witness.starts)
    hi = max(float(s.interval_hull()[1][0]) for s in witness.starts)
    assert lo <= -1.0 and hi >= 1.0  # the pieces cover the set along x0


def test_an_initial_point_outside_the_states_is_never_captured() -> None:
    case = _assess(UNSTABLE.replace("{point: [3]}", "{point: [20]}"))
    assert case.verdict == "not_tolerant"
    assert case.capture.lower is None and case.capture.evidence == ("outside_states",)


# x' = -rho x + u, zero-order hold: A(rho) = exp(-rho T) has no interval form here, so the
# backward enclosures come from grid samples.
SAMPLED = """
    name: sampled
    model:
      time: continuous
      discretization: zoh
      sample_time: 0.1
      states: [x]
      inputs: [u]
      A: [[-rho]]
      B: [[1]]
    parameters:
      rho: {range: [0.1, 1.0], points: 3}
    constraints:
      states: {lower: [-10], upper: [10]}
      inputs: {lower: [-0.01], upper: [0.01]}
    target: {lower: [-0.1], upper: [0.1]}
    initial: {point: [5]}
    specification: {max_steps: 3}
"""


def test_sampled_enclosures_prove_nothing_unless_accepted() -> None:
    case = _assess(SAMPLED)
    assert case.verdict == "inconclusive"
    assert "grid samples" in proof_text(case.reason)
    assert case.capture.lower == 0
    accepted = _assess(SAMPLED + "    analysis: {allow_sampled_enclosures: true}\n")
    assert accepted.verdict == "not_tolerant"
    assert "grid samples" in proof_text(accepted.reason)


# ---- the second review's findings (each against its own truth) ---------------------------


def test_a_drifting_near_equilibrium_is_not_a_viable_end() -> None:
    # Truth: every step adds at least 5e-10 to x, so every trajectory leaves X = [-1, 1]:
    # nothing is viable. The old residual tolerance (1e-9) accepted x = 0.5 as an equilibrium.
    case = _assess(
        """
        name: slow-creep
        model: {states: [x], inputs: [u], A: [[1]], B: [[1e-9]]}
        constraints: {states: {lower: [-1], upper: [1]}, inputs: {lower: [0.5], upper: [1]}}
        target: {lower: [0.4], upper: [0.6]}
        initial: {point: [0.5]}
        specification: {max_steps: 5, stay_viable: true}
        """
    )
    assert case.verdict != "tolerant"


def test_an_exact_equilibrium_and_a_contracting_box_are_viable_ends() -> None:
    # x+ = 0.5 x + u from 1 into [0.3, 0.7]: the end state ~0.5 is held by u = 0.25 in a box
    # that shrinks (|A| = 0.5): certified; truth: tolerant in 1 step.
    case = _assess(
        """
        name: contraction
        model: {states: [x], inputs: [u], A: [[0.5]], B: [[1]]}
        constraints: {states: {lower: [-1], upper: [1]}, inputs: {lower: [0], upper: [0.5]}}
        target: {lower: [0.3], upper: [0.7]}
        initial: {point: [1]}
        specification: {max_steps: 3, stay_viable: true}
        """
    )
    assert case.verdict == "tolerant" and "invariant" in proof_text(case.reason)


SAMPLED_REFERENCE = (
    SAMPLED.replace("name: sampled", "name: sampled-reference")
    .replace("A: [[-rho]]", "A: [[2 - 2*sin(8*pi*rho)**2]]")
    .replace("{range: [0.1, 1.0], points: 3}", "{range: [0, 1], points: 2}")
    .replace("{lower: [-0.01], upper: [0.01]}", "{lower: [-1], upper: [1]}")
    .replace("target: {lower: [-0.1], upper: [0.1]}", "target: {lower: [4], upper: [6]}")
    .replace("initial: {point: [5]}", "initial: {point: [5]}\n    reference: [5]")
)


def test_sampled_kernels_do_not_prove_the_reference_unreachable() -> None:
    # Truth: at rho = 1/16 (between the samples) A = 0, so x = 5 is an equilibrium (u = 0):
    # the reference can be held. Every grid sample has A = 2.
    case = _assess(SAMPLED_REFERENCE)
    assert case.verdict != "not_tolerant"


def test_a_given_reference_and_an_empty_kernel_are_not_tolerant() -> None:
    # Truth: x grows by at least 0.5 per step in X = [-1, 1]: the kernel is empty, so the
    # reference cannot be held.
    case = _assess(
        """
        name: ref-empty-kernel
        model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}
        constraints: {states: {lower: [-1], upper: [1]}, inputs: {lower: [0.5], upper: [1]}}
        target: {lower: [0.4], upper: [0.6]}
        initial: {point: [0]}
        reference: [0.5]
        specification: {max_steps: 3}
        """
    )
    assert case.verdict == "not_tolerant" and "kernel" in proof_text(case.reason)


def test_a_specification_beyond_the_scan_is_scanned() -> None:
    # x+ = x + u, u in [0, 0.4], from 0 into [9.5, 10.5]: ceil(9.5 / 0.4) = 24 steps (closed
    # form). A case asking for 30 steps must not be refused for lack of scanning.
    from dataclasses import replace

    from ftceval.viability import assess_case

    scenario = load_text(
        textwrap.dedent(
            """
            name: ramp
            model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}
            constraints: {states: {lower: [-1], upper: [20]}, inputs: {lower: [0], upper: [0.4]}}
            target: {lower: [9.5], upper: [10.5]}
            initial: {point: [0]}
            specification: {max_steps: 5}
            """
        )
    )
    case = assess_case(scenario, replace(scenario.cases[0], max_steps=30))
    assert case.verdict == "tolerant"
    assert (case.capture.lower, case.capture.upper) == (24, 24)


def test_rounding_of_centre_plus_radius_does_not_put_a_set_outside_x() -> None:
    # 0.1 + 0.2 = 0.30000000000000004 > 0.3 in floats; the set [-0.1, 0.3] is inside X and
    # inside the target: captured in 0 steps.
    case = _assess(
        """
        name: rounding
        model: {states: [x], inputs: [u], A: [[1]], B: [[1]]}
        constraints: {states: {lower: [-1], upper: [0.3]}, inputs: {lower: [-1], upper: [1]}}
        target: {lower: [-0.5], upper: [0.3]}
        initial: {center: [0.1], radius: 0.2}
        specification: {max_steps: 3}
        """
    )
    assert case.verdict == "tolerant" and case.capture.upper == 0


def test_plotted_basins_are_the_basins_of_the_verdict() -> None:
    # Truth: C_1 = {x : 2 x + u in [5, 6], |u| <= 1} = [2, 3.5] (the kernel [-1, 1] is not used).
    from ftceval.viability.evaluation import case_sets

    scenario = load_text(textwrap.dedent(UNSTABLE))
    sets = case_sets(scenario, scenario.cases[0], steps=1)
    basin = sets.basins[1]
    assert basin is not None
    lo, hi = basin.interval_hull()
    assert np.allclose([lo[0], hi[0]], [2.0, 3.5], atol=1e-6)


def test_every_piece_of_a_set_witness_is_in_the_json_and_rechecks() -> None:
    import json

    from ftceval.report.document import case_document
    from ftceval.sets import Zonotope
    from ftceval.viability import verify
    from ftceval.viability.evaluation import case_system

    scenario = load_text(textwrap.dedent(_integrators(5, [1.0] * 5, 0.25)))
    result = assess_scenario(scenario).cases[0]
    document = json.loads(json.dumps(case_document(result), allow_nan=False))
    pieces = document["witness"]["pieces"]
    assert len(pieces) == 2**5
    system = case_system(scenario, scenario.cases[0])
    target = (scenario.target.lower, scenario.target.upper)
    for piece in pieces:
        start = Zonotope(np.array(piece["center"]), np.array(piece["generators"]).reshape(5, -1))
        assert verify(system, start, np.array(piece["inputs"]), target) is not None
