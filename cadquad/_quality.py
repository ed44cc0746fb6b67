"""Corner measures of quadrilaterals, vectorized (Verdict's conventions).

Nodes counter-clockwise, edges ``L_k = P_{k+1} - P_k``, corner cross products
``a_k = L_{k-1} x L_k``. The full metric set comes with the quality module;
the core needs the corner cross products (validity) and the scaled Jacobian
(choosing between decompositions).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["corner_cross", "scaled_jacobian", "quad_areas", "quad_areas_3d"]


def _edges(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.roll(xy, -1, axis=-2) - xy  # L_k = P_{k+1} - P_k


def corner_cross(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross products ``a_k = L_{k-1} x L_k`` at the four corners.

    Parameters
    ----------
    xy : (..., 4, 2) float64
        Corner coordinates of the quads.

    Returns
    -------
    (..., 4) float64
        Twice the area of the corner triangles; all positive for a strictly
        convex counter-clockwise quad.

    Examples
    --------
    >>> corner_cross(np.array([[0., 0], [1, 0], [1, 1], [0, 1]])).tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    e = _edges(xy)
    prev = np.roll(e, 1, axis=-2)
    return prev[..., 0] * e[..., 1] - prev[..., 1] * e[..., 0]


def scaled_jacobian(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Scaled Jacobian ``min_k a_k / (|L_{k-1}| |L_k|)`` of each quad, in [-1, 1].

    Examples
    --------
    >>> float(scaled_jacobian(np.array([[0., 0], [2, 0], [2, 1], [0, 1]])))
    1.0
    """
    x = [xy[..., k, 0] for k in range(4)]
    y = [xy[..., k, 1] for k in range(4)]
    ex = [x[(k + 1) % 4] - x[k] for k in range(4)]  # L_k, one corner at a time: no big temporaries
    ey = [y[(k + 1) % 4] - y[k] for k in range(4)]
    ln = [np.sqrt(ex[k] * ex[k] + ey[k] * ey[k]) for k in range(4)]
    out = None
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(4):
            a = ex[k - 1] * ey[k] - ey[k - 1] * ex[k]
            d = ln[k - 1] * ln[k]
            sj = np.where(d > 0, a / d, -1.0)
            out = sj if out is None else np.minimum(out, sj)
    return np.asarray(out)


def quad_areas(points: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    """Signed area of each quad (positive when counter-clockwise).

    Coordinates are taken relative to the first point so that meshes far from
    the origin keep their precision.
    """
    ref = points[0] if len(points) else np.zeros(2)
    p = points[quads] - ref
    x, y = p[..., 0], p[..., 1]
    # Shoelace by the diagonals: 2A = (P2 - P0) x (P3 - P1).
    return 0.5 * ((x[:, 2] - x[:, 0]) * (y[:, 3] - y[:, 1]) - (y[:, 2] - y[:, 0]) * (x[:, 3] - x[:, 1]))


def quad_areas_3d(points: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    """Area of each (planar) quad in 3-D: half the norm of its diagonals' cross product."""
    ref = points[0] if len(points) else np.zeros(3)
    p = points[quads] - ref
    return 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1)
