"""The clean-up's operations (:mod:`cadquad.kernels.cleanup`): one round's view of the mesh
and, for each kind of operation, its candidates' claims, scores and the function that
applies the winners (edge swaps, diagonal collapses, doublet removals, pair merges)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import norm2, scaled_jacobian

_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])
_ROLL = np.array([[0, 1, 2, 3], [1, 2, 3, 0], [2, 3, 0, 1], [3, 0, 1, 2]])


class _Mesh:
    """One round's view of the mesh: its arrays and what every operation reads from them."""

    def __init__(self, p, q, fixed, caps, ideal, min_sj, floor, seed=None):  # type: ignore[no-untyped-def]
        self.p, self.q, self.fixed, self.caps, self.ideal = p, q, fixed, caps, ideal
        self.min_sj, self.floor = min_sj, floor
        #: The nodes an operation may be found from (None: all).
        self.seed = np.ones(len(p), dtype=bool) if seed is None else seed
        self.n = len(p)
        self.valence = np.bincount(q.ravel(), minlength=self.n)
        # Node-quad incidence: node i's slots (flat indices into q) are
        # slots[start[i] : start[i + 1]].
        self.slots = np.argsort(q.ravel(), kind="stable")
        self.start = np.concatenate([[0], np.cumsum(self.valence)])
        self.sj = scaled_jacobian(p[q])
        self.free3 = ~fixed & (self.valence == 3)
        #: Losing a quad lowers the node's deviation (else raises it) ...
        self.high = self.valence > ideal
        #: ... and gaining one lowers it.
        self.low = self.valence < ideal

    def around(self, node: NDArray[np.int64], k: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The quads of nodes that are in exactly ``k`` and the node's corner in each (K, k)."""
        slot = self.slots[self.start[node][:, None] + np.arange(k)]
        return slot // 4, slot % 4

    def adjacent(self, u: NDArray[np.int64], w: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether an edge joins ``u`` and ``w``."""
        if not len(u):
            return np.zeros(0, dtype=bool)
        most = int(self.valence[u].max())
        at = self.start[u][:, None] + np.arange(most)
        valid = np.arange(most) < self.valence[u][:, None]
        slot = self.slots[np.minimum(at, len(self.slots) - 1)]
        quad, corner = slot // 4, slot % 4
        near = (self.q[quad, _NEXT[corner]] == w[:, None]) | (self.q[quad, _PREV[corner]] == w[:, None])
        return (valid & near).any(axis=1)

    def change(self, node: NDArray[np.int64], by: int) -> NDArray[np.int64]:
        """How much the node's deviation drops when its valence changes ``by`` (+1 or -1)."""
        v = self.valence[node]
        return np.abs(v - self.ideal[node]) - np.abs(v + by - self.ideal[node])


def _corners(
    p: NDArray[np.float64], new: NDArray[np.int64], extra: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The corners of candidate quads ``new`` (K, j, 4) whose one new node, numbered
    ``len(p) + k`` in candidate ``k``, sits at ``extra[k]``."""
    n = len(p)
    xy = p[np.minimum(new, n - 1)]
    if len(extra):
        xy = np.where((new >= n)[..., None], extra[np.clip(new - n, 0, len(extra) - 1)], xy)
    return xy


def _ok(
    mesh: _Mesh, new: NDArray[np.int64], extra: NDArray[np.float64], old_worst: NDArray[np.float64]
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Whether the new quads (K, j, 4) of each candidate are strictly convex and no worse
    than allowed, and their worst scaled Jacobian (K,)."""
    worst = scaled_jacobian(_corners(mesh.p, new, extra)).min(axis=1)
    allowed = np.maximum(np.minimum(old_worst, mesh.min_sj), mesh.floor)
    return (worst > TOL.jacobian) & (worst >= allowed), worst


def _place(mesh: _Mesh, new: NDArray[np.int64], guesses: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """The best of a few positions (each (K, 2)) for each candidate's one new node: the
    one whose quads' worst scaled Jacobian is highest (K, 2)."""
    xy = np.stack([_corners(mesh.p, new, g) for g in guesses])  # one call for all guesses
    worst = scaled_jacobian(xy).min(axis=2).T
    return np.stack(guesses, axis=1)[np.arange(len(new)), worst.argmax(axis=1)]


def _none(width: int):  # type: ignore[no-untyped-def]
    """No candidate."""
    return np.zeros((0, width), np.int64), np.zeros(0), lambda *a: None


def _swaps(mesh: _Mesh):  # type: ignore[no-untyped-def]
    """Edge swaps: claims, scores and the function that applies the winners. A swap's gain
    is positive only if an end of its edge is above its ideal valence: only those edges are
    looked at."""
    p, q, n = mesh.p, mesh.q, mesh.n
    side = np.flatnonzero(((mesh.high[q] | mesh.high[q[:, _NEXT]]) & mesh.seed[q]).ravel())  # side a -> b
    qa, ia = side // 4, side % 4
    a, b = q[qa, ia], q[qa, _NEXT[ia]]
    if not len(side):
        return _none(6)
    # The twin side b -> a: in a's quad whose corner before a is b.
    most = int(mesh.valence[a].max())
    at = mesh.start[a][:, None] + np.arange(most)
    slot = mesh.slots[np.minimum(at, len(mesh.slots) - 1)]
    hit = (np.arange(most) < mesh.valence[a][:, None]) & (q[slot // 4, _PREV[slot % 4]] == b[:, None])
    twin = slot[np.arange(len(side)), hit.argmax(axis=1)]
    keep = hit.any(axis=1) & (a < b)  # interior edges, each once
    qa, ia, a, b, twin = qa[keep], ia[keep], a[keep], b[keep], twin[keep]
    qb, ib = twin // 4, _PREV[twin % 4]
    rows = np.arange(len(qa))[:, None]
    x1, x2 = q[qa[:, None], _ROLL[ia]][rows[:, 0], 2:].T
    y1, y2 = q[qb[:, None], _ROLL[ib]][rows[:, 0], 2:].T
    hexagon = np.stack([a, y1, y2, b, x1, x2], axis=1)
    hs = np.sort(hexagon, axis=1)
    distinct = (hs[:, 1:] != hs[:, :-1]).all(axis=1)
    # A free end must keep three quads.
    enough = ~((~mesh.fixed[a] & (mesh.valence[a] < 4)) | (~mesh.fixed[b] & (mesh.valence[b] < 4)))
    ends = mesh.change(a, -1) + mesh.change(b, -1)
    out = []
    for u, w, new in (  # the two other diagonals of the hexagon
        (y1, x1, np.stack([np.stack([y1, y2, b, x1], 1), np.stack([x1, x2, a, y1], 1)], 1)),
        (y2, x2, np.stack([np.stack([y2, b, x1, x2], 1), np.stack([x2, a, y1, y2], 1)], 1)),
    ):
        gain = ends + mesh.change(u, 1) + mesh.change(w, 1)
        cap = np.minimum(mesh.caps[qa], mesh.caps[qb])
        short = np.hypot(*(p[u] - p[w]).T) <= cap * (1 + TOL.size)
        cand = np.flatnonzero(distinct & enough & (gain > 0) & short)
        cand = cand[~mesh.adjacent(u[cand], w[cand])]
        good, worst = _ok(mesh, new[cand], np.zeros((0, 2)), np.minimum(mesh.sj[qa[cand]], mesh.sj[qb[cand]]))
        c = cand[good]
        out.append((c, gain[c] + 0.1 * worst[good], new[c], np.stack([u[c], w[c]], axis=1)))
    # One of the two diagonals per edge: the better.
    idx = np.concatenate([o[0] for o in out])
    score = np.concatenate([o[1] for o in out])
    new = np.concatenate([o[2] for o in out])
    ends_uw = np.concatenate([o[3] for o in out])
    pick = np.lexsort((-score, idx))
    pick = pick[np.r_[True, idx[pick][1:] != idx[pick][:-1]]] if len(pick) else pick
    idx, score, new, ends_uw = idx[pick], score[pick], new[pick], ends_uw[pick]
    claim = np.column_stack([qa[idx] + n, qb[idx] + n, a[idx], b[idx], ends_uw])
    qa_c, qb_c = qa[idx], qb[idx]

    def apply(p, q, caps, gone, won):  # type: ignore[no-untyped-def]
        cap = np.minimum(caps[qa_c[won]], caps[qb_c[won]])
        q[qa_c[won]] = new[won, 0]
        q[qb_c[won]] = new[won, 1]
        caps[qa_c[won]] = caps[qb_c[won]] = cap

    return claim, score, apply


def _collapses(mesh: _Mesh):  # type: ignore[no-untyped-def]
    """Diagonal collapses: claims, scores and the function that applies the winners. The
    two other corners lose a quad each: worth it only if one is above its ideal."""
    p, q, n, fixed, valence = mesh.p, mesh.q, mesh.n, mesh.fixed, mesh.valence
    rolled = np.concatenate([q, q[:, _ROLL[1]]])  # each quad from either diagonal's first corner
    quad = np.tile(np.arange(len(q)), 2)
    keep = (
        mesh.free3[rolled[:, 0]]
        & mesh.seed[rolled[:, 0]]
        & mesh.free3[rolled[:, 2]]
        & (mesh.high[rolled[:, 1]] | mesh.high[rolled[:, 3]])
    )
    rolled, quad = rolled[keep], quad[keep]
    if not len(quad):
        return _none(9)
    p0, p1, p2, p3 = rolled.T

    def others(node):  # type: ignore[no-untyped-def]
        """The node's two quads other than ``quad``, (K, 2)."""
        around = mesh.around(node, 3)[0]
        return np.sort(np.where(around != quad[:, None], around, -1), axis=1)[:, 1:]

    ring = np.concatenate([others(p0), others(p2)], axis=1)  # (K, 4) quads about the merged node
    nodes = q[ring]  # (K, 4, 4)
    own = np.stack([p0, p0, p2, p2], axis=1)[..., None]
    at_m = nodes == own
    # Nodes of p0's quads and of p2's (but the two themselves) meet only at p1 and p3.
    s0 = np.where(at_m[:, :2], -1, nodes[:, :2]).reshape(-1, 8)
    s2 = np.where(at_m[:, 2:], -2, nodes[:, 2:]).reshape(-1, 8)
    meet = s0[:, :, None] == s2[:, None, :]
    allowed = (s0 == p1[:, None]) | (s0 == p3[:, None])
    clean = ~(meet & ~allowed[:, :, None]).any(axis=(1, 2))
    pos = at_m.argmax(axis=2)
    kk = np.arange(len(quad))[:, None]
    jj = np.arange(4)[None, :]
    prev = nodes[kk, jj, (pos + 3) % 4]
    nxt = nodes[kk, jj, (pos + 1) % 4]
    # The merged node, numbered after the mesh's nodes in the trial quads, at the best of
    # its four edge neighbours' centre (each seen twice), the diagonal's midpoint and either end.
    new = np.where(at_m, n + np.arange(len(quad))[:, None, None], nodes)
    centre = 0.5 * (p[prev].mean(axis=1) + p[nxt].mean(axis=1))
    centre = _place(mesh, new, [centre, 0.5 * (p[p0] + p[p2]), p[p0], p[p2]])
    cap = mesh.caps[ring].min(axis=1)
    reach = np.maximum(
        norm2(centre[:, None] - p[prev]).max(axis=1), norm2(centre[:, None] - p[nxt]).max(axis=1)
    )
    side_ok = (~fixed[p1] & (valence[p1] >= 4) | fixed[p1] & (valence[p1] >= 2)) & (
        ~fixed[p3] & (valence[p3] >= 4) | fixed[p3] & (valence[p3] >= 2)
    )
    gain = 2 + mesh.change(p1, -1) + mesh.change(p3, -1)
    good, worst = _ok(mesh, new, centre, np.minimum(mesh.sj[quad], mesh.sj[ring].min(axis=1)))
    c = np.flatnonzero(clean & side_ok & (gain > 0) & (reach <= cap * (1 + TOL.size)) & good)
    claim = np.concatenate([np.column_stack([quad[c], ring[c]]) + n, rolled[c]], axis=1)
    score = gain[c] + 0.1 * worst[c]
    quad_c, ring_c, p0_c, p2_c, centre_c = quad[c], ring[c], p0[c], p2[c], centre[c]

    def apply(p, q, caps, gone, won):  # type: ignore[no-untyped-def]
        p[p0_c[won]] = centre_c[won]
        r = ring_c[won]
        q[r] = np.where(q[r] == p2_c[won][:, None, None], p0_c[won][:, None, None], q[r])
        gone[quad_c[won]] = True

    return claim, score, apply


def _doublets(mesh: _Mesh):  # type: ignore[no-untyped-def]
    """Doublets (a free node in two quads): claims, scores and the function that applies
    the winners."""
    p, q, n = mesh.p, mesh.q, mesh.n
    d = np.flatnonzero(~mesh.fixed & (mesh.valence == 2) & mesh.seed)
    if not len(d):
        return _none(5)
    quads, corner = mesh.around(d, 2)
    q1, q2 = quads.T
    r1 = q[q1[:, None], _ROLL[corner[:, 0]]]  # d, a, x, b
    r2 = q[q2[:, None], _ROLL[corner[:, 1]]]  # d, b, y, a
    pair = (r2[:, 1] == r1[:, 3]) & (r2[:, 3] == r1[:, 1]) & (r1[:, 2] != r2[:, 2])
    merged = np.stack([r1[:, 1], r1[:, 2], r1[:, 3], r2[:, 2]], axis=1)
    worst = scaled_jacobian(p[merged])
    c = np.flatnonzero(pair & (worst > TOL.jacobian))
    claim = np.concatenate([np.stack([q1[c], q2[c]], 1) + n, np.stack([d[c], r1[c, 1], r1[c, 3]], 1)], axis=1)
    score = 100.0 + worst[c]  # a doublet goes before anything else
    q1_c, q2_c, merged_c = q1[c], q2[c], merged[c]

    def apply(p, q, caps, gone, won):  # type: ignore[no-untyped-def]
        caps[q1_c[won]] = np.minimum(caps[q1_c[won]], caps[q2_c[won]])
        q[q1_c[won]] = merged_c[won]
        gone[q2_c[won]] = True

    return claim, score, apply


def _merges(mesh: _Mesh, k2: int):  # type: ignore[no-untyped-def]
    """Pair merges: a free valence-3 node ``c`` and a free node ``c'`` in ``k2`` quads (3 or 4)
    opposite across a free regular node ``m`` (the centres of a triangle and of a triangle
    or quadrilateral of the pieces across their shared edge's midpoint, or a triangle's
    centre and a piece vertex). Their ``k2 + 3`` quads bound a ``2 (k2 + 1)``-cycle ``v, s,
    t, s, v', s', t', s' ...`` (``v``, ``v'``: ``m``'s other neighbours); ``k2 + 1`` quads
    about one new node joined to every ``s`` fill it: ``c``, ``c'`` and ``m`` go, ``v`` and
    ``v'`` lose a quad (with ``k2 = 4`` the new node is in five: worth it only when both
    ``v`` were above their ideal). Claims, scores and the function that applies the winners."""
    p, q, n, fixed, valence = mesh.p, mesh.q, mesh.n, mesh.fixed, mesh.valence
    # The free regular nodes next to a free 3.
    c3 = np.flatnonzero(mesh.free3 & mesh.seed)
    quads, corner = mesh.around(c3, 3)
    near = np.zeros(n, dtype=bool)
    near[q[quads, _NEXT[corner]]] = True
    mid = np.flatnonzero(near & ~fixed & (valence == 4) & mesh.seed)
    quads, corner = mesh.around(mid, 4)  # (K, 4) m's quads
    mq = quads
    rolled = q[quads[..., None], _ROLL[corner]]  # each of m's quads from m: m, n1, o, n2
    n1, n2 = rolled[..., 1], rolled[..., 3]
    # c is n1 of quad k and n2 of quad j; v_a = n2 of quad k, v_b = n1 of quad j; c' the rest.
    kk, k = np.nonzero(mesh.free3[n1])
    c = n1[kk, k]
    j = (n2[kk] == c[:, None]).argmax(axis=1)
    va, vb = n2[kk, k], n1[kk, j]
    rest = n1[kk]
    other = (rest != c[:, None]) & (rest != va[:, None]) & (rest != vb[:, None])
    c2 = np.where(other.sum(axis=1) == 1, rest[np.arange(len(kk)), other.argmax(axis=1)], -1)
    ok = (c2 >= 0) & ((c2 > c) if k2 == 3 else True)  # a 3-3 pair is found from both ends
    ok[ok] = ~fixed[c2[ok]] & (valence[c2[ok]] == k2)
    # v_a and v_b each lose a quad: a free one must keep three, and the gain must be positive.
    ok &= ~(~fixed[va] & (valence[va] < 4)) & ~(~fixed[vb] & (valence[vb] < 4))
    ok &= (mesh.high[va] | mesh.high[vb]) if k2 == 3 else (mesh.high[va] & mesh.high[vb])
    kk, c, c2, va, vb = kk[ok], c[ok], c2[ok], va[ok], vb[ok]
    if not len(kk):
        return _none(k2 + 8)

    def others(node, val):  # type: ignore[no-untyped-def]
        """The node's ``val - 2`` quads that are not m's (-1 where it has other than that)."""
        around = mesh.around(node, val)[0]
        out = (around[:, :, None] != mq[kk][:, None, :]).all(axis=2)
        mine = -np.sort(-np.where(out, around, -1), axis=1)[:, : val - 2]
        return np.where((out.sum(axis=1) == val - 2)[:, None], mine, -1)

    region = np.column_stack([mq[kk], others(c, 3), others(c2, k2)])  # (K, k2 + 3)
    size = 2 * (k2 + 1)  # the cycle's length
    rs = np.sort(region, axis=1)
    good = (rs[:, 0] >= 0) & (rs[:, 1:] != rs[:, :-1]).all(axis=1)
    region = np.where(good[:, None], region, 0)
    sides = np.stack([q[region], q[region][..., _NEXT]], axis=3).reshape(len(kk), -1, 2)
    # A side of the region's boundary: its reverse is not a side of the region.
    rev = (sides[:, :, None, 0] == sides[:, None, :, 1]) & (sides[:, :, None, 1] == sides[:, None, :, 0])
    outer = ~rev.any(axis=2)
    good &= outer.sum(axis=1) == size
    pick = np.argsort(~outer, axis=1, kind="stable")[:, :size]
    ring = np.take_along_axis(sides, pick[..., None], axis=1)  # (K, size, 2) unordered
    # Chain the sides from v_a: each next side starts where the last ended.
    cycle = np.empty((len(kk), size), dtype=np.int64)
    cycle[:, 0] = va
    for s in range(1, size):  # the cycle's positions
        hit = ring[:, :, 0] == cycle[:, s - 1, None]
        good &= hit.sum(axis=1) == 1
        cycle[:, s] = ring[np.arange(len(kk)), hit.argmax(axis=1), 1]
    good &= (ring[:, :, 0] == cycle[:, -1, None]).any(axis=1) & (cycle[:, 0::2] == vb[:, None]).any(axis=1)
    cs = np.sort(cycle, axis=1)
    good &= (cs[:, 1:] != cs[:, :-1]).all(axis=1)
    # c, c' and m go, the new node is in k2 + 1 quads, v_a and v_b lose one each.
    gain = 1 + abs(k2 - 4) - abs(k2 + 1 - 4) + mesh.change(va, -1) + mesh.change(vb, -1)
    good &= gain > 0
    g = np.flatnonzero(good)  # only these placed and judged (the placing is most of the cost)
    kk, c, c2, cycle, region, gain = kk[g], c[g], c2[g], cycle[g], region[g], gain[g]
    even, odd = cycle[:, 0::2], cycle[:, 1::2]
    new_node = np.broadcast_to((n + np.arange(len(kk)))[:, None], even.shape)
    new = np.stack([even, odd, new_node, np.roll(odd, 1, axis=1)], axis=2)
    # The new node at the best of: its neighbours' centre, the cycle's, m, and the three's.
    m_node = mid[kk]
    guesses = [p[odd].mean(axis=1), p[cycle].mean(axis=1), p[m_node], (p[c] + p[m_node] + p[c2]) / 3]
    centre = _place(mesh, new, guesses)
    cap = mesh.caps[region].min(axis=1)
    reach = norm2(centre[:, None] - p[odd]).max(axis=1)
    fine, worst = _ok(mesh, new, centre, mesh.sj[region].min(axis=1))
    sel = np.flatnonzero(fine & (reach <= cap * (1 + TOL.size)))
    claim = np.column_stack([region[sel] + n, m_node[sel], c[sel], c2[sel], va[g][sel], vb[g][sel]])
    score = gain[sel] + 0.1 * worst[sel]
    region_c, m_c, centre_c = region[sel], m_node[sel], centre[sel]
    new_c = np.where(new[sel] >= n, m_c[:, None, None], new[sel])  # the new node takes m's number

    def apply(p, q, caps, gone, won):  # type: ignore[no-untyped-def]
        r = region_c[won]
        p[m_c[won]] = centre_c[won]
        caps[r[:, : k2 + 1]] = caps[r].min(axis=1)[:, None]
        q[r[:, : k2 + 1]] = new_c[won]
        gone[r[:, k2 + 1 :]] = True

    return claim, score, apply
