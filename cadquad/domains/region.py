"""General regions: shapely polygons with holes, several parts, concave corners, validated.

:func:`as_region` checks what the general schemes mesh (a vertex list or a shapely
``Polygon`` / ``MultiPolygon``) and orients it; :func:`ring_arrays` and :func:`contacts` are
what the pieces scheme reads of it (where rings touch, they share a node).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL, model_scale
from cadquad.domains.polygon import coordinates
from cadquad.errors import DegenerateDomainError, DomainError, SelfIntersectionError
from cadquad.kernels.scale import scaled_geometry, scaled_reason, unit_exponent

__all__ = ["as_region", "ring_arrays", "contacts", "ring_name", "Contacts"]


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
    scale = model_scale(shapely.get_coordinates(work))
    if work.area <= (TOL.length * scale) ** 2:
        raise DegenerateDomainError(f"the polygon has zero area ({np.ldexp(work.area, -2 * e):.3g})")
    rings = ring_arrays(work)
    delta = TOL.length * scale
    n_parts = len(rings)
    for p, part in enumerate(rings):  # a loop over rings: their sides are vectorized
        for r, ring in enumerate(part):
            length = np.hypot(*np.diff(ring, axis=0).T)
            short = np.flatnonzero(length <= delta)
            if short.size:
                i = int(short[0])
                x, y = np.ldexp(ring[i], -e)
                raise DegenerateDomainError(
                    f"{ring_name(p, r, n_parts)}: vertices {i} and {(i + 1) % (len(ring) - 1)} coincide at "
                    f"(x={x:.6g}, y={y:.6g}): side {i} has length {np.ldexp(length[i], -e):.3g}"
                )
    near = contacts(rings, delta)
    far = ~near.touching
    if far.any():
        j = int(np.flatnonzero(far)[0])
        x, y = np.ldexp(near.point[j], -e)
        raise DomainError(
            f"{ring_name(*near.vertex_ring[j], n_parts)} vertex {int(near.vertex[j])} at (x={x:.6g}, y={y:.6g}) "
            f"is {np.ldexp(near.distance[j], -e):.3g} from {ring_name(*near.segment_ring[j], n_parts)} "
            f"without touching it (closer than the tolerance {np.ldexp(delta, -e):.3g}): make the two "
            "touch exactly or keep them apart"
        )
    # Oriented at the working scale too: the signed areas that decide it would under- or overflow.
    return scaled_geometry(shapely.orient_polygons(work), -e) if e else shapely.orient_polygons(geom)


def ring_name(part: int, ring: int, n_parts: int) -> str:
    """How messages name a ring: ``"the exterior"``, ``"hole 2"``, with ``"part 1 "`` first
    for a MultiPolygon."""
    name = "the exterior" if ring == 0 else f"hole {ring - 1}"
    return f"part {part} {name.removeprefix('the ')}" if n_parts > 1 else name


def ring_arrays(region: shapely.Polygon | shapely.MultiPolygon) -> list[list[NDArray[np.float64]]]:
    """Each part's rings (exterior first, then the holes) as closed (n + 1, 2) arrays."""
    polys = list(region.geoms) if isinstance(region, shapely.MultiPolygon) else [region]
    return [
        [np.asarray(poly.exterior.coords)[:, :2]] + [np.asarray(r.coords)[:, :2] for r in poly.interiors]
        for poly in polys
    ]


@dataclass(frozen=True)
class Contacts:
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


def contacts(rings: list[list[NDArray[np.float64]]], delta: float) -> Contacts:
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
    none = Contacts(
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
    return Contacts(
        vertex_ring=[ids[i] for i in ring_of[vi]],
        vertex=index[vi],
        point=a[vi],
        segment_ring=[ids[i] for i in ring_of[si]],
        segment=index[si],
        distance=shapely.distance(points[vi], lines[si]),
        touching=shapely.intersects(points[vi], lines[si]),
    )
