"""``scheme="mapped"``, the kites' counts for many split points, without building layouts.

The kites layout (:func:`~cadquad.schemes.mapped.layouts._kites`) moves each chain's
split point ``X`` a few rounds, and each round needs the counts interval assignment
gives the kites at the new points (:meth:`~cadquad.schemes.mapped.layouts.Layout.assign`).
For kites that assignment is closed-form: kite ``j`` is ``(P, X_j-1, V_j, X_j)``, and
the spoke ``P X_j``, the first part of chain ``j+1`` (``V_j+1 X_j+1``) and the last
part of chain ``j-1`` (``X_j-1 V_j``) are opposite sides of kites ``j`` and ``j+1``: one
class of tied sides, whose count is the largest of its members' needs and the two
widths across (the chords of :func:`~cadquad.schemes.mapped.layouts._widest`). Here
every chain's polylines, needs and widths are computed at once as padded arrays (a
polyline's row repeats its last point), with the very floating-point operations of
the per-side code (its cumulative sums row by row, ``numpy.interp``'s formula), so
the counts are the same to the bit and only the chosen split points are built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.mapped.intervals import needed_rows, padded

__all__ = [
    "Chains",
    "KiteCounts",
    "kite_counts",
    "kite_counts_many",
    "balanced_counts",
    "closest_on",
    "split_points",
    "SPLIT_WINDOW",
    "widest",
]

#: The fractions at which a patch's width across is measured (``_widest``).
WIDTH_FRACTIONS = np.linspace(0.0, 1.0, 9)


class Chains:
    """A convex CCW polygon's arc lengths (once per polygon) and its boundary walks.

    ``cum[i]``: the arc length at vertex ``i`` (``cum[k]`` the perimeter ``per``)."""

    def __init__(self, v: NDArray[np.float64]) -> None:
        self.v = v
        self.k = len(v)
        seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])
        self.per = self.cum[-1]

    def at(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points at arc-length positions ``s`` (each in ``[0, per)``), shape (n, 2)."""
        v, cum, k = self.v, self.cum, self.k
        i = np.minimum(np.maximum(np.searchsorted(cum, s, side="right") - 1, 0), k - 1)
        t = (s - cum[i]) / np.maximum(cum[i + 1] - cum[i], TOL.divisor)
        return v[i] + t[:, None] * (v[(i + 1) % k] - v[i])

    def walks(self, s0: NDArray[np.float64], s1: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray]:
        """The boundary polylines from ``s0`` to ``s1`` (CCW, wrapping; ``s1 <= s0`` goes
        once around): the point at ``s0``, the vertices strictly between (not within the
        exact tolerance of an end), the point at ``s1``.

        Returns
        -------
        rows : (n, m, 2) float64
            Polyline ``r`` in ``rows[r, :size[r]]``, padded by repeating its last point.
        size : (n,) int64
            Its number of points.
        """
        v, cum, per, k = self.v, self.cum, self.per, self.k
        s0, s1 = np.asarray(s0, dtype=np.float64), np.asarray(s1, dtype=np.float64)
        s1 = np.where(s1 <= s0, s1 + per, s1)
        start = np.searchsorted(cum, s0 % per, side="right")
        base = (s0 // per) * per
        i = start[:, None] + np.arange(2 * k + 1)  # the walk ends by vertex 2k at the latest
        pos = base[:, None] + cum[i % k] + np.where(i >= k, per, 0.0) * (i // k)
        stop = np.argmax(pos >= (s1 - TOL.exact * per)[:, None], axis=1)
        inside = (pos > (s0 + TOL.exact * per)[:, None]) & (np.arange(2 * k + 1) < stop[:, None])
        inner = inside.sum(axis=1)
        size = inner + 2
        ends = self.at(np.concatenate([s0 % per, s1 % per]))
        n = len(s0)
        rows = np.repeat(ends[n:, None, :], int(size.max()), axis=1)
        rows[:, 0] = ends[:n]
        r, c = np.nonzero(inside)  # row-major: each row's vertices in order, contiguous
        first = np.argmax(inside, axis=1)
        rows[r, 1 + c - first[r]] = v[i[r, c] % k]
        return rows, size


def _segments(rows: NDArray[np.float64]) -> NDArray[np.float64]:
    d = rows[:, 1:] - rows[:, :-1]
    return np.hypot(d[..., 0], d[..., 1])


def _along(rows: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``layouts._along`` of each row at the fractions ``t``: (n, len(t), 2), or None when
    ``numpy.interp`` would have had to take its non-finite branch (degenerate rows)."""
    out = _along_rows(rows, t)
    return None if np.isnan(out).any() else out


def _along_rows(rows: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`_along` with NaN where a row is degenerate (each row on its own)."""
    seg = _segments(rows)
    cum = np.concatenate([np.zeros((len(rows), 1)), np.cumsum(seg, axis=1)], axis=1)
    length = cum[:, -1]
    s = t[None, :] * length[:, None]
    # numpy.interp: j with cum[j] <= s < cum[j+1]; at the end the last point; on a
    # breakpoint its point; else slope * (s - cum[j]) + fp[j].
    j = np.minimum((cum[:, None, :] <= s[:, :, None]).sum(axis=2) - 1, cum.shape[1] - 2)
    r = np.arange(len(rows))[:, None]
    lo, hi = cum[r, j], cum[r, j + 1]
    p0, p1 = rows[r, j], rows[r, j + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (p1 - p0) / (hi - lo)[..., None]
        out = slope * (s - lo)[..., None] + p0
    on_break = (lo == s)[..., None]
    at_end = (s >= length[:, None])[..., None]
    return np.where(at_end, rows[:, -1:, :], np.where(on_break, p0, out))


def closest_on(rows: NDArray[np.float64], size: NDArray, p: NDArray[np.float64]) -> list[float]:
    """Arc length along each padded row's polyline (``rows[r, :size[r]]``) of its point
    closest to ``p``: every segment's closest point in one set of calls, then each row's
    length to it (its segments before it summed as one sum each: numpy's order, the bits
    of the row alone)."""
    a, ab = rows[:, :-1], rows[:, 1:] - rows[:, :-1]
    t = np.clip(((p - a) * ab).sum(axis=2) / np.maximum((ab * ab).sum(axis=2), TOL.divisor), 0.0, 1.0)
    c = a + t[..., None] * ab - p
    d = np.where(np.arange(rows.shape[1] - 1) < (size - 1)[:, None], np.hypot(c[..., 0], c[..., 1]), np.inf)
    seg = np.hypot(ab[..., 0], ab[..., 1])
    first = np.argmin(d, axis=1)
    return [float(seg[r, :i].sum() + t[r, i] * seg[r, i]) for r, i in enumerate(first.tolist())]  # over rows


def widest(pairs: list[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> NDArray[np.float64] | None:
    """``layouts._widest`` of each pair of polylines, all at once (None: degenerate rows)."""
    n = len(pairs)
    a = _along(padded([q for pair in pairs for q in pair]), WIDTH_FRACTIONS)
    if a is None:
        return None
    d = a[0 : 2 * n : 2] - a[1 : 2 * n : 2]
    return np.hypot(d[..., 0], d[..., 1]).max(axis=1)


@dataclass
class KiteCounts:
    """The kites at split points ``xs``: their counts and shapes, and the polylines to build them.

    ``s[j]``: the count of spoke ``P X_j`` (kite ``j`` is an ``s[j-1] x s[j]`` grid);
    ``x``: the points ``X_j``; ``first``/``last``: chain ``j``'s polylines ``V_j -> X_j``
    and ``X_j -> V_j+1`` (padded rows, with their sizes); ``widths``: kite ``j``'s counts
    across (at least one), between spoke ``j`` and ``X_j-1 V_j`` and between spoke ``j-1``
    and ``X_j V_j``, shape (2, k)."""

    xs: list[float]
    s: NDArray[np.int64]
    x: NDArray[np.float64]
    first: tuple[NDArray[np.float64], NDArray]
    last: tuple[NDArray[np.float64], NDArray]
    quads: int
    shape: float
    widths: NDArray[np.int64]


def kite_counts(
    ch: Chains, p: NDArray[np.float64], sharp: NDArray[np.int64], xs: list[float], h: float
) -> KiteCounts | None:
    """The counts interval assignment gives the kites around ``p`` at the vertices
    ``sharp`` with chain ``j`` split at arc length ``xs[j]``, for size ``h`` (None in the
    degenerate case where the per-side code is needed to match it)."""
    return kite_counts_many(ch, [(p, sharp, xs)], h)[0]


def kite_counts_many(
    ch: Chains, kites: list[tuple[NDArray[np.float64], NDArray[np.int64], list[float]]], h: float
) -> list[KiteCounts | None]:
    """:func:`kite_counts` of several kites layouts ``(p, sharp, xs)`` of one polygon at
    once: their kites as the rows of one set of arrays (each row's operations are its
    own, the padding repeats a row's last point: the counts are those of each alone, to
    the bit), a few dozen numpy calls for all instead of for each."""
    k = np.array([len(sharp) for _, sharp, _ in kites])
    off = np.concatenate([[0], np.cumsum(k)])
    n = int(off[-1])
    own = np.repeat(np.arange(len(kites)), k)  # each kite's layout
    local = np.arange(n) - off[own]
    prev = off[own] + (local - 1) % k[own]
    nxt = off[own] + (local + 1) % k[own]
    sharp = np.concatenate([np.asarray(sh) for _, sh, _ in kites])
    p = np.repeat(np.array([q for q, _, _ in kites], dtype=np.float64).reshape(-1, 2), k, axis=0)
    xm = np.array([x % ch.per for _, _, xs in kites for x in xs], dtype=np.float64)
    # Chain j's parts V_j -> X_j (first) and X_j -> V_j+1 (last), in one set of rows.
    rows, size = ch.walks(np.concatenate([ch.cum[sharp], xm]), np.concatenate([xm, ch.cum[sharp[nxt]]]))
    x = ch.at(xm)  # X_j (as the corner; a wrapped walk's end may differ in the last bit)
    m = rows.shape[1]
    # For the widths: the spokes P -> X_j, the last parts, and the first parts reversed
    # (V_j <- X_j), as rows of one array (each padded by repeating its last point).
    back = np.maximum(size[:n, None] - 1 - np.arange(m), 0)
    spokes = np.empty((n, m, 2))
    spokes[:, 0] = p
    spokes[:, 1:] = x[:, None]
    widths = _along_rows(
        np.concatenate([spokes, rows[n:], rows[np.arange(n)[:, None], back]]), WIDTH_FRACTIONS
    )
    a_spoke, a_last, a_back = widths[:n], widths[n : 2 * n], widths[2 * n :]
    nan = np.isnan(widths).reshape(3, n, -1).any(axis=(0, 2))
    degenerate = np.bincount(own, weights=nan, minlength=len(kites)) > 0

    def width(d: NDArray[np.float64]) -> NDArray[np.int64]:
        w = np.hypot(d[..., 0], d[..., 1]).max(axis=1)
        with np.errstate(invalid="ignore"):  # (NaN: a degenerate layout's, not returned)
            return np.maximum(1, np.ceil(w / h - TOL.count)).astype(np.int64)

    # Kite j's widths: across spoke j-1 and chain j (between spoke j and X_j-1 V_j), and
    # across X_j-1 V_j and spoke j (between spoke j-1 and X_j V_j).
    across_spoke = width(a_spoke - a_last[prev])
    across_chain = width(a_spoke[prev] - a_back)
    need = needed_rows(np.concatenate([spokes, rows]), np.concatenate([np.full(n, 2), size]), h)
    s = np.maximum(
        np.maximum(np.maximum(need[:n], need[n : 2 * n][nxt]), need[2 * n :][prev]),
        np.maximum(across_spoke[nxt], across_chain),
    )
    corners = np.empty((n, 4, 2))
    corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3] = p, x[prev], ch.v[sharp], x
    sj = scaled_jacobian(corners)
    quads = np.bincount(own, weights=s[prev] * s, minlength=len(kites))  # (exact: integers)
    out: list[KiteCounts | None] = []
    for i, (_, _, xs) in enumerate(kites):  # a loop over layouts
        if degenerate[i]:
            out.append(None)
            continue
        a, b = int(off[i]), int(off[i + 1])
        out.append(
            KiteCounts(
                list(xs),
                s[a:b],
                x[a:b],
                (rows[a:b], size[a:b]),
                (rows[n + a : n + b], size[n + a : n + b]),
                int(quads[i]),
                float(sj[a:b].min()),
                np.stack([across_spoke[a:b], across_chain[a:b]]),
            )
        )
    return out


#: How far from a chain's ends its split point ``X`` may move (a fraction of the chain).
SPLIT_WINDOW = 0.2


def split_points(s: list[int], ends: list[tuple[float, float]]) -> list[float]:
    """Each chain's split point where its two counts' pieces are alike long."""
    k = len(s)
    xs = []
    for j, (s0, s1) in enumerate(ends):
        f = s[j - 1] / (s[j - 1] + s[(j + 1) % k])
        xs.append(s0 + (s1 - s0) * float(min(max(f, SPLIT_WINDOW), 1 - SPLIT_WINDOW)))  # np.clip's value
    return xs


def balanced_counts(
    ch: Chains,
    kites: list[tuple[NDArray[np.float64], NDArray[np.int64], list[tuple[float, float]], KiteCounts]],
    h: float,
) -> list[KiteCounts | None]:
    """Each kites layout ``(p, sharp, ends, counts)`` with its chains' split points moved
    to match their counts (``layouts._balanced_kites`` on counts alone: the same rounds,
    the same choice; None: degenerate chains on the way), the layouts' rounds side by
    side (:func:`kite_counts_many`: one set of calls a round for all)."""
    best = [c for *_, c in kites]
    shape = [c.shape for c in best]
    now = list(best)
    active = list(range(len(kites)))
    for _ in range(6):  # a loop over rounds
        if not active:
            break
        made = kite_counts_many(
            ch,
            [
                (kites[i][0], kites[i][1], split_points([int(c) for c in now[i].s], kites[i][2]))
                for i in active
            ],
            h,
        )
        still = []
        for i, nxt in zip(active, made, strict=True):  # a loop over layouts
            if nxt is None:
                best[i] = None
                continue
            now[i] = nxt
            if nxt.quads >= best[i].quads or nxt.shape < min(0.9 * shape[i], 0.5):
                continue  # no fewer quads, or kites misshapen (a kite's corner nearly flat)
            best[i] = nxt
            still.append(i)
        active = still
    return best
