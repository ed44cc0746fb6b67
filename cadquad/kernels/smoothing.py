"""Smoothing that never inverts: move nodes to improve the quads, reject what hurts.

Arrays in, arrays out: :func:`smooth` and :func:`improve_worst` take points and quads
(and which nodes may move), never a mesh value; :meth:`cadquad.QuadMesh.smoothed` and
the pieces mesher call them.

Each sweep proposes new positions for every free node at once (Jacobi). A quad
may get worse, but not below the mesh's worst scaled Jacobian before the sweep;
the nodes of any quad that would are put back, and the check repeats until none
would. A quad whose nodes all stayed is unchanged, so no quad ever inverts and the
mesh's worst scaled Jacobian never decreases. Sweeps stop when the mean scaled
Jacobian gains less than ``tol / 10`` or no node moves more than ``tol`` mean
edge lengths.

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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base import progress as _progress
from cadquad._base.tolerance import TOL
from cadquad.errors import ParameterError
from cadquad.kernels import topology
from cadquad.kernels.geometry import (
    edge_lengths,
    scaled_jacobian,
    scaled_jacobian_of,
)
from cadquad.kernels.rows import row_any, row_max, row_min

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

    def __str__(self) -> str:
        return (
            f"{self.method} smoothing, {self.sweeps} sweeps, {self.moved} nodes moved: scaled Jacobian "
            f"min {self.min_sj_before:.4f} -> {self.min_sj_after:.4f}, mean {self.mean_sj_before:.4f} -> "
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
        self.ring = np.ascontiguousarray(q[:, _RING].T)  # (6, M): see _judge_ring
        # Each node's quads as one row (padded with len(q), past the last quad), for the
        # back-off's many small look-ups: one gather instead of expanding CSR ranges. Not
        # when a node of very many quads would make the table large (a fan's centre).
        width = int(self.counts.max(initial=0))
        self.quads_at = None
        if n * width <= 4 * q.size:
            col = np.arange(q.size) - np.repeat(self.starts, self.counts)
            self.quads_at = np.full((n, width), len(q), dtype=np.int64)
            self.quads_at[np.repeat(np.arange(n), self.counts), col] = self.quad_of_slot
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

    def quads_of(self, nodes: NDArray[np.int64]) -> NDArray[np.int64]:
        """The quads holding any of ``nodes`` (repeats allowed), once each, sorted."""
        if self.quads_at is None:
            return topology.distinct(self.quad_of_slot[_slots(nodes, self.counts, self.starts)[0]])
        at = topology.distinct(self.quads_at[nodes])
        return at[:-1] if len(at) and at[-1] == len(self.quads) else at

    def node_min(self, per_quad: NDArray[np.float64]) -> NDArray[np.float64]:
        """Minimum over each node's quads (inf for nodes without quads)."""
        vals = per_quad[self.quad_of_slot]
        out = np.full(len(self.starts), np.inf)
        idx = np.flatnonzero(self.has_quads)
        out[idx] = np.minimum.reduceat(vals, self.starts[idx])
        return out


def _propose(p: NDArray[np.float64], topo: _Topology, method: str) -> NDArray[np.float64]:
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
        x, y = p[:, 0][qt], p[:, 1][qt]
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


def _shortest_edge(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    return row_min(edge_lengths(xy))


def smooth(
    points: ArrayLike,
    quads: ArrayLike,
    *,
    sides: Sequence[ArrayLike] | None = None,
    method: str = DEFAULT_SMOOTHING,
    sweeps: int = 30,
    tol: float = 1e-4,
    max_edge: float | None = None,
) -> tuple[NDArray[np.float64], SmoothReport]:
    """Smooth the quads' nodes (see the module docstring); return the new (read-only)
    points and a report. Stop after ``sweeps`` sweeps or when the largest accepted move is
    below ``tol`` times the mean edge length. With ``max_edge``, no move makes an edge
    longer than that (or longer than it was).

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
    sj, len0, max0 = _judge_ring(p0[:, 0][ring], p0[:, 1][ring])
    before_min, before_mean = float(sj.min()), float(sj.mean())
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
    done = 0
    for done in range(1, sweeps + 1):  # noqa: B007  (the count is reported)
        _progress.report("smoothing", done, sweeps)
        target = _propose(p, topo, method)
        cand = np.where(topo.free[:, None], target, p)
        if topo.slide.any():
            s = topo.slide
            # Slide along the side, at most 30% of the smaller original gap to a side
            # neighbour away from where the node started (scaled Jacobians do not see
            # size, so this is what keeps boundary elements from collapsing).
            t = ((target[s] - p0[s]) * topo.dir[s]).sum(axis=1)
            t = np.clip(t, -slide_room, slide_room)
            # Place the node as A + u (B - A) from the side's own ends, so it stays on the
            # side to rounding, not drifting off it sweep by sweep.
            ab = topo.end_b[s] - topo.end_a[s]
            u = ((p0[s] - topo.end_a[s]) * ab).sum(axis=1) / (ab * ab).sum(axis=1) + t / np.hypot(*ab.T)
            cand[s] = topo.end_a[s] + u[:, None] * ab
        # A quad may get worse, but never below the mesh's current worst: otherwise
        # its moved nodes go back (and the check repeats, the set of kept nodes only
        # shrinking, so it ends; with every node back the mesh is the old one).
        floor = float(sj.min())
        moving = movable & row_any(cand != p)
        cand_x, cand_y = cand[:, 0], cand[:, 1]  # views: they see the put-backs below
        new_sj, new_len, new_max = _judge_ring(cand_x[ring], cand_y[ring])
        # Exactly, no slack: "never lowers" holds to the last bit; and no quad is let down
        # to a near-degenerate 1e-6 unless it already was that bad.
        limit = np.minimum(sj, max(floor, NEAR_DEGENERATE))
        # The whole mesh is tested once; after that only the quads around the nodes just
        # put back can change, so only those are tested again (a bad quad has all its
        # moved nodes put back, so it is among them). Each round costs what the wave of
        # put-back nodes touches, not the mesh: at 300k quads there are hundreds of rounds.
        bounds[0] = limit
        bad = np.flatnonzero(_too_bad(new_sj, new_len, new_max, bounds))
        while len(bad):
            back = quads[bad].ravel()  # a node twice is put back once: no need to sort
            back = back[moving[back]]
            if not len(back):  # cannot happen: a worse quad has a moved node
                cand, new_sj = p.copy(), sj
                break
            cand[back] = p[back]
            moving[back] = False
            touched = topo.quads_of(back)
            at = np.take(ring, touched, axis=1)  # C order (ring[:, touched] is not: slower sums)
            sj_t, short_t, long_t = _judge_ring(cand_x[at], cand_y[at])
            new_sj[touched] = sj_t  # (the lengths are only ever tested here)
            bad = touched[_too_bad(sj_t, short_t, long_t, bounds[:, touched])]
        step = float(np.max(np.hypot(*(cand - p).T))) if len(p) else 0.0
        gain = float(new_sj.mean() - sj.mean())
        p, sj = cand, new_sj
        if step < tol * h or gain < tol * 0.1:
            break
    # Last guard: corner cross products about each quad's own node (the accurate ones)
    # must stay positive wherever they were; otherwise keep the mesh as it was.
    if np.any(_convex(p0[quads]) & ~_convex(p[quads])):
        p, sj = p0, scaled_jacobian(p0[quads])
    moved = int(np.count_nonzero(row_any(p != p0)))
    p.flags.writeable = False
    report = SmoothReport(method, done, before_min, float(sj.min()), before_mean, float(sj.mean()), moved)
    return p, report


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
    Vectorized over the nodes of a round; the loop is over rounds.
    """
    p = np.array(points, dtype=np.float64)
    sj = scaled_jacobian(p[quads])
    region = sj < below
    if not region.any():
        return p
    n = len(p)
    for _ in range(WORST_RINGS):
        near = np.zeros(n, dtype=bool)
        near[quads[region].ravel()] = True
        region = row_any(near[quads])
    rq = np.flatnonzero(region)
    nodes, local = np.unique(quads[rq], return_inverse=True)
    local = local.reshape(-1, 4)
    inside = (
        np.bincount(local.ravel(), minlength=len(nodes)) == np.bincount(quads.ravel(), minlength=n)[nodes]
    )
    p[nodes] = _improve_region(
        p[nodes],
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
    order, counts, starts = topology.incidence(quads, n)
    quad_of_slot = order // 4
    # Each slot's quad from the slot's corner on: a (moves), b, c (opposite), d.
    ring_of_slot = quads[quad_of_slot[:, None], (order % 4)[:, None] + np.arange(4)[None] & 3]
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    dir_x, dir_y = dirs[:, 0, None], dirs[:, 1, None]  # (8, 1): once, not per round
    scale = np.full(n, 0.2)
    rng = np.random.default_rng(0)
    # No side may end shorter than a quarter of the node's shortest side at the start
    # (against the current one, sides could shrink a little every round, to nothing).
    floor = np.full(n, np.inf)
    np.minimum.at(floor, quads, _shortest_edge(p[quads])[:, None])
    floor *= 0.25
    # Only quads below `below` can be bad: the rounds look at those alone (sorted, so
    # each group's are contiguous), adding any that a move brings below.
    cand = np.flatnonzero(sj < below)
    in_cand = sj < below  # cand as a mask, for adding quads in order at no sort
    pri = np.full(n, -1.0)
    mark = np.zeros(n, dtype=bool)
    idle = 0
    # Each quad's group as 0, 1, ... (one group: no per-group minimum to take).
    gid = np.zeros(len(quads), dtype=np.int64) if group is None else np.unique(group, return_inverse=True)[1]
    n_groups = int(gid.max(initial=0)) + 1
    # The longest side allowed, once (max_edge: a number, or one per quad).
    limit = per_quad = None
    if max_edge is not None:
        limit = max_edge * (1 + TOL.exact)
        per_quad = None if np.ndim(max_edge) == 0 else limit
    stamp = np.empty(len(quads), dtype=np.int64)  # scratch: which moved slot wrote a quad
    for _ in range(rounds):
        low_c = sj[cand]
        drop = low_c >= below
        if drop.any():
            in_cand[cand[drop]] = False
            cand, low_c = cand[~drop], low_c[~drop]
        if not len(cand):
            break
        # The worst first: quads within a band above the current minimum (each group's).
        if n_groups == 1:
            worst = low_c.min()
        else:  # a scatter of minima: fewer calls than finding runs, and any order works
            g = gid[cand]
            group_worst = np.full(n_groups, np.inf)
            np.minimum.at(group_worst, g, low_c)
            worst = group_worst[g]
        bad = cand[low_c < worst + WORST_BAND]
        mark[quads[bad]] = True
        nodes = np.flatnonzero(mark)  # the bad quads' nodes, once each (sorted)
        mark[nodes] = False
        nodes = nodes[free[nodes]]
        if not len(nodes):
            break
        # Independent set: a node goes if its random priority beats every other
        # candidate's in each of its quads (slots are grouped by node: reduceat).
        slot, owner, grp = _slots(nodes, counts, starts)
        sq = quad_of_slot[slot]
        draw = rng.random(len(nodes))
        pri[nodes] = draw
        beats = draw[owner] >= row_max(pri[quads[sq]])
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
        ring = p[ring_of_slot[slot].T]  # (4, S, 2): a, b, c, d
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
            sj[touched] = scaled_jacobian(p[quads[touched]])
        fresh = touched[(sj[touched] < below) & ~in_cand[touched]]
        if len(fresh):
            in_cand[fresh] = True
            cand = np.flatnonzero(in_cand)
        idle = 0 if moved.any() else idle + 1
        if idle >= 3 or float(sc.max(initial=0.0)) < WORST_MIN_STEP:
            break
    return p


def _slots(
    nodes: NDArray[np.int64], counts: NDArray[np.int64], starts: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The CSR slots of ``nodes`` (each node's quads, contiguous), the node each slot
    belongs to (as an index into ``nodes``), and where each node's slots start."""
    cnt = counts[nodes]
    group = np.cumsum(cnt) - cnt
    slot = np.repeat(starts[nodes], cnt) + (np.arange(int(cnt.sum())) - np.repeat(group, cnt))
    return slot, np.repeat(np.arange(len(nodes)), cnt), group
