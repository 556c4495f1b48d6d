"""The independent oracle of the LTI capture tests: the horizon LP with the predictions
written out (dense, inputs and disturbances as variables), sharing no code with the sets."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from scipy.optimize import linprog

from ftceval.viability import System

Box = tuple[np.ndarray, np.ndarray]


def predictions(
    a: np.ndarray, drive: np.ndarray, steps: int
) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """``(j, Phi_j, Gamma_j)`` for j = 1..steps: ``x_j = Phi_j x0 + Gamma_j (w_0..w_{steps-1})``
    with ``Phi_j = A^j`` and ``Gamma_j`` the block row ``[A^(j-1) W .. W 0 ..]`` (``W`` = drive)."""
    n, m = drive.shape
    phi, gamma = np.eye(n), np.zeros((n, steps * m))
    for j in range(1, steps + 1):
        phi, gamma = a @ phi, a @ gamma
        gamma[:, (j - 1) * m : j * m] += drive
        yield j, phi, gamma


def horizon_feasible(system: System, x0: np.ndarray, steps: int, goal: Box) -> bool:
    """Is there an input (and disturbance: *exists-d*, design §1) sequence taking ``x0``
    into ``goal`` in exactly ``steps`` steps, every state in X?"""
    x_lo, x_hi = system.states
    if np.any(x0 < x_lo) or np.any(x0 > x_hi):
        return False
    end = (np.maximum(goal[0], x_lo), np.minimum(goal[1], x_hi))
    if steps == 0:
        return bool(np.all(x0 >= end[0]) and np.all(x0 <= end[1]))
    a, b, bd = (m[0] for m in system.model.discrete_matrices({}))
    drive, lower, upper = b, system.inputs[0], system.inputs[1]
    if system.model.n_disturbances:
        drive = np.hstack([b, bd])
        lower = np.concatenate([lower, system.disturbances[0]])
        upper = np.concatenate([upper, system.disturbances[1]])
    rows, rhs = [], []
    for j, phi, gamma in predictions(a, drive, steps):
        lo, hi = end if j == steps else (x_lo, x_hi)
        rows += [gamma, -gamma]
        rhs += [hi - phi @ x0, -(lo - phi @ x0)]
    result = linprog(
        np.zeros(steps * drive.shape[1]),
        A_ub=np.vstack(rows),
        b_ub=np.concatenate(rhs),
        bounds=list(zip(np.tile(lower, steps), np.tile(upper, steps), strict=True)),
        method="highs",
    )
    return bool(result.status == 0)
