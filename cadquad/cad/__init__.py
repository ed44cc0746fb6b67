"""CAD input: the planar faces of build123d / OCP shapes and STEP / BREP files, meshed conformingly.

Everything is read with OpenCascade's Python binding OCP (which build123d runs on),
imported on first use; build123d itself is never imported here (its import costs
seconds). Where it matters the reading replicates build123d's, so faces and edges
come in build123d's order and meshes are bit-identical to reading through it
(``tests/test_occ_reader.py``).

The pipeline (:func:`mesh_shape`), by module:
``topology`` (the kernel-neutral :class:`Topology`), ``occ`` (loading), ``occ_topology``
(an OCP shape's topology), ``faces`` (the face mesher, :func:`mesh_topology`):

1. **Load** (:func:`load_shape`). A build123d ``Face`` / ``Sketch`` / ``Part`` /
   ``Solid`` / ``Compound`` / ``Shell`` (its ``wrapped`` shape), an OCP
   ``TopoDS_Shape``, a closed planar wire (made a face), or a ``.step`` / ``.stp`` /
   ``.brep`` path (read as build123d's ``import_step`` / ``import_brep`` read it).
2. **Faces** (:func:`topology`), in build123d's ``shape.faces()`` order. A face whose
   surface is not a plane and not flat within the face's tolerance (an exported flat
   B-spline is meshed in its plane) is skipped with a :class:`NonPlanarFaceWarning`
   naming it, or refused with ``strict=True``. A planar face that cannot be meshed is
   left out whole and named (:class:`FaceNotMeshedWarning`, ``QuadMesh.cad.failed``;
   ``strict=True`` raises). Several solids are meshed solid by solid (sets ``solid_k``),
   or, with ``conform=True``, imprinted first (:mod:`cadquad.cad.imprint`).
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
   :func:`cadquad.schemes.pieces.loops.mesh_loops` (a face of four straight sides whose
   opposite sides carry matching nodes: its grid, :func:`cadquad.schemes.pieces.grid.grid_face`,
   named in ``m.cad.face_schemes``), lifted back: quads are counter-clockwise
   about the face's outward normal.

Sets, with stable names in build123d's order: ``cell_sets["face_i"]`` (the quads of
``shape.faces()[i]``), ``point_sets["face_i"]`` (its nodes), ``point_sets["edge_j"]``
and ``edge_sets["edge_j"]`` (the nodes and mesh edges along ``shape.edges()[j]``, in
the edge's own direction; a closed edge's seam node is listed once, first) and
``cell_sets["edge_j"]`` (the quads with a side on it). No set lists a member twice.
"""

from __future__ import annotations

from cadquad.cad.faces import DEFAULT_CHORD, MAX_TURN_DEG, mesh_topology
from cadquad.cad.imprint import mesh_conformed
from cadquad.cad.occ import load_shape
from cadquad.cad.occ_topology import mesh_shape, topology
from cadquad.cad.topology import (
    CadEdge,
    CadFace,
    CadInfo,
    FaceNotMeshedWarning,
    NonPlanarFaceWarning,
    Topology,
)

__all__ = [
    "mesh_shape",
    "mesh_conformed",
    "mesh_topology",
    "load_shape",
    "topology",
    "Topology",
    "CadFace",
    "CadEdge",
    "NonPlanarFaceWarning",
    "FaceNotMeshedWarning",
    "CadInfo",
    "MAX_TURN_DEG",
    "DEFAULT_CHORD",
]
