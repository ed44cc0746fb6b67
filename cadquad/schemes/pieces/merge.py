"""Step 3 of the pieces mesher: triangles merged into convex quadrilaterals, best first.

Pairs of triangles sharing an edge merge into convex quadrilaterals (:func:`merge_pairs`):
in each round every triangle picks its best partner, and pairs that picked each other
merge (a locally dominant matching: the same result as sorting all pairs by quality and
taking them greedily, in a few vectorized rounds), if the quad's scaled Jacobian is at
least :attr:`~cadquad.schemes.pieces.params.PiecesParams.merge_min_sj`; a convex
boundary corner in just two triangles has their pair merge first
(:attr:`~cadquad.schemes.pieces.params.PiecesParams.corner_max`), so the split gives the
corner one quad with its whole angle rather than two with half of it. Best first
strands triangles beside the pairs it took; with
:attr:`~cadquad.schemes.pieces.params.PiecesParams.augment_min_sj` set (off by default:
measured in docs/graded.md, "Fewer triangles left over"), rounds of augmenting paths
re-pair them (:func:`_augment`). A triangle left over joins a neighbouring quad as a
pentagon where that splits better (:func:`absorb_triangles`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import ParameterError
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.rows import gather, row_all, row_any, row_max, row_min, row_sum
from cadquad.kernels.topology import edge_keys, find, sides
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.values import PlanarPieces

__all__ = ["merge_pairs", "absorb_triangles", "corner_nodes"]


def merge_pairs(pieces: PlanarPieces, params: PiecesParams = DEFAULT) -> PlanarPieces:
    """Merge pairs of triangles sharing an edge into convex quadrilaterals, best first.

    Raises
    ------
    ParameterError
        If ``params.augment_min_sj`` is set outside (0, 1]: a quad of scaled Jacobian 0
        or less is not strictly convex.
    """
    if params.augment_min_sj is not None and not 0.0 < params.augment_min_sj <= 1.0:
        raise ParameterError(
            f"augment_min_sj must be in (0, 1] (a scaled Jacobian; 0 or less is a quad not "
            f"strictly convex), got {params.augment_min_sj}"
        )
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
    sj = scaled_jacobian(gather(pts, quad))  # rows by np.take: the same, a few times faster
    corner = corner_nodes(pieces, params.corner_max, count=2)
    first = corner[a] | corner[b]  # the corner's only two pieces are this pair
    floor = (
        params.merge_min_sj
        if params.augment_min_sj is None
        else min(params.merge_min_sj, params.augment_min_sj)
    )
    ok = sj >= floor
    t1, t2, quad, sj, first = t1[ok], t2[ok], gather(quad, np.flatnonzero(ok)), sj[ok], first[ok]
    # Distinct integer weights: the rank by quality (a corner's pair before all others),
    # ties broken by position, so no two pairs ever tie (a tie could let both take the
    # same triangle).
    weight = np.empty(len(sj), dtype=np.int64)
    weight[np.lexsort((-sj, ~first))] = np.arange(len(sj), 0, -1)
    chosen = _dominant(np.stack([t1, t2], axis=1), weight, sj >= params.merge_min_sj, nt)
    if params.augment_min_sj is not None:
        chosen = _augment(pieces, t1, t2, quad, sj, first, chosen, sj >= params.augment_min_sj)
    free = np.ones(nt, dtype=bool)
    free[t1[chosen]] = False
    free[t2[chosen]] = False
    kept, merged = gather(tri, np.flatnonzero(free)), gather(quad, np.flatnonzero(chosen))
    return PlanarPieces(pts, kept, np.concatenate([pieces.quads, merged]), pieces.n_direct)


def corner_nodes(pieces: PlanarPieces, max_angle: float, *, count: int) -> NDArray[np.bool_]:
    """Which nodes are convex boundary corners of at most ``max_angle`` degrees in exactly
    ``count`` pieces, (N,) bool.

    A boundary node is one with exactly one piece side leaving it that no piece runs the
    other way (a node where two loops touch has two, and is left out); its angle is the
    sum of its pieces' angles there.
    """
    boundary, at, total = _boundary_angles(pieces)
    return boundary & (at == count) & (total <= np.radians(max_angle))


def _boundary_angles(
    pieces: PlanarPieces,
) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
    """Which nodes are on the boundary (:func:`corner_nodes`), in how many pieces each
    node is, and the sum of its pieces' angles there (radians), each (N,)."""
    pts = pieces.points
    n = np.int64(len(pts))
    groups = [g for g in (pieces.triangles, pieces.quads, pieces.pentagons) if len(g)]
    he = np.concatenate([sides(g) for g in groups])
    key = np.sort(edge_keys(he, n, directed=True))
    open_side = ~find(key, edge_keys(he[:, ::-1], n, directed=True))[1]
    leaving = np.bincount(he[open_side, 0], minlength=len(pts))
    nodes = np.concatenate([g.ravel() for g in groups])
    angle = np.concatenate([_corner_angles(gather(pts, g)).ravel() for g in groups])
    total = np.bincount(nodes, weights=angle, minlength=len(pts))
    at = np.bincount(nodes, minlength=len(pts))
    return leaving == 1, at, total


def _corner_angles(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """The interior angle (radians) at each corner of counter-clockwise convex k-gons (M, k, 2)."""
    k = p.shape[1]
    nxt, prv = (np.arange(k) + 1) % k, (np.arange(k) - 1) % k
    u, v = p[:, nxt] - p, p[:, prv] - p
    return np.arctan2(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0], row_sum(u * v))


def _split_quads(points: NDArray[np.float64], polys: NDArray[np.int64]) -> NDArray[np.float64]:
    """The n = 2 split of each convex k-gon (straight-edge midpoints), as
    :func:`split_pieces` would make it: (M * k, 4, 2), the k quads of each in turn."""
    k = polys.shape[1]
    p = gather(points, polys)  # (M, k, 2)
    centre = p.mean(axis=1)
    nxt, prv = (np.arange(k) + 1) % k, (np.arange(k) - 1) % k  # gathers: np.roll's values, cheaper
    mid = 0.5 * (p + p[:, nxt])  # mid[:, j]: the edge j -> j + 1
    quads = np.stack([p, mid, np.broadcast_to(centre[:, None, :], p.shape), mid[:, prv]], axis=2)
    return quads.reshape(-1, 4, 2)


def _split_quality(
    points: NDArray[np.float64], polys: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The worst scaled Jacobian and the longest edge of the split of each convex k-gon
    (:func:`_split_quads`)."""
    k = polys.shape[1]
    q = _split_quads(points, polys)
    longest = row_max(np.sqrt(row_sum((q[:, [1, 2, 3, 0]] - q) ** 2)))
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
    qm = gather(qd, merged)
    qa = qm.ravel()
    qb = qm[:, [1, 2, 3, 0]].ravel()
    pos = np.repeat(np.arange(4)[None, :], len(merged), axis=0).ravel()
    qkey = qb * n + qa  # as the triangle would run it
    order = np.argsort(qkey)
    at, hit = find(qkey[order], a * n + b)
    if not hit.any():
        return pieces
    t = t_idx[hit]
    slot = order[at[hit]]
    q, i = q_idx[slot], pos[slot]
    quad = gather(qd, q)
    rows = np.arange(len(q))
    # The pentagon a, x, y, b, c: the quad from a round to b, then the triangle's corner.
    pent = np.stack(
        [quad[rows, (i + 1) % 4], quad[rows, (i + 2) % 4], quad[rows, (i + 3) % 4], quad[rows, i], c[hit]],
        axis=1,
    )
    xy = gather(pts, pent)
    e = xy[:, [1, 2, 3, 4, 0]] - xy  # np.roll's values by gathers, cheaper
    prev = e[:, [4, 0, 1, 2, 3]]
    convex = row_all((prev[..., 0] * e[..., 1] - prev[..., 1] * e[..., 0]) > 0)
    new, longest = _split_quality(pts, pent)
    old = np.minimum(_split_quality(pts, tri)[0][t], _split_quality(pts, quad)[0])
    # A graded size (a callable): the size at the pentagon's centre.
    limit = size(xy.mean(axis=1)) if callable(size) else size
    gain = np.where(convex & (longest <= limit * (1 + TOL.size)), new - old, -np.inf)
    ok = gain > params.absorb_gain
    if not ok.any():
        return pieces
    t, q, pent, gain = t[ok], q[ok], pent[ok], gain[ok]
    # Not a pentagon holding a boundary node's whole angle where that is flat: its quad
    # there would keep the angle between the node's two boundary midpoints, which no
    # smoothing moves (a pair's merge refuses it by its scaled Jacobian). Unless the
    # triangle's corners are all on the boundary: then its own split keeps its shape too.
    boundary, at, total = _boundary_angles(pieces)
    whole = boundary & (at == 2) & (total > np.radians(params.lone_corner_max))
    ok = ~((whole[pent[:, 0]] | whole[pent[:, 3]]) & ~row_all(boundary[tri[t]]))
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
    kept = (gather(tri, np.flatnonzero(keep_t)), gather(qd, np.flatnonzero(keep_q)))
    return PlanarPieces(
        pts, *kept, nd, np.concatenate([pieces.pentagons, gather(pent, np.flatnonzero(take))])
    )


def _dominant(
    members: NDArray[np.int64], weight: NDArray[np.int64], alive: NDArray[np.bool_], n: int
) -> NDArray[np.bool_]:
    """A locally dominant matching, (M,) bool: in rounds, each of the ``alive`` candidates
    (rows of ``members``: the triangles each would take, of ``n``) best by its distinct
    ``weight`` at all its triangles is taken, and candidates holding a taken triangle
    die; the same as taking them greedily by weight, in a few vectorized rounds."""
    take = np.zeros(len(members), dtype=bool)
    used = np.zeros(n, dtype=bool)
    alive = alive.copy()
    while alive.any():
        idx = np.flatnonzero(alive)
        best = np.full(n, -1, dtype=np.int64)
        np.maximum.at(best, members[idx].ravel(), np.repeat(weight[idx], members.shape[1]))
        win = idx[row_all(best[members[idx]] == weight[idx, None])]
        if not win.size:  # cannot happen: the best live candidate is best at all its triangles
            break
        take[win] = True
        used[members[win].ravel()] = True
        alive &= ~row_any(used[members])
    return take


def _augment(
    pieces: PlanarPieces,
    t1: NDArray[np.int64],
    t2: NDArray[np.int64],
    quad: NDArray[np.int64],
    sj: NDArray[np.float64],
    first: NDArray[np.bool_],
    chosen: NDArray[np.bool_],
    usable: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """The pairs ``chosen`` of :func:`merge_pairs` (triangles ``t1``, ``t2`` making
    ``quad`` of scaled Jacobian ``sj``, a corner's pair where ``first``) with more pairs:
    rounds of augmenting paths, (P,) bool.

    A path runs from a free triangle through one or two merged pairs to another free
    triangle (free - pair - free, free - pair - pair - free), each of its new pairs
    ``usable``; flipping it re-pairs its triangles along it: one quadrilateral more, two
    triangles fewer. A corner's pair is never flipped. A path is taken only if its new
    quadrilaterals split (:func:`_split_quads`) no worse than its old pieces did, in the
    worst scaled Jacobian and in the mean: without the worst's test the flips made thin
    rhombi between close holes (the mean scaled Jacobian of ``vent_hex_panel``'s
    perforated faces fell from 0.903 to 0.876); the mean's raised the mean of 80 random
    plates' worst quads from 0.299 to 0.303 (0.301 without the flips; 0.305 with the ranking
    below). In each round the paths are ranked by their new quadrilaterals' worst scaled
    Jacobian, then their split's mean, and those best at each of their triangles flip; the
    rounds stop when none is left.
    """
    nt = len(pieces.triangles)
    if not usable.any():
        return chosen
    # The scaled Jacobians of each piece's split quads, computed the first time a path
    # needs them.
    split_tri = np.full((nt, 3), np.nan)
    split_pair = np.full((len(sj), 4), np.nan)
    while True:
        on = np.flatnonzero(chosen)
        if nt - 2 * len(on) < 2:  # a path needs two free triangles
            break
        mate = np.full(nt, -1, dtype=np.int64)
        pair = np.full(nt, -1, dtype=np.int64)
        mate[t1[on]], mate[t2[on]] = t2[on], t1[on]
        pair[t1[on]] = pair[t2[on]] = on
        free = mate < 0
        e = np.flatnonzero(usable & ~chosen)
        src, dst, eid = np.concatenate([t1[e], t2[e]]), np.concatenate([t2[e], t1[e]]), np.concatenate([e, e])
        held = ~free & ~first[np.maximum(pair, 0)]  # merged, and not a corner's pair
        hang = free[src] & held[dst]
        if not hang.any():
            break
        # The path ends: the free triangles beside each merged one (at most two: its
        # third neighbour is its mate), grouped by the merged triangle.
        order = np.argsort(dst[hang], kind="stable")
        end_t, end_at, end_e = src[hang][order], dst[hang][order], eid[hang][order]
        count = np.bincount(end_at, minlength=nt)
        hi = np.cumsum(count)
        lo = hi - count
        last = len(end_t) - 1
        # Each path: its triangles (padded to 6 by repeating its end), its new pairs and
        # its old ones (padded by repeating one).
        tris, new, old = [], [], []
        # Free u - x = y - free v, each path once (x < y).
        x = end_at
        y = mate[x]
        for k in (0, 1):  # the (at most two) ends at y
            j = np.minimum(lo[y] + k, last)
            ok = (x < y) & (lo[y] + k < hi[y]) & (end_t[j] != end_t)
            i, j, v = np.flatnonzero(ok), j[ok], end_t[j[ok]]
            tris.append(np.stack([end_t[i], x[i], y[i], v, v, v], axis=1))
            new.append(np.stack([end_e[i], end_e[j], end_e[j]], axis=1))
            old.append(np.stack([pair[x[i]], pair[x[i]]], axis=1))
        # Free u - x1 = y1 - x2 = y2 - free v, through a step y1 - x2 between two pairs,
        # each path once (y1 < x2).
        mid = held[src] & held[dst] & (mate[src] != dst) & (src < dst)
        y1, x2, step = src[mid], dst[mid], eid[mid]
        x1, y2 = mate[y1], mate[x2]
        for k1 in (0, 1):
            for k2 in (0, 1):
                ju = np.minimum(lo[x1] + k1, last)
                jv = np.minimum(lo[y2] + k2, last)
                ok = (lo[x1] + k1 < hi[x1]) & (lo[y2] + k2 < hi[y2]) & (end_t[ju] != end_t[jv])
                ju, jv = ju[ok], jv[ok]
                tris.append(np.stack([end_t[ju], x1[ok], y1[ok], x2[ok], y2[ok], end_t[jv]], axis=1))
                new.append(np.stack([end_e[ju], step[ok], end_e[jv]], axis=1))
                old.append(np.stack([pair[x1[ok]], pair[x2[ok]]], axis=1))
        paths, new_e, old_e = np.concatenate(tris), np.concatenate(new), np.concatenate(old)
        if not len(paths):
            break
        ends = paths[:, [0, 5]]
        for cache, polys, at in (
            (split_tri, pieces.triangles, ends),
            (split_pair, quad, np.c_[new_e, old_e]),
        ):
            need = np.unique(at[np.isnan(cache[at][..., 0])])
            cache[need] = scaled_jacobian(_split_quads(pieces.points, polys[need])).reshape(cache[need].shape)
        # The old pieces' split quads against the new ones', worst and mean (a path
        # through one pair repeats its last end, new pair and old pair: counted once).
        two = paths[:, 3] != paths[:, 5]
        tri_q, old_q, new_q = split_tri[ends], split_pair[old_e], split_pair[new_e]
        old_worst = np.minimum(row_min(tri_q.reshape(len(paths), -1)), row_min(old_q.reshape(len(paths), -1)))
        new_worst = row_min(new_q.reshape(len(paths), -1))
        old_mean = (tri_q.sum(axis=(1, 2)) + old_q[:, 0].sum(axis=1) + two * old_q[:, 1].sum(axis=1)) / (
            10 + 4 * two
        )
        new_mean = (new_q[:, :2].sum(axis=(1, 2)) + two * new_q[:, 2].sum(axis=1)) / (8 + 4 * two)
        keep = (new_worst >= old_worst) & (new_mean >= old_mean)
        paths, new_e, old_e = paths[keep], new_e[keep], old_e[keep]
        if not len(paths):
            break
        weight = np.empty(len(paths), dtype=np.int64)
        weight[np.lexsort((new_mean[keep], row_min(sj[new_e])))] = np.arange(1, len(paths) + 1)
        take = _dominant(paths, weight, np.ones(len(paths), dtype=bool), nt)  # as the pairs
        chosen = chosen.copy()
        chosen[old_e[take].ravel()] = False
        chosen[new_e[take].ravel()] = True
    return chosen
