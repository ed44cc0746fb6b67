"""Step 2 of the pieces mesher: Delaunay triangles of the band near the boundary.

:func:`triangulate` triangulates the boundary nodes and the interior nodes of
:mod:`~cadquad.schemes.pieces.lattice` not deep inside (scipy's Qhull, incremental as
nodes are added), keeps the triangles inside, and checks that every boundary segment
is an edge (boundary recovery): one that is not is dropped free of nodes in its
diametral circle and tried again, and if it stays missing it is reported
(:class:`~cadquad.schemes.pieces.values.MissingSegments`) so the caller can divide it finer.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad.kernels.rows import column_max, column_min, gather, row_all
from cadquad.kernels.topology import edge_keys, find, sides
from cadquad.schemes.pieces.lattice import Interior, drop_nodes, interior, no_direct
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.values import MissingSegments, PlanarPieces

__all__ = ["triangulate"]


def triangulate(
    coarse: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    spacing: float,
    *,
    state: Interior | None = None,
    add: NDArray[np.float64] | None = None,
    direct: bool = True,
    loop: NDArray[np.int64] | None = None,
    params: PiecesParams = DEFAULT,
    sizes: Any = None,
) -> tuple[PlanarPieces, Interior]:
    """Delaunay triangles of the boundary nodes ``coarse`` and a lattice of interior
    nodes, the boundary ``segments`` (pairs of indices into ``coarse``, the domain
    on their left) all recovered as edges. Lattice cells well inside (clear of the
    boundary by ``params.direct_clearance`` spacings and of any refined cell) are
    quadrilateral pieces as they are; only the rest is triangulated. ``state`` and
    ``add``: the interior of an earlier call, and nodes to add to it. ``loop``: which
    boundary loop each segment is on, when touching loops share nodes (so the loops
    cannot be told from the segments' order). ``sizes``: a graded lattice spacing, a
    callable on points (:func:`~cadquad.schemes.pieces.lattice.interior`).

    Raises
    ------
    MissingSegments
        Listing the segments that are not edges of the triangulation.
    """

    a, b = coarse[segments[:, 0]], coarse[segments[:, 1]]
    mid = 0.5 * (a + b)
    half = 0.5 * np.hypot(*(b - a).T)
    if state is None:
        state = interior(polygon, a, b, spacing, direct, segments, loop, params, sizes)
    elif add is not None and len(add):
        state = replace(
            state, inner=np.vstack([state.inner, add]), deep=np.r_[state.deep, np.zeros(len(add), dtype=bool)]
        )
    nb = len(coarse)
    while True:
        for _ in range(3):
            band = np.flatnonzero(~state.deep)
            sub = np.vstack([coarse, state.inner[band]])
            to_full = np.concatenate([np.arange(nb), nb + band])  # not np.r_: its overhead
            tri, missing = _delaunay_inside(sub, segments, polygon, state)
            tri = to_full[tri]
            if not missing.size:
                break
            # Interior nodes inside a missed segment's diametral circle go, and again.
            far = _outside_circles(state.inner, mid[missing], half[missing]) | state.deep
            if far.all():
                break
            state = drop_nodes(state, far)
        if missing.size:
            raise MissingSegments(missing)
        used = np.zeros(nb + len(state.inner), dtype=bool)
        used[tri.ravel()] = True
        used[nb + state.direct.ravel()] = True
        if not used[nb:].all():
            # Interior nodes in no piece (Qhull left them out, or only triangles outside
            # the domain held them: a cluster at a side of a few 1e-7) would be nodes of
            # no quad: they go, and the rest is triangulated again.
            state = drop_nodes(state, used[nb:])
            continue
        pts = np.vstack([coarse, state.inner])
        direct_quads = nb + state.direct
        if not len(direct_quads) or _staircase_recovered(tri, nb + state.outer, len(pts)):
            return PlanarPieces(pts, tri, direct_quads, len(direct_quads)), state
        # An edge of the deep cells is not a Delaunay edge: triangulate every node.
        state = no_direct(state)


def _outside_circles(
    p: NDArray[np.float64], centre: NDArray[np.float64], radius: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Whether each point of ``p`` is at least ``radius`` from every ``centre`` (a missed
    segment's diametral circle). The candidates within a hair more, from a tree, then
    the distances as ``np.hypot`` gives them: the same to the bit as testing every point
    against every circle, which a spike's thousands of missed segments made seconds."""
    if not len(p) or not len(centre):
        return np.ones(len(p), dtype=bool)
    ci, pi = shapely.STRtree(shapely.points(p)).query(
        shapely.points(centre), predicate="dwithin", distance=radius * (1.0 + 1e-6)
    )
    inside = np.hypot(*(p[pi] - centre[ci]).T) < radius[ci]
    out = np.ones(len(p), dtype=bool)
    out[pi[inside]] = False
    return out


def _staircase_recovered(tri: NDArray[np.int64], outer: NDArray[np.int64], n_points: int) -> bool:
    """Whether every outer edge of the direct cells is an edge of a triangle."""
    have = np.sort(edge_keys(sides(tri), n_points))
    return bool(find(have, edge_keys(outer, n_points))[1].all())


def _delaunay_inside(
    pts: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    state: Interior | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Counter-clockwise Delaunay triangles of ``pts`` inside ``polygon``, and the
    boundary segments that are not their edges."""
    from scipy.spatial import Delaunay

    cached = None if state is None else state.qhull
    if cached is not None and cached[1] <= len(pts):
        # Only nodes were added since: Qhull inserts them into its triangulation.
        qh, n0 = cached
        if len(pts) > qh.npoints - 4:
            qh.add_points(pts[qh.npoints - 4 :])
    else:
        # Four far corners keep the domain's boundary off the convex hull, where Qhull
        # would leave flat triangles along runs of collinear boundary nodes.
        lo, hi = column_min(pts), column_max(pts)
        c, r = 0.5 * (lo + hi), 2.0 * float(np.max(hi - lo))
        far = c + r * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        qh = Delaunay(np.vstack([pts, far]), qhull_options="Qc Q12 Qt", incremental=True)
        n0 = len(pts)
        if state is not None:
            state.qhull = (qh, n0)
    raw = qh.simplices.astype(np.int64)
    # Qhull's points: the first n0, the four far corners, then the added ones.
    index = np.concatenate([np.arange(n0), np.full(4, -1), n0 + np.arange(qh.npoints - n0 - 4)])
    tri = index[raw]
    # Rows gathered by np.take (kernels.rows.gather): the same arrays, a few times faster.
    tri = gather(tri, np.flatnonzero(row_all(tri >= 0)))
    p = gather(pts, tri)
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flip = cross < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    tri = gather(tri, np.flatnonzero(cross != 0))
    g = gather(pts, tri).mean(axis=1)
    keep = shapely.contains_xy(polygon, g[:, 0], g[:, 1])
    if state is not None and state.direct_mask is not None:
        i, j = state.lattice.cell_of(g)  # type: ignore[union-attr]
        mx, my = state.direct_mask.shape
        inside = (i >= 0) & (i < mx) & (j >= 0) & (j < my)
        in_direct = np.zeros(len(g), dtype=bool)
        in_direct[inside] = state.direct_mask[i[inside], j[inside]]
        keep &= ~in_direct
    tri = gather(tri, np.flatnonzero(keep))
    have = np.sort(edge_keys(sides(tri), len(pts), directed=True))
    return tri, np.flatnonzero(~find(have, edge_keys(segments, len(pts), directed=True))[1])
