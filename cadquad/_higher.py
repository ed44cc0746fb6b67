"""Second-order elements: Q8 and Q9 from the quads, and the paper's six-node triangles.

Node orders are meshio's / VTK's: the four corners counter-clockwise, then the
mid-edge nodes of edges 0-1, 1-2, 2-3, 3-0, then (Q9) the centre; six-node
triangles are corners then mid-edge nodes 0-1, 1-2, 2-0 (the paper's eq. (6)
order). Mid-edge nodes are numbered once per edge, so neighbours share them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import ParameterError

if TYPE_CHECKING:
    from cadquad._mesh import QuadMesh

__all__ = ["second_order", "SECOND_ORDER_KINDS", "edge_midpoint_lookup"]

SECOND_ORDER_KINDS = ("quad8", "quad9", "triangle6")


def second_order(mesh: QuadMesh, kind: str = "quad8") -> QuadMesh:
    """Return ``mesh`` with second-order elements of ``kind`` (see the module docstring).

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, scheme="quads")
    >>> q8 = m.second_order("quad8")
    >>> q8.cells[0], q8.cells[1].shape, len(q8.points) - len(m.points) == len(m.edges)
    ('quad8', (6, 8), True)
    """
    from cadquad._mesh import QuadMesh

    if kind not in SECOND_ORDER_KINDS:
        raise ParameterError(
            f"unknown second-order element {kind!r}; choose one of: {', '.join(SECOND_ORDER_KINDS)}"
        )
    if mesh.order != 1:
        raise ParameterError(f"the mesh is already second order ({mesh.element_type})")
    base = dict(
        triangles6=mesh.triangles6,
        cell_sets=mesh.cell_sets,
        polygon=mesh.polygon,
        divisions=mesh.divisions,
        scheme=mesh.scheme,
        numbering=mesh.numbering,
        interior_point=mesh.interior_point,
        subregions=mesh.subregions,
        region=mesh.region,
        cad=mesh.cad,
    )
    if kind == "triangle6":
        if mesh.triangles6 is None:
            raise ParameterError("this mesh has no six-node triangles (only the paper's schemes make them)")
        return QuadMesh(
            points=mesh.points,
            quads=mesh.quads,
            point_sets=mesh.point_sets,
            edge_sets=mesh.edge_sets,
            element_type="triangle6",
            elements=mesh.triangles6[:, :6],
            **base,
        )

    p, q = mesh.points, mesh.quads
    n = len(p)
    edges = mesh.edges  # sorted, unique
    # Which edge each quad side is: sides as sorted keys, looked up among the unique edges.
    side = q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
    key = np.minimum(side[..., 0], side[..., 1]) * np.int64(n) + np.maximum(side[..., 0], side[..., 1])
    edge_key = edges[:, 0] * np.int64(n) + edges[:, 1]
    edge_of_side = np.searchsorted(edge_key, key)  # (M, 4)
    mids = 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])
    if mesh.cad is not None and len(mesh.cad.curve_edges):
        # Along a curved CAD edge the mid-edge node lies on the curve, not on the chord.
        ce = mesh.cad.curve_edges
        ck = np.minimum(ce[:, 0], ce[:, 1]) * np.int64(n) + np.maximum(ce[:, 0], ce[:, 1])
        mids[np.searchsorted(edge_key, ck)] = mesh.cad.curve_points
    parts = [p, mids]
    elements = [q, n + edge_of_side]
    if kind == "quad9":
        parts.append(p[q].mean(axis=1))
        elements.append((n + len(edges) + np.arange(len(q), dtype=np.int64))[:, None])
    points = np.concatenate(parts)
    conn = np.concatenate(elements, axis=1)

    lookup = edge_midpoint_lookup(edge_key, n + np.arange(len(edges), dtype=np.int64), n)
    point_sets = {}
    for name, nodes in mesh.point_sets.items():
        nodes = np.asarray(nodes)
        # A ring (a closed CAD edge lists its seam node once) gets its closing edge's mid-edge node too.
        ring = len(nodes) > 2 and _consecutive_are_edges(nodes[[-1, 0]], edge_key, n)
        chain = np.append(nodes, nodes[0]) if ring else nodes
        if len(chain) > 1 and _consecutive_are_edges(chain, edge_key, n):
            mid = lookup(chain[:-1], chain[1:])
            out = np.empty(2 * len(chain) - 1, dtype=np.int64)
            out[0::2], out[1::2] = chain, mid
            point_sets[name] = out[:-1] if ring else out
        else:
            point_sets[name] = nodes
    return QuadMesh(
        points=points,
        quads=q,
        point_sets=point_sets,
        edge_sets=mesh.edge_sets,
        element_type=kind,
        elements=conn,
        **base,
    )


def _consecutive_are_edges(nodes: NDArray[np.int64], edge_key: NDArray[np.int64], n: int) -> bool:
    k = np.minimum(nodes[:-1], nodes[1:]) * np.int64(n) + np.maximum(nodes[:-1], nodes[1:])
    i = np.searchsorted(edge_key, k)
    return bool(np.all(i < len(edge_key)) and np.all(edge_key[np.minimum(i, len(edge_key) - 1)] == k))


def edge_midpoint_lookup(edge_key: NDArray[np.int64], mid_ids: NDArray[np.int64], n: int):
    """A function ``(a, b) -> mid-edge node ids`` for edges given by their end nodes."""

    def lookup(a: NDArray[np.int64], b: NDArray[np.int64]) -> NDArray[np.int64]:
        k = np.minimum(a, b) * np.int64(n) + np.maximum(a, b)
        return mid_ids[np.searchsorted(edge_key, k)]

    return lookup


def midpoints_of(mesh: QuadMesh) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For a second-order mesh: sorted edge keys (``lo * N + hi`` of the corner
    nodes, N the corner-mesh size) and the mid-edge node of each, read from its elements."""
    kind, conn = mesh.cells
    if kind == "triangle6":
        corners = conn[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2)
        mid = conn[:, 3:6]
    else:
        corners = conn[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
        mid = conn[:, 4:8]
    n = np.int64(len(mesh.points))
    key = (
        np.minimum(corners[..., 0], corners[..., 1]) * n + np.maximum(corners[..., 0], corners[..., 1])
    ).ravel()
    key, first = np.unique(key, return_index=True)
    return key, mid.ravel()[first]
