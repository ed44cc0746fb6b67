"""Plain planar regions: non-convex polygons and polygons with holes (shapely input).

Each straight side is divided into ``m`` equal coarse segments, ``m`` the fewest
with segments no longer than ``2 size``, and each coarse segment's midpoint is a
node too; :func:`cadquad._general.mesh_loops` does the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad import _tolerance as tol
from cadquad._mesh import QuadMesh
from cadquad._scale import scaled_geometry, scaled_reason, unit_exponent
from cadquad.errors import DegenerateDomainError, DomainError, SelfIntersectionError

__all__ = ["as_region", "mesh_region", "GENERAL_SCHEMES"]

#: Schemes for any planar region: ``"pieces"`` merges Delaunay triangles into
#: quadrilaterals where that gives good pieces; ``"triangles"`` keeps every
#: triangle (the earlier paper's fan, generalised to a triangulation).
GENERAL_SCHEMES = ("pieces", "triangles")


def as_region(domain: Any) -> shapely.Polygon | shapely.MultiPolygon:
    """A valid shapely (Multi)Polygon, exterior counter-clockwise and holes clockwise.

    Rings may touch each other at points (a hole touching the exterior or another hole,
    parts of a MultiPolygon touching): the mesh then shares a node there.

    Raises
    ------
    DomainError
        Empty, zero-area, non-finite or self-intersecting input, coincident consecutive
        vertices, or rings closer than the tolerance without touching, naming the
        problem.
    """
    from cadquad._domain import coordinates

    if isinstance(domain, shapely.geometry.base.BaseGeometry):
        geom = domain
    else:
        v = coordinates(domain)
        if v.ndim != 2 or v.shape[1] != 2:
            raise DomainError(f"expected a sequence of (x, y) vertices, got an array of shape {v.shape}")
        if not np.isfinite(v).all():
            i = int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])
            raise DegenerateDomainError(f"vertex {i} is not finite: (x={v[i, 0]}, y={v[i, 1]})")
        if len(np.unique(v, axis=0)) < 3:
            raise DegenerateDomainError(
                f"a polygon needs at least 3 distinct vertices, got {len(np.unique(v, axis=0))}"
            )
        geom = shapely.Polygon(v)
    if not isinstance(geom, (shapely.Polygon, shapely.MultiPolygon)):
        raise DomainError(f"expected a shapely Polygon or MultiPolygon, got a {geom.geom_type}")
    if geom.is_empty:
        raise DegenerateDomainError("the polygon is empty")
    coords = shapely.get_coordinates(geom)
    if not np.isfinite(coords).all():
        raise DegenerateDomainError("the polygon has a non-finite coordinate")
    # Very small or large regions are checked on a copy scaled by a power of two (exact):
    # areas and GEOS's predicates would under- or overflow. Messages give the user's numbers.
    e = unit_exponent(coords)
    work = scaled_geometry(geom, e) if e else geom
    if not work.is_valid:
        raise SelfIntersectionError(
            f"the polygon is not valid: {scaled_reason(shapely.is_valid_reason(work), e)}"
        )
    scale = tol.model_scale(shapely.get_coordinates(work))
    if work.area <= (tol.REL_LENGTH * scale) ** 2:
        raise DegenerateDomainError(f"the polygon has zero area ({np.ldexp(work.area, -2 * e):.3g})")
    rings = _rings(work)
    delta = tol.REL_LENGTH * scale
    n_parts = len(rings)
    for p, part in enumerate(rings):  # a loop over rings: their sides are vectorized
        for r, ring in enumerate(part):
            length = np.hypot(*np.diff(ring, axis=0).T)
            short = np.flatnonzero(length <= delta)
            if short.size:
                i = int(short[0])
                x, y = np.ldexp(ring[i], -e)
                raise DegenerateDomainError(
                    f"{_ring_name(p, r, n_parts)}: vertices {i} and {(i + 1) % (len(ring) - 1)} coincide at "
                    f"(x={x:.6g}, y={y:.6g}): side {i} has length {np.ldexp(length[i], -e):.3g}"
                )
    near = _contacts(rings, delta)
    far = ~near.touching
    if far.any():
        j = int(np.flatnonzero(far)[0])
        x, y = np.ldexp(near.point[j], -e)
        raise DomainError(
            f"{_ring_name(*near.vertex_ring[j], n_parts)} vertex {int(near.vertex[j])} at (x={x:.6g}, y={y:.6g}) "
            f"is {np.ldexp(near.distance[j], -e):.3g} from {_ring_name(*near.segment_ring[j], n_parts)} "
            f"without touching it (closer than the tolerance {np.ldexp(delta, -e):.3g}): make the two "
            "touch exactly or keep them apart"
        )
    # Oriented at the working scale too: the signed areas that decide it would under- or overflow.
    return scaled_geometry(shapely.orient_polygons(work), -e) if e else shapely.orient_polygons(geom)


def _ring_name(part: int, ring: int, n_parts: int) -> str:
    """How messages name a ring: ``"the exterior"``, ``"hole 2"``, with ``"part 1 "`` first
    for a MultiPolygon."""
    name = "the exterior" if ring == 0 else f"hole {ring - 1}"
    return f"part {part} {name.removeprefix('the ')}" if n_parts > 1 else name


def _rings(region: shapely.Polygon | shapely.MultiPolygon) -> list[list[NDArray[np.float64]]]:
    """Each part's rings (exterior first, then the holes) as closed (n + 1, 2) arrays."""
    polys = list(region.geoms) if isinstance(region, shapely.MultiPolygon) else [region]
    return [
        [np.asarray(poly.exterior.coords)[:, :2]] + [np.asarray(r.coords)[:, :2] for r in poly.interiors]
        for poly in polys
    ]


@dataclass(frozen=True)
class _Contacts:
    """Vertices of one ring within a distance of a side of another ring: the vertex (its
    ring as (part, ring) and index in it), the side (its ring and index), the distance,
    and whether the vertex lies on the side exactly (GEOS's exact predicate: the rings
    touch there)."""

    vertex_ring: list[tuple[int, int]]
    vertex: NDArray[np.int64]
    point: NDArray[np.float64]
    segment_ring: list[tuple[int, int]]
    segment: NDArray[np.int64]
    distance: NDArray[np.float64]
    touching: NDArray[np.bool_]


def _contacts(rings: list[list[NDArray[np.float64]]], delta: float) -> _Contacts:
    """Where rings come within ``delta`` of each other (a k-d search over all sides at
    once, shapely's STRtree). Two rings of a valid region can only meet where a vertex of
    one lies on a side of the other, so looking at vertices finds every contact."""
    flat = [(p, r, ring) for p, part in enumerate(rings) for r, ring in enumerate(part)]
    ids = [(p, r) for p, r, _ in flat]
    n_side = np.array([len(ring) - 1 for _, _, ring in flat])
    ring_of = np.repeat(np.arange(len(flat)), n_side)
    index = np.concatenate([np.arange(n) for n in n_side])
    a = np.concatenate([ring[:-1] for _, _, ring in flat])
    b = np.concatenate([ring[1:] for _, _, ring in flat])
    none = _Contacts(
        [], np.zeros(0, np.int64), np.zeros((0, 2)), [], np.zeros(0, np.int64), np.zeros(0), np.zeros(0, bool)
    )
    if len(flat) < 2:
        return none
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    points = shapely.points(a)  # vertex i of a ring starts its side i
    vi, si = shapely.STRtree(lines).query(points, predicate="dwithin", distance=delta)
    other = ring_of[vi] != ring_of[si]
    vi, si = vi[other], si[other]
    if not len(vi):
        return none
    return _Contacts(
        vertex_ring=[ids[i] for i in ring_of[vi]],
        vertex=index[vi],
        point=a[vi],
        segment_ring=[ids[i] for i in ring_of[si]],
        segment=index[si],
        distance=shapely.distance(points[vi], lines[si]),
        touching=shapely.intersects(points[vi], lines[si]),
    )


def _with_touch_points(
    rings: list[list[NDArray[np.float64]]], delta: float
) -> tuple[list[list[NDArray[np.float64]]], list[list[NDArray[np.int64]]], set[int], bool]:
    """The rings with every point where another ring touches them made a vertex (the mesh
    puts a node there, shared by both), and for each new side the side of the ring as
    given that it is part of. Also the parts whose own rings touch each other, and whether
    any two parts touch (:func:`as_region` refused rings within ``delta`` of each other
    that do not touch)."""
    c = _contacts(rings, delta)
    sides = [[np.arange(len(ring) - 1) for ring in part] for part in rings]
    inside: set[int] = set()
    between = False
    keep = np.flatnonzero(c.touching)
    if not len(keep):
        return rings, sides, inside, between
    c = _Contacts(
        [c.vertex_ring[i] for i in keep],
        c.vertex[keep],
        c.point[keep],
        [c.segment_ring[i] for i in keep],
        c.segment[keep],
        c.distance[keep],
        c.touching[keep],
    )
    for (p, _), (q, _) in zip(c.vertex_ring, c.segment_ring, strict=True):
        if p == q:
            inside.add(p)
        else:
            between = True
    out = [list(part) for part in rings]
    touched = sorted(set(c.segment_ring))
    for p, r in touched:  # a loop over the touched rings
        ring = rings[p][r]
        mine = np.flatnonzero([sr == (p, r) for sr in c.segment_ring])
        s, pt = c.segment[mine], c.point[mine]
        start, end = ring[s], ring[s + 1]
        new = ~((pt == start).all(axis=1) | (pt == end).all(axis=1))  # not already a vertex
        s, pt, start, end = s[new], pt[new], start[new], end[new]
        if not len(s):
            continue
        t = np.hypot(*(pt - start).T) / np.hypot(*(end - start).T)
        key = np.unique(np.column_stack([s, t, pt]), axis=0)  # each point once, in order along the ring
        s, pt = key[:, 0].astype(np.int64), key[:, 2:]
        v = np.insert(ring[:-1], s + 1, pt, axis=0)
        out[p][r] = np.vstack([v, v[:1]])
        sides[p][r] = np.insert(sides[p][r], s + 1, s)
    return out, sides, inside, between


def _ring_loop(
    ring: NDArray[np.float64], size: float, factor: NDArray[np.int64] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Coarse nodes, coarse-segment midpoints and the side of each segment of one ring
    (each side's count multiplied by ``factor``)."""
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    m = np.maximum(1, np.ceil(length / (2.0 * size) - 1e-9)).astype(np.int64)
    if factor is not None:
        m = m * factor
    side = np.repeat(np.arange(len(v)), m)
    start = np.cumsum(m) - m
    t = (np.arange(m.sum()) - start[side]) / m[side]
    dt = 0.5 / m[side]
    coarse = v[side] + t[:, None] * (w - v)[side]
    mid = v[side] + (t + dt)[:, None] * (w - v)[side]
    coarse[start] = v  # the vertices exactly as given
    return coarse, mid, side


#: Sides meeting at less than this (degrees) make a sharp corner: the nodes of one side
#: near it lie in the diametral circles of the other's segments unless both are divided
#: alike, which the triangulation's recovery cannot always reach.
SHARP_CORNER = 30.0

#: Rounds of pairing boundary nodes across narrow gaps before each meshing try (a round
#: adds the feet of the nodes that keep a segment out; near a sharp corner the feet of
#: feet stop after a round or two).
PAIRING_ROUNDS = 30

#: Pairing puts no node closer to another than this fraction of its side's even division
#: (as the even division's retries stop at 64 times finer) ...
PAIRING_FINEST = 1.0 / 64

#: ... and stops once the boundary has this many times the even division's nodes (a sliver
#: a few 1e-5 wide, tests/test_general.py, needs about 5x): a
#: boundary that still keeps segments out then is refused, not meshed for minutes.
PAIRING_NODES = 16

#: Nodes of a side divided alike at sharp corners closer than this fraction of it are one.
MERGE_NODES = 1e-6

#: A hole (or part) smaller across than this fraction of the size is a tiny one: Qhull's
#: Delaunay test loses its triangles there.
TINY_LOOP = 0.01


def _matched_loop(
    ring: NDArray[np.float64], size: float, sharp: NDArray[np.bool_], factor: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """As :func:`_ring_loop`, but at each ``sharp`` vertex the longer side takes the nodes
    of the shorter at the same distances from the vertex (the rest of it divided evenly).

    Two sides meeting at a small angle then have their nodes in pairs across the corner,
    each outside the diametral circles of the other side's segments (to second order in
    the angle), which the triangulation needs to keep both sides as edges; divided
    evenly and independently, a node of one falls inside a segment's circle of the other
    as soon as their segments' lengths differ by more than the angle's cosine.
    """
    v = ring[:-1] if np.array_equal(ring[0], ring[-1]) else ring
    n = len(v)
    w = np.roll(v, -1, axis=0)
    length = np.hypot(*(w - v).T)
    m = np.maximum(1, np.ceil(length / (2.0 * size) - 1e-9)).astype(np.int64) * factor
    even = [np.arange(1, k) / k for k in m]  # each side's nodes, as fractions of it
    fixed: list[list[NDArray[np.float64]]] = [[] for _ in range(n)]  # matched nodes, fractions
    cover = np.zeros((n, 2))  # how far from its start and from its end each side is matched
    for j in np.flatnonzero(sharp).tolist():  # a loop over the sharp corners
        before, after = (j - 1) % n, j  # the side ending at vertex j, the side starting there
        if length[before] <= length[after]:  # the shorter side's nodes, by distance from v[j]
            d = length[before] * (1.0 - np.r_[even[before], 0.0])
            fixed[after].append(d / length[after])
            cover[after, 0] = max(cover[after, 0], d.max() / length[after])
        else:
            d = length[after] * np.r_[even[after], 1.0]
            fixed[before].append(1.0 - d / length[before])
            cover[before, 1] = max(cover[before, 1], d.max() / length[before])
    coarse_parts, mid_parts, side_parts = [], [], []
    for i in range(n):  # a loop over sides
        t = even[i]
        if fixed[i]:
            lo, hi = cover[i, 0], 1.0 - cover[i, 1]
            k = max(1, math.ceil((hi - lo) * length[i] / (2.0 * size) - 1e-9)) * factor if hi > lo else 1
            t = np.unique(np.concatenate([*fixed[i], lo + (hi - lo) * np.arange(1, k) / k]))
            # Matches from both ends can give two nodes a hair apart (a thin triangle's apex
            # seen from both corners of its long side), or one a hair from a vertex (sides
            # of one length): one node is enough there.
            t = t[(np.diff(np.r_[0.0, t]) > MERGE_NODES) & (t < 1.0 - MERGE_NODES)]
        t = np.r_[0.0, t]
        coarse_parts.append(v[i] + t[:, None] * (w[i] - v[i]))
        mid_parts.append(v[i] + (0.5 * (t + np.r_[t[1:], 1.0]))[:, None] * (w[i] - v[i]))
        side_parts.append(np.full(len(t), i))
    coarse = np.concatenate(coarse_parts)
    coarse[np.cumsum([0] + [len(c) for c in coarse_parts[:-1]])] = v  # the vertices exactly as given
    return coarse, np.concatenate(mid_parts), np.concatenate(side_parts)


def _paired_loops(
    rings: list[NDArray[np.float64]],
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    sides: list[NDArray[np.int64]],
    size: float,
) -> tuple[list[tuple[NDArray[np.float64], NDArray[np.float64]]], list[NDArray[np.int64]], int]:
    """``loops`` with a node added on every segment at the foot of each boundary node
    inside its diametral circle (and the rings' sides as before), and how many were added.
    No piece of a segment gets shorter than :data:`PAIRING_FINEST` of its side's even
    division for ``size`` (feet of feet toward a sharp corner stop there).

    A node inside a segment's diametral circle keeps the segment out of the Delaunay
    triangulation. With its foot on the segment a node too, each half has the node on
    its circle's edge at worst, outside once the two sides are apart: nodes pair up across
    a narrow gap, a sliver or a sharp corner, whatever the gap's width, where halving the
    segments would need as many halvings as the gap is narrow.
    """
    starts = np.cumsum([0] + [len(c) for c, _ in loops])
    p = np.concatenate([c for c, _ in loops])
    nxt = np.concatenate(
        [np.roll(np.arange(lo, hi), -1) for lo, hi in zip(starts[:-1], starts[1:], strict=True)]
    )
    a, b = p, p[nxt]  # segment i runs from node i to the next node of its ring
    half = 0.5 * np.hypot(*(b - a).T)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    pi, si = shapely.STRtree(lines).query(shapely.points(p), predicate="dwithin", distance=float(half.max()))
    # Not the node's own segments (those ending at a node at its very place: a touching point too).
    own = (p[pi] == a[si]).all(axis=1) | (p[pi] == b[si]).all(axis=1)
    pi, si = pi[~own], si[~own]
    inside = np.hypot(*(p[pi] - 0.5 * (a[si] + b[si])).T) < half[si]
    pi, si = pi[inside], si[inside]
    ab = b[si] - a[si]
    u = np.clip(((p[pi] - a[si]) * ab).sum(axis=1) / (ab * ab).sum(axis=1), 0.0, 1.0)
    # A foot at an end of the segment (the node beside it): its midpoint instead.
    u = np.where((u < 0.05) | (u > 0.95), 0.5, u)
    # Not finer than the even division allows (it costs time without end near sharp corners).
    ring_len = [np.hypot(*np.diff(r, axis=0).T) for r in rings]
    even = np.concatenate(
        [
            (ln / np.maximum(1, np.ceil(ln / (2.0 * size) - 1e-9)))[sd]
            for ln, sd in zip(ring_len, sides, strict=True)
        ]
    )
    seg_len = 2.0 * half[si]
    fine = np.minimum(u, 1.0 - u) * seg_len >= PAIRING_FINEST * even[si]
    pi, si, u, ab = pi[fine], si[fine], u[fine], ab[fine]
    # No foot a hair from another node (of any ring: two rings nearly tangent at a touching
    # point), nor two feet at one place: they would be nodes that all but coincide.
    from scipy.spatial import cKDTree

    foot = a[si] + u[:, None] * ab
    near = 100 * tol.REL_LENGTH * tol.model_scale(p)
    d, j = cKDTree(p).query(foot, k=2)
    ok = np.where(j[:, 0] == pi, d[:, 1], d[:, 0]) > near  # the node whose foot it is aside
    if len(foot) > 1:
        pairs = cKDTree(foot).query_pairs(near, output_type="ndarray")
        ok[np.maximum(pairs[:, 0], pairs[:, 1])] = False
    pi, si, u = pi[ok], si[ok], u[ok]
    ring_of = np.searchsorted(starts, si, side="right") - 1
    out_loops, out_sides = [], []
    added = 0
    for r, ring in enumerate(rings):  # a loop over rings; their nodes are vectorized
        v = ring[:-1]
        w = np.roll(v, -1, axis=0)
        c = loops[r][0]
        side = sides[r]
        length = np.hypot(*(w - v).T)
        t = np.hypot(*(c - v[side]).T) / length[side]  # each node's place along its side
        mine = ring_of == r
        seg = si[mine] - starts[r]
        t_seg = np.where(np.r_[side[1:], side[:1]][seg] == side[seg], np.r_[t[1:], t[:1]][seg], 1.0)
        t_new = t[seg] + u[mine] * (t_seg - t[seg])
        side_all = np.r_[side, side[seg]]
        t_all = np.r_[t, t_new]
        order = np.lexsort((t_all, side_all))
        side_all, t_all = side_all[order], t_all[order]
        keep = np.r_[
            True,
            (side_all[1:] != side_all[:-1])
            | (np.diff(t_all) * length[side_all[1:]] > MERGE_NODES * length[side_all[1:]]),
        ]
        side_all, t_all = side_all[keep], t_all[keep]
        added += len(side_all) - len(side)
        coarse = v[side_all] + t_all[:, None] * (w - v)[side_all]
        first = np.r_[True, side_all[1:] != side_all[:-1]]
        coarse[first] = v  # the vertices exactly as given
        t_next = np.where(np.r_[side_all[1:], side_all[:1]] == side_all, np.r_[t_all[1:], t_all[:1]], 1.0)
        mid = v[side_all] + (0.5 * (t_all + t_next))[:, None] * (w - v)[side_all]
        out_loops.append((coarse, mid))
        out_sides.append(side_all)
    return out_loops, out_sides, added


def _sharp_corners(ring: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The angle (degrees) between the two sides at each vertex of a closed ring, whichever
    side the region is on, and whether it makes a sharp corner (:data:`SHARP_CORNER`)."""
    v = ring[:-1]
    e_in, e_out = v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    angle = np.degrees(np.arctan2(np.abs(cross), -(e_in * e_out).sum(axis=1)))
    return angle, angle < SHARP_CORNER


def mesh_region(
    region: shapely.Polygon | shapely.MultiPolygon, size: float, scheme: str = "pieces", smooth: Any = True
) -> QuadMesh:
    """Mesh a region with holes and concave corners; no quad edge longer than ``size``.

    Point and edge sets: ``"side_i"`` for side ``i`` of the exterior (counter-clockwise
    from its first vertex), ``"hole{j}_side_i"`` for the holes' sides (clockwise, the
    region on the left), prefixed ``"part{p}_"`` for each polygon of a MultiPolygon.
    """

    all_points, all_quads, all_boundary = [], [], []
    point_sets: dict[str, NDArray[np.int64]] = {}
    cell_sets: dict[str, NDArray[np.int64]] = {}
    offset = n_quads = 0
    coords = shapely.get_coordinates(region)
    origin = coords.min(axis=0)
    given = _rings(region)
    # Where rings touch, the point is a vertex of each (so a node of each), shared: by
    # one node within a part, and merged across parts below.
    touched, side_of, inside, between = _with_touch_points(given, tol.REL_LENGTH * tol.model_scale(coords))
    n_parts = len(given)
    for p, part in enumerate(touched):
        rings = [r - origin for r in part]
        fm, loops, sides, missing, tried = _mesh_part(rings, size, scheme, smooth, p in inside)
        if fm is None:
            raise _unrecovered(p, n_parts, rings, loops, missing, size, origin, side_of[p], tried)
        nb = sum(len(c) for c, _ in loops)
        node = fm.coarse_node if fm.coarse_node is not None else np.arange(nb)
        first_mid = fm.n_boundary - nb  # the midpoints follow the (distinct) coarse nodes
        prefix = f"part{p}_" if n_parts > 1 else ""
        base = 0
        for r, ((coarse, _mid), side) in enumerate(zip(loops, sides, strict=True)):
            m = len(coarse)
            # Boundary nodes along the ring: coarse node i, midpoint i, coarse node i + 1 ...
            ids = np.empty(2 * m, dtype=np.int64)
            ids[0::2] = node[base + np.arange(m)]
            ids[1::2] = first_mid + base + np.arange(m)
            user_side = side_of[p][r][side]  # a touching point splits a side in two: one set
            for s in range(len(given[p][r]) - 1):
                seg = np.flatnonzero(user_side == s)
                lo, hi = 2 * seg[0], 2 * seg[-1] + 2
                nodes = np.concatenate([ids, ids[:1]])[lo : hi + 1]
                name = f"side_{s}" if r == 0 else f"hole{r - 1}_side_{s}"
                point_sets[prefix + name] = nodes + offset
            base += m
        if n_parts > 1:
            cell_sets[f"part{p}"] = n_quads + np.arange(len(fm.quads))
        all_points.append(fm.points + origin)
        all_quads.append(fm.quads + offset)
        all_boundary.append(offset + np.arange(fm.n_boundary))
        offset += len(fm.points)
        n_quads += len(fm.quads)
    points = np.concatenate(all_points)
    quads = np.concatenate(all_quads)
    if between:
        # Parts touching at a point each have a node there, at exactly the same
        # coordinates (the same vertex, shifted the same way): one node.
        points, remap = _merge_equal(points, np.concatenate(all_boundary))
        quads = remap[quads]
        point_sets = {k: remap[v] for k, v in point_sets.items()}
    edge_sets = {k: np.stack([v[:-1], v[1:]], axis=1) for k, v in point_sets.items()}
    return QuadMesh(
        points=points,
        quads=quads,
        point_sets=point_sets,
        edge_sets=edge_sets,
        cell_sets=cell_sets,
        region=region,
        scheme=scheme,
    )


def _unrecovered(
    p: int,
    n_parts: int,
    rings: list[NDArray[np.float64]],
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    missing: NDArray[np.int64],
    size: float,
    origin: NDArray[np.float64],
    side_of: list[NDArray[np.int64]],
    tried: str,
) -> DomainError:
    """The error for boundary segments the triangulation could not recover after
    ``tried``, naming the feature that hides them: a tiny hole, a sharp corner or a
    narrow gap, with where it is (the user's vertex index and coordinates)."""
    where = f"part {p}: " if n_parts > 1 else ""
    coarse = [c for c, _ in loops]
    starts = np.cumsum([0] + [len(c) for c in coarse])
    ring_of = np.searchsorted(starts, missing, side="right") - 1
    ends = [
        (coarse[r][s - starts[r]], coarse[r][(s - starts[r] + 1) % len(coarse[r])])
        for s, r in zip(missing.tolist(), ring_of.tolist(), strict=True)
    ]
    mids = np.array([0.5 * (a + b) for a, b in ends]).reshape(-1, 2)

    def at(xy: NDArray[np.float64]) -> str:
        x, y = xy + origin
        return f"(x={x:.6g}, y={y:.6g})"

    # A tiny loop holding a missed segment.
    for r in np.unique(ring_of).tolist():
        c = coarse[r]
        across = float((c.max(axis=0) - c.min(axis=0)).max())
        if across < TINY_LOOP * size:
            name = _ring_name(p, r, n_parts) if r else (f"part {p}" if n_parts > 1 else "the polygon")
            return DomainError(
                f"{name} is {across:.3g} across at {at(0.5 * (c.min(axis=0) + c.max(axis=0)))}, "
                f"{size / across:.3g} times smaller than size={size:.6g}: the triangulation cannot recover "
                f"its boundary ({tried}); use a smaller size, or leave it out"
            )
    # The sharpest corner near the missed segments, among the user's vertices (a touching
    # point put into a side is not one).
    best = None
    for r, ring in enumerate(rings):
        v = ring[:-1]
        angle, _ = _sharp_corners(ring)
        user = np.r_[True, side_of[r][1:] != side_of[r][:-1]]
        d = np.hypot(*(v[:, None, :] - mids[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        near = np.flatnonzero(user & (angle < SHARP_CORNER) & (d <= 4.0 * size))
        if near.size:
            i = int(near[np.argmin(angle[near])])
            if best is None or angle[i] < best[0]:
                best = (float(angle[i]), r, int(side_of[r][i]), v[i])
    if best is not None:
        angle, r, i, xy = best
        return DomainError(
            f"the triangulation cannot recover the boundary at the sharp corner at vertex {i} of "
            f"{_ring_name(p, r, n_parts)} {at(xy)}, where its sides meet at {angle:.3g} deg ({tried}); "
            f"use a smaller size than {size:.6g} there, or blunt the corner"
        )
    # A narrow gap: the nearest boundary node, off the missed segment's own side.
    allc = np.concatenate(coarse)
    gap, at_xy = np.inf, mids[0] if len(mids) else allc[0]
    for (a, b), m in zip(ends, mids, strict=True):
        d = np.hypot(*(allc - m).T)
        d[(np.hypot(*(allc - a).T) == 0) | (np.hypot(*(allc - b).T) == 0)] = np.inf
        if float(d.min()) < gap:
            gap, at_xy = float(d.min()), m
    return DomainError(
        f"{where}the triangulation cannot recover the boundary near {at(at_xy)} ({tried}): another part "
        f"of the boundary comes within {gap:.3g} there, {size / gap:.3g} times narrower than "
        f"size={size:.6g}; use a smaller size"
    )


def _mesh_part(
    rings: list[NDArray[np.float64]], size: float, scheme: str, smooth: Any, shared: bool
) -> tuple[Any, list[Any], list[NDArray[np.int64]], NDArray[np.int64], str]:
    """Mesh one part bounded by ``rings``: its face mesh, loops and the ring side of each
    loop segment; or ``None``, the loops of the last try, the segments it missed and what
    was tried."""
    from cadquad._general import MissingSegments, mesh_loops

    factors = [np.ones(len(r) - 1, dtype=np.int64) for r in rings]
    # The last try's loops with the segments it missed (for the message if all fail).
    report: tuple[list[Any], list[NDArray[np.int64]], NDArray[np.int64]] = (
        [],
        [],
        np.zeros(0, dtype=np.int64),
    )
    tried = "8 tries"

    def attempt(loops: list[Any], sides: list[NDArray[np.int64]], check: bool) -> Any:
        nonlocal report
        try:
            fm = mesh_loops(loops, size, smooth=smooth, merge=scheme == "pieces", shared=shared)
        except MissingSegments as exc:
            report = (loops, sides, exc.segments)
            return None
        return fm if not check or _face_valid(fm, rings) else False

    for _attempt in range(8):
        loops, sides = [], []
        for ring, factor in zip(rings, factors, strict=True):
            coarse, mid, side = _ring_loop(ring, size, factor)
            loops.append((coarse, mid))
            sides.append(side)
        fm = attempt(loops, sides, check=False)
        if fm is not None:
            return fm, loops, sides, report[2], ""
        # Other boundary nodes hide these segments from the triangulation (a narrow gap):
        # divide their sides finer and mesh again.
        starts = np.cumsum([0] + [len(c) for c, _ in loops])
        hit = {
            (r, int(sides[r][s_idx - starts[r]]))
            for s_idx in report[2]
            for r in [int(np.searchsorted(starts, s_idx, side="right") - 1)]
        }
        for r, side_index in hit:  # each side once, however many of its segments
            factors[r][side_index] *= 2
        if max(int(f.max()) for f in factors) > 64:
            tried = "sides divided 64 times finer"
            break
    # Sides divided evenly and independently were not recovered. At sharp corners, divide
    # the two sides alike (nodes paired across the corner), evenly finer each try. A mesh
    # from these divisions is checked (their nodes can sit very close across a gap).
    sharp = [_sharp_corners(ring)[1] for ring in rings]
    if any(c.any() for c in sharp):
        tried += ", then sides divided alike at sharp corners"
        for factor in (1, 2, 4, 8):
            loops, sides = [], []
            for ring, corners in zip(rings, sharp, strict=True):
                coarse, mid, side = _matched_loop(ring, size, corners, factor)
                loops.append((coarse, mid))
                sides.append(side)
            fm = attempt(loops, sides, check=True)
            if fm:
                return fm, loops, sides, report[2], ""
    # Then, from the even division: a node at the foot of every boundary node that keeps
    # a segment out (a narrow gap, a sliver, a sharp corner), round after round.
    tried += ", then nodes paired across narrow gaps"
    loops, sides = [], []
    for ring in rings:
        coarse, mid, side = _ring_loop(ring, size)
        loops.append((coarse, mid))
        sides.append(side)
    cap = PAIRING_NODES * sum(len(c) for c, _ in loops)
    for _try in range(4):
        for _round in range(PAIRING_ROUNDS):  # until no node keeps a segment out (cheap: no meshing)
            loops, sides, added = _paired_loops(rings, loops, sides, size)
            if not added or sum(len(c) for c, _ in loops) > cap:
                break
        fm = attempt(loops, sides, check=True)
        if fm:
            return fm, loops, sides, report[2], ""
        if fm is False or not added:
            # A broken mesh (nodes paired too closely), or nothing left to pair (the
            # interior nodes or Qhull keep the segments out): no use pairing more.
            break
    loops, sides, missing = report
    return None, loops, sides, missing, tried


def _face_valid(fm: Any, rings: list[NDArray[np.float64]]) -> bool:
    """Whether a part's mesh from a fallback division (nodes paired or divided alike, on
    faces whose first tries failed) keeps every invariant: such nodes can sit very close
    across a gap, and a mesh that breaks there is refused rather than returned."""
    part = shapely.Polygon(rings[0], rings[1:])
    return not QuadMesh(fm.points, fm.quads, region=part)._problems()


def _merge_equal(
    points: NDArray[np.float64], candidates: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """``points`` with the ``candidates`` at exactly equal coordinates made one node, and
    the new index of every old node."""
    xy = points[candidates] + 0.0  # -0.0 and 0.0 are the same place
    _, first, inv = np.unique(xy, axis=0, return_index=True, return_inverse=True)
    target = np.arange(len(points))
    target[candidates] = candidates[first[inv.ravel()]]
    keep = target == np.arange(len(points))
    new = np.cumsum(keep) - 1
    return points[keep], new[target]


def size_for_divisions(region: shapely.Polygon | shapely.MultiPolygon, divisions: int) -> float:
    """The size that divides the region's longest side into ``divisions`` edges."""
    longest = 0.0
    polys = list(region.geoms) if isinstance(region, shapely.MultiPolygon) else [region]
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            longest = max(longest, float(np.hypot(*np.diff(c, axis=0).T).max()))
    return longest / divisions


def default_size(region: shapely.Polygon | shapely.MultiPolygon) -> float:
    """Size used when none is given: a twentieth of the bounding box's diagonal."""
    x0, y0, x1, y1 = region.bounds
    return math.hypot(x1 - x0, y1 - y0) / 20.0
