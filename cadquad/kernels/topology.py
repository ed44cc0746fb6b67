"""Mesh topology from connectivity, vectorized: arrays in, arrays out.

An edge is a node pair; its key is one int64, ``a * n + b`` for ``n`` nodes (the
smaller node first for an undirected edge), so edges sort, deduplicate and look up
as plain integers. Cells are rows of node indices, counter-clockwise (triangles,
quads, pentagons): side ``j`` of a cell runs from its node ``j`` to node ``j + 1``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "distinct",
    "sides",
    "edge_keys",
    "find",
    "edge_table",
    "boundary_edges",
    "directed_once",
    "unique_pairs",
    "boundary_ring",
    "incidence",
    "incidence_slots",
]


def distinct(values: NDArray[np.integer]) -> NDArray[np.integer]:
    """The distinct values of an integer array, sorted: ``np.unique(values)``, element for
    element, by a sort. numpy 2.4's ``np.unique`` finds integers' distinct values with a
    hash table, 8-25 x slower than sorting from a thousand values up (26 ms against
    1.2 ms for 100k edge keys; its ``return_*`` forms sort, and are not affected).

    Examples
    --------
    >>> distinct(np.array([[3, 1], [1, 7]])).tolist()
    [1, 3, 7]
    """
    s = np.sort(values, axis=None)
    keep = np.empty(len(s), dtype=bool)
    keep[:1] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def sides(cells: NDArray[np.int64]) -> NDArray[np.int64]:
    """The directed sides of every cell, (M * k, 2): cell ``i``'s side ``j`` is row ``k i + j``.

    Examples
    --------
    >>> sides(np.array([[0, 1, 2, 3]])).tolist()
    [[0, 1], [1, 2], [2, 3], [3, 0]]
    >>> sides(np.array([[4, 5, 6]])).tolist()
    [[4, 5], [5, 6], [6, 4]]
    """
    k = cells.shape[1]
    if k not in _SIDE_INDEX:  # built once per cell size: this runs several times per face
        j = np.arange(k)
        _SIDE_INDEX[k] = np.stack([j, np.roll(j, -1)], axis=1).ravel()
    return cells[:, _SIDE_INDEX[k]].reshape(-1, 2)


_SIDE_INDEX: dict[int, NDArray[np.int64]] = {}


def unique_pairs(pairs: NDArray[np.int64]) -> NDArray[np.int64]:
    """The distinct rows of non-negative integer pairs (N, 2), in lexicographic order:
    ``np.unique(pairs, axis=0)``, by one int64 key per row (a fraction of its cost on
    the small arrays of one face).

    Examples
    --------
    >>> unique_pairs(np.array([[2, 1], [0, 5], [2, 1], [0, 3]])).tolist()
    [[0, 3], [0, 5], [2, 1]]
    """
    if not len(pairs):
        return pairs.reshape(0, 2)
    n = np.int64(pairs[:, 1].max()) + 1
    key = distinct(pairs[:, 0] * n + pairs[:, 1])
    return np.stack([key // n, key % n], axis=1)


def edge_keys(pairs: NDArray[np.int64], n: int, *, directed: bool = False) -> NDArray[np.int64]:
    """One int64 key per node pair (..., 2): ``a * n + b``, the smaller node first unless
    ``directed``.

    Examples
    --------
    >>> edge_keys(np.array([[3, 1], [1, 3]]), 10).tolist()
    [13, 13]
    >>> edge_keys(np.array([[3, 1], [1, 3]]), 10, directed=True).tolist()
    [31, 13]
    """
    a, b = pairs[..., 0], pairs[..., 1]
    if not directed:
        a, b = np.minimum(a, b), np.maximum(a, b)
    return a * np.int64(n) + b


def find(
    sorted_keys: NDArray[np.int64], keys: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Where each of ``keys`` is in ``sorted_keys``, and whether it is there at all.

    Examples
    --------
    >>> pos, found = find(np.array([2, 5, 9]), np.array([5, 6, 9]))
    >>> pos.tolist(), found.tolist()
    ([1, 2, 2], [True, False, True])
    """
    if not len(sorted_keys):
        return np.zeros(len(keys), dtype=np.int64), np.zeros(len(keys), dtype=bool)
    pos = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return pos, sorted_keys[pos] == keys


def edge_table(cells: NDArray[np.int64], n_points: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Every undirected edge once, as sorted node pairs (E, 2) in key order, and how many
    cells hold each (E,).

    Examples
    --------
    >>> edges, counts = edge_table(np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), 6)
    >>> edges.tolist()
    [[0, 1], [0, 3], [1, 2], [1, 4], [2, 3], [2, 5], [4, 5]]
    >>> counts.tolist()
    [1, 1, 2, 1, 1, 1, 1]
    """
    e = sides(cells)
    lo, hi = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])  # not .min(axis=1): 20 x slower
    n = np.int64(max(n_points, 1))
    key, cnt = np.unique(lo * n + hi, return_counts=True)
    return np.stack(np.divmod(key, n), axis=1), cnt


def boundary_edges(cells: NDArray[np.int64], n_points: int) -> NDArray[np.int64]:
    """The edges (B, 2) held by one cell only, as sorted node pairs in key order.

    Examples
    --------
    >>> boundary_edges(np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), 6).tolist()
    [[0, 1], [0, 3], [1, 4], [2, 3], [2, 5], [4, 5]]
    """
    edges, counts = edge_table(cells, n_points)
    return edges[counts == 1]


def directed_once(cells: NDArray[np.int64], n_points: int) -> bool:
    """Whether no directed side is in two cells (the cells are consistently oriented).

    Examples
    --------
    >>> directed_once(np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), 6)
    True
    >>> directed_once(np.array([[0, 1, 2, 3], [1, 2, 5, 4]]), 6)  # side 1 -> 2 twice
    False
    """
    key = np.sort(edge_keys(sides(cells), max(n_points, 1), directed=True))
    return not (key[1:] == key[:-1]).any()


def boundary_ring(quads: NDArray[np.int64], n_points: int) -> NDArray[np.int64]:
    """The boundary nodes of a disc-like quad mesh in counter-clockwise order, starting at
    the smallest; found by list ranking on the successor map (each boundary side, directed
    as its quad holds it, gives the next node), pointer doubling: no loop over nodes.

    Examples
    --------
    >>> boundary_ring(np.array([[0, 1, 4, 3], [1, 2, 5, 4]]), 6).tolist()
    [0, 1, 2, 5, 4, 3]
    """
    e = sides(quads)
    key = np.minimum(e[:, 0], e[:, 1]) * np.int64(n_points) + np.maximum(e[:, 0], e[:, 1])
    # The sides whose edge is held once: the once-held keys (a sort, not the argsort that
    # return_inverse costs: a third of the time on a 300k-quad grid), looked up.
    ukey, cnt = np.unique(key, return_counts=True)
    directed = e[find(ukey[cnt == 1], key)[1]]
    nodes = distinct(directed[:, 0])
    succ = np.searchsorted(nodes, directed[np.argsort(directed[:, 0]), 1])  # index of the next node
    m = len(nodes)
    last = int(np.flatnonzero(succ == 0)[0])  # the node before the first: cut the cycle there
    dist = np.ones(m, dtype=np.int64)
    dist[last] = 0
    nxt = succ.copy()
    nxt[last] = last
    for _ in range(int(np.ceil(np.log2(max(m, 2)))) + 1):  # a loop over doublings, not nodes
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
    return nodes[np.argsort(-dist, kind="stable")]


def incidence(
    cells: NDArray[np.int64], n_points: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Node-cell incidence in CSR order: the slots (flat indices into ``cells``) sorted by
    node (stable), each node's slot count, and where each node's slots start.

    Examples
    --------
    >>> order, counts, starts = incidence(np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), 6)
    >>> (order // 4).tolist(), counts.tolist(), starts.tolist()
    ([0, 0, 1, 0, 1, 0, 1, 1], [1, 2, 2, 1, 1, 1], [0, 1, 3, 5, 6, 7])
    """
    flat = cells.ravel()
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=n_points)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return order, counts, starts


def incidence_slots(
    nodes: NDArray[np.int64], counts: NDArray[np.int64], starts: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The slots (into :func:`incidence`'s ``order``) of ``nodes``' cells, each node's
    contiguous, the node each slot belongs to (as an index into ``nodes``), and where
    each node's slots start.

    Examples
    --------
    >>> order, counts, starts = incidence(np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), 6)
    >>> slot, owner, first = incidence_slots(np.array([1, 4]), counts, starts)
    >>> (order[slot] // 4).tolist(), owner.tolist(), first.tolist()
    ([0, 1, 1], [0, 0, 1], [0, 2])
    """
    cnt = counts[nodes]
    group = np.cumsum(cnt) - cnt
    slot = np.repeat(starts[nodes], cnt) + (np.arange(int(cnt.sum())) - np.repeat(group, cnt))
    return slot, np.repeat(np.arange(len(nodes)), cnt), group
