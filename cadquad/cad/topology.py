"""The kernel-neutral description of a CAD shape that the face mesher reads.

Any CAD kernel can fill these: :mod:`cadquad.cad.occ_topology` does it from OpenCascade
(build123d, STEP, BREP) and ``plugins/freecad`` from a FreeCAD ``Part.Shape``.
:class:`CadInfo` is what a CAD mesh records about the faces it was made from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


class NonPlanarFaceWarning(UserWarning):
    """A face of the shape is not planar and was not meshed."""


class FaceNotMeshedWarning(UserWarning):
    """A planar face could not be meshed; the others were (``QuadMesh.cad.failed`` says
    which and why; ``strict=True`` raises instead)."""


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
    failed : tuple of str
        Planar faces that could not be meshed, each as ``"face_i: why"`` (a
        :class:`FaceNotMeshedWarning` named them too). The other faces were meshed whole.
    bodies : int
        An assembly of several solids: how many (``cell_sets`` / ``point_sets``
        ``"solid_k"`` hold each one's quads and nodes). Each solid is meshed on its own
        nodes, so where solids touch without sharing faces or edges their nodes coincide;
        :meth:`QuadMesh.validate` accepts that between different solids. 0 otherwise.
    conformed : bool
        The solids were imprinted first (``conform=True``): faces and edges where they
        touch are meshed once and shared, no nodes coincide.
    tolerance : float
        The chord tolerance used.
    curve_edges : (B, 2) int64
        The mesh edges along curved CAD edges (node pairs) ...
    curve_points : (B, 3) float64
        ... and the point of the curve halfway between their nodes: where
        :meth:`QuadMesh.second_order` puts their mid-edge nodes.
    face_schemes : tuple of str
        How each meshed face was meshed: the scheme asked for (``"pieces"``,
        ``"triangles"``), or ``"grid"`` for a face of four straight sides whose opposite
        sides carry matching nodes, made a structured grid directly
        (:func:`cadquad.schemes.pieces.grid.grid_face`), or ``"mapped"`` for a face of four
        logical sides (chains of edges, maybe curved) made its transfinite grid after the
        part's interval assignment (:mod:`cadquad.cad.intervals`).
    unmapped : tuple of str
        Faces of four logical sides meshed by the pieces mesher instead, each as
        ``"face_i: not mapped: why"``.
    cracks : tuple of str
        The slit edges (a wire running out along them and back) meshed as cracks, as
        ``"edge_j"`` (:mod:`cadquad.cad.crack`): their ``edge_j`` sets hold both sides.
    crack_pairs : (P, 2) int64
        Each node on a crack and its copy on the other side, at the same coordinates
        (a tip is one node, not listed): the only coincident nodes
        :meth:`QuadMesh.validate` accepts within a solid.
    """

    faces: tuple[str, ...]
    normals: NDArray[np.float64]
    origins: NDArray[np.float64]
    areas: NDArray[np.float64]
    area_slack: NDArray[np.float64]
    skipped: tuple[str, ...]
    tolerance: float
    failed: tuple[str, ...] = ()
    bodies: int = 0
    conformed: bool = False
    curve_edges: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    curve_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    face_schemes: tuple[str, ...] = ()
    unmapped: tuple[str, ...] = ()
    cracks: tuple[str, ...] = ()
    crack_pairs: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))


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
        ``"PLANE"`` or the surface's name (``"CYLINDER"``, ...); planes and flat faces
        (``flat``) are meshed.
    area : float
        The face's area, by the CAD kernel (NaN for a face not meshed, from
        ``topology(shape, curved_areas=False)``).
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
    flat : bool
        A surface not typed a plane (a B-spline, say) that is flat within the face's
        tolerance: meshed in its plane (``origin``, ``normal``, ``x_dir``) like a plane.
    """

    kind: str
    area: float
    loops: tuple[tuple[int, ...], ...]
    origin: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    normal: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    x_dir: NDArray[np.float64] = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    tolerance: float = 0.0
    flat: bool = False

    @property
    def planar(self) -> bool:
        """Meshed: typed a plane, or flat within its tolerance."""
        return self.kind == "PLANE" or self.flat


@dataclass(frozen=True)
class Topology:
    """A CAD shape's faces, edges and vertices, with stable indices (``face_i``,
    ``edge_j``): what :func:`mesh_topology` meshes. :func:`topology` builds it from an
    OCP or build123d shape; ``plugins/freecad`` builds it from a FreeCAD ``Part.Shape``."""

    faces: tuple[CadFace, ...]
    edges: tuple[CadEdge, ...]
    vertices: NDArray[np.float64]  # (V, 3)
    bbox: NDArray[np.float64]  # (3,): the bounding box's sides
    #: The faces of each solid (indices into ``faces``), in the kernel's order of solids.
    solids: tuple[tuple[int, ...], ...] = ()

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.bbox))
