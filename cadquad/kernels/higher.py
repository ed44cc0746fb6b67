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

from cadquad._base.tolerance import TOL, model_scale
from cadquad.kernels import topology

__all__ = [
    "second_order",
    "SECOND_ORDER_KINDS",
    "edge_midpoint_lookup",
    "midpoints_of",
    "scaled_jacobians",
    "folded",
    "coinciding_midpoint",
]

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
    straight : (K, 2) int64
        The curved edges whose mid-edge node was left on the chord: on the curve it
        would fold a quad (a scaled Jacobian under ``TOL.corner_sine``, see
        :func:`scaled_jacobians`).

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> q = np.array([[0, 1, 2, 3]])
    >>> e = topology.edge_table(q, 4)[0]
    >>> pts, el, sets, straight = second_order(p, q, e, "quad8", {"bottom": [0, 1]})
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
    straight = np.zeros((0, 2), dtype=np.int64)
    if curve_edges is not None and len(curve_edges):
        straight = _straighten_folds(out_points, conn, edges, edge_of_side, edge_key, curve_edges, n)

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
    return out_points, conn, out_sets, straight


def _straighten_folds(
    points: NDArray[np.float64],
    conn: NDArray[np.int64],
    edges: NDArray[np.int64],
    edge_of_side: NDArray[np.int64],
    edge_key: NDArray[np.int64],
    curve_edges: NDArray[np.int64],
    n: int,
) -> NDArray[np.int64]:
    """Put back on the chord (in place) the mid-edge node of each curved edge of a quad the
    curve folds: where the element's scaled Jacobian at a node or a Gauss point falls under
    ``TOL.corner_sine``, as on a thin quad along a curve that bulges across it. In rounds,
    as a straightened edge changes its other quad too; a quad whose edges are all chords is
    its linear quad, valid. Returns the straightened edges (node pairs)."""
    curved = np.searchsorted(edge_key, topology.edge_keys(curve_edges, n))
    done = np.zeros(len(edges), dtype=bool)
    near = np.isin(edge_of_side, curved).any(axis=1)
    for _ in range(len(curved) + 1):  # rounds, each straightens at least one edge
        idx = np.flatnonzero(near)
        bad = idx[scaled_jacobians(points, conn[idx]).min(axis=1) < TOL.corner_sine]
        fix = np.setdiff1d(np.intersect1d(edge_of_side[bad].ravel(), curved), np.flatnonzero(done))
        if not fix.size:
            break
        done[fix] = True
        points[n + fix] = 0.5 * (points[edges[fix, 0]] + points[edges[fix, 1]])
    return edges[done]


#: Where :func:`scaled_jacobians` samples a second-order quad: its nine nodes' (xi, eta)
#: (corners, mid-edge nodes, centre) and the 3 x 3 Gauss points.
_G = np.sqrt(0.6) * np.array([-1.0, 0.0, 1.0])
_SAMPLES = np.concatenate(
    [
        np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0], [0, 0]], dtype=float),
        np.stack(np.meshgrid(_G, _G), axis=-1).reshape(-1, 2),
    ]
)


def _shape_derivatives(k: int) -> NDArray[np.float64]:
    """d(N_j)/d(xi, eta) of the 8-node (serendipity) or 9-node (Lagrange) quad at the
    samples: (samples, k, 2)."""
    x, e = _SAMPLES[:, :1], _SAMPLES[:, 1:]
    xi, et = _SAMPLES[:k, 0], _SAMPLES[:k, 1]
    if k == 9:  # products of the 1-D quadratics through -1, 0, 1

        def lagrange(t, at):
            return np.where(at < 0, t * (t - 1) / 2, np.where(at > 0, t * (t + 1) / 2, 1 - t * t))

        def slope(t, at):
            return np.where(at < 0, t - 0.5, np.where(at > 0, t + 0.5, -2 * t))

        return np.stack([slope(x, xi) * lagrange(e, et), lagrange(x, xi) * slope(e, et)], axis=2)
    c, ns, ew = slice(0, 4), slice(4, 8, 2), slice(5, 8, 2)
    d = np.zeros((len(_SAMPLES), 8, 2))
    d[:, c, 0] = xi[c] * (1 + e * et[c]) * (2 * x * xi[c] + e * et[c]) / 4
    d[:, c, 1] = et[c] * (1 + x * xi[c]) * (x * xi[c] + 2 * e * et[c]) / 4
    d[:, ns, 0] = -x * (1 + e * et[ns])  # mid-edge nodes on eta = -1, +1
    d[:, ns, 1] = et[ns] * (1 - x * x) / 2
    d[:, ew, 0] = xi[ew] * (1 - e * e) / 2  # on xi = +1, -1
    d[:, ew, 1] = -e * (1 + x * xi[ew])
    return d


def scaled_jacobians(points: NDArray[np.float64], elements: NDArray[np.int64]) -> NDArray[np.float64]:
    """The scaled Jacobian ``det J / (|dx/dxi| |dx/deta|)`` of each Q8 or Q9 element at
    its nodes and its 3 x 3 Gauss points: (M, 18); 1 on a square, negative where the
    element folds. In 3-D, signed about the normal of the element's corner quad (its
    diagonals' cross product).

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5]])
    >>> bool(np.allclose(scaled_jacobians(p, np.arange(8)[None]), 1))
    True
    >>> p[4] = [0.5, 1.2]  # the bottom mid-edge node pulled across the top edge
    >>> bool(scaled_jacobians(p, np.arange(8)[None]).min() < 0)
    True
    """
    x = points[elements]
    t = np.einsum("skd,mkc->msdc", _shape_derivatives(elements.shape[1]), x)  # (M, S, 2, dim)
    t = t / np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), np.finfo(float).tiny)
    if x.shape[-1] == 2:
        return t[..., 0, 0] * t[..., 1, 1] - t[..., 0, 1] * t[..., 1, 0]
    normal = np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), np.finfo(float).tiny)
    return np.einsum("msc,mc->ms", np.cross(t[..., 0, :], t[..., 1, :]), normal)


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


def folded(
    points: NDArray[np.float64], elements: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The Q8 / Q9 elements with a mid-edge node off its chord (a curved edge) whose scaled
    Jacobian somewhere falls under ``TOL.corner_sine`` (:func:`scaled_jacobians`), and
    that minimum; an element of straight edges is its linear quad, checked as such."""
    ends = elements[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
    chord = 0.5 * (points[ends[..., 0]] + points[ends[..., 1]])
    idx = np.flatnonzero((points[elements[:, 4:8]] != chord).any(axis=(1, 2)))
    chunks = np.array_split(idx, max(1, len(idx) // 20000))  # (M, 18, 2, d) floats each
    low = np.concatenate([scaled_jacobians(points, elements[c]).min(axis=1) for c in chunks])
    bad = low < TOL.corner_sine
    return idx[bad], low[bad]


def coinciding_midpoint(points: NDArray[np.float64], edges: NDArray[np.int64], n: int) -> int | None:
    """The first of ``edges`` (of the first ``n`` of ``points``; its mid-edge node is
    ``points[n + k]``) whose mid-edge node is one node with an end by
    :meth:`~cadquad.QuadMesh.validate`'s rule (closer than ``TOL.length`` times the model's
    size in every coordinate): an edge under twice that in x and in y; ``None`` if none."""
    if not len(edges):
        return None
    eps = TOL.length * model_scale(points)
    mid = points[n : n + len(edges)]
    near = (np.abs(mid - points[edges[:, 0]]) < eps).all(axis=1) | (
        np.abs(mid - points[edges[:, 1]]) < eps
    ).all(axis=1)
    bad = np.flatnonzero(near)
    return int(bad[0]) if bad.size else None
