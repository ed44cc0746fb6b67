"""Step 3 of the pieces mesher: triangles merged into convex quadrilaterals, best first.

Pairs of triangles sharing an edge merge into convex quadrilaterals (:func:`merge_pairs`):
in each round every triangle picks its best partner, and pairs that picked each other
merge (a locally dominant matching: the same result as sorting all pairs by quality and
taking them greedily, in a few vectorized rounds), if the quad's scaled Jacobian is at
least :attr:`~cadquad.schemes.pieces.params.PiecesParams.merge_min_sj`; a convex
boundary corner in just two triangles has their pair merge first
(:attr:`~cadquad.schemes.pieces.params.PiecesParams.corner_max`), so the split gives the
corner one quad with its whole angle rather than two with half of it. A triangle left
over joins a neighbouring quad as a pentagon where that splits better
(:func:`absorb_triangles`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.rows import row_all, row_max, row_min
from cadquad.kernels.topology import edge_keys, find, sides
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.values import PlanarPieces

__all__ = ["merge_pairs", "absorb_triangles", "corner_nodes"]


def merge_pairs(pieces: PlanarPieces, params: PiecesParams = DEFAULT) -> PlanarPieces:
    """Merge pairs of triangles sharing an edge into convex quadrilaterals, best first."""
    tri = pieces.triangles
    pts = pieces.points
    nt = len(tri)
    if nt < 2:
        return pieces
    n = np.int64(len(pts))
    # Half-edges: triangle t, local edge j runs tri[t, j] -> tri[t, j+1]; opposite tri[t, j+2].
    he = tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(nt), 3)
    opp = tri[:, [2, 0, 1]].reshape(-1)
    key = edge_keys(he, n, directed=True)
    order = np.argsort(key)
    pos, has_twin = find(key[order], edge_keys(he[:, ::-1], n, directed=True))
    twin = np.where(has_twin, order[pos], -1)
    # Each interior edge once: the half-edge with the smaller index.
    cand = np.flatnonzero(twin > np.arange(len(he)))
    t1, t2 = owner[cand], owner[twin[cand]]
    # Quad a -> d -> b -> c where edge a -> b is in t1 with opposite c, and t2 holds b -> a opposite d.
    a, b = he[cand, 0], he[cand, 1]
    c, d = opp[cand], opp[twin[cand]]
    quad = np.stack([a, d, b, c], axis=1)
    sj = scaled_jacobian(pts[quad])
    corner = corner_nodes(pieces, params.corner_max, count=2)
    first = corner[a] | corner[b]  # the corner's only two pieces are this pair
    ok = sj >= params.merge_min_sj
    cand_t1, cand_t2, quad, sj, first = t1[ok], t2[ok], quad[ok], sj[ok], first[ok]
    # Distinct integer weights: the rank by quality (a corner's pair before all others),
    # ties broken by position, so no two pairs ever tie (a tie could let both take the
    # same triangle).
    weight = np.empty(len(sj), dtype=np.int64)
    weight[np.lexsort((-sj, ~first))] = np.arange(len(sj), 0, -1)
    alive = np.ones(len(sj), dtype=bool)
    free = np.ones(nt, dtype=bool)
    chosen = np.zeros(len(sj), dtype=bool)
    while alive.any():
        idx = np.flatnonzero(alive)
        best = np.full(nt, -1, dtype=np.int64)
        np.maximum.at(best, cand_t1[idx], weight[idx])
        np.maximum.at(best, cand_t2[idx], weight[idx])
        win = idx[(best[cand_t1[idx]] == weight[idx]) & (best[cand_t2[idx]] == weight[idx])]
        if not win.size:  # cannot happen: the best live pair is best for both its triangles
            break
        chosen[win] = True
        free[cand_t1[win]] = False
        free[cand_t2[win]] = False
        alive &= free[cand_t1] & free[cand_t2]
    return PlanarPieces(pts, tri[free], np.concatenate([pieces.quads, quad[chosen]]), pieces.n_direct)


def corner_nodes(pieces: PlanarPieces, max_angle: float, *, count: int) -> NDArray[np.bool_]:
    """Which nodes are convex boundary corners of at most ``max_angle`` degrees in exactly
    ``count`` pieces, (N,) bool.

    A boundary node is one with exactly one piece side leaving it that no piece runs the
    other way (a node where two loops touch has two, and is left out); its angle is the
    sum of its pieces' angles there.
    """
    pts = pieces.points
    n = np.int64(len(pts))
    groups = [g for g in (pieces.triangles, pieces.quads, pieces.pentagons) if len(g)]
    he = np.concatenate([sides(g) for g in groups])
    key = np.sort(edge_keys(he, n, directed=True))
    open_side = ~find(key, edge_keys(he[:, ::-1], n, directed=True))[1]
    leaving = np.bincount(he[open_side, 0], minlength=len(pts))
    nodes = np.concatenate([g.ravel() for g in groups])
    angle = np.concatenate([_corner_angles(pts[g]).ravel() for g in groups])
    total = np.bincount(nodes, weights=angle, minlength=len(pts))
    at = np.bincount(nodes, minlength=len(pts))
    return (leaving == 1) & (at == count) & (total <= np.radians(max_angle))


def _corner_angles(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """The interior angle (radians) at each corner of counter-clockwise convex k-gons (M, k, 2)."""
    k = p.shape[1]
    nxt, prv = (np.arange(k) + 1) % k, (np.arange(k) - 1) % k
    u, v = p[:, nxt] - p, p[:, prv] - p
    return np.arctan2(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0], (u * v).sum(axis=-1))


def _split_quality(
    points: NDArray[np.float64], polys: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The worst scaled Jacobian and the longest edge of the n = 2 split of each convex
    k-gon (straight-edge midpoints), as :func:`split_pieces` would make it."""
    k = polys.shape[1]
    p = points[polys]  # (M, k, 2)
    centre = p.mean(axis=1)
    nxt, prv = (np.arange(k) + 1) % k, (np.arange(k) - 1) % k  # gathers: np.roll's values, cheaper
    mid = 0.5 * (p + p[:, nxt])  # mid[:, j]: the edge j -> j + 1
    quads = np.stack([p, mid, np.broadcast_to(centre[:, None, :], p.shape), mid[:, prv]], axis=2)
    q = quads.reshape(-1, 4, 2)
    longest = row_max(np.sqrt(((q[:, [1, 2, 3, 0]] - q) ** 2).sum(axis=-1)))
    return row_min(scaled_jacobian(q).reshape(-1, k)), row_max(longest.reshape(-1, k))


def absorb_triangles(pieces: PlanarPieces, size: Any, params: PiecesParams = DEFAULT) -> PlanarPieces:
    """Merge each triangle left over by :func:`merge_pairs` into a neighbouring merged
    quadrilateral where the convex pentagon they make splits into better quads than the
    two did (a triangle's three quads are the worst of a mesh) and no quad edge passes
    ``size``: in one round, triangles and quadrilaterals that picked each other."""
    tri, qd, nd = pieces.triangles, pieces.quads, pieces.n_direct
    pts = pieces.points
    if not len(tri) or len(qd) <= nd:
        return pieces
    n = np.int64(len(pts))
    merged = np.arange(nd, len(qd))
    # Triangle edge a -> b (opposite corner c) against quad edge b -> a.
    t_idx = np.repeat(np.arange(len(tri)), 3)
    a = tri.ravel()
    b = tri[:, [1, 2, 0]].ravel()
    c = tri[:, [2, 0, 1]].ravel()
    q_idx = np.repeat(merged, 4)
    qa = qd[merged].ravel()
    qb = qd[merged][:, [1, 2, 3, 0]].ravel()
    pos = np.repeat(np.arange(4)[None, :], len(merged), axis=0).ravel()
    qkey = qb * n + qa  # as the triangle would run it
    order = np.argsort(qkey)
    at, hit = find(qkey[order], a * n + b)
    if not hit.any():
        return pieces
    t = t_idx[hit]
    slot = order[at[hit]]
    q, i = q_idx[slot], pos[slot]
    quad = qd[q]
    rows = np.arange(len(q))
    # The pentagon a, x, y, b, c: the quad from a round to b, then the triangle's corner.
    pent = np.stack(
        [quad[rows, (i + 1) % 4], quad[rows, (i + 2) % 4], quad[rows, (i + 3) % 4], quad[rows, i], c[hit]],
        axis=1,
    )
    xy = pts[pent]
    e = xy[:, [1, 2, 3, 4, 0]] - xy  # np.roll's values by gathers, cheaper
    prev = e[:, [4, 0, 1, 2, 3]]
    convex = row_all((prev[..., 0] * e[..., 1] - prev[..., 1] * e[..., 0]) > 0)
    new, longest = _split_quality(pts, pent)
    old = np.minimum(_split_quality(pts, tri)[0][t], _split_quality(pts, qd[q])[0])
    # A graded size (a callable): the size at the pentagon's centre.
    limit = size(xy.mean(axis=1)) if callable(size) else size
    gain = np.where(convex & (longest <= limit * (1 + TOL.size)), new - old, -np.inf)
    ok = gain > params.absorb_gain
    if not ok.any():
        return pieces
    t, q, pent, gain = t[ok], q[ok], pent[ok], gain[ok]
    weight = np.empty(len(gain), dtype=np.int64)
    weight[np.argsort(-gain, kind="stable")] = np.arange(len(gain), 0, -1)
    best_t = np.full(len(tri), -1, dtype=np.int64)
    best_q = np.full(len(qd), -1, dtype=np.int64)
    np.maximum.at(best_t, t, weight)
    np.maximum.at(best_q, q, weight)
    take = (best_t[t] == weight) & (best_q[q] == weight)
    keep_t = np.ones(len(tri), dtype=bool)
    keep_t[t[take]] = False
    keep_q = np.ones(len(qd), dtype=bool)
    keep_q[q[take]] = False  # never a direct cell: only merged quads were candidates
    return PlanarPieces(pts, tri[keep_t], qd[keep_q], nd, np.concatenate([pieces.pentagons, pent[take]]))
