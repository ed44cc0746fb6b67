"""Second-order elements on arrays: Q8 and Q9 from quads, mid-edge nodes numbered once.

Node orders are meshio's / VTK's: the four corners counter-clockwise, then the
mid-edge nodes of edges 0-1, 1-2, 2-3, 3-0, then (Q9) the centre; six-node
triangles are corners then mid-edge nodes 0-1, 1-2, 2-0 (the paper's eq. (6)
order). Mid-edge nodes are numbered once per edge, so neighbours share them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad.kernels import topology

__all__ = ["second_order", "SECOND_ORDER_KINDS", "edge_midpoint_lookup", "midpoints_of"]

SECOND_ORDER_KINDS = ("quad8", "quad9", "triangle6")


def second_order(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    edges: NDArray[np.int64],
    kind: str,
    point_sets: Mapping[str, ArrayLike],
    curve_edges: NDArray[np.int64] | None = None,
    curve_points: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64], dict[str, NDArray[np.int64]]]:
    """Q8 (``kind="quad8"``) or Q9 (``"quad9"``) elements of linear quads.

    Parameters
    ----------
    points : (N, d) float64
    quads : (M, 4) int64
    edges : (E, 2) int64
        The quads' edges, sorted node pairs in key order
        (:func:`cadquad.kernels.topology.edge_table`): mid-edge node ``N + i`` is on edge ``i``.
    kind : {"quad8", "quad9"}
    point_sets : mapping of str to (P,) int64
        Node chains along edges get their mid-edge nodes between their nodes; any other
        set gets, after its nodes, the mid-edge node of every edge whose two ends are in it
        (and, Q9, the centre of every quad whose four corners are).
    curve_edges, curve_points : optional
        Edges along curves (node pairs) and the curve's point halfway along each: their
        mid-edge nodes go there, not on the chord.

    Returns
    -------
    points : (N + E [+ M], d) float64
        The corners, then one node per edge, then (Q9) the quads' centres.
    elements : (M, 8 | 9) int64
    point_sets : dict of str to int64 arrays

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> q = np.array([[0, 1, 2, 3]])
    >>> e = topology.edge_table(q, 4)[0]
    >>> pts, el, sets = second_order(p, q, e, "quad8", {"bottom": [0, 1]})
    >>> el.tolist(), sets["bottom"].tolist(), pts[4].tolist()
    ([[0, 1, 2, 3, 4, 6, 7, 5]], [0, 4, 1], [0.5, 0.0])
    """
    p, q = points, quads
    n = len(p)
    # Which edge each quad side is: sides as sorted keys, looked up among the unique edges.
    key = topology.edge_keys(topology.sides(q).reshape(-1, 4, 2), n)
    edge_key = topology.edge_keys(edges, n, directed=True)  # sorted pairs: lo * n + hi
    edge_of_side = np.searchsorted(edge_key, key)  # (M, 4)
    mids = 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])
    if curve_edges is not None and len(curve_edges):
        # Along a curved CAD edge the mid-edge node lies on the curve, not on the chord.
        mids[np.searchsorted(edge_key, topology.edge_keys(curve_edges, n))] = curve_points
    parts = [p, mids]
    elements = [q, n + edge_of_side]
    if kind == "quad9":
        parts.append(p[q].mean(axis=1))
        elements.append((n + len(edges) + np.arange(len(q), dtype=np.int64))[:, None])
    out_points = np.concatenate(parts)
    conn = np.concatenate(elements, axis=1)

    lookup = edge_midpoint_lookup(edge_key, n + np.arange(len(edges), dtype=np.int64), n)
    out_sets = {}
    for name, nodes in point_sets.items():  # a loop over set names
        nodes = np.asarray(nodes)
        # A ring (a closed CAD edge lists its seam node once) gets its closing edge's mid-edge node too.
        ring = len(nodes) > 2 and _consecutive_are_edges(nodes[[-1, 0]], edge_key, n)
        chain = np.append(nodes, nodes[0]) if ring else nodes
        if len(chain) > 1 and _consecutive_are_edges(chain, edge_key, n):
            mid = lookup(chain[:-1], chain[1:])
            both = np.empty(2 * len(chain) - 1, dtype=np.int64)
            both[0::2], both[1::2] = chain, mid
            out_sets[name] = both[:-1] if ring else both
        else:
            # Not a chain (a sorted or unordered set of nodes): every mid-edge node between
            # two of its nodes joins it, and (Q9) every centre of a quad wholly in it. Without
            # them a support or a load on the set would leave the mid-edge nodes free.
            inside = np.zeros(len(out_points), dtype=bool)
            inside[nodes] = True
            extra = [n + np.flatnonzero(inside[edges[:, 0]] & inside[edges[:, 1]])]
            if kind == "quad9":
                extra.append(n + len(edges) + np.flatnonzero(inside[q].all(axis=1)))
            out_sets[name] = np.concatenate([nodes.astype(np.int64, copy=False), *extra])
    return out_points, conn, out_sets


def _consecutive_are_edges(nodes: NDArray[np.int64], edge_key: NDArray[np.int64], n: int) -> bool:
    k = topology.edge_keys(np.stack([nodes[:-1], nodes[1:]], axis=1), n)
    i = np.searchsorted(edge_key, k)
    return bool(np.all(i < len(edge_key)) and np.all(edge_key[np.minimum(i, len(edge_key) - 1)] == k))


def edge_midpoint_lookup(
    edge_key: NDArray[np.int64], mid_ids: NDArray[np.int64], n: int
) -> Callable[[NDArray[np.int64], NDArray[np.int64]], NDArray[np.int64]]:
    """A function ``(a, b) -> mid-edge node ids`` for edges given by their end nodes."""

    def lookup(a: NDArray[np.int64], b: NDArray[np.int64]) -> NDArray[np.int64]:
        return mid_ids[np.searchsorted(edge_key, topology.edge_keys(np.stack([a, b], axis=-1), n))]

    return lookup


def midpoints_of(
    kind: str, conn: NDArray[np.int64], n_points: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For second-order elements ``conn`` of ``kind``: sorted edge keys (``lo * N + hi`` of
    the corner nodes, ``N = n_points``) and the mid-edge node of each.

    Examples
    --------
    >>> key, mid = midpoints_of("quad8", np.array([[0, 1, 2, 3, 4, 5, 6, 7]]), 8)
    >>> key.tolist(), mid.tolist()
    ([1, 3, 10, 19], [4, 7, 5, 6])
    """
    if kind == "triangle6":
        corners = conn[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2)
        mid = conn[:, 3:6]
    else:
        corners = conn[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
        mid = conn[:, 4:8]
    key, first = np.unique(topology.edge_keys(corners, n_points).ravel(), return_index=True)
    return key, mid.ravel()[first]
