"""The CAD face mesher's last step: the faces' meshes put together on the shared edge nodes, with their sets.

:func:`assemble` is called by :func:`cadquad.cad.faces.mesh_topology` once every face is meshed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.cad.topology import CadInfo, Topology
from cadquad.kernels.topology import distinct
from cadquad.quadmesh import Fallback, MeshInfo, QuadMesh

__all__ = ["area_slack", "assemble"]


def _edge_cells(
    quads: NDArray[np.int64], edge_sets: dict[str, NDArray[np.int64]], n: int
) -> dict[str, NDArray[np.int64]]:
    """For each CAD edge, the quads with a side on it (one per side on an open edge,
    two on an edge shared by two faces), sorted."""
    if not edge_sets:
        return {}
    side = quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    key = np.minimum(side[:, 0], side[:, 1]) * np.int64(n) + np.maximum(side[:, 0], side[:, 1])
    order = np.argsort(key, kind="stable")
    skey, owner = key[order], order // 4
    names = list(edge_sets)
    pairs = np.concatenate([edge_sets[k] for k in names])
    want = np.minimum(pairs[:, 0], pairs[:, 1]) * np.int64(n) + np.maximum(pairs[:, 0], pairs[:, 1])
    lo, hi = np.searchsorted(skey, want, side="left"), np.searchsorted(skey, want, side="right")
    # At most two quads hold a side: the first and, where there is one, the second.
    first = owner[np.minimum(lo, len(skey) - 1)]
    second = np.where(hi - lo > 1, owner[np.minimum(lo + 1, len(skey) - 1)], -1)
    # Each edge's cells sorted and once, all edges at once: (edge, cell) keys sorted once
    # (as np.unique of each edge's own cells: the same integers).
    sizes = np.array([len(edge_sets[k]) for k in names], dtype=np.int64)
    edge_of = np.repeat(np.arange(len(names), dtype=np.int64), sizes)
    width = np.int64(max(len(quads), 1))
    key = distinct(np.concatenate([edge_of * width + first, (edge_of * width + second)[second >= 0]]))
    cut = np.searchsorted(key, np.arange(len(names) + 1, dtype=np.int64) * width).tolist()
    return {
        name: key[cut[k] : cut[k + 1]] - np.int64(k) * width
        for k, name in enumerate(names)  # a loop over CAD edges' names
    }


def area_slack(topo: Topology, i: int, chord: float) -> float:
    """How far face ``i``'s mesh area may be from the kernel's: the chord tolerance times
    its curved edges' length (chords cut inside convex curves), plus the face's own
    tolerance times its perimeter (vertices may sit that far from the curves the kernel
    integrates over)."""
    edges = {j for loop in topo.faces[i].loops for j in loop}
    perimeter = sum(topo.edges[j].length for j in edges)
    return chord * _curve_length(topo, edges) + topo.faces[i].tolerance * perimeter


def _curve_length(topo: Topology, edges: set[int]) -> float:
    """The length of the curved ones of these edges (a face's), summed in the set's order."""
    return sum(topo.edges[j].length for j in edges if topo.edges[j].kind != "LINE")


def assemble(
    topo: Topology,
    planar: list[int],
    results: dict[int, Any],
    disc: Any,
    skipped: list[str],
    failed: tuple[str, ...],
    chord: float,
    scheme: str,
) -> QuadMesh:
    """The mesh of the faces ``planar``: each face's quads on ``disc``'s shared edge nodes
    and its own inner nodes, with the ``face_i``, ``edge_j`` and ``solid_k`` sets and the
    :class:`~cadquad.cad.topology.CadInfo` record.

    ``results`` holds each face's ``cadquad.cad.faces._FaceResult`` and ``disc`` the
    edges' ``cadquad.cad.discretization.Discretization``."""
    n = disc.n_nodes
    pts = [disc.points]
    quads, cell_sets, point_sets = [], {}, {}
    for i in planar:  # a loop over CAD faces
        r = results[i]
        inner = r.points
        glob = np.concatenate([r.ids(disc), n + np.arange(len(inner))])
        quads.append(glob[r.mesh.quads])
        pts.append(inner)
        n += len(inner)
    # Each face's cells and sorted nodes, all faces at once: (face, node) keys sorted once.
    sizes = np.array([len(q) for q in quads], dtype=np.int64)
    bounds = np.concatenate([[0], np.cumsum(sizes)]).tolist()
    cells = np.arange(bounds[-1], dtype=np.int64)
    face_of = np.repeat(np.arange(len(quads), dtype=np.int64), 4 * sizes)
    key = distinct(face_of * np.int64(max(n, 1)) + np.concatenate(quads).ravel())
    cut = np.searchsorted(key, np.arange(len(quads) + 1, dtype=np.int64) * np.int64(max(n, 1))).tolist()
    for k, i in enumerate(planar):  # a loop over CAD faces
        cell_sets[f"face_{i}"] = cells[bounds[k] : bounds[k + 1]]
        point_sets[f"face_{i}"] = key[cut[k] : cut[k + 1]] - np.int64(k) * np.int64(max(n, 1))
    edge_sets = {}
    # Every edge's node pairs from one stacked array of all edges' nodes (each edge's rows
    # a view: the pair across two edges' nodes is in none).
    chained = np.concatenate([np.zeros(0, dtype=np.int64), *disc.nodes.values()])
    pairs = np.stack([chained[:-1], chained[1:]], axis=1)
    at = 0
    for j, ids in disc.nodes.items():  # a loop over CAD edges
        # A closed edge (a hole's circle) starts and ends at its seam vertex: list it once.
        point_sets[f"edge_{j}"] = ids[:-1] if ids[0] == ids[-1] else ids
        edge_sets[f"edge_{j}"] = pairs[at : at + len(ids) - 1]
        at += len(ids)
    cell_sets.update(_edge_cells(np.concatenate(quads), edge_sets, n))
    bodies = len(topo.solids) if len(topo.solids) > 1 else 0
    for k, solid in enumerate(topo.solids if bodies else ()):  # a loop over solids
        names = [f"face_{i}" for i in solid if f"face_{i}" in cell_sets]
        cells = [cell_sets[f] for f in names] or [np.zeros(0, dtype=np.int64)]
        cell_sets[f"solid_{k}"] = distinct(np.concatenate(cells))
        point_sets[f"solid_{k}"] = distinct(np.concatenate([point_sets[f] for f in names] or cells))
    info = CadInfo(
        faces=tuple(f"face_{i}" for i in planar),
        normals=np.array([results[i].normal for i in planar]),
        origins=np.array([results[i].origin for i in planar]),
        areas=np.array([topo.faces[i].area for i in planar]),
        area_slack=np.array([area_slack(topo, i, chord) for i in planar]),
        skipped=tuple(skipped),
        failed=failed,
        bodies=bodies,
        tolerance=chord,
        curve_edges=np.concatenate(
            [np.zeros((0, 2), dtype=np.int64)]
            + [np.stack([disc.nodes[j][:-1], disc.nodes[j][1:]], axis=1) for j in disc.curve_mid]
        ),
        curve_points=np.concatenate([np.zeros((0, 3))] + [disc.curve_mid[j] for j in disc.curve_mid]),
        face_schemes=tuple(results[i].scheme for i in planar),
        unmapped=tuple(results[i].unmapped for i in planar if results[i].unmapped),
    )
    return QuadMesh(
        points=np.concatenate(pts),
        quads=np.concatenate(quads),
        point_sets=point_sets,
        edge_sets=edge_sets,
        cell_sets=cell_sets,
        cad=info,
        info=MeshInfo(
            scheme=scheme,
            fallbacks=tuple(
                Fallback(scheme, scheme, f"boundary layers (layers-cut): face_{i}: {note}")
                for i in planar
                for note in results[i].rows
            ),
        ),
    )
