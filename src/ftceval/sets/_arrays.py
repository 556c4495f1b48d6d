"""Validation helpers shared by the set classes: finite, correctly shaped, read-only arrays,
the shape that zonotopes and constrained zonotopes share (:class:`GeneratorShape`), and the
status predicates of the certified test results (:class:`StatusFlag`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class StatusFlag:
    """A read-only attribute of a result with a ``status``: whether the status is ``value``
    (``inside = StatusFlag("inside")`` on a membership answer)."""

    def __init__(self, value: str) -> None:
        self.value = value

    def __get__(self, result: Any, owner: type | None = None) -> bool:
        return bool(result.status == self.value)


class GeneratorShape:
    """The shape of a set ``{c + G xi}`` with centre ``c`` (n,) and generators ``G`` (n, g)
    (design §3, §6), shared by :class:`~ftceval.sets.Zonotope` and
    :class:`~ftceval.sets.ConstrainedZonotope`."""

    center: FloatArray
    generators: FloatArray

    # numpy must defer ``M @ Z`` and ``v + Z`` to the set instead of broadcasting over it.
    __array_ufunc__ = None

    @property
    def dim(self) -> int:
        """Dimension ``n`` of the ambient space."""
        return int(self.center.shape[0])

    @property
    def n_generators(self) -> int:
        """Number of generators ``g`` (columns of ``G``; the order of a zonotope is
        ``g / n``)."""
        return int(self.generators.shape[1])


def frozen_array(value: ArrayLike, name: str, ndim: int) -> FloatArray:
    """Return ``value`` as a read-only float64 array with ``ndim`` dimensions.

    Raises:
        ValueError: if the value is not numeric, has another number of dimensions, or holds
            NaN or an infinity.
    """
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be numeric: {error}") from None
    if array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or Inf)")
    array.setflags(write=False)
    return array


def as_vector(value: ArrayLike, name: str, dim: int | None = None) -> FloatArray:
    """A finite 1-D float vector, optionally of length ``dim``."""
    vector = frozen_array(value, name, 1)
    if dim is not None and vector.shape[0] != dim:
        raise ValueError(f"{name} must have length {dim}, got {vector.shape[0]}")
    return vector


def as_matrix(value: Any, name: str) -> FloatArray:
    """A finite 2-D float matrix (a 1-D input is not silently promoted)."""
    return frozen_array(value, name, 2)
