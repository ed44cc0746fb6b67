"""cadquad.kernels.smoothing on hand-made arrays: smoothing and the worst-quad search."""

import numpy as np
import pytest

from cadquad.errors import ParameterError
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.smoothing import SMOOTHING_METHODS, improve_worst, smooth

# A 3 x 3 node grid with its centre node (4) pulled off towards a corner (every quad still convex).
P = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1.3, 1.2], [2, 1], [0, 2], [1, 2], [2, 2]])
Q = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])


@pytest.mark.parametrize("method", SMOOTHING_METHODS)
def test_smoothing_moves_only_the_interior_and_never_lowers_the_worst(method):
    p, report = smooth(P, Q, method=method)
    assert np.array_equal(np.delete(p, 4, axis=0), np.delete(P, 4, axis=0))  # boundary fixed
    assert report.min_sj_after >= report.min_sj_before
    assert float(scaled_jacobian(p[Q]).min()) == pytest.approx(report.min_sj_after)
    assert np.hypot(*(p[4] - [1, 1])) < np.hypot(*(P[4] - [1, 1]))  # back towards the centre
    assert not p.flags.writeable  # the result is read-only: the mesh value shares it


def test_a_side_node_slides_along_its_side_only():
    p0 = P.copy()
    p0[4] = [1, 1]
    p0[1] = [0.4, 0]  # bottom side's middle node off its place
    p, _ = smooth(p0, Q, sides=[np.array([0, 1, 2])])
    assert p[1, 1] == 0.0  # still on the side y = 0
    assert 0.4 < p[1, 0] <= 0.4 + 0.3 * 0.4 + 1e-12  # at most 30% of its smaller gap


def test_smoothing_refuses_3d_points_and_unknown_methods():
    with pytest.raises(ParameterError, match="2-D"):
        smooth(np.column_stack([P, np.zeros(9)]), Q)
    with pytest.raises(ParameterError, match="unknown smoothing method 'spring'"):
        smooth(P, Q, method="spring")


def test_improve_worst_raises_the_worst_quad_and_keeps_fixed_nodes():
    p0 = P.copy()
    p0[4] = [1.9, 1.9]  # quad 3 nearly collapsed
    free = np.zeros(9, dtype=bool)
    free[4] = True
    before = scaled_jacobian(p0[Q]).min()
    p = improve_worst(p0, Q, free)
    assert scaled_jacobian(p[Q]).min() > before
    assert np.array_equal(p[~free], p0[~free])
    # Nothing below the threshold: nothing moves.
    good = P.copy()
    good[4] = [1, 1]
    assert np.array_equal(improve_worst(good, Q, free), good)
