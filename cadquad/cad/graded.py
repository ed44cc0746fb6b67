"""Graded sizes on CAD faces: each edge divided by the size along it, each face by its own field.

A graded ``size`` (a callable on ``(N, 3)`` points, :class:`~cadquad.domains.sizing.Refine`,
a list of these with numbers) is a :class:`~cadquad.domains.sizing.Field` over space
(:func:`~cadquad.domains.sizing.cad_size_field`). :func:`cadquad.cad.mesh_topology` then:

- divides every CAD edge once (shared by its faces: conforming) with :class:`GradedEdges`:
  node spacing along the edge follows the size (the coarse nodes at equal shares of the
  integral of ``1 / (2 size)`` along the arc, as the pieces divide a polygon's sides),
  never coarser than the curve rules (turn and chord, :func:`cadquad.cad.faces._initial_count`,
  the chord tolerance being ``size / 50`` at the edge's finest), then more pieces until every
  mesh edge along it is within the size at its midpoint;
- meshes each face by the pieces with the field in the face's own 2-D frame
  (:func:`face_field`: 2-D points lifted to 3-D, then evaluated);
- checks the promise of a graded mesh (:meth:`GradedEdges.check`): no edge longer than
  :data:`~cadquad.domains.sizing.EDGE_SLACK` times the size at its midpoint.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.cad.topology import CadEdge, Topology
from cadquad.domains.sizing import EDGE_SLACK, Field
from cadquad.errors import MeshTooLargeError

__all__ = ["GradedEdges", "face_field", "FINE_PER_SIZE", "MAX_FINE"]

#: Fine samples of an edge per smallest size along it: a node placed on the nearest of them
#: is off its place by at most a 64th of the size.
FINE_PER_SIZE = 32

#: The most fine samples of one edge (beyond: nodes interpolated between them).
MAX_FINE = 2**17

#: The chord tolerance of a graded edge, as a fraction of the smallest size along it.
GRADED_CHORD = 1.0 / 50.0


def face_field(size: Field, origin: NDArray[np.float64], frame: NDArray[np.float64]) -> Field:
    """The field on a planar face's 2-D frame: ``uv`` lifted to ``origin + frame @ uv``."""
    o, f = np.asarray(origin, dtype=np.float64), np.asarray(frame, dtype=np.float64)

    def lift(uv: NDArray[np.float64]) -> NDArray[np.float64]:
        return o + uv @ f.T

    return size.lifted(lift)


class _Edge:
    """One edge's fine samples at equal arc length and the integral of the node density
    along them (the larger of ``1 / (2 size)`` and the curve rules' ``m / length``)."""

    def __init__(
        self, edge: CadEdge, size: Field, initial_count: Callable[[CadEdge, float, float], int], tol: Any
    ):
        self.edge, self.line = edge, edge.kind == "LINE"
        length = edge.length
        k = 64
        for _ in range(4):  # finer while a smaller size turns up between the samples
            pts = edge.sample(k)
            h = size.space(pts)
            want = int(min(MAX_FINE, max(64, math.ceil(FINE_PER_SIZE * length / float(h.min())))))
            if want <= k:
                break
            k = want
        self.fine, self.k = pts, k
        self.chord = float(h.min()) * GRADED_CHORD if tol is None else float(tol)
        self.least = initial_count(edge, math.inf, self.chord)  # the curve rules' count, whatever the size
        dens = np.maximum(0.5 / h, self.least / length) * length  # per unit of the arc's fraction
        self.cum = np.r_[0.0, np.cumsum(0.5 * (dens[1:] + dens[:-1]) / k)]
        self.count = max(self.least, math.ceil(self.cum[-1] - TOL.count))
        self.size = size

    def refine(self) -> None:
        """A few more coarse segments where a mesh edge is longer than the size at its
        midpoint (after the memory check: with far too small a size the nodes alone would
        take minutes to place)."""
        size = self.size
        for _ in range(8):
            nodes = self.points(self.count)[0::2]
            chord = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
            worst = float((chord / size.space(0.5 * (nodes[1:] + nodes[:-1]))).max())
            if worst <= 1.0 + TOL.size:
                break
            self.count = max(self.count + 1, math.ceil(self.count * worst))

    def points(self, count: int) -> NDArray[np.float64]:
        """``4 count + 1`` points along the edge: the ``2 count + 1`` nodes of ``count``
        coarse segments (each at an equal share of the density's integral, its midpoint
        halfway along its arc), and between each two the point halfway along the arc."""
        t = np.interp(
            np.arange(count + 1) / count * self.cum[-1], self.cum, np.linspace(0.0, 1.0, self.k + 1)
        )
        f = np.empty(4 * count + 1)
        f[0::4], f[2::4] = t, 0.5 * (t[:-1] + t[1:])
        f[1::2] = 0.5 * (f[0:-1:2] + f[2::2])
        f[0], f[-1] = 0.0, 1.0
        i = np.rint(f * self.k).astype(np.int64)
        if not self.line and bool(np.all(np.diff(i) > 0)):
            return self.fine[i]  # on the true curve
        # A line, or pieces finer than the samples: between the two samples around each
        # (on a curve off it by the sagitta of a sample spacing at most).
        u = f * self.k
        lo = np.minimum(np.floor(u).astype(np.int64), self.k - 1)
        w = (u - lo)[:, None]
        return self.fine[lo] * (1.0 - w) + self.fine[lo + 1] * w


class GradedEdges:
    """The CAD edges ``used`` divided by a graded ``size``: :attr:`counts` (coarse segments
    per edge, as :func:`cadquad.cad.faces.mesh_topology` keeps them), :meth:`sample` (an
    edge's nodes for any count), :attr:`chord` (the chord tolerance, the largest used)."""

    def __init__(
        self,
        topo: Topology,
        used: Sequence[int],
        size: Field,
        initial_count: Callable[[CadEdge, float, float], int],
        tolerance: float | None,
    ) -> None:
        self.size = size
        self.edges = {j: _Edge(topo.edges[j], size, initial_count, tolerance) for j in used}
        self.counts = {j: e.count for j, e in self.edges.items()}  # the integral's, until refine()
        curved = [e.chord for e in self.edges.values() if not e.line]
        self.chord = max(curved) if curved else min((e.chord for e in self.edges.values()), default=1.0)

    def refine(self) -> None:
        """Every edge's count raised until no mesh edge on it is longer than the size at
        its midpoint (:attr:`counts` then final)."""
        for e in self.edges.values():  # a loop over CAD edges
            e.refine()
        self.counts = {j: e.count for j, e in self.edges.items()}

    def sample(self, j: int, k: int) -> NDArray[np.float64]:
        """Edge ``j`` in ``k`` mesh edges (``k / 2`` coarse segments): ``2 k + 1`` points, as
        :attr:`CadEdge.sample` ``(2 k)`` gives them for a constant size."""
        return self.edges[j].points(k // 2)

    def quads(
        self, topo: Topology, faces: Sequence[int], loops: dict[int, list[list[tuple[int, bool]]]]
    ) -> float:
        """About how many quads the faces take: the integral of ``1 / size^2`` over each, in
        its plane (its loops from the edges' samples)."""
        from cadquad.schemes.pieces.region import graded_count

        total = 0.0
        for i in faces:  # a loop over CAD faces
            face = topo.faces[i]
            z, x = face.normal, face.x_dir
            frame = np.stack([x, np.cross(z, x)], axis=1)
            rings = []
            for loop in loops[i]:
                parts = []
                for j, fwd in loop:  # a loop over a wire's CAD edges
                    e = self.edges[j]
                    pts = e.fine[:: max(1, e.k // 256)]
                    parts.append((pts if fwd else pts[::-1])[:-1])
                rings.append((np.concatenate(parts) - face.origin) @ frame)
            region = shapely.Polygon(rings[0], rings[1:])
            if not region.is_valid:
                region = shapely.make_valid(region)
            total += graded_count(region, face_field(self.size, face.origin, frame), cells=64)
        return total

    def caps(self, results: Sequence[Any]) -> NDArray[np.float64]:
        """The longest edge each band quad of the faces' meshes may have while their worst
        quads are raised (:func:`~cadquad.schemes.pieces.improve.improve_faces`)."""
        from cadquad.schemes.pieces.loops import band_edge_caps

        caps = [
            band_edge_caps(r.mesh, face_field(self.size, r.origin, r.frame))
            for r in results
            if len(r.mesh.band)
        ]
        return np.concatenate(caps) if caps else np.zeros(0)

    def check(self, points: NDArray[np.float64], edges: NDArray[np.int64], slack: float) -> None:
        """The promise of a graded mesh: no edge longer than :data:`EDGE_SLACK` times the size
        at its midpoint (plus ``slack``: vertices off their curves by their tolerance)."""
        a, b = points[edges[:, 0]], points[edges[:, 1]]
        h = self.size.space(0.5 * (a + b))
        ratio = (np.linalg.norm(b - a, axis=1) - slack) / h
        if len(ratio) and float(ratio.max()) > EDGE_SLACK * (1 + TOL.size):
            i = int(np.argmax(ratio))
            at = ", ".join(f"{v:.6g}" for v in 0.5 * (a[i] + b[i]))
            raise MeshTooLargeError(
                f"could not meet the size field: an edge at ({at}) is {float(ratio[i]):.3g} times the size "
                f"at its midpoint (at most {EDGE_SLACK:g} allowed)"
            )
