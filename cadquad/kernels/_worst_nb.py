"""The worst-quad search's rounds (:mod:`cadquad.kernels.worst`), compiled with numba.

Imported only through :mod:`cadquad.kernels.compiled` (which decides whether it is used),
as :mod:`cadquad.kernels._sweep_nb` is, with the same rules: each floating-point operation
of the numpy path in its order (no fastmath, numpy's error model, ``np.minimum``'s and
``np.maximum``'s NaN and ties, ``argmax``'s first NaN), so the same points to the bit
(``tests/test_kernels_compiled.py`` runs both). The random priorities come from the numpy
path's own generator, passed in: numba draws from its bit generator, so the same stream.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cadquad.kernels._sweep_nb import _JIT, _max, _min

__all__ = ["search"]


@numba.njit(**_JIT)
def _sj_of(p, quads, q):  # type: ignore[no-untyped-def]
    """``geometry.scaled_jacobian(p[quads[q]])``: corner by corner, as its fold."""
    out = 0.0
    zero = False
    for k in range(4):
        k0, k1, k2 = (k + 3) % 4, k, (k + 1) % 4  # corner k between edges k - 1 and k
        a, b, c = quads[q, k0], quads[q, k1], quads[q, k2]
        e1x, e1y = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1]  # L_{k-1}
        e2x, e2y = p[c, 0] - p[b, 0], p[c, 1] - p[b, 1]  # L_k
        l1 = math.sqrt(e1x * e1x + e1y * e1y)
        l2 = math.sqrt(e2x * e2x + e2y * e2y)
        d = l1 * l2
        r = (e1x * e2y - e1y * e2x) / d
        out = r if k == 0 else _min(out, r)
        zero = zero or d == 0
    return -1.0 if zero else out


@numba.njit(**_JIT)
def _argmax(v):  # type: ignore[no-untyped-def]
    """``np.argmax(v)``: the first NaN if any, else the first largest."""
    k = 0
    for j in range(v.shape[0]):
        if v[j] != v[j]:
            return j
        if v[j] > v[k]:
            k = j
    return k


@numba.njit(**_JIT)
def _incidence(quads, n):  # type: ignore[no-untyped-def]
    """``topology.incidence(quads, n)``: the stable argsort of the flat corners is a
    counting sort (each node's slots in flat order)."""
    m = quads.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    for q in range(m):
        for c in range(4):
            counts[quads[q, c]] += 1
    starts = np.empty(n, dtype=np.int64)
    total = 0
    for j in range(n):
        starts[j] = total
        total += counts[j]
    order = np.empty(4 * m, dtype=np.int64)
    fill = starts.copy()
    for f in range(4 * m):
        v = quads[f // 4, f % 4]
        order[fill[v]] = f
        fill[v] += 1
    return order, counts, starts


@numba.njit(**_JIT)
def _floor(p, quads, n):  # type: ignore[no-untyped-def]
    """A quarter of each node's quads' shortest side (``worst._improve_region``'s floor:
    ``edge_lengths``' sides, their ``row_min``; a minimum is exact)."""
    out = np.full(n, np.inf)
    for q in range(quads.shape[0]):
        short = 0.0
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            ex, ey = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1]
            e = math.sqrt(ex * ex + ey * ey)
            short = e if k == 0 else _min(short, e)
        for k in range(4):
            v = quads[q, k]
            out[v] = _min(out[v], short)
    for j in range(n):
        out[j] *= 0.25
    return out


@numba.njit(**_JIT)
def _tame(p):  # type: ignore[no-untyped-def]
    """Every coordinate finite and below 1e100: no trial's arithmetic can then give NaN
    (no overflow; a zero length is the ``degenerate`` -1, not 0 / 0)."""
    for j in range(p.shape[0]):
        for k in range(2):
            if not abs(p[j, k]) < 1e100:
                return False
    return True


@numba.njit(**_JIT)
def search(  # type: ignore[no-untyped-def]
    p, quads, free, sj, below, rounds, has_limit, limit, gid, n_groups, rng, dirs, band, grow, min_step,
    tol,
):  # fmt: skip
    """``worst._improve_region``'s rounds, in place on ``p`` and ``sj``: the same candidates,
    independent sets (``rng``: its generator), trial moves and their order. ``limit``: each
    quad's longest side allowed (if ``has_limit``); ``gid``: each quad's group, ``0 ..
    n_groups - 1``; ``dirs``: the eight directions (8, 2)."""
    n, m = p.shape[0], quads.shape[0]
    order, counts, starts = _incidence(quads, n)
    floor = _floor(p, quads, n)
    # A direction stops being judged once one of its quads is no better than the node's
    # worst: it cannot be the one taken (exact, so only where nothing can be NaN).
    tame = _tame(p)
    scale = np.full(n, 0.2)
    in_cand = np.empty(m, dtype=np.bool_)
    cand = np.empty(m, dtype=np.int64)
    nc = 0
    for q in range(m):
        in_cand[q] = sj[q] < below
        if in_cand[q]:
            cand[nc] = q
            nc += 1
    pri = np.full(n, -1.0)
    mark = np.zeros(n, dtype=np.bool_)
    nodes = np.empty(n, dtype=np.int64)
    stamp = np.empty(m, dtype=np.int64)
    group_worst = np.empty(n_groups)
    s_max = 0
    for j in range(n):
        s_max = max(s_max, counts[j])
    val = np.empty((8, s_max))  # one node's trial values, direction by slot
    ring = np.empty((16, s_max))  # one node's slots: what the trials share
    low = np.empty(8)
    # The round's kept nodes and their slots' quads and chosen trial values.
    kept = np.empty(n, dtype=np.int64)
    k_best = np.empty(n, dtype=np.int64)
    moved = np.empty(n, dtype=np.bool_)
    step = np.empty(n)
    slot_quad = np.empty(4 * m, dtype=np.int64)
    slot_val = np.empty(4 * m)
    slot_start = np.empty(n + 1, dtype=np.int64)
    idle = 0
    for _ in range(rounds):
        k = 0
        for i in range(nc):
            q = cand[i]
            if sj[q] >= below:
                in_cand[q] = False
            else:
                cand[k] = q
                k += 1
        nc = k
        if nc == 0:
            break
        # The worst first: quads within a band above the current minimum (each group's).
        worst = 0.0
        if n_groups == 1:
            for i in range(nc):
                worst = sj[cand[i]] if i == 0 else _min(worst, sj[cand[i]])
        else:
            group_worst[:] = np.inf
            for i in range(nc):
                g = gid[cand[i]]
                group_worst[g] = _min(group_worst[g], sj[cand[i]])
        nn = 0
        for i in range(nc):
            q = cand[i]
            if sj[q] < (worst if n_groups == 1 else group_worst[gid[q]]) + band:
                for c in range(4):
                    v = quads[q, c]
                    if not mark[v]:
                        mark[v] = True
                        nodes[nn] = v
                        nn += 1
        # np.flatnonzero(mark): the nodes sorted, by a sort of the few or a scan of all.
        nf = 0
        if 16 * nn < n:
            bad_nodes = np.sort(nodes[:nn])
            for i in range(nn):
                v = bad_nodes[i]
                mark[v] = False
                if free[v]:
                    nodes[nf] = v
                    nf += 1
        else:
            for v in range(n):
                if mark[v]:
                    mark[v] = False
                    if free[v]:
                        nodes[nf] = v
                        nf += 1
        if nf == 0:
            break
        # Independent set: a node goes if its priority beats every other candidate's in
        # each of its quads.
        draw = rng.random(nf)
        for i in range(nf):
            pri[nodes[i]] = draw[i]
        nk = 0
        for i in range(nf):
            v = nodes[i]
            keep = True
            for s in range(starts[v], starts[v] + counts[v]):
                q = order[s] // 4
                top = _max(_max(_max(pri[quads[q, 0]], pri[quads[q, 1]]), pri[quads[q, 2]]), pri[quads[q, 3]])
                keep = keep and draw[i] >= top
            if keep:
                kept[nk] = v
                nk += 1
        for i in range(nf):
            pri[nodes[i]] = -1.0
        # Each kept node's eight trial positions, judged on its quads (all before any moves).
        ns = 0
        sc_max = 0.0
        any_moved = False
        for i in range(nk):
            v = kept[i]
            s0, cnt = starts[v], counts[v]
            slot_start[i] = ns
            shortest = 0.0
            best = 0.0
            for t in range(cnt):
                f = order[s0 + t]
                q, c = f // 4, f % 4
                a, b, cc, d = quads[q, c], quads[q, (c + 1) & 3], quads[q, (c + 2) & 3], quads[q, (c + 3) & 3]
                ax, ay, bx, by = p[a, 0], p[a, 1], p[b, 0], p[b, 1]
                cx, cy, dx, dy = p[cc, 0], p[cc, 1], p[d, 0], p[d, 1]
                bcx, bcy, cdx, cdy = cx - bx, cy - by, dx - cx, dy - cy
                ux, uy, vx, vy = bx - ax, by - ay, ax - dx, ay - dy
                l_bc, l_cd = math.sqrt(bcx * bcx + bcy * bcy), math.sqrt(cdx * cdx + cdy * cdy)
                l_ab0, l_da0 = math.sqrt(ux * ux + uy * uy), math.sqrt(vx * vx + vy * vy)
                e = _min(_min(l_ab0, l_da0), _min(l_bc, l_cd))
                shortest = e if t == 0 else _min(shortest, e)
                best = sj[q] if t == 0 else _min(best, sj[q])
                # Corner c: its sides do not move, its ratio is the same for every trial.
                d2 = l_bc * l_cd
                r2 = (bcx * cdy - bcy * cdx) / d2
                ring[0, t], ring[1, t], ring[2, t], ring[3, t], ring[4, t], ring[5, t] = (
                    ax,
                    ay,
                    bx,
                    by,
                    dx,
                    dy,
                )
                ring[6, t], ring[7, t], ring[8, t], ring[9, t] = bcx, bcy, cdx, cdy
                ring[10, t], ring[11, t], ring[12, t], ring[13, t] = l_bc, l_cd, d2, r2
                ring[14, t] = limit[q]
            st = scale[v] * shortest
            thr = best + tol
            for j in range(8):
                lo = 0.0
                for t in range(cnt):
                    ax, ay, bx, by, dx, dy = (
                        ring[0, t],
                        ring[1, t],
                        ring[2, t],
                        ring[3, t],
                        ring[4, t],
                        ring[5, t],
                    )
                    atx, aty = ax + st * dirs[j, 0], ay + st * dirs[j, 1]
                    dax, day, abx, aby = atx - dx, aty - dy, bx - atx, by - aty
                    l_da, l_ab = math.sqrt(dax * dax + day * day), math.sqrt(abx * abx + aby * aby)
                    l_bc, l_cd = ring[10, t], ring[11, t]
                    ok = _min(l_da, l_ab) >= floor[v]
                    if ok and has_limit:
                        ok = _max(_max(l_da, l_ab), _max(l_bc, l_cd)) <= ring[14, t]
                    x = -np.inf
                    if ok:  # else its value counts for nothing: a node moves only if all its trials are ok
                        # scaled_jacobian_of: corners a, b, c, d between sides da, ab, bc, cd.
                        bcx, bcy, cdx, cdy, d2 = ring[6, t], ring[7, t], ring[8, t], ring[9, t], ring[12, t]
                        d0, d1, d3 = l_da * l_ab, l_ab * l_bc, l_cd * l_da
                        r = _min(
                            _min(
                                _min((dax * aby - day * abx) / d0, (abx * bcy - aby * bcx) / d1), ring[13, t]
                            ),
                            (cdx * day - cdy * dax) / d3,
                        )
                        x = -1.0 if (d0 == 0 or d1 == 0 or d2 == 0 or d3 == 0) else r
                        val[j, t] = x
                    lo = x if t == 0 else _min(lo, x)
                    if tame and lo <= thr:
                        break
                low[j] = lo
            kb = _argmax(low)
            mv = low[kb] > best + tol
            k_best[i], moved[i], step[i] = kb, mv, st
            sc = _min(scale[v] * grow, 0.4) if mv else scale[v] * 0.5
            scale[v] = sc
            sc_max = _max(sc_max, sc)
            any_moved = any_moved or mv
            for t in range(cnt):
                slot_quad[ns + t] = order[s0 + t] // 4
                slot_val[ns + t] = val[kb, t]
            ns += cnt
        slot_start[nk] = ns
        # The moves, then the moved quads' values: their trial values if one moved node
        # each (the independent set), else computed again (tied priorities).
        nt = 0
        for i in range(nk):
            if moved[i]:
                v = kept[i]
                p[v, 0] += step[i] * dirs[k_best[i], 0]
                p[v, 1] += step[i] * dirs[k_best[i], 1]
                for h in range(slot_start[i], slot_start[i + 1]):
                    stamp[slot_quad[h]] = h
                    nt += 1
        alone = True
        for i in range(nk):
            if moved[i]:
                for h in range(slot_start[i], slot_start[i + 1]):
                    alone = alone and stamp[slot_quad[h]] == h
        fresh = False
        for i in range(nk):
            if moved[i]:
                for h in range(slot_start[i], slot_start[i + 1]):
                    q = slot_quad[h]
                    sj[q] = slot_val[h] if alone else _sj_of(p, quads, q)
        for i in range(nk):
            if moved[i]:
                for h in range(slot_start[i], slot_start[i + 1]):
                    q = slot_quad[h]
                    if sj[q] < below and not in_cand[q]:
                        in_cand[q] = True
                        fresh = True
        if fresh:  # np.flatnonzero(in_cand)
            nc = 0
            for q in range(m):
                if in_cand[q]:
                    cand[nc] = q
                    nc += 1
        idle = 0 if any_moved else idle + 1
        if idle >= 3 or sc_max < min_step:
            break
    return p
