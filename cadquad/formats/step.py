"""STEP (``.step``, ``.stp``) and OpenCascade BREP (``.brep``) export through build123d.

The mesh becomes one connected shell of flat faces, so it opens in CAD as a
surface body that can be measured, cut or thickened:

- every node used by a quad becomes one CAD vertex and every mesh edge one
  straight CAD edge, shared by the faces on both sides. The topology is
  numbered once by construction, so nothing is sewn or merged by tolerance
  afterwards, and the shell has exactly the mesh's edges;
- every planar quad becomes one planar face whose normal follows the quad's
  winding (``+z`` for a 2-D counter-clockwise mesh). A quad is planar when
  its four nodes lie within ``TOL.length`` times the model's size of their
  mean plane; every quad of a 2-D mesh is;
- a non-planar quad (a 3-D mesh on a curved surface) becomes two flat
  triangular faces, cut along its shorter diagonal like
  :func:`cadquad.formats.trimesh_formats.split_quads`. That keeps every face planar and
  every face through the mesh's nodes exactly; a bilinear patch per quad
  would keep one face per quad but needs pcurves per face and edge and a
  B-spline surface that CAD tools handle less well than planes.

OpenCascade has no array interface, so :func:`to_shell` loops in Python over
the used nodes, edges and faces to build the OCP objects (a few OCP calls
each); everything else (edge table, orientations, planes, planarity) is
vectorized. Building takes about 0.06 ms per face; most of the time of a
STEP write is OpenCascade's STEP translator (see :func:`write_step`).

Second-order meshes: :func:`to_shell` builds their corner quads
(``mesh.quads``); the file writers are registered for linear meshes only
(``max_order`` 1), as a file of the corners would silently drop the mid-edge
nodes. No reader: meshing a STEP file is the CAD adapter's job, not a format's.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad._base.optional import require
from cadquad._base.tolerance import TOL
from cadquad.errors import FormatError
from cadquad.formats import Format, register
from cadquad.formats.trimesh_formats import lift, split_quads

if TYPE_CHECKING:
    import build123d

    from cadquad.quadmesh import QuadMesh

__all__ = ["to_shell", "write_step", "write_brep", "cad_faces"]

#: STEP length units (build123d's :class:`~build123d.Unit` names, lower case).
UNITS = ("mc", "mm", "cm", "m", "in", "ft")


def cad_faces(
    mesh: QuadMesh,
) -> tuple[
    NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]
]:
    """The flat faces :func:`to_shell` builds, as arrays (numpy only).

    Parameters
    ----------
    mesh : QuadMesh

    Returns
    -------
    points : (N, 3) float64
        ``mesh.points``, 2-D points lifted to ``z = 0``.
    loops : (F, 4) int64
        Node loops of the faces, wound like their quads; a triangle ``(a, b, c)``
        (half of a non-planar quad) is stored as ``(a, b, c, c)``.
    origins, normals : (F, 3) float64
        A point on each face's plane (the mean of its nodes) and the plane's
        unit normal, oriented by the winding.
    quad_of_face : (F,) int64
        The quad each face comes from, non-decreasing; equal to
        ``arange(M)`` when every quad is planar.

    Raises
    ------
    FormatError
        If a quad or triangle has zero area (no plane to put it on).

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, scheme="quads")
    >>> points, loops, origins, normals, qof = cad_faces(m)
    >>> loops.shape, normals[0].tolist(), bool((qof == range(6)).all())
    ((6, 4), [0.0, 0.0, 1.0], True)
    """
    p = lift(mesh.points)
    q = np.asarray(mesh.quads, dtype=np.int64)
    scale = float(np.linalg.norm(np.ptp(p, axis=0))) if len(p) else 1.0
    normal, origin = _planes(p, q)
    deviation = np.abs(np.einsum("mkj,mj->mk", p[q] - origin[:, None, :], normal)).max(axis=1, initial=0.0)
    folded = deviation > TOL.length * (scale or 1.0)

    counts = 1 + folded.astype(np.int64)
    quad_of_face = np.repeat(np.arange(len(q), dtype=np.int64), counts)
    loops = q[quad_of_face]
    if folded.any():
        tri, _ = split_quads(p, q[folded])
        first = (np.cumsum(counts) - counts)[folded]
        pad = tri[:, [0, 1, 2, 2]]
        loops[first] = pad[0::2]
        loops[first + 1] = pad[1::2]
    normal, origin = _planes(p, loops)
    return p, loops, origin, normal, quad_of_face


def _planes(
    p: NDArray[np.float64], loops: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit normals (by the diagonals' cross product, Newell's normal of a quad,
    also right for a padded triangle ``(a, b, c, c)``) and node means of ``loops``."""
    c = p[loops]
    n = np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1])
    length = np.linalg.norm(n, axis=1)
    if len(p):
        flat = length <= (TOL.length * float(np.linalg.norm(np.ptp(p, axis=0)))) ** 2
    else:
        flat = np.zeros(len(loops), dtype=bool)
    if flat.any():
        i = int(np.flatnonzero(flat)[0])
        raise FormatError(
            f"{int(flat.sum())} face(s) of zero area cannot go into a CAD model; "
            f"first: nodes {loops[i].tolist()} at {np.array2string(c[i], precision=6, separator=', ')}"
        )
    triangle = loops[:, 3] == loops[:, 2]
    origin = (c[:, :3].sum(axis=1) + np.where(triangle[:, None], 0.0, c[:, 3])) / np.where(
        triangle, 3.0, 4.0
    )[:, None]
    return n / length[:, None], origin


def to_shell(mesh: QuadMesh) -> build123d.Shell:
    """The mesh as one build123d :class:`~build123d.Shell` of flat faces.

    See the module docstring for what becomes what. Faces come in quad order
    (the ``quad_of_face`` of :func:`cad_faces`).

    Parameters
    ----------
    mesh : QuadMesh
        A first-order mesh, or a second-order one, whose corner quads
        (``mesh.quads``) are exported. 2-D or 3-D.

    Returns
    -------
    build123d.Shell
        One face per planar quad, two per non-planar quad, edges shared.

    Raises
    ------
    FormatError
        If the mesh has no quads, or a quad has zero area.
    MissingDependencyError
        If build123d is not installed (extra ``cad``).

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    >>> shell = to_shell(m)
    >>> len(shell.faces()), len(shell.edges()) == len(m.edges)
    (96, True)
    >>> bool(abs(shell.area - m.area) < 1e-9 * m.area)
    True
    """
    bd = require("build123d", "writing STEP or BREP")
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.Precision import Precision
    from OCP.ShapeFix import ShapeFix_ShapeTolerance
    from OCP.TopoDS import TopoDS_Shell, TopoDS_Vertex, TopoDS_Wire

    if len(mesh.quads) == 0:
        raise FormatError("cannot export a mesh without quads to a CAD model")
    p, loops, origins, normals, _ = cad_faces(mesh)

    # Edge table: each face side once, degenerate sides of padded triangles dropped.
    sides = loops[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
    real = sides[..., 0] != sides[..., 1]
    lo, hi = sides.min(axis=2), sides.max(axis=2)
    n = np.int64(len(p))
    keys, inverse = np.unique((lo * n + hi)[real], return_inverse=True)
    side_edge = np.full(real.shape, -1, dtype=np.int64)
    side_edge[real] = inverse.ravel()
    reverse = sides[..., 0] > sides[..., 1]
    used = np.unique(loops)

    # Model-sized tolerance where that exceeds OpenCascade's default (huge models).
    scale = float(np.linalg.norm(np.ptp(p, axis=0)))
    tolerance = max(Precision.Confusion_s(), TOL.length * scale)

    builder = BRep_Builder()
    vertices: list[TopoDS_Vertex | None] = [None] * len(p)
    for i, (x, y, z) in zip(used.tolist(), p[used].tolist(), strict=True):
        v = TopoDS_Vertex()
        builder.MakeVertex(v, gp_Pnt(x, y, z), Precision.Confusion_s())
        vertices[i] = v
    edges = [
        BRepBuilderAPI_MakeEdge(vertices[a], vertices[b]).Edge()
        for a, b in zip((keys // n).tolist(), (keys % n).tolist(), strict=True)
    ]

    shell = TopoDS_Shell()
    builder.MakeShell(shell)
    for f, (face_edges, face_reverse, o, nrm) in enumerate(
        zip(side_edge.tolist(), reverse.tolist(), origins.tolist(), normals.tolist(), strict=True)
    ):
        wire = TopoDS_Wire()
        builder.MakeWire(wire)
        for k, r in zip(face_edges, face_reverse, strict=True):
            if k >= 0:
                builder.Add(wire, edges[k].Reversed() if r else edges[k])
        wire.Closed(True)
        maker = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(*o), gp_Dir(*nrm)), wire, True)
        if not maker.IsDone():
            raise FormatError(f"OpenCascade could not make face {f} (nodes {loops[f].tolist()})")
        builder.Add(shell, maker.Face())
    shell.Closed(False)
    if tolerance > Precision.Confusion_s():
        ShapeFix_ShapeTolerance().SetTolerance(shell, tolerance)
    return bd.Shell(shell)


def _unit(unit: str) -> object:
    bd = require("build123d", "writing STEP")
    key = str(unit).lower()
    if key not in UNITS:
        raise FormatError(f"unknown STEP length unit {unit!r}; choose one of: {', '.join(UNITS)}")
    return bd.Unit[key.upper()]


def write_step(
    mesh: QuadMesh, path: str | os.PathLike[str], *, unit: str = "mm", pcurves: bool = False
) -> None:
    """Write ``mesh`` as a STEP AP214 file of one shell of flat faces (:func:`to_shell`).

    Parameters
    ----------
    mesh : QuadMesh
    path : path
        The file to write (any suffix: the writer is always STEP).
    unit : {"mm", "m", "cm", "mc", "in", "ft"}
        The length unit of the mesh's coordinates. OpenCascade writes STEP in
        millimetres, so coordinates are converted: with ``unit="m"`` a
        mesh of the unit square becomes a 1000 mm square, its true size.
        (``"mc"`` is build123d's name for micrometres.)
    pcurves : bool
        Also write each edge's curve in each face's parameter plane. CAD
        readers rebuild them for planar faces, so they are off by default:
        with them the file is about 2.6 times as large and 1.7 times as slow
        to write.

    Raises
    ------
    FormatError
        If the mesh cannot be a CAD model (see :func:`to_shell`) or the write fails.
    MissingDependencyError
        If build123d is not installed (extra ``cad``).

    Notes
    -----
    Measured on one core (build123d 0.13, OCP 8.0.1; unit square, planar
    quads): 1,014 quads 0.19 s and 1.1 MB, 10,086 quads 2.2 s and 11 MB;
    building the shell is about 0.06 ms per face (0.6 s of the 2.2 s), the
    rest is OpenCascade's STEP translator.
    """
    bd = require("build123d", "writing STEP")
    shell = to_shell(mesh)
    shell.label = f"cadquad mesh, {len(mesh.quads)} quads"
    try:
        bd.export_step(shell, os.fspath(path), unit=_unit(unit), write_pcurves=pcurves)
    except RuntimeError as exc:
        raise FormatError(f"cannot write STEP {os.fspath(path)!r}: {exc}") from None


def write_brep(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    """Write ``mesh`` as an OpenCascade BREP file of one shell of flat faces (:func:`to_shell`).

    BREP is OpenCascade's native format (FreeCAD, CadQuery, build123d read it);
    it stores the shape exactly as built, with no translation: about half
    the size of the STEP file and under half the time to write (10,086 quads:
    0.85 s, 5.4 MB).
    """
    bd = require("build123d", "writing BREP")
    shell = to_shell(mesh)
    if not bd.export_brep(shell, os.fspath(path)):
        raise FormatError(f"cannot write BREP {os.fspath(path)!r}")


register(
    Format(
        "step", (".step", ".stp"), write_step, None, "STEP shell of planar faces via build123d (no reader)"
    )
)
register(Format("brep", (".brep",), write_brep, None, "OpenCascade BREP shell of planar faces (no reader)"))
