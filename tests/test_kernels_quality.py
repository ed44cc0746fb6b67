"""cadquad.kernels.quality.metrics on hand-worked quads (Verdict's definitions)."""

import numpy as np
import pytest

from cadquad.kernels.quality import metrics

SQUARE = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])


def test_the_unit_square_is_ideal_in_2d_and_3d():
    for q in (SQUARE, np.column_stack([SQUARE, np.full(4, 7.0)])):
        m = metrics(q[None])
        assert m["scaled_jacobian"][0] == 1.0 and m["shape"][0] == 1.0
        assert m["aspect_ratio"][0] == 1.0 and m["skew"][0] == 0.0 and m["taper"][0] == 0.0
        assert m["min_angle"][0] == 90.0 and m["max_angle"][0] == 90.0 and m["eta"][0] == 1.0
        assert m["stretch"][0] == pytest.approx(1.0)


def test_a_rectangle_and_a_rhombus_by_hand():
    rect = np.array([[0.0, 0], [4, 0], [4, 1], [0, 1]])
    h = np.sqrt(3) / 2
    rhombus = np.array([[0.0, 0], [1, 0], [1.5, h], [0.5, h]])
    m = metrics(np.stack([rect, rhombus]))
    assert m["aspect_ratio"][0] == 4.0 and m["scaled_jacobian"][0] == 1.0
    assert m["min_angle"][1] == pytest.approx(60.0) and m["max_angle"][1] == pytest.approx(120.0)
    assert m["scaled_jacobian"][1] == pytest.approx(h)
    assert m["skew"][1] == pytest.approx(0.5)  # cos of the angle between the axes (60 deg)


def test_a_zero_length_edge_gives_verdicts_zero():
    collapsed = np.array([[[0.0, 0], [1, 0], [1, 1], [1, 1]]])
    m = metrics(collapsed)
    assert m["scaled_jacobian"][0] == 0.0 and m["shape"][0] == 0.0


def test_a_clockwise_quad_is_negative():
    m = metrics(SQUARE[::-1][None])
    assert m["scaled_jacobian"][0] == -1.0 and m["eta"][0] < 0
