"""Zonotope order reduction (the paper's reference [19]; CORA ``reduce.m``).

Both methods keep the generators that matter most and replace the rest by the interval hull
of their sum (a box, ``n`` generators). The box contains the Minkowski sum of the removed
segments, so the result always **contains** the input: reduction only ever over-approximates.

- ``girard`` (Girard 2005, HSCC): ranks generators by ``||g||_1 - ||g||_inf``; those closest
  to axis-aligned lose least when boxed.
- ``combastel`` (Combastel 2003, ECC): ranks generators by ``||g||_2``; the shortest are boxed.

Cost: O(n g + g log g).
"""

from __future__ import annotations

import numpy as np

from .zonotope import ReductionMethod, Zonotope


def reduce_order(zonotope: Zonotope, order: float, method: ReductionMethod = "girard") -> Zonotope:
    """Reduce ``zonotope`` to at most ``floor(order * n)`` generators (``order >= 1``).

    Input: a zonotope of dimension ``n`` with ``g`` generators, the target order, the method.
    Output: ``zonotope`` itself if ``g <= order * n``; otherwise a zonotope that keeps the
    ``floor(order * n) - n`` highest-ranked generators and boxes the others.
    Soundness: the result contains the input (over-approximation).

    Raises:
        ValueError: for ``order < 1`` or an unknown method.
    """
    if order < 1:
        raise ValueError(f"reduction order must be >= 1, got {order}")
    n, g = zonotope.dim, zonotope.n_generators
    cap = int(np.floor(order * n))
    if g <= cap:
        return zonotope
    gens = zonotope.generators
    if method == "girard":
        score = np.sum(np.abs(gens), axis=0) - np.max(np.abs(gens), axis=0)
    elif method == "combastel":
        score = np.linalg.norm(gens, axis=0)
    else:
        raise ValueError(f"unknown reduction method {method!r} (girard or combastel)")
    n_kept = cap - n
    order_desc = np.argsort(-score, kind="stable")
    kept, boxed = order_desc[:n_kept], order_desc[n_kept:]
    box = np.sum(np.abs(gens[:, boxed]), axis=1)
    box_generators = np.diag(box)[:, box > 0]
    return Zonotope(zonotope.center, np.hstack([gens[:, kept], box_generators]))
