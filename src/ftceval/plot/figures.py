"""Set figures (the paper's Figs. 2, 3, 7, 11, 12) and replay figures (Figs. 4, 5, 8-10)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..replay import ReplayResult
from ..scenario import Case, Scenario
from ..sets import Zonotope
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


def _polygon(ax: Any, z: Zonotope, dims: tuple[int, int], **style: Any) -> None:
    vertices = z.project(list(dims)).vertices_2d()
    closed = np.vstack([vertices, vertices[:1]])
    if style.pop("fill", False):
        ax.fill(closed[:, 0], closed[:, 1], **style)
    else:
        ax.plot(closed[:, 0], closed[:, 1], **style)


def plot_sets(
    scenario: Scenario,
    cases: Sequence[Case],
    sets: Sequence[CaseSets],
    dims: tuple[int, int] = (0, 1),
    verdicts: Sequence[str] | None = None,
) -> Figure:
    """One axes per case: the state constraints, the kernel, the basins ``C_0..C_k``
    (outlines coloured by step, with a colour bar), the target and the initial set,
    projected on the state coordinates ``dims``."""
    plt = _pyplot()
    from matplotlib import cm, colors

    n = len(cases)
    fig, axes = plt.subplots(
        1, n, figsize=(4.2 * n + 0.8, 4.0), squeeze=False, layout="constrained"
    )
    steps = max((len(s.basins) for s in sets), default=1)
    norm = colors.Normalize(vmin=0, vmax=max(steps - 1, 1))
    cmap = plt.get_cmap("viridis")
    for k, (ax, case, s) in enumerate(zip(axes[0], cases, sets, strict=True)):
        box = Zonotope.from_bounds(scenario.states.lower, scenario.states.upper)
        _polygon(ax, box, dims, color="0.3", linestyle="--", linewidth=1, label="state constraints")
        if s.kernel.kernel is not None:
            _polygon(
                ax,
                s.kernel.kernel,
                dims,
                color="tab:blue",
                alpha=0.12,
                fill=True,
                label="viability kernel",
            )
        for step, basin in enumerate(s.basins):
            if basin is not None:
                _polygon(ax, basin, dims, color=cmap(norm(step)), linewidth=1.2)
        _polygon(
            ax,
            scenario.target.zonotope(),
            dims,
            color="tab:green",
            fill=True,
            alpha=0.8,
            label="target",
        )
        initial = case.initial.zonotope()
        if initial.n_generators:
            _polygon(ax, initial, dims, color="tab:red", fill=True, alpha=0.9, label="initial set")
        else:
            point = initial.center[list(dims)]
            ax.plot(point[0], point[1], "o", color="tab:red", label="initial state")
        title = case.name if verdicts is None else f"{case.name}: {verdicts[k]}"
        ax.set_title(title)
        ax.set_xlabel(_label(scenario, dims[0]))
        ax.set_ylabel(_label(scenario, dims[1]))
    axes[0][0].legend(loc="best", fontsize=7)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes[0]), label="capture step k")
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
    integrates the unicycle (21) with the (fixed) reference speeds, and Eq. (22) is inverted,
    ``p = p_r + R(theta)' [e_x, e_y]`` with ``theta = theta_r + e_theta``."""
    vr, omegar = (scenario.disturbances.lower + scenario.disturbances.upper) / 2
    ts = scenario.model.sample_time
    k = np.arange(len(result.times))
    theta_r = omegar * ts * k
    reference = np.zeros((len(k), 2))
    for i in range(1, len(k)):
        reference[i] = reference[i - 1] + vr * ts * np.array(
            [np.cos(theta_r[i - 1]), np.sin(theta_r[i - 1])]
        )
    ex, ey, eth = result.states.T
    theta = theta_r + eth
    actual = reference + np.stack(
        [np.cos(theta) * ex - np.sin(theta) * ey, np.sin(theta) * ex + np.cos(theta) * ey], axis=1
    )
    return reference, actual


def plot_replay(scenario: Scenario, results: Sequence[ReplayResult]) -> Figure:
    """States and inputs over time, one column per run: the target band, the fault window
    shaded, the healthy (grey dashed) and faulty (red dotted) input bounds; for the robot's
    tracking-error model, also the x-y path against the reference (Fig. 10)."""
    plt = _pyplot()
    model = scenario.model
    path = is_tracking_error_model(scenario)
    rows = model.n_states + model.n_inputs + (1 if path else 0)
    fig, axes = plt.subplots(
        rows, len(results), figsize=(4.2 * len(results), 1.7 * rows + 0.6), squeeze=False
    )
    for col, result in enumerate(results):
        case = scenario.case(result.case)
        for i in range(model.n_states):
            ax = axes[i][col]
            ax.plot(result.times, result.states[:, i], color="tab:blue")
            ax.axhspan(
                scenario.target.lower[i], scenario.target.upper[i], color="tab:green", alpha=0.2
            )
            ax.set_ylabel(_label(scenario, i))
        for j in range(model.n_inputs):
            ax = axes[model.n_states + j][col]
            ax.step(result.times[:-1], result.inputs[:, j], where="post", color="tab:orange")
            for bound in (scenario.inputs.lower[j], scenario.inputs.upper[j]):
                ax.axhline(bound, color="0.4", linestyle="--", linewidth=0.8)
            for bound in (case.fault_inputs.lower[j], case.fault_inputs.upper[j]):
                ax.axhline(bound, color="tab:red", linestyle=":", linewidth=0.8)
            name = model.inputs[j]
            unit = model.units.get(name)
            ax.set_ylabel(f"{name} [{unit}]" if unit else name)
        start, end = result.window
        time_rows = axes[: model.n_states + model.n_inputs, col]
        for row in time_rows:
            if end > start:
                row.axvspan(start, end, color="tab:red", alpha=0.08)
        axes[0][col].set_title(f"{result.case}")
        time_rows[-1].set_xlabel("time [s]")
        if path:
            reference, actual = robot_path(scenario, result)
            ax = axes[-1][col]
            ax.plot(reference[:, 0], reference[:, 1], "--", color="0.4", label="reference")
            ax.plot(actual[:, 0], actual[:, 1], color="tab:blue", label="robot")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.legend(fontsize=7)
    fig.suptitle(f"{scenario.name}: closed-loop replay (fault window shaded)")
    fig.tight_layout()
    return cast("Figure", fig)


def save(fig: Figure, path: str) -> None:
    """Write PNG, SVG or PDF by the file's extension, then free the figure."""
    plt = _pyplot()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
