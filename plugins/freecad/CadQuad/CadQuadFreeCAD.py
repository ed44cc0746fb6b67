"""cadquad in FreeCAD, without the GUI: quad-mesh the planar faces of a Part object.

In ``freecadcmd`` or FreeCAD's Python console::

    import CadQuadFreeCAD
    mesh_obj = CadQuadFreeCAD.mesh_faces(part_obj, ["Face1", "Face3"], size=2.0, order=2)
    # finer near a hole's wall and an edge: 0.5 there, growing by 1.2 per element away
    mesh_obj = CadQuadFreeCAD.mesh_faces(part_obj, size=2.0, refine_size=0.5, refine_near=["Face7", "Edge3"])

The faces are read with FreeCAD's own Part module (no build123d, no second
OpenCascade in the process) into a :class:`cadquad.cad.Topology`, and meshed by
:func:`cadquad.cad.mesh_topology`: every CAD edge is divided once, on the true
curve, so faces that share an edge share its nodes, and every boundary node lies
on its edge, as FreeCAD's FEM constraints need (it finds them by position). The
result is a ``Fem::FemMeshObject`` of quads (or 8-node quads with ``order=2``),
counter-clockwise about each face's outward normal, ready for the FEM
workbench's CalculiX solver (which writes face meshes as S4 / S8 shells).

Names: FreeCAD's ``FaceN`` / ``EdgeN`` (1-based) are cadquad's ``face_{N-1}`` /
``edge_{N-1}``: both number a shape's sub-shapes in OpenCascade's map order.
"""

from __future__ import annotations

import re
import warnings

import FreeCAD
import numpy as np

import cadquad
from cadquad.cad import CadEdge, CadFace, NonPlanarFaceWarning, Topology, mesh_topology
from cadquad.quality import quality

__all__ = [
    "mesh_faces",
    "mesh",
    "topology",
    "to_fem_mesh",
    "planar_faces",
    "with_faces",
    "refinement",
    "SCHEMES",
    "ORDERS",
]

#: The schemes a CAD face takes (see :func:`cadquad.mesh`); the first is the default.
SCHEMES = ("pieces", "triangles")
#: 1: 4-node quads; 2: 8-node quads, mid-edge nodes on curved edges on the curve.
ORDERS = (1, 2)

_NAME = re.compile(r"^Face([1-9][0-9]*)$")
_FEATURE = re.compile(r"^(Face|Edge|Vertex)([1-9][0-9]*)$")


def _kind(geom) -> str:
    """cadquad's (build123d's) name of a FreeCAD curve or surface: ``Part::GeomLine``
    is ``LINE``, ``Part::GeomBSplineCurve`` is ``BSPLINE``, ``Part::GeomPlane`` is ``PLANE``."""
    name = geom.TypeId.split("::Geom", 1)[-1].upper()
    return {"BSPLINECURVE": "BSPLINE", "BEZIERCURVE": "BEZIER", "BSPLINESURFACE": "BSPLINE"}.get(name, name)


class _Index:
    """Sub-shape -> its index in the shape's list, by OpenCascade's ``IsSame``."""

    def __init__(self, shapes) -> None:
        self.shapes = shapes
        self.by_hash: dict[int, list[int]] = {}
        for k, s in enumerate(shapes):
            self.by_hash.setdefault(s.hashCode(), []).append(k)

    def __getitem__(self, s) -> int:
        for k in self.by_hash.get(s.hashCode(), ()):
            if self.shapes[k].isSame(s):
                return k
        raise KeyError(s)


def _xyz(vectors) -> np.ndarray:
    return np.array([(v.x, v.y, v.z) for v in vectors], dtype=np.float64).reshape(-1, 3)


def _sampler(edge, kind: str):
    """``k -> (k + 1, 3)`` points at equal arc length, in the edge's parameter
    direction: exact for lines, OpenCascade's uniform abscissa otherwise."""
    a = np.array(tuple(edge.valueAt(edge.FirstParameter)))
    b = np.array(tuple(edge.valueAt(edge.LastParameter)))

    def sample(k: int) -> np.ndarray:
        if kind == "LINE":
            return a + np.linspace(0.0, 1.0, k + 1)[:, None] * (b - a)
        return _xyz(edge.discretize(Number=k + 1))

    return sample


def topology(shape) -> Topology:
    """The :class:`cadquad.cad.Topology` of a FreeCAD ``Part.Shape``, in FreeCAD's
    order of faces, edges and vertices (``Face1`` is ``faces[0]``)."""
    vertices = shape.Vertexes
    vindex = _Index(vertices)
    vxyz = _xyz([v.Point for v in vertices])
    edges = []
    for e in shape.Edges:  # a loop over CAD edges
        if e.Degenerated:  # a sphere's pole: no length, never meshed
            edges.append(CadEdge("DEGENERATE", 0.0, 0, 0, lambda k: np.zeros((k + 1, 3))))
            continue
        kind = _kind(e.Curve)
        vs = [vindex[v] for v in e.Vertexes]
        start = np.array(tuple(e.valueAt(e.FirstParameter)))
        if e.isClosed() or len(vs) == 1:
            a = b = vs[0]
        else:  # the vertex at the parameter's start first
            a, b = vs[0], vs[-1]
            if np.linalg.norm(vxyz[a] - start) > np.linalg.norm(vxyz[b] - start):
                a, b = b, a
        radius = float(e.Curve.Radius) if kind == "CIRCLE" else 0.0
        edges.append(CadEdge(kind, float(e.Length), a, b, _sampler(e, kind), radius))
    eindex = _Index(shape.Edges)
    faces = []
    for f in shape.Faces:  # a loop over CAD faces
        kind = _kind(f.Surface)
        if kind != "PLANE":
            faces.append(CadFace(kind, float(f.Area), ()))
            continue
        outer = f.OuterWire
        wires = [outer] + [w for w in f.Wires if not w.isSame(outer)]
        loops = tuple(tuple(eindex[e] for e in w.OrderedEdges) for w in wires)
        u0, u1, v0, v1 = f.ParameterRange
        z = np.array(tuple(f.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))))  # the face's orientation included
        z /= np.linalg.norm(z)
        helper = np.eye(3)[int(np.argmin(np.abs(z)))]
        x = helper - (helper @ z) * z
        faces.append(
            CadFace(
                kind,
                float(f.Area),
                loops,
                np.array(tuple(f.CenterOfMass)),
                z,
                x / np.linalg.norm(x),
                tolerance=float(f.getTolerance(1)),  # the largest of its vertices', edges' and its own
            )
        )
    bb = shape.BoundBox
    return Topology(tuple(faces), tuple(edges), vxyz, np.array([bb.XLength, bb.YLength, bb.ZLength]))


def with_faces(shape):
    """``shape`` itself if it has faces; for a sketch (closed wires, no faces), the
    planar faces its wires bound, holes included (FreeCAD's "bullseye" face maker)."""
    if shape.Faces or not shape.Wires:
        return shape
    for k, w in enumerate(shape.Wires):
        if not w.isClosed():
            a, b = w.OrderedVertexes[0].Point, w.OrderedVertexes[-1].Point
            raise ValueError(
                f"the shape has no faces, and wire {k + 1} of its {len(shape.Wires)} is open: its ends are "
                f"{(a - b).Length:.6g} apart, at ({a.x:.6g}, {a.y:.6g}, {a.z:.6g}) and ({b.x:.6g}, {b.y:.6g}, {b.z:.6g})"
            )
    import Part

    try:
        return Part.makeFace(shape.Wires, "Part::FaceMakerBullseye")
    except Exception as exc:  # Part.OCCError: the wires do not bound planar faces
        raise ValueError(
            f"the shape has no faces, and its closed wires do not bound planar faces: {exc}"
        ) from None


def planar_faces(shape) -> list[str]:
    """The names (``"FaceN"``) of the shape's planar faces (a sketch's: see :func:`with_faces`)."""
    shape = with_faces(shape)
    return [f"Face{i + 1}" for i, f in enumerate(shape.Faces) if _kind(f.Surface) == "PLANE"]


def _face_indices(shape, faces) -> list[int] | None:
    """0-based indices of FreeCAD face names; a clear error for unknown or non-planar ones."""
    if faces is None:
        return None
    if isinstance(faces, str):
        faces = [faces]
    out, nonplanar = [], []
    n = len(shape.Faces)
    for name in faces:
        m = _NAME.match(str(name))
        if m is None:
            raise ValueError(f"{name!r} is not a face name: expected 'Face1' to 'Face{n}'")
        i = int(m.group(1)) - 1
        if i >= n:
            raise ValueError(f"there is no {name}: the shape has {n} faces (Face1 to Face{n})")
        kind = _kind(shape.Faces[i].Surface)
        if kind != "PLANE":
            nonplanar.append(f"{name} ({kind})")
        out.append(i)
    if nonplanar:
        raise ValueError(
            f"cadquad meshes planar faces only; not planar: {', '.join(nonplanar)}. "
            "Deselect them, or select none to mesh every planar face."
        )
    if not out:
        raise ValueError("no faces given: pass face names such as 'Face1', or None for all planar faces")
    return out


def refinement(shape, names, refine_size, growth=None):
    """A :class:`cadquad.Refine` near the shape's sub-shapes ``names`` (``"Edge3"``,
    ``"Face7"``, ``"Vertex2"``): the size ``refine_size`` there, growing by ``growth`` (default
    1.2) per element away. Measured in 3-D to points at most ``refine_size / 4`` apart: along
    the edges, on the faces' surfaces (their tessellation, within ``refine_size / 20``)."""
    from cadquad.domains.sizing import DEFAULT_GROWTH, SURFACE_POINTS, surface_points

    if isinstance(names, str):
        names = [names]
    if not names:
        raise ValueError(
            "refine_size is given but refine_near names nothing: give 'EdgeN', 'FaceN' or 'VertexN'"
        )
    spacing = 0.25 * float(refine_size)
    pts = []
    for name in names:  # a loop over the features named
        m = _FEATURE.match(str(name))
        if m is None:
            raise ValueError(f"{name!r} is not a sub-shape name: expected 'FaceN', 'EdgeN' or 'VertexN'")
        kind, k = m.group(1), int(m.group(2))
        items = {"Face": shape.Faces, "Edge": shape.Edges, "Vertex": shape.Vertexes}[kind]
        if k > len(items):
            raise ValueError(
                f"there is no {name}: the shape has {len(items)} {kind.lower()}s ({kind}1 to {kind}{len(items)})"
            )
        item = items[k - 1]
        if kind == "Vertex":
            pts.append(_xyz([item.Point]))
            continue
        edges = item.Edges if kind == "Face" else [item]
        for e in edges:  # a loop over CAD edges
            if not e.Degenerated:
                pts.append(_xyz(e.discretize(Number=max(2, int(e.Length / spacing) + 2))))
        if kind == "Face":
            if 2.0 * item.Area / spacing**2 > SURFACE_POINTS:
                raise ValueError(
                    f"{name} of area {item.Area:.6g} sampled every {spacing:.3g} (a quarter of the refinement "
                    f"size) takes over {SURFACE_POINTS:,} points: give a larger refinement size, or its edges"
                )
            vs, tris = item.tessellate(0.2 * spacing)
            if tris:
                pts.append(surface_points(_xyz(vs), np.asarray(tris, dtype=np.int64), spacing))
    return cadquad.Refine(
        near=np.concatenate(pts), size=refine_size, growth=DEFAULT_GROWTH if growth is None else growth
    )


def mesh(
    shape,
    faces=None,
    *,
    size,
    scheme=None,
    order=1,
    smooth=True,
    tolerance=None,
    refine_size=None,
    growth=None,
    refine_near=(),
) -> cadquad.QuadMesh:
    """The cadquad mesh of a shape's faces (see :func:`mesh_faces`), as a :class:`cadquad.QuadMesh`."""
    if scheme is None:
        scheme = SCHEMES[0]
    if order not in ORDERS:
        raise ValueError(f"order must be 1 (4-node quads) or 2 (8-node quads), got {order!r}")
    shape = with_faces(shape)
    chosen = _face_indices(shape, faces)
    if refine_size:  # graded: the size near the features, growing away, capped by size
        size = [size, refinement(shape, refine_near, refine_size, growth)]
    elif refine_near or growth is not None:
        raise ValueError("refine_near and growth grade the size away from a refinement: give refine_size too")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NonPlanarFaceWarning)
        m = mesh_topology(
            topology(shape), size=size, scheme=scheme, smooth=smooth, tolerance=tolerance, faces=chosen
        )
    for w in caught:  # the faces cadquad skipped, in FreeCAD's names
        FreeCAD.Console.PrintWarning(f"CadQuad: {_freecad_names(str(w.message))}\n")
    return m.second_order("quad8") if order == 2 else m


def _freecad_names(text: str) -> str:
    """cadquad's ``face_i`` and ``edge_j`` as FreeCAD's ``Face{i+1}`` and ``Edge{j+1}``."""
    return re.sub(r"\b(face|edge)_(\d+)\b", lambda m: f"{m.group(1).title()}{int(m.group(2)) + 1}", text)


def to_fem_mesh(m: cadquad.QuadMesh):
    """A ``Fem.FemMesh`` of a cadquad mesh: nodes 1..N, elements 1..Q.

    FreeCAD 0.20's ``FemMesh`` takes nodes and elements one call at a time; these
    two loops over the host's API are the only per-node work (40,000 quads in
    about 0.13 s here)."""
    import Fem

    fm = Fem.FemMesh()
    pts = m.points if m.points.shape[1] == 3 else np.column_stack([m.points, np.zeros(len(m.points))])
    for i, (x, y, z) in enumerate(pts.tolist(), start=1):
        fm.addNode(x, y, z, i)
    cells = m.cells[1] if m.order == 2 else m.quads
    for k, c in enumerate((cells + 1).tolist(), start=1):
        fm.addFace(c, k)
    return fm


def mesh_faces(
    obj,
    faces=None,
    *,
    size,
    scheme=None,
    order=1,
    smooth=True,
    tolerance=None,
    refine_size=None,
    growth=None,
    refine_near=(),
    name=None,
):
    """Quad-mesh the planar faces of a Part object into a new ``Fem::FemMeshObject``.

    Parameters
    ----------
    obj : App.DocumentObject
        A Part object (anything with a ``Shape``), in a document. A sketch (closed
        wires and no faces) gives the faces its wires bound (:func:`with_faces`),
        numbered ``Face1`` ... in that order.
    faces : list of str, optional
        FreeCAD face names such as ``"Face6"``. Default: every planar face (the others
        are skipped with a warning naming them). A named face that is not planar is
        refused with an error naming it.
    size : float
        No quad edge longer than this, in the document's units (mm).
    scheme : {"pieces", "triangles"}, optional
        cadquad's scheme for general faces (default ``"pieces"``).
    order : {1, 2}
        4-node quads, or 8-node quads (mid-edge nodes on curved edges on the curve).
    smooth : bool
        Smooth the interior nodes (default on; never inverts a quad).
    tolerance : float, optional
        Chord tolerance for curved edges (default ``size / 50``).
    refine_size : float, optional
        A finer size near ``refine_near`` (0 or None: none), growing by ``growth`` per element
        away (default 1.2) up to ``size`` (:func:`refinement`; no edge longer than 1.25 times
        the size at its midpoint).
    growth : float, optional
        The neighbour size ratio away from ``refine_near``.
    refine_near : list of str
        The sub-shapes to refine near: ``"EdgeN"``, ``"FaceN"`` (curved ones too: a hole's
        wall), ``"VertexN"``.
    name : str, optional
        The new object's name (default ``"<obj>_QuadMesh"``).

    Returns
    -------
    Fem::FemMeshObject
        In ``obj``'s document, with the mesh in ``FemMesh`` and what made it in the
        ``CadQuad`` property group (source object, faces, size, scheme, order, and
        the quality: worst and mean scaled Jacobian).
    """
    shape = getattr(obj, "Shape", None)
    if shape is None or shape.isNull():
        raise ValueError(f"{getattr(obj, 'Label', obj)!r} has no shape to mesh")
    m = mesh(
        shape,
        faces,
        size=size,
        scheme=scheme,
        order=order,
        smooth=smooth,
        tolerance=tolerance,
        refine_size=refine_size,
        growth=growth,
        refine_near=refine_near,
    )
    doc = obj.Document
    out = doc.addObject("Fem::FemMeshObject", name or f"{obj.Name}_QuadMesh")
    out.FemMesh = to_fem_mesh(m)
    sj = quality(m)["scaled_jacobian"]  # of the corners' quads
    props = [
        ("App::PropertyLink", "Source", "the Part object meshed", obj),
        ("App::PropertyStringList", "Faces", "the faces meshed", [_freecad_names(f) for f in m.cad.faces]),
        ("App::PropertyLength", "Size", "no quad edge longer than this", float(size)),
        ("App::PropertyString", "Scheme", "cadquad's scheme", scheme or SCHEMES[0]),
        ("App::PropertyInteger", "Order", "1: 4-node quads, 2: 8-node quads", int(order)),
        ("App::PropertyInteger", "Quads", "number of elements", int(len(m.quads))),
        (
            "App::PropertyLength",
            "RefineSize",
            "the size near RefineNear (0: none)",
            float(refine_size or 0.0),
        ),
        (
            "App::PropertyFloat",
            "Growth",
            "the neighbour size ratio away from RefineNear",
            float(growth or 1.2),
        ),
        ("App::PropertyStringList", "RefineNear", "the sub-shapes refined near", list(refine_near or [])),
        ("App::PropertyFloat", "MinScaledJacobian", "the worst quad's scaled Jacobian", float(sj.min())),
        ("App::PropertyFloat", "MeanScaledJacobian", "the mean scaled Jacobian", float(sj.mean())),
    ]
    for kind, prop, doc_text, value in props:
        out.addProperty(kind, prop, "CadQuad", doc_text)
        setattr(out, prop, value)
        out.setEditorMode(prop, 1)  # read-only: it records what made the mesh
    doc.recompute()
    return out
