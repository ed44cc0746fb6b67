"""CAD input: the planar faces of build123d shapes and STEP / BREP files, meshed conformingly.

The pipeline (:func:`mesh_shape`):

1. **Load.** A build123d ``Face`` / ``Sketch`` / ``Part`` / ``Solid`` / ``Compound`` /
   ``Shell``, a closed planar ``Wire``, or a ``.step`` / ``.stp`` / ``.brep`` path
   (build123d's ``import_step`` / ``import_brep``). build123d is imported here only,
   on first use.
2. **Faces.** ``shape.faces()`` in build123d's order. A face whose surface is not a
   plane is skipped with a :class:`NonPlanarFaceWarning` naming it, or refused with
   ``strict=True``.
3. **Edges, once.** Every edge of a meshed face is divided once, on the true curve,
   into ``2 m`` pieces: ``m`` coarse segments no longer than ``2 size`` (and, on a
   curve, turning at most 30 degrees and keeping the chord error of the final
   pieces within ``tolerance``), each with its midpoint. Lines and circles are
   evaluated in closed form with NumPy, other curves with build123d's
   ``positions`` (length mode). Both faces of a shared edge use these nodes, so
   the mesh is conforming across faces; a closed solid of planar faces gives a
   watertight quad surface.
4. **Each face** in its own frame, ``Plane(face)`` (origin at the face's centre,
   ``z`` its outward normal, which build123d orients for reversed faces): the outer
   loop counter-clockwise and the holes clockwise in 2-D, meshed by
   :func:`cadquad._general.mesh_loops`, lifted back: quads are counter-clockwise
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
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad import _tolerance as tol
from cadquad._domain import _signed_area
from cadquad._mesh import QuadMesh
from cadquad.errors import (
    DegenerateDomainError,
    DomainError,
    FormatError,
    InvalidMeshError,
    MeshTooLargeError,
    ParameterError,
)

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
        Each meshed face's area, by build123d.
    area_slack : (F,) float64
        How far the mesh's area may be from it: the chord tolerance times the length
        of the face's curved edges (chords cut inside convex curves, outside holes).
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


def _build123d() -> Any:
    from cadquad._optional import require

    return require("build123d", "CAD input (build123d shapes, STEP and BREP files)")


def load_shape(obj: Any) -> Any:
    """The build123d shape of ``obj``: itself, or the shape in a STEP / BREP file.

    Raises
    ------
    FormatError
        The file is missing or cannot be read.
    DomainError
        The object is not a shape, or an open wire.
    """
    bd = _build123d()
    if isinstance(obj, (str, os.PathLike)):
        path = os.fspath(obj)
        if not os.path.isfile(path):
            raise FormatError(f"no such CAD file: {path!r}")
        suffix = os.path.splitext(path)[1].lower()
        try:
            shape = bd.import_brep(path) if suffix == ".brep" else bd.import_step(path)
        except Exception as exc:  # OCP raises plain exceptions, or ValueError
            raise FormatError(f"could not read {path!r} as {suffix[1:].upper()}: {exc}") from None
        if shape is None or getattr(shape, "_wrapped", None) is None or shape.wrapped.IsNull():
            raise FormatError(f"could not read {path!r} as {suffix[1:].upper()}: the file holds no shape")
        return shape
    if not isinstance(obj, bd.Shape):
        raise DomainError(f"expected a build123d shape or a CAD file path, got {type(obj).__name__}")
    if isinstance(obj, bd.Wire) or (not obj.faces() and obj.wires()):
        wires = [obj] if isinstance(obj, bd.Wire) else list(obj.wires())
        faces = []
        for w in wires:
            if not w.is_closed:
                a, b = w @ 0, w @ 1
                raise DomainError(
                    f"the wire is open: its ends are {(a - b).length:.6g} apart, at "
                    f"({a.X:.6g}, {a.Y:.6g}, {a.Z:.6g}) and ({b.X:.6g}, {b.Y:.6g}, {b.Z:.6g})"
                )
            _check_wire_simple(w)
            faces.append(bd.Face(w))
        return bd.Compound(faces) if len(faces) > 1 else faces[0]
    return obj


def _check_wire_simple(wire: Any) -> None:
    """Refuse a closed wire that crosses itself, naming where (sampled along the wire,
    in the plane that fits it best)."""
    from cadquad.errors import SelfIntersectionError

    pts = np.array([tuple(v) for v in wire.positions(np.linspace(0.0, 1.0, 257)[:-1].tolist())])
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    uv = centred @ vt[:2].T
    ring = shapely.Polygon(uv)
    if not ring.is_valid:
        import re

        reason = shapely.is_valid_reason(ring)
        found = re.findall(r"[-+0-9.eE]+", reason.split("[", 1)[-1]) if "[" in reason else []
        where = ""
        if len(found) >= 2:  # the point shapely names, back in 3-D
            x, y, z = pts.mean(axis=0) + float(found[0]) * vt[0] + float(found[1]) * vt[1]
            where = f" near ({x:.6g}, {y:.6g}, {z:.6g})"
        raise SelfIntersectionError(f"the wire crosses itself{where}: {reason.split('[')[0]}")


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
    """

    kind: str
    area: float
    loops: tuple[tuple[int, ...], ...]
    origin: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    normal: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    x_dir: NDArray[np.float64] = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))


@dataclass(frozen=True)
class Topology:
    """A CAD shape's faces, edges and vertices, with stable indices (``face_i``,
    ``edge_j``): what :func:`mesh_topology` meshes. :func:`topology` builds it from a
    build123d shape; ``plugins/freecad`` builds it from a FreeCAD ``Part.Shape``."""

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
    obj : build123d shape or path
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
    from cadquad._region import GENERAL_SCHEMES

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
    from cadquad._general import MissingSegments, improve_faces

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
    tiny = tol.REL_LENGTH * max(scale, extent) * 1e3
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
        for i in planar:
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
    raised = improve_faces([face_meshes[i].mesh for i in planar], size)
    for i, pts in zip(planar, raised, strict=True):
        face_meshes[i] = replace(face_meshes[i], mesh=replace(face_meshes[i].mesh, points=pts))
    out = _assemble(topo, planar, face_meshes, disc, skipped, chord, scheme)
    xyz = out.points[out.quads]  # each quad's sides directly: no global edge table needed
    longest = float(np.sqrt(((np.roll(xyz, -1, axis=1) - xyz) ** 2).sum(axis=-1)).max())
    if longest > size * (1 + 1e-9):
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
    from cadquad import _memory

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
    m = max(1, math.ceil(length / (2.0 * size) - 1e-9))
    if edge.kind == "LINE":
        return m
    if edge.kind == "CIRCLE":
        r = edge.radius
        turn = length / r
    else:  # measure the turn on a fine sampling
        d = np.diff(edge.sample(128), axis=0)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        turn = float(np.arccos(np.clip((d[1:] * d[:-1]).sum(axis=1), -1, 1)).sum())
        r = length / max(turn, 1e-300)
    m = max(m, math.ceil(turn / math.radians(MAX_TURN_DEG) - 1e-9))
    if chord < r:
        # A final piece turning phi has sagitta r (1 - cos(phi / 2)) <= chord.
        phi = 2.0 * math.acos(1.0 - chord / r)
        m = max(m, math.ceil(turn / (2.0 * phi) - 1e-9))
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


# --- build123d ---------------------------------------------------------------------


def topology(shape: Any) -> Topology:
    """The :class:`Topology` of a build123d shape, in build123d's order of faces and edges."""
    bd = _build123d()
    from OCP.TopExp import TopExp

    faces = list(shape.faces())
    all_edges = list(shape.edges())
    vertices = list(shape.vertices())
    vertex_index = {v: k for k, v in enumerate(vertices)}
    vxyz = np.array([tuple(v) for v in vertices], dtype=np.float64).reshape(-1, 3)
    edge_index = {e: j for j, e in enumerate(all_edges)}
    edges = []
    for e in all_edges:
        # The edge's own direction (its orientation taken into account), from its first vertex.
        a = vertex_index[bd.Vertex(TopExp.FirstVertex_s(e.wrapped, True))]
        b = vertex_index[bd.Vertex(TopExp.LastVertex_s(e.wrapped, True))]
        kind = e.geom_type.name
        edges.append(
            CadEdge(
                kind=kind,
                length=float(e.length),
                start=a,
                end=b,
                sample=partial(_edge_points, e),
                radius=float(e.radius) if kind == "CIRCLE" else 0.0,
            )
        )
    out_faces = []
    for f in faces:
        kind = f.geom_type.name
        if f.geom_type == bd.GeomType.PLANE:
            loops = tuple(tuple(edge_index[e] for e in w.edges()) for w in [f.outer_wire(), *f.inner_wires()])
            plane = bd.Plane(f)
            o, z, x = (np.array(tuple(v), dtype=np.float64) for v in (plane.origin, plane.z_dir, plane.x_dir))
            out_faces.append(CadFace(kind, float(f.area), loops, o, z, x))
        else:  # not meshed: no loops needed (a sphere's poles are edges the shape does not list)
            out_faces.append(CadFace(kind, float(f.area), ()))
    bb = shape.bounding_box()
    return Topology(
        faces=tuple(out_faces),
        edges=tuple(edges),
        vertices=vxyz,
        bbox=np.array([bb.size.X, bb.size.Y, bb.size.Z], dtype=np.float64),
    )


def _length_mode() -> Any:
    return _build123d().PositionMode.LENGTH


def _edge_points(edge: Any, k: int) -> NDArray[np.float64]:
    """``k + 1`` points at equal arc length along the edge, in its own direction."""
    kind = edge.geom_type.name
    a, b = np.array(tuple(edge @ 0)), np.array(tuple(edge @ 1))
    t = np.linspace(0.0, 1.0, k + 1)
    if kind == "LINE":
        return a + t[:, None] * (b - a)
    if kind == "CIRCLE":
        pts = _circle_points(edge, t)
        if pts is not None and np.linalg.norm(pts[0] - a) <= 1e-9 * max(1.0, float(edge.radius)):
            return pts
    return _abscissa_points(edge, k)


def _abscissa_points(edge: Any, k: int) -> NDArray[np.float64]:
    """``k + 1`` points at equal arc length along any curve (OpenCascade's
    ``GCPnts_UniformAbscissa``), in the edge's own direction. build123d's length
    mode was seen to space an ellipse's points by parameter, not by length."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_UniformAbscissa
    from OCP.TopAbs import TopAbs_REVERSED

    ad = BRepAdaptor_Curve(edge.wrapped)
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    ua = GCPnts_UniformAbscissa(ad, k + 1, u0, u1, 1e-12 * max(1.0, float(edge.length)))
    if not ua.IsDone() or ua.NbPoints() != k + 1:
        length = float(edge.length)
        t = np.linspace(0.0, 1.0, k + 1)
        return np.array([tuple(v) for v in edge.positions((t * length).tolist(), _length_mode())])
    pts = []
    for i in range(1, k + 2):  # OpenCascade evaluates one point per call
        p = ad.Value(ua.Parameter(i))
        pts.append((p.X(), p.Y(), p.Z()))
    out = np.array(pts, dtype=np.float64)
    return out[::-1].copy() if edge.wrapped.Orientation() == TopAbs_REVERSED else out


def _circle_points(edge: Any, t: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Points of a circular edge at fractions ``t`` of its length, in closed form."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_REVERSED

    ad = BRepAdaptor_Curve(edge.wrapped)
    circ = ad.Circle()
    c = circ.Location()
    xa, ya = circ.XAxis().Direction(), circ.YAxis().Direction()
    r = circ.Radius()
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    if edge.wrapped.Orientation() == TopAbs_REVERSED:
        u0, u1 = u1, u0
    u = u0 + t * (u1 - u0)
    cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
    return (
        np.array([c.X(), c.Y(), c.Z()])
        + r * cu * np.array([xa.X(), xa.Y(), xa.Z()])
        + r * su * np.array([ya.X(), ya.Y(), ya.Z()])
    )


@dataclass(frozen=True)
class _FaceResult:
    mesh: Any  # the face's cadquad._general.FaceMesh, in its 2-D frame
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
    from cadquad._general import MissingSegments, mesh_loops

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
        area = _signed_area(uv)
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
        area_slack=np.array([chord * _curve_length(topo, i) for i in planar]),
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
        scheme=scheme,
        cad=info,
    )
