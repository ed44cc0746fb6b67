"""A one-loop face with four logical sides of equal opposite counts: its structured grid by
transfinite interpolation.

:func:`~cadquad.schemes.pieces.grid.grid_face` takes the straight four-sided faces whose
opposite sides carry nodes at the same fractions. The mappable CAD faces of
:mod:`cadquad.cad.intervals` are more: each logical side may be a chain of several CAD
edges, straight or curved (a strip between two arcs, a slot's wall, a pocket's side
broken by a vertex), so the nodes of opposite sides sit at different fractions.
:func:`submap_face` meshes such a face as the ``nx`` by ``ny`` grid whose interior nodes
are the discrete transfinite (Coons) interpolation of the four sides' nodes, each node's
parameters ``(s, t)`` where the lines joining matched fractions of opposite sides cross
(so a grid whose opposite sides match reproduces :func:`grid_face`'s bilinear map). The
grid is taken only when every quad is strictly convex and counter-clockwise and no quad
edge is longer than ``size``; otherwise the face goes to the pieces mesher (the reason is
returned, for the caller to record).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import corner_cross
from cadquad.schemes.pieces.grid import structured_quads
from cadquad.schemes.pieces.values import FaceMesh, PlanarPieces

__all__ = ["submap_face"]


def submap_face(
    coarse: NDArray[np.float64],
    mids: NDArray[np.float64],
    corners: NDArray[np.int64],
    size: float,
) -> tuple[FaceMesh | None, str]:
    """The transfinite grid of a one-loop face with four given corners, or why not.

    Parameters
    ----------
    coarse, mids : (m, 2) float64
        The loop's coarse nodes, counter-clockwise, and the node halfway along each coarse
        segment (as :func:`~cadquad.schemes.pieces.loops.mesh_loops` takes them): the
        boundary's ``2m`` nodes alternate between them.
    corners : (4,) int64
        The four corners, as positions in that alternating loop of ``2m`` nodes, in
        increasing order.
    size : float
        No quad edge may be longer than this (times ``1 + TOL.size``).

    Returns
    -------
    (FaceMesh or None, str)
        The grid (nodes ``0 .. 2m - 1`` the coarse nodes then the midpoints, exactly as
        given, then the interior nodes; quads counter-clockwise; no band) and ``""``; or
        ``None`` and why not, with the numbers.

    Examples
    --------
    A 2 x 1 rectangle whose bottom is two edges of unequal division (1 and 3 pieces
    against the top's 4 equal ones): a 4 x 2 grid.

    >>> import numpy as np
    >>> fine = np.array([[0, 0], [1, 0], [4 / 3, 0], [5 / 3, 0], [2, 0], [2, 0.5],
    ...                  [2, 1], [1.5, 1], [1, 1], [0.5, 1], [0, 1], [0, 0.5]])
    >>> fm, why = submap_face(fine[0::2], fine[1::2], np.array([0, 4, 6, 10]), 1.0)
    >>> fm.quads.shape, why
    ((8, 4), '')
    """
    m = len(coarse)
    n = 2 * m
    corners = np.asarray(corners, dtype=np.int64)
    fine = np.empty((n, 2))
    fine[0::2], fine[1::2] = coarse, mids
    c = corners - corners[0]
    nx, ny = int(c[1]), int(c[2] - c[1])
    if int(c[3] - c[2]) != nx or int(n - c[3]) != ny:
        return None, (
            f"its opposite sides have {nx} and {int(c[3] - c[2])}, {ny} and {int(n - c[3])} segments"
        )
    order = (corners[0] + np.arange(n + 1)) % n  # the loop from the first corner on
    d = np.diff(fine[order], axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    if not (length > 0).all():
        return None, "two of its boundary nodes coincide"
    run = np.concatenate([[0.0], np.cumsum(length)])
    a, b, e = nx, nx + ny, 2 * nx + ny

    def fractions(lo: int, hi: int) -> NDArray[np.float64]:
        return (run[lo : hi + 1] - run[lo]) / (run[hi] - run[lo])

    p = fine[order]
    bottom, right = p[: a + 1], p[a : b + 1]
    top, left = p[b : e + 1][::-1], p[e : n + 1][::-1]  # both from the first side's end
    s_b, s_t = fractions(0, a), 1.0 - fractions(b, e)[::-1]
    t_r, t_l = fractions(a, b), 1.0 - fractions(e, n)[::-1]
    # Each interior node's (s, t): where the line from s_b[i] to s_t[i] crosses the one
    # from t_l[j] to t_r[j]. |s_t - s_b| < 1 and |t_r - t_l| < 1, so they cross once.
    sb, st = s_b[1:-1, None], s_t[1:-1, None]
    tl, tr = t_l[None, 1:-1], t_r[None, 1:-1]
    s = (sb + tl * (st - sb)) / (1.0 - (st - sb) * (tr - tl))
    t = tl + s * (tr - tl)
    s, t = s[..., None], t[..., None]
    p00, p10, p11, p01 = p[0], p[a], p[b], p[e]
    inner = (
        (1 - t) * bottom[1:-1, None]
        + t * top[1:-1, None]
        + (1 - s) * left[None, 1:-1]
        + s * right[None, 1:-1]
        - ((1 - s) * (1 - t) * p00 + s * (1 - t) * p10 + s * t * p11 + (1 - s) * t * p01)
    )
    local = np.empty(n, dtype=np.int64)  # fine node k: coarse node k / 2 or midpoint (k - 1) / 2
    local[0::2] = np.arange(m)
    local[1::2] = m + np.arange(m)
    quads = structured_quads(local[order], nx, ny, n)
    points = np.concatenate([fine[0::2], fine[1::2], inner.reshape(-1, 2)])
    xy = points[quads]
    bad = int((corner_cross(xy - xy[:, :1]) <= 0).any(axis=1).sum())
    if bad:
        return None, f"its transfinite grid has {bad} of {len(quads)} quads not strictly convex"
    side = np.diff(np.concatenate([xy, xy[:, :1]], axis=1), axis=1)
    longest = float(np.hypot(side[..., 0], side[..., 1]).max())
    if longest > size * (1 + TOL.size):
        return None, f"its transfinite grid has an edge of {longest:.6g}, longer than size={size:.6g}"
    pieces = PlanarPieces(points, np.zeros((0, 3), dtype=np.int64), quads, len(quads))
    return FaceMesh(points, quads, n, pieces), ""
