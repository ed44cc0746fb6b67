"""O-grid faces meshed: the four patches' transfinite grids on the nodes the edges get.

:mod:`cadquad.cad.ogrid` finds the faces, their cuts and their counts; here the hole's split
edges get their nodes (:func:`fill`), the patches are gridded on the loops' nodes with the
cuts graded from the hole outward (:func:`cadquad.cad.ogrid.cut_fractions`), and a grid is
checked (:func:`check`, while the counts are solved) or made (:func:`mesh_face`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad.cad.ogrid import MIN_SCALED_JACOBIAN, OGrid, _frame, _points_at, graded
from cadquad.cad.topology import Topology

__all__ = ["check", "fill", "mesh_face"]

#: How the cuts' and patches' nodes are smoothed (``None``: not): the condition number's
#: gradient keeps the graded rows (first ring 1.0-1.25 times its side on the hole on the
#: benchmark's plates) where the centroids flatten them (1.4-2.0), at the same mean
#: scaled Jacobian (within 0.01).
_SMOOTH: str | None = "condition"


def _segment(topo: Topology, og: OGrid, m: int) -> NDArray[np.float64]:
    """Segment ``m``'s nodes and midpoints (3-D, along the walk, both ends): divided evenly
    in arc length into twice its count."""
    var, j, fwd, t0, t1 = og.segs[m]
    t = np.linspace(t0, t1, 4 * og.counts[var] + 1)  # type: ignore[index]
    return _points_at(topo.edges[j], t if fwd else 1.0 - t)


def _hole_fine(topo: Topology, og: OGrid) -> dict[int, NDArray[np.float64]]:
    """The split edges' nodes and midpoints (3-D, along each edge's own direction), as
    :class:`~cadquad.cad.discretization.Discretization` takes an edge's samples."""
    parts: dict[int, list[NDArray[np.float64]]] = {}
    for var, j, fwd, t0, t1 in og.segs:  # a loop over the hole's segments
        if j in og.split:
            t = np.linspace(t0, t1, 4 * og.counts[var] + 1)  # type: ignore[index]
            parts.setdefault(j, []).append(t if fwd else 1.0 - t)
    # Along the edge's own direction, each joint once (the same fractions from both sides).
    return {j: _points_at(topo.edges[j], np.unique(np.concatenate(ts))) for j, ts in parts.items()}


def fill(topo: Topology, ogrids: dict[int, OGrid], split: frozenset[int], samples: dict) -> None:
    """Put the O-grid faces' split edges' nodes into a :class:`~cadquad.cad.discretization.Discretization`'s
    ``samples`` (keyed by edge and twice its count), dropping any other division of them
    (``split``: every candidate's, kept or not)."""
    for key in [key for key in samples if key[0] in split]:
        del samples[key]
    for og in ogrids.values():
        for j, fine in _hole_fine(topo, og).items():
            samples[j, (len(fine) - 1) // 2] = fine


def _nodes(
    topo: Topology, og: OGrid, counts: dict[int, int]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The outer loop's fine nodes counter-clockwise from corner 0 and the hole's from
    ``Q_0``, in the face's frame, as the edges will be divided."""
    o, frame = _frame(topo, og.face)
    out = []
    for j, fwd in og.outer:  # a loop over CAD edges
        p = topo.edges[j].sample(4 * counts[j])[0::2]  # the nodes, not the curve's midpoints
        out.append(p[:: 1 if fwd else -1][:-1])
    for m, (var, j, fwd, *_) in enumerate(og.segs):
        p = (
            _segment(topo, og, m)
            if j in og.split
            else topo.edges[j].sample(4 * og.counts[var])[:: 1 if fwd else -1]  # type: ignore[index]
        )
        out.append(p[0:-1:2])
    both = (np.concatenate(out) - o) @ frame
    n_o = 2 * sum(counts[j] for j, _ in og.outer)
    return both[:n_o], both[n_o:]


def _grid(og: OGrid, outer: NDArray[np.float64], hole: NDArray[np.float64], size: float):
    """The four patches' transfinite grids on the outer loop's fine nodes (counter-clockwise
    from corner 0) and the hole's (counter-clockwise from ``Q_0``): the points, the quads
    with the outer loop's nodes numbered ``0 ..``, the hole's on from them, then the cuts'
    and the patches' own; or ``None`` and why."""
    from cadquad.schemes.pieces.submap import submap_face

    c2 = 2 * og.counts[og.cut]  # type: ignore[index]
    arc = [2 * sum(og.counts[og.segs[m][0]] for m in a) for a in og.arcs]  # type: ignore[index]
    n_o, n_h = len(outer), len(hole)
    if sum(arc) != n_h or n_o != n_h:
        return None, f"its outer loop has {n_o} nodes, its hole {n_h}, its arcs {sum(arc)}"
    at_o = np.concatenate([[0], np.cumsum(arc)])  # outer side i matches arc i
    span = float(np.ptp(outer, axis=0).max())
    off = max(
        float(np.hypot(*(outer[at_o[:4]] - og.corner_uv).T).max()),
        float(np.hypot(*(hole[at_o[:4]] - og.hole_uv).T).max()),
    )
    if off > 1e-6 * span:  # the counts put the cuts' ends elsewhere: not these cuts
        return None, f"its cuts' ends are {off:.3g} from its nodes"
    cut_ids = n_o + n_h + np.arange(4 * (c2 - 1)).reshape(4, c2 - 1)  # cut i from its corner inward
    # One grading for all four cuts (each is a side of two patches, opposite the other's),
    # and through the grids across: the first piece at the hole the hole's spacing on
    # average over the rows from each hole node to its outer node.
    gap = (
        np.hypot(*(np.roll(hole, -1, axis=0) - hole).T) + np.hypot(*(np.roll(hole, 1, axis=0) - hole).T)
    ) / 2
    first_piece = float(np.mean(gap / np.hypot(*(outer - hole).T)))
    f = np.cumsum(graded(c2, first_piece)[::-1])[:-1, None]  # from the corner to the hole
    cut_pts = [outer[at_o[c]] + f * (hole[at_o[c]] - outer[at_o[c]]) for c in range(4)]
    points = [outer, hole, *cut_pts]
    quads = []
    first = n_o + n_h + 4 * (c2 - 1)
    for c in range(4):  # a loop over the four patches
        d = (c + 1) % 4
        side = np.arange(at_o[c], at_o[c] + arc[c] + 1) % n_o
        back = n_o + np.arange(at_o[c] + arc[c], at_o[c] - 1, -1) % n_h  # the hole from Q_{c+1} to Q_c
        ids = np.concatenate([side, cut_ids[d], back, cut_ids[c][::-1]])
        xy = np.concatenate([outer[side], cut_pts[d], hole[back - n_o], cut_pts[c][::-1]])
        corners = np.array([0, arc[c], arc[c] + c2, 2 * arc[c] + c2])
        fm, why = submap_face(xy[0::2], xy[1::2], corners, size)
        if fm is None:
            return None, f"patch {c}: {why}"
        local = np.concatenate([ids[0::2], ids[1::2], first + np.arange(len(fm.points) - len(xy))])
        quads.append(local[fm.quads])
        points.append(fm.points[len(xy) :])
        first += len(fm.points) - len(xy)
    # The cuts' least angle with the loops, at the corners and at the hole: the quads there
    # have it (their nodes on the cut stay near it), so the grid's worst scaled Jacobian is
    # about its sine (so it was on every face benchmarks/cad_ogrid.py meshes).
    tangent = [outer[(at_o[:4] + 1) % n_o] - outer[at_o[:4]], outer[at_o[:4] - 1] - outer[at_o[:4]]]
    inward = hole[at_o[:4]] - outer[at_o[:4]]
    along = [hole[(at_o[:4] + 1) % n_h] - hole[at_o[:4]], hole[at_o[:4] - 1] - hole[at_o[:4]]]
    cosines = [_cos(inward, t) for t in tangent] + [_cos(-inward, t) for t in along]
    least = float(np.degrees(np.arccos(np.clip(np.max(cosines), -1.0, 1.0))))
    from cadquad.kernels.quality import metrics
    from cadquad.kernels.smoothing import smooth

    q = np.concatenate(quads)  # the cuts' and the patches' nodes smoothed (the loops' stay)
    pts = np.concatenate(points)
    if _SMOOTH:
        pts = np.array(smooth(pts, q, max_edge=size, method=_SMOOTH)[0])
    worst = float(metrics(pts[q])["scaled_jacobian"].min())
    if worst < MIN_SCALED_JACOBIAN:
        return (
            None,
            f"its patches' worst quad has a scaled Jacobian of {worst:.3g} (at least {MIN_SCALED_JACOBIAN:g}; "
            f"its cuts meet its loops at {least:.3g} degrees at least)",
        )
    return (pts, q), ""


def _cos(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The cosine of the angle between rows of ``u`` and ``v``."""
    return (u * v).sum(axis=1) / (np.hypot(*u.T) * np.hypot(*v.T))


def check(topo: Topology, og: OGrid, counts: dict[int, int], size: float) -> str:
    """Why the patches' grids on these counts are refused (``""`` when taken)."""
    return _grid(og, *_nodes(topo, og, counts), size)[1]


def mesh_face(og: OGrid, loops2d: list, size: float):
    """The O-grid face's mesh on its loops' nodes (``loops2d`` as
    :func:`cadquad.cad.faces._mesh_face` has them: the outer loop counter-clockwise, the
    hole clockwise, each its coarse nodes and midpoints), or ``None`` and why."""
    from cadquad.schemes.pieces.values import FaceMesh, PlanarPieces

    (oc, om), (hc, hm) = loops2d
    m0, m1 = len(oc), len(hc)
    outer, hole = np.stack([oc, om], axis=1).reshape(-1, 2), np.stack([hc, hm], axis=1).reshape(-1, 2)
    id_o = np.stack([np.arange(m0), m0 + m1 + np.arange(m0)], axis=1).ravel()  # coarse, then midpoints
    id_h = np.stack([m0 + np.arange(m1), 2 * m0 + m1 + np.arange(m1)], axis=1).ravel()
    hole, id_h = np.roll(hole[::-1], 1, axis=0), np.roll(id_h[::-1], 1)  # counter-clockwise
    a = int(np.argmin(np.hypot(*(oc - og.corner_uv[0]).T))) * 2
    b = int(np.argmin(np.hypot(*(hole[0::2] - og.hole_uv[0]).T))) * 2
    outer, id_o = np.roll(outer, -a, axis=0), np.roll(id_o, -a)
    hole, id_h = np.roll(hole, -b, axis=0), np.roll(id_h, -b)
    grid, why = _grid(og, outer, hole, size)
    if grid is None:
        return None, why
    pts, quads = grid
    n_b = 2 * (m0 + m1)
    new = np.empty(len(pts), dtype=np.int64)
    new[: 2 * m0] = id_o
    new[2 * m0 : n_b] = id_h
    new[n_b:] = n_b + np.arange(len(pts) - n_b)
    points = np.empty_like(pts)
    points[new] = pts
    q = new[quads]
    return FaceMesh(points, q, n_b, PlanarPieces(points, np.zeros((0, 3), dtype=np.int64), q, len(q))), ""
