"""The CAD edges' mesh nodes for the whole part, numbered once.

:class:`Discretization` numbers the part's nodes on its CAD edges (the vertices first,
then each edge's inner nodes) and holds their coordinates: every face reads its loops'
nodes from it, so faces sharing an edge share its nodes exactly
(:func:`cadquad.cad.faces.mesh_topology`, :func:`cadquad.cad.assemble.assemble`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.cad.topology import Topology

if TYPE_CHECKING:
    from cadquad.cad.graded import GradedEdges

__all__ = ["Discretization"]


class Discretization:
    """Global node numbering of the edges: the vertices first, then each edge's inner nodes."""

    def __init__(
        self,
        topo: Topology,
        counts: dict[int, int],
        samples: dict[tuple[int, int], NDArray[np.float64]] | None = None,
        graded: GradedEdges | None = None,
    ) -> None:
        self.counts = dict(counts)
        samples = {} if samples is None else samples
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
        self.curve_mid: dict[int, NDArray[np.float64]] = {}
        fine_of = []
        for j, k in counts.items():  # a loop over CAD edges
            if (j, 2 * k) not in samples:  # kept across recovery attempts: only changed edges resampled
                samples[j, 2 * k] = graded.sample(j, 2 * k) if graded else topo.edges[j].sample(4 * k)
            fine = samples[j, 2 * k]  # the nodes, and halfway between them
            if topo.edges[j].kind != "LINE":
                self.curve_mid[j] = fine[1::2]  # mid-edge nodes of second-order elements
            fine_of.append(fine)
        # Every edge's node ids at once: its two vertices at the ends, its inner nodes
        # numbered on from the vertices, edge after edge.
        pieces = 2 * np.array(list(counts.values()), dtype=np.int64).reshape(-1)
        first = np.cumsum(pieces + 1) - (pieces + 1)  # where each edge's ids start
        inner = n + np.cumsum(pieces - 1) - (pieces - 1)  # each edge's first inner id
        ids = np.repeat(inner - first - 1, pieces + 1) + np.arange(int((pieces + 1).sum()), dtype=np.int64)
        ids[first], ids[first + pieces] = new[ends[:, 0]], new[ends[:, 1]]
        for j, a, b in zip(counts, first.tolist(), (first + pieces + 1).tolist(), strict=True):
            self.nodes[j] = ids[a:b]
        n += int((pieces - 1).sum())
        self.n_nodes = n
        # Every node's coordinates, once (each face reads its loops from them).
        self.points = np.concatenate([self.vertices, *(fine[2:-1:2] for fine in fine_of)]).reshape(-1, 3)
