"""Tolerances, in one place: the frozen :data:`TOL`.

Every geometric tolerance of cadquad is a field of :class:`Tolerances`. They are
relative: a length tolerance is a fraction of the model's size (the diagonal of its
bounding box, :func:`model_scale`, or the length it is compared with), so meshing a
part in metres or in micrometres gives the same decisions; a slack is a fraction of
the quantity it loosens (``size * (1 + TOL.size)``).

Algorithm parameters (how fine a lattice is, how fast sizes grade, when triangles
merge, how smoothing steps) are not tolerances: each scheme keeps its own in a
parameters object (:class:`cadquad.schemes.pieces.params.PiecesParams`), the
smoothing kernel in :mod:`cadquad.kernels.smoothing`.

Examples
--------
>>> TOL.length
1e-10
>>> TOL.length * model_scale([[0.0, 0.0], [3.0, 4.0]])  # two points this close are one
5e-10
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Tolerances", "TOL", "model_scale"]


@dataclass(frozen=True)
class Tolerances:
    """The tolerances (see the module docstring); one instance, :data:`TOL`."""

    #: Two vertices closer than ``length * scale`` coincide; a point nearer the
    #: boundary than that is not strictly inside.
    length: float = 1e-10
    #: Turning tolerance at a vertex, as the sine of the turn angle: a vertex whose
    #: turn is within this of a straight line is collinear (180 deg) and accepted; a
    #: right turn beyond it makes the polygon non-convex (and a layer node's corner reflex).
    sin_collinear: float = 1e-9
    #: A quad corner whose sine (its cross product over its two edges' lengths, the
    #: scaled Jacobian there) is below this is collinear: :meth:`QuadMesh.validate`
    #: rejects the quad (a triangle in disguise, convex by rounding only).
    corner_sine: float = 1e-6
    #: A side shorter than this times the size is named as the cause when the pieces'
    #: mesh fails validation (two vertices all but coinciding: the quads at them get a
    #: flat corner), instead of an unknown failure.
    tiny_side: float = 1e-5
    #: The paper's schemes refuse quads shorter than this many ulps of the polygon's largest
    #: coordinate: the rounding of their nodes would flip or flatten their corners.
    element_ulps: float = 256.0
    #: Relative tolerance of :meth:`QuadMesh.validate`'s area check.
    area_check: float = 1e-10
    #: Units in the last place of a mesh's largest coordinate that a node on a slanted side
    #: may be off it by rounding alone: far from the origin (1e8 away, 1 across) float64
    #: cannot put it nearer, and :meth:`QuadMesh.validate` must not ask it to.
    rounding_ulps: float = 4.0
    #: An edge meets the size asked for when no longer than ``size * (1 + size)``
    #: (rounding of the constructions, not a looser size).
    size: float = 1e-9
    #: Counts of pieces as ``ceil(length / h - count)``: a length that is a whole
    #: number of ``h`` takes that many pieces, not one more by rounding.
    count: float = 1e-9
    #: The slack of exact constructions: the paper's ``n`` for a size, the largest edge
    #: smoothing's search may make, arc-length positions along a polygon's boundary,
    #: OpenCascade's arc-length sampling of a curve.
    exact: float = 1e-12
    #: shapely's inscribed-circle and polylabel searches stop this close (times the
    #: polygon's scale) to the best interior point.
    interior_search: float = 1e-6
    #: A mapped layout with an edge shorter than this times its mean edge has nodes
    #: that all but coincide: it is not used.
    layout_edge: float = 1e-6
    #: A mapped layout covers the polygon once when its quads' areas add up to the
    #: polygon's within this fraction (a fold-over would count twice).
    layout_area: float = 1e-9
    #: Nodes of a side divided alike at sharp corners closer than this fraction of the
    #: side are one node.
    merge_nodes: float = 1e-6
    #: A straight-sided quadrilateral face gets its grid directly when the nodes of
    #: opposite sides sit at the same fractions of their length within this.
    grid_match: float = 1e-6
    #: The pieces' lattice is refined no finer than this fraction of its longer side.
    finest: float = 1e-9
    #: A move of the worst-quad search counts only when it raises the smallest scaled
    #: Jacobian by more than this (rounding is not an improvement).
    jacobian: float = 1e-9
    #: Rounding slack of the quality ranges, relative to the bound: a square's angles
    #: computed as 90.00000000000001 deg are not "outside 45..90".
    quality_range: float = 1e-9
    #: A 3-D mesh is planar (drawn in its own plane) when its points' smallest singular
    #: value is below this fraction of the largest.
    planar: float = 1e-9
    #: A circle's closed-form points are used when their first lies this close (times
    #: ``max(1, radius)``) to the edge's own start.
    circle_start: float = 1e-9
    #: Edges of a build123d ``Curve`` are joined into wires when their ends are this
    #: close, in model units (as build123d's ``Wire.combine`` joins them).
    wire_join: float = 1e-9
    #: The smallest divisor: guards divisions by a length or weight that may be zero,
    #: far below anything a mesh holds (not a geometric decision).
    divisor: float = 1e-300


#: The tolerances of cadquad.
TOL = Tolerances()


def size_met(longest: float, size: float, reach: float) -> bool:
    """Whether an edge ``longest`` long meets ``size`` in a mesh whose largest coordinate
    is ``reach``: within ``size * (1 + TOL.size)``, plus the rounding of the nodes' own
    coordinates (``TOL.rounding_ulps`` of ``reach``), which far from the origin is more
    than ``TOL.size`` of a small size (edges 4.4e-4 long 1.3e4 from the origin: 4e-9 of the size).

    Examples
    --------
    >>> size_met(1.0 + 1e-10, 1.0, 1.0), size_met(1.0 + 1e-8, 1.0, 1.0)
    (True, False)
    >>> size_met(4.4e-4 * (1 + 4e-9), 4.4e-4, 13425.5)
    True
    """
    rounding = TOL.rounding_ulps * float(np.finfo(np.float64).eps) * abs(float(reach))
    return float(longest) <= float(size) * (1.0 + TOL.size) + rounding


def model_scale(points: ArrayLike) -> float:
    """Return the diagonal of the bounding box of ``points`` (at least tiny).

    Examples
    --------
    >>> model_scale([[0.0, 0.0], [3.0, 4.0]])
    5.0
    >>> model_scale([[0.0, 0.0, 0.0], [1.0, 2.0, 2.0]])
    3.0
    """
    p = np.asarray(points, dtype=np.float64)
    # Column by column: numpy's p.max(axis=0) on (N, 3) costs 30 x more (the same bits;
    # cadquad.kernels.rows.column_max says why, a layer up).
    if p.ndim == 2:
        span = np.array([c.max() - c.min() for c in p.T])  # a loop over the coordinates
    else:
        span = p.max(axis=0) - p.min(axis=0)
    return float(np.linalg.norm(span)) or 1.0
