"""Plain planar regions: non-convex polygons and polygons with holes (shapely input).

Each straight side is divided into ``m`` equal coarse segments, ``m`` the fewest
with segments no longer than ``2 size``, and each coarse segment's midpoint is a
node too; :func:`cadquad._general.mesh_loops` does the rest.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad import _tolerance as tol
from cadquad._mesh import QuadMesh
from cadquad.errors import DegenerateDomainError, DomainError, MeshTooLargeError, SelfIntersectionError

__all__ = ["as_region", "mesh_region", "GENERAL_SCHEMES"]

#: Schemes for any planar region: ``"pieces"`` merges Delaunay triangles into
#: quadrilaterals where that gives good pieces; ``"triangles"`` keeps every
#: triangle (the earlier paper's fan, generalised to a triangulation).
GENERAL_SCHEMES = ("pieces", "triangles")


def as_region(domain: Any) -> shapely.Polygon | shapely.MultiPolygon:
    """A valid shapely (Multi)Polygon, exterior counter-clockwise and holes clockwise.

    Raises
    ------
    DomainError
        Empty, zero-area, non-finite or self-intersecting input, naming the problem.
    """
    if isinstance(domain, shapely.geometry.base.BaseGeometry):
        geom = domain
    else:
        try:
            v = np.array(domain, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise DomainError(f"expected a sequence of (x, y) vertices or a shapely Polygon: {exc}") from None
        if v.ndim != 2 or v.shape[1] != 2:
            raise DomainError(f"expected a sequence of (x, y) vertices, got an array of shape {v.shape}")
        geom = shapely.Polygon(v)
    if not isinstance(geom, (shapely.Polygon, shapely.MultiPolygon)):
        raise DomainError(f"expected a shapely Polygon or MultiPolygon, got a {geom.geom_type}")
    if geom.is_empty:
        raise DegenerateDomainError("the polygon is empty")
    coords = shapely.get_coordinates(geom)
    if not np.isfinite(coords).all():
        raise DegenerateDomainError("the polygon has a non-finite coordinate")
    if not geom.is_valid:
        raise SelfIntersectionError(f"the polygon is not valid: {shapely.is_valid_reason(geom)}")
    scale = tol.model_scale(coords)
    if geom.area <= (tol.REL_LENGTH * scale) ** 2:
        raise DegenerateDomainError(f"the polygon has zero area ({geom.area:.3g})")
    return shapely.orient_polygons(geom)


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

    polys = list(region.geoms) if isinstance(region, shapely.MultiPolygon) else [region]
    all_points, all_quads = [], []
    point_sets: dict[str, NDArray[np.int64]] = {}
    cell_sets: dict[str, NDArray[np.int64]] = {}
    offset = n_quads = 0
    origin = shapely.get_coordinates(region).min(axis=0)
    for p, poly in enumerate(polys):
        rings = [np.asarray(poly.exterior.coords) - origin] + [
            np.asarray(r.coords) - origin for r in poly.interiors
        ]
        factors = [np.ones(len(r) - 1, dtype=np.int64) for r in rings]
        for _attempt in range(8):
            loops, sides = [], []
            for ring, factor in zip(rings, factors, strict=True):
                coarse, mid, side = _ring_loop(ring, size, factor)
                loops.append((coarse, mid))
                sides.append(side)
            try:
                fm = mesh_loops(loops, size, smooth=smooth, merge=scheme == "pieces")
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
        prefix = f"part{p}_" if len(polys) > 1 else ""
        base = 0
        for r, ((coarse, _mid), side) in enumerate(zip(loops, sides, strict=True)):
            m = len(coarse)
            # Boundary nodes along the ring: coarse node i, midpoint i, coarse node i + 1 ...
            ids = np.empty(2 * m, dtype=np.int64)
            ids[0::2] = base + np.arange(m)
            ids[1::2] = nb + base + np.arange(m)
            for s in range(int(side.max()) + 1):
                seg = np.flatnonzero(side == s)
                lo, hi = 2 * seg[0], 2 * seg[-1] + 2
                nodes = np.concatenate([ids, ids[:1]])[lo : hi + 1]
                name = f"side_{s}" if r == 0 else f"hole{r - 1}_side_{s}"
                point_sets[prefix + name] = nodes + offset
            base += m
        if len(polys) > 1:
            cell_sets[f"part{p}"] = n_quads + np.arange(len(fm.quads))
        all_points.append(fm.points + origin)
        all_quads.append(fm.quads + offset)
        offset += len(fm.points)
        n_quads += len(fm.quads)
    points = np.concatenate(all_points)
    quads = np.concatenate(all_quads)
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
