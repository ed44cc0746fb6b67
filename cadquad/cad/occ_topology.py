"""The build123d / OCP adapter: an OpenCascade shape's :class:`Topology`, and :func:`mesh_shape`.

Faces, edges, planes, areas and lengths are read with OCP alone, as build123d reports
them for the same shape, bit for bit; edges are sampled on the true curve.
"""

from __future__ import annotations

import math
from functools import cache, lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.cad.faces import _check_scheme, mesh_topology
from cadquad.cad.occ import (
    _as_topods,
    _curve_param,
    _edges,
    _entities,
    _forward,
    _length,
    _occ,
    _ocp,
    _reversed,
    _wire_edges,
    _xyz,
    load_shape,
)
from cadquad.cad.topology import CadEdge, CadFace, Topology
from cadquad.errors import (
    DegenerateDomainError,
)
from cadquad.quadmesh import QuadMesh


def mesh_shape(
    obj: Any,
    *,
    size: float | None = None,
    scheme: str = "pieces",
    smooth: bool | str = True,
    strict: bool = False,
    tolerance: float | None = None,
    layers: int = 0,
) -> QuadMesh:
    """Mesh every planar face of a CAD shape; conforming across shared edges.

    Parameters
    ----------
    obj : build123d or OCP shape, or path
        See :func:`load_shape`.
    size, scheme, smooth, strict, tolerance, layers
        See :func:`mesh_topology`.

    Returns
    -------
    QuadMesh
        ``points`` (N, 3), quads counter-clockwise about each face's outward normal,
        the sets described in the module docstring, and :attr:`QuadMesh.cad`.

    Examples
    --------
    >>> import build123d as bd
    >>> m = mesh_shape(bd.Box(4, 2, 1), size=0.5)
    >>> m.points.shape[1], len(m.cad.faces), len(m.edge_sets), bool(m.is_watertight)
    (3, 6, 12, True)
    """
    _check_scheme(scheme)
    return mesh_topology(
        topology(load_shape(obj), curved_areas=False),  # the faces not meshed: not measured
        size=size,
        scheme=scheme,
        smooth=smooth,
        strict=strict,
        tolerance=tolerance,
        layers=layers,
    )


@cache
def _kinds() -> tuple[dict[Any, str], dict[Any, str]]:
    """build123d's ``geom_type`` names of OpenCascade's curve and surface types."""
    from OCP import GeomAbs as ga

    curves = {
        ga.GeomAbs_Line: "LINE",
        ga.GeomAbs_Circle: "CIRCLE",
        ga.GeomAbs_Ellipse: "ELLIPSE",
        ga.GeomAbs_Hyperbola: "HYPERBOLA",
        ga.GeomAbs_Parabola: "PARABOLA",
        ga.GeomAbs_BezierCurve: "BEZIER",
        ga.GeomAbs_BSplineCurve: "BSPLINE",
        ga.GeomAbs_OffsetCurve: "OFFSET",
        ga.GeomAbs_OtherCurve: "OTHER",
    }
    surfaces = {
        ga.GeomAbs_Plane: "PLANE",
        ga.GeomAbs_Cylinder: "CYLINDER",
        ga.GeomAbs_Cone: "CONE",
        ga.GeomAbs_Sphere: "SPHERE",
        ga.GeomAbs_Torus: "TORUS",
        ga.GeomAbs_BezierSurface: "BEZIER",
        ga.GeomAbs_BSplineSurface: "BSPLINE",
        ga.GeomAbs_SurfaceOfRevolution: "REVOLUTION",
        ga.GeomAbs_SurfaceOfExtrusion: "EXTRUSION",
        ga.GeomAbs_OffsetSurface: "OFFSET",
        ga.GeomAbs_OtherSurface: "OTHER",
    }
    return curves, surfaces


def topology(shape: Any, *, curved_areas: bool = True) -> Topology:
    """The :class:`Topology` of a shape, in build123d's order of faces, edges and vertices.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d shape
        As :func:`load_shape` gives it (a build123d shape is read through its ``wrapped``
        shape). Read with OpenCascade (OCP) alone: the faces, edges, planes, areas and
        lengths are those build123d reports for the same shape, bit for bit.
    curved_areas : bool
        Also measure the faces that are not meshed (curved: an integration over each, a
        third of the topology's area time on the corpus). When False their
        :attr:`CadFace.area` is NaN; :func:`mesh_shape` reads no such area.
    """
    _ocp()
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID, TopAbs_WIRE
    from OCP.TopExp import TopExp

    shape = _as_topods(shape)
    curve_kinds, surface_kinds = _kinds()
    faces = _entities(shape, TopAbs_FACE)
    all_edges = _edges(shape)
    vertices = _vertices(shape)
    # Keyed by hash, as build123d keys them: the same TShape and location, any orientation.
    vertex_index = {hash(v): k for k, v in enumerate(vertices)}
    vxyz = np.array([BRep_Tool.Pnt_s(v).Coord() for v in vertices], dtype=np.float64).reshape(-1, 3)
    edge_index = {hash(e): j for j, e in enumerate(all_edges)}
    edges = []
    first_vertex, last_vertex = TopExp.FirstVertex_s, TopExp.LastVertex_s
    for e in all_edges:  # a loop over CAD edges
        # The edge's own direction (its orientation taken into account), from its first vertex.
        a = vertex_index[hash(first_vertex(e, True))]
        b = vertex_index[hash(last_vertex(e, True))]
        curve = BRepAdaptor_Curve(e)
        kind = curve_kinds[curve.GetType()]
        length = _length(e)
        radius = float(curve.Circle().Radius()) if kind == "CIRCLE" else 0.0
        sample = _EdgeSampler(e, kind, length, radius, curve)
        edges.append(CadEdge(kind=kind, length=length, start=a, end=b, sample=sample, radius=radius))
    out_faces = []
    for f in faces:  # a loop over CAD faces
        # The type only: unrestricted, so the face's UV bounds (a pass over its edges'
        # curves on the surface) are not computed for it.
        adaptor = BRepAdaptor_Surface(f, False)
        kind = surface_kinds[adaptor.GetType()]
        # Once a face: its area and centre of area (the origin of a meshed face's frame).
        props = _surface_properties(f) if kind == "PLANE" or curved_areas else None
        plane = None if kind == "PLANE" else _flat_plane(f)
        if plane is not None:
            props = _surface_properties(f) if props is None else props
            plane = (np.array(_xyz(props.CentreOfMass()), dtype=np.float64), *plane)
        area = math.nan if props is None else float(props.Mass())
        if kind == "PLANE" or plane is not None:
            outer = BRepTools.OuterWire_s(f)
            wires = [outer, *(w for w in _entities(f, TopAbs_WIRE) if not w.IsSame(outer))]
            loops = tuple(tuple(edge_index[hash(e)] for e in _wire_edges(w)) for w in wires)
            frame = _face_frame(f, props, adaptor) if plane is None else plane
            out_faces.append(
                CadFace(kind, area, loops, *frame, tolerance=_max_tolerance(f), flat=plane is not None)
            )
        else:  # not meshed: no loops needed (a sphere's poles are edges the shape does not list)
            out_faces.append(CadFace(kind, area, ()))
    face_index = {hash(f): i for i, f in enumerate(faces)}
    solids = tuple(
        tuple(face_index[hash(f)] for f in _entities(s, TopAbs_FACE)) for s in _entities(shape, TopAbs_SOLID)
    )
    return Topology(
        faces=tuple(out_faces), edges=tuple(edges), vertices=vxyz, bbox=_bbox_size(shape), solids=solids
    )


def _flat_plane(face: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Outward normal and x axis of a face whose surface is not typed a plane but is flat
    within the face's tolerance (a B-spline from a STEP export or a loft, say); None if it
    is not flat.

    Flat: OpenCascade's ``GeomLib_IsPlanarSurface`` at the face's tolerance (at least
    ``Precision::Confusion``), or, for a B-spline or Bezier surface, control points in one
    plane within it (``GeomLib_IsPlanarSurface`` fits inertia axes only about 1e-7 accurate
    and misses oblique loft walls flat to 1e-15). The normal points out of the face (its
    orientation taken into account); the frame's origin is the face's centre of area, as
    for a plane (:func:`topology` adds it).
    """
    from OCP.BRep import BRep_Tool
    from OCP.BRepGProp import BRepGProp_Face
    from OCP.BRepTools import BRepTools
    from OCP.GeomAbs import GeomAbs_BezierSurface, GeomAbs_BSplineSurface
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.GeomLib import GeomLib_IsPlanarSurface
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.Precision import Precision

    tol = max(BRep_Tool.Tolerance_s(face), Precision.Confusion_s())
    surface = BRep_Tool.Surface_s(face)
    test = GeomLib_IsPlanarSurface(surface, tol)
    if test.IsPlanar():
        pln = test.Plan()
        z = np.array(_xyz(pln.Axis().Direction()), dtype=np.float64)
        x = np.array(_xyz(pln.XAxis().Direction()), dtype=np.float64)
    else:
        adaptor = GeomAdaptor_Surface(surface)
        if adaptor.GetType() == GeomAbs_BSplineSurface:
            grid = adaptor.BSpline().Poles()
        elif adaptor.GetType() == GeomAbs_BezierSurface:
            grid = adaptor.Bezier().Poles()
        else:
            return None
        rows = range(grid.LowerRow(), grid.UpperRow() + 1)
        cols = range(grid.LowerCol(), grid.UpperCol() + 1)
        poles = np.array([_xyz(grid.Value(i, j)) for i in rows for j in cols], dtype=np.float64)
        centred = poles - poles.mean(axis=0)
        axes = np.linalg.svd(centred)[2]
        if np.abs(centred @ axes[-1]).max() > tol:
            return None
        x, z = axes[0], axes[-1]
    # Outward: the sign of the face's own normal (BRepGProp_Face flips reversed faces)
    # at the middle of its parameter range.
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    normal = gp_Vec()
    BRepGProp_Face(face).Normal(0.5 * (u0 + u1), 0.5 * (v0 + v1), gp_Pnt(), normal)
    if np.dot(_xyz(normal), z) < 0:
        z = -z
    x = x - np.dot(x, z) * z
    x /= np.linalg.norm(x)
    return z / np.linalg.norm(z), x


def _max_tolerance(face: Any) -> float:
    """The largest tolerance of a face's vertices and edges."""
    tolerance = _occ("BRep", "BRep_Tool").MaxTolerance_s
    return max(
        tolerance(face, _occ("TopAbs", "TopAbs_VERTEX")), tolerance(face, _occ("TopAbs", "TopAbs_EDGE"))
    )


def _surface_properties(face: Any) -> Any:
    """The face's ``GProp`` surface properties (its area and centre of area), computed
    once: an integration over the face, a tenth of the topology's time when asked twice."""
    props = _occ("GProp", "GProp_GProps")()
    _occ("BRepGProp", "BRepGProp").SurfaceProperties_s(face, props)
    return props


def _face_frame(
    face: Any, props: Any, adaptor: Any = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Origin, outward normal and x axis of a planar face, as build123d's ``Plane(face)``
    gives them: the origin at the face's centre of area, ``x`` the surface's own x
    direction, ``z`` the face's normal (reversed faces flipped), both rounded to 14
    decimals, then made an orthonormal right-handed frame by ``gp_Ax3``. ``props``: the
    face's surface properties (:func:`_surface_properties`); ``adaptor``: its unrestricted
    ``BRepAdaptor_Surface``, when made already."""
    gp_Ax3, gp_Dir, gp_Pln, gp_Pnt, gp_Vec = (
        _occ("gp", n) for n in ("gp_Ax3", "gp_Dir", "gp_Pln", "gp_Pnt", "gp_Vec")
    )
    Geom_BoundedSurface, Geom_Plane, Geom_RectangularTrimmedSurface = (
        _occ("Geom", n) for n in ("Geom_BoundedSurface", "Geom_Plane", "Geom_RectangularTrimmedSurface")
    )
    surface = _occ("BRep", "BRep_Tool").Surface_s(face)
    origin = props.CentreOfMass()
    if isinstance(surface, Geom_BoundedSurface):  # a trimmed plane: its x at mid-parameters
        x_vec, tangent_v = gp_Vec(), gp_Vec()
        surface.D1(0.5, 0.5, gp_Pnt(), x_vec, tangent_v)
    else:
        x_vec = gp_Vec(surface.Position().XDirection())
    # The normal where the origin of space projects onto the surface. On a plane its
    # derivatives, so the normal, are the same everywhere (the same bits): no projection,
    # and BRepGProp_Face's normal (the located surface's D1U x D1V, turned over on a
    # reversed face) is taken from the unrestricted surface, without the face's UV bounds
    # (a plane's derivatives do not depend on them; a B-spline's evaluation may).
    basis = surface.BasisSurface() if isinstance(surface, Geom_RectangularTrimmedSurface) else surface
    z_vec = gp_Vec()
    if isinstance(basis, Geom_Plane):
        d1u, d1v = gp_Vec(), gp_Vec()
        surf = _occ("BRepAdaptor", "BRepAdaptor_Surface")(face, False) if adaptor is None else adaptor
        surf.D1(0.0, 0.0, gp_Pnt(), d1u, d1v)
        z_vec = d1u.Crossed(d1v)
        if face.Orientation() == _occ("TopAbs", "TopAbs_REVERSED"):
            z_vec.Reverse()
    else:
        u, v = _occ("GeomAPI", "GeomAPI_ProjectPointOnSurf")(gp_Pnt(), surface).LowerDistanceParameters()
        _occ("BRepGProp", "BRepGProp_Face")(face).Normal(u, v, gp_Pnt(), z_vec)
    x_dir, z_dir = (gp_Vec(round(w.X(), 14), round(w.Y(), 14), round(w.Z(), 14)) for w in (x_vec, z_vec))
    if z_dir.Magnitude() == 0.0 or x_dir.Magnitude() == 0.0:
        raise DegenerateDomainError("a planar face has no normal: its surface is degenerate")
    ax3 = gp_Ax3(gp_Pnt(origin.XYZ()), gp_Dir(z_dir.Normalized().XYZ()), gp_Dir(x_dir.Normalized().XYZ()))
    plane = gp_Pln(ax3)  # right-handed: gp_Ax3 from a normal and an x direction always is
    o, z, x = plane.Location(), plane.Axis().Direction(), plane.XAxis().Direction()
    return tuple(np.array(_xyz(p), dtype=np.float64) for p in (o, z, x))  # type: ignore[return-value]


def _bbox_size(shape: Any) -> NDArray[np.float64]:
    """The sides of the shape's bounding box, as build123d's ``bounding_box()`` (optimal,
    on the exact geometry: any triangulation is cleaned off first, as there)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepTools import BRepTools

    box = Bnd_Box()
    BRepTools.Clean_s(shape)
    BRepBndLib.AddOptimal_s(shape, box)
    if box.IsVoid():
        return np.zeros(3)
    lo, hi = (box.GetXMin(), box.GetYMin(), box.GetZMin()), (box.GetXMax(), box.GetYMax(), box.GetZMax())
    return np.array([b - a for a, b in zip(lo, hi, strict=True)], dtype=np.float64)


def _vertices(shape: Any) -> list[Any]:
    """The shape's distinct vertices in the order ``TopExp_Explorer`` first meets them, as
    :func:`~cadquad.cad.occ._entities` lists them, found by OpenCascade's ``MapShapes`` in
    one call (a vertex is met once per edge end: a Python loop over those cost a tenth of
    the topology). Only their points and hashes are read, which their orientation (the
    one met first here, last there) does not change."""
    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as ShapeMap
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS

    found = ShapeMap()
    TopExp.MapShapes_s(shape, TopAbs_VERTEX, found)
    return [TopoDS.Vertex(found.FindKey(i)) for i in range(1, found.Size() + 1)]


class _EdgeSampler:
    """An edge's :attr:`CadEdge.sample`: :func:`_edge_points`, its ends found once (each
    costs two arc-length searches, and an edge is sampled at several counts).

    ``curve``: the edge's ``BRepAdaptor_Curve``, kept for a line or a circle only: those
    are evaluated in closed form, so one adaptor serves every call with the same bits. A
    B-spline's adaptor caches the span last evaluated: each call makes its own, as before.
    """

    __slots__ = ("edge", "kind", "length", "radius", "curve", "_ends", "_circle")

    def __init__(self, edge: Any, kind: str, length: float, radius: float, curve: Any = None) -> None:
        self.edge, self.kind, self.length, self.radius = edge, kind, length, radius
        self.curve = curve if kind in ("LINE", "CIRCLE") else None
        self._ends: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._circle: tuple[Any, ...] | None = None

    def __call__(self, k: int) -> NDArray[np.float64]:
        if self._ends is None:
            if self.length < _confusion():  # OpenCascade's arc-length search refuses it
                at = _occ("BRep", "BRep_Tool").Pnt_s(_occ("TopExp", "TopExp").FirstVertex_s(self.edge))
                raise DegenerateDomainError(
                    f"an edge ({self.kind.lower()}) starting at ({', '.join(f'{c:.6g}' for c in _xyz(at))})"
                    f" is {self.length:.3g} long, under OpenCascade's precision {_confusion():.3g}"
                    " (Precision::Confusion): it cannot be divided; scale the model up or remove the edge"
                )
            self._ends = _edge_ends(self.edge, self.curve)
        if self.kind == "CIRCLE" and self._circle is None:
            self._circle = _circle_geometry(self.edge, self.curve)
        return _edge_points(self.edge, self.kind, self.length, self.radius, k, self._ends, self._circle)


@cache
def _confusion() -> float:
    """OpenCascade's ``Precision::Confusion``: shorter curves have no arc-length parameters."""
    from OCP.Precision import Precision

    return float(Precision.Confusion_s())


def _edge_ends(edge: Any, curve: Any = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The edge's first and last points in its own direction, as build123d's ``edge @ 0``
    and ``edge @ 1`` find them (``GCPnts_AbscissaPoint`` at arc length 0 and the length).

    ``curve``: the edge's adaptor if it is a line or circle, made already. There, as
    ``GCPnts_AbscissaPoint`` itself finds it (a curve of one interval parametrised by arc
    length times a ratio, 1 or the radius), arc length 0 is the first parameter and the
    length ``u0 + length / ratio``, the same operations, so the same bits without its two
    searches (each measures the curve again). Any other curve: its two searches."""
    abscissa = _occ("GCPnts", "GCPnts_AbscissaPoint")
    forward = _forward(edge)
    if curve is not None:
        length = abscissa.Length_s(curve)
        cn = _occ("GeomAbs", "GeomAbs_CN")
        if length >= _confusion() and curve.NbIntervals(cn) <= 1:  # else it raises, as before
            ratio = 1.0 if curve.GetType() == _occ("GeomAbs", "GeomAbs_Line") else curve.Circle().Radius()
            u0 = curve.FirstParameter()
            u1 = u0 + length / ratio
            first, last = (u0, u1) if forward else (u1, u0)
            return np.array(curve.Value(first).Coord()), np.array(curve.Value(last).Coord())
    curve = _occ("BRepAdaptor", "BRepAdaptor_Curve")(edge)
    length = abscissa.Length_s(curve)  # once for both ends
    ends = [0.0, 1.0] if forward else [1.0, 0.0]
    a, b = (np.array(_xyz(curve.Value(_curve_param(curve, t, length)))) for t in ends)
    return a, b


def _edge_points(
    edge: Any,
    kind: str,
    length: float,
    radius: float,
    k: int,
    ends: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    circle: tuple[Any, ...] | None = None,
) -> NDArray[np.float64]:
    """``k + 1`` points at equal arc length along the edge, in its own direction
    (``ends``: :func:`_edge_ends`, ``circle``: :func:`_circle_geometry`, when known)."""
    a, b = _edge_ends(edge) if ends is None else ends
    t = _fractions(k)
    if kind == "LINE":
        return a + t[:, None] * (b - a)
    if kind == "CIRCLE":
        pts = _circle_points(edge, t, circle)
        if pts is not None and np.linalg.norm(pts[0] - a) <= TOL.circle_start * max(1.0, radius):
            return pts
    return _abscissa_points(edge, length, k)


@lru_cache(maxsize=256)
def _fractions(k: int) -> NDArray[np.float64]:
    """``np.linspace(0, 1, k + 1)``, read-only, once per count: a part's edges share a few
    counts, and the call's set-up cost more than the arithmetic on the qfn16's 426 edges."""
    t = np.linspace(0.0, 1.0, k + 1)
    t.flags.writeable = False
    return t


def _abscissa_points(edge: Any, length: float, k: int) -> NDArray[np.float64]:
    """``k + 1`` points at equal arc length along any curve (OpenCascade's
    ``GCPnts_UniformAbscissa``), in the edge's own direction. build123d's length
    mode was seen to space an ellipse's points by parameter, not by length."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_UniformAbscissa

    ad = BRepAdaptor_Curve(edge)
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    ua = GCPnts_UniformAbscissa(ad, k + 1, u0, u1, TOL.exact * max(1.0, length))
    if not ua.IsDone() or ua.NbPoints() != k + 1:
        return _length_points(edge, length, k)
    # OpenCascade evaluates one point per call.
    out = np.array([_xyz(ad.Value(ua.Parameter(i))) for i in range(1, k + 2)], dtype=np.float64)
    return out[::-1].copy() if _reversed(edge) else out


def _length_points(edge: Any, length: float, k: int) -> NDArray[np.float64]:
    """The fallback: ``k + 1`` points at equal distances along the edge, as build123d's
    ``positions(..., PositionMode.LENGTH)`` places them."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_AbscissaPoint

    curve = BRepAdaptor_Curve(edge)
    d = np.linspace(0.0, 1.0, k + 1) * length
    if not _forward(edge):
        d = length - d
    arc = GCPnts_AbscissaPoint.Length_s(curve)  # once, not once a point
    return np.array([_xyz(curve.Value(_curve_param(curve, float(s / length), arc))) for s in d])


def _circle_geometry(edge: Any, curve: Any = None) -> tuple[Any, ...]:
    """A circular edge's centre, x and y axes (as arrays), radius and parameter range in
    its own direction (``curve``: its adaptor, when made already)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    ad = BRepAdaptor_Curve(edge) if curve is None else curve
    circ = ad.Circle()
    c = circ.Location()
    xa, ya = circ.XAxis().Direction(), circ.YAxis().Direction()
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    if _reversed(edge):
        u0, u1 = u1, u0
    return np.array(_xyz(c)), np.array(_xyz(xa)), np.array(_xyz(ya)), circ.Radius(), u0, u1


def _circle_points(
    edge: Any, t: NDArray[np.float64], circle: tuple[Any, ...] | None = None
) -> NDArray[np.float64] | None:
    """Points of a circular edge at fractions ``t`` of its length, in closed form
    (``circle``: :func:`_circle_geometry`, when known)."""
    c, xa, ya, r, u0, u1 = _circle_geometry(edge) if circle is None else circle
    u = u0 + t * (u1 - u0)
    cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
    return c + r * cu * xa + r * su * ya
