"""The paper's schemes, step 2: subregion triangles refined into six-node triangles, split into quads.

Each subregion triangle ``(A, B, C)`` is divided with ``n = 2m`` parts per side.
Its grid nodes are held in the node matrix ``rr`` (the paper's eq. (5) for a
square, its triangular part for a triangle): ``rr[i, j]`` is the global number
of the node at ``A + (j/n)(B - A) + (i/n)(C - A)``, ``i + j <= n``. Row 0 runs
along side ``AB``, column 0 along ``AC`` and the anti-diagonal ``i + j = n``
along ``BC``. Six-node triangles come from the 2 x 2 blocks of ``rr`` (eq. (6)),
and each splits at its centroid and edge midpoints into three quads (eqs. (7)-(8)).

Node numbers are given once, by construction: the nodes inside an edge of the
decomposition are numbered by that edge, and every triangle reading the edge
writes the same numbers into its ``rr`` (reversed when it runs the other way).
No coordinates are compared or merged afterwards.

Everything per node or per element is vectorized; the only Python loops run
over subregion triangles and their edges.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

__all__ = ["Refined", "refine", "refine_paper_quad", "counts", "QUAD_OF_T6"]

#: Columns of a six-node triangle row ``(v1, v2, v3, m12, m23, m31, c)`` forming its
#: three quads, counter-clockwise, as in Program 3: ``[7 6 1 4], [7 4 2 5], [7 5 3 6]``.
QUAD_OF_T6 = np.array([[6, 5, 0, 3], [6, 3, 1, 4], [6, 4, 2, 5]], dtype=np.intp)
_QUAD_COLUMNS = QUAD_OF_T6.ravel()

# Eq. (6): grid offsets (di, dj) of (v1, v2, v3, m12, m23, m31) in a 2 x 2 block
# whose lower-left node is rr[i, j]; e1 is the lower-left triangle, e2 the upper-right.
_E1 = np.array([[0, 0], [0, 2], [2, 0], [0, 1], [1, 1], [1, 0]])
_E2 = np.array([[2, 2], [2, 0], [0, 2], [2, 1], [1, 1], [1, 2]])


@dataclass(frozen=True)
class Refined:
    points: NDArray[np.float64]
    triangles6: NDArray[np.int64]
    quads: NDArray[np.int64]
    side_nodes: tuple[NDArray[np.int64], ...]


def counts(n_corners: int, n_edges: int, n_triangles: int, n: int) -> tuple[int, int, int]:
    """Node, quad and six-node triangle counts of a refinement (Python ints, no overflow).

    Each subregion triangle has ``(n-1)(n-2)/2`` interior grid nodes and
    ``m^2`` six-node triangles (``m = n/2``), each adding a centroid and three quads;
    each edge has ``n - 1`` interior nodes.

    Examples
    --------
    >>> counts(3, 3, 1, 4)  # a triangle, n = 4: (n+1)(n+2)/2 + m^2 nodes, 3 m^2 quads
    (19, 12, 4)
    """
    m = n // 2
    k6 = n_triangles * m * m
    nodes = n_corners + n_edges * (n - 1) + n_triangles * ((n - 1) * (n - 2) // 2) + k6
    return nodes, 3 * k6, k6


@dataclass(frozen=True)
class _Template:
    """Index arrays of a triangle's grid for one n, shared by every subregion triangle."""

    n: int
    interior_flat: NDArray[np.intp]
    interior_uv: NDArray[np.float64]  # (ni, 2): (j/n, i/n)
    t6_flat: NDArray[np.intp]  # (K, 7) flat indices into rr followed by the K centroids
    quad_flat: NDArray[np.intp]  # (K, 12) the same for the three quads of each six-node triangle
    centroid_uv: NDArray[np.float64]  # (K, 2)
    ab_flat: NDArray[np.intp]
    ac_flat: NDArray[np.intp]
    bc_flat: NDArray[np.intp]


@lru_cache(maxsize=4)
def _template(n: int) -> _Template:
    w = n + 1
    m = n // 2
    # Interior nodes of the triangular grid, row by row (i >= 1, j >= 1, i + j <= n - 1).
    i_idx, j_idx = np.nonzero(
        (np.arange(w)[:, None] >= 1)
        & (np.arange(w)[None, :] >= 1)
        & (np.add.outer(np.arange(w), np.arange(w)) <= n - 1)
    )
    # Six-node triangles: blocks (a, b) with a + b <= m - 1 give e1, a + b <= m - 2 give e2;
    # ordered block row by block row, e1 then e2 of each block, so neighbours stay close.
    s = np.add.outer(np.arange(m), np.arange(m))
    a, b, t = np.nonzero(np.stack([s <= m - 1, s <= m - 2], axis=-1))
    off = np.where(t[:, None, None] == 0, _E1[None], _E2[None])  # (K, 6, 2)
    rows = 2 * a[:, None] + off[..., 0]
    cols = 2 * b[:, None] + off[..., 1]
    k6 = len(a)
    t6_flat = np.empty((k6, 7), dtype=np.intp)
    t6_flat[:, :6] = rows * w + cols
    t6_flat[:, 6] = w * w + np.arange(k6)  # the centroids sit after rr in the lookup buffer
    # Centroids: (2/3, 2/3) into the block for e1, (4/3, 4/3) for e2, in grid units.
    frac = np.where(t == 0, 2.0 / 3.0, 4.0 / 3.0)
    centroid_uv = np.stack([(2 * b + frac) / n, (2 * a + frac) / n], axis=1)
    line = np.arange(w)
    return _Template(
        n=n,
        interior_flat=(i_idx * w + j_idx).astype(np.intp),
        interior_uv=np.stack([j_idx / n, i_idx / n], axis=1),
        t6_flat=t6_flat,
        quad_flat=np.ascontiguousarray(t6_flat[:, _QUAD_COLUMNS]),
        centroid_uv=centroid_uv,
        ab_flat=line.astype(np.intp),  # rr[0, j]
        ac_flat=(line * w).astype(np.intp),  # rr[i, 0]
        bc_flat=(line * w + (n - line)).astype(np.intp),  # rr[i, n - i]
    )


def _edge_table(triangles: NDArray[np.int64]) -> dict[tuple[int, int], int]:
    table: dict[tuple[int, int], int] = {}
    for a, b, c in triangles.tolist():
        for e in ((a, b), (b, c), (c, a)):
            key = (min(e), max(e))
            if key not in table:
                table[key] = len(table)
    return table


def plan_counts(n_corners: int, triangles: NDArray[np.int64], n: int) -> tuple[int, int, int]:
    """:func:`counts` for a decomposition given as subregion triangles."""
    return counts(n_corners, len(_edge_table(triangles)), len(triangles), n)


def refine(
    corners: NDArray[np.float64],
    triangles: NDArray[np.int64],
    n: int,
    sides: list[tuple[int, int]],
) -> Refined:
    """Refine subregion triangles with ``n`` divisions and split into quads.

    Parameters
    ----------
    corners : (c, 2) float64
        Corner coordinates (best centred near the origin, for precision).
    triangles : (T, 3) int64
        Counter-clockwise subregion triangles as corner indices.
    n : int
        Even number of divisions per side.
    sides : list of (int, int)
        Corner pairs whose node lines are returned as ``side_nodes``.
    """
    tpl = _template(n)
    edges = _edge_table(triangles)
    nc, ne, nt = len(corners), len(edges), len(triangles)
    n_nodes, n_quads, n_t6 = counts(nc, ne, nt, n)
    ni, k6 = len(tpl.interior_flat), len(tpl.t6_flat)

    points = np.empty((n_nodes, 2), dtype=np.float64)
    t6 = np.empty((n_t6, 7), dtype=np.int64)
    quads = np.empty((n_quads, 4), dtype=np.int64)

    points[:nc] = corners
    t = np.arange(1, n, dtype=np.float64) / n
    for (lo, hi), e in edges.items():
        start = nc + e * (n - 1)
        points[start : start + n - 1] = corners[lo] + t[:, None] * (corners[hi] - corners[lo])

    def line(a: int, b: int) -> NDArray[np.int64]:
        """Node numbers from corner a to corner b along their edge, both ends included."""
        e = edges[(min(a, b), max(a, b))]
        inner = np.arange(nc + e * (n - 1), nc + (e + 1) * (n - 1), dtype=np.int64)
        return np.concatenate([[a], inner if a < b else inner[::-1], [b]])

    # rr, flattened, followed by the current triangle's centroid numbers: one lookup
    # buffer, so six-node triangles and quads are plain flat gathers.
    lookup = np.empty((n + 1) * (n + 1) + k6, dtype=np.int64)
    rr = lookup[: (n + 1) * (n + 1)]
    base = nc + ne * (n - 1)
    per_tri = ni + k6
    for ti, (a, b, c) in enumerate(triangles.tolist()):
        rr[tpl.ab_flat] = line(a, b)
        rr[tpl.ac_flat] = line(a, c)
        rr[tpl.bc_flat] = line(b, c)
        first = base + ti * per_tri
        rr[tpl.interior_flat] = np.arange(first, first + ni, dtype=np.int64)
        pa = corners[a]
        ab, ac = corners[b] - pa, corners[c] - pa
        # x = A + u (B - A) + v (C - A): eq. (3) restricted to the triangle.
        _affine(points[first : first + ni], pa, ab, ac, tpl.interior_uv)
        _affine(points[first + ni : first + per_tri], pa, ab, ac, tpl.centroid_uv)
        lookup[(n + 1) * (n + 1) :] = np.arange(first + ni, first + per_tri, dtype=np.int64)
        # Eq. (6): six-node triangles from the 2 x 2 blocks of rr; eqs. (7)-(8): three quads
        # each, gathered straight into place.
        np.take(lookup, tpl.t6_flat, out=t6[ti * k6 : (ti + 1) * k6])
        np.take(lookup, tpl.quad_flat, out=quads[3 * ti * k6 : 3 * (ti + 1) * k6].reshape(k6, 12))

    side_nodes = tuple(line(a, b) for a, b in sides)
    return Refined(points, t6, quads, side_nodes)


def _affine(out: NDArray[np.float64], pa, ab, ac, uv: NDArray[np.float64]) -> None:
    """out = A + u (B - A) + v (C - A) for each row (u, v) of ``uv``, in one matmul pass."""
    np.matmul(uv, np.stack([ab, ac]), out=out)
    out += pa


def refine_paper_quad(q: NDArray[np.float64], n: int) -> Refined:
    """One quadrilateral in the paper's own numbering (Fig. 3c, eq. (5), Programs 1-3).

    Nodes 1-4 are the corners, then the base, right, top and left edges, then the
    interior row by row, then the centroids in element order; six-node triangles
    are formed block row by block row, all ``e1`` of a row before its ``e2``
    (Program 3). Coordinates follow Program 1's map of the unit square: affine on
    each side of the diagonal ``u + v = 1`` (corners 2-4). Node numbers here are
    0-based: paper number minus one.
    """
    rr = paper_rr(n) - 1
    w = n + 1
    m = n // 2
    i, j = np.indices((w, w))
    order = np.empty(w * w, dtype=np.intp)
    order[rr.ravel()] = np.arange(w * w)  # node number -> flat grid position
    ii, jj = i.ravel()[order], j.ravel()[order]
    q1, q2, q3, q4 = q
    below = (ii + jj) < n  # u + v < 1
    u, v = jj / n, ii / n
    pts_lo = q1 + u[:, None] * (q2 - q1) + v[:, None] * (q4 - q1)
    pts_hi = q3 + (1 - u)[:, None] * (q4 - q3) + (1 - v)[:, None] * (q2 - q3)
    pts_on = q2 + v[:, None] * (q4 - q2)
    grid = np.where(below[:, None], pts_lo, np.where(((ii + jj) == n)[:, None], pts_on, pts_hi))

    # Program 3: for each block row, the e1 of every block, then the e2 of every block.
    a, t, b = np.indices((m, 2, m)).reshape(3, -1)
    off = np.where(t[:, None, None] == 0, _E1[None], _E2[None])
    rows = 2 * a[:, None] + off[..., 0]
    cols = 2 * b[:, None] + off[..., 1]
    k6 = len(a)
    t6 = np.empty((k6, 7), dtype=np.int64)
    t6[:, :6] = rr[rows, cols]
    t6[:, 6] = w * w + np.arange(k6)
    centroids = grid[t6[:, :3]].mean(axis=1)
    points = np.vstack([grid, centroids])
    quads = t6[:, QUAD_OF_T6].reshape(-1, 4)
    sides = (rr[0, :], rr[:, n], rr[n, ::-1], rr[::-1, 0])
    return Refined(points, t6, quads, tuple(np.ascontiguousarray(s, dtype=np.int64) for s in sides))


def paper_rr(n: int) -> NDArray[np.int64]:
    """The paper's node matrix ``rr`` of eq. (5), 1-based, row 0 along ``v = 0``.

    Examples
    --------
    >>> paper_rr(2).tolist()
    [[1, 5, 2], [8, 9, 6], [4, 7, 3]]
    """
    w = n + 1
    rr = np.zeros((w, w), dtype=np.int64)
    rr[0, 0], rr[0, n], rr[n, n], rr[n, 0] = 1, 2, 3, 4
    s = np.arange(1, n)  # 1 .. n-1
    rr[0, s] = 4 + s  # base edge: 5 .. n+3
    rr[s, n] = n + 3 + s  # right edge: n+4 .. 2n+2
    rr[n, n - s] = 2 * n + 2 + s  # top edge, right to left: 2n+3 .. 3n+1
    rr[n - s, 0] = 3 * n + 1 + s  # left edge, top to bottom: 3n+2 .. 4n
    inner = np.arange(4 * n + 1, w * w + 1).reshape(n - 1, n - 1) if n > 1 else None
    if inner is not None:
        rr[1:n, 1:n] = inner  # interior, row by row
    return rr
