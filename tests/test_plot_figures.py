"""Figures that do not mislead: clipped outlines, marked basins, notes, windows, limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from ftceval.plot import plot_replay, plot_sets
from ftceval.plot.figures import (
    basin_relations,
    capture_caption,
    clip_to_box,
    disturbance_caption,
    misleading_steps,
    outline,
    polygon_contains,
    robot_path,
)
from ftceval.replay import replay_case, replay_scenario
from ftceval.scenario import load_scenario, load_text
from ftceval.sets import ConstrainedZonotope, Zonotope
from ftceval.viability.evaluation import CaseSets
from ftceval.viability.kernel import KernelResult

from .strategies import at_most

DIVERGING = Path(__file__).parent / "replay-scenarios" / "unstable-lost.yaml"
SQUARE = np.array([[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]])
UNIT = (np.array([-1.0, -1.0]), np.array([1.0, 1.0]))


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2)


def test_clipping_to_the_box_keeps_exactly_the_part_inside() -> None:
    clipped = clip_to_box(SQUARE, *UNIT)
    assert _area(clipped) == 4.0
    assert np.all(np.abs(clipped) <= 1.0)
    assert clip_to_box(SQUARE + 10.0, *UNIT).shape == (0, 2)
    np.testing.assert_allclose(clip_to_box(SQUARE / 4, *UNIT), SQUARE / 4)


def test_polygon_contains_either_orientation_and_the_boundary() -> None:
    for polygon in (SQUARE, SQUARE[::-1]):
        assert polygon_contains(polygon, np.array([0.0, 0.0]))
        assert polygon_contains(polygon, np.array([2.0, 0.0]))
        assert not polygon_contains(polygon, np.array([2.5, 0.0]))


def test_a_projection_that_shows_the_start_inside_a_basin_missing_it_is_flagged() -> None:
    thin = Zonotope.from_bounds([-1, -1, -0.1], [1, 1, 0.1])  # misses z = 0.5
    thick = Zonotope.from_bounds([-1, -1, -1], [1, 1, 1])  # contains it
    start = Zonotope.point([0.0, 0.0, 0.5])
    relations = basin_relations([thin, None, thick], start)
    assert relations == ("misses", None, "contains")
    box = (np.full(3, -5.0), np.full(3, 5.0))
    assert misleading_steps([thin, None, thick], relations, start, (0, 1), box) == (0,)
    assert misleading_steps([thin, None, thick], relations, start, (0, 2), box) == ()


SCENARIO = """
name: three-panels-and-one
model:
  time: discrete
  states: [p, s]
  inputs: [f]
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  states: {lower: [-10, -3], upper: [10, 3]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - {name: weak, strategy: accommodation, inputs: {f: [-0.1, 0.1]}, window: [5, 10]}
  - {name: lost, strategy: reconfiguration, removed: [f]}
  - {name: half, strategy: effectiveness, effectiveness: {f: 0.5}}
target: {center: [0, 0], radius: 0.25}
initial: {point: [4, 0]}
specification: {max_steps: 4}
mpc: {horizon: 5, Q: [1, 1], R: [0.1], duration: 20}
"""


def _lines(ax: Axes) -> list[Line2D]:
    return list(ax.get_lines())


def test_set_panels_are_on_a_grid_clipped_marked_and_labelled() -> None:
    s = load_text(SCENARIO)
    box = Zonotope.from_bounds(s.states.lower, s.states.upper)
    wide = Zonotope.from_bounds([-20, -1], [20, 1])  # sticks out of X: must be clipped
    alive = CaseSets(KernelResult(box, "converged", 2, 2), (s.target.zonotope(), wide))
    empty = CaseSets(KernelResult(None, "empty", 3, 0), ())
    figure = plot_sets(s, s.cases, [alive, empty, alive, alive])
    panels = figure.axes[:4]
    rows = {round(ax.get_position().y0, 3) for ax in panels}
    assert len(rows) == 2  # four panels: three on the first row, one below
    texts = [t.get_text() for t in panels[1].texts]
    assert any("viability kernel empty" in t for t in texts)
    assert len(figure.legends) == 1 and all(ax.get_legend() is None for ax in panels)
    first = panels[0]
    outlines = [line for line in _lines(first) if line.get_zorder() == 2]
    assert {line.get_linestyle() for line in outlines} == {"--", "-"}  # misses C_0, in C_1
    for line in outlines:
        assert np.all(np.abs(line.get_xdata()) <= 10.0 + 1e-9)
    constraint = max(_lines(first), key=lambda line: line.get_zorder())
    assert constraint.get_linestyle() == "--" and constraint.get_zorder() > 2


def test_replay_figure_shades_only_real_windows_and_marks_the_deadline() -> None:
    s = load_text(SCENARIO)
    runs = replay_scenario(s)
    by_case = {r.case: r for r in runs}
    assert by_case["healthy"].window is None
    assert by_case["weak"].window == (5.0, 10.0) and by_case["weak"].deadline == 9.0
    assert by_case["lost"].window == (0.0, float(by_case["lost"].times[-1]))
    figure = plot_replay(s, runs)
    top = figure.axes[: len(runs)]  # first row: state p of every run
    spans = [sum(p.get_gid() == "fault-window" for p in ax.patches) for ax in top]
    assert spans == [0, 1, 0, 0]  # healthy: none; weak: its window; permanent: not shaded
    assert "fault 5-10 s" in top[1].get_title() and "throughout" in top[2].get_title()
    deadlines = [line for line in _lines(top[1]) if line.get_linestyle() == "-."]
    assert deadlines and deadlines[0].get_xdata()[0] == 9.0


def test_a_diverged_run_is_cut_and_its_axes_stay_near_the_constraints() -> None:
    s = load_scenario(DIVERGING)
    runs = replay_scenario(s)
    lost = runs[1]
    assert lost.status == "diverged" and np.all(np.isfinite(lost.states))
    assert len(lost.times) == lost.diverged_step + 1
    figure = plot_replay(s, runs)
    low, high = figure.axes[1].get_ylim()  # state x of the diverged run
    assert low >= -13 and high <= 13  # X is [-10, 10]; the run reached 290 before it stopped
    assert "diverged" in figure.axes[1].get_title()
    notes = [t.get_text() for t in figure.axes[1].texts if t.get_gid() == "off-scale"]
    assert len(notes) == 1 and notes[0].startswith("off scale: reaches")
    assert not [t for t in figure.axes[0].texts if t.get_gid() == "off-scale"]  # healthy


ROBOT = Path(__file__).resolve().parent.parent / "scenarios" / "robot" / "omega-faults.yaml"


def test_robot_path_inverts_kanayamas_error_so_the_robot_moves_as_a_unicycle() -> None:
    s = load_scenario(ROBOT)
    run = replay_case(s, s.case("omega-0.01"), start="timeline", steps=160)
    reference, actual = robot_path(s, run)
    ts = s.model.sample_time
    v, omega = run.inputs.T
    # the unicycle's own heading: theta_0 = theta_r(0) - e_theta(0), then T omega per step
    theta = np.concatenate([[0.0], np.cumsum(ts * omega)]) - run.states[0, 2]
    expected = ts * v[:, None] * np.stack([np.cos(theta[:-1]), np.sin(theta[:-1])], axis=1)
    # Euler on the error model, not on the unicycle: equal up to T^2 |omega| |e| terms
    small = np.abs(omega) * np.linalg.norm(run.states[:-1, :2], axis=1) < 0.3
    assert small.sum() > 100
    np.testing.assert_allclose(np.diff(actual, axis=0)[small], expected[small], atol=0.03)
    assert np.linalg.norm(reference[-1] - reference[0]) < 2 * 2.0  # on the 2 m circle


def test_a_replay_on_the_replay_disturbance_says_so_in_its_figure() -> None:
    s = load_scenario(ROBOT)
    timeline = replay_scenario(s, "omega-0.2")
    title = plot_replay(s, timeline).get_suptitle()
    assert "mpc.disturbance" in title and "assessment uses [1, 0]" in title
    analysis = replay_scenario(s, "omega-0.2", start="analysis")
    assert disturbance_caption(s, analysis) is None
    assert "mpc.disturbance" not in plot_replay(s, analysis).get_suptitle()


def test_set_panels_state_in_words_which_basin_first_holds_the_start() -> None:
    assert capture_caption(["misses", "misses", "contains"], True) == (
        "initial state first in C_k at k = 2"
    )
    assert capture_caption(["misses", "unknown", "contains"], False) == (
        "initial set first in C_k at k = 2 (unknown: 1)"
    )
    assert capture_caption([None, "misses"], True) == "initial state in no C_k, k <= 1 (proven)"
    assert "unknown: k = 1" in capture_caption(["misses", "unknown"], True)
    assert "not capturable" in capture_caption([], True)


HALF = ConstrainedZonotope.from_bounds([-1, -1], [1, 1]).intersect_halfspace([1, 1], 0.0)


def test_constrained_basins_and_kernels_are_drawn_exactly() -> None:
    """A constrained zonotope is drawn as its own polygon (the triangle of the half box),
    not as a zonotope enclosure (the box): its outline has the exact area, the kernel panel
    draws the constrained kernel, and the relations use its certified membership."""
    s = load_text(SCENARIO)
    box = (s.states.lower, s.states.upper)
    shape = outline(HALF, (0, 1), box)
    assert abs(_area(shape) - 2.0) < 1e-8
    kernel = KernelResult(Zonotope.from_bounds([-1, -1], [1, 1]), "converged", 3, 4, HALF)
    sets = CaseSets(kernel, (HALF, None))
    start = Zonotope.point([0.5, 0.4])  # in the box, not in the triangle
    assert basin_relations(sets.basins, start) == ("misses", None)
    figure = plot_sets(s, s.cases[:1], [sets])
    drawn = [line for line in _lines(figure.axes[0]) if line.get_zorder() == 2]
    assert len(drawn) == 1
    xy = np.column_stack([drawn[0].get_xdata(), drawn[0].get_ydata()])
    assert abs(_area(xy[:-1]) - 2.0) < 1e-8  # closed outline: first point repeated
    fills = [p for p in figure.axes[0].patches if p.get_alpha() == 0.15]
    assert fills and abs(_area(np.asarray(fills[0].get_xy())[:-1]) - 2.0) < 1e-8


@at_most(30)
@given(st.integers(1, 3), st.integers(0, 2**32 - 1))
def test_constrained_outline_contains_every_sampled_member(cuts: int, seed: int) -> None:
    """Members of a box cut by random half-planes (sampled, then kept if they satisfy
    every cut) lie in the drawn outline, and its vertices are members (not certified
    outside): the outline is the set's exact polygon."""
    rng = np.random.default_rng(seed)
    cz = ConstrainedZonotope.from_bounds([-1, -2], [3, 1])
    normals = rng.standard_normal((cuts, 2))
    offsets = rng.uniform(0.1, 1.0, cuts) + normals @ np.array([1.0, -0.5])
    for normal, offset in zip(normals, offsets, strict=True):
        cz = cz.intersect_halfspace(normal, float(offset))
    shape = outline(cz, (0, 1), (np.full(2, -10.0), np.full(2, 10.0)))
    samples = rng.uniform([-1, -2], [3, 1], (400, 2))
    members = samples[np.all(samples @ normals.T <= offsets, axis=1)]
    assert all(polygon_contains(shape, p, tol=1e-7) for p in members)
    assert not any(cz.membership(v).outside for v in shape)
