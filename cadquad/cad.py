"""CAD input: the planar faces of build123d / OCP shapes and STEP / BREP files, meshed conformingly.

Everything is read with OpenCascade's Python binding OCP (which build123d runs on),
imported on first use; build123d itself is never imported here (its import costs
seconds). Where it matters the reading replicates build123d's, so faces and edges
come in build123d's order and meshes are bit-identical to reading through it
(``tests/test_occ_reader.py``).

The pipeline (:func:`mesh_shape`):

1. **Load** (:func:`load_shape`). A build123d ``Face`` / ``Sketch`` / ``Part`` /
   ``Solid`` / ``Compound`` / ``Shell`` (its ``wrapped`` shape), an OCP
   ``TopoDS_Shape``, a closed planar wire (made a face), or a ``.step`` / ``.stp`` /
   ``.brep`` path (read as build123d's ``import_step`` / ``import_brep`` read it).
2. **Faces** (:func:`topology`), in build123d's ``shape.faces()`` order. A face whose
   surface is not a plane is skipped with a :class:`NonPlanarFaceWarning` naming
   it, or refused with ``strict=True``.
3. **Edges, once.** Every edge of a meshed face is divided once, on the true curve,
   into ``2 m`` pieces: ``m`` coarse segments no longer than ``2 size`` (and, on a
   curve, turning at most 30 degrees and keeping the chord error of the final
   pieces within ``tolerance``), each with its midpoint. Lines and circles are
   evaluated in closed form with NumPy, other curves at equal arc length by
   OpenCascade's ``GCPnts_UniformAbscissa``. Both faces of a shared edge use these
   nodes, so the mesh is conforming across faces; a closed solid of planar faces
   gives a watertight quad surface.
4. **Each face** in its own frame, build123d's ``Plane(face)`` (origin at the face's
   centre, ``z`` its outward normal, flipped for reversed faces): the outer loop
   counter-clockwise and the holes clockwise in 2-D, meshed by
   :func:`cadquad.schemes.pieces.loops.mesh_loops`, lifted back: quads are counter-clockwise
   about the face's outward normal.

Sets, with stable names in build123d's order: ``cell_sets["face_i"]`` (the quads of
``shape.faces()[i]``), ``point_sets["face_i"]`` (its nodes), ``point_sets["edge_j"]``
and ``edge_sets["edge_j"]`` (the nodes and mesh edges along ``shape.edges()[j]``, in
the edge's own direction; a closed edge's seam node is listed once, first) and
``cell_sets["edge_j"]`` (the quads with a side on it). No set lists a member twice.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import cache, partial
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base import progress as _progress
from cadquad._base.tolerance import TOL
from cadquad.errors import (
    DegenerateDomainError,
    DomainError,
    FormatError,
    InvalidMeshError,
    MeshTooLargeError,
    ParameterError,
)
from cadquad.kernels.geometry import signed_area
from cadquad.quadmesh import MeshInfo, QuadMesh

__all__ = [
    "mesh_shape",
    "mesh_topology",
    "load_shape",
    "topology",
    "Topology",
    "CadFace",
    "CadEdge",
    "NonPlanarFaceWarning",
    "CadInfo",
    "MAX_TURN_DEG",
    "DEFAULT_CHORD",
]

#: Largest turn of a curved edge over one coarse segment (two mesh edges), degrees.
MAX_TURN_DEG = 30.0

#: Default chord tolerance, as a fraction of ``size``.
DEFAULT_CHORD = 1.0 / 50.0


class NonPlanarFaceWarning(UserWarning):
    """A face of the shape is not planar and was not meshed."""


@dataclass(frozen=True)
class CadInfo:
    """What a CAD mesh was made from (``QuadMesh.cad``).

    Attributes
    ----------
    faces : tuple of str
        The meshed faces' names (``"face_i"``).
    normals, origins : (F, 3) float64
        Each meshed face's outward unit normal and frame origin.
    areas : (F,) float64
        Each meshed face's area, by the CAD kernel.
    area_slack : (F,) float64
        How far the mesh's area may be from it: the chord tolerance times the length
        of the face's curved edges (chords cut inside convex curves, outside holes),
        plus the face's own tolerance times its perimeter (see :class:`CadFace`).
    skipped : tuple of str
        Faces not meshed (not planar), as ``"face_i (CYLINDER)"``.
    tolerance : float
        The chord tolerance used.
    curve_edges : (B, 2) int64
        The mesh edges along curved CAD edges (node pairs) ...
    curve_points : (B, 3) float64
        ... and the point of the curve halfway between their nodes: where
        :meth:`QuadMesh.second_order` puts their mid-edge nodes.
    """

    faces: tuple[str, ...]
    normals: NDArray[np.float64]
    origins: NDArray[np.float64]
    areas: NDArray[np.float64]
    area_slack: NDArray[np.float64]
    skipped: tuple[str, ...]
    tolerance: float
    curve_edges: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    curve_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))


def _ocp() -> None:
    """Load OpenCascade's Python binding (OCP, which build123d runs on) or say which extra to install."""
    from cadquad._base.optional import require

    require("OCP", "CAD input (build123d or OCP shapes, STEP and BREP files)")


def load_shape(obj: Any) -> Any:
    """The OpenCascade shape (``OCP.TopoDS.TopoDS_Shape``) of ``obj``.

    ``obj`` is a ``.step`` / ``.stp`` / ``.brep`` path (read as build123d's
    ``import_step`` / ``import_brep`` read it, so faces and edges come in the same
    order), a build123d shape (its ``wrapped`` shape; build123d itself is not
    imported), or a ``TopoDS_Shape``. A closed planar wire, and a shape made of
    wires only (a build123d ``Curve``'s edges are joined into wires first), become
    faces.

    Raises
    ------
    FormatError
        The file is missing or cannot be read.
    DomainError
        The object is not a shape, or a wire is open, crosses itself or is not planar.
    MissingDependencyError
        OCP is not installed (extra ``cad``).
    """
    _ocp()
    from OCP.TopAbs import TopAbs_FACE, TopAbs_WIRE

    if isinstance(obj, (str, os.PathLike)):
        return _read_file(os.fspath(obj))
    shape = _as_topods(obj)
    if shape.ShapeType() == TopAbs_WIRE:
        wires = [shape]
    elif _entities(shape, TopAbs_FACE):
        return shape
    else:
        wires = _curve_wires(shape) if _is_build123d_curve(obj) else _entities(shape, TopAbs_WIRE)
        if not wires:
            return shape
    faces = []
    for w in wires:  # a loop over CAD wires
        _check_wire_closed(w)
        _check_wire_simple(w)
        faces.append(_face_of_wire(w))
    return _compound(faces) if len(faces) > 1 else faces[0]


def _as_topods(obj: Any) -> Any:
    """The ``TopoDS_Shape`` of a build123d shape or of an OCP shape itself."""
    from OCP.TopoDS import TopoDS_Shape

    if isinstance(obj, TopoDS_Shape):
        if obj.IsNull():
            raise DomainError("the shape has no faces to mesh")
        return obj
    bd = sys.modules.get("build123d")  # loaded if the caller made a build123d shape
    if bd is not None and isinstance(obj, bd.Shape):
        wrapped = getattr(obj, "_wrapped", None)  # None for an empty shape: no `wrapped`
        if wrapped is None or wrapped.IsNull():
            raise DomainError("the shape has no faces to mesh")
        return wrapped
    raise DomainError(f"expected a build123d or OCP shape or a CAD file path, got {type(obj).__name__}")


def _is_build123d_curve(obj: Any) -> bool:
    bd = sys.modules.get("build123d")
    return bd is not None and isinstance(obj, getattr(bd, "Curve", ()))


def _read_file(path: str) -> Any:
    """The shape in a STEP or BREP file, with OpenCascade's own console messages silenced."""
    if not os.path.isfile(path):
        raise FormatError(f"no such CAD file: {path!r}")
    suffix = os.path.splitext(path)[1].lower()
    what = f"could not read {path!r} as {suffix[1:].upper()}"
    if os.path.getsize(path) == 0:
        raise FormatError(f"{what}: the file is empty")
    try:
        with _quiet_opencascade():
            shape = _read_brep(path, what) if suffix == ".brep" else _read_step(path, what)
    except FormatError:
        raise
    except Exception as exc:  # OCP raises its own exception types (Standard_Failure, ...)
        raise FormatError(f"{what}: {type(exc).__name__}: {exc}") from None
    if shape is None or shape.IsNull():
        raise FormatError(f"{what}: the file holds no shape")
    return shape


#: One read at a time detaches OpenCascade's (global) printers: two threads would
#: otherwise each put the same printer back, and every later message print twice.
_QUIET = threading.Lock()


@contextmanager
def _quiet_opencascade() -> Iterator[None]:
    """Detach OpenCascade's message printers while a file is read.

    Its STEP parser prints ``**** ERR StepFile ...`` lines straight to the console;
    cadquad raises one :class:`FormatError` instead. The messages are not read back
    (doing so crashed pybind11 in an earlier attempt): the printers are only removed
    and put back.
    """
    from OCP.Message import Message

    with _QUIET:
        messenger = Message.DefaultMessenger_s()
        listed = messenger.Printers()
        printers = [listed.Value(i) for i in range(1, listed.Length() + 1)]
        for p in printers:
            messenger.RemovePrinter(p)
        try:
            yield
        finally:
            for p in printers:
                messenger.AddPrinter(p)


def _read_brep(path: str, what: str) -> Any:
    """As build123d's ``import_brep``: ``BRepTools.Read``."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    # BRepTools prints "File was not written with this version of the topology" to
    # the console for a file that is not BREP: check the header it looks for first.
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if b"CASCADE Topology V" not in head:
        raise FormatError(f"{what}: no 'CASCADE Topology' header: not an OpenCascade BREP file")
    shape = TopoDS_Shape()
    BRepTools.Read_s(shape, path, BRep_Builder())
    return shape


def _read_step(path: str, what: str) -> Any:
    """As build123d's ``import_step``: OpenCascade's XCAF reader (``STEPCAFControl_Reader``,
    names, colours and layers on, as there), each free shape moved to its location, an
    assembly as a compound of its components, several free shapes as a compound of them
    and a single one as itself."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    doc = TDocStd_Document(TCollection_ExtendedString("XCAF"))
    shape_tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    XCAFDoc_DocumentTool.ColorTool_s(doc.Main())  # as build123d does before reading
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    reader.SetColorMode(True)
    reader.SetLayerMode(True)
    status = reader.ReadFile(path)
    if status != IFSelect_RetDone:
        raise FormatError(f"{what}: OpenCascade could not parse it ({status.name})")
    reader.Transfer(doc)
    roots = _step_shapes(shape_tool, None)
    if not roots:
        return None
    return roots[0] if len(roots) == 1 else _compound(roots)


def _step_shapes(shape_tool: Any, parent: Any) -> list[Any]:
    """The free shapes of an XCAF document (or an assembly's components), each moved to
    its location (a loop over the file's parts)."""
    from OCP.collections import Sequence_TDF_Label
    from OCP.TDF import TDF_Label

    labels = Sequence_TDF_Label()
    if parent is None:
        shape_tool.GetFreeShapes(labels)
    else:
        shape_tool.GetComponents_s(parent, labels)
    out = []
    for i in range(1, labels.Length() + 1):
        label = labels.Value(i)
        ref = label
        if shape_tool.IsReference_s(label):
            ref = TDF_Label()
            shape_tool.GetReferredShape_s(label, ref)
        if shape_tool.IsAssembly_s(ref):
            parts = _step_shapes(shape_tool, ref)
            if not parts:
                continue  # an empty assembly holds nothing to mesh
            shape = _compound(parts)
        else:
            shape = shape_tool.GetShape_s(ref)
        shape.Move(shape_tool.GetLocation_s(label))
        out.append(shape)
    return out


def _compound(shapes: Sequence[Any]) -> Any:
    """A ``TopoDS_Compound`` of the shapes, in order (as build123d's ``Compound``)."""
    from OCP.TopoDS import TopoDS_Builder, TopoDS_Compound

    comp = TopoDS_Compound()
    builder = TopoDS_Builder()
    builder.MakeCompound(comp)
    for s in shapes:  # a loop over CAD shapes
        builder.Add(comp, s)
    return comp


def _entities(shape: Any, kind: Any) -> list[Any]:
    """The distinct sub-shapes of one kind, as build123d's ``faces()`` / ``edges()`` /
    ``vertices()`` list them: in the order ``TopExp_Explorer`` first meets them, each
    with the orientation it is met with last (build123d keys a dict by ``hash``)."""
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    cast = {"FACE": TopoDS.Face, "EDGE": TopoDS.Edge, "VERTEX": TopoDS.Vertex, "WIRE": TopoDS.Wire}
    down = cast.get(kind.name.removeprefix("TopAbs_"), lambda s: s)
    out: dict[int, Any] = {}
    explorer = TopExp_Explorer(shape, kind)
    while explorer.More():  # a loop over CAD sub-shapes
        item = explorer.Current()
        out[hash(item)] = item
        explorer.Next()
    return [down(s) for s in out.values()]


def _edges(shape: Any) -> list[Any]:
    """build123d's ``shape.edges()``: degenerated edges (a cone's apex) left out."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE

    return [e for e in _entities(shape, TopAbs_EDGE) if not BRep_Tool.Degenerated_s(e)]


def _curve_wires(shape: Any) -> list[Any]:
    """A build123d ``Curve``'s wires: its edges joined end to end (``Wire.combine``)."""
    from OCP.collections import HSequence_TopoDS_Shape
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopoDS import TopoDS

    edges_in, wires_out = HSequence_TopoDS_Shape(), HSequence_TopoDS_Shape()
    for e in _edges(shape):  # a loop over CAD edges
        edges_in.Append(e)
    ShapeAnalysis_FreeBounds.ConnectEdgesToWires_s(edges_in, TOL.wire_join, False, wires_out)
    return [TopoDS.Wire(wires_out.Value(i)) for i in range(1, wires_out.Length() + 1)]


def _wire_edges(wire: Any) -> list[Any]:
    """A wire's edges in connection order (``BRepTools_WireExplorer``, as build123d's ``Wire.edges()``)."""
    from OCP.BRepTools import BRepTools_WireExplorer

    out = []
    explorer = BRepTools_WireExplorer(wire)
    while explorer.More():  # a loop over CAD edges
        out.append(explorer.Current())
        explorer.Next()
    return out


def _length(shape: Any) -> float:
    """The length of an edge or wire (``GProp`` linear properties, as build123d's ``length``)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.LinearProperties_s(shape, props)
    return float(props.Mass())


def _forward(shape: Any) -> bool:
    """build123d's ``is_forward`` (what its ``@`` and ``positions`` go by)."""
    from OCP.TopAbs import TopAbs_FORWARD

    return shape.Orientation() == TopAbs_FORWARD


def _reversed(shape: Any) -> bool:
    """Reversed (an internal or external edge is neither this nor forward)."""
    from OCP.TopAbs import TopAbs_REVERSED

    return shape.Orientation() == TopAbs_REVERSED


def _curve_param(curve: Any, fraction: float) -> float:
    """The curve parameter at a fraction of its arc length (build123d's ``Edge.param_at``)."""
    from OCP.GCPnts import GCPnts_AbscissaPoint

    length = GCPnts_AbscissaPoint.Length_s(curve)
    return GCPnts_AbscissaPoint(curve, length * fraction, curve.FirstParameter()).Parameter()


def _xyz(p: Any) -> tuple[float, float, float]:
    return (p.X(), p.Y(), p.Z())


def _wire_points(wire: Any, positions: Sequence[float]) -> NDArray[np.float64]:
    """Points of a wire at fractions of its length, in its own direction (build123d's
    ``Wire.positions``: the edge holding each point found by cumulative edge lengths)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    pos = np.asarray(positions, dtype=np.float64)
    if not _forward(wire):
        pos = 1.0 - pos
    distance = pos * _length(wire)
    edges = _wire_edges(wire)
    lengths = np.array([_length(e) for e in edges])
    cumulative = np.cumsum(lengths)  # a running sum, as build123d adds them up
    idx = np.minimum(np.searchsorted(cumulative, distance, side="right"), len(edges) - 1)
    local = distance - np.where(idx > 0, cumulative[idx - 1], 0.0)
    low, high = distance <= 0.0, distance >= cumulative[-1]
    idx[low], local[low] = 0, 0.0
    idx[high] = len(edges) - 1
    local[high] = lengths[-1]
    own = lengths[idx]
    frac = np.divide(local, own, out=np.zeros_like(local), where=own != 0)
    forward = np.array([_forward(e) for e in edges])
    frac = np.where(forward[idx], frac, 1.0 - frac)
    curves = [BRepAdaptor_Curve(e) for e in edges]
    # OpenCascade finds one parameter per call: a loop over sample points of a wire.
    return np.array(
        [_xyz(curves[i].Value(_curve_param(curves[i], float(f)))) for i, f in zip(idx, frac, strict=True)]
    )


def _check_wire_closed(wire: Any) -> None:
    from OCP.BRep import BRep_Tool

    if not BRep_Tool.IsClosed_s(wire):
        a, b = _wire_points(wire, [0.0, 1.0])
        gap = float(np.sqrt(((a - b) ** 2).sum()))
        raise DomainError(
            f"the wire is open: its ends are {gap:.6g} apart, at "
            f"({a[0]:.6g}, {a[1]:.6g}, {a[2]:.6g}) and ({b[0]:.6g}, {b[1]:.6g}, {b[2]:.6g})"
        )


def _wire_frame(wire: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Points sampled along the wire, their mean and the axes of the plane that fits them
    best (rows of ``vt``; the third is its normal)."""
    pts = _wire_points(wire, np.linspace(0.0, 1.0, 257)[:-1].tolist())
    centre = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centre, full_matrices=False)
    return pts, centre, vt


def _check_wire_simple(wire: Any) -> None:
    """Refuse a closed wire that crosses itself, naming where (sampled along the wire,
    in the plane that fits it best)."""
    from cadquad.errors import SelfIntersectionError

    pts, centre, vt = _wire_frame(wire)
    uv = (pts - centre) @ vt[:2].T
    ring = shapely.Polygon(uv)
    if not ring.is_valid:
        import re

        reason = shapely.is_valid_reason(ring)
        found = re.findall(r"[-+0-9.eE]+", reason.split("[", 1)[-1]) if "[" in reason else []
        where = ""
        if len(found) >= 2:  # the point shapely names, back in 3-D
            x, y, z = centre + float(found[0]) * vt[0] + float(found[1]) * vt[1]
            where = f" near ({x:.6g}, {y:.6g}, {z:.6g})"
        raise SelfIntersectionError(f"the wire crosses itself{where}: {reason.split('[')[0]}")


def _face_of_wire(wire: Any) -> Any:
    """The planar face a closed wire bounds, made as build123d's ``Face(wire)`` makes it
    (the wire fixed by ``ShapeFix_Shape``, ``BRepBuilderAPI_MakeFace``, the face's
    orientation fixed by ``ShapeFix_Face``)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.BRepLib import BRepLib_FindSurface
    from OCP.ShapeFix import ShapeFix_Face, ShapeFix_Shape
    from OCP.TopoDS import TopoDS

    if not BRepLib_FindSurface(_compound([wire]), OnlyPlane=True).Found():
        pts, centre, vt = _wire_frame(wire)
        off = float(np.abs((pts - centre) @ vt[2]).max())
        raise DomainError(f"the wire is not planar: it is up to {off:.6g} off the plane that fits it best")
    fix = ShapeFix_Shape(wire)
    fix.Perform()
    maker = BRepBuilderAPI_MakeFace(TopoDS.Wire(fix.Shape()), True)
    maker.Build()
    if not maker.IsDone():
        raise DomainError(f"could not make a planar face of the wire: {maker.Error().name}")
    fix_face = ShapeFix_Face(maker.Face())
    fix_face.FixOrientation()
    fix_face.Perform()
    return TopoDS.Face(fix_face.Result())


@dataclass(frozen=True)
class CadEdge:
    """One CAD edge, as the mesher needs it; any CAD kernel can supply these.

    Attributes
    ----------
    kind : str
        ``"LINE"``, ``"CIRCLE"`` or another curve's name (``"BSPLINE"``, ``"ELLIPSE"``, ...).
    length : float
        Arc length.
    start, end : int
        Indices into :attr:`Topology.vertices` of the edge's ends, in its own
        direction (equal for a closed edge).
    sample : callable
        ``sample(k)`` gives ``k + 1`` points (``(k + 1, 3)``) at equal arc length along
        the true curve, from ``start`` to ``end``.
    radius : float
        The radius of a circle (0 otherwise).
    """

    kind: str
    length: float
    start: int
    end: int
    sample: Callable[[int], NDArray[np.float64]]
    radius: float = 0.0


@dataclass(frozen=True)
class CadFace:
    """One CAD face.

    Attributes
    ----------
    kind : str
        ``"PLANE"`` or the surface's name (``"CYLINDER"``, ...); only planes are meshed.
    area : float
        The face's area, by the CAD kernel.
    loops : tuple of tuple of int
        Indices into :attr:`Topology.edges` of each wire's edges, the outer wire first,
        in any order and direction: the mesher chains them by their vertices.
    origin, normal, x_dir : (3,) float64
        For a plane: a point of it, its outward unit normal (the face's orientation
        taken into account) and a unit vector in it. Unused otherwise.
    tolerance : float
        The largest tolerance of the face's vertices and edges, by the CAD kernel: how far
        the file lets its vertices sit from its curves (a STEP file's 1e-7, say). The
        area check of :meth:`QuadMesh.validate` allows this much times the perimeter.
    """

    kind: str
    area: float
    loops: tuple[tuple[int, ...], ...]
    origin: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    normal: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    x_dir: NDArray[np.float64] = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    tolerance: float = 0.0


@dataclass(frozen=True)
class Topology:
    """A CAD shape's faces, edges and vertices, with stable indices (``face_i``,
    ``edge_j``): what :func:`mesh_topology` meshes. :func:`topology` builds it from an
    OCP or build123d shape; ``plugins/freecad`` builds it from a FreeCAD ``Part.Shape``."""

    faces: tuple[CadFace, ...]
    edges: tuple[CadEdge, ...]
    vertices: NDArray[np.float64]  # (V, 3)
    bbox: NDArray[np.float64]  # (3,): the bounding box's sides

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.bbox))


def mesh_shape(
    obj: Any,
    *,
    size: float | None = None,
    scheme: str = "pieces",
    smooth: bool | str = True,
    strict: bool = False,
    tolerance: float | None = None,
) -> QuadMesh:
    """Mesh every planar face of a CAD shape; conforming across shared edges.

    Parameters
    ----------
    obj : build123d or OCP shape, or path
        See :func:`load_shape`.
    size, scheme, smooth, strict, tolerance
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
        topology(load_shape(obj)), size=size, scheme=scheme, smooth=smooth, strict=strict, tolerance=tolerance
    )


def _check_scheme(scheme: str) -> None:
    from cadquad.schemes import GENERAL_SCHEMES

    if scheme not in GENERAL_SCHEMES:
        raise ParameterError(
            f"scheme {scheme!r} is for convex polygons; CAD faces take one of: {', '.join(GENERAL_SCHEMES)}"
        )


def mesh_topology(
    topo: Topology,
    *,
    size: float | None = None,
    scheme: str = "pieces",
    smooth: bool | str = True,
    strict: bool = False,
    tolerance: float | None = None,
    faces: Sequence[int] | None = None,
) -> QuadMesh:
    """Mesh the planar faces of a :class:`Topology`; conforming across shared edges.

    Parameters
    ----------
    topo : Topology
        The shape, from :func:`topology` or another CAD kernel's adapter.
    size : float, optional
        No quad edge longer than this (default: a twentieth of the bounding box's
        diagonal). Must be positive and no larger than the shape.
    scheme : {"pieces", "triangles"}
        See :func:`cadquad.mesh`.
    smooth : bool or str
        Smooth each face's interior nodes.
    strict : bool
        Refuse non-planar faces instead of skipping them with a warning.
    tolerance : float, optional
        Chord tolerance: the largest distance from a curved edge to the mesh's
        boundary edges along it (default ``size / 50``).
    faces : sequence of int, optional
        Mesh only these faces (indices into ``topo.faces``; default all). Their
        shared edges are still divided once.
    """
    from cadquad.schemes.pieces.improve import improve_faces
    from cadquad.schemes.pieces.values import MissingSegments

    _check_scheme(scheme)
    if not topo.faces:
        raise DomainError("the shape has no faces to mesh")
    chosen = list(range(len(topo.faces))) if faces is None else sorted({int(i) for i in faces})
    bad = [i for i in chosen if not 0 <= i < len(topo.faces)]
    if bad:
        raise ParameterError(
            f"no face {bad[0]}: the shape has {len(topo.faces)} faces (0 to {len(topo.faces) - 1})"
        )
    if not chosen:
        raise ParameterError("no faces chosen to mesh")
    scale = topo.diagonal or 1.0
    extent = float(np.max(topo.bbox))
    if size is None:
        size = scale / 20.0
    size = float(size)
    if not math.isfinite(size) or size <= 0:
        raise ParameterError(f"size must be a positive finite number, got {size!r}")
    if size > scale:
        bx, by, bz = (float(v) for v in topo.bbox)
        raise ParameterError(
            f"size={size:.6g} is larger than the shape itself (bounding box {bx:.6g} x "
            f"{by:.6g} x {bz:.6g}, diagonal {scale:.6g})"
        )
    chord = size * DEFAULT_CHORD if tolerance is None else float(tolerance)
    if not math.isfinite(chord) or chord <= 0:
        raise ParameterError(f"tolerance must be a positive finite number, got {tolerance!r}")

    planar = [i for i in chosen if topo.faces[i].kind == "PLANE"]
    skipped = [f"face_{i} ({topo.faces[i].kind})" for i in chosen if topo.faces[i].kind != "PLANE"]
    if not planar:
        raise DomainError(f"the shape has no planar face: {', '.join(skipped)}")
    if skipped:
        msg = f"{len(skipped)} non-planar face(s) not meshed: {', '.join(skipped)}"
        if strict:
            raise DomainError(msg + " (strict=True)")
        warnings.warn(msg, NonPlanarFaceWarning, stacklevel=3)
    tiny = TOL.length * max(scale, extent) * 1e3
    for i in planar:
        a = topo.faces[i].area
        if a <= tiny * tiny:
            raise DegenerateDomainError(
                f"face_{i} is smaller than the tolerance: area {a:.3g} (tolerance {tiny:.3g} squared)"
            )

    # The loops of every planar face: (edge index, forward?) in traversal order.
    face_loops = {i: [_chain(loop, topo.edges, i) for loop in topo.faces[i].loops] for i in planar}
    used = sorted({j for i in planar for loop in face_loops[i] for j, _ in loop})
    counts = {j: _initial_count(topo.edges[j], size, chord) for j in used}
    _check_memory(topo, planar, used, counts, size)
    for _attempt in range(8):
        disc = _Discretization(topo, counts)
        face_meshes, failed = {}, set()
        for done, i in enumerate(planar):
            _progress.report("meshing faces", done, len(planar))
            try:
                face_meshes[i] = _mesh_face(topo.faces[i], i, face_loops[i], disc, size, scheme, smooth)
            except MissingSegments as exc:
                failed.update(exc.edges)  # type: ignore[attr-defined]
        if not failed:
            break
        # Other boundary nodes hide these edges' segments from the triangulation:
        # divide them finer, for every face that holds them, and mesh again.
        for j in failed:
            counts[j] *= 2
    else:
        raise DomainError(f"could not recover the boundary of faces holding edges {sorted(failed)}")
    # The worst quads of every face raised in one pass, then each face lifted to 3-D.
    _progress.report("raising the worst quads", 0, 1)
    raised = improve_faces([face_meshes[i].mesh for i in planar], size)
    for i, pts in zip(planar, raised, strict=True):
        face_meshes[i] = replace(face_meshes[i], mesh=replace(face_meshes[i].mesh, points=pts))
    out = _assemble(topo, planar, face_meshes, disc, skipped, chord, scheme)
    xyz = out.points[out.quads]  # each quad's sides directly: no global edge table needed
    longest = float(np.sqrt(((np.roll(xyz, -1, axis=1) - xyz) ** 2).sum(axis=-1)).max())
    # A vertex may sit its tolerance away from its edges' curves: an edge ending there may
    # be that much longer than the curve's equal pieces.
    slack = 2.0 * max(topo.faces[i].tolerance for i in planar)
    if longest > size * (1 + TOL.size) + slack:
        raise MeshTooLargeError(f"could not meet size={size!r}: the longest edge is {longest:.6g}")
    problems = out._problems()
    if problems:  # never hand out a mesh that validate() rejects: say which faces failed
        raise InvalidMeshError(
            f"cadquad could not mesh every face validly at size={size:g} (please report the part); "
            + "; ".join(problems)
        )
    return out


def _check_memory(
    topo: Topology, planar: list[int], used: list[int], counts: dict[int, int], size: float
) -> None:
    """Refuse a size that would not fit in memory before any edge is divided: the quads
    of the faces (about 1.5 per ``size^2`` of area, 2 per ``size`` of boundary, as the
    general mesher makes them) at the measured peak bytes per quad."""
    from cadquad._base import memory as _memory

    area = sum(topo.faces[i].area for i in planar)
    boundary = 2.0 * sum(2 * counts[j] for j in used)  # mesh edges on CAD edges, each seen by two faces
    quads = 1.5 * area / size**2 + 2.0 * boundary + 16 * len(planar)
    if not math.isfinite(quads):
        quads = float("inf")
    _memory.check(
        int(min(quads, 1e30) * _memory.GENERAL_BYTES_PER_QUAD),
        f"size={size:.6g} on {len(planar)} planar face(s) of total area {area:.6g} would give about "
        f"{quads:,.0f} quads, which",
        hint="Use a larger size.",
    )


def _chain(loop: Sequence[int], edges: Sequence[CadEdge], face: int) -> list[tuple[int, bool]]:
    """A wire's edges in traversal order, each with whether the walk runs along its
    own direction: walked by shared vertices, so any CAD kernel's edge order will do.
    (A loop over a wire's CAD edges, not over mesh nodes.)"""
    left = list(loop)
    j = left.pop(0)
    # Walk on into the next edge listed, if it touches only one end of the first: a
    # kernel that lists a wire's edges in order is then followed in its direction.
    nxt = {edges[left[0]].start, edges[left[0]].end} if left else set()
    fwd = not (edges[j].start in nxt and edges[j].end not in nxt)
    out = [(j, fwd)]
    at, home = (edges[j].end, edges[j].start) if fwd else (edges[j].start, edges[j].end)
    while left:
        for k, e in enumerate(left):
            if edges[e].start == at or edges[e].end == at:
                fwd = edges[e].start == at
                out.append((e, fwd))
                at = edges[e].end if fwd else edges[e].start
                left.pop(k)
                break
        else:
            raise DomainError(f"face_{face}: a wire is not closed: no edge continues from vertex {at}")
    if at != home:
        raise DomainError(f"face_{face}: a wire is not closed: it ends at vertex {at}, not {home}")
    return out


def _initial_count(edge: CadEdge, size: float, chord: float) -> int:
    """Coarse segments of an edge: at most ``2 size`` long; on a curve, turning at
    most :data:`MAX_TURN_DEG` each and with final pieces within the chord tolerance."""
    length = edge.length
    m = max(1, math.ceil(length / (2.0 * size) - TOL.count))
    if edge.kind == "LINE":
        return m
    if edge.kind == "CIRCLE":
        r = edge.radius
        turn = length / r
    else:  # measure the turn on a fine sampling
        d = np.diff(edge.sample(128), axis=0)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), TOL.divisor)
        turn = float(np.arccos(np.clip((d[1:] * d[:-1]).sum(axis=1), -1, 1)).sum())
        r = length / max(turn, TOL.divisor)
    m = max(m, math.ceil(turn / math.radians(MAX_TURN_DEG) - TOL.count))
    if chord < r:
        # A final piece turning phi has sagitta r (1 - cos(phi / 2)) <= chord.
        phi = 2.0 * math.acos(1.0 - chord / r)
        m = max(m, math.ceil(turn / (2.0 * phi) - TOL.count))
    if edge.start == edge.end:
        m = max(m, 3)  # a closed edge is at least a triangle of coarse segments
    return m


class _Discretization:
    """Global node numbering of the edges: the vertices first, then each edge's inner nodes."""

    def __init__(self, topo: Topology, counts: dict[int, int]) -> None:
        self.counts = counts
        # Only the vertices of edges in use, renumbered in order of first use.
        ends = np.array([(topo.edges[j].start, topo.edges[j].end) for j in counts], dtype=np.int64).reshape(
            -1, 2
        )
        used, first = np.unique(ends.ravel(), return_index=True)
        used = used[np.argsort(first)]
        new = np.full(len(topo.vertices), -1, dtype=np.int64)
        new[used] = np.arange(len(used))
        n = len(used)
        self.vertices = topo.vertices[used].reshape(-1, 3)
        self.nodes: dict[int, NDArray[np.int64]] = {}
        self.xyz: dict[int, NDArray[np.float64]] = {}
        self.curve_mid: dict[int, NDArray[np.float64]] = {}
        for (j, k), (a, b) in zip(counts.items(), new[ends], strict=True):  # a loop over CAD edges
            k = 2 * k
            fine = topo.edges[j].sample(2 * k)  # the nodes, and halfway between them
            pts = fine[0::2].copy()
            if topo.edges[j].kind != "LINE":
                self.curve_mid[j] = fine[1::2]  # mid-edge nodes of second-order elements
            pts[0], pts[-1] = self.vertices[a], self.vertices[b]
            ids = np.empty(k + 1, dtype=np.int64)
            ids[0], ids[-1] = a, b
            ids[1:-1] = n + np.arange(k - 1)
            n += k - 1
            self.nodes[j] = ids
            self.xyz[j] = pts
        self.n_nodes = n
        # Every node's coordinates, once (each face reads its loops from them).
        self.points = np.empty((n, 3))
        self.points[: len(self.vertices)] = self.vertices
        for j, ids in self.nodes.items():  # a loop over CAD edges
            self.points[ids[1:-1]] = self.xyz[j][1:-1]


# --- OpenCascade (OCP) -------------------------------------------------------------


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


def topology(shape: Any) -> Topology:
    """The :class:`Topology` of a shape, in build123d's order of faces, edges and vertices.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d shape
        As :func:`load_shape` gives it (a build123d shape is read through its ``wrapped``
        shape). Read with OpenCascade (OCP) alone: the faces, edges, planes, areas and
        lengths are those build123d reports for the same shape, bit for bit.
    """
    _ocp()
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_FACE, TopAbs_VERTEX, TopAbs_WIRE
    from OCP.TopExp import TopExp

    shape = _as_topods(shape)
    curve_kinds, surface_kinds = _kinds()
    faces = _entities(shape, TopAbs_FACE)
    all_edges = _edges(shape)
    vertices = _entities(shape, TopAbs_VERTEX)
    # Keyed by hash, as build123d keys them: the same TShape and location, any orientation.
    vertex_index = {hash(v): k for k, v in enumerate(vertices)}
    vxyz = np.array([_xyz(BRep_Tool.Pnt_s(v)) for v in vertices], dtype=np.float64).reshape(-1, 3)
    edge_index = {hash(e): j for j, e in enumerate(all_edges)}
    edges = []
    for e in all_edges:  # a loop over CAD edges
        # The edge's own direction (its orientation taken into account), from its first vertex.
        a = vertex_index[hash(TopExp.FirstVertex_s(e, True))]
        b = vertex_index[hash(TopExp.LastVertex_s(e, True))]
        curve = BRepAdaptor_Curve(e)
        kind = curve_kinds[curve.GetType()]
        length = _length(e)
        radius = float(curve.Circle().Radius()) if kind == "CIRCLE" else 0.0
        sample = partial(_edge_points, e, kind, length, radius)
        edges.append(CadEdge(kind=kind, length=length, start=a, end=b, sample=sample, radius=radius))
    out_faces = []
    for f in faces:  # a loop over CAD faces
        kind = surface_kinds[BRepAdaptor_Surface(f).GetType()]
        area = _area(f)
        if kind == "PLANE":
            outer = BRepTools.OuterWire_s(f)
            wires = [outer, *(w for w in _entities(f, TopAbs_WIRE) if not w.IsSame(outer))]
            loops = tuple(tuple(edge_index[hash(e)] for e in _wire_edges(w)) for w in wires)
            out_faces.append(CadFace(kind, area, loops, *_face_frame(f), tolerance=_max_tolerance(f)))
        else:  # not meshed: no loops needed (a sphere's poles are edges the shape does not list)
            out_faces.append(CadFace(kind, area, ()))
    return Topology(faces=tuple(out_faces), edges=tuple(edges), vertices=vxyz, bbox=_bbox_size(shape))


def _max_tolerance(face: Any) -> float:
    """The largest tolerance of a face's vertices and edges."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX

    return max(BRep_Tool.MaxTolerance_s(face, TopAbs_VERTEX), BRep_Tool.MaxTolerance_s(face, TopAbs_EDGE))


def _area(face: Any) -> float:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    return float(props.Mass())


def _face_frame(face: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Origin, outward normal and x axis of a planar face, as build123d's ``Plane(face)``
    gives them: the origin at the face's centre of area, ``x`` the surface's own x
    direction, ``z`` the face's normal (reversed faces flipped), both rounded to 14
    decimals, then made an orthonormal right-handed frame by ``gp_Ax3``."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepGProp import BRepGProp, BRepGProp_Face
    from OCP.Geom import Geom_BoundedSurface
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pln, gp_Pnt, gp_Vec
    from OCP.GProp import GProp_GProps

    surface = BRep_Tool.Surface_s(face)
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    origin = props.CentreOfMass()
    if isinstance(surface, Geom_BoundedSurface):  # a trimmed plane: its x at mid-parameters
        x_vec, tangent_v = gp_Vec(), gp_Vec()
        surface.D1(0.5, 0.5, gp_Pnt(), x_vec, tangent_v)
    else:
        x_vec = gp_Vec(surface.Position().XDirection())
    # The normal where the origin of space projects onto the surface.
    u, v = GeomAPI_ProjectPointOnSurf(gp_Pnt(), surface).LowerDistanceParameters()
    z_vec = gp_Vec()
    BRepGProp_Face(face).Normal(u, v, gp_Pnt(), z_vec)
    x_dir, z_dir = (gp_Vec(*(round(c, 14) for c in _xyz(w))) for w in (x_vec, z_vec))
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


def _edge_points(edge: Any, kind: str, length: float, radius: float, k: int) -> NDArray[np.float64]:
    """``k + 1`` points at equal arc length along the edge, in its own direction."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    curve = BRepAdaptor_Curve(edge)
    # The ends, as build123d's ``edge @ 0`` and ``edge @ 1`` find them.
    ends = [0.0, 1.0] if _forward(edge) else [1.0, 0.0]
    a, b = (np.array(_xyz(curve.Value(_curve_param(curve, t)))) for t in ends)
    t = np.linspace(0.0, 1.0, k + 1)
    if kind == "LINE":
        return a + t[:, None] * (b - a)
    if kind == "CIRCLE":
        pts = _circle_points(edge, t)
        if pts is not None and np.linalg.norm(pts[0] - a) <= TOL.circle_start * max(1.0, radius):
            return pts
    return _abscissa_points(edge, length, k)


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

    curve = BRepAdaptor_Curve(edge)
    d = np.linspace(0.0, 1.0, k + 1) * length
    if not _forward(edge):
        d = length - d
    return np.array([_xyz(curve.Value(_curve_param(curve, float(s / length)))) for s in d])


def _circle_points(edge: Any, t: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Points of a circular edge at fractions ``t`` of its length, in closed form."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    ad = BRepAdaptor_Curve(edge)
    circ = ad.Circle()
    c = circ.Location()
    xa, ya = circ.XAxis().Direction(), circ.YAxis().Direction()
    r = circ.Radius()
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    if _reversed(edge):
        u0, u1 = u1, u0
    u = u0 + t * (u1 - u0)
    cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
    return np.array(_xyz(c)) + r * cu * np.array(_xyz(xa)) + r * su * np.array(_xyz(ya))


@dataclass(frozen=True)
class _FaceResult:
    mesh: Any  # the face's cadquad.schemes.pieces.values.FaceMesh, in its 2-D frame
    frame: NDArray[np.float64]  # (3, 2): the frame's x and y axes
    ids: NDArray[np.int64]  # global id of each local boundary node
    normal: NDArray[np.float64]
    origin: NDArray[np.float64]

    @property
    def points(self) -> NDArray[np.float64]:
        """(n_inner, 3): the face's own new nodes, lifted to 3-D."""
        return self.origin + self.mesh.points[self.mesh.n_boundary :] @ self.frame.T


def _mesh_face(
    face: CadFace,
    index: int,
    loops: list[list[tuple[int, bool]]],
    disc: _Discretization,
    size: float,
    scheme: str,
    smooth: Any,
) -> _FaceResult:
    from cadquad.schemes.pieces.loops import mesh_loops
    from cadquad.schemes.pieces.values import MissingSegments

    o, z, x = face.origin, face.normal, face.x_dir
    frame = np.stack([x, np.cross(z, x)], axis=1)
    loops2d, ids_coarse, ids_mid, seg_edge = [], [], [], []
    all_xyz = disc.points
    for r, loop in enumerate(loops):
        ids, owner = [], []
        for j, fwd in loop:
            nodes = disc.nodes[j] if fwd else disc.nodes[j][::-1]
            ids.append(nodes[:-1])
            owner.append(np.full(len(nodes) - 1, j))
        gid = np.concatenate(ids)
        own = np.concatenate(owner)
        uv = (all_xyz[gid] - o) @ frame
        area = signed_area(uv)
        if (area < 0) == (r == 0):  # outer loop counter-clockwise, holes clockwise
            # Reversed, still starting at the same vertex; segment p now runs the other
            # way along what was segment K - 1 - p.
            gid, own = np.roll(gid[::-1], 1), own[::-1]
            uv = (all_xyz[gid] - o) @ frame
        # Every edge has an even number of pieces and the loop starts at an edge's first
        # node, so the coarse nodes are the even positions.
        loops2d.append((uv[0::2], uv[1::2]))
        ids_coarse.append(gid[0::2])
        ids_mid.append(gid[1::2])
        seg_edge.append(own[0::2])
    try:
        fm = mesh_loops(loops2d, size, smooth=smooth, merge=scheme == "pieces", improve=False)
    except MissingSegments as exc:
        seg_owner = np.concatenate(seg_edge)
        exc.edges = {int(j) for j in seg_owner[exc.segments]}  # type: ignore[attr-defined]
        raise
    except DomainError as exc:  # mesh_loops checks the loops: say which face
        raise DomainError(f"face_{index}: {exc}") from None
    ids = np.concatenate([*ids_coarse, *ids_mid])
    return _FaceResult(fm, frame, ids, z, o)


def _edge_cells(
    quads: NDArray[np.int64], edge_sets: dict[str, NDArray[np.int64]], n: int
) -> dict[str, NDArray[np.int64]]:
    """For each CAD edge, the quads with a side on it (one per side on an open edge,
    two on an edge shared by two faces), sorted."""
    if not edge_sets:
        return {}
    side = quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    key = np.minimum(side[:, 0], side[:, 1]) * np.int64(n) + np.maximum(side[:, 0], side[:, 1])
    order = np.argsort(key, kind="stable")
    skey, owner = key[order], order // 4
    names = list(edge_sets)
    pairs = np.concatenate([edge_sets[k] for k in names])
    want = np.minimum(pairs[:, 0], pairs[:, 1]) * np.int64(n) + np.maximum(pairs[:, 0], pairs[:, 1])
    lo, hi = np.searchsorted(skey, want, side="left"), np.searchsorted(skey, want, side="right")
    # At most two quads hold a side: the first and, where there is one, the second.
    first = owner[np.minimum(lo, len(skey) - 1)]
    second = np.where(hi - lo > 1, owner[np.minimum(lo + 1, len(skey) - 1)], -1)
    counts = np.cumsum([len(edge_sets[k]) for k in names])[:-1]
    out = {}
    for name, a, b in zip(names, np.split(first, counts), np.split(second, counts), strict=True):
        cells = np.concatenate([a, b[b >= 0]])
        out[name] = np.unique(cells)
    return out


def _area_slack(topo: Topology, i: int, chord: float) -> float:
    """How far face ``i``'s mesh area may be from the kernel's: the chord tolerance times
    its curved edges' length (chords cut inside convex curves), plus the face's own
    tolerance times its perimeter (vertices may sit that far from the curves the kernel
    integrates over)."""
    edges = {j for loop in topo.faces[i].loops for j in loop}
    perimeter = sum(topo.edges[j].length for j in edges)
    return chord * _curve_length(topo, i) + topo.faces[i].tolerance * perimeter


def _curve_length(topo: Topology, i: int) -> float:
    """The length of face ``i``'s curved edges."""
    edges = {j for loop in topo.faces[i].loops for j in loop}
    return sum(topo.edges[j].length for j in edges if topo.edges[j].kind != "LINE")


def _assemble(
    topo: Topology,
    planar: list[int],
    results: dict[int, _FaceResult],
    disc: _Discretization,
    skipped: list[str],
    chord: float,
    scheme: str,
) -> QuadMesh:
    n = disc.n_nodes
    pts = [disc.points]
    quads, cell_sets, point_sets = [], {}, {}
    nq = 0
    for i in planar:
        r = results[i]
        inner = r.points
        glob = np.concatenate([r.ids, n + np.arange(len(inner))])
        q = glob[r.mesh.quads]
        quads.append(q)
        pts.append(inner)
        cell_sets[f"face_{i}"] = nq + np.arange(len(q))
        point_sets[f"face_{i}"] = np.unique(q)
        nq += len(q)
        n += len(inner)
    edge_sets = {}
    for j, ids in disc.nodes.items():
        # A closed edge (a hole's circle) starts and ends at its seam vertex: list it once.
        point_sets[f"edge_{j}"] = ids[:-1] if ids[0] == ids[-1] else ids
        edge_sets[f"edge_{j}"] = np.stack([ids[:-1], ids[1:]], axis=1)
    cell_sets.update(_edge_cells(np.concatenate(quads), edge_sets, n))
    info = CadInfo(
        faces=tuple(f"face_{i}" for i in planar),
        normals=np.array([results[i].normal for i in planar]),
        origins=np.array([results[i].origin for i in planar]),
        areas=np.array([topo.faces[i].area for i in planar]),
        area_slack=np.array([_area_slack(topo, i, chord) for i in planar]),
        skipped=tuple(skipped),
        tolerance=chord,
        curve_edges=np.concatenate(
            [np.zeros((0, 2), dtype=np.int64)]
            + [np.stack([disc.nodes[j][:-1], disc.nodes[j][1:]], axis=1) for j in disc.curve_mid]
        ),
        curve_points=np.concatenate([np.zeros((0, 3))] + [disc.curve_mid[j] for j in disc.curve_mid]),
    )
    return QuadMesh(
        points=np.concatenate(pts),
        quads=np.concatenate(quads),
        point_sets=point_sets,
        edge_sets=edge_sets,
        cell_sets=cell_sets,
        cad=info,
        info=MeshInfo(scheme=scheme),
    )
