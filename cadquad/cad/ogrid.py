"""O-grid CAD faces: a mappable face with one smooth hole, cut into four mapped patches.

A planar face is an *O-grid face* when its outer loop is mappable (four corners, as
:func:`cadquad.cad.intervals.face_sides` finds them) and it has exactly one inner loop
that is a smooth closed curve (a circle, an ellipse, a slot of arcs and tangent lines:
no vertex turning more than :data:`MAX_HOLE_TURN_DEG`), touching the outer loop nowhere.
:func:`detect` cuts it from each corner ``P_i`` straight to a point ``Q_i`` on the hole:
where the ray from the hole's centroid through the corner leaves it, unless another hole
point makes the cut's least angle with the loops larger by more than 5 degrees (put on a
hole vertex within :data:`SNAP` of a quarter of the hole's perimeter). Patch ``i`` is
bounded by outer side ``i``, cut ``i + 1``, the hole's arc from ``Q_i`` to ``Q_{i+1}``
and cut ``i``. Refused, with why: a cut crossing a loop, cut ends out of the corners'
order, one cut more than :data:`MAX_CUT_RATIO` times another (an off-centre hole), a hole
edge to be divided at a cut's end that bounds another meshed face too (its nodes must
stay the uniform division that face has).

In the part-wide interval program (:mod:`cadquad.cad.intervals`) each patch is one more
four-sided face: outer side ``i`` against the arc, one cut variable against itself (so
all four cuts are equal), the cut covering the longest cut and the farthest an outer
side is from its arc over ``2 size``, and as many pieces as it takes to grow by at most
:data:`GROWTH` from the hole's spacing to the outer sides' (:func:`graded_need`, on the
least counts). The hole is divided at its vertices and the cut
ends into *segments*, each one variable (an edge with no cut end inside is its own
variable; the pieces of an edge with cut ends inside are new ones, their sum that edge's
count), each arc's count spread over its pieces of edges in proportion to their length
(:meth:`OGrid.counted`), each piece divided evenly in arc length. The arcs may be
divided up to :data:`MAX_HOLE_REFINEMENT` times as finely as their own rules ask (finer
near the hole is what an O-grid is for), not more. With the counts known,
:func:`cadquad.cad.ogrid_mesh.check` meshes the patches on the nodes the edges will have
(the cuts graded from the hole, :func:`graded`: the first ring about as deep as the
hole's spacing; each :func:`cadquad.schemes.pieces.submap.submap_face`'s transfinite
grid, the cuts' and patches' nodes then smoothed; taken when every quad is strictly
convex, no edge is longer than ``size`` and the worst scaled Jacobian is at least
:data:`MIN_SCALED_JACOBIAN`), so a face refused is solved out of the program again;
:func:`cadquad.cad.ogrid_mesh.mesh_face` makes the same grid
on the face's own nodes.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.cad.topology import CadEdge, Topology
from cadquad.cad.turns import STRAIGHT_DEG, end_tangents, least_count

__all__ = [
    "OGrid",
    "detect",
    "too_fine",
    "graded",
    "graded_need",
    "GROWTH",
    "MAX_HOLE_TURN_DEG",
    "MAX_CUT_RATIO",
    "MAX_HOLE_REFINEMENT",
    "SNAP",
    "MIN_SCALED_JACOBIAN",
]

#: The hole's loop turns by at most this at any vertex (a smooth curve).
MAX_HOLE_TURN_DEG = STRAIGHT_DEG

#: The longest cut is at most this many times the shortest: all four are divided alike, so
#: an off-centre hole would give rows twice as long on one side as on the other.
MAX_CUT_RATIO = 2.0

#: A hole arc's count is at most this many times what its own size, turn and chord rules ask.
MAX_HOLE_REFINEMENT = 4.0

#: The patches' worst quad has at least this scaled Jacobian. Their worst is the sine of the
#: cuts' least angle with the loops (45 degrees on a square plate: 0.707), the pieces' worst
#: on the same faces 0.69-0.76 (``benchmarks/cad_ogrid.py``): an O-grid within about 0.05
#: of that is taken for its rows round the hole and no irregular node, a more skewed one
#: (a 12 x 8 plate's 0.56-0.59, against the pieces' 0.71-0.74) is not.
MIN_SCALED_JACOBIAN = 0.65

#: Neighbouring rows along a cut grow by at most this from the hole outward: the first
#: ring about as deep as the hole's spacing (square quads where the stress varies most),
#: the rows then growing to the outer sides' spacing.
GROWTH = 1.25

#: A cut end within this fraction of a quarter of the hole's perimeter of a hole vertex is
#: put on the vertex (no sliver of a segment beside it).
SNAP = 0.2

#: Points per curved edge where the hole is found and cut.
_SAMPLES = 64

#: A cut's end on the hole is the point the ray from the hole's centroid through the corner
#: leaves it, unless another hole point makes the cut's least angle with the loops (at the
#: corner and at the hole) larger by more than this many degrees.
_BETTER_DEG = 5.0

#: Pseudo variables (the hole's pieces of edges, the cut) and pseudo faces (the patches)
#: in the program are negative, per face ``i`` from ``-(i + 1) * _SPAN``.
_SPAN = 1 << 20


@dataclass(frozen=True)
class OGrid:
    """One O-grid face: its cuts, its hole's segments and (once solved) their counts.

    Attributes
    ----------
    face : int
    outer : tuple of (edge, forward)
        The outer loop counter-clockwise in the face's frame, from corner 0.
    side_start : tuple of 4 int
        The positions in ``outer`` where each side starts (side ``i`` from corner ``i``).
    corner_uv, hole_uv : (4, 2) float64
        The cuts' ends ``P_i`` on the corners and ``Q_i`` on the hole, in the face's frame.
    segs : tuple of (var, edge, forward, t0, t1)
        The hole counter-clockwise from ``Q_0``, in segments: the variable, the CAD edge,
        whether the walk runs along the edge, and its arc-length fractions along the walk.
    arcs : tuple of 4 tuple of int
        Each arc's segments (indices into ``segs``), from ``Q_i`` to ``Q_{i+1}``.
    split : tuple of int
        The hole edges with a cut end inside (divided by their segments).
    cut : int
        The cuts' variable.
    lo : dict of int -> int
        The pseudo variables' least counts.
    need : int
        The cuts' least count.
    free : frozenset of int
        The variables whose refinement :data:`MAX_HOLE_REFINEMENT` bounds instead of the
        program's rule (no other face holds them).
    counts : dict of int -> int
        After :meth:`counted`: every segment variable's and the cut's count.
    """

    face: int
    outer: tuple[tuple[int, bool], ...]
    side_start: tuple[int, int, int, int]
    corner_uv: NDArray[np.float64]
    hole_uv: NDArray[np.float64]
    segs: tuple[tuple[int, int, bool, float, float], ...]
    arcs: tuple[tuple[int, ...], ...]
    split: tuple[int, ...]
    cut: int
    lo: dict[int, int]
    need: int
    free: frozenset[int]
    counts: dict[int, int] | None = None

    def sides(self) -> list[list[int]]:
        """The outer sides' edges, counter-clockwise from corner 0."""
        cuts = [*self.side_start, len(self.outer)]
        return [[j for j, _ in self.outer[cuts[s] : cuts[s + 1]]] for s in range(4)]

    def patches(self) -> dict[int, tuple[list[list[int]], tuple[int, int]]]:
        """The four patches as the program's faces: pseudo face id -> (its four sides'
        variables, its least counts across: sides 0 and 1)."""
        out = {}
        for k, side in enumerate(self.sides()):
            arc = [self.segs[m][0] for m in self.arcs[k]]
            out[-(self.face + 1) * _SPAN - k] = ([side, [self.cut], arc, [self.cut]], (1, self.need))
        return out

    def counted(self, n: dict[int, int]) -> OGrid:
        """These counts solved (``n``, by variable): each arc's count spread over its
        pieces of split edges in proportion to their length (the program sees them tied
        only through the arc's sum, so any spread costs it the same)."""
        counts = {self.cut: int(n[self.cut])}
        for arc in self.arcs:  # a loop over the four arcs, then over their segments
            var = [self.segs[m][0] for m in arc]
            total = sum(int(n[v]) for v in var)
            mine = [m for m in arc if self.segs[m][0] < 0]
            for v in var:
                counts[v] = int(n[v])
            if not mine:
                continue
            left = total - sum(int(n[v]) for v in var if v >= 0)
            share = np.array([self.segs[m][4] - self.segs[m][3] for m in mine])
            lo = np.array([self.lo[self.segs[m][0]] for m in mine], dtype=np.int64)
            target = left * share / share.sum()
            got = np.maximum(lo, np.floor(target).astype(np.int64))
            while got.sum() < left:  # a loop over a few segments: the largest shortfall first
                got[int(np.argmax(target - got))] += 1
            while got.sum() > left:
                k = np.flatnonzero(got > lo)
                got[k[int(np.argmin((target - got)[k]))]] -= 1
            for m, g in zip(mine, got.tolist(), strict=True):
                counts[self.segs[m][0]] = g
        return replace(self, counts=counts)

    def edge_counts(self) -> dict[int, int]:
        """The split edges' counts: the sums of their segments'."""
        out: dict[int, int] = {}
        for var, j, *_ in self.segs:
            if j in self.split:
                out[j] = out.get(j, 0) + self.counts[var]  # type: ignore[index]
        return out


def _frame(topo: Topology, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Face ``i``'s origin and frame axes, as :func:`cadquad.cad.faces._mesh_face` takes them."""
    face = topo.faces[i]
    z, x = face.normal, face.x_dir
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
    return face.origin, np.stack([x, y], axis=1)


#: Each edge's fine samplings while its topology lives: detection, the checks and the
#: meshing ask for points on the same hole edges many times, and on a B-spline each
#: sampling of a thousand points takes milliseconds (nurbs_bracket: 0.5 s of a 0.7 s call).
_FINE: weakref.WeakKeyDictionary[CadEdge, dict[int, NDArray[np.float64]]] = weakref.WeakKeyDictionary()


def _fine(edge: CadEdge, k: int) -> NDArray[np.float64]:
    """``edge.sample(k)``, or the edge's finest sampling so far if that is finer (an edge is
    sampled once per size needed, at most)."""
    per = _FINE.setdefault(edge, {})
    k = max([k, *per])
    if k not in per:
        per[k] = edge.sample(k)
        per[k].flags.writeable = False
    return per[k]


def _points_at(edge: CadEdge, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The edge's points at arc-length fractions ``t`` (along its own direction), (n, 3):
    exactly on a circle (its centre and axes from three samples), on any other curve by
    interpolating a fine equal arc-length sampling."""
    t = np.asarray(t, dtype=np.float64)
    if edge.kind == "CIRCLE" and edge.radius > 0:
        p = edge.sample(4)
        a, b = p[0] - p[2], p[1] - p[2]
        axb = np.cross(a, b)
        centre = p[2] + np.cross((a @ a) * b - (b @ b) * a, axb) / (2.0 * (axb @ axb))
        u = (p[0] - centre) / np.linalg.norm(p[0] - centre)
        v = (p[1] - centre) - ((p[1] - centre) @ u) * u
        v /= np.linalg.norm(v)
        ang = t[:, None] * (edge.length / edge.radius)
        return centre + edge.radius * (np.cos(ang) * u + np.sin(ang) * v)
    k = 1 << max(10, math.ceil(math.log2(16 * len(t))))  # 1,024 or more, a power of two
    q = _fine(edge, k)
    k = len(q) - 1
    # Cubic Lagrange interpolation in arc length on four neighbouring samples (exact at
    # the samples themselves, so at the edge's ends): within about h^4 of the curve.
    x = np.clip(t, 0.0, 1.0) * k
    i0 = np.clip(np.floor(x).astype(np.int64) - 1, 0, k - 3)
    u = (x - i0)[:, None]
    w = [
        -(u - 1) * (u - 2) * (u - 3) / 6,
        u * (u - 2) * (u - 3) / 2,
        -u * (u - 1) * (u - 3) / 2,
        u * (u - 1) * (u - 2) / 6,
    ]
    return w[0] * q[i0] + w[1] * q[i0 + 1] + w[2] * q[i0 + 2] + w[3] * q[i0 + 3]


def _angle(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The angle between rows of ``u`` and ``v`` (degrees, 0 to 180)."""
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return np.degrees(np.arctan2(np.abs(cross), (u * v).sum(axis=-1)))


def _walk(topo: Topology, chain: Sequence[tuple[int, bool]], o, frame) -> list[NDArray[np.float64]]:
    """Each edge's points in the walk's direction, in the face's frame."""
    out = []
    for j, fwd in chain:  # a loop over CAD edges
        e = topo.edges[j]
        p = topo.vertices[[e.start, e.end]] if e.kind == "LINE" else e.sample(_SAMPLES)
        out.append((p[:: 1 if fwd else -1] - o) @ frame)
    return out


def _ccw(chain, pts) -> tuple[list[tuple[int, bool]], list[NDArray[np.float64]], bool]:
    """The loop counter-clockwise (reversed when it is not), from the same first vertex."""
    ring = np.concatenate([p[:-1] for p in pts])
    nxt = np.roll(ring, -1, axis=0)
    if float((ring[:, 0] * nxt[:, 1] - nxt[:, 0] * ring[:, 1]).sum()) > 0:
        return list(chain), pts, False
    return [(j, not f) for j, f in reversed(chain)], [p[::-1] for p in reversed(pts)], True


def detect(
    topo: Topology,
    i: int,
    loops: Sequence[Sequence[tuple[int, bool]]],
    corners: Sequence[int],
    counts: dict[int, int],
    size: float,
    holders: dict[int, list[int]],
) -> OGrid | str | None:
    """Face ``i`` as an O-grid face, why not (``"face_i: not an O-grid: ..."``), or ``None``
    when it is not one in shape (its hole not one smooth loop apart from the outer one).

    Parameters
    ----------
    topo, i
    loops : two chains
        The outer loop and the hole, as :func:`cadquad.cad.faces._chain` walks them.
    corners : 4 int
        The outer loop's corners, as :func:`cadquad.cad.intervals.face_sides` gives them.
    counts : dict of int -> int
        The edges' initial counts.
    size : float
    holders : dict of int -> list of int
        The meshed faces holding each edge.
    """
    import shapely

    def no(why: str) -> str:
        return f"face_{i}: not an O-grid: {why}"

    outer, hole = (list(c) for c in loops)
    ends = {v for j, _ in outer for v in (topo.edges[j].start, topo.edges[j].end)}
    if any(v in ends for j, _ in hole for v in (topo.edges[j].start, topo.edges[j].end)):
        return None  # the hole touches the outer loop
    o, frame = _frame(topo, i)
    hole, hpts, _ = _ccw(hole, _walk(topo, hole, o, frame))
    tin = np.array([end_tangents(p)[1] for p in hpts])  # each edge's end, its successor's start
    tout = np.roll(np.array([end_tangents(p)[0] for p in hpts]), -1, axis=0)
    turn = np.degrees(
        np.abs(np.arctan2(tin[:, 0] * tout[:, 1] - tin[:, 1] * tout[:, 0], (tin * tout).sum(1)))
    )
    if float(turn.max()) > MAX_HOLE_TURN_DEG:
        return None  # a hole with corners: not a smooth curve
    outer_ccw, ouv, flipped = _ccw(outer, _walk(topo, outer, o, frame))
    k = len(outer)
    pos = sorted(((k - c) % k for c in corners) if flipped else corners)  # each starts its edge
    corner_uv = np.array([ouv[p][0] for p in pos])
    ring_o = shapely.LinearRing(np.concatenate([p[:-1] for p in ouv]))
    hring = np.concatenate([p[:-1] for p in hpts])
    lengths = np.array([topo.edges[j].length for j, _ in hole])
    start = np.concatenate([[0.0], np.cumsum(lengths)])
    perimeter = float(start[-1])
    # Each sample's arc length along the hole: samples are at equal arc length on an edge.
    s_of = np.concatenate(
        [start[m] + lengths[m] * np.arange(len(p) - 1) / (len(p) - 1) for m, p in enumerate(hpts)]
    )
    g = np.asarray(shapely.Polygon(hring).centroid.coords[0])
    a, b = hring, np.roll(hring, -1, axis=0)
    s_b = np.append(s_of[1:], perimeter)
    ring_h = shapely.LinearRing(hring)
    region = shapely.Polygon(ring_o, [ring_h])
    span = float(np.ptp(np.concatenate([corner_uv, hring]), axis=0).max())
    tau = np.roll(hring, -1, axis=0) - np.roll(hring, 1, axis=0)  # the hole's tangent at each sample
    cut_s, ray_s = [], []
    for c, p in enumerate(corner_uv):  # a loop over the four corners: the hole point of each cut
        t_out = end_tangents(ouv[pos[c]])[0]
        t_in = end_tangents(ouv[pos[c] - 1])[1]
        d, e = p - g, b - a
        den = d[0] * e[:, 1] - d[1] * e[:, 0]
        w = a - g
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den  # along the ray, 1 at the corner
            mu = (w[:, 0] * d[1] - w[:, 1] * d[0]) / den  # along the hole's segment
        hit = (np.abs(den) > TOL.divisor) & (mu >= 0) & (mu <= 1) & (lam > 0) & (lam < 1)
        # Every hole sample the corner sees, scored by the cut's least angle with the sides
        # at the corner and with the hole at its end; the centroid's ray unless a sample
        # beats it by more than _BETTER_DEG (a symmetric face keeps its symmetric cuts).
        q, t, s_q = hring, tau, s_of
        if hit.any():  # the centroid's ray, last
            m = int(np.flatnonzero(hit)[np.argmax(lam[hit])])
            q = np.concatenate([q, (g + d * lam[m])[None]])
            t = np.concatenate([t, e[m][None]])
            s_q = np.append(s_q, s_of[m] + mu[m] * (s_b[m] - s_of[m]))
        u = q - p
        score = np.minimum.reduce([_angle(u, t_out), _angle(u, -t_in), _angle(-u, t), _angle(u, t)])
        eps = (1e3 * TOL.merge_nodes * span / np.maximum(np.hypot(*u.T), TOL.divisor))[:, None]
        lines = shapely.linestrings(np.stack([p + eps * u, q - eps * u], axis=1))
        seen = ~(shapely.intersects(lines, ring_o) | shapely.intersects(lines, ring_h))
        seen &= shapely.contains_xy(region, *(p + 0.5 * u).T)
        if not seen.any():
            return no(f"no straight cut from its corner ({p[0]:.4g}, {p[1]:.4g}) reaches its hole")
        best = int(np.flatnonzero(seen)[np.argmax(score[seen])])
        ray = hit.any() and bool(seen[-1])
        if ray and score[-1] >= score[best] - _BETTER_DEG:
            best = len(q) - 1
        cut_s.append(float(s_q[best]))
        ray_s.append(float(s_q[-1]) if ray else math.nan)
    # Snap to the hole's vertices, then the cuts' order around the hole.
    for c, s in enumerate(cut_s):
        gap = np.abs((start[:-1] - s + perimeter / 2) % perimeter - perimeter / 2)
        if gap.min() <= SNAP * perimeter / 4:
            cut_s[c] = float(start[int(np.argmin(gap))])
    for c, s in enumerate(ray_s):
        gap = np.abs((start[:-1] - s + perimeter / 2) % perimeter - perimeter / 2)
        if gap.min() <= SNAP * perimeter / 4:
            ray_s[c] = float(start[int(np.argmin(gap))])

    def ordered(s: list[float]) -> bool:
        rel = (np.array(s) - s[0]) % perimeter
        return bool((np.diff(rel) > TOL.count * perimeter).all())

    if not ordered(cut_s):  # the best cuts of each corner cross: the centroid's rays, if they do not
        if not ordered(ray_s):
            return no("its cuts' ends on the hole are not in its corners' order")
        cut_s = ray_s
    # Breakpoints: the hole's vertices and the cut ends, as (edge position, fraction).
    edge_of = [min(int(np.searchsorted(start, s, side="right")) - 1, len(hole) - 1) for s in cut_s]
    frac = [(s - start[m]) / lengths[m] for s, m in zip(cut_s, edge_of, strict=True)]
    cut_at = [(m, 0.0 if f <= TOL.count else f) for m, f in zip(edge_of, frac, strict=True)]
    points = sorted({(m, 0.0) for m in range(len(hole))} | set(cut_at))
    split = sorted({hole[m][0] for m, f in cut_at if f > 0.0})
    for j in split:
        others = [h for h in holders.get(j, []) if h != i]
        if others:
            return no(f"its hole's edge_{j}, to be divided at a cut's end, also bounds face_{others[0]}")
    # The cuts: inside the face, crossing neither loop.
    at_t = [(hole[m][0], np.array([f if hole[m][1] else 1.0 - f])) for m, f in cut_at]
    hole_uv = np.array([((_points_at(topo.edges[j], t) - o) @ frame)[0] for j, t in at_t])
    length = np.hypot(*(corner_uv - hole_uv).T)
    for c in range(4):
        p, q = corner_uv[c], hole_uv[c]
        eps = 1e3 * TOL.merge_nodes * span / max(length[c], TOL.divisor)
        inner = shapely.LineString([p + eps * (q - p), q + eps * (p - q)])
        if inner.intersects(ring_o) or inner.intersects(ring_h) or not region.contains(inner.centroid):
            return no(f"its cut from corner ({p[0]:.4g}, {p[1]:.4g}) to its hole crosses a loop")
    if length.max() > MAX_CUT_RATIO * length.min():
        return no(
            f"its hole is off-centre: its cuts are {length.min():.4g} to {length.max():.4g} long "
            f"(at most {MAX_CUT_RATIO:g} times)"
        )
    # Segments from Q_0 on, counter-clockwise.
    first = points.index(cut_at[0])
    order = points[first:] + points[:first]
    base = -(i + 1) * _SPAN
    segs, lo = [], {}
    for n, (m, f0) in enumerate(order):
        m1, f1 = order[(n + 1) % len(order)]
        t1 = f1 if m1 == m and f1 > f0 else 1.0
        j, fwd = hole[m]
        if f0 == 0.0 and t1 == 1.0 and j not in split:
            var = j
        else:
            var = base - 1 - n
            lo[var] = max(1, math.ceil(counts[j] * (t1 - f0) - TOL.count))
        segs.append((var, j, fwd, f0, t1))
    at = [order.index(c) for c in cut_at]
    arcs = tuple(tuple(range(at[c], at[c + 1] if c < 3 else len(order))) for c in range(4))
    # The cuts cover the longest cut and the farthest an outer side is from its arc.
    ts = [0, *np.cumsum([len(p) - 1 for p in ouv]).tolist()]
    oring = np.concatenate([p[:-1] for p in ouv])
    far = float(length.max())
    for c in range(4):
        lo_c, hi_c = ts[pos[c]], ts[pos[(c + 1) % 4]] if c < 3 else len(oring)
        side = shapely.LineString(np.concatenate([oring[lo_c:hi_c], oring[hi_c % len(oring)][None]]))
        s0, s1 = cut_s[c], cut_s[(c + 1) % 4]
        s1 = s1 if s1 > s0 else s1 + perimeter
        arc = np.concatenate([hring, hring])[
            (np.concatenate([s_of, s_of + perimeter]) >= s0 - TOL.count)
            & (np.concatenate([s_of, s_of + perimeter]) <= s1 + TOL.count)
        ]
        arc = np.concatenate([hole_uv[c][None], arc, hole_uv[(c + 1) % 4][None]])
        far = max(far, side.hausdorff_distance(shapely.LineString(arc)))
    cut = base
    # Graded from the hole: as many pieces as growing from the hole's spacing to the outer
    # sides' takes on the least counts (more counts make both finer alike).
    sides = [[j for j, _ in outer_ccw[pos[c] : pos[c + 1] if c < 3 else k]] for c in range(4)]
    if pos[0]:  # the last side wraps round to the loop's start
        sides[3] += [j for j, _ in outer_ccw[: pos[0]]]
    arc_lo = [sum(lo.get(segs[m][0], counts[segs[m][1]]) for m in arc) for arc in arcs]
    fine = 2 * sum(max(sum(counts[j] for j in sd), a) for sd, a in zip(sides, arc_lo, strict=True))
    o_len = sum(topo.edges[j].length for j, _ in outer)
    need = graded_need(float(length.max()), perimeter / fine, o_len / fine)
    lo[cut] = max(least_count(far, size), math.ceil(need / 2))
    free = {v for v, *_ in segs} | {cut}
    return OGrid(
        i,
        tuple(outer_ccw[pos[0] :] + outer_ccw[: pos[0]]),
        tuple((p - pos[0]) % k for p in pos),  # type: ignore[arg-type]
        corner_uv,
        hole_uv,
        tuple(segs),
        arcs,
        tuple(split),
        cut,
        lo,
        lo[cut],
        frozenset(free),
    )


def too_fine(og: OGrid, n: dict[int, int], lo: dict[int, int]) -> str:
    """Why these counts (``n``) divide one of the hole's arcs more than
    :data:`MAX_HOLE_REFINEMENT` times as finely as its least counts (``lo``) ask, or ``""``."""
    for c, arc in enumerate(og.arcs):  # a loop over the four arcs
        var = [og.segs[m][0] for m in arc]
        got, want = sum(int(n[v]) for v in var), sum(int(lo[v]) for v in var)
        if got > MAX_HOLE_REFINEMENT * want:
            return (
                f"its hole's arc {c} would be divided into {got} coarse pieces instead of {want} "
                f"({got / want:.3g} times finer; at most {MAX_HOLE_REFINEMENT:g})"
            )
    return ""


def graded(n: int, first: float, growth: float | None = None) -> NDArray[np.float64]:
    """A cut's ``n`` pieces' lengths from the hole outward, as fractions of the cut (sum 1):
    the first ``first``, each next at most ``growth`` times the one before it, capped where
    the ``n`` pieces just cover the cut (the rows even from there on); ``growth`` is
    :data:`GROWTH` unless given.

    Where ``n`` pieces of ``first`` already cover the cut they are even; where ``n`` pieces
    growing by ``growth`` do not, they grow by ``growth`` from a first piece made larger.

    Examples
    --------
    >>> graded(5, 0.1, 1.5).round(4).tolist()
    [0.1, 0.15, 0.225, 0.2625, 0.2625]
    """
    growth = GROWTH if growth is None else growth
    k = np.arange(n)
    geo = first * growth**k  # the pieces growing all the way
    if n * first >= 1.0:
        return np.full(n, 1.0 / n)
    if geo.sum() <= 1.0:
        return geo / geo.sum()
    # Cap c with K pieces growing and n - K at c: c = (1 - sum of the K) / (n - K), the
    # one K whose c lies between its last growing piece and the next.
    below = np.concatenate([[0.0], np.cumsum(geo)[:-1]])  # the first K pieces' sum, K = 0 .. n-1
    cap = (1.0 - below) / (n - k)
    ok = (cap >= np.concatenate([[0.0], geo[:-1]]) * (1 - TOL.count)) & (cap <= geo * (1 + TOL.count))
    K = int(np.flatnonzero(ok)[0])
    return np.minimum(geo, cap[K])


def graded_need(length: float, first: float, last: float, growth: float | None = None) -> int:
    """The fewest pieces a cut ``length`` long needs to start at ``first`` by the hole and
    grow by at most ``growth`` (:data:`GROWTH`) to ``last``, then stay at ``last``."""
    growth = GROWTH if growth is None else growth
    if first >= last or first >= length:
        return max(1, math.ceil(length / max(last, TOL.divisor) - TOL.count))
    k = math.ceil(math.log(last / first) / math.log(growth) - TOL.count)  # the pieces growing
    geo = np.minimum(first * growth ** np.arange(k), last)
    if geo.sum() >= length:
        return int(np.searchsorted(np.cumsum(geo), length * (1 - TOL.count))) + 1
    return k + math.ceil((length - geo.sum()) / last - TOL.count)
