"""Left-over triangles re-paired after smoothing, no quad below a floor.

The best-first merge (:mod:`~cadquad.schemes.pieces.merge`) strands triangles: a
triangle's split gives three quads about a node in three (an irregular node, and the
mesh's worst quads: ``benchmarks/pieces_origin.py``, docs/graded.md). Where a merged
quadrilateral has two such triangles beside it on two of its sides, the three pieces
are two pairs the other way: the quadrilateral cut along the diagonal that parts those
two sides, each half joined to its triangle (an augmenting path of the matching, free -
pair - free). :func:`repair_triangles` makes that change on the split's quads themselves,
after smoothing: the ten quads of the three pieces become the eight of the two new pairs,
their outer nodes where smoothing put them, the three new nodes (the pairs' centres, the
diagonal's midpoint) placed by a few Laplace steps. A change is taken only if its eight
quads are strictly convex, no edge is longer than the cap and their worst scaled
Jacobian is at least ``floor``, and no boundary node ends further from its ideal count of
quads (:func:`cadquad.kernels.cleanup.ideal_valence`: a flat vertex keeps its two); where
changes overlap the best (by their worst) wins. Then
the quads about each change are smoothed, which never lowers their worst
(:func:`cadquad.kernels.smoothing.smooth`). (Asking too that their mean be at least the
ten's, before that smoothing, left 9 changes on the 33 regions of
``benchmarks/pieces_origin.py``, irregular nodes 4060 -> 4028; without, 46 and 3922, the
mean the same after smoothing.)

Unlike the merge's own augmenting paths (``PiecesParams.augment_min_sj``), which choose
the pieces before the split and the smoothing and let the worst quad fall on 7 of 33
regions by over 0.02, the floor here is the worst after the band's worst quads are raised:
the face's worst ends no lower than without.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels import smoothing
from cadquad.kernels.cleanup import ideal_valence
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.rows import row_max, row_min
from cadquad.kernels.topology import find
from cadquad.schemes.pieces.merge import _dominant
from cadquad.schemes.pieces.values import PlanarPieces

__all__ = ["repair_triangles"]

_NEXT = np.array([1, 2, 3, 0])
#: Laplace steps placing a change's three new nodes before it is judged.
PLACE_STEPS = 8


def repair_triangles(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    pieces: PlanarPieces,
    n_keep: int,
    cap: float | NDArray[np.float64],
    floor: float,
    *,
    sweeps: int = 5,
    method: str = smoothing.DEFAULT_SMOOTHING,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64], int]:
    """The split's quads with triangle - pair - triangle re-paired (see the module
    docstring), where the band's quads (all but the lattice cells) now are, and how many
    were re-paired.

    ``quads`` must be :func:`~cadquad.schemes.pieces.split.split_pieces`' quads of
    ``pieces`` in its order (a triangle's three, the quadrilaterals' four, the pentagons'
    five), nodes renumbered as the caller likes; ``cap``: the longest edge allowed, a
    number or one per quad. The nodes ``0 .. n_keep - 1`` and those of the lattice cells
    taken as they are (``pieces.n_direct``) never move. Returns the points still used (the
    first ``n_keep`` in place), the quads (the unchanged ones first, in their order, then
    the new ones), the band's quads and the count of changes.
    """
    t, nd, nq = len(pieces.triangles), pieces.n_direct, len(pieces.quads)
    cell = np.zeros(len(quads), dtype=bool)
    cell[3 * t : 3 * t + 4 * nd] = True
    unchanged = points, quads, np.flatnonzero(~cell), 0
    if not t or nq <= nd:
        return unchanged
    caps = np.broadcast_to(np.asarray(cap, dtype=np.float64), (len(quads),))
    tri = quads[: 3 * t].reshape(t, 3, 4)  # corner j's quad: corner, mid out, centre, mid in
    first = 3 * t + 4 * nd
    pair = quads[first : 3 * t + 4 * nq].reshape(nq - nd, 4, 4)
    n = np.int64(len(points))
    # A triangle beside a merged quadrilateral: they share the midpoint node of that side.
    t_mid = tri[:, :, 1].ravel()
    p_mid = pair[:, :, 1].ravel()
    order = np.argsort(p_mid)
    at, hit = find(p_mid[order], t_mid)
    if not hit.any():
        return unchanged
    side_t = np.flatnonzero(hit)  # triangle t_idx // 3, its side t_idx % 3 ...
    side_p = order[at[hit]]  # ... against the quadrilateral's side k // 4, k % 4
    k, i = side_p // 4, side_p % 4
    # Two triangles beside one quadrilateral, on sides i1 < i2 (each couple once).
    by = np.argsort(k, kind="stable")
    k, i, tt = k[by], i[by], side_t[by] // 3
    count = np.bincount(k, minlength=nq - nd)
    lo = np.cumsum(count) - count
    a_idx, b_idx = [], []
    for u in range(4):  # a loop over the (at most four) triangles beside one quadrilateral
        for v in range(u + 1, 4):
            ok = count > v
            a_idx.append(lo[ok] + u)
            b_idx.append(lo[ok] + v)
    a, b = np.concatenate(a_idx), np.concatenate(b_idx)
    a, b = a[tt[a] != tt[b]], b[tt[a] != tt[b]]
    if not len(a):
        return unchanged
    kk, i1, i2, t1, t2 = k[a], i[a], i[b], tt[a], tt[b]
    # Each diagonal (0: corners 0 - 2, 1: corners 1 - 3) that parts the two sides.
    cands = []
    for d in (0, 1):  # a loop over the two diagonals
        parts = ((i1 - d) % 4 < 2) != ((i2 - d) % 4 < 2)
        cands.append((np.flatnonzero(parts), d))
    sel = np.concatenate([c for c, _ in cands])
    diag = np.concatenate([np.full(len(c), d) for c, d in cands])
    kk, i1, i2, t1, t2 = kk[sel], i1[sel], i2[sel], t1[sel], t2[sel]
    corner = pair[kk, :, 0]  # (K, 4)
    mids = pair[kk, :, 1]  # side j's midpoint node
    rows = np.arange(len(kk))
    # The new nodes: the diagonal's midpoint, then the two centres, numbered n + 3 c + 0, 1, 2.
    new_mid, c1, c2 = n + 3 * rows, n + 3 * rows + 1, n + 3 * rows + 2
    new = [_pair_quads(tri, corner, mids, t1, i1, diag, new_mid, c1)]
    new.append(_pair_quads(tri, corner, mids, t2, i2, diag, new_mid, c2))
    new_q = np.concatenate(new, axis=1)  # (K, 8, 4)
    # Where the new nodes go.
    e0, e1 = corner[rows, diag], corner[rows, diag + 2]
    extra = np.empty((len(kk), 3, 2))
    extra[:, 0] = 0.5 * (points[e0] + points[e1])
    for j, q4 in enumerate((new[0], new[1])):  # the two new pairs
        extra[:, 1 + j] = points[q4[:, :, 0]].mean(axis=1)
    # A few Laplace steps of the three new nodes (each to the mean of its four neighbours:
    # a centre's are its pair's side midpoints; the diagonal's midpoint's, the diagonal's
    # ends and the two centres), so that they are judged near where smoothing puts them.
    side_mids = [points[np.where(q4[:, :, 1] < n, q4[:, :, 1], 0)] for q4 in new]
    is_new = [q4[:, :, 1] >= n for q4 in new]
    for _ in range(PLACE_STEPS):  # a loop over steps
        for j in (0, 1):  # the two centres
            xy_m = np.where(is_new[j][..., None], extra[:, None, 0], side_mids[j])
            extra[:, 1 + j] = xy_m.mean(axis=1)
        extra[:, 0] = 0.25 * (points[e0] + points[e1] + extra[:, 1] + extra[:, 2])
    allp = np.concatenate([points, extra.reshape(-1, 2)])
    xy = allp[new_q]  # (K, 8, 4, 2)
    sj = scaled_jacobian(xy.reshape(-1, 4, 2)).reshape(len(kk), 8)
    edge = np.sqrt(((xy[:, :, _NEXT] - xy) ** 2).sum(axis=3))
    old_rows = np.concatenate(
        [
            3 * t1[:, None] + np.arange(3),
            3 * t2[:, None] + np.arange(3),
            first + 4 * kk[:, None] + np.arange(4),
        ],
        axis=1,
    )  # (K, 10)
    limit = row_min(caps[old_rows]) * (1 + TOL.size)
    worst = row_min(sj)
    ok = (worst > TOL.jacobian) & (worst >= floor) & (row_max(edge.reshape(len(kk), -1)) <= limit)
    if not ok.any():
        return unchanged
    # A boundary node's quads change with it (a corner of the quadrilateral off the diagonal
    # loses one): none may end further from its ideal count (the right angles in its angle,
    # as the clean-up counts them). Else a flat vertex, given two quads by the split, kept one.
    ideal = np.where(
        np.arange(len(points)) < n_keep, ideal_valence(points, quads, np.arange(len(points)) < n_keep), 0
    )
    valence = np.bincount(quads.ravel(), minlength=len(points))
    old_n, new_n = quads[old_rows].reshape(len(kk), -1), new_q.reshape(len(kk), -1)
    ok &= _valence_kept(old_n, new_n, ok, valence, ideal, n_keep)
    if not ok.any():
        return unchanged
    idx = np.flatnonzero(ok)
    weight = np.empty(len(idx), dtype=np.int64)
    weight[np.lexsort((-idx, worst[idx]))] = np.arange(1, len(idx) + 1)
    members = np.stack([t1[idx], t2[idx], t + kk[idx]], axis=1)
    take = idx[_dominant(members, weight, np.ones(len(idx), dtype=bool), t + nq)]
    for _ in range(len(take)):  # rounds: changes taken together may not worsen a node either
        both = np.zeros(len(kk), dtype=bool)
        both[take] = True
        keep = _valence_kept(old_n, new_n, both, valence, ideal, n_keep, together=True)[take]
        if keep.all():
            break
        take = take[keep]
    if not len(take):
        return unchanged
    gone = np.zeros(len(quads), dtype=bool)
    gone[old_rows[take].ravel()] = True
    out_q = np.concatenate([quads[~gone], new_q[take].reshape(-1, 4)])
    out_cell = np.concatenate([cell[~gone], np.zeros(8 * len(take), dtype=bool)])
    out_caps = np.concatenate([caps[~gone], np.repeat(limit[take] / (1 + TOL.size), 8)])
    p = allp
    if sweeps:  # the quads about the changes smoothed, the zone's own boundary held
        p = _smooth_about(p, out_q, int((~gone).sum()), out_caps, out_cell, sweeps, method)
    used = np.bincount(out_q.ravel(), minlength=len(p)) > 0
    used[:n_keep] = True
    rank = np.cumsum(used) - 1
    return p[used], rank[out_q], np.flatnonzero(~out_cell), len(take)


def _valence_kept(old_n, new_n, on, valence, ideal, n_keep, together=False):  # type: ignore[no-untyped-def]
    """(K,) bool: for each change ``on``, none of its boundary nodes (``< n_keep``) ends
    further from ``ideal`` than it is (``valence``); ``old_n`` / ``new_n``: the nodes of
    its old / new quads (K, 40) / (K, 32), a node once per quad. ``together``: the changes
    ``on`` applied at once, each failing where a node it changes ends worse."""
    rows = np.flatnonzero(on)
    o, w = old_n[rows], new_n[rows]
    cand = np.concatenate([np.repeat(rows, o.shape[1]), np.repeat(rows, w.shape[1])])
    node = np.concatenate([o.ravel(), w.ravel()])
    step = np.concatenate([np.full(o.size, -1), np.full(w.size, 1)])
    at = node < n_keep
    cand, node, step = cand[at], node[at], step[at]
    out = np.ones(len(on), dtype=bool)
    if not len(node):
        return out
    if together:  # every change's steps summed per node
        delta = np.bincount(node, weights=step, minlength=len(valence)).astype(np.int64)
        new_v = valence + delta
        worse = np.abs(new_v - ideal) > np.abs(valence - ideal)
        hit = worse[node] & (delta[node] != 0)
        out[cand[hit]] = False
        return out
    key, inv = np.unique(cand * np.int64(len(valence)) + node, return_inverse=True)
    delta = np.bincount(inv.ravel(), weights=step).astype(np.int64)
    c, v = key // len(valence), key % len(valence)
    worse = np.abs(valence[v] + delta - ideal[v]) > np.abs(valence[v] - ideal[v])
    out[c[worse]] = False
    return out


def _pair_quads(tri, corner, mids, tt, side, diag, new_mid, centre):  # type: ignore[no-untyped-def]
    """The four quads (K, 4, 4) of the new pair: triangle ``tt`` joined across the
    quadrilateral's side ``side`` to the half of it on that side of diagonal ``diag``
    (``new_mid``: the diagonal's new midpoint node; ``centre``: the pair's). The triangle's
    side on the quadrilateral is the one with that side's midpoint node; it runs it
    backwards (from ``q[side + 1]`` to ``q[side]``)."""
    rows = np.arange(len(tt))
    m = mids[rows, side]
    s = np.argmax(tri[tt, :, 1] == m[:, None], axis=1)  # the triangle's side on the quadrilateral
    apex = tri[tt, (s + 2) % 3, 0]
    m_ab = tri[tt, (s + 1) % 3, 1]  # the triangle's side from q[side] (its corner s + 1) to its apex
    m_bc = tri[tt, (s + 2) % 3, 1]  # from the apex to q[side + 1] (its corner s)
    a, c = corner[rows, side], corner[rows, (side + 1) % 4]
    # The half's third corner: the diagonal's end not on the side.
    on_start = (side - diag) % 2 == 0  # q[side] is a diagonal end: the third is q[side + 2]
    third = np.where(on_start, corner[rows, (side + 2) % 4], corner[rows, (side + 3) % 4])
    m_cd = np.where(on_start, mids[rows, (side + 1) % 4], new_mid)
    m_da = np.where(on_start, new_mid, mids[rows, (side + 3) % 4])
    # Corners a, apex, c, third; sides a - apex, apex - c, c - third, third - a.
    corners = np.stack([a, apex, c, third], axis=1)
    sm = np.stack([m_ab, m_bc, m_cd, m_da], axis=1)
    prev = sm[:, [3, 0, 1, 2]]
    cen = np.broadcast_to(centre[:, None], corners.shape)
    return np.stack([corners, sm, cen, prev], axis=2)


def _smooth_about(p, q, n_old, caps, cell, sweeps, method):  # type: ignore[no-untyped-def]
    """``p`` with the band's quads about the new ones (``q[n_old:]``) smoothed, the zone's
    own boundary held (the face's boundary and the lattice cells' nodes are on it)."""
    changed = np.zeros(len(p), dtype=bool)
    changed[q[n_old:].ravel()] = True
    near = np.flatnonzero(changed[q].any(axis=1) & ~cell)
    few, loc = np.unique(q[near], return_inverse=True)
    out = p.copy()
    opts = {"method": method, "sweeps": sweeps, "max_edge": caps[near], "shorten": False}
    out[few] = smoothing.smooth(p[few], loc.reshape(-1, 4), **opts)[0]
    return out


def raise_band(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    band: NDArray[np.int64],
    n_keep: int,
    cap: float | NDArray[np.float64],
) -> tuple[NDArray[np.float64], float]:
    """``points`` with the band's worst quads raised
    (:func:`~cadquad.kernels.smoothing.improve_worst`; the nodes ``0 .. n_keep - 1`` and
    those of quads outside the band held), and the band's worst scaled Jacobian then: the
    floor for :func:`repair_triangles` and the clean-up. ``cap``: a number, or one per quad."""
    inside = np.zeros(len(quads), dtype=bool)
    inside[band] = True
    nodes, local = np.unique(quads[band], return_inverse=True)
    sub = local.reshape(-1, 4)
    fixed = (nodes < n_keep) | np.isin(nodes, quads[~inside])
    sub_cap = cap if np.ndim(cap) == 0 else np.asarray(cap)[band]
    moved = smoothing.improve_worst(points[nodes], sub, ~fixed, max_edge=sub_cap)
    out = points.copy()
    out[nodes] = moved
    return out, float(scaled_jacobian(moved[sub]).min())
