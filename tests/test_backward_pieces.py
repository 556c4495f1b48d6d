"""The stacked boxes of ``z = (x, u, d)`` the mean-value backward step encloses (one row per
input piece, :func:`ftceval.viability.backward._stacked_boxes`): each row is the state box,
that piece and the disturbance box, side by side."""

from __future__ import annotations

import numpy as np

from ftceval.boxes import Box
from ftceval.viability.backward import _input_pieces, _stacked_boxes

from .strategies import lpv_model


def test_stacked_boxes_put_each_input_piece_between_the_states_and_the_disturbances() -> None:
    identity = [[1.0, 0.0], [0.0, 1.0]]
    model = lpv_model(("x", "y"), identity, [["x", 1.0], ["y", 0.0]], [[1.0], [0.0]])
    states = Box(np.array([-1.0, 0.5]), np.array([2.0, 0.75]))
    pieces = _input_pieces(model, Box(np.array([0.0, -1.0]), np.array([1.0, 1.0])), 4)
    disturbances = Box(np.array([-0.25]), np.array([0.125]))
    lower, upper = _stacked_boxes(states, pieces, disturbances)
    assert lower.shape == upper.shape == (len(pieces), 5)
    for row, piece in enumerate(pieces):
        for side, stacked in ((0, lower), (1, upper)):
            expected = np.concatenate([states[side], piece[side], disturbances[side]])
            np.testing.assert_array_equal(stacked[row], expected)
    empty = Box(np.zeros(0), np.zeros(0))
    lower, _ = _stacked_boxes(states, pieces[:1], empty)
    np.testing.assert_array_equal(lower[0], np.concatenate([states[0], pieces[0][0]]))
