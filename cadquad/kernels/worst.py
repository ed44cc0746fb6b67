"""The worst-quad search: move free nodes of the worst quads until none improves.

Arrays in, arrays out (see :func:`improve_worst`); the pieces mesher and the clean-up
call it, after :func:`cadquad.kernels.smoothing.smooth` or instead of it.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels import compiled, topology
from cadquad.kernels.geometry import edge_lengths, scaled_jacobian, scaled_jacobian_of
from cadquad.kernels.rows import gather, row_any, row_min

__all__ = ["improve_worst", "WORST_BAND", "WORST_RINGS", "WORST_GROW", "WORST_MIN_STEP"]


#: :func:`improve_worst` works each round on the quads within this much of the worst.
WORST_BAND = 0.15

#: :func:`improve_worst` works on the quads within this many rings of the bad ones.
WORST_RINGS = 3

#: A node whose move helped tries a step this much longer next round (up to 0.4 of
#: its shortest edge); one whose moves did not, half as long.
WORST_GROW = 1.5

#: :func:`improve_worst` stops when every node's step is below this fraction of its
#: shortest edge.
WORST_MIN_STEP = 1e-3


def improve_worst(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    free: NDArray[np.bool_],
    *,
    below: float = 0.75,
    rounds: int = 150,
    max_edge: float | None = None,
    group: NDArray[np.int64] | None = None,
) -> NDArray[np.float64]:
    """Raise the worst scaled Jacobians by moving free nodes of quads below ``below``.

    Each round takes the free nodes of the bad quads, keeps an independent set of them
    (no two in one quad, so their moves do not interact), tries eight moves of each (a
    step of a fifth of its shortest edge, longer after a move that helped, shorter
    when nothing helps), and keeps the
    move that most raises the smallest scaled Jacobian of the node's quads. A move is
    kept only if it raises that minimum, so no quad drops below the worst it helped,
    and never if it makes an edge longer than ``max_edge`` (or shorter than a quarter
    of the node's shortest edge at the start).

    Only the quads within :data:`WORST_RINGS` rings of those below ``below`` take part
    (a node that is also in a quad outside them stays), so the rounds cost what the bad
    region holds, not the whole mesh. ``group`` (one label per quad, in any order:
    say the face each quad belongs to) makes "the worst" each group's own, so one call
    serves many faces at once.
    Vectorized over the nodes of a round, the loop over rounds; or the rounds compiled
    (:mod:`cadquad.kernels._worst_nb`, the same bits), as :mod:`cadquad.kernels.compiled` picks.
    """
    p = np.array(points, dtype=np.float64)
    sj = scaled_jacobian(gather(p, quads))
    region = sj < below
    if not region.any():
        return p
    n = len(p)
    for _ in range(WORST_RINGS):
        near = np.zeros(n, dtype=bool)
        near[gather(quads, np.flatnonzero(region)).ravel()] = True
        region = row_any(near[quads])
    rq = np.flatnonzero(region)
    nodes, local = np.unique(gather(quads, rq), return_inverse=True)
    local = local.reshape(-1, 4)
    inside = (
        np.bincount(local.ravel(), minlength=len(nodes)) == np.bincount(quads.ravel(), minlength=n)[nodes]
    )
    p[nodes] = _improve_region(
        gather(p, nodes),
        local,
        free[nodes] & inside,
        sj[rq],
        below,
        rounds,
        max_edge if np.ndim(max_edge) == 0 else np.asarray(max_edge)[rq],  # per quad: a graded size
        None if group is None else group[rq],
    )
    return p


def _improve_region(
    p: NDArray[np.float64],
    quads: NDArray[np.int64],
    free: NDArray[np.bool_],
    sj: NDArray[np.float64],
    below: float,
    rounds: int,
    max_edge: float | None,
    group: NDArray[np.int64] | None,
) -> NDArray[np.float64]:
    """:func:`improve_worst`'s rounds on one region (``sj``: its quads' values)."""
    n = len(p)
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    rng = np.random.default_rng(0)
    # Each quad's group as 0, 1, ... (one group: no per-group minimum to take).
    gid = np.zeros(len(quads), dtype=np.int64) if group is None else np.unique(group, return_inverse=True)[1]
    n_groups = int(gid.max(initial=0)) + 1
    # The longest side allowed, once (max_edge: a number, or one per quad).
    limit = per_quad = None
    if max_edge is not None:
        limit = max_edge * (1 + TOL.exact)
        per_quad = None if np.ndim(max_edge) == 0 else limit
    kern = compiled.worst_kernels()
    if kern is not None:  # the same rounds compiled (cadquad.kernels._worst_nb): the same bits
        caps = np.empty(len(quads))
        caps[:] = np.inf if limit is None else limit
        consts = (WORST_BAND, WORST_GROW, WORST_MIN_STEP, TOL.jacobian)
        return kern.search(
            p,
            quads,
            free,
            sj,
            float(below),
            int(rounds),
            limit is not None,
            caps,
            gid,
            n_groups,
            rng,
            dirs,
            *consts,
        )
    cpu = time.process_time()  # counted towards loading the compiled kernels (compiled.LOAD_CPU)
    order, counts, starts = topology.incidence(quads, n)
    floor = _side_floor(p, quads, order, counts, starts)
    quad_of_slot = order // 4
    # Each slot's quad from the slot's corner on: a (moves), b, c (opposite), d.
    ring_of_slot = quads[quad_of_slot[:, None], (order % 4)[:, None] + np.arange(4)[None] & 3]
    # The same as rows: ring[k] the k-th corner of every slot's quad (contiguous rows to take
    # from), and the other three nodes of each for the independent set.
    ring_rows = np.ascontiguousarray(ring_of_slot.T)
    others = ring_rows[1:]
    dir_x, dir_y = dirs[:, 0, None], dirs[:, 1, None]  # (8, 1): once, not per round
    scale = np.full(n, 0.2)
    # Only quads below `below` can be bad: the rounds look at those alone (sorted, so
    # each group's are contiguous), adding any that a move brings below.
    cand = np.flatnonzero(sj < below)
    in_cand = sj < below  # cand as a mask, for adding quads in order at no sort
    pri = np.full(n, -1.0)
    mark = np.zeros(n, dtype=bool)
    idle = 0
    stamp = np.empty(len(quads), dtype=np.int64)  # scratch: which moved slot wrote a quad
    # Groups numbered in quad order (improve_faces' faces): cand, sorted, is then one run
    # per group, found again only when cand changes; else a scatter of minima.
    runs_of_groups = n_groups > 1 and bool((gid[1:] >= gid[:-1]).all())
    runs = None  # (first, length) of cand's runs while cand stays the same
    for _ in range(rounds):
        low_c = sj[cand]
        drop = low_c >= below
        if drop.any():
            in_cand[cand[drop]] = False
            cand, low_c = cand[~drop], low_c[~drop]
            runs = None
        if not len(cand):
            break
        # The worst first: quads within a band above the current minimum (each group's).
        if n_groups == 1:
            worst = low_c.min()
        elif runs_of_groups:  # each group's minimum over its run (exact: the same values)
            if runs is None:
                g = gid[cand]
                first = np.flatnonzero(np.concatenate(([True], g[1:] != g[:-1])))
                runs = (first, np.diff(np.append(first, len(g))))
            worst = np.repeat(np.minimum.reduceat(low_c, runs[0]), runs[1])
        else:  # a scatter of minima: any order works
            g = gid[cand]
            group_worst = np.full(n_groups, np.inf)
            np.minimum.at(group_worst, g, low_c)
            worst = group_worst[g]
        bad = cand[low_c < worst + WORST_BAND]
        mark[gather(quads, bad)] = True
        nodes = np.flatnonzero(mark)  # the bad quads' nodes, once each (sorted)
        mark[nodes] = False
        nodes = nodes[free[nodes]]
        if not len(nodes):
            break
        # Independent set: a node goes if its random priority beats every other
        # candidate's in each of its quads (slots are grouped by node: reduceat).
        # (Its own priority is one of its quad's: against the other three alone, the same.)
        slot, owner, grp = topology.incidence_slots(nodes, counts, starts)
        draw = rng.random(len(nodes))
        pri[nodes] = draw
        o = pri[np.take(others, slot, axis=1)]  # (3, S)
        beats = draw[owner] >= np.maximum(np.maximum(o[0], o[1]), o[2])
        keep = np.logical_and.reduceat(beats, grp)
        pri[nodes] = -1.0
        nodes = nodes[keep]
        # The kept nodes' slots: a subset of the ones above, in the same order.
        held = keep[owner]
        slot, owner = slot[held], (np.cumsum(keep) - 1)[owner[held]]
        cnt = counts[nodes]
        grp = np.cumsum(cnt) - cnt
        sq = quad_of_slot[slot]
        # x and y apart (contiguous arrays, no (..., 2) strides): norm2's and cross2's
        # arithmetic written out, so the same bits.
        ring = gather(p, np.take(ring_rows, slot, axis=1))  # (4, S, 2): a, b, c, d
        (ax, bx, cx, dx), (ay, by, cy, dy) = ring[..., 0], ring[..., 1]
        bcx, bcy, cdx, cdy = cx - bx, cy - by, dx - cx, dy - cy
        ux, uy, vx, vy = bx - ax, by - ay, ax - dx, ay - dy
        l_bc, l_cd = np.sqrt(bcx * bcx + bcy * bcy), np.sqrt(cdx * cdx + cdy * cdy)
        l_ab0, l_da0 = np.sqrt(ux * ux + uy * uy), np.sqrt(vx * vx + vy * vy)
        shortest = np.minimum.reduceat(np.minimum(np.minimum(l_ab0, l_da0), np.minimum(l_bc, l_cd)), grp)
        best = np.minimum.reduceat(sj[sq], grp)
        sc = scale[nodes]
        step = sc * shortest
        # The eight trial positions of a at once, (8, S); only the three corners next
        # to a and its two sides change (the scaled Jacobian, corner by corner).
        st = step[owner]
        atx, aty = ax + st * dir_x, ay + st * dir_y
        dax, day, abx, aby = atx - dx, aty - dy, bx - atx, by - aty
        l_da, l_ab = np.sqrt(dax * dax + day * day), np.sqrt(abx * abx + aby * aby)
        # The trial quads' scaled Jacobians, corners a, b, c, d between edges da, ab, bc, cd.
        val = scaled_jacobian_of(
            [dax * aby - day * abx, abx * bcy - aby * bcx, bcx * cdy - bcy * cdx, cdx * day - cdy * dax],
            [l_ab, l_bc, l_cd, l_da],
        )  # (8, S)
        ok_len = np.minimum(l_da, l_ab) >= floor[nodes][owner]
        if limit is not None:
            ok_len &= np.maximum(np.maximum(l_da, l_ab), np.maximum(l_bc, l_cd)) <= (
                limit if per_quad is None else per_quad[sq]
            )
        low = np.minimum.reduceat(np.where(ok_len, val, -np.inf), grp, axis=1)  # (8, nodes)
        k_best = low.argmax(axis=0)
        moved = low.max(axis=0) > best + TOL.jacobian  # the maximum is low[k_best]
        p[nodes[moved]] += step[moved, None] * dirs[k_best[moved]]
        # Nothing helped: try closer next time; a move helped: further.
        sc = np.where(moved, np.minimum(sc * WORST_GROW, 0.4), sc * 0.5)
        scale[nodes] = sc
        hit = np.flatnonzero(moved[owner])  # the slots of the nodes that moved
        touched = sq[hit]
        stamp[touched] = hit
        if (stamp[touched] == hit).all():
            # One moved node per quad (the independent set): a moved quad's new value
            # is its trial value, the same arithmetic as scaled_jacobian, so the same bits.
            sj[touched] = val[k_best[owner[hit]], hit]
        else:  # two in one quad (tied priorities): recompute
            sj[touched] = scaled_jacobian(gather(p, gather(quads, touched)))
        fresh = touched[(sj[touched] < below) & ~in_cand[touched]]
        if len(fresh):
            in_cand[fresh] = True
            cand = np.flatnonzero(in_cand)
            runs = None
        idle = 0 if moved.any() else idle + 1
        if idle >= 3 or float(sc.max(initial=0.0)) < WORST_MIN_STEP:
            break
    compiled.numpy_search_time(time.process_time() - cpu)
    return p


def _side_floor(
    p: NDArray[np.float64],
    quads: NDArray[np.int64],
    order: NDArray[np.int64],
    counts: NDArray[np.int64],
    starts: NDArray[np.int64],
) -> NDArray[np.float64]:
    """The shortest any side of each node may end: a quarter of its quads' shortest side at
    the start (against the current one, sides could shrink a little every round, to
    nothing); ``inf`` for a node in no quad. Reduced along the incidence (``order``, ``counts``,
    ``starts``: :func:`~cadquad.kernels.topology.incidence`), not by ``np.minimum.at`` over
    the 4 M corners (8 ms at 14k quads); a minimum is exact, so the same values."""
    floor = np.full(len(p), np.inf)
    used = np.flatnonzero(counts)
    if len(used):
        floor[used] = np.minimum.reduceat(row_min(edge_lengths(gather(p, quads)))[order // 4], starts[used])
    return floor * 0.25
