"""Node renumbering on arrays: reverse Cuthill-McKee (scipy.sparse.csgraph) to shrink the bandwidth."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.optional import require

__all__ = ["bandwidth", "rcm_order"]


def bandwidth(conn: NDArray[np.int64]) -> int:
    """Half-bandwidth of the node graph of elements ``conn`` (M, k): ``max |i - j|`` over
    nodes sharing an element.

    Examples
    --------
    >>> bandwidth(np.array([[0, 1, 5, 4], [1, 2, 6, 5]]))
    5
    """
    if not len(conn):
        return 0
    return int((conn.max(axis=1) - conn.min(axis=1)).max())


def rcm_order(conn: NDArray[np.int64], n_points: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The reverse Cuthill-McKee order of the nodes of elements ``conn``: ``order`` (the
    old node at each new place) and ``new`` (the new number of each old node).

    Examples
    --------
    >>> order, new = rcm_order(np.array([[0, 3, 1, 2]]), 4)
    >>> bool((new[order] == np.arange(4)).all())
    True
    """
    sparse = require("scipy.sparse", "reverse Cuthill-McKee renumbering")
    csgraph = require("scipy.sparse.csgraph", "reverse Cuthill-McKee renumbering")
    k = conn.shape[1]
    rows = np.repeat(conn, k, axis=1).ravel()
    cols = np.tile(conn, (1, k)).ravel()
    graph = sparse.csr_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n_points, n_points))
    order = np.asarray(csgraph.reverse_cuthill_mckee(graph, symmetric_mode=True), dtype=np.int64)
    new = np.empty(n_points, dtype=np.int64)
    new[order] = np.arange(n_points, dtype=np.int64)  # old node -> new node
    return order, new
