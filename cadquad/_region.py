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
from cadquad.errors import DegenerateDomainError, DomainError, MeshTooLargeError, SelfIntersectionError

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


def mesh_region(
    region: shapely.Polygon | shapely.MultiPolygon, size: float, scheme: str = "pieces", smooth: Any = True
) -> QuadMesh:
    """Mesh a region with holes and concave corners; no quad edge longer than ``size``.

    Point and edge sets: ``"side_i"`` for side ``i`` of the exterior (counter-clockwise
    from its first vertex), ``"hole{j}_side_i"`` for the holes' sides (clockwise, the
    region on the left), prefixed ``"part{p}_"`` for each polygon of a MultiPolygon.
    """
    from cadquad._general import MissingSegments, mesh_loops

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
        factors = [np.ones(len(r) - 1, dtype=np.int64) for r in rings]
        for _attempt in range(8):
            loops, sides = [], []
            for ring, factor in zip(rings, factors, strict=True):
                coarse, mid, side = _ring_loop(ring, size, factor)
                loops.append((coarse, mid))
                sides.append(side)
            try:
                fm = mesh_loops(loops, size, smooth=smooth, merge=scheme == "pieces", shared=p in inside)
                break
            except MissingSegments as exc:
                # Other boundary nodes hide these segments from the triangulation (a
                # narrow gap): divide their sides finer and mesh again.
                starts = np.cumsum([0] + [len(c) for c, _ in loops])
                hit = {
                    (r, int(sides[r][s_idx - starts[r]]))
                    for s_idx in exc.segments
                    for r in [int(np.searchsorted(starts, s_idx, side="right") - 1)]
                }
                for r, side_index in hit:  # each side once, however many of its segments
                    factors[r][side_index] *= 2
                if max(int(f.max()) for f in factors) > 64:
                    raise MeshTooLargeError(
                        f"polygon {p}: the triangulation cannot recover its boundary unless sides are "
                        f"divided more than 64 times finer than size={size!r} asks (a gap or sliver "
                        "far narrower than the size); use a smaller size"
                    ) from None
        else:
            raise DomainError(
                f"could not recover the boundary of polygon {p}: a gap narrower than the tolerance?"
            )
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
