"""A face that is a straight-sided quadrilateral with matched sides: its grid, directly.

Most flat faces of machined parts, sheet metal and IC packages are rectangles (a
pocket's walls, a fin's sides, a lead's faces). When such a face's opposite sides carry
the same nodes at the same fractions of their length, the pieces mesher would make a
structured grid of it through a lattice, a Delaunay band, merges and smoothing, at a
few milliseconds a face. :func:`grid_face` makes that grid at once: every interior node
is the bilinear map of the boundary nodes' fractions, so each quad is the image of a
rectangle under a map of positive Jacobian (strictly convex, counter-clockwise), and no
quad edge is longer than the longer of the two boundary segments it runs between. The
caller records the face's scheme as ``"grid"``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.schemes.pieces.values import FaceMesh, PlanarPieces

__all__ = ["grid_face", "structured_quads", "MIN_CORNER_SINE"]

#: The grid is taken only when every corner is within 30 degrees of a right angle: its
#: quads' scaled Jacobians are then at least about this; a more skewed face goes to the
#: pieces mesher, whose quads are square away from the corners.
MIN_CORNER_SINE = math.sin(math.radians(60.0))


def grid_face(coarse: NDArray[np.float64], mids: NDArray[np.float64]) -> FaceMesh | None:
    """The structured grid of a one-loop face, or ``None`` when it is not one.

    Parameters
    ----------
    coarse, mids : (m, 2) float64
        The loop's coarse nodes, counter-clockwise, and the midpoint of each coarse
        segment (as :func:`~cadquad.schemes.pieces.loops.mesh_loops` takes them).

    Returns
    -------
    FaceMesh or None
        Nodes ``0 .. 2m - 1`` the coarse nodes then the midpoints, exactly as given; the
        quads counter-clockwise; no band (nothing for smoothing or the worst-quad search
        to move). ``None`` unless the loop's nodes run along four straight sides meeting
        at convex corners within 30 degrees of a right angle
        (:data:`MIN_CORNER_SINE`), opposite sides having the same number of nodes at the
        same fractions of their length (within :attr:`~cadquad._base.tolerance.Tolerances.grid_match`).

    Examples
    --------
    >>> import numpy as np
    >>> c = np.array([[0.0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    >>> fm = grid_face(c, 0.5 * (c + np.roll(c, -1, axis=0)))
    >>> fm.quads.shape, fm.points[12:].tolist()
    ((8, 4), [[0.5, 0.5], [1.0, 0.5], [1.5, 0.5]])
    >>> grid_face(c[[0, 2, 3]], 0.5 * (c[[0, 2, 3]] + c[[2, 3, 0]])) is None  # a triangle
    True
    """
    m = len(coarse)
    n = 2 * m
    fine = np.empty((n, 2))
    fine[0::2], fine[1::2] = coarse, mids
    d = np.empty_like(fine)  # segment k: fine node k to k + 1 (np.roll's overhead avoided)
    d[:-1] = fine[1:] - fine[:-1]
    d[-1] = fine[0] - fine[-1]
    length = np.hypot(d[:, 0], d[:, 1])
    if not (length > 0).all():
        return None
    prev = np.concatenate([d[-1:], d[:-1]])  # the segment into each node
    prev_len = np.concatenate([length[-1:], length[:-1]])
    sine = (prev[:, 0] * d[:, 1] - prev[:, 1] * d[:, 0]) / (prev_len * length)
    forward = (prev * d).sum(axis=1) > 0
    corner = sine > TOL.sin_collinear
    straight = (np.abs(sine) <= TOL.sin_collinear) & forward
    if int(corner.sum()) != 4 or not (corner | straight).all() or sine[corner].min() < MIN_CORNER_SINE:
        return None
    c = np.flatnonzero(corner)
    nx, ny = int(c[1] - c[0]), int(c[2] - c[1])
    if int(c[3] - c[2]) != nx or int(c[0] + n - c[3]) != ny:
        return None
    # The loop from the first corner on; the four sides as runs of it.
    order = (c[0] + np.arange(n + 1)) % n
    run = np.concatenate([[0.0], np.cumsum(length[order[:-1]])])
    a, b, e = nx, nx + ny, 2 * nx + ny

    def fractions(lo: int, hi: int) -> NDArray[np.float64]:
        return (run[lo : hi + 1] - run[lo]) / (run[hi] - run[lo])

    s_bottom, s_top = fractions(0, a), 1.0 - fractions(b, e)[::-1]
    t_right, t_left = fractions(a, b), 1.0 - fractions(e, n)[::-1]
    if max(np.abs(s_bottom - s_top).max(), np.abs(t_right - t_left).max()) > TOL.grid_match:
        return None
    # Local ids: fine node k is coarse node k / 2 (even k) or midpoint (k - 1) / 2.
    local = np.empty(n, dtype=np.int64)
    local[0::2] = np.arange(m)
    local[1::2] = m + np.arange(m)
    quads = structured_quads(local[order], nx, ny, n)
    s = 0.5 * (s_bottom + s_top)[1:-1, None, None]
    t = 0.5 * (t_right + t_left)[None, 1:-1, None]
    p0, p1, p2, p3 = fine[order[[0, a, b, e]]]
    inner = (1 - s) * (1 - t) * p0 + s * (1 - t) * p1 + s * t * p2 + (1 - s) * t * p3
    points = np.concatenate([fine[0::2], fine[1::2], inner.reshape(-1, 2)])
    pieces = PlanarPieces(points, np.zeros((0, 3), dtype=np.int64), quads, len(quads))
    return FaceMesh(points, quads, n, pieces)


def structured_quads(loop: NDArray[np.int64], nx: int, ny: int, first: int) -> NDArray[np.int64]:
    """The quads of an ``nx`` by ``ny`` grid on a boundary loop of ``2 (nx + ny)`` nodes.

    Parameters
    ----------
    loop : (2 (nx + ny) + 1,) int64
        The boundary's node ids counter-clockwise from the first corner, back to it:
        ``nx`` segments along the bottom, ``ny`` up the right, then the top and left.
    nx, ny : int
        The grid's segments along and across.
    first : int
        The id of the first interior node; interior node ``(i, j)`` (``i`` along, ``j``
        up, both from 1) is ``first + (i - 1) (ny - 1) + j - 1``.

    Returns
    -------
    (nx ny, 4) int64
        The quads, counter-clockwise, row by row along the bottom.
    """
    a, b, e, n = nx, nx + ny, 2 * nx + ny, 2 * (nx + ny)
    ids = np.empty((nx + 1, ny + 1), dtype=np.int64)  # ids[i, j]: i along the bottom, j up
    ids[:, 0] = loop[: a + 1]
    ids[nx, :] = loop[a : b + 1]
    ids[:, ny] = loop[b : e + 1][::-1]
    ids[0, :] = loop[e : n + 1][::-1]
    ids[1:nx, 1:ny] = first + np.arange((nx - 1) * (ny - 1)).reshape(nx - 1, ny - 1)
    quads = np.empty((nx, ny, 4), dtype=np.int64)  # np.stack's result, without its overhead
    quads[..., 0], quads[..., 1] = ids[:-1, :-1], ids[1:, :-1]
    quads[..., 2], quads[..., 3] = ids[1:, 1:], ids[:-1, 1:]
    return quads.reshape(-1, 4)
