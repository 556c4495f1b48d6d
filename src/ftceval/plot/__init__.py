"""Figures of kernels, capture basins and replays (matplotlib, Agg backend, imported lazily
inside the functions so that importing this package costs nothing)."""

from .figures import plot_replay, plot_sets, save

__all__ = ["plot_replay", "plot_sets", "save"]
