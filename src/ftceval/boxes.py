"""The one axis-aligned box of the package: ``[lower, upper]`` in R^n (design §1: the
constraint sets X, U, D, the target and the initial sets are boxes).

A :class:`Box` is a named pair, so the set code that reads a box as ``lo, hi = box`` or
``box[0]`` takes it unchanged, and a plain ``(lower, upper)`` tuple of arrays is read the
same way.

>>> import numpy as np
>>> box = Box(np.array([0.0, -1.0]), np.array([2.0, 1.0]))
>>> box.center.tolist(), box.is_point, box.contains(np.array([1.0, 0.5]))
([1.0, 0.0], False, True)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .sets import Zonotope


class Box(NamedTuple):
    """An axis-aligned box ``[lower, upper]`` (a point when they coincide)."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def center(self) -> np.ndarray:
        return np.asarray((self.lower + self.upper) / 2, dtype=np.float64)

    @property
    def is_point(self) -> bool:
        return bool(np.all(self.lower == self.upper))

    def zonotope(self) -> Zonotope:
        """The box as a zonotope (exact: one generator per non-degenerate axis)."""
        return Zonotope.from_bounds(self.lower, self.upper)

    def contains(self, x: np.ndarray, margin: float = 0.0) -> bool:
        """Whether ``lower + margin <= x <= upper - margin`` (a strict check for witnesses)."""
        return bool(np.all(x >= self.lower + margin) and np.all(x <= self.upper - margin))
