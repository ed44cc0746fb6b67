"""The pieces scheme's checks of a region's sides: too short to halve (refused before
meshing), too short to mesh, and elements a few ulps long (named when the mesh fails
validation)."""

from __future__ import annotations

import numpy as np
import shapely

from cadquad._base.tolerance import TOL, model_scale
from cadquad.domains.region import ring_arrays, ring_name
from cadquad.domains.sizing import Field
from cadquad.errors import DegenerateDomainError

__all__ = ["check_halvable", "refuse_tiny_side", "refuse_ulp_sized", "sizes_at"]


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


def sizes_at(size: float | Field, xy: np.ndarray) -> np.ndarray:
    """The size at points ``xy``: a constant's, or the field's values."""
    return size(xy) if isinstance(size, Field) else np.full(len(xy), float(size))
