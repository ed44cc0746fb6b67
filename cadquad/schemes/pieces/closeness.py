"""Where a ring of rows comes too close to another ring, or to a far part of its own.

:mod:`~cadquad.schemes.pieces.layers` asks, before it keeps a row, which of the new
rings' segments come within a gap (in sizes) of another ring or of a far part of their
own (the two sides of a slot): :func:`too_close` says which ring gives way there and
which of its nodes to cut, :func:`take_back` which of two new rings close to each other
yields (one keeps its row).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["Sizes", "close_hits", "too_close", "take_back"]

#: Consecutive segments of a ring the closeness query takes as one polyline first.
CHUNK = 32

#: A size on points ``(k, 2) -> (k,)``.
Sizes = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def close_hits(
    rings: list[NDArray[np.float64]],
    sizes: Sizes,
    gap: float,
    among: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The pairs of segments of the rings (segment ``k`` of a ring from its node ``k``;
    ids over all rings in order) that come within ``gap`` times the size of each other,
    each pair once, the lower id first; a segment within that of a part of its own ring
    more than twice that far along it (the two sides of a slot) too; and each segment's
    ring. With ``among`` (a flag per segment id), only the pairs with a flagged segment."""
    seg_a = np.concatenate(rings)
    seg_b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    which = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    step = np.hypot(*(seg_b - seg_a).T)
    # Each segment's start, as arc length along its ring, and its ring's length.
    arc = np.concatenate([np.r_[0.0, np.cumsum(np.hypot(*np.diff(r, axis=0).T))] for r in rings])
    total = np.bincount(which, weights=step)[which]
    lines = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))
    cap = gap * sizes(0.5 * (seg_a + seg_b))
    # Each segment asks within its own cap (a pair counts within the smaller of its two):
    # one distance for all, the largest cap, had a graded ring's fine segments ask as far as
    # its coarsest ones, about every fine segment (a 200-gon refined at growth 2: 250 s).
    # Only the flagged segments ask: on a fine ring next to little room, every segment is
    # near hundreds of others, and asking for all of them costs their square.
    ask = np.arange(len(lines)) if among is None else np.flatnonzero(among)
    a, b = _candidates(seg_a, seg_b, which, arc, total, step, cap, ask)
    # A pair of two asking segments is found from both: once.
    keep = a < b if among is None else (a < b) | ~among[b]
    a, b = np.minimum(a[keep], b[keep]), np.maximum(a[keep], b[keep])
    along = np.abs(arc[a] - arc[b])
    along = np.minimum(along, total[a] - along) - np.maximum(step[a], step[b])
    limit = np.minimum(cap[a], cap[b])
    near = (which[a] != which[b]) | (along > 2.0 * limit)
    a, b, limit = a[near], b[near], limit[near]
    hit = shapely.distance(lines[a], lines[b]) < limit
    a, b = a[hit].astype(np.int64), b[hit].astype(np.int64)
    order = np.lexsort((b, a))
    return a[order], b[order], which.astype(np.int64)


def _candidates(
    seg_a: NDArray[np.float64],
    seg_b: NDArray[np.float64],
    which: NDArray[np.int64],
    arc: NDArray[np.float64],
    total: NDArray[np.float64],
    step: NDArray[np.float64],
    cap: NDArray[np.float64],
    ask: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs (asking segment, segment) that hold every pair of :func:`close_hits` (a pair
    within the smaller cap of its two, not near each other along one ring) and fewer of
    the others than a query segment by segment: the tree holds runs of :data:`CHUNK`
    consecutive segments as polylines, and a run of the asking segment's own ring all of
    whose segments are within twice the smaller cap along it is dropped whole (on a ring
    divided 64 times finer than the size, a segment is within the gap of hundreds of its
    neighbours, 11 million pairs for 10,000 segments: 12 s a query)."""
    n = len(seg_a)
    lens = np.bincount(which)
    start = np.concatenate([[0], np.cumsum(lens)[:-1]])
    per = -(-lens // CHUNK)
    chunk = np.concatenate([[0], np.cumsum(per)[:-1]])[which] + (np.arange(n) - start[which]) // CHUNK
    nc = int(per.sum())
    first = np.searchsorted(chunk, np.arange(nc))
    last = np.concatenate([first[1:], [n]]) - 1
    at = np.arange(n) + chunk  # each run's points: its segments' starts, then its last end
    coords = np.empty((n + nc, 2))
    index = np.empty(n + nc, dtype=np.int64)
    coords[at], index[at] = seg_a, chunk
    coords[last + np.arange(nc) + 1], index[last + np.arange(nc) + 1] = seg_b[last], np.arange(nc)
    runs = shapely.linestrings(coords, indices=index)
    lines = shapely.linestrings(np.stack([seg_a[ask], seg_b[ask]], axis=1))
    # A hair wider than the caps: a superset (the pairs are measured exactly after).
    i, c = shapely.STRtree(runs).query(lines, predicate="dwithin", distance=cap[ask] * (1 + 1e-9))
    a = ask[i]
    x, lo, hi = arc[a], arc[first[c]], arc[last[c]]
    far = np.maximum(np.abs(x - lo), np.abs(x - hi))
    near = np.where((lo <= x) & (x <= hi), 0.0, np.minimum(np.abs(x - lo), np.abs(x - hi)))
    along = np.minimum(far, total[a] - near) - step[a]  # at most any of the run's (close_hits)
    limit = np.minimum(cap[a], np.minimum.reduceat(cap, first)[c])
    drop = (which[a] == which[first[c]]) & (along + 1e-9 * total[a] < 2.0 * limit * (1 - 1e-9))
    a, c = a[~drop], c[~drop]
    count = last[c] - first[c] + 1
    offset = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    return np.repeat(a, count), np.repeat(first[c], count) + offset


def too_close(
    trial: list[NDArray[np.float64]],
    fresh: list[NDArray[np.bool_]],
    sizes: Sizes,
    gap: float,
    proposed: set[int],
) -> dict[int, NDArray[np.bool_]]:
    """Where the ``proposed`` rows' new rings (``trial``, with their ``fresh`` nodes, the
    rest on the old rings) come within ``gap`` sizes of another ring or of a far part of
    their own: for each ring that must give way there, its trial nodes to cut. A new
    segment near an old one (or its own ring) gives way; of two new ones, the ring that
    :func:`take_back` picks (a hole near the outer loop keeps its row there)."""
    if not proposed:  # no new row: nothing to cut (and the rings' closeness costs its square)
        return {}
    f = np.concatenate([m & np.roll(m, -1) for m in fresh])  # a segment along the new row
    a, b, which = close_hits(trial, sizes, gap, among=f)
    fa, fb = f[a], f[b]
    keep = fa | fb
    a, b, fa, fb = a[keep], b[keep], fa[keep], fb[keep]
    both = fa & fb & (which[a] != which[b])
    back = set(take_back(np.sort(np.column_stack([which[a[both]], which[b[both]]]), axis=1), proposed))
    in_back = np.isin(which, sorted(back))
    cut_a = fa & (~both | in_back[a])
    cut_b = fb & (~both | in_back[b])
    seg = np.zeros(len(which), dtype=bool)
    seg[a[cut_a]] = seg[b[cut_b]] = True
    out = {}
    offsets = np.cumsum([0] + [len(t) for t in trial])
    for r in sorted(proposed):  # a loop over loops
        mine = seg[offsets[r] : offsets[r + 1]]
        if mine.any():
            out[r] = mine | np.roll(mine, 1)  # both nodes of each segment
    return out


def take_back(pairs: NDArray[np.int64], proposed: set[int]) -> list[int]:
    """Which of the ``proposed`` rows to take back so that none of the close ``pairs``
    is left with both rings new: a ring close to itself or to a ring that is not new,
    and then, pair by pair, the ring in the most pairs (ties: the lower index, the outer
    loop first). One ring of a close pair keeps its row: a hole near the outer loop
    does not cost the outer loop's rows everywhere else, nor its own."""
    # One row per close pair of segments: each pair of rings once, with how many (a
    # ring's weight in the cover below is its segment pairs; a Python loop over millions
    # of rows took 47 s on a plate whose holes are 0.009 apart, cadwide 2907151266).
    rings, weight = np.unique(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=0, return_counts=True)
    back = set()
    for a, b in rings.tolist():  # a loop over close pairs of loops
        if a == b or a not in proposed or b not in proposed:
            back |= {r for r in (a, b) if r in proposed}
    # (Two rings both not new were as close before: not this row's doing.)
    left = [
        (a, b, w)
        for (a, b), w in zip(rings.tolist(), weight.tolist(), strict=True)
        if {a, b} <= proposed and not {a, b} & back
    ]
    while left:  # a greedy cover of the pairs left, the ring in most of them first
        count: dict[int, int] = {}
        for a, b, w in left:  # a loop over close pairs of loops
            count[a], count[b] = count.get(a, 0) + w, count.get(b, 0) + w
        r = min(count, key=lambda k: (-count[k], k))
        back.add(r)
        left = [(a, b, w) for a, b, w in left if r not in (a, b)]
    return sorted(back)
