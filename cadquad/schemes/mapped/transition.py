"""``scheme="mapped"``, transition patches: a structured patch whose opposite sides differ.

With ``size=``, interval assignment (:mod:`~cadquad.schemes.mapped.intervals`) may give
a patch's opposite sides unequal counts (by an even number, the long at most three
times the short): the short side need not be refined to its opposite's count, nor the
patches beyond it. Such a patch is meshed here, all quadrilaterals and conforming with
its sides' nodes:

- the patch is turned (and mirrored) so its bottom is longer than its top (``a > c``)
  and its left at least as long as its right (``d >= b``);
- along the top (the coarse side) runs one *template row*: between a fine line of
  ``a`` pieces and the top's ``c``, ``t = (a - c) / 2`` cells are 3-to-1 templates
  (three fine pieces under one coarse: two nodes half-way up, four quads), the others
  plain quads, the templates spread evenly (never two side by side while ``t <= c / 2``);
  it takes the top piece of the left and right sides;
- when ``d > b``, a *template column* the same way along the right side, inside the
  rest (its fine line of ``d - 1`` pieces against the right side's ``b - 1``);
- the rest is a structured grid, ``a`` (or ``a - 1``) by ``d - 1``.

The topology is built in logical coordinates ``(u, v)`` (the boundary nodes at their
index fractions along their sides, the interior by transfinite interpolation of its
region's logical boundary), then every interior node is placed by the patch's Coons
map, each side parameterized by node index fraction: for equal counts that is the
transfinite grid of :func:`~cadquad.schemes.mapped.grid.refine_layout`, which such
patches keep (their meshes unchanged to the bit).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.mapped.graded import at_index, graded_grid, plan_quads

__all__ = ["patch_counts", "patch_grid", "tfi", "grid_quads", "templates"]

#: A pair's smaller count is carried across the patch (its template row along the side
#: with more pieces) when it reaches this many times the pair's threshold: never, as
#: measured (a template's coarse piece spans three of the finer side's, up to 2.8 x the
#: size on the random polygons where that side's pieces are not much below it).
CARRY_SMALLER = np.inf

#: Template rows spread through the patch's depth (:mod:`~cadquad.schemes.mapped.graded`:
#: stacked sub-patches, each with its own row) where that needs fewer quads; off, as
#: measured: the kites of an equilateral triangle take 14 % fewer quads but their worst
#: scaled Jacobian falls to 0.41 (under TRANSITION_MIN_SJ), and on the random polygons of
#: ``benchmarks/mapped_vs_blossom.py`` no polygon more is mapped (one fewer, docs/mapped.md).
GRADED = False

# One polyline: its node ids and its points.
_Side = tuple[NDArray[np.int64], NDArray[np.float64]]


def tfi(
    xb: NDArray[np.float64],
    xt: NDArray[np.float64],
    xl: NDArray[np.float64],
    xr: NDArray[np.float64],
    out: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The interior nodes of the transfinite grid on four sides (bottom and top ``m + 1``
    points, left and right ``n + 1``, bottom and left from the same corner): the
    ``(n - 1) x (m - 1)`` nodes row by row, each side parameterized by node index
    (written to ``out``, ((n - 1) (m - 1), 2), when given).

    Made a few rows at a time (about :data:`TFI_BLOCK` nodes), each coordinate on its
    own: the same operations on each node in the same order (the same bits), with inner
    loops along the rows, not along a last axis of two, and the temporaries in the cache
    (25 -> 6-8 ms of CPU on a 550 x 550 patch)."""
    mu, mv = len(xb) - 1, len(xl) - 1
    r = (np.arange(1, mu) / mu)[None, :]  # u along bottom / top (by index)
    s = (np.arange(1, mv) / mv)[:, None]  # v along left / right
    grid = (np.empty(((mv - 1) * (mu - 1), 2)) if out is None else out).reshape(mv - 1, mu - 1, 2)
    step = max(1, TFI_BLOCK // max(mu - 1, 1))
    for i in range(0, mv - 1, step):  # a loop over blocks of rows
        si = s[i : i + step]
        w = ((1 - r) * (1 - si), r * (1 - si), r * si, (1 - r) * si)  # the corners' weights
        for c in range(2):  # a loop over the coordinates
            li, ri = xl[1:-1, c][i : i + step, None], xr[1:-1, c][i : i + step, None]
            grid[i : i + step, :, c] = (
                (1 - si) * xb[None, 1:-1, c]
                + si * xt[None, 1:-1, c]
                + (1 - r) * li
                + r * ri
                - (w[0] * xb[0, c] + w[1] * xb[-1, c] + w[2] * xt[-1, c] + w[3] * xt[0, c])
            )
    return grid.reshape(-1, 2)


#: Nodes per block of :func:`tfi` (measured 2048 / 16384 / 65536 on a 550 x 550 patch:
#: 16 / 7.4 / 5.7 ms, the whole patch at once 8.1 ms).
TFI_BLOCK = 32768


def grid_quads(
    bottom: NDArray[np.int64],
    top: NDArray[np.int64],
    left: NDArray[np.int64],
    right: NDArray[np.int64],
    first: int,
    out: NDArray[np.int64] | None = None,
) -> NDArray[np.int64]:
    """The quads (counter-clockwise) of a structured grid on four sides' node ids, its
    interior nodes numbered from ``first`` row by row (as :func:`tfi` makes them; written
    to ``out``, (m n, 4), when given)."""
    mu, mv = len(bottom) - 1, len(left) - 1
    grid = np.empty((mv + 1, mu + 1), dtype=np.int64)
    grid[0, :], grid[mv, :], grid[:, 0], grid[:, mu] = bottom, top, left, right
    grid[1:mv, 1:mu] = np.arange(first, first + (mu - 1) * (mv - 1)).reshape(mv - 1, mu - 1)
    block = np.empty((mu * mv, 4), dtype=np.int64) if out is None else out
    cells = block.reshape(mv, mu, 4)  # (a view: ``out`` is a contiguous run of rows)
    step = max(1, TFI_BLOCK // 2 // mu)  # rows of cells at a time: 6 -> 1.8 ms on 550 x 550
    for j in range(0, mv, step):  # a loop over blocks of rows
        g, c = grid[j : j + step + 1], cells[j : j + step]
        c[:, :, 0], c[:, :, 1], c[:, :, 2], c[:, :, 3] = g[:-1, :-1], g[:-1, 1:], g[1:, 1:], g[1:, :-1]
    return block


def templates(fine: int, coarse: int, inset: bool = False) -> NDArray[np.bool_]:
    """Which of a row's ``coarse`` cells are 3-to-1 templates (``(fine - coarse) / 2`` of
    them), spread evenly: the cell where the running share ``k t / coarse`` passes a
    half-integer (Bresenham), so two are never side by side while ``t <= coarse / 2``.
    ``inset``: never the first or last cell (where the row meets a patch corner), when
    the others hold them."""
    t = (fine - coarse) // 2
    if inset and coarse > 2 and t <= coarse - 2:
        return np.concatenate([[False], templates(fine - 2, coarse - 2), [False]])
    k = np.arange(coarse + 1)
    mark = (k * t + coarse // 2) // coarse
    return np.diff(mark) > 0


def _plan(n: tuple[int, int, int, int], thresholds: tuple[int, int]) -> tuple[int, bool]:
    """The quarter turns (0..3) and the mirror that put a patch in its normal frame.

    In it the template row runs along the top and the column (if any) along the right:
    the grid carries the bottom's and the left's counts. Of a pair of opposite sides the
    smaller count is carried when it reaches the pair's threshold (the row then sits
    along the side with more pieces: a side dense with polygon vertices), else the
    larger (the row along the side with fewer)."""
    uncarried = []
    for j in (0, 1):  # the pairs bottom / top and right / left
        p, q = n[j], n[j + 2]
        if p == q:
            continue
        small = j if p < q else j + 2
        uncarried.append(small + 2 if min(p, q) >= thresholds[j] * CARRY_SMALLER else small)
    if not uncarried:
        raise ValueError(f"a transition patch needs unequal opposite counts, got {n}")
    turn = (uncarried[0] - 2) % 4  # that side to the top
    return turn, len(uncarried) > 1 and (uncarried[1] - turn) % 4 == 3


def _framed(n: tuple[int, int, int, int], turn: int, mirror: bool) -> tuple[int, int, int, int]:
    m = n[turn:] + n[:turn]
    return (m[0], m[3], m[2], m[1]) if mirror else m


def _check(a: int, b: int, c: int, d: int) -> None:
    """Counts a template row (and column) can join, in the normal frame: each unequal
    pair's counts of one parity, the larger at most ``3 x smaller - 2`` (the rule of
    :func:`~cadquad.schemes.mapped.intervals.relaxed`: a row joins up to three times its
    coarse count; the column, inside the row, one piece fewer on each side)."""
    for p, q in ((a, c), (b, d)):
        if p != q and ((p - q) % 2 or max(p, q) > 3 * min(p, q) - 2):
            raise ValueError(
                f"a transition patch joins opposite counts p and p + 2t, t <= p - 1: got {p} and {q}"
            )


def _row_quads(p: int, q: int) -> int:
    return (3 * max(p, q) - min(p, q)) // 2  # the coarse count + 3 per template


def _turned(sides: list, turn: int, mirror: bool) -> list:
    """Four sides (bottom, right, top, left; each an array or a tuple of arrays, bottom
    and top from left to right, left and right from bottom up) in the normal frame."""

    def rev(x):  # noqa: ANN001, ANN202
        return tuple(y[::-1] for y in x) if isinstance(x, tuple) else x[::-1]

    for _ in range(turn):  # a quarter turn: the right side becomes the bottom
        bt, rt, tp, lf = sides
        sides = [rt, rev(tp), lf, rev(bt)]
    if mirror:  # u -> 1 - u: left and right swap, bottom and top reverse (quads turn clockwise)
        bt, rt, tp, lf = sides
        sides = [rev(bt), lf, rev(tp), rt]
    return sides


def patch_counts(
    n: tuple[int, int, int, int],
    thresholds: tuple[int, int],
    geometry: tuple | None = None,
    graded: bool = True,
) -> tuple[int, int]:
    """The interior nodes and the quads of the patch with side counts ``n`` (bottom,
    right, top, left; opposite counts unequal somewhere, checked) and the pairs'
    ``thresholds`` (:attr:`~cadquad.schemes.mapped.layouts.Layout.thresholds`).
    ``geometry``: the sides' polylines (bottom, right, top, left) and the size, which
    graded rows follow (:mod:`~cadquad.schemes.mapped.graded`; None: the counts' blend)."""
    turn, mirror = _plan(tuple(n), thresholds)
    a, b, c, d = _framed(tuple(n), turn, mirror)
    stacked = None
    if GRADED and graded:  # (the sides turned only then: the layout search counts often)
        sides = None if geometry is None else tuple(_turned(list(geometry[:4]), turn, mirror))
        stacked = plan_quads(a, b, c, d, sides, geometry[4] if geometry else 1.0)
    if stacked is not None:
        return 1 + stacked - (a + b + c + d) // 2, stacked
    _check(a, b, c, d)
    quads = _row_quads(a, c)
    if d != b:
        quads += _row_quads(d - 1, b - 1) + (a - 1) * (d - 1)
    else:
        quads += a * (d - 1)
    # A disc of quads: nodes = 1 + quads + boundary / 2 (Euler), the interior the rest.
    return 1 + quads - (a + b + c + d) // 2, quads


#: A template's two inner nodes placed where its four quads' worst scaled Jacobian is
#: best, of a few mirror-symmetric points of the cell's bilinear map (and the half-way
#: points, so never worse unsmoothed): in a square cell 0.707 against their 0.555, in a
#: cell half as wide as tall 0.63 against 0.32. Off, as measured on the random polygons
#: of ``benchmarks/mapped_vs_blossom.py``: the smoothed mesh is worse where it changes
#: (``thin-163`` 0.728 -> 0.652: smoothing lifts the half-way points further), and the
#: one polygon it adds (``hull-191``, worst 0.511, 2,174 quads) replaces a better pieces
#: mesh (0.684, 1,439 quads). False: the half-way points.
PLACE_TEMPLATES = False

# The candidate points (x across the cell from its left, y up), the mirror one at 1 - x.
_X, _Y = (g.ravel() for g in np.meshgrid(np.linspace(0.30, 0.49, 8), np.linspace(0.25, 0.75, 11)))


def _placed(f0, f1, f2, f3, t0, t1, c1, c2):  # noqa: ANN001, ANN202
    """The best of the candidate inner nodes per template (all templates at once): the
    cell's fine nodes ``f0 .. f3``, coarse ``t0``, ``t1`` and the half-way points."""
    x, y = _X[None, :, None], _Y[None, :, None]

    def bil(x, y):  # noqa: ANN001, ANN202
        return (
            (1 - x) * (1 - y) * f0[:, None]
            + x * (1 - y) * f3[:, None]
            + x * y * t1[:, None]
            + (1 - x) * y * t0[:, None]
        )

    p1 = np.concatenate([c1[:, None], bil(x, y)], axis=1)  # (templates, candidates, 2)
    p2 = np.concatenate([c2[:, None], bil(1 - x, y)], axis=1)
    m = p1.shape[1]

    def rep(a):  # noqa: ANN001, ANN202
        return np.broadcast_to(a[:, None], p1.shape)

    quads = np.stack(
        [
            np.stack([rep(f0), rep(f1), p1, rep(t0)], axis=2),
            np.stack([rep(f1), rep(f2), p2, p1], axis=2),
            np.stack([rep(f2), rep(f3), rep(t1), p2], axis=2),
            np.stack([p1, p2, rep(t1), rep(t0)], axis=2),
        ],
        axis=2,
    )  # (templates, candidates, 4 quads, 4 corners, 2)
    # In a mirrored frame the row's quads run clockwise until the patch turns them back.
    d1, d2 = t1 - f0, t0 - f3
    cw = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0
    quads[cw] = quads[cw][..., ::-1, :]
    worst = scaled_jacobian(quads.reshape(-1, 4, 2)).reshape(len(f0), m, 4).min(axis=2)
    best = np.argmax(worst, axis=1)  # the first (half-way) on ties
    k = np.arange(len(f0))
    return p1[k, best], p2[k, best]


def _row(
    fine: _Side, coarse: _Side, first: int, inset: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A template row between a fine polyline and a coarse one (same direction, the coarse
    on the left of it), each as node ids and points: the new nodes' points (two per
    template, half-way between the fine node and the coarse side's third, numbered from
    ``first``) and the quads."""
    f, fuv = fine
    top, tuv = coarse
    c = len(top) - 1
    is_t = templates(len(f) - 1, c, inset)
    width = 1 + 2 * is_t
    s = np.cumsum(width) - width  # each cell's first fine node
    k = np.arange(c)
    kp, sp = k[~is_t], s[~is_t]
    plain = np.stack([f[sp], f[sp + 1], top[kp + 1], top[kp]], axis=1)
    kt, st = k[is_t], s[is_t]
    c1 = first + 2 * np.arange(len(kt))
    c2 = c1 + 1
    uv1 = 0.5 * (fuv[st + 1] + (2.0 * tuv[kt] + tuv[kt + 1]) / 3.0)
    uv2 = 0.5 * (fuv[st + 2] + (tuv[kt] + 2.0 * tuv[kt + 1]) / 3.0)
    if (PLACE_TEMPLATES or inset) and len(kt):  # (a band row: placed, docs/mapped.md)
        uv1, uv2 = _placed(fuv[st], fuv[st + 1], fuv[st + 2], fuv[st + 3], tuv[kt], tuv[kt + 1], uv1, uv2)
    uv = np.empty((2 * len(kt), 2))
    uv[0::2], uv[1::2] = uv1, uv2
    tq = np.stack(
        [
            np.stack([f[st], f[st + 1], c1, top[kt]], axis=1),
            np.stack([f[st + 1], f[st + 2], c2, c1], axis=1),
            np.stack([f[st + 2], f[st + 3], top[kt + 1], c2], axis=1),
            np.stack([c1, c2, top[kt + 1], top[kt]], axis=1),
        ],
        axis=1,
    ).reshape(-1, 4)
    return uv, np.vstack([plain, tq])


def _aligned(pos: NDArray[np.float64], n: int, reverse: bool) -> NDArray[np.float64]:
    """The ``n + 1`` positions of a row's interior line against its boundary side's
    ``pos``, each cell's ends above each other: finer, each coarse cell's span divided
    evenly among its fine pieces; coarser, the fine nodes its cells end at. ``reverse``:
    :func:`_row` sees both lines reversed (its templates are placed in that order)."""
    m = len(pos) - 1
    width = 1 + 2 * templates(max(n, m), min(n, m))
    if reverse:
        width = width[::-1]
    ends = np.concatenate([[0], np.cumsum(width)])
    if n < m:
        return pos[ends]
    cell = np.repeat(np.arange(m), width)
    j = np.arange(n) - ends[cell]
    return np.concatenate([pos[cell] + (pos[cell + 1] - pos[cell]) * j / width[cell], pos[-1:]])


def patch_grid(
    ids: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]],
    xy: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    first: int,
    thresholds: tuple[int, int],
    geometry: tuple | None = None,
    graded: bool = True,
    inset: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The transition grid of one patch: its new (interior) nodes' points, numbered from
    ``first``, and its quads (counter-clockwise, as the patch).

    Parameters
    ----------
    ids : (bottom, right, top, left)
        The sides' node ids, bottom and top from left to right, left and right from
        bottom to top (as :func:`~cadquad.schemes.mapped.grid.refine_layout` holds them).
    xy : (bottom, right, top, left)
        Their points.
    first : int
        The id of the first new node.
    thresholds : (int, int)
        The pairs' thresholds (which count the grid carries, :func:`_plan`).
    geometry : tuple, optional
        As :func:`patch_counts` was given it.
    graded : bool
        False: one template row (and column), never split (:data:`GRADED` off for this patch).
    inset : bool
        A patch one piece deep (its row alone): no template in the row's end cells
        (:func:`templates`), the templates' inner nodes placed (as :data:`PLACE_TEMPLATES`).
    """
    counts = tuple(len(i) - 1 for i in ids)
    turn, mirror = _plan(counts, thresholds)
    sides = _turned(list(zip(ids, xy, strict=True)), turn, mirror)
    (ib, xb), (ir, xr), (it, xt), (il, xl) = sides
    a, b, c, d = len(ib) - 1, len(ir) - 1, len(it) - 1, len(il) - 1
    made = None
    if GRADED and graded:
        poly = None if geometry is None else tuple(_turned(list(geometry[:4]), turn, mirror))
        made = graded_grid((ib, ir, it, il), (xb, xr, xt, xl), first, poly, geometry[4] if geometry else 1.0)
    if made is not None:
        return made[0], made[1][:, ::-1] if mirror else made[1]
    _check(a, b, c, d)
    new: list[NDArray[np.float64]] = []  # the new nodes' points, in id order
    quads: list[NDArray[np.int64]] = []
    nxt = first

    def add(xy: NDArray[np.float64]) -> NDArray[np.int64]:
        nonlocal nxt
        new.append(xy)
        nxt += len(xy)
        return np.arange(nxt - len(xy), nxt)

    def offset(side: NDArray[np.float64], t: NDArray[np.float64], start, end) -> NDArray[np.float64]:  # noqa: ANN001
        """Points at index fractions ``t`` of ``side``, moved by the pieces ``start`` and
        ``end`` blended along it: a line one piece of the crossing sides inside."""
        return at_index(t, side) + (1 - t[:, None]) * start + t[:, None] * end

    # The row's line: one piece of the left and right sides below the top (the bottom
    # itself when they have one piece), its nodes under the top's as the row's cells
    # join them (no cell slants).
    if d == 1:  # (and b == 1)
        fine = (ib, xb)
    else:
        u = _aligned(np.arange(c + 1) / c, a, reverse=a < c)[1:-1]
        inner = add(offset(xt, u, xl[d - 1] - xl[d], xr[b - 1] - xr[b]))
        fine = (np.concatenate([[il[d - 1]], inner, [ir[b - 1]]]), np.vstack([xl[d - 1], new[-1], xr[b - 1]]))
    if a > c:
        xy, q = _row(fine, (it, xt), nxt, inset and d == 1)
    else:  # the top is the finer: the row's coarse line is the one below (reversed: on its left)
        xy, q = _row((it[::-1], xt[::-1]), (fine[0][::-1], fine[1][::-1]), nxt)
    add(xy)
    quads.append(q)
    if d > 1:
        if d != b:  # the column along the right side, its line from bottom a-1 up to the row's a-1
            t = _aligned(np.arange(b) / (b - 1), d - 1, reverse=d > b)[1:-1]
            inner = add(offset(xr[:b], t, xb[a - 1] - xb[a], fine[1][a - 1] - fine[1][a]))
            col = (
                np.concatenate([[ib[a - 1]], inner, [fine[0][a - 1]]]),
                np.vstack([xb[a - 1], new[-1], fine[1][a - 1]]),
            )
            if d > b:
                xy, q = _row((col[0][::-1], col[1][::-1]), (ir[:b][::-1], xr[:b][::-1]), nxt)
            else:  # the right side is the finer
                xy, q = _row((ir[:b], xr[:b]), col, nxt)
            add(xy)
            quads.append(q)
            rest = ((ib[:a], xb[:a]), (fine[0][:a], fine[1][:a]), (il[:d], xl[:d]), col)
        else:
            rest = ((ib, xb), fine, (il[:d], xl[:d]), (ir[:b], xr[:b]))
        # The rest: the transfinite grid of its four sides' points (a row's spacing
        # blends its ends', a plain cell's coarse share does not cross the patch).
        (rb, rbx), (rt, rtx), (rl, rlx), (rr, rrx) = rest
        quads.append(grid_quads(rb, rt, rl, rr, nxt))
        add(tfi(rbx, rtx, rlx, rrx))
    pts = np.vstack(new) if new else np.empty((0, 2))
    out = np.vstack(quads)
    if mirror:
        out = out[:, ::-1]
    return pts, out
