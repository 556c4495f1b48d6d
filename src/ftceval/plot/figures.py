"""Set figures (the paper's Figs. 2, 3, 7, 11, 12) and replay figures (Figs. 4, 5, 8-10)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..replay import ReplayResult
from ..scenario import Case, Scenario
from ..sets import ConstrainedZonotope, Zonotope, polygon
from ..viability.evaluation import CaseSets

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9})
    return plt


def _label(scenario: Scenario, index: int) -> str:
    name = scenario.model.states[index]
    unit = scenario.model.units.get(name)
    return f"{name} [{unit}]" if unit else name


Polygon = np.ndarray  # (k, 2) vertices of a convex polygon, in order

MAX_COLUMNS = 3
CONSTRAINT_STYLE: dict[str, Any] = {"color": "0.15", "linestyle": "--", "linewidth": 1.1}
BASIN_LINES = {"contains": "-", "misses": "--", "unknown": ":"}


def clip_to_box(polygon: Polygon, lower: np.ndarray, upper: np.ndarray) -> Polygon:
    """Sutherland-Hodgman clipping of a convex polygon to the rectangle ``[lower, upper]``
    (both 2-vectors); an empty result has shape (0, 2). The projection of ``C ∩ X`` lies in
    ``proj(C) ∩ proj(X)``, so the clipped outline still over-approximates it."""
    points = [np.asarray(p, dtype=float) for p in polygon]
    for axis in (0, 1):
        for bound, sign in ((lower[axis], 1.0), (upper[axis], -1.0)):
            kept: list[np.ndarray] = []
            for i, current in enumerate(points):
                previous = points[i - 1]
                inside_now = sign * (current[axis] - bound) >= 0
                inside_before = sign * (previous[axis] - bound) >= 0
                if inside_now != inside_before:
                    share = (bound - previous[axis]) / (current[axis] - previous[axis])
                    kept.append(previous + share * (current - previous))
                if inside_now:
                    kept.append(current)
            points = kept
            if not points:
                return np.zeros((0, 2))
    return np.array(points)


def polygon_contains(polygon: Polygon, point: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether ``point`` lies in the convex polygon (either orientation; boundary counts)."""
    if len(polygon) < 3:
        return False
    edges = np.roll(polygon, -1, axis=0) - polygon
    to_point = point - polygon
    cross = edges[:, 0] * to_point[:, 1] - edges[:, 1] * to_point[:, 0]
    scale = tol * max(1.0, float(np.max(np.abs(polygon))))
    return bool(np.all(cross >= -scale) or np.all(cross <= scale))


Drawable = Zonotope | ConstrainedZonotope


def basin_relations(basins: Sequence[Drawable | None], initial: Zonotope) -> tuple[str | None, ...]:
    """Per basin (zonotope or constrained zonotope): ``"contains"`` (certified),
    ``"misses"`` (certified: the initial point or set is not inside), ``"unknown"``, or
    ``None`` for a basin proven empty. One LP each."""
    point = initial.remove_zero_generators().n_generators == 0
    relations: list[str | None] = []
    for basin in basins:
        if basin is None:
            relations.append(None)
        elif point:
            membership = basin.membership(initial.center).status
            relations.append({"inside": "contains", "outside": "misses"}.get(membership, "unknown"))
        else:
            containment = basin.contains(initial).status
            relations.append(
                {"contained": "contains", "not_contained": "misses"}.get(containment, "unknown")
            )
    return tuple(relations)


def capture_caption(relations: Sequence[str | None], point: bool) -> str:
    """Which drawn basin first contains the initial state (or set), from the certified
    ``relations`` of :func:`basin_relations`: the figure's answer in words, so that nobody
    has to tell line styles apart."""
    start = "initial state" if point else "initial set"
    last = len(relations) - 1
    first = next((k for k, r in enumerate(relations) if r == "contains"), None)
    unknown = [
        k for k, r in enumerate(relations) if r == "unknown" and (first is None or k < first)
    ]
    listed = ", ".join(map(str, unknown))
    if not relations:
        return f"no basins: the {start} is not capturable"
    if first is not None:
        return f"{start} first in C_k at k = {first}" + (f" (unknown: {listed})" if unknown else "")
    if unknown:
        return f"{start} in no C_k proven (k <= {last}); unknown: k = {listed}"
    return f"{start} in no C_k, k <= {last} (proven)"


def outline(z: Drawable, dims: tuple[int, int], box: tuple[np.ndarray, np.ndarray]) -> Polygon:
    """The projection of ``z`` on ``dims``, clipped to the state box: a zonotope's exact
    vertices, or a constrained zonotope's exact polygon (design §6: support LPs with
    certified edges, :func:`ftceval.sets.polygon`; its vertices are points of the set, and
    the set extends beyond them by at most the polygon's certified ``gap``, about 1e-9
    relative). An empty set has no outline."""
    index = list(dims)
    projected = z.project(index)
    vertices = (
        polygon(projected).vertices
        if isinstance(projected, ConstrainedZonotope)
        else projected.vertices_2d()
    )
    return clip_to_box(vertices, box[0][index], box[1][index])


def misleading_steps(
    basins: Sequence[Drawable | None],
    relations: Sequence[str | None],
    initial: Zonotope,
    dims: tuple[int, int],
    box: tuple[np.ndarray, np.ndarray],
    outlines: Sequence[Polygon | None] | None = None,
) -> tuple[int, ...]:
    """The steps ``k`` whose drawn (projected, clipped) outline encloses the projected centre
    of the initial set although ``C_k`` is proven not to contain it: the 2-D figure would
    suggest the opposite of the n-D answer. ``outlines``: the drawn ones, if already
    computed (:func:`outline` of each basin; a constrained one costs support LPs)."""
    centre = initial.center[list(dims)]
    drawn = outlines or [None if b is None else outline(b, dims, box) for b in basins]
    return tuple(
        k
        for k, (shape, relation) in enumerate(zip(drawn, relations, strict=True))
        if shape is not None and relation == "misses" and polygon_contains(shape, centre)
    )


def _draw(ax: Any, polygon: Polygon, fill: bool = False, **style: Any) -> None:
    if len(polygon) == 0:
        return
    closed = np.vstack([polygon, polygon[:1]])
    if fill:
        ax.fill(closed[:, 0], closed[:, 1], **style)
    else:
        ax.plot(closed[:, 0], closed[:, 1], **style)


def _grid(plt: Any, panels: int, width: float, height: float) -> tuple[Any, list[Any]]:
    """A figure with ``panels`` axes on at most :data:`MAX_COLUMNS` columns (spare axes
    removed)."""
    columns = min(MAX_COLUMNS, max(panels, 1))
    rows = -(-panels // columns)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(width * columns + 1.0, height * rows + 1.0),
        squeeze=False,
        layout="constrained",
    )
    flat = list(axes.ravel())
    for spare in flat[panels:]:
        spare.remove()
    return fig, flat[:panels]


def _legend_handles(point: bool) -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    grey = "0.35"
    return [
        Line2D([], [], label="state constraints", **CONSTRAINT_STYLE),
        Patch(color="tab:blue", alpha=0.15, label="viability kernel"),
        Line2D([], [], color=grey, linestyle="-", label="C_k contains the initial state"),
        Line2D([], [], color=grey, linestyle="--", label="C_k proven not to contain it"),
        Line2D([], [], color=grey, linestyle=":", label="C_k containment unknown"),
        Patch(color="tab:green", alpha=0.8, label="target"),
        Line2D([], [], color="tab:red", marker="o", linestyle="", label="initial state")
        if point
        else Patch(color="tab:red", alpha=0.9, label="initial set"),
    ]


def plot_sets(
    scenario: Scenario,
    cases: Sequence[Case],
    sets: Sequence[CaseSets],
    dims: tuple[int, int] = (0, 1),
    verdicts: Sequence[str] | None = None,
) -> Figure:
    """One axes per case (at most three per row): the kernel, the basins ``C_0..C_k``
    clipped to the state box (colour = step; solid when ``C_k`` contains the initial
    state/set, dashed when proven not to, dotted when unknown), the target, the initial set,
    and the state constraints on top, projected on the state coordinates ``dims``. An empty
    kernel is written in its panel; a projection that shows the initial state inside outlines
    of basins that do not contain it gets a note under its panel. One legend, outside."""
    plt = _pyplot()
    from matplotlib import cm, colors

    fig, axes = _grid(plt, len(cases), 4.2, 3.8)
    steps = max((len(s.basins) for s in sets), default=1)
    norm = colors.Normalize(vmin=0, vmax=max(steps - 1, 1))
    cmap = plt.get_cmap("viridis")
    box = (scenario.states.lower, scenario.states.upper)
    index = list(dims)
    whole = Zonotope.from_bounds(*box)
    point = True
    for k, (ax, case, s) in enumerate(zip(axes, cases, sets, strict=True)):
        initial = case.initial.zonotope()
        point = point and initial.n_generators == 0
        if s.kernel.viable is not None:
            _draw(ax, outline(s.kernel.viable, dims, box), True, color="tab:blue", alpha=0.15)
        else:
            ax.text(
                0.5,
                0.5,
                "viability kernel empty\n(proven): no basins",
                transform=ax.transAxes,
                ha="center",
                va="center",
                color="tab:red",
                fontsize=10,
                zorder=6,
            )
        relations = basin_relations(s.basins, initial)
        outlines = [None if b is None else outline(b, dims, box) for b in s.basins]
        for step, (shape, relation) in enumerate(zip(outlines, relations, strict=True)):
            if shape is not None and relation is not None:
                _draw(
                    ax,
                    shape,
                    color=cmap(norm(step)),
                    linewidth=1.2,
                    linestyle=BASIN_LINES[relation],
                    zorder=2,
                )
        target = outline(scenario.target.zonotope(), dims, box)
        _draw(ax, target, True, color="tab:green", alpha=0.8, zorder=3)
        _draw(ax, target, color="tab:green", linewidth=1.5, zorder=3)  # visible when thin
        if initial.n_generators:
            _draw(
                ax, initial.project(index).vertices_2d(), True, color="tab:red", alpha=0.9, zorder=4
            )
        # the centre marked too: a small initial set would be a speck
        ax.plot(
            *initial.center[index],
            "o",
            color="tab:red",
            ms=5 if initial.n_generators == 0 else 3,
            zorder=4,
        )
        _draw(ax, whole.project(index).vertices_2d(), zorder=5, **CONSTRAINT_STYLE)
        misleading = misleading_steps(s.basins, relations, initial, dims, box, outlines)
        if misleading:
            listed = ", ".join(str(m) for m in misleading)
            ax.annotate(
                f"projection: the initial state looks inside C_k for k = {listed},\n"
                "which do not contain it in the full state space",
                xy=(0.5, -0.2),
                xycoords="axes fraction",
                ha="center",
                va="top",
                fontsize=7,
                color="tab:red",
            )
        title = case.name if verdicts is None else f"{case.name}: {verdicts[k]}"
        ax.set_title(f"{title}\n{capture_caption(relations, initial.n_generators == 0)}")
        ax.set_xlabel(_label(scenario, dims[0]))
        ax.set_ylabel(_label(scenario, dims[1]))
        margin = 0.05 * (box[1][index] - box[0][index])
        ax.set_xlim(box[0][dims[0]] - margin[0], box[1][dims[0]] + margin[0])
        ax.set_ylim(box[0][dims[1]] - margin[1], box[1][dims[1]] + margin[1])
    fig.legend(handles=_legend_handles(point), loc="outside lower center", ncols=4, fontsize=7)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, label="capture step k")
    fig.suptitle(f"{scenario.name}: viability kernel and capture basins C_k")
    return cast("Figure", fig)


TRACKING_STATES = ("ex", "ey", "eth")
TRACKING_REFERENCE = ("vr", "omegar")


def is_tracking_error_model(scenario: Scenario) -> bool:
    """The robot's tracking-error form (Eq. (22)-(24)): states ``ex, ey, eth`` and the
    reference speeds ``vr, omegar`` as disturbances."""
    model = scenario.model
    return model.states == TRACKING_STATES and model.disturbances == TRACKING_REFERENCE


def robot_path(scenario: Scenario, result: ReplayResult) -> tuple[np.ndarray, np.ndarray]:
    """Reference and actual positions (K+1, 2) from the error trajectory: the reference
    integrates the unicycle (21) with the run's reference speeds ``(v_r, omega_r)`` (its
    disturbances, sample by sample), and Kanayama's error (22),
    ``[e_x, e_y] = R(theta) (p_r - p)``, ``e_theta = theta_r - theta``, is inverted:
    ``theta = theta_r - e_theta``, ``p = p_r - R(theta)' [e_x, e_y]``. So the robot's heading
    changes by exactly ``T omega`` per step, whatever the reference does."""
    ts = scenario.model.sample_time
    vr, omegar = result.disturbances.T
    theta_r = np.concatenate([[0.0], np.cumsum(omegar * ts)])
    steps = vr[:, None] * ts * np.stack([np.cos(theta_r[:-1]), np.sin(theta_r[:-1])], axis=1)
    reference = np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])
    ex, ey, eth = result.states.T
    theta = theta_r - eth
    actual = reference - np.stack(
        [np.cos(theta) * ex - np.sin(theta) * ey, np.sin(theta) * ex + np.cos(theta) * ey], axis=1
    )
    return reference, actual


def _limits(
    values: np.ndarray, lower: float, upper: float, extra: Sequence[float]
) -> tuple[float, float]:
    """The data range (with ``extra`` values such as the target band), clamped to the
    constraint interval widened by 10 %: a diverging run cannot stretch the axis."""
    margin = 0.1 * (upper - lower) if upper > lower else 1.0
    finite_values = values[np.isfinite(values)]
    low = min([*finite_values.tolist(), *extra], default=lower)
    high = max([*finite_values.tolist(), *extra], default=upper)
    low, high = max(low, lower - margin), min(high, upper + margin)
    pad = 0.05 * (high - low) if high > low else max(abs(high), 1.0) * 0.05
    return low - pad, high + pad


def _off_scale_note(ax: Any, values: np.ndarray) -> None:
    """Say so in the panel when the (clamped) axis hides part of a run, with its extreme."""
    low, high = ax.get_ylim()
    finite_values = values[np.isfinite(values)]
    hidden = finite_values[(finite_values < low) | (finite_values > high)]
    if hidden.size:
        extreme = float(hidden[np.argmax(np.abs(hidden))])
        ax.text(
            0.98,
            0.94,
            f"off scale: reaches {extreme:.3g}",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=7,
            color="tab:red",
            gid="off-scale",
        )


def _time_markers(ax: Any, result: ReplayResult) -> None:
    """Fault window (only when it is one), deadline, divergence."""
    end_time = float(result.times[-1])
    if result.window is not None and not (result.window[0] <= 0 and result.window[1] >= end_time):
        ax.axvspan(*result.window, color="tab:red", alpha=0.1, zorder=0, gid="fault-window")
    if result.deadline <= end_time:
        ax.axvline(result.deadline, color="tab:purple", linestyle="-.", linewidth=1, zorder=5)
    if result.diverged_step is not None:
        ax.axvline(end_time, color="tab:red", linewidth=1.5, zorder=5)


def _replay_legend() -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [
        Line2D([], [], color="tab:blue", label="state"),
        Line2D([], [], color="0.6", linewidth=1, label="healthy run"),
        Patch(color="tab:green", alpha=0.2, label="target"),
        Line2D([], [], label="state / healthy input bounds", **CONSTRAINT_STYLE),
        Line2D([], [], color="tab:red", marker="x", linestyle="", label="constraint violated"),
        Line2D([], [], color="tab:orange", label="applied input"),
        Line2D([], [], color="tab:red", linestyle=":", label="faulty input bounds"),
        Patch(color="tab:red", alpha=0.1, label="fault window"),
        Line2D([], [], color="tab:purple", linestyle="-.", label="deadline (clock + max_steps T)"),
        Line2D([], [], color="tab:red", linewidth=1.5, label="diverged: run stopped"),
    ]


def _title(result: ReplayResult) -> str:
    """The run's fault schedule, and its divergence if it diverged."""
    schedule = _schedule_text(result)
    if result.status == "diverged":
        return f"{schedule}, diverged at step {result.diverged_step}"
    return schedule


def _schedule_text(result: ReplayResult) -> str:
    if result.window is None:
        if result.case == "healthy":
            return f"{result.case}: no fault"
        return f"{result.case}: from E0, fault over" if result.start == "analysis" else result.case
    start, end = result.window
    if start <= 0 and end >= float(result.times[-1]):
        return f"{result.case}: fault throughout"
    return f"{result.case}: fault {start:g}-{end:g} s"


def plot_replay(scenario: Scenario, results: Sequence[ReplayResult]) -> Figure:
    """States and inputs over time, one column per run (Figs. 4-5, 8-9): the target band,
    the state constraints (violations marked), the healthy run in grey for comparison, the
    fault window shaded where there is one, the faulty input bounds while they act, the
    deadline and a divergence; axes limited to the constraint box (with margin). For the
    robot's tracking-error model, also the x-y path against the reference (Fig. 10), red
    while the fault acts. A run on the replay's own disturbance (``mpc.disturbance``) says
    so under the title (:func:`disturbance_caption`)."""
    plt = _pyplot()
    model = scenario.model
    path = is_tracking_error_model(scenario)
    rows = model.n_states + model.n_inputs + (1 if path else 0)
    fig, axes = plt.subplots(
        rows,
        len(results),
        figsize=(4.2 * len(results), 1.7 * rows + 1.2),
        squeeze=False,
        layout="constrained",
    )
    healthy = next((r for r in results if r.case == "healthy"), None)
    lower, upper = scenario.states.lower, scenario.states.upper
    for col, result in enumerate(results):
        case = scenario.case(result.case)
        overlay = healthy if healthy is not None and healthy is not result else None
        for i in range(model.n_states):
            ax = axes[i][col]
            if overlay is not None:
                ax.plot(overlay.times, overlay.states[:, i], color="0.6", linewidth=1)
            ax.plot(result.times, result.states[:, i], color="tab:blue")
            bad = (result.states[:, i] < lower[i]) | (result.states[:, i] > upper[i])
            ax.plot(result.times[bad], result.states[bad, i], "x", color="tab:red", ms=4)
            ax.axhspan(
                scenario.target.lower[i], scenario.target.upper[i], color="tab:green", alpha=0.2
            )
            for bound in (lower[i], upper[i]):
                ax.axhline(bound, zorder=4, **CONSTRAINT_STYLE)
            band = (scenario.target.lower[i], scenario.target.upper[i])
            shown = (
                result.states[:, i]
                if overlay is None
                else np.concatenate([result.states[:, i], overlay.states[:, i]])
            )
            ax.set_ylim(*_limits(shown, lower[i], upper[i], band))
            _off_scale_note(ax, result.states[:, i])
            ax.set_ylabel(_label(scenario, i))
        for j in range(model.n_inputs):
            ax = axes[model.n_states + j][col]
            held = np.append(result.inputs[:, j], result.inputs[-1:, j])  # to the last sample
            ax.step(result.times[: len(held)], held, where="post", color="tab:orange")
            u_lo, u_hi = scenario.inputs.lower[j], scenario.inputs.upper[j]
            for bound in (u_lo, u_hi):
                ax.axhline(bound, zorder=4, **CONSTRAINT_STYLE)
            if result.window is not None:
                start, end = result.window
                stop = min(end, float(result.times[-1]))
                for bound in (case.fault_inputs.lower[j], case.fault_inputs.upper[j]):
                    ax.hlines(bound, start, stop, color="tab:red", linestyle=":", zorder=4)
            ax.set_ylim(*_limits(result.inputs[:, j], u_lo, u_hi, (u_lo, u_hi)))
            name = model.inputs[j]
            unit = model.units.get(name)
            ax.set_ylabel(f"{name} [{unit}]" if unit else name)
        time_rows = axes[: model.n_states + model.n_inputs, col]
        for row in time_rows:
            _time_markers(row, result)
            row.set_xlim(0, max(float(result.times[-1]), model.sample_time))
        axes[0][col].set_title(_title(result))
        time_rows[-1].set_xlabel("time [s]")
        if path:
            reference, actual = robot_path(scenario, result)
            ax = axes[-1][col]
            ax.plot(reference[:, 0], reference[:, 1], "--", color="0.4", label="reference")
            ax.plot(actual[:, 0], actual[:, 1], color="tab:blue", label="robot")
            if result.window is not None:
                acting = (result.times >= result.window[0]) & (result.times <= result.window[1])
                ax.plot(*actual[acting].T, color="tab:red", linewidth=2, label="while faulty")
            reach = float(np.max(np.abs(np.concatenate([lower[:2], upper[:2]]))))
            low, high = reference.min(axis=0) - reach, reference.max(axis=0) + reach
            shown = np.clip(actual, low, high)
            x_lim = _limits(shown[:, 0], low[0], high[0], reference[:, 0].tolist())
            y_lim = _limits(shown[:, 1], low[1], high[1], reference[:, 1].tolist())
            ax.set_xlim(*x_lim)
            ax.set_ylim(*y_lim)
            spans = sorted((x_lim[1] - x_lim[0], y_lim[1] - y_lim[0]))
            if spans[1] <= 4 * spans[0]:  # a circle should look round; a line need not
                ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.legend(fontsize=7, loc="best")
    fig.legend(handles=_replay_legend(), loc="outside lower center", ncols=5, fontsize=7)
    starts = {"timeline": "full timeline", "analysis": "from the analysis' initial state"}
    title = f"{scenario.name}: closed-loop replay ({starts[results[0].start]})"
    caption = disturbance_caption(scenario, results)
    fig.suptitle(title if caption is None else f"{title}\n{caption}")
    return cast("Figure", fig)


def _vector(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def disturbance_caption(scenario: Scenario, results: Sequence[ReplayResult]) -> str | None:
    """A line saying that the runs use the replay's own disturbance (``mpc.disturbance``),
    not the assessment's; ``None`` when they use the assessment's."""
    run = next((r for r in results if r.disturbance_source == "mpc.disturbance"), None)
    if run is None:
        return None
    names = ", ".join(scenario.model.disturbances)
    changed = np.any(np.diff(run.disturbances, axis=0) != 0, axis=1)
    values = run.disturbances[np.concatenate([[True], changed])]
    shown = " then ".join(_vector(v) for v in values[:3]) + (" ..." if len(values) > 3 else "")
    middle = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
    return (
        f"replay disturbance ({names}) = {shown} from mpc.disturbance; "
        f"the assessment uses {_vector(middle)}"
    )


def save(fig: Figure, path: str) -> None:
    """Write PNG, SVG or PDF by the file's extension, then free the figure."""
    plt = _pyplot()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
