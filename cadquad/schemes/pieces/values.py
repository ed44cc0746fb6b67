"""The values passed between the steps of the pieces mesher.

:class:`PlanarPieces` (triangles, quadrilaterals and pentagons sharing whole edges) is
what the triangulation makes (:mod:`~cadquad.schemes.pieces.band`) and the merges change
(:mod:`~cadquad.schemes.pieces.merge`); :class:`FaceMesh` is one face's quads
(:mod:`~cadquad.schemes.pieces.loops`); :class:`MissingSegments` says which boundary
segments the triangulation lost (:class:`BentSegments`: which curved ones bulge too far;
:class:`CrossingSegments`: which ones cross each other), so the caller can divide them finer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import DomainError

__all__ = [
    "PlanarPieces",
    "FaceMesh",
    "MissingSegments",
    "BentSegments",
    "CrossingSegments",
    "loop_of_segment",
]


class MissingSegments(DomainError):
    """Boundary segments the Delaunay triangulation did not recover (other
    boundary nodes lie inside their diametral circles): split them and retry."""

    def __init__(self, segments: NDArray[np.int64]) -> None:
        self.segments = segments
        super().__init__(f"{len(segments)} boundary segment(s) not recovered by the triangulation")


class BentSegments(MissingSegments):
    """Boundary segments on a curve bulging so far into the face (a hole a little way from
    the outline, say) that a quad holding the curve's midpoint is not strictly convex:
    divided finer, their midpoints come four times closer to their chords."""

    def __init__(self, segments: NDArray[np.int64]) -> None:
        super().__init__(segments)
        self.args = (f"{len(segments)} curved boundary segment(s) too coarse for the face: quads not convex",)


class CrossingSegments(MissingSegments):
    """Boundary segments that cross each other: the chord of a curve cutting across a
    corner of another loop close to it (a hole near a round outline), or the chords of two
    curves meeting at a zero-degree corner. Divided finer, each chord comes four times
    closer to its curve. ``at``: a point where two cross, in the loops' coordinates."""

    def __init__(self, segments: NDArray[np.int64], at: NDArray[np.float64]) -> None:
        super().__init__(segments)
        self.at = at
        self.args = (
            f"{len(segments)} of its boundary segments cross each other (chords of curves too close)",
        )


@dataclass(frozen=True)
class PlanarPieces:
    """Triangles and quadrilaterals covering a face, sharing whole edges."""

    points: NDArray[np.float64]  # (N, 2): the boundary nodes first, then interior nodes
    triangles: NDArray[np.int64]  # (T, 3) counter-clockwise
    quads: NDArray[np.int64]  # (Q, 4) counter-clockwise, convex
    n_direct: int = 0  # the first quads are lattice cells taken as they are
    pentagons: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 5), dtype=np.int64))


@dataclass(frozen=True)
class FaceMesh:
    """The quads of one face: nodes ``0 .. n_boundary - 1`` are the caller's boundary
    nodes (the coarse nodes of every loop, then their midpoints, in loop order)."""

    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    n_boundary: int
    pieces: PlanarPieces
    #: The quads that smoothing moved (the triangulated band; the lattice cells taken
    #: as they are stay): where :func:`~cadquad.schemes.pieces.improve.improve_faces` works.
    band: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    #: With ``shared=True``: the node of each of the caller's coarse nodes (loops that
    #: touch give the touching point once); ``None`` when each is its own node, in order.
    coarse_node: NDArray[np.int64] | None = None
    #: A face meshed as another's turned and moved (a
    #: :class:`~cadquad.schemes.pieces.reuse.Turned`: that face's mesh, and how);
    #: ``None`` for a face meshed on its own.
    turned: Any = None


def loop_of_segment(segments: NDArray[np.int64]) -> NDArray[np.int64]:
    """Which closed loop each segment belongs to (segments run loop by loop, each loop's
    last segment returning to its first node)."""
    closes = segments[:, 1] < segments[:, 0]  # the segment back to the loop's start
    return np.concatenate([[0], np.cumsum(closes)[:-1]]).astype(np.int64)
