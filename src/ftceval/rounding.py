"""The floating-point constants of every rounding bound in the package (IEEE 754 binary64,
round to nearest): the unit roundoff ``u``, a bound on the error of one product that
underflows, and Higham's ``gamma_K = K u / (1 - K u)`` (the relative error of ``K`` chained
roundings; Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1)."""

from __future__ import annotations

UNIT_ROUNDOFF = 2.0**-53
UNDERFLOW = 1e-300  # > the error of one product that underflows (half the least subnormal)


def gamma(count: int) -> float:
    """Higham's ``gamma_K`` for ``K = count`` (``count * UNIT_ROUNDOFF < 1``).

    >>> gamma(1) > UNIT_ROUNDOFF
    True
    """
    return count * UNIT_ROUNDOFF / (1 - count * UNIT_ROUNDOFF)
