"""The smoothing sweep of :mod:`cadquad.kernels.smoothing`, compiled with numba.

Imported only through :mod:`cadquad.kernels.compiled` (which decides whether it is used);
it imports numba, which ``import cadquad`` does not. Each kernel does the numpy path's
floating-point operations in the numpy path's order, one quad or node at a time, so the
results are the same to the bit (``tests/test_kernels_compiled.py`` runs both): no
fastmath (which reorders and fuses), numpy's error model (a division by zero gives inf or
NaN, as numpy's does, instead of raising), ``np.minimum``'s and ``np.maximum``'s NaN (either
argument NaN gives NaN), and sums accumulated as ``np.bincount`` and ``+=`` do. What the
numpy path reduces pairwise (the means) stays in numpy.

The arrays are the smoothing's own (fresh, C-ordered, writable), so each kernel compiles
once; ``cache=True`` keeps the machine code in ``__pycache__`` (or numba's cache folder)
for the next process.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "propose_centroid",
    "propose_laplace",
    "propose_condition",
    "judge",
    "settle",
    "largest_move",
    "turned",
]

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@numba.njit(**_JIT)
def _min(a, b):  # type: ignore[no-untyped-def]
    """``np.minimum(a, b)``: NaN if either is; ``b`` on a tie (so ``-0.0`` or ``0.0``, as numpy)."""
    return a if (a < b or a != a) else b


@numba.njit(**_JIT)
def _max(a, b):  # type: ignore[no-untyped-def]
    """``np.maximum(a, b)``: NaN if either is; ``b`` on a tie."""
    return a if (a > b or a != a) else b


@numba.njit(**_JIT)
def _judge_quad(px, py, corners, i):  # type: ignore[no-untyped-def]
    """``smoothing._judge_ring`` of quad ``i``: scaled Jacobian, shortest and longest edge.
    The ring 3, 0, 1, 2, 3, 0 gives edges L_3, L_0, L_1, L_2, L_3 (``e0`` .. ``e4``)."""
    c0, c1, c2, c3 = corners[0, i], corners[1, i], corners[2, i], corners[3, i]
    ex0, ey0 = px[c0] - px[c3], py[c0] - py[c3]
    ex1, ey1 = px[c1] - px[c0], py[c1] - py[c0]
    ex2, ey2 = px[c2] - px[c1], py[c2] - py[c1]
    ex3, ey3 = px[c3] - px[c2], py[c3] - py[c2]
    ex4, ey4 = ex0, ey0
    l0 = math.sqrt(ex1 * ex1 + ey1 * ey1)
    l1 = math.sqrt(ex2 * ex2 + ey2 * ey2)
    l2 = math.sqrt(ex3 * ex3 + ey3 * ey3)
    l3 = math.sqrt(ex4 * ex4 + ey4 * ey4)
    a0 = ex0 * ey1 - ey0 * ex1
    a1 = ex1 * ey2 - ey1 * ex2
    a2 = ex2 * ey3 - ey2 * ex3
    a3 = ex3 * ey4 - ey3 * ex4
    d0, d1, d2, d3 = l3 * l0, l0 * l1, l1 * l2, l2 * l3  # lengths[_PREV_CORNER] * lengths
    if d0 == 0 or d1 == 0 or d2 == 0 or d3 == 0:
        sj = -1.0  # scaled_jacobian_of's ``degenerate``
    else:
        sj = _min(_min(_min(a0 / d0, a1 / d1), a2 / d2), a3 / d3)
    return sj, _min(_min(_min(l0, l1), l2), l3), _max(_max(_max(l0, l1), l2), l3)


@numba.njit(**_JIT)
def judge(px, py, corners):  # type: ignore[no-untyped-def]
    """``smoothing._judge_ring`` of every quad: (sj, shortest, longest), each (M,)."""
    m = corners.shape[1]
    sj, short, long = np.empty(m), np.empty(m), np.empty(m)
    for i in range(m):
        sj[i], short[i], long[i] = _judge_quad(px, py, corners, i)
    return sj, short, long


@numba.njit(**_JIT)
def propose_centroid(p, corners, divisor):  # type: ignore[no-untyped-def]
    """``smoothing._propose(p, topo, "centroid")``: each node's area-weighted mean of its
    quads' centroids. ``np.bincount`` sums each corner's weights in quad order from zero,
    and the four corners' sums are added to a zero in turn: the same here."""
    n, m = p.shape[0], corners.shape[1]
    wx, wy, wa = np.empty(m), np.empty(m), np.empty(m)
    for i in range(m):
        c0, c1, c2, c3 = corners[0, i], corners[1, i], corners[2, i], corners[3, i]
        x0, x1, x2, x3 = p[c0, 0], p[c1, 0], p[c2, 0], p[c3, 0]
        y0, y1, y2, y3 = p[c0, 1], p[c1, 1], p[c2, 1], p[c3, 1]
        cx = (x0 + x1 + x2 + x3) / 4
        cy = (y0 + y1 + y2 + y3) / 4
        area = abs(0.5 * ((x2 - x0) * (y3 - y1) - (y2 - y0) * (x3 - x1)))
        wx[i], wy[i], wa[i] = area * cx, area * cy, area
    sx, sy, sw = np.zeros(n), np.zeros(n), np.zeros(n)
    bx, by, bw = np.empty(n), np.empty(n), np.empty(n)
    for k in range(4):  # one np.bincount per corner, then ``+=``
        bx[:] = 0.0
        by[:] = 0.0
        bw[:] = 0.0
        for i in range(m):
            c = corners[k, i]
            bx[c] += wx[i]
            by[c] += wy[i]
            bw[c] += wa[i]
        for j in range(n):
            sx[j] += bx[j]
            sy[j] += by[j]
            sw[j] += bw[j]
    out = np.empty((n, 2))
    for j in range(n):
        w = _max(sw[j], divisor)
        out[j, 0] = sx[j] / w
        out[j, 1] = sy[j] / w
    return out


@numba.njit(**_JIT)
def _root(px, py, dx, dy, a, b, cap2):  # type: ignore[no-untyped-def]
    """``_Reach.shorten``'s largest fraction of node ``a``'s move keeping edge ``ab`` within the cap."""
    wx, wy = px[a] - px[b], py[a] - py[b]
    ax, ay = dx[a], dy[a]
    wd = wx * ax + wy * ay
    d2 = ax * ax + ay * ay
    if not d2 > 0:
        return np.inf
    root = (-wd + math.sqrt(_max(wd * wd - d2 * (wx * wx + wy * wy - cap2), 0.0))) / d2
    return _max(root, 0.0)


@numba.njit(**_JIT)
def _shorten(p, cand, longest, corners, cap, free, slide, end_a, end_b):  # type: ignore[no-untyped-def]
    """``_Reach.shorten`` (``cap``: its caps, a hair inside), in place on ``cand``."""
    n, m = p.shape[0], corners.shape[1]
    dx, dy, step = np.empty(n), np.empty(n), np.empty(n)
    for j in range(n):
        dx[j], dy[j] = cand[j, 0] - p[j, 0], cand[j, 1] - p[j, 1]
        step[j] = math.sqrt(dx[j] * dx[j] + dy[j] * dy[j])
    px, py = p[:, 0].copy(), p[:, 1].copy()
    scale = np.ones(n)
    for i in range(m):
        c0, c1, c2, c3 = corners[0, i], corners[1, i], corners[2, i], corners[3, i]
        reach = _max(_max(_max(step[c0], step[c1]), step[c2]), step[c3])
        if not longest[i] + reach > cap[i]:
            continue
        cap2 = cap[i] * cap[i]
        # Each side from both ends (np.minimum.at: the order does not matter).
        for a, b in ((c0, c1), (c1, c2), (c2, c3), (c3, c0), (c1, c0), (c2, c1), (c3, c2), (c0, c3)):
            scale[a] = _min(scale[a], _root(px, py, dx, dy, a, b, cap2))
    for j in range(n):
        sc = scale[j]
        if not sc < 1:
            continue
        if free[j]:
            cand[j, 0] = p[j, 0] + sc * dx[j]
            cand[j, 1] = p[j, 1] + sc * dy[j]
        elif slide[j]:  # along the side, from its ends
            ax, ay = end_a[j, 0], end_a[j, 1]
            abx, aby = end_b[j, 0] - ax, end_b[j, 1] - ay
            norm = abx * abx + aby * aby
            u_p = ((p[j, 0] - ax) * abx + (p[j, 1] - ay) * aby) / norm
            u_c = ((cand[j, 0] - ax) * abx + (cand[j, 1] - ay) * aby) / norm
            u = u_p + sc * (u_c - u_p)
            cand[j, 0] = ax + u * abx
            cand[j, 1] = ay + u * aby


@numba.njit(**_JIT)
def _clip(t, lo, hi):  # type: ignore[no-untyped-def]
    """``np.clip(t, lo, hi)``: ``min(max(t, lo), hi)``, NaN kept."""
    if t != t:
        return t
    t = t if t > lo else lo
    return t if t < hi else hi


@numba.njit(**_JIT)
def settle(  # type: ignore[no-untyped-def]
    p, target, sj, longest, corners, free, slide, sliding, p0, direction, end_a, end_b, room,
    movable, shorten, cap, len_lo, len_hi, level, starts, counts, quad_of_slot,
):  # fmt: skip
    """One sweep after the proposal: the candidates (free nodes to ``target``, sliding
    nodes along their sides), shortened to the size (``shorten``), judged, and the
    back-off's rounds; ``smoothing._settle`` to the bit. ``level``: the floor,
    ``max(worst, NEAR_DEGENERATE)``. Returns the candidates, their scaled Jacobians and
    longest edges, and False if a bad quad had no moved node (which cannot happen)."""
    n, m = p.shape[0], corners.shape[1]
    cand = np.empty((n, 2))
    for j in range(n):
        src = target if free[j] else p
        cand[j, 0], cand[j, 1] = src[j, 0], src[j, 1]
    for k in range(sliding.shape[0]):
        s = sliding[k]
        t = (target[s, 0] - p0[s, 0]) * direction[s, 0] + (target[s, 1] - p0[s, 1]) * direction[s, 1]
        t = _clip(t, -room[k], room[k])
        ax, ay = end_a[s, 0], end_a[s, 1]
        abx, aby = end_b[s, 0] - ax, end_b[s, 1] - ay
        u = ((p0[s, 0] - ax) * abx + (p0[s, 1] - ay) * aby) / (abx * abx + aby * aby) + t / math.hypot(
            abx, aby
        )
        cand[s, 0], cand[s, 1] = ax + u * abx, ay + u * aby
    if shorten:
        _shorten(p, cand, longest, corners, cap, free, slide, end_a, end_b)
    moving = np.empty(n, dtype=np.bool_)
    for j in range(n):
        moving[j] = movable[j] and (cand[j, 0] != p[j, 0] or cand[j, 1] != p[j, 1])
    cx, cy = cand[:, 0].copy(), cand[:, 1].copy()  # kept in step with cand below
    new_sj, new_max = np.empty(m), np.empty(m)
    limit = np.empty(m)
    bad = np.empty(m, dtype=np.int64)
    nb = 0
    for i in range(m):
        limit[i] = _min(sj[i], level)
        s_i, short_i, long_i = _judge_quad(cx, cy, corners, i)
        new_sj[i], new_max[i] = s_i, long_i
        if s_i < limit[i] or short_i < len_lo[i] or long_i > len_hi[i]:
            bad[nb] = i
            nb += 1
    if nb == 0:
        return cand, new_sj, new_max, True
    # The back-off, round by round as the numpy path: a round puts back every moved node
    # of the round's bad quads at once, then judges the quads around them again.
    back = np.empty(n, dtype=np.int64)
    touched = np.empty(m, dtype=np.int64)
    seen = np.full(m, -1, dtype=np.int64)
    rnd = 0
    while nb:
        nback = 0
        for b in range(nb):
            for k in range(4):
                v = corners[k, bad[b]]
                if moving[v]:
                    moving[v] = False
                    back[nback] = v
                    nback += 1
        if nback == 0:
            return cand, new_sj, new_max, False
        nt = 0
        for b in range(nback):
            v = back[b]
            cand[v, 0], cand[v, 1] = p[v, 0], p[v, 1]
            cx[v], cy[v] = p[v, 0], p[v, 1]
            for slot in range(starts[v], starts[v] + counts[v]):
                q = quad_of_slot[slot]
                if seen[q] != rnd:
                    seen[q] = rnd
                    touched[nt] = q
                    nt += 1
        nb = 0
        for b in range(nt):
            i = touched[b]
            s_i, short_i, long_i = _judge_quad(cx, cy, corners, i)
            new_sj[i], new_max[i] = s_i, long_i
            if s_i < limit[i] or short_i < len_lo[i] or long_i > len_hi[i]:
                bad[nb] = i
                nb += 1
        rnd += 1
    return cand, new_sj, new_max, True


@numba.njit(**_JIT)
def largest_move(cand, p):  # type: ignore[no-untyped-def]
    """``np.max(np.hypot(*(cand - p).T))`` (the same libm hypot); 0 without nodes."""
    out = 0.0
    for j in range(p.shape[0]):
        h = math.hypot(cand[j, 0] - p[j, 0], cand[j, 1] - p[j, 1])
        out = h if j == 0 else _max(out, h)
    return out


@numba.njit(**_JIT)
def _convex(p, corners, i):  # type: ignore[no-untyped-def]
    """``smoothing._convex`` of quad ``i``: every corner cross product, about its first node, positive."""
    c0, c1, c2, c3 = corners[0, i], corners[1, i], corners[2, i], corners[3, i]
    x0, y0 = p[c0, 0] - p[c0, 0], p[c0, 1] - p[c0, 1]
    x1, y1 = p[c1, 0] - p[c0, 0], p[c1, 1] - p[c0, 1]
    x2, y2 = p[c2, 0] - p[c0, 0], p[c2, 1] - p[c0, 1]
    x3, y3 = p[c3, 0] - p[c0, 0], p[c3, 1] - p[c0, 1]
    ex0, ey0 = x1 - x0, y1 - y0
    ex1, ey1 = x2 - x1, y2 - y1
    ex2, ey2 = x3 - x2, y3 - y2
    ex3, ey3 = x0 - x3, y0 - y3
    return (
        ex3 * ey0 - ey3 * ex0 > 0
        and ex0 * ey1 - ey0 * ex1 > 0
        and ex1 * ey2 - ey1 * ex2 > 0
        and ex2 * ey3 - ey2 * ex3 > 0
    )


@numba.njit(**_JIT)
def turned(p0, p, corners):  # type: ignore[no-untyped-def]
    """``np.any(_convex(p0[quads]) & ~_convex(p[quads]))``: a quad convex before, not after."""
    for i in range(corners.shape[1]):
        if _convex(p0, corners, i) and not _convex(p, corners, i):
            return True
    return False


@numba.njit(**_JIT)
def propose_laplace(p, edges):  # type: ignore[no-untyped-def]
    """``smoothing._propose(p, topo, "laplace")``: the mean of each node's edge neighbours
    (``np.add.at`` adds in edge order, the second ends' then the first ends')."""
    n = p.shape[0]
    s = np.zeros((n, 2))
    deg = np.zeros(n, dtype=np.int64)
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        s[a, 0] += p[b, 0]
        s[a, 1] += p[b, 1]
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        s[b, 0] += p[a, 0]
        s[b, 1] += p[a, 1]
        deg[a] += 1
        deg[b] += 1
    out = np.empty((n, 2))
    for j in range(n):
        d = float(max(deg[j], 1))
        out[j, 0], out[j, 1] = s[j, 0] / d, s[j, 1] / d
    return out


@numba.njit(**_JIT)
def propose_condition(p, corners, divisor):  # type: ignore[no-untyped-def]
    """``smoothing._propose(p, topo, "condition")``: a step down the gradient of the corner
    condition numbers; the sums per node in ``np.bincount``'s order (quad by quad, corner by
    corner), the three parts of the gradient added in turn."""
    n, m = p.shape[0], corners.shape[1]
    g = np.empty((m, 4, 6))  # each corner's g1, g2, -(g1 + g2)
    ln2 = np.empty((m, 4))
    kmax2 = np.empty(m)
    for i in range(m):
        km = 0.0
        for k in range(4):
            a, nx, pv = corners[k, i], corners[(k + 1) % 4, i], corners[(k + 3) % 4, i]
            e1x, e1y = p[nx, 0] - p[a, 0], p[nx, 1] - p[a, 1]
            e2x, e2y = p[pv, 0] - p[a, 0], p[pv, 1] - p[a, 1]
            j = _max(e1x * e2y - e1y * e2x, divisor)
            kap = (e1x * e1x + e2x * e2x + (e1y * e1y + e2y * e2y)) / (2 * j)
            c = 2 * kap / j
            g1x, g1y = c * (e1x - kap * e2y), c * (e1y - kap * -e2x)
            g2x, g2y = c * (e2x - kap * -e1y), c * (e2y - kap * e1x)
            g[i, k, 0], g[i, k, 1], g[i, k, 2], g[i, k, 3] = g1x, g1y, g2x, g2y
            g[i, k, 4], g[i, k, 5] = -(g1x + g2x), -(g1y + g2y)
            h = math.hypot(p[a, 0] - p[nx, 0], p[a, 1] - p[nx, 1])
            ln2[i, k] = h * h
            km = kap if k == 0 else _max(km, kap)
        kmax2[i] = km * km
    gx, gy = np.zeros(n), np.zeros(n)
    bx, by = np.empty(n), np.empty(n)
    for part in range(3):  # g1 at the next corner's node, g2 at the previous one's, the rest at its own
        bx[:] = 0.0
        by[:] = 0.0
        for i in range(m):
            for k in range(4):
                v = corners[(k + 1) % 4 if part == 0 else ((k + 3) % 4 if part == 1 else k), i]
                bx[v] += g[i, k, 2 * part]
                by[v] += g[i, k, 2 * part + 1]
        for v in range(n):
            gx[v] += bx[v]
            gy[v] += by[v]
    h2, cnt, den = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n)
    for i in range(m):
        for k in range(4):
            v = corners[k, i]
            h2[v] += ln2[i, k]
            cnt[v] += 1
            den[v] += kmax2[i]
    out = np.empty((n, 2))
    for v in range(n):
        step = 0.05 * (h2[v] / float(max(cnt[v], 1))) / _max(den[v], divisor)
        out[v, 0], out[v, 1] = p[v, 0] - step * gx[v], p[v, 1] - step * gy[v]
    return out
