"""Step 4 of the pieces mesher: the paper's split at n = 2 of every piece.

Every piece edge gets one midpoint node (on the true curve for a boundary segment,
given by the caller); each piece splits at its centre and edge midpoints: a triangle
(the paper's six-node triangle, eqs. (7)-(8)) into 3 quads, a quadrilateral into 4, a
pentagon into 5. Conforming by construction: a piece edge's midpoint is numbered once,
by the edge. Pieces that would give an edge longer than the size get more nodes
(:func:`long_edge_midpoints`, :func:`overlong_piece_centres`) and are made again.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.rows import row_max, row_sum
from cadquad.kernels.topology import distinct, edge_keys, sides, unique_pairs
from cadquad.schemes.pieces.values import PlanarPieces

__all__ = ["split_pieces", "long_edge_midpoints", "overlong_piece_centres", "GRADED_SLACK"]

#: With a graded size, a split quad's edge may be this much longer than the size at its
#: midpoint before its piece gets a centre node (the mesh's promise,
#: :data:`cadquad.domains.sizing.EDGE_SLACK`, leaves room for smoothing above it).
GRADED_SLACK = 1.1


def split_pieces(
    pieces: PlanarPieces, boundary_mid: NDArray[np.int64], segments: NDArray[np.int64], n_fixed: int
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The paper's split at n = 2 of every piece: triangles into 3 quads, quadrilaterals into 4.

    ``boundary_mid[i]`` is the node (numbered ``>= len(pieces.points)`` by the caller's
    convention: an index into the caller's midpoint block, see below) of boundary
    segment ``segments[i]``. Nodes are numbered: the pieces' points, then the
    boundary midpoints (``n_fixed`` of them, in the caller's order), then the interior
    edge midpoints, then the piece centres.

    Returns
    -------
    points : (N, 2) float64
        With the boundary midpoints' rows left as zeros for the caller to fill.
    quads : (M, 4) int64
    piece_of_quad : (M,) int64
        Which piece each quad came from (triangles first, then quadrilaterals).
    """
    pts = pieces.points
    groups = [pieces.triangles, pieces.quads, pieces.pentagons]  # k = 3, 4, 5 corners
    npts = len(pts)
    n = np.int64(npts)
    edges = np.concatenate([sides(g) for g in groups])
    key = edge_keys(edges, n)
    ukey, inv = np.unique(key, return_inverse=True)
    inv = inv.ravel()
    ue = np.stack([ukey // n, ukey % n], axis=1)
    # Boundary segments take the caller's midpoints; the other edges get new ones.
    seg_key = edge_keys(segments, n)
    is_boundary = np.zeros(len(ukey), dtype=bool)
    where = np.searchsorted(ukey, seg_key)
    is_boundary[where] = True
    mid_node = np.empty(len(ukey), dtype=np.int64)
    mid_node[where] = npts + boundary_mid
    inner_edges = np.flatnonzero(~is_boundary)
    mid_node[inner_edges] = npts + n_fixed + np.arange(len(inner_edges))
    n_mid = npts + n_fixed + len(inner_edges)
    n_pieces = sum(len(g) for g in groups)
    out = np.zeros((n_mid + n_pieces, 2))
    out[:npts] = pts
    out[npts + n_fixed : n_mid] = 0.5 * (pts[ue[inner_edges, 0]] + pts[ue[inner_edges, 1]])
    quads, piece = [], []
    e_off, p_off = 0, 0
    for g in groups:  # a loop over the three piece shapes
        k, count = g.shape[1], len(g)
        m = mid_node[inv[e_off : e_off + k * count]].reshape(-1, k)  # midpoints of edges j -> j + 1
        centre = n_mid + p_off + np.arange(count)
        out[centre] = pts[g].mean(axis=1)
        # Corner j's quad: corner, midpoint of the edge leaving it, centre, midpoint of the edge arriving.
        prev = (np.arange(k) - 1) % k
        quads.append(
            np.stack([g, m, np.broadcast_to(centre[:, None], g.shape), m[:, prev]], axis=2).reshape(-1, 4)
        )
        piece.append(p_off + np.repeat(np.arange(count), k))
        e_off += k * count
        p_off += count
    return out, np.concatenate(quads), np.concatenate(piece)


def overlong_piece_centres(
    pieces: PlanarPieces,
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    piece: NDArray[np.int64],
    size: Any,
) -> NDArray[np.float64]:
    """Centres of the pieces whose split quads have an edge longer than ``size`` (a number,
    or a callable on points: the size at each edge's midpoint)."""
    xy = points[quads]
    nxt = xy[:, [1, 2, 3, 0]]  # np.roll(xy, -1, axis=1), cheaper
    length = np.sqrt(row_sum((nxt - xy) ** 2))
    if callable(size):  # a graded size: each edge against the size at its midpoint
        length = length / size(0.5 * (xy + nxt).reshape(-1, 2)).reshape(-1, 4)
        # The size changes along a piece: its halves can miss their own midpoints' sizes by
        # a little where no more nodes would help; GRADED_SLACK of it is let be.
        size = GRADED_SLACK
    bad = distinct(piece[row_max(length) > size * (1 + TOL.size)])
    if not len(bad):
        return np.zeros((0, 2))
    t, q = len(pieces.triangles), len(pieces.quads)
    tri = bad[bad < t]
    qd = bad[(bad >= t) & (bad < t + q)] - t
    pe = bad[bad >= t + q] - t - q
    p = pieces.points
    return np.concatenate(
        [
            p[pieces.triangles[tri]].mean(axis=1),
            p[pieces.quads[qd]].mean(axis=1),
            p[pieces.pentagons[pe]].mean(axis=1),
        ]
    )


def long_edge_midpoints(pieces: PlanarPieces, limit: Any, n_boundary: int = 0) -> NDArray[np.float64]:
    """Points splitting the piece edges longer than ``limit``: the midpoint, or for an
    edge from the boundary inwards the point at 0.4 of it from the inner end (so the
    new node keeps clear of the boundary segments' circles). Direct lattice cells are
    no longer than the spacing and are not looked at."""
    band_quads = pieces.quads[pieces.n_direct :]
    e = np.concatenate([sides(pieces.triangles), sides(band_quads)])
    p = pieces.points
    if callable(limit):  # a graded size: the limit at each edge's midpoint
        limit = limit(0.5 * (p[e[:, 0]] + p[e[:, 1]]))
    long = np.hypot(*(p[e[:, 0]] - p[e[:, 1]]).T) > limit * (1 + TOL.size)
    e = unique_pairs(np.sort(e[long], axis=1))  # the smaller index first: a boundary node if any
    t = np.where((e[:, 0] < n_boundary) & (e[:, 1] >= n_boundary), 0.6, 0.5)[:, None]
    return p[e[:, 0]] + t * (p[e[:, 1]] - p[e[:, 0]])
