"""Boundary-aligned layers: rows of quads along every loop, the rest by the pieces.

:func:`offset_row` makes one row: from a closed ring of nodes (the region on its left),
an offset ring one local size inward and the quads between the two. Each node of the
ring gets

- at a **convex corner** (interior angle below
  :attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_convex`): one corner quad (the
  corner node and its two neighbours, and one new node where the quad's edges fit the
  size best); the offset ring loses the neighbours' nodes, two fewer, so the count stays
  even;
- at a **re-entrant corner** (above
  :attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_reentrant`): a fan of
  ``2 f + 1`` offset nodes (``f`` fan quads, one per quarter turn), two more each;
- elsewhere, one offset node along the bisector (mitred); where the offset ring's edges
  grow past the size (around a hole the rings get longer), a node takes three offset
  nodes and one kite-shaped quad, two more nodes on the ring.

So on a straight or smooth boundary every boundary node is in exactly two quads, and the
ring's count stays even: every second node is a coarse node of the next pieces step.
:func:`grow_rows` makes up to ``rows`` rows for all loops at once and stops a loop's rows
where its next row would be invalid (a folded quad, a self-intersecting ring) or would
come within :attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_gap` sizes of
another ring (thin walls, slots, holes close to each other or to the outer loop): of two
loops whose new rows come too close, one gives way (the one near most others, else the
outer loop or the lower hole), so a hole near the plate's side keeps its rows; what was
cut is said, for the mesh's provenance. :mod:`~cadquad.schemes.pieces.layered` meshes
the rest and puts the two together.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import corner_cross, edge_lengths, scaled_jacobian
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams

__all__ = ["Row", "offset_row", "grow_rows"]

#: A size on points ``(k, 2) -> (k,)``.
Sizes = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class Row:
    """One row of quads: the new ring's nodes and the quads, indexing the old ring's
    nodes ``0 .. n - 1`` and then the new ring's ``n ..``."""

    points: NDArray[np.float64]  # (k, 2) the offset ring, in order, the region on its left
    quads: NDArray[np.int64]  # (q, 4) counter-clockwise
    depth: NDArray[np.float64]  # (k,) the depth the next row takes at each new node


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / np.maximum(np.hypot(v[:, 0], v[:, 1]), np.finfo(np.float64).tiny)[:, None]


def _left(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.column_stack([-v[:, 1], v[:, 0]])


def _runs_every_second(mark: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Of each run of marked nodes (in ring order, not wrapping), every second one,
    from the run's first: no two kept nodes side by side."""
    idx = np.arange(len(mark))
    start = np.r_[True, ~mark[:-1]] & mark
    first = np.maximum.accumulate(np.where(start, idx, 0))
    keep = mark & ((idx - first) % 2 == 0)
    if keep[0] and keep[-1]:  # the ring closes: the last one touches the first
        keep[-1] = False
    return keep


def offset_row(
    ring: NDArray[np.float64],
    sizes: Sizes,
    params: PiecesParams = DEFAULT,
    limit: float = 1.0,
    slack: float = 1.0,
    depth: NDArray[np.float64] | None = None,
) -> tuple[Row | None, str]:
    """One row inward from a closed ``ring`` (n, 2) of nodes (not repeating the first;
    the region on the left of its direction): the row, or ``None`` and why not.

    The row's depth at each node is ``depth`` (the row before's, :attr:`Row.depth`) or,
    for the first row, its edges' mean length, averaged with its neighbours' so that the
    offset ring does not wave; at most the size there (so the first rows are near-square
    quads, and the rows keep their depth where the ring grew and its edges got shorter).
    No edge along the new ring may be longer than ``limit`` times the size at its
    midpoint (the pieces inside take its pairs of edges as segments up to twice the size),
    no other edge of the row longer than ``slack`` times (the mesh's own promise: 1 for a
    constant size, more for a graded one). A corner quad's new node is placed by
    :func:`_row`'s rule; where that row fails, each corner takes the place of the six that
    did best there over six rows made with one place at every corner.
    """
    row, why, _ = _row(ring, sizes, params, limit, slack, depth, None)
    if row is not None or why.startswith("corners"):
        return row, why
    # Each corner at the place that does best there, the whole row made with each place
    # at every corner in turn (the ring's growth beside a corner changes which is best).
    scores = [_row(ring, sizes, params, limit, slack, depth, np.full(len(ring), k))[2] for k in range(6)]
    pick = np.argmin(np.stack([sc for sc in scores if sc is not None] or [np.zeros(len(ring))]), axis=0)
    row, _why, _ = _row(ring, sizes, params, limit, slack, depth, pick)
    return (row, "") if row is not None else (None, why)


def _row(
    ring: NDArray[np.float64],
    sizes: Sizes,
    params: PiecesParams,
    limit: float,
    slack: float,
    given_depth: NDArray[np.float64] | None,
    corners: NDArray[np.int64] | None,
) -> tuple[Row | None, str, NDArray[np.float64] | None]:
    """:func:`offset_row` with the corner quads' new nodes at the place that fits best
    (``corners=None``: the parallelogram on the corner's edges, the offsets of both sides
    at their depths, one of the two mixes, or a neighbour moved along its side's normal by
    the depth beyond it; whichever makes its edges shortest against the size, the ring's
    neighbours taken as they are before it grows) or, ``corners[i]``, at place
    ``corners[i]`` of these six at corner ``i``. Also how bad each corner's quads are
    (their longest edge over ``slack`` sizes, or along the ring over ``limit``; 10 for a
    folded or too skewed one), to choose by."""
    n = len(ring)
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    e_in, e_out = ring - prev, nxt - ring
    l_in, l_out = np.hypot(*e_in.T), np.hypot(*e_out.T)
    t_in, t_out = _unit(e_in), _unit(e_out)
    n_in, n_out = _left(t_in), _left(t_out)
    # The turn at each node, positive to the left (towards the region): the interior
    # angle is pi minus it.
    turn = np.arctan2(t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0], (t_in * t_out).sum(axis=1))
    angle = np.degrees(np.pi - turn)
    cap = sizes(ring)
    depth = 0.5 * (l_in + l_out) if given_depth is None else given_depth
    depth = np.minimum(0.25 * (np.roll(depth, 1) + 2.0 * depth + np.roll(depth, -1)), cap)

    convex = angle < params.layer_convex
    fan = angle > params.layer_reentrant
    taken = np.roll(convex, 1) | np.roll(convex, -1)  # the neighbours of a corner
    if (taken & (convex | fan)).any() or (np.roll(convex, 1) & np.roll(convex, -1)).any():
        return None, "corners too close together (a side of one segment between them)", None
    f = np.where(fan, np.maximum(1, np.rint((angle - 180.0) / 90.0)), 0).astype(np.int64)

    bis = _unit(n_in + n_out)
    miter = 1.0 / np.maximum(np.cos(0.5 * turn), 0.5)
    # (A mitred node's radial edge is longer than the depth: kept within the size too.)
    base = ring + np.minimum(depth * miter, cap)[:, None] * bis
    plain = ~(convex | fan | taken)
    # A corner quad's new node (see the docstring; depths and edge lengths differ where
    # the size grades, and the ring grows beside a corner on a hole's side).
    sin = np.maximum(np.sin(np.radians(angle)), 0.5)
    by_depth_out = np.minimum(np.roll(depth, 2) / sin, cap)  # from the corner along the next side
    by_depth_in = np.minimum(np.roll(depth, -2) / sin, cap)  # ... and back along the previous one
    options = [(l_out, l_in), (by_depth_out, by_depth_in), (l_out, by_depth_in), (by_depth_out, l_in)]
    places = np.stack(
        [ring + a[:, None] * t_out - b[:, None] * t_in for a, b in options]
        + [nxt + np.roll(depth, -2)[:, None] * n_out, prev + np.roll(depth, 2)[:, None] * n_in]
    )
    around = np.stack([np.roll(base, 2, axis=0), prev, nxt, np.roll(base, -2, axis=0)])
    cap_around = np.stack([np.roll(cap, 2), cap, cap, np.roll(cap, -2)])
    worst = (np.hypot(*(places[:, None] - around[None]).transpose(3, 0, 1, 2)) / cap_around[None]).max(axis=1)
    pick = np.argmin(worst, axis=0) if corners is None else corners
    corner_node = places[pick, np.arange(n)]
    nb = np.where(convex[:, None], corner_node, base)
    nb_next = np.roll(nb, -1, axis=0)
    new_len = np.hypot(*(nb_next - nb).T)
    # Where the offset ring's edges would be longer than the size at them, a node between
    # them takes a kite of three (two more on the ring): past ``layer_stretch`` sizes where
    # the ring gets longer (around holes; a straight side keeps its nodes), and wherever
    # an edge would pass the size (a side the size falls away from).
    at_new = sizes(0.5 * (nb + nb_next))
    long = ((new_len > at_new * params.layer_stretch) & (new_len > l_out * params.layer_longer)) | (
        new_len > at_new * limit * (1.0 + TOL.size)
    )
    # (Not beside a fan: its nodes are placed below, ``base`` is no measure of them.)
    want = plain & (long | np.roll(long, 1)) & ~np.roll(fan, 1) & ~np.roll(fan, -1)
    grow = _runs_every_second(want)
    f = f + grow.astype(np.int64)

    count = np.where(taken, 0, 1) + 2 * f
    if count.sum() < 4:
        return None, "too few nodes left for a ring", None
    start = np.cumsum(count) - count
    owner = np.repeat(np.arange(n), count)
    k = np.arange(count.sum()) - start[owner]
    width = np.maximum(count[owner] - 1, 1)
    # A fan: directions from the incoming side's normal to the outgoing's, a quarter turn
    # per quad; the nodes between at the kite's far corner.
    phi0 = np.arctan2(n_in[owner, 1], n_in[owner, 0])
    step = turn[owner] / width
    far = np.where(k % 2 == 1, 1.0 / np.maximum(np.cos(step), 0.5), 1.0)
    d = depth[owner] * far
    ang = phi0 + step * k
    pts = ring[owner] + d[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    # A node that grows the ring on a smooth side: three nodes beside and above its
    # offset node, the kite's tip at the boundary node.
    g = grow[owner]
    tangent = _unit(t_in + t_out)[owner]
    lift = np.where(k == 1, params.layer_lift, 1.0) * depth[owner]
    side = np.where(k == 1, 0.0, np.where(k == 0, -1.0, 1.0)) * params.layer_spread * depth[owner]
    # (At the row's depth, the ring running straight on, shrunk only where the kite's
    # sides from the boundary node would be longer than ``slack`` sizes.)
    shrink = np.minimum(1.0, slack * cap / (depth * math.hypot(1.0, params.layer_spread)))[owner]
    grown = ring[owner] + shrink[:, None] * (lift[:, None] * bis[owner] + side[:, None] * tangent)
    single = count[owner] == 1
    pts = np.where(g[:, None], grown, np.where(single[:, None], nb[owner], pts))

    # First and last new node of each old node (a corner's neighbours: the corner's node).
    first, last = start.copy(), start + count - 1
    before = np.roll(convex, -1)  # node i is just before a corner at i + 1
    after = np.roll(convex, 1)
    first[before], last[before] = np.roll(start, -1)[before], np.roll(start, -1)[before]
    first[after], last[after] = np.roll(start, 1)[after], np.roll(start, 1)[after]

    i = np.arange(n)
    j = (i + 1) % n
    plain_edge = ~(convex[i] | convex[j])
    edge_quads = np.column_stack([i, j, n + first[j], n + last[i]])[plain_edge]
    c = np.flatnonzero(convex)
    corner_quads = np.column_stack([(c - 1) % n, c, (c + 1) % n, n + start[c]])
    fo = np.repeat(np.arange(n), f)
    fk = np.arange(f.sum()) - np.repeat(np.cumsum(f) - f, f)
    s = n + start[fo] + 2 * fk
    fan_quads = np.column_stack([fo, s + 2, s + 1, s])
    quads = np.concatenate([edge_quads, corner_quads, fan_quads]).astype(np.int64)

    xy = np.vstack([ring, pts])[quads]
    sj = scaled_jacobian(xy)
    # Every edge within the size at its midpoint (the rows meet the size as the pieces
    # do; where growing could not keep them so, the rows stop).
    ratio = edge_lengths(xy) / sizes(0.5 * (xy + np.roll(xy, -1, axis=1)).reshape(-1, 2)).reshape(-1, 4)
    # The new ring's edges (the pieces' boundary next) within ``limit`` sizes, the
    # others (across the row) within ``slack`` sizes.
    nxt_pts = np.roll(pts, -1, axis=0)
    along = np.hypot(*(nxt_pts - pts).T) / sizes(0.5 * (pts + nxt_pts))
    folded = (corner_cross(xy) <= 0).any(axis=1) | (sj < params.layer_min_sj)
    bad = np.where(folded, 10.0, ratio.max(axis=1) / slack)
    at_node = np.zeros(n + len(pts))
    np.maximum.at(at_node, quads.ravel(), np.repeat(bad, 4))
    at_node[n:] = np.maximum(at_node[n:], np.maximum(along, np.roll(along, 1)) / limit)
    score = np.where(convex, at_node[np.minimum(n + start, len(at_node) - 1)], 0.0)
    if (corner_cross(xy) <= 0).any():
        return None, "a quad of the row folds", score
    if float(sj.min()) < params.layer_min_sj:
        return None, f"a quad of the row has a scaled Jacobian of {float(sj.min()):.2f}", score
    if float(along.max()) > limit * (1.0 + TOL.size):
        return None, f"an edge along the row would be {float(along.max()):.2f} times the size", score
    if float(ratio.max()) > slack * (1.0 + TOL.size):
        return None, f"an edge across the row would be {float(ratio.max()):.2f} times the size", score
    new = shapely.LinearRing(pts)
    if not new.is_simple:
        return None, "the offset ring crosses itself", score
    if np.sign(shapely.Polygon(pts).area * _orientation(pts)) != np.sign(_orientation(ring)):
        return None, "the offset ring turns over", score
    return Row(pts, quads, depth[owner]), "", score


def _orientation(ring: NDArray[np.float64]) -> float:
    """Twice the signed area of a closed ring (positive counter-clockwise)."""
    x, y = ring[:, 0], ring[:, 1]
    return float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())


def _close_pairs(rings: list[NDArray[np.float64]], sizes: Sizes, gap: float) -> NDArray[np.int64]:
    """The pairs of rings ``(m, 2)`` (each pair once, the lower index first) that come
    within ``gap`` times the size of each other; a ring within that of a part of itself
    more than twice that far along the ring (the two sides of a slot) is a pair with itself."""
    seg_a = np.concatenate(rings)
    seg_b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    which = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    step = np.hypot(*(seg_b - seg_a).T)
    # Each segment's start, as arc length along its ring, and its ring's length.
    arc = np.concatenate([np.r_[0.0, np.cumsum(np.hypot(*np.diff(r, axis=0).T))] for r in rings])
    total = np.bincount(which, weights=step)[which]
    lines = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))
    cap = gap * sizes(0.5 * (seg_a + seg_b))
    a, b = shapely.STRtree(lines).query(lines, predicate="dwithin", distance=float(cap.max()))
    keep = a < b
    a, b = a[keep], b[keep]
    along = np.abs(arc[a] - arc[b])
    along = np.minimum(along, total[a] - along) - np.maximum(step[a], step[b])
    limit = np.minimum(cap[a], cap[b])
    near = (which[a] != which[b]) | (along > 2.0 * limit)
    a, b, limit = a[near], b[near], limit[near]
    hit = shapely.distance(lines[a], lines[b]) < limit
    pairs = np.sort(np.column_stack([which[a[hit]], which[b[hit]]]), axis=1)
    return np.unique(pairs, axis=0).reshape(-1, 2).astype(np.int64)


def _take_back(pairs: NDArray[np.int64], proposed: set[int]) -> list[int]:
    """Which of the ``proposed`` rows to take back so that none of the close ``pairs``
    is left with both rings new: a ring close to itself or to a ring that is not new,
    and then, pair by pair, the ring in the most pairs (ties: the lower index, the outer
    loop first). One ring of a close pair keeps its row: a hole near the outer loop
    does not cost the outer loop's rows everywhere else, nor its own."""
    back = set()
    for a, b in pairs.tolist():  # a loop over close pairs of loops
        if a == b or a not in proposed or b not in proposed:
            back |= {r for r in (a, b) if r in proposed}
    # (Two rings both not new were as close before: not this row's doing.)
    left = [(a, b) for a, b in pairs.tolist() if {a, b} <= proposed and not {a, b} & back]
    while left:  # a greedy cover of the pairs left, the ring in most of them first
        count: dict[int, int] = {}
        for a, b in left:  # a loop over close pairs of loops
            count[a], count[b] = count.get(a, 0) + 1, count.get(b, 0) + 1
        r = min(count, key=lambda k: (-count[k], k))
        back.add(r)
        left = [(a, b) for a, b in left if r not in (a, b)]
    return sorted(back)


def grow_rows(
    rings: list[NDArray[np.float64]],
    rows: int,
    sizes: Sizes,
    params: PiecesParams = DEFAULT,
    limit: float = 1.0,
    slack: float = 1.0,
) -> tuple[list[list[Row]], list[str]]:
    """Up to ``rows`` rows along each of the closed ``rings`` (the outer first), all
    loops in step: each loop's rows, and a note for each loop that got fewer (which, how
    many, why). ``limit``, ``slack``: as :func:`offset_row` takes them."""
    made: list[list[Row]] = [[] for _ in rings]
    why = [""] * len(rings)
    current = [r.copy() for r in rings]
    depths: list[NDArray[np.float64] | None] = [None] * len(rings)
    active = np.ones(len(rings), dtype=bool)
    for _row in range(rows):  # a loop over rows; each row's nodes are vectorized
        proposed: dict[int, Row] = {}
        for r in np.flatnonzero(active).tolist():  # a loop over loops
            row, reason = offset_row(current[r], sizes, params, limit, slack, depths[r])
            if row is None:
                active[r], why[r] = False, reason
            else:
                proposed[r] = row
        while proposed:  # take back the rows that come too close, until none does
            trial = [proposed[r].points if r in proposed else current[r] for r in range(len(rings))]
            back = _take_back(_close_pairs(trial, sizes, params.layer_gap), set(proposed))
            if not back:
                break
            for r in back:
                del proposed[r]
                active[r], why[r] = False, "another boundary or a part of its own too close"
        for r, row in proposed.items():
            made[r].append(row)
            current[r], depths[r] = row.points, row.depth
        if not active.any():
            break
    notes = []
    for r in range(len(rings)):
        if len(made[r]) < rows:
            name = "the outer loop" if r == 0 else f"hole {r - 1}"
            notes.append(f"{name}: {len(made[r])} of {rows} rows ({why[r]})")
    return made, notes
