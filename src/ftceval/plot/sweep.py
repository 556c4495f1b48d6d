"""Sweep figures: capture steps against severity, and the severity × max_steps map."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

from ..sweep import SweepMap, SweepResult
from .figures import _pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

VERDICT_COLOURS = {"tolerant": "#2ca02c", "inconclusive": "#ffbf00", "not_tolerant": "#d62728"}


def plot_sweep(result: SweepResult) -> Figure:
    """``[lower, upper]`` against the swept value as step curves, the band between the two
    proofs shaded, the specification's ``max_steps`` as a line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    points = sorted(result.points, key=lambda p: p.value)
    values = np.array([p.value for p in points])
    cap = (
        max([p.upper or 0 for p in points] + [p.lower or 0 for p in points] + [result.max_steps])
        + 1
    )
    lower = np.array([cap if p.lower is None else p.lower for p in points], dtype=float)
    upper = np.array([cap if p.upper is None else p.upper for p in points], dtype=float)
    ax.step(values, lower, where="mid", color="#1f77b4", label="lower bound (proven)")
    ax.step(values, upper, where="mid", color="#ff7f0e", ls="--", label="upper bound (witness)")
    for p in points:
        ax.plot(
            p.value,
            p.lower if p.lower is not None else cap,
            "o",
            color=VERDICT_COLOURS[p.verdict],
            ms=5,
        )
    ax.axhline(result.max_steps, color="k", lw=0.8, ls=":", label=f"max_steps = {result.max_steps}")
    if result.band is not None:
        a, b = sorted(result.band)
        ax.axvspan(a, b, color="#ffbf00", alpha=0.25, label="critical value lies here")
    axis = result.axis
    ax.set_xlabel(f"{axis.input} {axis.kind} ({axis.fault})")
    ax.set_ylabel("minimum capture steps")
    ax.set_title(f"{result.scenario}: severity sweep ({result.method}); {cap} = beyond the scan")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    return cast("Figure", fig)


def plot_sweep_map(result: SweepMap) -> Figure:
    """Verdict per severity value (x) and ``max_steps`` (y)."""
    plt = _pyplot()
    from matplotlib.colors import ListedColormap

    order = ["not_tolerant", "inconclusive", "tolerant"]
    grid = np.array([[order.index(v) for v in row] for row in result.verdicts], dtype=float).T
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.pcolormesh(
        _edges(np.array(result.values)),
        _edges(np.array(result.steps, dtype=float)),
        grid,
        cmap=ListedColormap([VERDICT_COLOURS[v] for v in order]),
        vmin=-0.5,
        vmax=2.5,
        shading="flat",
    )
    handles = [plt.Rectangle((0, 0), 1, 1, color=VERDICT_COLOURS[v]) for v in order]
    ax.legend(handles, order, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_xlabel(f"{result.axis.input} {result.axis.kind} ({result.axis.fault})")
    ax.set_ylabel("max_steps")
    ax.set_title(f"{result.scenario}: verdict map")
    fig.tight_layout()
    return cast("Figure", fig)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted or reverse-sorted centres."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mids = (centres[1:] + centres[:-1]) / 2
    return np.concatenate([[2 * centres[0] - mids[0]], mids, [2 * centres[-1] - mids[-1]]])
