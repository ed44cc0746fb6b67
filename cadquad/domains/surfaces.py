"""Exact distances to CAD faces and edges of the common kinds, in numpy: :class:`~cadquad.domains.sizing.Refine`
near a large face or a long edge without a k-d tree of its samples.

A k-d tree of points sampled on a surface is slow for the points a mesh asks about: a point
inside a cylinder of samples, or at the centre of a circle of them, is about as far from
thousands of them, and the tree visits them all (``flange_hex.step`` refined near its outer
wall: 41,000 samples, 7 s of the mesh's 9 s in the tree). These are measured exactly instead:

- a **line** segment: the nearest point of the segment;
- a **circle** (an arc or a whole one) and a **cylinder** whose face is a whole rectangle
  of its ``(angle, height)`` parameters (checked: its area is the rectangle's,
  ``radius * angle * height``; a wall with a hole cut in it is not): the nearest point
  has the nearest angle of the range and the nearest height, since the squared distance
  ``rho^2 + R^2 - 2 rho R cos(dphi) + dz^2`` separates (a circle: a cylinder of height 0);
- a **plane**: over the face (its region in its plane: the tessellation, united) the
  height; beside it, the nearest of its edges (each exact as above; a face with an edge
  of another kind: the distance to the region, shapely's, and the height). The region is
  the face up to the tessellation's tolerance ``tol``: so is the distance.

Other faces and edges (cones, spheres, tori, B-splines, a trimmed cylinder) are sampled
as before.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["Arc", "Segment", "Plane", "exact_face", "exact_edge", "nearest"]

#: A cylinder face counts as a whole parameter rectangle when its area is the rectangle's
#: to this relative tolerance (a hole cut in the wall takes away more).
AREA_MATCH = 1e-6

#: Points measured at once: the arrays of a block stay in the cache (an edge divided for a
#: small size asks about millions of points; whole, each feature's pass is memory-bound).
BLOCK = 1 << 15

#: A plane's region is tessellated within at least this fraction of the face's diagonal.
REGION_FLOOR = 1e-5


class Segment:
    """A straight segment from ``start`` along the unit ``direction`` for ``length``."""

    def __init__(self, start: NDArray[np.float64], direction: NDArray[np.float64], length: float) -> None:
        self.start, self.direction, self.length = start, direction, length
        self.box = _box(np.stack([start, start + length * direction]))

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """The distance from each of ``points`` ``(N, 3)`` to the segment."""
        rel = points - self.start
        t = np.clip(rel @ self.direction, 0.0, self.length)
        rel -= t[:, None] * self.direction  # (in place: an edge's millions of points)
        return np.sqrt(np.einsum("ij,ij->i", rel, rel))


class Arc:
    """A cylinder patch: angles ``a0 .. a1`` (from the frame's ``x`` towards ``y``) and
    heights ``z0 .. z1`` along its ``z`` at ``radius`` from the axis through ``origin``;
    a circle or an arc when ``z0 == z1 == 0``. ``axes``: the frame's rows ``x, y, z``."""

    def __init__(
        self,
        origin: NDArray[np.float64],
        axes: NDArray[np.float64],
        radius: float,
        bounds: tuple[float, float, float, float],
    ) -> None:
        self.origin, self.axes, self.radius, self.bounds = origin, axes, radius, bounds
        corners = np.array(
            [[x, y, z] for x in (-radius, radius) for y in (-radius, radius) for z in bounds[2:]]
        )
        self.box = _box(origin + corners @ axes)  # (the whole cylinder's: at least the patch's)

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """The distance from each of ``points`` ``(N, 3)`` to the patch."""
        local = (points - self.origin) @ self.axes.T
        x, y, z = local[:, 0], local[:, 1], local[:, 2]
        a0, a1, z0, z1 = self.bounds
        rho, phi = np.hypot(x, y), np.arctan2(y, x)
        span = a1 - a0
        past = np.mod(phi - a0, 2.0 * math.pi)  # the angle past the range's start, 0 .. 2 pi
        # Inside the range: the angle itself; else the nearer end (angles around the circle).
        off = np.where(past <= span, 0.0, np.minimum(past - span, 2.0 * math.pi - past))
        dz = z - np.clip(z, z0, z1)
        r = self.radius
        return np.sqrt(np.maximum(rho**2 + r**2 - 2.0 * rho * r * np.cos(off), 0.0) + dz**2)


class Plane:
    """A planar face: its ``region`` (shapely, in the frame's ``x, y``) and, when all are
    of an exact kind, its ``edges`` (:class:`Segment`, :class:`Arc`)."""

    def __init__(
        self, origin: NDArray[np.float64], axes: NDArray[np.float64], region: Any, edges: list[Any] | None
    ) -> None:
        self.origin, self.axes, self.region, self.edges = origin, axes, region, edges
        shapely.prepare(region)
        x0, y0, x1, y1 = region.bounds
        self.box = _box(origin + np.array([[x0, y0, 0], [x0, y1, 0], [x1, y0, 0], [x1, y1, 0]]) @ axes)

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """The distance from each of ``points`` ``(N, 3)`` to the face."""
        local = (points - self.origin) @ self.axes.T
        x, y, z = local[:, 0], local[:, 1], local[:, 2]
        d = np.abs(z)
        out = ~shapely.contains_xy(self.region, x, y)
        if self.edges is not None:  # beside the face: its nearest edge
            if out.any():
                d[out] = np.min([e.distance(points[out]) for e in self.edges], axis=0)
        else:
            d[out] = np.hypot(z[out], shapely.distance(shapely.points(x[out], y[out]), self.region))
        return d


def _box(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """The axis-aligned box ``(2, 3)`` of ``points``: its lower and upper corners."""
    return np.stack([points.min(axis=0), points.max(axis=0)])


def _vec(d: Any) -> list[float]:
    return [d.X(), d.Y(), d.Z()]


def _frame(ax: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    o = np.array(_vec(ax.Location()))
    return o, np.array([_vec(ax.XDirection()), _vec(ax.YDirection()), _vec(ax.Direction())])


def exact_edge(edge: Any) -> Segment | Arc | None:
    """The exact distance to a build123d ``edge`` if it is a line or a circle; else ``None``."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAbs import GeomAbs_CurveType

    curve = BRepAdaptor_Curve(edge.wrapped)  # the edge's parameter range, its placement
    kind = curve.GetType()
    u0, u1 = float(curve.FirstParameter()), float(curve.LastParameter())
    if kind == GeomAbs_CurveType.GeomAbs_Line:
        line = curve.Line().Position()
        d = np.array(_vec(line.Direction()))
        return Segment(np.array(_vec(line.Location())) + u0 * d, d, u1 - u0)
    if kind == GeomAbs_CurveType.GeomAbs_Circle and 0.0 < u1 - u0 <= 2.0 * math.pi + 1e-12:
        circ = curve.Circle()
        o, axes = _frame(circ.Position())
        return Arc(o, axes, float(circ.Radius()), (u0, u1, 0.0, 0.0))
    return None


def exact_face(face: Any, tol: float) -> Arc | Plane | None:
    """The exact distance to a build123d ``face`` if it is a plane (its region within
    ``tol``, or :data:`REGION_FLOOR` of its diagonal if more) or a whole cylinder
    rectangle; else ``None`` (the face is sampled)."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType

    surf = BRepAdaptor_Surface(face.wrapped)  # the face's parameter range, its placement
    kind = surf.GetType()
    area = float(face.area)
    if kind == GeomAbs_SurfaceType.GeomAbs_Cylinder:
        cyl = surf.Cylinder()
        r = float(cyl.Radius())
        u0, u1 = float(surf.FirstUParameter()), float(surf.LastUParameter())
        v0, v1 = float(surf.FirstVParameter()), float(surf.LastVParameter())
        whole = abs(r * (u1 - u0) * (v1 - v0) - area) <= AREA_MATCH * area
        if not (0.0 < u1 - u0 <= 2.0 * math.pi + 1e-12) or not whole:
            return None
        o, axes = _frame(cyl.Position())
        return Arc(o, axes, r, (u0, u1, min(v0, v1), max(v0, v1)))
    if kind == GeomAbs_SurfaceType.GeomAbs_Plane:
        o, axes = _frame(surf.Plane().Position())
        # (OpenCascade refuses a tolerance near its confusion; a region that fine is moot.)
        vs, tris = face.tessellate(max(tol, REGION_FLOOR * float(face.bounding_box().diagonal)))
        if not tris:
            return None
        uv = (np.asarray([tuple(v) for v in vs]) - o) @ axes[:2].T
        region = shapely.union_all(shapely.polygons(uv[np.asarray(tris)]))
        # The tessellation covers the face up to its curved sides' chords: about its area.
        if abs(float(region.area) - area) > 0.05 * area:
            return None
        edges = [exact_edge(e) for e in face.edges()]  # a loop over the face's CAD edges
        return Plane(o, axes, region, None if any(e is None for e in edges) else edges)
    return None


def nearest(features: list[Any], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """The distance from each of ``points`` ``(N, 3)`` to the nearest of ``features``
    (:class:`Segment`, :class:`Arc`, :class:`Plane`), in blocks of :data:`BLOCK` points;
    a feature whose box is farther from a block's box than the block's farthest distance
    so far is not measured for it (a box's edges: most are far from a block of one)."""
    p = np.asarray(points, dtype=np.float64)
    d = np.empty(len(p))
    boxes = np.stack([f.box for f in features])  # (F, 2, 3)
    for i in range(0, len(p), BLOCK):  # a loop over blocks of points, each vectorized
        block = p[i : i + BLOCK]
        lo, hi = block.min(axis=0), block.max(axis=0)
        gap = np.linalg.norm(np.maximum(0.0, np.maximum(boxes[:, 0] - hi, lo - boxes[:, 1])), axis=1)
        order = np.argsort(gap, kind="stable")
        best = features[order[0]].distance(block)
        for k in order[1:].tolist():  # a loop over the features, nearest box first
            if gap[k] > best.max():
                break
            best = np.minimum(best, features[k].distance(block))
        d[i : i + BLOCK] = best
    return d
