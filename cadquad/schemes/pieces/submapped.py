"""A one-loop face of ends, sides and corners (an L, T, U, a staircase): its submapped grid.

CUBIT's *submapping* (Whitehurst; White, Mingwu and Benzley, "Automated hexahedral
mesh generation by virtual decomposition", 1995) takes a face whose vertices are *ends*
(turning by a quarter turn), *sides* (straight on) and *corners* (turning back by a
quarter turn, an interior angle of about 270 degrees) and whose turns sum to one loop
around. Each boundary segment then steps by one in its logical direction (i+, j+, i-,
j- by the turns before it), so the boundary nodes sit at integer positions ``(i, j)``
of a lattice, and the loop closes when the counts in opposite directions sum equal
(:mod:`cadquad.cad.intervals` chooses them so). The lattice cells inside that logical
polygon are the quads.

:func:`submapped_face` places the inner nodes by cutting the logical polygon into
rectangles: from every corner a cut runs on along its edge in one lattice direction
(all cuts parallel, so they never cross) until it meets the boundary, its nodes evenly
spaced on the straight line between its ends; each rectangle, its four sides now known
(boundary nodes or a cut's), is filled by the discrete transfinite interpolation of
:func:`~cadquad.schemes.pieces.submap.submap_face`. Both directions of cut are tried and
the grid of the better worst quad taken. It is taken only when every quad is strictly
convex and counter-clockwise (the boundary being a simple loop, the quads then tile the
face exactly) and no quad edge is longer than ``size``; otherwise the face goes to the
pieces mesher (the reason is returned, for the caller to record).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import corner_cross, scaled_jacobian
from cadquad.schemes.pieces.values import FaceMesh, PlanarPieces

__all__ = ["submapped_face", "MAX_BOX_CELLS"]

#: The lattice's arrays span the logical polygon's bounding box: a face whose box holds
#: more than this many times its cells (a long thin staircase) is left to the pieces.
MAX_BOX_CELLS = 16

#: Each logical direction's lattice step (i+, j+, i-, j-).
_STEP = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)


def submapped_face(
    coarse: NDArray[np.float64],
    mids: NDArray[np.float64],
    at: NDArray[np.int64],
    turns: NDArray[np.int64],
    size: float,
) -> tuple[FaceMesh | None, str]:
    """The submapped grid of a one-loop face, or why not.

    Parameters
    ----------
    coarse, mids : (m, 2) float64
        The loop's coarse nodes, counter-clockwise, and the node halfway along each coarse
        segment: the boundary's ``2m`` nodes alternate between them.
    at : (k,) int64
        The vertices that turn, as positions in that alternating loop of ``2m`` nodes,
        increasing.
    turns : (k,) int64
        Their turns in quarter turns: ``+1`` an end, ``-1`` a corner; summing to 4.
    size : float
        No quad edge may be longer than this (times ``1 + TOL.size``).

    Returns
    -------
    (FaceMesh or None, str)
        The grid (nodes ``0 .. 2m - 1`` the coarse nodes then the midpoints, exactly as
        given, then the inner nodes; quads counter-clockwise; no band) and ``""``; or
        ``None`` and why not, with the numbers.

    Examples
    --------
    An L of 2 x 2 with a 1 x 1 notch, its segments 0.5 long: 12 quads, the cut from the
    corner at (1, 1) running on along j down to (1, 0) (its node first).

    >>> import numpy as np
    >>> corner = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    >>> k = [4, 2, 2, 2, 2, 4]
    >>> fine = np.concatenate([np.linspace(p, q, c + 1)[:-1]
    ...                        for p, q, c in zip(corner, np.roll(corner, -1, 0), k)])
    >>> fm, why = submapped_face(fine[0::2], fine[1::2], np.cumsum([0] + k[:-1]),
    ...                          np.array([1, 1, 1, -1, 1, 1]), 1.0)
    >>> why, fm.quads.shape, fm.points[16:].tolist()
    ('', (12, 4), [[1.0, 0.5], [0.5, 0.5], [0.5, 1.0], [0.5, 1.5], [1.5, 0.5]])
    """
    m = len(coarse)
    n = 2 * m
    fine = np.empty((n, 2))
    fine[0::2], fine[1::2] = coarse, mids
    at = np.asarray(at, dtype=np.int64)
    turns = np.asarray(turns, dtype=np.int64)
    node_turn = np.zeros(n, dtype=np.int64)
    node_turn[at] = turns
    d = (np.cumsum(node_turn) - node_turn[0]) % 4  # segment k (node k to k + 1): direction d[k], the first i+
    step = _STEP[d]
    gap = step.sum(axis=0)
    if gap.any():
        count = np.bincount(d, minlength=4)
        return None, (
            f"its logical sides do not close: {count[0]} segments i+ against {count[2]} i-, "
            f"{count[1]} j+ against {count[3]} j-"
        )
    ij = np.concatenate([[[0, 0]], np.cumsum(step, axis=0)[:-1]])
    if len(np.unique(ij, axis=0)) < n:
        return None, "its logical polygon touches itself (two boundary nodes at one lattice position)"
    cells = int(np.prod(np.ptp(ij, axis=0)))
    area = int(abs((ij[:, 0] * np.roll(ij[:, 1], -1) - np.roll(ij[:, 0], -1) * ij[:, 1]).sum())) // 2
    if (
        cells > MAX_BOX_CELLS * area
    ):  # a long thin staircase: the lattice's box, not its quads, would fill memory
        return (
            None,
            f"its lattice's box holds {cells} cells for its {area} quads (at most {MAX_BOX_CELLS} times)",
        )
    if not (np.hypot(*np.diff(fine[np.r_[np.arange(n), 0]], axis=0).T) > 0).all():
        return None, "two of its boundary nodes coincide"
    local = np.empty(n, dtype=np.int64)  # fine node k: coarse node k / 2 or midpoint (k - 1) / 2
    local[0::2] = np.arange(m)
    local[1::2] = m + np.arange(m)
    best: tuple[float, FaceMesh] | None = None
    why = ""
    for turn in (0, 1):  # cuts along j, then along i (the lattice turned a quarter)
        # A quarter turn of the lattice keeps it counter-clockwise: (i, j) -> (-j, i).
        q = ij if turn == 0 else np.stack([-ij[:, 1], ij[:, 0]], axis=1)
        fm, why_cut = _grid(fine, local, q - q.min(axis=0), (d + turn) % 4, node_turn, size)
        if fm is None:
            why = why or why_cut
            continue
        worst = float(scaled_jacobian(fm.points[fm.quads]).min())
        if best is None or worst > best[0]:
            best = (worst, fm)
    if best is None:
        return None, why
    return best[1], ""


def _grid(
    fine: NDArray[np.float64],
    local: NDArray[np.int64],
    ij: NDArray[np.int64],
    d: NDArray[np.int64],
    node_turn: NDArray[np.int64],
    size: float,
) -> tuple[FaceMesh | None, str]:
    """The grid with every cut along j (direction 1 or 3), or why not."""
    n = len(fine)
    w, h = (int(v) for v in ij.max(axis=0))
    ids = np.full((w + 1, h + 1), -1, dtype=np.int64)
    ids[ij[:, 0], ij[:, 1]] = local
    pos = np.full((w + 1, h + 1, 2), np.nan)
    pos[ij[:, 0], ij[:, 1]] = fine
    # Walls between cells: vertical (x = i, row j) and horizontal (y = j, column i).
    vwall = np.zeros((w + 1, h), dtype=bool)
    hwall = np.zeros((w, h + 1), dtype=bool)
    nxt = np.roll(ij, -1, axis=0)
    lo = np.minimum(ij, nxt)
    horizontal = d % 2 == 0
    hwall[lo[horizontal, 0], lo[horizontal, 1]] = True
    vwall[lo[~horizontal, 0], lo[~horizontal, 1]] = True
    # A cell is inside when an odd number of horizontal boundary segments lie below it.
    crossings = np.zeros((w, h + 1), dtype=np.int64)
    np.add.at(crossings, (lo[horizontal, 0], lo[horizontal, 1]), 1)
    inside = (np.cumsum(crossings, axis=1)[:, :h] % 2) == 1
    new = [n]  # the next free node id

    def fresh(count: int) -> NDArray[np.int64]:
        out = np.arange(new[0], new[0] + count)
        new[0] += count
        return out

    for k in np.flatnonzero(node_turn < 0):  # a loop over the corners: each one's cut
        vertical = d[k - 1] if d[k - 1] % 2 else (d[k] + 2) % 4  # on along its j edge
        i, j = ij[k]
        sign = 1 if vertical == 1 else -1
        ahead = ids[i, j + 1 :] if sign > 0 else ids[i, :j][::-1]
        hit = np.flatnonzero(ahead >= 0)
        if len(hit) == 0:
            return None, "a cut from one of its corners meets no boundary"
        j2 = j + sign * (int(hit[0]) + 1)
        a, b = min(j, j2), max(j, j2)
        vwall[i, a:b] = True
        if b - a > 1 and ids[i, a + 1] < 0:  # not the same cut from the corner at its other end
            f = np.linspace(0.0, 1.0, b - a + 1)[1:-1, None]
            pos[i, a + 1 : b] = (1 - f) * pos[i, a] + f * pos[i, b]
            ids[i, a + 1 : b] = fresh(b - a - 1)
    # The rectangles: the inside cells joined across every non-wall.
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    cell = np.arange(w * h).reshape(w, h)
    right = inside[:-1] & inside[1:] & ~vwall[1:-1]
    up = inside[:, :-1] & inside[:, 1:] & ~hwall[:, 1:-1]
    pairs = np.concatenate(
        [np.stack([cell[:-1][right], cell[1:][right]], 1), np.stack([cell[:, :-1][up], cell[:, 1:][up]], 1)]
    )
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(w * h, w * h))
    _, label = connected_components(graph, directed=False)
    label = label.reshape(w, h)
    for r in np.unique(label[inside]):  # a loop over the rectangles
        ci, cj = np.nonzero(inside & (label == r))
        i0, i1, j0, j1 = int(ci.min()), int(ci.max()) + 1, int(cj.min()), int(cj.max()) + 1
        if len(ci) != (i1 - i0) * (j1 - j0):
            return None, "its cuts leave a region that is not a rectangle"
        block = pos[i0 : i1 + 1, j0 : j1 + 1]
        rim = np.ones(block.shape[:2], dtype=bool)
        rim[1:-1, 1:-1] = False
        if np.isnan(block[rim]).any():
            return None, "its cuts leave a rectangle with a side of no nodes"
        if i1 - i0 > 1 and j1 - j0 > 1:
            pos[i0 + 1 : i1, j0 + 1 : j1] = _coons(block[:, 0], block[-1], block[:, -1], block[0])
            ids[i0 + 1 : i1, j0 + 1 : j1] = fresh((i1 - i0 - 1) * (j1 - j0 - 1)).reshape(
                i1 - i0 - 1, j1 - j0 - 1
            )
    ci, cj = np.nonzero(inside)
    quads = np.stack([ids[ci, cj], ids[ci + 1, cj], ids[ci + 1, cj + 1], ids[ci, cj + 1]], axis=1)
    points = np.empty((new[0], 2))
    used = ids >= 0
    points[ids[used]] = pos[used]
    xy = points[quads]
    bad = int((corner_cross(xy - xy[:, :1]) <= 0).any(axis=1).sum())
    if bad:
        return None, f"its submapped grid has {bad} of {len(quads)} quads not strictly convex"
    side = np.diff(np.concatenate([xy, xy[:, :1]], axis=1), axis=1)
    longest = float(np.hypot(side[..., 0], side[..., 1]).max())
    if longest > size * (1 + TOL.size):
        return None, f"its submapped grid has an edge of {longest:.6g}, longer than size={size:.6g}"
    pieces = PlanarPieces(points, np.zeros((0, 3), dtype=np.int64), quads, len(quads))
    return FaceMesh(points, quads, n, pieces), ""


def _coons(
    bottom: NDArray[np.float64],
    right: NDArray[np.float64],
    top: NDArray[np.float64],
    left: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The inner nodes of a rectangle's discrete transfinite interpolation: ``bottom`` and
    ``top`` (a + 1, 2) run along i from the left side, ``left`` and ``right`` (b + 1, 2)
    along j from the bottom; each node's ``(s, t)`` where the lines joining matched
    fractions of opposite sides cross, as :func:`~cadquad.schemes.pieces.submap.submap_face`
    places them. Returns (a - 1, b - 1, 2)."""

    def fractions(p: NDArray[np.float64]) -> NDArray[np.float64]:
        run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        return run / run[-1]

    sb, st = fractions(bottom)[1:-1, None], fractions(top)[1:-1, None]
    tl, tr = fractions(left)[None, 1:-1], fractions(right)[None, 1:-1]
    # |st - sb| < 1 and |tr - tl| < 1, so the two lines cross once.
    s = (sb + tl * (st - sb)) / (1.0 - (st - sb) * (tr - tl))
    t = tl + s * (tr - tl)
    s, t = s[..., None], t[..., None]
    p00, p10, p11, p01 = bottom[0], bottom[-1], top[-1], top[0]
    return (
        (1 - t) * bottom[1:-1, None]
        + t * top[1:-1, None]
        + (1 - s) * left[None, 1:-1]
        + s * right[None, 1:-1]
        - ((1 - s) * (1 - t) * p00 + s * (1 - t) * p10 + s * t * p11 + (1 - s) * t * p01)
    )
