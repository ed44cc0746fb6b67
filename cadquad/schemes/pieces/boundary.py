"""The boundary of a region, divided into the pieces mesher's coarse segments.

Each straight side is divided into ``m`` equal coarse segments, ``m`` the fewest with
segments no longer than ``2 size`` (:func:`ring_loop`), and each coarse segment's
midpoint is a node too. Where rings touch, the point becomes a vertex of each
(:func:`with_touch_points`). When the triangulation cannot recover a division, two
others are tried: sides divided alike at sharp corners (:func:`matched_loop`), and
nodes paired across narrow gaps (:func:`paired_loops`).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL, model_scale
from cadquad.domains.region import Contacts, contacts
from cadquad.domains.sizing import Field
from cadquad.schemes.pieces.sides import sizes_at

__all__ = [
    "with_touch_points",
    "ring_loop",
    "matched_loop",
    "paired_loops",
    "sharp_corners",
    "flat_vertex_mids",
    "half_sides",
    "untouched",
]


def with_touch_points(
    rings: list[list[NDArray[np.float64]]], delta: float
) -> tuple[list[list[NDArray[np.float64]]], list[list[NDArray[np.int64]]], set[int], bool]:
    """The rings with every point where another ring touches them made a vertex (the mesh
    puts a node there, shared by both), and for each new side the side of the ring as
    given that it is part of. Also the parts whose own rings touch each other, and whether
    any two parts touch (:func:`~cadquad.domains.region.as_region` refused rings within ``delta`` of each other
    that do not touch)."""
    c = contacts(rings, delta)
    sides = [[np.arange(len(ring) - 1) for ring in part] for part in rings]
    inside: set[int] = set()
    between = False
    keep = np.flatnonzero(c.touching)
    if not len(keep):
        return rings, sides, inside, between
    c = Contacts(
        [c.vertex_ring[i] for i in keep],
        c.vertex[keep],
        c.point[keep],
        [c.segment_ring[i] for i in keep],
        c.segment[keep],
        c.distance[keep],
        c.touching[keep],
    )
    for (p, _), (q, _) in zip(c.vertex_ring, c.segment_ring, strict=True):
        if p == q:
            inside.add(p)
        else:
            between = True
    out = [list(part) for part in rings]
    touched = sorted(set(c.segment_ring))
    for p, r in touched:  # a loop over the touched rings
        ring = rings[p][r]
        mine = np.flatnonzero([sr == (p, r) for sr in c.segment_ring])
        s, pt = c.segment[mine], c.point[mine]
        start, end = ring[s], ring[s + 1]
        new = ~((pt == start).all(axis=1) | (pt == end).all(axis=1))  # not already a vertex
        s, pt, start, end = s[new], pt[new], start[new], end[new]
        if not len(s):
            continue
        t = np.hypot(*(pt - start).T) / np.hypot(*(end - start).T)
        key = np.unique(np.column_stack([s, t, pt]), axis=0)  # each point once, in order along the ring
        s, pt = key[:, 0].astype(np.int64), key[:, 2:]
        v = np.insert(ring[:-1], s + 1, pt, axis=0)
        out[p][r] = np.vstack([v, v[:1]])
        sides[p][r] = np.insert(sides[p][r], s + 1, s)
    return out, sides, inside, between


def ring_loop(
    ring: NDArray[np.float64], size: float | Field, factor: NDArray[np.int64] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Coarse nodes, coarse-segment midpoints and the side of each segment of one ring
    (each side's count multiplied by ``factor``). A graded ``size``
    (:class:`~cadquad.domains.sizing.Field`): see :func:`graded_ring_loop`."""
    if isinstance(size, Field):
        return graded_ring_loop(ring, size, factor)
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    m = np.maximum(1, np.ceil(length / (2.0 * size) - TOL.count)).astype(np.int64)
    if factor is not None:
        m = m * factor
    side = np.repeat(np.arange(len(v)), m)
    start = np.cumsum(m) - m
    t = (np.arange(m.sum()) - start[side]) / m[side]
    dt = 0.5 / m[side]
    coarse = v[side] + t[:, None] * (w - v)[side]
    mid = v[side] + (t + dt)[:, None] * (w - v)[side]
    coarse[start] = v  # the vertices exactly as given
    return coarse, mid, side


#: Samples per side for the integral of ``1 / size`` along it, at the least.
_SIDE_SAMPLES = 64


def graded_ring_loop(
    ring: NDArray[np.float64], size: Field, factor: NDArray[np.int64] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """:func:`ring_loop` for a graded size: each side divided so that every coarse segment
    holds the same share of the integral of ``1 / (2 size)`` along it, the fewest segments
    for which that share is at most one (a segment about twice the size at it: two edges
    once split), then more on any side where a half segment stays longer than the size at
    its own midpoint. The nodes then follow the size along the ring."""
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    coarse_parts, mid_parts, side_parts = [], [], []
    for i in range(len(v)):  # a loop over sides; each side's nodes are vectorized
        t = np.linspace(0.0, 1.0, _SIDE_SAMPLES + 1)
        h = size(v[i] + t[:, None] * (w[i] - v[i]))
        # Sampled finer than the smallest size on the side: the integral then sees it.
        k = int(min(200_000, max(_SIDE_SAMPLES, math.ceil(4.0 * length[i] / float(h.min())))))
        if k > _SIDE_SAMPLES:
            t = np.linspace(0.0, 1.0, k + 1)
            h = size(v[i] + t[:, None] * (w[i] - v[i]))
        dens = length[i] / (2.0 * h)
        cum = np.r_[0.0, np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(t))]
        m = max(1, math.ceil(cum[-1] - TOL.count))
        if factor is not None:
            m *= int(factor[i])
        for _ in range(8):  # a few more segments where the midpoint rule is not met
            tn = np.interp(np.arange(m + 1) / m * cum[-1], cum, t)
            tn[0], tn[-1] = 0.0, 1.0
            tm = 0.5 * (tn[:-1] + tn[1:])
            seg = np.diff(tn) * length[i]
            # Each half (an edge of the mesh) against the size at its own midpoint.
            quarter = np.concatenate([0.5 * (tn[:-1] + tm), 0.5 * (tm + tn[1:])])
            h_q = size(v[i] + quarter[:, None] * (w[i] - v[i])).reshape(2, -1).min(axis=0)
            worst = float((0.5 * seg / h_q).max())
            if worst <= 1.0 + TOL.size:
                break
            m = math.ceil(m * worst)
        coarse_parts.append(v[i] + tn[:-1, None] * (w[i] - v[i]))
        mid_parts.append(v[i] + tm[:, None] * (w[i] - v[i]))
        side_parts.append(np.full(m, i))
    coarse = np.concatenate(coarse_parts)
    coarse[np.cumsum([0] + [len(c) for c in coarse_parts[:-1]])] = v  # the vertices exactly as given
    return coarse, np.concatenate(mid_parts), np.concatenate(side_parts)


def matched_loop(
    ring: NDArray[np.float64], size: float, sharp: NDArray[np.bool_], factor: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """As :func:`ring_loop`, but at each ``sharp`` vertex the longer side takes the nodes
    of the shorter at the same distances from the vertex (the rest of it divided evenly).

    Two sides meeting at a small angle then have their nodes in pairs across the corner,
    each outside the diametral circles of the other side's segments (to second order in
    the angle), which the triangulation needs to keep both sides as edges; divided
    evenly and independently, a node of one falls inside a segment's circle of the other
    as soon as their segments' lengths differ by more than the angle's cosine.
    """
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    n = len(v)
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    m = np.maximum(1, np.ceil(length / (2.0 * size) - TOL.count)).astype(np.int64) * factor
    even = [np.arange(1, k) / k for k in m]  # each side's nodes, as fractions of it
    fixed: list[list[NDArray[np.float64]]] = [[] for _ in range(n)]  # matched nodes, fractions
    cover = np.zeros((n, 2))  # how far from its start and from its end each side is matched
    for j in np.flatnonzero(sharp).tolist():  # a loop over the sharp corners
        before, after = (j - 1) % n, j  # the side ending at vertex j, the side starting there
        if length[before] <= length[after]:  # the shorter side's nodes, by distance from v[j]
            d = length[before] * (1.0 - np.r_[even[before], 0.0])
            fixed[after].append(d / length[after])
            cover[after, 0] = max(cover[after, 0], d.max() / length[after])
        else:
            d = length[after] * np.r_[even[after], 1.0]
            fixed[before].append(1.0 - d / length[before])
            cover[before, 1] = max(cover[before, 1], d.max() / length[before])
    coarse_parts, mid_parts, side_parts = [], [], []
    for i in range(n):  # a loop over sides
        t = even[i]
        if fixed[i]:
            lo, hi = cover[i, 0], 1.0 - cover[i, 1]
            k = max(1, math.ceil((hi - lo) * length[i] / (2.0 * size) - TOL.count)) * factor if hi > lo else 1
            t = np.unique(np.concatenate([*fixed[i], lo + (hi - lo) * np.arange(1, k) / k]))
            # Matches from both ends can give two nodes a hair apart (a thin triangle's apex
            # seen from both corners of its long side), or one a hair from a vertex (sides
            # of one length): one node is enough there.
            t = t[(np.diff(np.r_[0.0, t]) > TOL.merge_nodes) & (t < 1.0 - TOL.merge_nodes)]
        t = np.r_[0.0, t]
        coarse_parts.append(v[i] + t[:, None] * (w[i] - v[i]))
        mid_parts.append(v[i] + (0.5 * (t + np.r_[t[1:], 1.0]))[:, None] * (w[i] - v[i]))
        side_parts.append(np.full(len(t), i))
    coarse = np.concatenate(coarse_parts)
    coarse[np.cumsum([0] + [len(c) for c in coarse_parts[:-1]])] = v  # the vertices exactly as given
    return coarse, np.concatenate(mid_parts), np.concatenate(side_parts)


def paired_loops(
    rings: list[NDArray[np.float64]],
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    sides: list[NDArray[np.int64]],
    size: float,
    finest: float,
) -> tuple[list[tuple[NDArray[np.float64], NDArray[np.float64]]], list[NDArray[np.int64]], int]:
    """``loops`` with a node added on every segment at the foot of each boundary node
    inside its diametral circle (and the rings' sides as before), and how many were added.
    No piece of a segment gets shorter than ``finest`` (the parameters'
    :attr:`~cadquad.schemes.pieces.params.PiecesParams.pairing_finest`) of its side's even
    division for ``size`` (feet of feet toward a sharp corner stop there).

    A node inside a segment's diametral circle keeps the segment out of the Delaunay
    triangulation. With its foot on the segment a node too, each half has the node on
    its circle's edge at worst, outside once the two sides are apart: nodes pair up across
    a narrow gap, a sliver or a sharp corner, whatever the gap's width, where halving the
    segments would need as many halvings as the gap is narrow.
    """
    starts = np.cumsum([0] + [len(c) for c, _ in loops])
    p = np.concatenate([c for c, _ in loops])
    nxt = np.concatenate(
        [np.roll(np.arange(lo, hi), -1) for lo, hi in zip(starts[:-1], starts[1:], strict=True)]
    )
    a, b = p, p[nxt]  # segment i runs from node i to the next node of its ring
    half = 0.5 * np.hypot(*(b - a).T)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    pi, si = shapely.STRtree(lines).query(shapely.points(p), predicate="dwithin", distance=float(half.max()))
    # Not the node's own segments (those ending at a node at its very place: a touching point too).
    own = (p[pi] == a[si]).all(axis=1) | (p[pi] == b[si]).all(axis=1)
    pi, si = pi[~own], si[~own]
    inside = np.hypot(*(p[pi] - 0.5 * (a[si] + b[si])).T) < half[si]
    pi, si = pi[inside], si[inside]
    ab = b[si] - a[si]
    u = np.clip(((p[pi] - a[si]) * ab).sum(axis=1) / (ab * ab).sum(axis=1), 0.0, 1.0)
    # A foot at an end of the segment (the node beside it): its midpoint instead.
    u = np.where((u < 0.05) | (u > 0.95), 0.5, u)
    # Not finer than the even division allows (it costs time without end near sharp corners).
    ring_len = [np.hypot(*np.diff(r, axis=0).T) for r in rings]
    even = np.concatenate(
        [
            (ln / np.maximum(1, np.ceil(ln / (2.0 * size) - TOL.count)))[sd]
            for ln, sd in zip(ring_len, sides, strict=True)
        ]
    )
    seg_len = 2.0 * half[si]
    fine = np.minimum(u, 1.0 - u) * seg_len >= finest * even[si]
    pi, si, u, ab = pi[fine], si[fine], u[fine], ab[fine]
    # No foot a hair from another node (of any ring: two rings nearly tangent at a touching
    # point), nor two feet at one place: they would be nodes that all but coincide.
    from scipy.spatial import cKDTree

    foot = a[si] + u[:, None] * ab
    near = 100 * TOL.length * model_scale(p)
    d, j = cKDTree(p).query(foot, k=2)
    ok = np.where(j[:, 0] == pi, d[:, 1], d[:, 0]) > near  # the node whose foot it is aside
    if len(foot) > 1:
        pairs = cKDTree(foot).query_pairs(near, output_type="ndarray")
        ok[np.maximum(pairs[:, 0], pairs[:, 1])] = False
    pi, si, u = pi[ok], si[ok], u[ok]
    ring_of = np.searchsorted(starts, si, side="right") - 1
    out_loops, out_sides = [], []
    added = 0
    for r, ring in enumerate(rings):  # a loop over rings; their nodes are vectorized
        v = ring[:-1]
        w = np.roll(v, -1, axis=0)
        c = loops[r][0]
        side = sides[r]
        length = np.hypot(*(w - v).T)
        t = np.hypot(*(c - v[side]).T) / length[side]  # each node's place along its side
        mine = ring_of == r
        seg = si[mine] - starts[r]
        t_seg = np.where(np.r_[side[1:], side[:1]][seg] == side[seg], np.r_[t[1:], t[:1]][seg], 1.0)
        t_new = t[seg] + u[mine] * (t_seg - t[seg])
        side_all = np.r_[side, side[seg]]
        t_all = np.r_[t, t_new]
        order = np.lexsort((t_all, side_all))
        side_all, t_all = side_all[order], t_all[order]
        keep = np.r_[
            True,
            (side_all[1:] != side_all[:-1])
            | (np.diff(t_all) * length[side_all[1:]] > TOL.merge_nodes * length[side_all[1:]]),
        ]
        side_all, t_all = side_all[keep], t_all[keep]
        added += len(side_all) - len(side)
        coarse = v[side_all] + t_all[:, None] * (w - v)[side_all]
        first = np.r_[True, side_all[1:] != side_all[:-1]]
        coarse[first] = v  # the vertices exactly as given
        t_next = np.where(np.r_[side_all[1:], side_all[:1]] == side_all, np.r_[t_all[1:], t_all[:1]], 1.0)
        mid = v[side_all] + (0.5 * (t_all + t_next))[:, None] * (w - v)[side_all]
        out_loops.append((coarse, mid))
        out_sides.append(side_all)
    return out_loops, out_sides, added


def sharp_corners(ring: NDArray[np.float64], limit: float) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The angle (degrees) between the two sides at each vertex of a closed ring, whichever
    side the region is on, and whether it makes a sharp corner (below ``limit`` degrees, the
    parameters' :attr:`~cadquad.schemes.pieces.params.PiecesParams.sharp_corner`)."""
    v = ring[:-1]
    e_in, e_out = v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    angle = np.degrees(np.arctan2(np.abs(cross), -(e_in * e_out).sum(axis=1)))
    return angle, angle < limit


def flat_vertex_mids(
    coarse: NDArray[np.float64],
    mid: NDArray[np.float64],
    side: NDArray[np.int64],
    size: float | Field,
    flat: float,
    short: float,
    floor: float = 0.0,
    movable: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """A ring's division (:func:`ring_loop`) with each flat vertex beside a very short
    segment made the midpoint node of one segment joining its two neighbours.

    A coarse segment much shorter than the next (a side a fraction of the size long) has
    its triangles' apex far off: the triangle is a sliver, whose split has a corner of a
    degree or less, or which joins the quad beside it as a pentagon with the vertex's
    whole near-180-degree angle in one quad. A vertex of at least ``flat`` degrees (either
    way) at the end of a segment under ``short`` times the one on its other side is made
    that pair's midpoint instead: the triangulation sees the chord joining their far ends,
    and the split gives the vertex two quads, one on each side of the edge it starts. The
    pairs are taken shortest first, no segment in two. Where the longer segment's half
    would be longer than the size, its own midpoint becomes a coarse node (each of its
    halves a new segment). Segment ``i`` still joins coarse node ``i`` to ``i + 1``; its
    side (the returned array) is the side its first half lies on, and a midpoint that is
    a vertex ends that side (:func:`half_sides`).
    """
    m = len(coarse)
    if m < 3:
        return coarse, mid, side
    nxt = np.roll(np.arange(m), -1)
    length = np.hypot(*(coarse[nxt] - coarse).T)
    # Pair j: segments j and j + 1, about coarse node j + 1, a vertex of the ring.
    node = nxt
    first = np.r_[True, side[1:] != side[:-1]]  # the coarse nodes at the ring's vertices
    is_vertex = first[node]
    if movable is not None:  # not a point another ring touches (a coarse node of both)
        at = np.zeros(m, dtype=bool)
        at[first] = movable[side[first]]
        is_vertex &= at[node]
    e_in, e_out = coarse[node] - coarse, coarse[nxt[node]] - coarse[node]
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    turn = np.degrees(np.abs(np.arctan2(cross, (e_in * e_out).sum(axis=1))))  # at node nxt[j]
    lo, hi = np.minimum(length, length[nxt]), np.maximum(length, length[nxt])
    prv = np.roll(np.arange(m), 1)
    level = turn <= 180.0 - flat  # at node nxt[j]
    # Not where the short segment's far end has a short segment beyond too (a corner or a
    # flat vertex between two short sides): that end's own layer node already sits near,
    # and with the vertex a midpoint its quad would have two corners a hair apart
    # (measured on tests/test_pieces_flat.py's polygons: docs/mapped.md).
    first_short = length <= length[nxt]
    beyond = np.where(first_short, length[prv], length[nxt[nxt]])
    crowded = beyond < short * (length + length[nxt])
    # Nor a side under ``floor`` sizes: near-duplicate vertices stay as they were (their
    # quads' corners there come down to rounding; the pieces name such a side if they fail).
    cand = is_vertex & level & (lo < short * hi) & ~crowded & (lo >= floor * sizes_at(size, coarse[node]))
    if not cand.any():
        return coarse, mid, side
    # Non-overlapping pairs, the shortest first: rounds of pairs shorter than both
    # neighbouring candidates (a locally dominant matching on the cycle of pairs).
    weight = np.where(cand, -(lo / hi), -np.inf)
    take = np.zeros(m, dtype=bool)
    alive = cand.copy()
    while alive.any():  # rounds
        w = np.where(alive, weight + 1e-12 * np.arange(m), -np.inf)
        win = alive & (w > w[prv]) & (w > w[nxt])
        take |= win
        alive &= ~(win | win[prv] | win[nxt])
    j = np.flatnonzero(take)
    k = nxt[j]
    # The ring as a sequence of boundary nodes: coarse node i at key 2 i, midpoint i at 2 i + 1.
    keys = np.r_[2.0 * np.arange(m), 2.0 * np.arange(m) + 1.0]
    pts = np.r_[coarse, mid]
    is_coarse = np.r_[np.ones(m, dtype=bool), np.zeros(m, dtype=bool)]
    sd = np.r_[side, side]
    keep = np.ones(2 * m, dtype=bool)
    before = length[j] >= length[k]  # the longer segment is the first
    longer = np.where(before, length[j], length[k])
    half_at = np.where(before[:, None], 0.5 * (coarse[j] + mid[j]), 0.5 * (mid[k] + coarse[nxt[k]]))
    split = longer > sizes_at(size, half_at) * (1.0 + TOL.size)
    is_coarse[k] = False  # the vertex: a midpoint now
    # Without a split, both old midpoints go; with one, the longer's midpoint becomes a
    # coarse node and a new midpoint halves its outer part.
    drop_j = ~(split & before)
    drop_k = ~(split & ~before)
    keep[m + j[drop_j]] = False
    keep[m + k[drop_k]] = False
    is_coarse[m + j[~drop_j]] = True
    is_coarse[m + k[~drop_k]] = True
    sb, sa = split & before, split & ~before
    new_keys = np.r_[2.0 * j[sb] + 0.5, 2.0 * k[sa] + 1.5]
    new_pts = np.r_[0.5 * (coarse[j[sb]] + mid[j[sb]]), 0.5 * (mid[k[sa]] + coarse[nxt[k[sa]]])]
    keys = np.r_[keys[keep], new_keys]
    pts = np.r_[pts[keep], new_pts]
    is_coarse = np.r_[is_coarse[keep], np.zeros(len(new_keys), dtype=bool)]
    sd = np.r_[sd[keep], side[j[sb]], side[k[sa]]]
    order = np.argsort(keys, kind="stable")
    pts, is_coarse, sd = pts[order], is_coarse[order], sd[order]
    # Start at a coarse node (vertex 0 may be a midpoint now): the sequence alternates.
    if int(is_coarse.sum()) < 3:  # a triangle's vertex a midpoint: no ring left
        return coarse, mid, side
    start = int(np.argmax(is_coarse))
    pts, is_coarse, sd = np.roll(pts, -start, axis=0), np.roll(is_coarse, -start), np.roll(sd, -start)
    return pts[is_coarse], pts[~is_coarse], sd[is_coarse]


def half_sides(
    ring: NDArray[np.float64], mid: NDArray[np.float64], side: NDArray[np.int64]
) -> NDArray[np.int64]:
    """The side of each half of a ring's segments (``2 m``: half ``2 i`` from coarse node ``i``
    to midpoint ``i``, half ``2 i + 1`` on to coarse node ``i + 1``): the segment's own, but
    after a midpoint that is the vertex ending its side (:func:`flat_vertex_mids`, at
    exactly its coordinates), the next side."""
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    half = np.repeat(side, 2)
    half[1::2] += (mid == v[(side + 1) % len(v)]).all(axis=1)
    return half % len(v)


def untouched(rings: list[NDArray[np.float64]]) -> list[NDArray[np.bool_]]:
    """For each ring, which of its vertices no other ring has at exactly the same
    coordinates (a touching point: a coarse node of both, never a midpoint)."""
    v = np.concatenate([r[:-1] for r in rings]) + 0.0
    _, inv, count = np.unique(v, axis=0, return_inverse=True, return_counts=True)
    alone = count[inv.ravel()] == 1
    return np.split(alone, np.cumsum([len(r) - 1 for r in rings])[:-1])
