"""Node renumbering: reverse Cuthill-McKee (scipy.sparse.csgraph) to shrink the bandwidth."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad._base.optional import require

if TYPE_CHECKING:
    from cadquad._mesh import QuadMesh

__all__ = ["bandwidth", "renumbered"]


def bandwidth(mesh: QuadMesh) -> int:
    """Half-bandwidth of the node graph: ``max |i - j|`` over nodes sharing an element."""
    conn = mesh.cells[1]
    if not len(conn):
        return 0
    return int((conn.max(axis=1) - conn.min(axis=1)).max())


def renumbered(mesh: QuadMesh) -> QuadMesh:
    """Return ``mesh`` with its nodes in reverse Cuthill-McKee order (same elements,
    same sets, same geometry); see :attr:`QuadMesh.bandwidth` before and after.

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh("eight_sided", divisions=16)
    >>> r = m.renumbered()
    >>> r.bandwidth < m.bandwidth, len(r.quads) == len(m.quads)
    (True, True)
    """
    from dataclasses import replace

    sparse = require("scipy.sparse", "reverse Cuthill-McKee renumbering")
    csgraph = require("scipy.sparse.csgraph", "reverse Cuthill-McKee renumbering")
    conn = mesh.cells[1]
    n = len(mesh.points)
    k = conn.shape[1]
    rows = np.repeat(conn, k, axis=1).ravel()
    cols = np.tile(conn, (1, k)).ravel()
    graph = sparse.csr_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    order = np.asarray(csgraph.reverse_cuthill_mckee(graph, symmetric_mode=True), dtype=np.int64)
    new = np.empty(n, dtype=np.int64)
    new[order] = np.arange(n, dtype=np.int64)  # old node -> new node

    def remap(a: NDArray[np.int64] | None) -> NDArray[np.int64] | None:
        return None if a is None else new[a]

    return replace(
        mesh,
        points=mesh.points[order],
        quads=new[mesh.quads],
        triangles6=remap(mesh.triangles6),
        elements=remap(mesh.elements),
        point_sets={k: new[v] for k, v in mesh.point_sets.items()},
        edge_sets={k: new[v] for k, v in mesh.edge_sets.items()},
        cad=None if mesh.cad is None else replace(mesh.cad, curve_edges=new[mesh.cad.curve_edges]),
    )
