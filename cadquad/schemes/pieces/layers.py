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
outer loop or the lower hole), so a hole near the plate's side keeps its rows. A row
bad or too close only somewhere is kept where it is fine and ends part-way (row
closure, :func:`_partial`): each end a step back to the old ring, which the pieces
inside take as their boundary; it is that loop's last row. What was cut is said, for
the mesh's provenance. :mod:`~cadquad.schemes.pieces.layered` meshes
the rest and puts the two together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import corner_cross, edge_lengths, scaled_jacobian
from cadquad.schemes.pieces.closeness import Sizes, too_close
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams

__all__ = ["Row", "offset_row", "grow_rows", "coarse_first"]

#: The fewest ring edges a row that ends part-way keeps in one run, and leaves between two.
_MIN_RUN, _MIN_GAP = 3, 2
#: Passes of cutting a row where it comes too close to another ring (each cut can
#: bring a new part close; past these the row is taken back whole).
_CLOSE_PASSES = 8
#: How far a part-way row's end node leans over its run from the boundary's normal
#: (radians; see ``_lean_ends``).
_END_LEAN = math.radians(30.0)


@dataclass(frozen=True)
class Row:
    """One row of quads: the new ring's nodes and the quads, indexing the old ring's
    nodes ``0 .. n - 1`` and then the new ring's ``n ..``."""

    points: NDArray[np.float64]  # (k, 2) the new nodes (a whole row: the offset ring, in order)
    quads: NDArray[np.int64]  # (q, 4) counter-clockwise
    depth: NDArray[np.float64]  # (k,) the depth the next row takes at each new node
    #: The next ring, region on its left: indices into the old ring's nodes and then the
    #: new ones (a whole row: ``n .. n + k - 1``; one that ends part-way runs back along
    #: the old ring where it is not).
    ring: NDArray[np.int64]
    share: float = 1.0  # the share of the old ring's length the row runs along
    #: A row that ends part-way: the old ring's nodes its runs start and end at, (r, 2).
    ends: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))


@dataclass(frozen=True)
class _Draft:
    """A whole row as :func:`_row` made it, valid or not, to cut where it is not: per
    quad the ring edges it covers (``lo``, ``hi``) and whether it is bad; the old ring's
    nodes a row may end at (``cut``: one new node, on a plain side)."""

    row: Row
    lo: NDArray[np.int64]
    hi: NDArray[np.int64]
    bad: NDArray[np.bool_]
    cut: NDArray[np.bool_]
    start: NDArray[np.int64]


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
) -> tuple[Row | None, str, _Draft | None]:
    """One row inward from a closed ``ring`` (n, 2) of nodes (not repeating the first;
    the region on the left of its direction): the row, or ``None`` and why not; and the
    whole row as made, to cut where it is bad (``None`` where it cannot be made at all).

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
    row, why, _, draft = _row(ring, sizes, params, limit, slack, depth, None)
    if row is not None or why.startswith("corners"):
        return row, why, draft
    # Each corner at the place that does best there, the whole row made with each place
    # at every corner in turn (the ring's growth beside a corner changes which is best).
    scores = [_row(ring, sizes, params, limit, slack, depth, np.full(len(ring), k))[2] for k in range(6)]
    pick = np.argmin(np.stack([sc for sc in scores if sc is not None] or [np.zeros(len(ring))]), axis=0)
    row, _why, _, best = _row(ring, sizes, params, limit, slack, depth, pick)
    if row is not None:
        return row, "", best
    return None, why, best if best is not None else draft


def _row(
    ring: NDArray[np.float64],
    sizes: Sizes,
    params: PiecesParams,
    limit: float,
    slack: float,
    given_depth: NDArray[np.float64] | None,
    corners: NDArray[np.int64] | None,
) -> tuple[Row | None, str, NDArray[np.float64] | None, _Draft | None]:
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
        return None, "corners too close together (a side of one segment between them)", None, None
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
        return None, "too few nodes left for a ring", None, None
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
    # Per quad, for a row that ends part-way: the ring edges it covers and whether it is
    # bad (folded, too skewed, an edge over the size, a node on a crossing of the ring).
    lo = np.concatenate([i[plain_edge], c - 1, fo]) % n
    hi = np.concatenate([j[plain_edge], c + 1, fo]) % n
    bad_node = np.zeros(n + len(pts), dtype=bool)
    over = along > limit * (1.0 + TOL.size)
    bad_node[n:] = over | np.roll(over, 1) | _crossing_nodes(pts)
    bad = folded | (ratio.max(axis=1) > slack * (1.0 + TOL.size)) | bad_node[quads].any(axis=1)
    row = Row(pts, quads, depth[owner], n + np.arange(len(pts)))
    draft = _Draft(row, lo, hi, bad, plain & ~grow, start)
    if (corner_cross(xy) <= 0).any():
        return None, "a quad of the row folds", score, draft
    if float(sj.min()) < params.layer_min_sj:
        return None, f"a quad of the row has a scaled Jacobian of {float(sj.min()):.2f}", score, draft
    if float(along.max()) > limit * (1.0 + TOL.size):
        return None, f"an edge along the row would be {float(along.max()):.2f} times the size", score, draft
    if float(ratio.max()) > slack * (1.0 + TOL.size):
        return None, f"an edge across the row would be {float(ratio.max()):.2f} times the size", score, draft
    new = shapely.LinearRing(pts)
    if not new.is_simple:
        return None, "the offset ring crosses itself", score, draft
    if np.sign(shapely.Polygon(pts).area * _orientation(pts)) != np.sign(_orientation(ring)):
        return None, "the offset ring turns over", score, None
    return row, "", score, draft


def _crossing_nodes(pts: NDArray[np.float64]) -> NDArray[np.bool_]:
    """The nodes of a closed ring's segments that cross another (not a neighbour) segment."""
    k = len(pts)
    lines = shapely.linestrings(np.stack([pts, np.roll(pts, -1, axis=0)], axis=1))
    a, b = shapely.STRtree(lines).query(lines, predicate="intersects")
    gap = (b - a) % k
    a = a[(gap > 1) & (gap < k - 1)]
    hit = np.zeros(k, dtype=bool)
    hit[a] = True
    return hit | np.roll(hit, 1)


def _orientation(ring: NDArray[np.float64]) -> float:
    """Twice the signed area of a closed ring (positive counter-clockwise)."""
    x, y = ring[:, 0], ring[:, 1]
    return float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())


def coarse_first(ring: NDArray[np.float64]) -> int:
    """0 or 1: which of the ring's alternate nodes to make the coarse nodes of the pieces
    inside, the ones where the ring turns most (its corners stay corners of the pieces)."""
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    a, b = ring - prev, nxt - ring
    turn = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)))
    return int(turn[1::2].sum() > turn[0::2].sum())


def _partial(
    ring: NDArray[np.float64],
    draft: _Draft,
    bad: NDArray[np.bool_],
    params: PiecesParams,
    avoid: frozenset[int] = frozenset(),
) -> tuple[Row, NDArray[np.int64]] | None:
    """The row of ``draft`` kept only where none of its ``bad`` quads are, ending at
    plain nodes of the old ``ring``: at each end the last quad's side across the row
    joins the new ring back to the old one (a step the pieces inside mesh), so the mesh
    stays conforming and the next ring's count even. Runs shorter than ``_MIN_RUN`` ring
    edges, and gaps narrower than ``_MIN_GAP``, are not kept (steps so close together
    leave the pieces a notch too narrow to mesh well); nor ends at the old nodes ``avoid``
    (where an end left the pieces a bad quad, see
    :func:`~cadquad.schemes.pieces.layered.mesh_layered`). The row and which of the
    draft's new nodes it keeps; ``None`` where nothing is left."""
    n, pts = len(ring), draft.row.points
    e1 = np.where(draft.lo != draft.hi, draft.lo, (draft.lo - 1) % n)
    e2 = np.where(draft.lo != draft.hi, (draft.hi - 1) % n, draft.lo)
    bad_edge = np.zeros(n, dtype=bool)
    bad_edge[e1[bad]] = bad_edge[e2[bad]] = True
    if not bad_edge.any() or bad_edge.all():
        return None
    r0 = int(np.argmax(bad_edge))  # edge 0 of the rotated ring is bad: no run wraps
    good = np.r_[False, ~np.roll(bad_edge, -r0), False].astype(np.int8)
    starts, ends = np.flatnonzero(np.diff(good) == 1), np.flatnonzero(np.diff(good) == -1)
    # Each end's step turns at two nodes side by side, the new one re-entrant: it must be
    # a coarse node of the pieces inside (at a midpoint the quads there fold), the old one
    # a midpoint. So a row ends at old nodes of one parity (the old ring's midpoints if it
    # can) whose new node has the new ring's coarse parity: every gap and run then spans
    # an even count, the new ring's coarse nodes stay coarse, and the ring starts at a
    # coarse node.
    # (Where each new node sits above an old one, the two rings' coarse nodes line up and
    # no node is both: then the ends are old coarse nodes, the old ring's parity flips in
    # the gaps, which only matters where a gap holds a corner: that mesh fails its checks
    # and the rows stop for the whole loop instead.)
    idx = np.arange(n)
    cut = draft.cut & ((draft.start - coarse_first(pts)) % 2 == 0)
    cut[sorted(avoid)] = False
    old_mid = (idx - coarse_first(ring)) % 2 == 1
    cut = np.roll(cut & old_mid if (cut & old_mid).any() else cut & ~old_mid, -r0)
    runs: list[tuple[int, int]] = []
    for s0, t0 in zip(starts.tolist(), ends.tolist(), strict=True):  # a loop over runs
        ok = s0 + np.flatnonzero(cut[np.arange(s0, t0 + 1) % n])  # nodes it may end at
        if runs:
            ok = ok[ok >= runs[-1][1] + _MIN_GAP]
        if len(ok) >= 2 and ok[-1] - ok[0] >= _MIN_RUN:
            runs.append((int(ok[0]), int(ok[-1])))
    if runs and runs[0][0] + n - runs[-1][1] < _MIN_GAP:
        runs.pop()
    if not runs:
        return None
    kept = np.zeros(n, dtype=bool)
    for a, b in runs:  # a loop over runs
        kept[np.arange(a, b) % n] = True
    kept = np.roll(kept, r0)
    keep_q = kept[e1] & kept[e2]
    new_parts, old_parts = [], []
    k = len(pts)
    for (a, b), (a_next, _) in zip(runs, runs[1:] + runs[:1], strict=True):  # a loop over runs
        a, b, a_next = (a + r0) % n, (b + r0) % n, (a_next + r0) % n
        sa, sb = int(draft.start[a]), int(draft.start[b])
        new_parts.append(np.arange(sa, sb + (k if sb < sa else 0) + 1) % k)
        old_parts.append(np.arange(b, a_next + (n if a_next <= b else 0) + 1) % n)
    used = np.concatenate(new_parts)
    where = np.full(k, -1, dtype=np.int64)
    where[used] = np.arange(len(used))
    quads = draft.row.quads[keep_q]
    quads = np.where(quads >= n, n + where[np.maximum(quads - n, 0)], quads)
    if (quads < 0).any():  # (a kept quad on a new node outside the runs: cannot be)
        return None
    ring_ids = np.concatenate([np.r_[n + where[p], o] for p, o in zip(new_parts, old_parts, strict=True)])
    lengths = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    share = float(lengths[kept].sum() / lengths.sum())
    ends = (np.array(runs, dtype=np.int64).reshape(-1, 2) + r0) % n
    new_pts = _lean_ends(ring, pts[used], quads, ends, where[draft.start[ends]], params)
    return Row(new_pts, quads, draft.row.depth[used], ring_ids.astype(np.int64), share, ends), used


def _lean_ends(
    ring: NDArray[np.float64],
    pts: NDArray[np.float64],
    quads: NDArray[np.int64],
    ends: NDArray[np.int64],
    tips: NDArray[np.int64],
    params: PiecesParams,
) -> NDArray[np.float64]:
    """The new nodes ``pts`` of a part-way row with each run's end node (``tips``, above
    old nodes ``ends``, (r, 2): each run's start and end) leaned over its run by
    :data:`_END_LEAN` from the boundary's normal: the step's corner at the old node (a
    midpoint of the pieces inside) opens from 90 degrees, its re-entrant one closes from
    270, so the pieces' quads there stay convex. Not where a quad of the row would then
    fold or be skewed below ``layer_min_sj`` (the ends stay square)."""
    n = len(ring)
    i = ends.ravel()
    t = _unit(ring[(i + 1) % n] - ring[(i - 1) % n])
    lean = np.tile([1.0, -1.0], len(ends))  # towards the run: forward at its start
    arm = np.hypot(*(pts[tips.ravel()] - ring[i]).T)
    c, sn = math.cos(_END_LEAN), math.sin(_END_LEAN)
    out = pts.copy()
    out[tips.ravel()] = ring[i] + arm[:, None] * (c * _left(t) + sn * lean[:, None] * t)
    xy = np.vstack([ring, out])[quads]
    if (corner_cross(xy) <= 0).any() or float(scaled_jacobian(xy).min()) < params.layer_min_sj:
        return pts
    return out


def grow_rows(
    rings: list[NDArray[np.float64]],
    rows: int,
    sizes: Sizes,
    params: PiecesParams = DEFAULT,
    limit: float = 1.0,
    slack: float = 1.0,
    closure: bool = True,
    avoid: dict[tuple[int, int], frozenset[int]] | None = None,
) -> tuple[list[list[Row]], list[str]]:
    """Up to ``rows`` rows along each of the closed ``rings`` (the outer first), all
    loops in step: each loop's rows, and a note for each loop that got fewer (which, how
    many, why). A row that would be bad somewhere, or come too close to another ring
    there, is kept where it is not and ends part-way (:func:`_partial`); it is then that
    loop's last row; ``closure=False``: the whole loop's row stops there instead.
    ``limit``, ``slack``: as :func:`offset_row` takes them. ``avoid``: for (loop, row
    number), old ring nodes that row may not end at."""
    made: list[list[Row]] = [[] for _ in rings]
    why = [""] * len(rings)
    current = [r.copy() for r in rings]
    depths: list[NDArray[np.float64] | None] = [None] * len(rings)
    active = np.ones(len(rings), dtype=bool)
    closed = "another boundary or a part of its own too close"
    avoid = avoid or {}
    for _row in range(rows):  # a loop over rows; each row's nodes are vectorized
        proposed: dict[int, Row] = {}
        drafts: dict[int, tuple[_Draft, NDArray[np.bool_], NDArray[np.int64]]] = {}
        for r in np.flatnonzero(active).tolist():  # a loop over loops
            row, reason, draft = offset_row(current[r], sizes, params, limit, slack, depths[r])
            used = None if draft is None else np.arange(len(draft.row.points))
            if row is None and draft is not None and closure:
                part = _partial(current[r], draft, draft.bad, params, avoid.get((r, _row), frozenset()))
                row, used = part if part is not None else (None, None)
            if row is None or draft is None or used is None:
                active[r], why[r] = False, reason
                continue
            proposed[r], why[r] = row, reason
            drafts[r] = (draft, draft.bad.copy(), used)
        for _pass in range(_CLOSE_PASSES):  # cut the rows where they come too close
            trial, fresh = [], []
            for r in range(len(rings)):  # a loop over loops
                n = len(current[r])
                if r in proposed:
                    trial.append(np.vstack([current[r], proposed[r].points])[proposed[r].ring])
                    fresh.append(proposed[r].ring >= n)
                else:
                    trial.append(current[r])
                    fresh.append(np.zeros(n, dtype=bool))
            cuts = too_close(trial, fresh, sizes, params.layer_gap, set(proposed))
            if not cuts:
                break
            for r, near in cuts.items():  # a loop over loops
                n = len(current[r])
                draft, bad, used = drafts[r]
                on = np.zeros(n + len(draft.row.points), dtype=bool)
                on[n + used[proposed[r].ring[near & fresh[r]] - n]] = True
                bad = bad | on[draft.row.quads].any(axis=1)
                no = avoid.get((r, _row), frozenset())
                part = _partial(current[r], draft, bad, params, no) if closure else None
                if part is None:
                    del proposed[r]
                    active[r], why[r] = False, closed
                else:
                    proposed[r], why[r] = part[0], closed
                    drafts[r] = (draft, bad, part[1])
        else:  # still too close after every pass: those rows are taken back whole
            for r in cuts:  # a loop over loops
                proposed.pop(r, None)
                active[r], why[r] = False, closed
        for r, row in proposed.items():
            made[r].append(row)
            current[r] = np.vstack([current[r], row.points])[row.ring]
            depths[r] = row.depth
            if row.share < 1.0:
                active[r] = False
        if not active.any():
            break
    notes = []
    for r in range(len(rings)):
        whole = sum(row.share == 1.0 for row in made[r])
        if whole < rows:
            name = "the outer loop" if r == 0 else f"hole {r - 1}"
            part = [row.share for row in made[r] if row.share < 1.0]
            along = f", row {whole + 1} along {100.0 * part[0]:.0f} % of the loop" if part else ""
            notes.append(f"{name}: {whole} of {rows} rows{along} ({why[r]})")
    return made, notes
