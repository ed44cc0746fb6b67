"""OpenCascade (OCP) input: shapes and STEP / BREP files loaded as build123d loads them.

OCP is imported on first use; build123d itself is never imported here (its import
costs seconds). Where it matters the reading replicates build123d's, so faces and
edges come in build123d's order (``tests/test_occ_reader.py``).
:mod:`cadquad.cad.occ_topology` reads a loaded shape's faces and edges.
"""

from __future__ import annotations

import importlib
import os
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import cache
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import (
    DomainError,
    FormatError,
)


def _ocp() -> None:
    """Load OpenCascade's Python binding (OCP, which build123d runs on) or say which extra to install."""
    from cadquad._base.optional import require

    require("OCP", "CAD input (build123d or OCP shapes, STEP and BREP files)")


@cache
def _occ(module: str, name: str) -> Any:
    """``OCP.<module>.<name>``, imported once: a ``from`` import inside a function run once
    an edge or a face costs about a microsecond each time (4 ms of the heat sink's 150)."""
    return getattr(importlib.import_module(f"OCP.{module}"), name)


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


@cache
def _downcast(kind: Any) -> Any:
    """``TopoDS.Face`` / ``Edge`` / ``Vertex`` / ``Wire`` for a ``TopAbs`` kind (an
    enum's ``name`` is a slow lookup: once a kind, not once a call)."""
    from OCP.TopoDS import TopoDS

    cast = {"FACE": TopoDS.Face, "EDGE": TopoDS.Edge, "VERTEX": TopoDS.Vertex, "WIRE": TopoDS.Wire}
    return cast.get(kind.name.removeprefix("TopAbs_"), lambda s: s)


def _entities(shape: Any, kind: Any) -> list[Any]:
    """The distinct sub-shapes of one kind, as build123d's ``faces()`` / ``edges()`` /
    ``vertices()`` list them: in the order ``TopExp_Explorer`` first meets them, each
    with the orientation it is met with last (build123d keys a dict by ``hash``)."""
    down = _downcast(kind)
    out: dict[int, Any] = {}
    explorer = _occ("TopExp", "TopExp_Explorer")(shape, kind)
    more, current, step = explorer.More, explorer.Current, explorer.Next
    while more():  # a loop over CAD sub-shapes
        item = current()
        out[hash(item)] = item
        step()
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
    out = []
    explorer = _occ("BRepTools", "BRepTools_WireExplorer")(wire)
    while explorer.More():  # a loop over CAD edges
        out.append(explorer.Current())
        explorer.Next()
    return out


def _length(shape: Any) -> float:
    """The length of an edge or wire (``GProp`` linear properties, as build123d's ``length``)."""
    props = _occ("GProp", "GProp_GProps")()
    _occ("BRepGProp", "BRepGProp").LinearProperties_s(shape, props)
    return float(props.Mass())


@cache
def _orientations() -> tuple[Any, Any]:
    """``TopAbs_FORWARD`` and ``TopAbs_REVERSED``, imported once (not once an edge)."""
    from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED

    return TopAbs_FORWARD, TopAbs_REVERSED


def _forward(shape: Any) -> bool:
    """build123d's ``is_forward`` (what its ``@`` and ``positions`` go by)."""
    return shape.Orientation() == _orientations()[0]


def _reversed(shape: Any) -> bool:
    """Reversed (an internal or external edge is neither this nor forward)."""
    return shape.Orientation() == _orientations()[1]


def _curve_param(curve: Any, fraction: float, length: float | None = None) -> float:
    """The curve parameter at a fraction of its arc length (build123d's ``Edge.param_at``);
    ``length``: the curve's ``GCPnts_AbscissaPoint.Length``, when known (the same number:
    an integration along a B-spline, not to be done twice)."""
    from OCP.GCPnts import GCPnts_AbscissaPoint

    if length is None:
        length = GCPnts_AbscissaPoint.Length_s(curve)
    return GCPnts_AbscissaPoint(curve, length * fraction, curve.FirstParameter()).Parameter()


def _xyz(p: Any) -> tuple[float, float, float]:
    """A gp point's, vector's or direction's coordinates (``Coord()``: one call, not three)."""
    return p.Coord()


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
    from OCP.GCPnts import GCPnts_AbscissaPoint

    curves = [BRepAdaptor_Curve(e) for e in edges]
    arcs = [GCPnts_AbscissaPoint.Length_s(c) for c in curves]  # once an edge, not once a point
    # OpenCascade finds one parameter per call: a loop over sample points of a wire.
    return np.array(
        [
            _xyz(curves[i].Value(_curve_param(curves[i], float(f), arcs[i])))
            for i, f in zip(idx, frac, strict=True)
        ]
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
