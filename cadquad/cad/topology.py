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
