"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.enclosures``: the
sampled backward enclosure, pinned on one-state models whose ``A`` is smallest at the
centre of the cell or of the state box and differs at its two corners, so that every
sample (each corner and the centre, design §3) shows in the enclosure; computed by hand
(the soundness tests cannot see a sampled enclosure built from the wrong samples: it
bounds the samples it took, whichever they are)."""

from __future__ import annotations

import numpy as np
import pytest

from ftceval.model import ModelError, Parameter
from ftceval.model.enclosures import sampled_backward_enclosure

from .strategies import lpv_model

RHO = Parameter("rho", 0.0, 2.0, points=2)
# A = 1 + (rho - 1)^2 over rho in [0, 2]: 2 at both corners, 1 at the centre
BY_PARAMETER = lpv_model(("x",), [["1 + (rho - 1)**2"]], [[1.0]], parameters=(RHO,))
# A = 1 + x^2 + (x - 1)^2: 6 at x = -1, 2 at x = 0 and x = 1, 1.5 at x = 0.5, 6 at x = 2
BY_STATE = lpv_model(("x",), [["1 + x**2 + (x - 1)**2"]], [[1.0]])


def _bounds(cell: dict[str, tuple[float, float]], model: object, box: object) -> list[float]:
    enclosure = sampled_backward_enclosure(model, cell, box)  # type: ignore[arg-type]
    assert enclosure.guaranteed is False and enclosure.cell == cell
    a_inv, neg_b = enclosure.a_inv, enclosure.neg_a_inv_b
    np.testing.assert_allclose(neg_b.lower, -a_inv.upper, rtol=1e-15)  # B = 1: -A^-1 B = -A^-1
    np.testing.assert_allclose(neg_b.upper, -a_inv.lower, rtol=1e-15)
    return [float(a_inv.lower[0, 0]), float(a_inv.upper[0, 0])]


def test_sampled_enclosure_hulls_the_cell_corners_and_its_centre() -> None:
    # A^-1 = 1/2 at rho = 0 and 2, 1 at the centre rho = 1 (a wrong centre, 1/3 of the sum
    # or a corner, gives less than 1)
    assert _bounds({"rho": (0.0, 2.0)}, BY_PARAMETER, None) == pytest.approx([0.5, 1.0])


def test_sampled_enclosure_hulls_the_state_box_corners_and_its_centre() -> None:
    # state box [0, 1]: A = 2, 2 at the corners, 1.5 at the centre: A^-1 in [1/2, 2/3]
    box = (np.array([0.0]), np.array([1.0]))
    assert _bounds({}, BY_STATE, box) == pytest.approx([0.5, 2 / 3])
    # corners A = 2 and 6, centre 2: each corner counts, the lower and the upper one
    for lo, hi in [(0.0, 2.0), (-1.0, 1.0)]:
        wide = (np.array([lo]), np.array([hi]))
        assert _bounds({}, BY_STATE, wide) == pytest.approx([1 / 6, 0.5]), (lo, hi)


def test_sampled_enclosure_refuses_a_singular_sample_anywhere_in_the_cell() -> None:
    # A = rho - 1 over [0, 2]: regular at both corners (the first sample), singular at the
    # centre: a ModelError, never numpy's LinAlgError
    singular = lpv_model(("x",), [["rho - 1"]], [[1.0]], parameters=(RHO,))
    with pytest.raises(ModelError, match="singular or ill-conditioned"):
        sampled_backward_enclosure(singular, {"rho": (0.0, 2.0)}, None)
