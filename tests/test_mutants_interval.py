"""Tests that kill surviving mutants (make mutate) of ``ftceval.model.interval``: ``sin`` and
``cos`` of a box that reaches a peak or a trough are clipped to their true range ``[-1, 1]``
(module docstring: clipping to the true range loses nothing), not merely enclosed, and a box
that holds a true extremum (computed in arb) reaches it, at any magnitude below
``PERIODIC_LIMIT`` and at either end of the box (the critical-point test of ``_reaches``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftceval.model import Interval


def test_sin_and_cos_of_a_box_through_a_peak_and_a_trough_are_exactly_minus_one_to_one() -> None:
    box = Interval(np.array([-2.0, 3.0]), np.array([2.0, 7.0]))  # ±pi/2 and pi, 2 pi inside
    for image in (box.sin(), box.cos()):
        np.testing.assert_array_equal(image.lo.min(), -1.0)
        np.testing.assert_array_equal(image.hi.max(), 1.0)
    np.testing.assert_array_equal(box.sin().hi[0], 1.0)
    np.testing.assert_array_equal(box.sin().lo[0], -1.0)


# the true critical points phase + k period in arb (python-flint), for k up to 1e12 / 2 pi:
# the float k * 2 pi is then off by up to ~1e-4, which the critical-point error must cover
flint = pytest.importorskip("flint")
flint.ctx.prec = 200
CRITICAL = [  # function, the critical point's phase in units of pi, its value there
    ("sin", 0.5, 1.0),
    ("sin", 1.5, -1.0),
    ("cos", 0.0, 1.0),
    ("cos", 1.0, -1.0),
]


def _critical_box(phase: float, k: int, side: str) -> tuple[float, float]:
    """A box of width 1e-9 (relative to 1 + |t|) that holds the true ``t = (phase + 2 k) pi``
    at its middle, at its lower end or at its upper end (outward by an ulp)."""
    t = flint.arb.pi() * (phase + 2 * k)
    low = math.nextafter(float(t.lower()), -math.inf)
    high = math.nextafter(float(t.upper()), math.inf)
    width = 1e-9 * (1.0 + abs(low))
    if side == "lower":
        return low, high + width
    if side == "upper":
        return low - width, high
    return low - width, high + width


@pytest.mark.parametrize("k", [0, 1, -3, 10**5, -(10**8), 10**11])
@pytest.mark.parametrize("side", ["middle", "lower", "upper"])
@pytest.mark.parametrize(("name", "phase", "value"), CRITICAL)
def test_a_box_holding_a_true_extremum_reaches_it(
    name: str, phase: float, value: float, k: int, side: str
) -> None:
    """``sin``/``cos`` of a tiny box holding a true peak (trough), also at one end of the box
    and at ``|x|`` up to 6e11, reach 1 (-1): the float critical point ``phase + k period``
    counts within its error (module docstring), else the endpoint values (below 1 by about
    ``width^2``) would be an unsound bound."""
    lo, hi = _critical_box(phase, k, side)
    image = getattr(Interval(np.array(lo), np.array(hi)), name)()
    assert (image.hi if value > 0 else -image.lo) == 1.0, (lo, hi)
