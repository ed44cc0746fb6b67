"""The pieces scheme's checks of a region's sides: too short to halve (refused before
meshing), too short to mesh, too near another side, and elements a few ulps long (named
when the mesh fails validation)."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from cadquad._base.tolerance import TOL, model_scale
from cadquad.domains.region import ring_arrays, ring_name
from cadquad.domains.sizing import Field
from cadquad.errors import DegenerateDomainError, DomainError, InvalidMeshError

__all__ = [
    "check_halvable",
    "refuse_invalid",
    "refuse_tiny_side",
    "refuse_narrow_gap",
    "refuse_ulp_sized",
    "sizes_at",
]


def check_halvable(region: shapely.Polygon | shapely.MultiPolygon) -> None:
    """Refuse a side too short to halve: every coarse segment of the pieces gets a node at
    its midpoint, and :meth:`QuadMesh.validate` takes nodes closer than ``TOL.length`` times
    the model's size in both coordinates for one node. A side under twice that (in x and in
    y) is accepted as a side, but its midpoint would coincide with its ends. Far from the
    origin the floor is the coordinates' own rounding (``TOL.rounding_ulps`` of the largest):
    a side of a few ulps has no midpoint float64 can hold apart from its ends."""
    xy = shapely.get_coordinates(region)
    reach = float(np.abs(xy).max(initial=0.0))
    eps = max(TOL.length * model_scale(xy), TOL.rounding_ulps * float(np.finfo(np.float64).eps) * reach)
    rings = ring_arrays(region)
    for p, part in enumerate(rings):  # a loop over rings: their sides are vectorized
        for r, ring in enumerate(part):
            extent = np.abs(np.diff(ring, axis=0)).max(axis=1)
            short = np.flatnonzero(extent < 2.0 * eps)
            if short.size:
                i = int(short[0])
                x, y = ring[i]
                raise DegenerateDomainError(
                    f"{ring_name(p, r, len(rings))}: side {i} from (x={x:.6g}, y={y:.6g}) is "
                    f"{float(np.hypot(*(ring[i + 1] - ring[i]))):.3g} long, too short to halve: its "
                    f"midpoint node would coincide with its ends (nodes closer than {eps:.3g} are one: the "
                    "model's size or, this far from the origin, float64's rounding); "
                    f"make it at least {2.0 * eps:.3g} long in x or y, or remove a vertex"
                )


def refuse_tiny_side(
    region: shapely.Polygon | shapely.MultiPolygon, size: float | Field, problems: list[str]
) -> None:
    """When the pieces' mesh is not valid and the region has a side under ``TOL.tiny_side``
    times the size, a :class:`DegenerateDomainError` naming that side (the known limit:
    near-duplicate vertices), instead of the "please report it" of an unknown failure."""
    rings = ring_arrays(region)
    for p, part in enumerate(rings):  # a loop over rings: their sides are vectorized
        for r, ring in enumerate(part):
            length = np.hypot(*np.diff(ring, axis=0).T)
            local = sizes_at(size, 0.5 * (ring[1:] + ring[:-1]))
            i = int(np.argmin(length / local))
            if length[i] < TOL.tiny_side * local[i]:
                x, y = ring[i]
                raise DegenerateDomainError(
                    f"{ring_name(p, r, len(rings))}: side {i} from (x={x:.6g}, y={y:.6g}) is "
                    f"{length[i]:.3g} long, {length[i] / local[i]:.2g} of the size: the pieces cannot make "
                    f"quads at it without a flat corner ({problems[0]}); remove one of its two vertices"
                )


def refuse_narrow_gap(
    region: shapely.Polygon | shapely.MultiPolygon, size: float | Field, problems: list[str]
) -> None:
    """When the pieces' mesh is not valid and a vertex comes within ``TOL.tiny_side`` times
    the size of a side of its part without touching it (another ring's, or a far side of
    its own: the two sides of a slit), a :class:`DomainError` naming the gap, instead of
    the "please report it" of an unknown failure: the quads across the gap get a flat
    corner, or their midpoints coincide with their corners. Rings touching exactly are not
    a gap; nor are two parts (each is meshed on its own)."""
    rings = ring_arrays(region)
    flat = [(p, r, ring) for p, part in enumerate(rings) for r, ring in enumerate(part)]
    n_side = np.array([len(ring) - 1 for _, _, ring in flat])
    ring_of = np.repeat(np.arange(len(flat)), n_side)
    index = np.concatenate([np.arange(n) for n in n_side])
    a = np.concatenate([ring[:-1] for _, _, ring in flat])
    b = np.concatenate([ring[1:] for _, _, ring in flat])
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    points = shapely.points(a)  # vertex i of a ring starts its side i
    local = sizes_at(size, a)
    vi, si = shapely.STRtree(lines).query(points, predicate="dwithin", distance=TOL.tiny_side * local)
    n = n_side[ring_of[vi]]
    own = (ring_of[vi] == ring_of[si]) & ((index[si] == index[vi]) | (index[si] == (index[vi] - 1) % n))
    part = np.array([p for p, _, _ in flat])
    apart = part[ring_of[vi]] != part[ring_of[si]]  # parts are meshed each on its own: no quad across
    vi, si = vi[~own & ~apart], si[~own & ~apart]
    d = shapely.distance(points[vi], lines[si])
    keep = d > 0.0  # a vertex on the side: the rings touch there, the mesh shares a node
    vi, si, d = vi[keep], si[keep], d[keep]
    if not len(vi):
        return
    k = int(np.argmin(d / local[vi]))
    v, s = int(vi[k]), int(si[k])
    x, y = a[v]
    vertex_ring = ring_name(*flat[ring_of[v]][:2], len(rings))
    side_ring = ring_name(*flat[ring_of[s]][:2], len(rings))
    raise DomainError(
        f"{vertex_ring} vertex {int(index[v])} at (x={x:.6g}, y={y:.6g}) is {d[k]:.3g} from side "
        f"{int(index[s])} of {side_ring}, {d[k] / local[v]:.2g} of the size: the pieces cannot make quads "
        f"across so narrow a gap ({problems[0]}); widen it to at least {TOL.tiny_side * local[v]:.3g}, "
        "or close it (make the two touch)"
    )


def refuse_ulp_sized(points: np.ndarray, edges: np.ndarray, problems: list[str]) -> None:
    """When the pieces' mesh is not valid and its shortest edge is under ``TOL.element_ulps``
    ulps of its largest coordinate, a :class:`DegenerateDomainError` naming the numbers: far
    from the origin a size a few ulps long leaves float64 no room to keep quads' corners
    turning the right way (as the paper's schemes refuse such quads before meshing)."""
    if not len(edges):
        return
    reach = float(np.abs(points).max(initial=0.0))
    ulp = float(np.finfo(np.float64).eps) * reach
    shortest = float(np.hypot(*(points[edges[:, 0]] - points[edges[:, 1]]).T).min())
    if shortest < TOL.element_ulps * ulp:
        raise DegenerateDomainError(
            f"the mesh's edges come down to {shortest:.3g} long, under {TOL.element_ulps:g} ulps of float64 "
            f"this far from the origin ({ulp:.3g} at {reach:.3g}), where rounding turns quads' corners "
            f"({problems[0]}); move the region nearer the origin, or use a larger size"
        )


def refuse_invalid(
    region: shapely.Polygon | shapely.MultiPolygon, size: float | Field, out: Any, what: str
) -> None:
    """Never hand out a mesh that ``validate()`` rejects: when ``out`` has problems, the
    known limits by name (a tiny side, a narrow gap, ulp-sized elements), else an
    :class:`InvalidMeshError` ("please report it") listing them; ``what``: the size, said."""
    problems = out._problems()
    if problems:
        refuse_tiny_side(region, size, problems)
        refuse_narrow_gap(region, size, problems)
        refuse_ulp_sized(out.points, out.edges, problems)
        raise InvalidMeshError(
            f"cadquad could not mesh this region validly {what} (please report it); " + "; ".join(problems)
        )


def sizes_at(size: float | Field, xy: np.ndarray) -> np.ndarray:
    """The size at points ``xy``: a constant's, or the field's values."""
    return size(xy) if isinstance(size, Field) else np.full(len(xy), float(size))
