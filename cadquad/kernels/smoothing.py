"""Smoothing that never inverts: move nodes to improve the quads, reject what hurts.

Arrays in, arrays out: :func:`smooth` and :func:`improve_worst` (in
:mod:`cadquad.kernels.worst`) take points and quads
(and which nodes may move), never a mesh value; :meth:`cadquad.QuadMesh.smoothed` and
the pieces mesher call them.

Each sweep proposes new positions for every free node at once (Jacobi). A quad
may get worse, but not below the mesh's worst scaled Jacobian before the sweep;
the nodes of any quad that would are put back, and the check repeats until none
would. A quad whose nodes all stayed is unchanged, so no quad ever inverts and the
mesh's worst scaled Jacobian never decreases. Sweeps stop when the mean scaled
Jacobian gains less than ``tol / 10`` or no node moves more than ``tol`` mean
edge lengths.

With a size (``max_edge``), each node's move is first shortened so that none of its
edges, to where the neighbour stands now, grows past the size (:class:`_Reach`). A put-
back node then never stretches a neighbour's edge past the size, which otherwise set off
a wave of put-backs along every strip of edges near the size, one quad a round, again
every sweep (1049 rounds at 3k quads, 2479 at 300k), and froze those strips.

Free nodes: interior nodes, and boundary nodes on the inside of a straight side
(``sides``: the node chains of the polygon's sides, in order), which slide along it (at most 30% of the smaller original gap to a neighbour on
the side, so boundary elements keep their size); corners stay.

Proposals (``method``):

``"centroid"``
    the area-weighted mean of the centroids of the node's quads;
``"laplace"``
    the mean of the node's edge neighbours (the umbrella operator);
``"condition"``
    a step down the gradient of the sum of squared corner condition numbers
    ``((|L_k-1|^2 + |L_k|^2) / (2 a_k))^2`` (Knupp), whose barrier keeps corners
    away from zero area, scaled per node by its edge lengths.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base import progress as _progress
from cadquad._base.tolerance import TOL
from cadquad.errors import ParameterError
from cadquad.kernels import compiled, topology
from cadquad.kernels.geometry import (
    scaled_jacobian,
    scaled_jacobian_of,
)
from cadquad.kernels.rows import row_any
from cadquad.kernels.worst import improve_worst  # its own module; named here too, with the smoothing

__all__ = ["smooth", "improve_worst", "SmoothReport", "SMOOTHING_METHODS", "DEFAULT_SMOOTHING"]

SMOOTHING_METHODS = ("centroid", "laplace", "condition")
DEFAULT_SMOOTHING = "centroid"

#: No quad is let down to a scaled Jacobian below this unless it already was that bad.
NEAR_DEGENERATE = 1e-6

#: Each corner's next and previous one around a quad (gathers: np.roll's values, cheaper).
_NEXT_CORNER = np.array([1, 2, 3, 0])
_PREV_CORNER = np.array([3, 0, 1, 2])


@dataclass(frozen=True)
class SmoothReport:
    """What a smoothing run did."""

    method: str
    sweeps: int
    min_sj_before: float
    min_sj_after: float
    mean_sj_before: float
    mean_sj_after: float
    moved: int
    #: Which sweep ran, ``"numpy"`` or ``"numba"`` (:mod:`cadquad.kernels.compiled`): the same bits.
    kernel: str = "numpy"

    def __str__(self) -> str:
        return (
            f"{self.method} smoothing ({self.kernel}), {self.sweeps} sweeps, {self.moved} nodes moved: scaled "
            f"Jacobian min {self.min_sj_before:.4f} -> {self.min_sj_after:.4f}, mean {self.mean_sj_before:.4f} -> "
            f"{self.mean_sj_after:.4f}"
        )


class _Topology:
    """Node-quad incidence in CSR order, edges, and which nodes may move how."""

    def __init__(
        self, points: NDArray[np.float64], quads: NDArray[np.int64], sides: Sequence[ArrayLike] | None
    ) -> None:
        q = quads
        n = len(points)
        self.quads = q
        self.order, self.counts, self.starts = topology.incidence(q, n)
        self.has_quads = self.counts > 0
        self.quad_of_slot = self.order // 4
        self.corners = np.ascontiguousarray(q.T)  # (4, M): each corner's nodes, contiguous
        self.edges, edge_counts = topology.edge_table(q, n)
        boundary = np.zeros(n, dtype=bool)
        boundary[self.edges[edge_counts == 1].ravel()] = True
        self.free = ~boundary & self.has_quads
        # Sliding boundary nodes: inside one straight side, known from the point sets.
        self.slide = np.zeros(n, dtype=bool)
        self.dir = np.zeros((n, 2))
        self.end_a = np.zeros((n, 2))  # the side a sliding node is on, end to end
        self.end_b = np.zeros((n, 2))
        self.prev = np.arange(n)
        self.next = np.arange(n)
        if sides:
            seen = np.zeros(n, dtype=np.int64)
            for nodes in sides:
                seen[np.asarray(nodes)[1:-1]] += 1
            for nodes in sides:
                nodes = np.asarray(nodes)
                if len(nodes) < 3:
                    continue
                a, b = points[nodes[0]], points[nodes[-1]]
                inner = nodes[1:-1]
                ok = boundary[inner] & (seen[inner] == 1)
                inner_ok = inner[ok]
                self.slide[inner_ok] = True
                self.dir[inner_ok] = (b - a) / np.linalg.norm(b - a)
                self.end_a[inner_ok], self.end_b[inner_ok] = a, b
                self.prev[inner] = nodes[:-2]
                self.next[inner] = nodes[2:]
        self.sliding = np.flatnonzero(self.slide)

    @cached_property
    def ring(self) -> NDArray[np.int64]:
        """(6, M): each quad's corners as :data:`_RING`, for :func:`_judge_ring`."""
        return np.ascontiguousarray(self.quads[:, _RING].T)

    @cached_property
    def quads_at(self) -> NDArray[np.int64] | None:
        """Each node's quads as one row (padded with len(q), past the last quad), for the
        back-off's many small look-ups: one gather instead of expanding CSR ranges. Not
        when a node of very many quads would make the table large (a fan's centre). Only
        the numpy back-off asks for it."""
        n, q = len(self.counts), self.quads
        width = int(self.counts.max(initial=0))
        if n * width > 4 * q.size:
            return None
        col = np.arange(q.size) - np.repeat(self.starts, self.counts)
        out = np.full((n, width), len(q), dtype=np.int64)
        out[np.repeat(np.arange(n), self.counts), col] = self.quad_of_slot
        return out

    def quads_of(self, nodes: NDArray[np.int64]) -> NDArray[np.int64]:
        """The quads holding any of ``nodes`` (repeats allowed), once each, sorted."""
        if self.quads_at is None:
            return topology.distinct(
                self.quad_of_slot[topology.incidence_slots(nodes, self.counts, self.starts)[0]]
            )
        at = topology.distinct(self.quads_at[nodes])
        return at[:-1] if len(at) and at[-1] == len(self.quads) else at

    def node_min(self, per_quad: NDArray[np.float64]) -> NDArray[np.float64]:
        """Minimum over each node's quads (inf for nodes without quads)."""
        vals = per_quad[self.quad_of_slot]
        out = np.full(len(self.starts), np.inf)
        idx = np.flatnonzero(self.has_quads)
        out[idx] = np.minimum.reduceat(vals, self.starts[idx])
        return out


class _Reach:
    """Moves shortened to the size: node ``a``'s move ``d`` becomes ``s d`` with ``s`` the
    largest in [0, 1] for which ``|p_a + s d - p_b| <= cap`` holds for every edge ``ab``
    of its quads (each quad's own cap, a hair inside), ``p_b`` where ``b`` stands now.
    Every edge is then within the cap with either end moved alone, so the back-off's
    put-backs (one end back, the other moved) never stretch one past it; both ends moved
    is what the back-off still tests. A node slides along its side by the same fraction."""

    def __init__(self, topo: _Topology, quad_cap: NDArray[np.float64]) -> None:
        self.corners = topo.corners
        self.cap = quad_cap * (1 - 1e-9)  # a little inside, so that rounding does not tip the test
        self.free, self.slide = topo.free, topo.slide
        self.end_a, self.end_b = topo.end_a, topo.end_b
        self.at = np.empty(self.corners.shape)  # each quad's corners' moves, kept across the sweeps

    def shorten(
        self, p: NDArray[np.float64], cand: NDArray[np.float64], longest: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``cand`` (the proposals) with the moves shortened; ``longest``: each quad's
        longest edge at ``p``."""
        d = cand - p
        dx, dy = d[:, 0], d[:, 1]
        step = np.sqrt(dx * dx + dy * dy)
        # Only a quad whose longest edge and its nodes' longest move add up past the size
        # can have an edge stretched past it by one end's move.
        reach = np.maximum.reduce(np.take(step, self.corners, out=self.at, mode="clip"))
        risky = np.flatnonzero(longest + reach > self.cap)
        if not len(risky):
            return cand
        c = self.corners[:, risky]
        src = np.concatenate([c, c[_NEXT_CORNER]]).ravel()  # each side, from both ends
        dst = np.concatenate([c[_NEXT_CORNER], c]).ravel()
        cap2 = np.tile(self.cap[risky], 8) ** 2
        px, py = p[:, 0], p[:, 1]
        wx, wy = px[src] - px[dst], py[src] - py[dst]
        ax, ay = dx[src], dy[src]
        wd = wx * ax + wy * ay
        d2 = ax * ax + ay * ay
        # |w + s a|^2 <= cap^2 for s in [0, root] (w, where the edge is now, is within it).
        with np.errstate(divide="ignore", invalid="ignore"):
            root = (-wd + np.sqrt(np.maximum(wd * wd - d2 * (wx * wx + wy * wy - cap2), 0.0))) / d2
        root = np.where(d2 > 0, np.maximum(root, 0.0), np.inf)
        scale = np.ones(len(p))
        np.minimum.at(scale, src, root)
        short = np.flatnonzero(scale < 1)
        if not len(short):
            return cand
        out = cand.copy()
        sc = scale[short]
        free = self.free[short]
        f = short[free]
        out[f] = p[f] + sc[free, None] * d[f]
        sl = short[~free & self.slide[short]]
        if len(sl):  # along the side, from its ends: no drift off it
            ab = self.end_b[sl] - self.end_a[sl]
            norm = (ab * ab).sum(axis=1)
            u_p = ((p[sl] - self.end_a[sl]) * ab).sum(axis=1) / norm
            u_c = ((cand[sl] - self.end_a[sl]) * ab).sum(axis=1) / norm
            out[sl] = self.end_a[sl] + (u_p + sc[~free & self.slide[short]] * (u_c - u_p))[:, None] * ab
        return out


def _propose(
    p: NDArray[np.float64], topo: _Topology, method: str, judge: _Judge | None = None
) -> NDArray[np.float64]:
    q = topo.quads
    n = len(p)
    if method == "laplace":
        e = topo.edges
        s = np.zeros((n, 2))
        np.add.at(s, e[:, 0], p[e[:, 1]])
        np.add.at(s, e[:, 1], p[e[:, 0]])
        deg = np.bincount(e.ravel(), minlength=n)
        return s / np.maximum(deg, 1)[:, None]
    if method == "centroid":
        qt = topo.corners  # (4, M): gathers from the coordinates' columns, not rows of (N, 2)
        if judge is None:
            x, y = p[:, 0][qt], p[:, 1][qt]
        else:  # into the judge's buffers (free until it judges): no fresh (4, M) arrays
            x = np.take(p[:, 0], qt, out=judge.x[:4], mode="clip")
            y = np.take(p[:, 1], qt, out=judge.y[:4], mode="clip")
        cx = (x[0] + x[1] + x[2] + x[3]) / 4  # xy.mean(axis=1) to the bit, faster
        cy = (y[0] + y[1] + y[2] + y[3]) / 4
        area = np.abs(0.5 * ((x[2] - x[0]) * (y[3] - y[1]) - (y[2] - y[0]) * (x[3] - x[1])))
        wx, wy = area * cx, area * cy
        sx, sy, sw = np.zeros(n), np.zeros(n), np.zeros(n)
        for k in range(4):  # a loop over the four corners, not over quads
            sx += np.bincount(qt[k], weights=wx, minlength=n)
            sy += np.bincount(qt[k], weights=wy, minlength=n)
            sw += np.bincount(qt[k], weights=area, minlength=n)
        return np.column_stack([sx, sy]) / np.maximum(sw, TOL.divisor)[:, None]
    xy = p[q]
    # "condition": gradient of sum over corners of kappa^2, kappa = (|e1|^2 + |e2|^2) / (2 J).
    e1 = np.roll(xy, -1, axis=1) - xy  # corner -> next
    e2 = np.roll(xy, 1, axis=1) - xy  # corner -> previous
    j = e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]
    j = np.maximum(j, TOL.divisor)
    kap = (e1 * e1 + e2 * e2).sum(-1) / (2 * j)
    dj_de1 = np.stack([e2[..., 1], -e2[..., 0]], axis=-1)
    dj_de2 = np.stack([-e1[..., 1], e1[..., 0]], axis=-1)
    # d(kappa^2) = 2 kappa dkappa; dkappa/de = e / J - kappa dJ/de / J.
    g1 = (2 * kap / j)[..., None] * (e1 - kap[..., None] * dj_de1)
    g2 = (2 * kap / j)[..., None] * (e2 - kap[..., None] * dj_de2)
    grad = np.zeros((n, 2))
    nxt = np.roll(q, -1, axis=1)
    prv = np.roll(q, 1, axis=1)
    for arr, idx in ((g1, nxt), (g2, prv), (-(g1 + g2), q)):
        grad[:, 0] += np.bincount(idx.ravel(), weights=arr[..., 0].ravel(), minlength=n)
        grad[:, 1] += np.bincount(idx.ravel(), weights=arr[..., 1].ravel(), minlength=n)
    # Per-node step: a fraction of the local edge length squared over the gradient scale.
    ln = np.hypot(*(xy - np.roll(xy, -1, axis=1)).transpose(2, 0, 1))
    h2 = np.bincount(q.ravel(), weights=(ln * ln).ravel(), minlength=n) / np.maximum(
        np.bincount(q.ravel(), minlength=n), 1
    )
    step = (
        0.05
        * h2
        / np.maximum(
            np.bincount(q.ravel(), weights=np.repeat(kap.max(axis=1) ** 2, 4), minlength=n), TOL.divisor
        )
    )
    return p - step[:, None] * grad


def _judge(
    xy: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The scaled Jacobian, shortest and longest edge of quads ``xy`` (M, 4, 2): the values
    of :func:`scaled_jacobian` and :func:`edge_lengths` to the bit (the same operations
    on each corner), from one set of edges (see :func:`_judge_ring`)."""
    return _judge_ring(np.ascontiguousarray(xy[:, _RING, 0].T), np.ascontiguousarray(xy[:, _RING, 1].T))


#: A quad's corners as a ring from its last: edge ``j`` of the ring, from ring node ``j``
#: to ``j + 1``, is the quad's edge ``j - 1`` (``L_3, L_0, .., L_3``), so each corner's two
#: edges are two slices, no gathers.
_RING = np.array([3, 0, 1, 2, 3, 0])


def _judge_ring(
    x: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_judge` of quads given as the coordinates of their :data:`_RING` of corners,
    (6, M) each, corner first and contiguous: each step is one call over the four corners
    (the back-off loop calls this hundreds of times per sweep on a few dozen quads, where
    the number of calls is the cost)."""
    ex, ey = x[1:] - x[:-1], y[1:] - y[:-1]  # L_3, L_0, L_1, L_2, L_3
    ln = np.sqrt(ex * ex + ey * ey)
    alpha = ex[:-1] * ey[1:] - ey[:-1] * ex[1:]  # corner k between edges k - 1 and k
    lengths = ln[1:]
    sj = scaled_jacobian_of(alpha, lengths, corners_first=True)
    return sj, np.minimum.reduce(lengths), np.maximum.reduce(lengths)


class _Judge:
    """:func:`_judge_ring` of every quad at ``xs``'s points, in buffers kept across one
    :func:`smooth` call's sweeps: the same operations, the same bits. Each sweep judges every
    quad; its fresh (6, M) and (5, M) temporaries (100-150 KB at 3k quads, about 20 a sweep)
    cost page faults as the C allocator hands the heap's top back and takes it again: at 3k
    quads that was 0.35-0.45 ms of a 0.5-0.65 ms judge."""

    def __init__(self, ring: NDArray[np.int64]) -> None:
        m = ring.shape[1]
        self.ring = ring
        self.x, self.y = np.empty((6, m)), np.empty((6, m))
        self.ex, self.ey, self.ln, self.t5 = (np.empty((5, m)) for _ in range(4))
        self.alpha, self.t4 = np.empty((4, m)), np.empty((4, m))
        self.scratch = np.empty((2, 4, m))

    def __call__(
        self, xs: NDArray[np.float64], ys: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        # mode="clip": the gathers unbuffered (every index is in range), the same values.
        x = np.take(xs, self.ring, out=self.x, mode="clip")
        y = np.take(ys, self.ring, out=self.y, mode="clip")
        ex = np.subtract(x[1:], x[:-1], out=self.ex)
        ey = np.subtract(y[1:], y[:-1], out=self.ey)
        ln = np.add(np.multiply(ex, ex, out=self.ln), np.multiply(ey, ey, out=self.t5), out=self.ln)
        ln = np.sqrt(ln, out=ln)
        alpha = np.multiply(ex[:-1], ey[1:], out=self.alpha)
        alpha = np.subtract(alpha, np.multiply(ey[:-1], ex[1:], out=self.t4), out=alpha)
        lengths = ln[1:]
        sj = scaled_jacobian_of(alpha, lengths, corners_first=True, scratch=self.scratch)
        return sj, np.minimum.reduce(lengths), np.maximum.reduce(lengths)


def _convex(xy: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether every corner cross product of each quad ``xy`` (M, 4, 2), taken about its
    own first node, is positive: ``corner_cross(xy - xy[:, :1]).min(axis=1) > 0`` to the
    bit, corner by corner (no gathers of the whole (M, 4, 2) array)."""
    x = [xy[:, k, 0] - xy[:, 0, 0] for k in range(4)]
    y = [xy[:, k, 1] - xy[:, 0, 1] for k in range(4)]
    ex = [x[(k + 1) % 4] - x[k] for k in range(4)]
    ey = [y[(k + 1) % 4] - y[k] for k in range(4)]
    ok = None
    for k in range(4):  # a loop over the four corners
        pos = ex[k - 1] * ey[k] - ey[k - 1] * ex[k] > 0
        ok = pos if ok is None else ok & pos
    return ok


def _too_bad(
    sj: NDArray[np.float64],
    shortest: NDArray[np.float64],
    longest: NDArray[np.float64],
    bounds: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Which quads a sweep's move may not keep: worse than allowed (``bounds[0]``), or an
    edge shrunk below a quarter of its original length (``bounds[1]``; scaled Jacobians do
    not see size: this keeps quads from collapsing), or grown beyond the size asked for
    (``bounds[2]``, inf without one)."""
    return (sj < bounds[0]) | (shortest < bounds[1]) | (longest > bounds[2])


class _Slides:
    """What the numpy sweep's sliding holds fixed, per sliding node (in ``topo.sliding``'s
    order): where it started, its side's direction, ends and length, how far it may go, and
    where it started as a fraction of its side (``u0``): each sweep's own values, once."""

    def __init__(self, topo: _Topology, p0: NDArray[np.float64], room: NDArray[np.float64]) -> None:
        s = self.nodes = topo.sliding
        self.p0, self.dir, self.end_a = p0[s], topo.dir[s], topo.end_a[s]
        self.room, self.low = room, -room
        ab = self.ab = topo.end_b[s] - self.end_a
        self.u0 = ((self.p0 - self.end_a) * ab).sum(axis=1) / (ab * ab).sum(axis=1)
        self.span = np.hypot(*ab.T)


@dataclass(frozen=True)
class _Sweep:
    """What every sweep of one :func:`smooth` call holds fixed."""

    topo: _Topology
    p0: NDArray[np.float64]  # the points before smoothing
    reach: _Reach | None  # the moves' shortening to the size, if any
    movable: NDArray[np.bool_]
    bounds: NDArray[np.float64]  # (3, M), see _too_bad; row 0 is set by each sweep
    judge: _Judge | None  # every quad judged, in kept buffers (the numpy path)
    slides: _Slides  # the sliding's fixed values (its room also read by the compiled path)


def _settle(
    p: NDArray[np.float64],
    target: NDArray[np.float64],
    sj: NDArray[np.float64],
    longest: NDArray[np.float64],
    level: float,
    sw: _Sweep,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """One sweep after the proposals ``target``: the new points, their quads' scaled
    Jacobians and longest edges. ``level``: the mesh's worst before the sweep (or
    :data:`NEAR_DEGENERATE`), below which no quad may fall. The numpy path, the reference
    of the compiled one (:mod:`cadquad.kernels._sweep_nb`)."""
    topo, quads, ring, bounds = sw.topo, sw.topo.quads, sw.topo.ring, sw.bounds
    cand = np.where(topo.free[:, None], target, p)
    if len(sw.slides.nodes):
        sl = sw.slides
        # Slide along the side, at most 30% of the smaller original gap to a side
        # neighbour away from where the node started (scaled Jacobians do not see
        # size, so this is what keeps boundary elements from collapsing).
        t = ((target[sl.nodes] - sl.p0) * sl.dir).sum(axis=1)
        t = np.clip(t, sl.low, sl.room)
        # Place the node as A + u (B - A) from the side's own ends, so it stays on the
        # side to rounding, not drifting off it sweep by sweep.
        cand[sl.nodes] = sl.end_a + (sl.u0 + t / sl.span)[:, None] * sl.ab
    if sw.reach is not None:
        cand = sw.reach.shorten(p, cand, longest)
    # A quad may get worse, but never below the mesh's current worst: otherwise
    # its moved nodes go back (and the check repeats, the set of kept nodes only
    # shrinking, so it ends; with every node back the mesh is the old one).
    moving = sw.movable & row_any(cand != p)
    cand_x, cand_y = cand[:, 0], cand[:, 1]  # views: they see the put-backs below
    new_sj, new_len, new_max = sw.judge(cand_x, cand_y)  # type: ignore[misc]
    # Exactly, no slack: "never lowers" holds to the last bit; and no quad is let down
    # to a near-degenerate 1e-6 unless it already was that bad.
    # The whole mesh is tested once; after that only the quads around the nodes just
    # put back can change, so only those are tested again (a bad quad has all its
    # moved nodes put back, so it is among them). Each round costs what the wave of
    # put-back nodes touches, not the mesh: at 300k quads there are hundreds of rounds.
    np.minimum(sj, level, out=bounds[0])
    bad = np.flatnonzero(_too_bad(new_sj, new_len, new_max, bounds))
    while len(bad):
        back = quads[bad].ravel()  # a node twice is put back once: no need to sort
        back = back[moving[back]]
        if not len(back):  # cannot happen: a worse quad has a moved node
            return p.copy(), sj, longest
        cand[back] = p[back]
        moving[back] = False
        touched = topo.quads_of(back)
        at = np.take(ring, touched, axis=1)  # C order (ring[:, touched] is not: slower sums)
        sj_t, short_t, long_t = _judge_ring(cand_x[at], cand_y[at])
        new_sj[touched] = sj_t
        new_max[touched] = long_t
        bad = touched[_too_bad(sj_t, short_t, long_t, bounds[:, touched])]
    return cand, new_sj, new_max


def _settle_compiled(
    kern: ModuleType,
    p: NDArray[np.float64],
    method: str,
    sj: NDArray[np.float64],
    longest: NDArray[np.float64],
    level: float,
    sw: _Sweep,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_settle` of :func:`_propose`'s proposals, compiled (the same bits)."""
    topo, b = sw.topo, sw.bounds
    if method == "centroid":
        target = kern.propose_centroid(p, topo.corners, TOL.divisor)
    elif method == "laplace":
        target = kern.propose_laplace(p, topo.edges)
    else:
        target = kern.propose_condition(p, topo.corners, TOL.divisor)
    reach = sw.reach
    cand, new_sj, new_max, ok = kern.settle(
        p, target, sj, longest, topo.corners, topo.free, topo.slide, topo.sliding, sw.p0, topo.dir,
        topo.end_a, topo.end_b, sw.slides.room, sw.movable, reach is not None,
        b[2] if reach is None else reach.cap, b[1], b[2], level, topo.starts, topo.counts, topo.quad_of_slot,
    )  # fmt: skip
    return (cand, new_sj, new_max) if ok else (p.copy(), sj, longest)


def smooth(
    points: ArrayLike,
    quads: ArrayLike,
    *,
    sides: Sequence[ArrayLike] | None = None,
    method: str = DEFAULT_SMOOTHING,
    sweeps: int = 30,
    tol: float = 1e-4,
    max_edge: float | None = None,
    shorten: bool = True,
) -> tuple[NDArray[np.float64], SmoothReport]:
    """Smooth the quads' nodes (see the module docstring); return the new (read-only)
    points and a report. Stop after ``sweeps`` sweeps or when the largest accepted move is
    below ``tol`` times the mean edge length. With ``max_edge``, no move makes an edge
    longer than that (or longer than it was); ``shorten`` (with ``max_edge``) first cuts each
    move to the size (:class:`_Reach`), else the back-off alone holds the size.

    Parameters
    ----------
    points : (N, 2) float64
    quads : (M, 4) int64
        Counter-clockwise.
    sides : sequence of (k,) int64, optional
        The nodes of each straight side of the domain, in order: their inner nodes slide
        along the side. Without, every boundary node stays.

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1.6, 1.4], [2, 1], [0, 2], [1, 2], [2, 2]])
    >>> q = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])
    >>> s, report = smooth(p, q)
    >>> s[4].round(6).tolist(), report.min_sj_after > report.min_sj_before
    ([1.0, 1.0], True)
    """
    if method not in SMOOTHING_METHODS:
        raise ParameterError(
            f"unknown smoothing method {method!r}; choose one of: {', '.join(SMOOTHING_METHODS)}"
        )
    p = np.array(points, dtype=np.float64)
    quads = np.asarray(quads, dtype=np.int64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError("smoothing works on 2-D meshes (points of shape (N, 2))")
    topo = _Topology(p, quads, sides)
    p0 = p.copy()
    ring = topo.ring
    kern = compiled.sweep_kernels(len(quads))
    judge = _Judge(ring) if kern is None else None
    if judge is not None:
        sj, len0, max0 = judge(p0[:, 0], p0[:, 1])
    else:
        sj, len0, max0 = kern.judge(p0[:, 0].copy(), p0[:, 1].copy(), topo.corners)
    mean = sj.mean()  # each sweep's mean, kept for the next one's gain
    before_min, before_mean = float(sj.min()), float(mean)
    e = topo.edges
    h = float(np.mean(np.hypot(*(p[e[:, 0]] - p[e[:, 1]]).T))) if len(e) else 1.0
    movable = topo.free | topo.slide
    # What a moved quad is held to (see _too_bad): row 0, its limit, is set each sweep.
    bounds = np.empty((3, len(quads)))
    bounds[1] = 0.25 * len0
    bounds[2] = np.inf if max_edge is None else np.maximum(max0, max_edge)
    s_idx = topo.slide
    gap_prev = np.hypot(*(p0[topo.prev[s_idx]] - p0[s_idx]).T)
    gap_next = np.hypot(*(p0[topo.next[s_idx]] - p0[s_idx]).T)
    slide_room = 0.3 * np.minimum(gap_prev, gap_next)
    reach = None if max_edge is None or not shorten else _Reach(topo, bounds[2])
    longest = max0.copy()  # each quad's longest edge where its nodes are now
    sweep = _Sweep(topo, p0, reach, movable, bounds, judge, _Slides(topo, p0, slide_room))
    done = 0
    cpu = time.process_time()  # the numpy sweeps' CPU counts towards loading the compiled ones
    for done in range(1, sweeps + 1):  # noqa: B007  (the count is reported)
        _progress.report("smoothing", done, sweeps)
        # A quad may get worse, but never below the mesh's current worst (see _settle).
        level = max(float(sj.min()), NEAR_DEGENERATE)
        if kern is None:
            cand, new_sj, new_max = _settle(p, _propose(p, topo, method, judge), sj, longest, level, sweep)
            step = float(np.max(np.hypot(*(cand - p).T))) if len(p) else 0.0
        else:
            cand, new_sj, new_max = _settle_compiled(kern, p, method, sj, longest, level, sweep)
            step = kern.largest_move(cand, p)
        new_mean = new_sj.mean()
        gain = float(new_mean - mean)
        p, sj, longest, mean = cand, new_sj, new_max, new_mean
        if step < tol * h or gain < tol * 0.1:
            break
    if kern is None:
        compiled.numpy_sweep_time(time.process_time() - cpu)
    # Last guard: corner cross products about each quad's own node (the accurate ones)
    # must stay positive wherever they were; otherwise keep the mesh as it was.
    turned = (
        np.any(_convex(p0[quads]) & ~_convex(p[quads])) if kern is None else kern.turned(p0, p, topo.corners)
    )
    if turned:
        p, sj = p0, scaled_jacobian(p0[quads])
    moved = int(np.count_nonzero(row_any(p != p0)))
    p.flags.writeable = False
    report = SmoothReport(
        method, done, before_min, float(sj.min()), before_mean, float(sj.mean()), moved,
        "numpy" if kern is None else "numba",
    )  # fmt: skip
    return p, report
