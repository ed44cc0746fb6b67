"""General planar domains: non-convex polygons, holes, curved boundaries.

The pipeline, for one planar face given by its discretized boundary loops (in
unit coordinates, so that tolerances do not depend on the part's units):

1. **Interior nodes** (:func:`_interior`). A lattice aligned with the face's
   minimum-area rectangle (spacing ``s``, matched to the rectangle so that a
   rectangle's lattice meets its boundary nodes exactly), refined like a
   quadtree towards short boundary segments (never below :data:`MIN_REFINED`
   spacings, except around a small hole), kept clear of the boundary and
   outside every boundary segment's diametral circle; plus a layer of nodes one
   segment length inside the boundary (:func:`_layer_nodes`). Lattice cells far
   inside are pieces as they are (a distance transform finds them).
2. **Triangles** (:func:`triangulate`). A Delaunay triangulation of the band
   near the boundary (scipy's Qhull, incremental as nodes are added), keeping
   the triangles inside. Every boundary segment must be an edge; one that is not
   is reported so the caller can divide it finer (:class:`MissingSegments`).
3. **Greedy merge** (:func:`merge_pairs`, :func:`absorb_triangles`). Pairs of
   triangles sharing an edge merge into convex quadrilaterals, best first: in
   each round every triangle picks its best partner, and pairs that picked each
   other merge (a locally dominant matching: the same result as sorting all
   pairs by quality and taking them greedily, in a few vectorized rounds), if
   the quad's scaled Jacobian is at least :data:`MERGE_MIN_SJ`. A triangle left
   over joins a neighbouring quad as a pentagon where that splits better.
4. **The paper's split, n = 2** (:func:`split_pieces`). Every piece edge gets one
   midpoint node (on the true curve for a boundary segment, given by the
   caller); each piece splits at its centre and edge midpoints: a triangle (the
   paper's six-node triangle, eqs. (7)-(8)) into 3 quads, a quadrilateral into
   4, a pentagon into 5. Conforming by construction: a piece edge's midpoint is
   numbered once, by the edge. Pieces that would give an edge longer than the
   size get more nodes and the pieces are made again.
5. **Smoothing** of the band's nodes (:mod:`cadquad.kernels.smoothing`), then
   :func:`cadquad.kernels.smoothing.improve_worst`; boundary nodes stay on the boundary
   exactly, where the caller put them.

All steps are vectorized; the loops run over rounds (merging, node insertion,
smoothing sweeps), never over nodes or elements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import DomainError
from cadquad.kernels.geometry import scaled_jacobian

__all__ = ["PlanarPieces", "MissingSegments", "triangulate", "merge_pairs", "split_pieces", "MERGE_MIN_SJ"]

# -- tuning constants, each chosen or checked by measurement where it says so ------------

#: Pairs of triangles merge into a quadrilateral piece only if its scaled
#: Jacobian is at least this (0.2 to 0.65 measured on seven CAD cases gave the same
#: worst and mean quads within noise; 0.5 is the middle).
MERGE_MIN_SJ = 0.5

#: Interior lattice nodes keep at least this many spacings from the boundary.
BOUNDARY_CLEARANCE = 0.45

#: How fast the node spacing may grow away from a finer boundary: the size field
#: is ``min_j (len_j + GRADING * distance to segment j)``.
GRADING = 0.5

#: Boundary segments shorter than this fraction of the spacing refine the lattice as
#: if they were this long: a very short edge must not blow up the count (measured
#: in ``tests/test_general.py``: it stays within 3x of a square's; 1/8 gave 3.25x).
MIN_REFINED = 0.25

#: A boundary loop whose bounding box is smaller across than this many spacings (a
#: small hole, not a long thin slot) is graded down to its own segments, whatever
#: MIN_REFINED says.
SMALL_LOOP = 1.0

#: A lattice cell is split in four while the size field at its centre is below
#: this fraction of its side (so spacings halve towards fine boundary segments).
SPLIT_BELOW = 0.8

#: Cells whose centre is this many spacings from the boundary need no refinement and
#: no clearance tests for their corners (nor a test against the boundary layer).
FAR = 3.2

#: Whether a layer of nodes follows the boundary, one segment length inside it: the
#: boundary segments and the layer then make near-rectangles that merge into quads.
LAYER = True

#: Lattice nodes keep this many of their spacings from every layer node.
LAYER_CLEARANCE = 0.75

#: Whether reflex corners get two more layer nodes, along their segments' normals ...
LAYER_REFLEX = True

#: ... at corners turning more than 45 degrees (the cosine of the turn below this).
REFLEX_COS = 0.7

#: A layer node within this many spacings of a lattice node moves onto it.
LAYER_SNAP = 0.3

#: Rounds in which triangles left over by the pair merge join a neighbouring
#: quadrilateral as a pentagon (split into five quads) where that splits better.
ABSORB_TRIANGLES = 1

#: Whether smoothing is followed by a search that raises the worst quads
#: (:func:`cadquad.kernels.smoothing.improve_worst`).
IMPROVE_WORST = True

#: How deep the layer sits, as a fraction of its segments' length.
LAYER_DEPTH = 0.9

#: Lattice cells whose centre is at least this many spacings from the boundary, and
#: with no refined cell around, are pieces as they are (not triangulated).
DIRECT_CLEARANCE = 1.6


class MissingSegments(DomainError):
    """Boundary segments the Delaunay triangulation did not recover (other
    boundary nodes lie inside their diametral circles): split them and retry."""

    def __init__(self, segments: NDArray[np.int64]) -> None:
        self.segments = segments
        super().__init__(f"{len(segments)} boundary segment(s) not recovered by the triangulation")


@dataclass(frozen=True)
class PlanarPieces:
    """Triangles and quadrilaterals covering a face, sharing whole edges."""

    points: NDArray[np.float64]  # (N, 2): the boundary nodes first, then interior nodes
    triangles: NDArray[np.int64]  # (T, 3) counter-clockwise
    quads: NDArray[np.int64]  # (Q, 4) counter-clockwise, convex
    n_direct: int = 0  # the first quads are lattice cells taken as they are
    pentagons: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 5), dtype=np.int64))


def _loop_of_segment(segments: NDArray[np.int64]) -> NDArray[np.int64]:
    """Which closed loop each segment belongs to (segments run loop by loop, each loop's
    last segment returning to its first node)."""
    closes = segments[:, 1] < segments[:, 0]  # the segment back to the loop's start
    return np.concatenate([[0], np.cumsum(closes)[:-1]]).astype(np.int64)


@dataclass(frozen=True)
class _Lattice:
    """The level-0 lattice: origin, the two side vectors it spans, cells per side, and
    which cells the size field split."""

    origin: NDArray[np.float64]
    ex: NDArray[np.float64]
    ey: NDArray[np.float64]
    mx: int
    my: int
    flagged: NDArray[np.bool_] | None = None

    def xy(self, ij: NDArray[np.float64], per_cell: int = 1) -> NDArray[np.float64]:
        """Points at lattice coordinates ``ij`` (N, 2), counted in cells of level 0
        divided ``per_cell`` times each way."""
        return (
            self.origin
            + (ij[:, :1] / (self.mx * per_cell)) * self.ex
            + (ij[:, 1:] / (self.my * per_cell)) * self.ey
        )

    def uv(self, p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lattice coordinates of points ``p``, in level-0 cells."""
        d = p - self.origin
        return (d @ self.ex) / (self.ex @ self.ex) * self.mx, (d @ self.ey) / (self.ey @ self.ey) * self.my

    def cell_of(self, p: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        u, v = self.uv(p)
        return np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)


def _cell_distances(
    centre: NDArray[np.float64],
    dense: NDArray[np.float64],
    tree: Any,
    polygon: shapely.Polygon,
    lattice: _Lattice,
    reach: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Distance from each lattice cell's centre to the boundary (``inf`` beyond
    ``reach``) and whether the centre is inside, as (mx, my) arrays.

    The boundary's samples are binned into cells and a Euclidean distance transform
    (scipy.ndimage) bounds every cell's distance from below; only cells that bound
    puts within ``reach`` are measured exactly (k-d tree) and tested with shapely.
    The far cells form regions with no boundary in them: one test per region says
    whether it is inside.
    """
    from scipy import ndimage

    mx, my = lattice.mx, lattice.my
    du, dv = np.hypot(*lattice.ex) / mx, np.hypot(*lattice.ey) / my
    i, j = lattice.cell_of(dense)
    i, j = np.clip(i, 0, mx - 1), np.clip(j, 0, my - 1)
    mark = np.ones((mx, my), dtype=bool)
    mark[i, j] = False
    bound = ndimage.distance_transform_edt(mark, sampling=(du, dv)) - np.hypot(du, dv)
    near = bound < reach
    d0 = np.full((mx, my), np.inf)
    inside = np.zeros((mx, my), dtype=bool)
    flat_near = near.ravel()
    if flat_near.any():
        pts = centre[flat_near]
        d0.ravel()[flat_near] = tree.query(pts)[0]
        inside.ravel()[flat_near] = shapely.contains_xy(polygon, pts[:, 0], pts[:, 1])
    far = ~near
    if far.any():
        labels, n = ndimage.label(far)
        first = ndimage.minimum_position(np.arange(mx * my).reshape(mx, my), labels, np.arange(1, n + 1))
        rep = np.array([centre[int(a) * my + int(b)] for a, b in first]).reshape(-1, 2)  # one per region
        region_in = shapely.contains_xy(polygon, rep[:, 0], rep[:, 1])
        inside[far] = region_in[labels[far] - 1]
    return d0, inside


def _min_rectangle(
    points: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The minimum-area rectangle holding ``points``: a corner and its two side vectors
    (counter-clockwise). Rotating calipers over the convex hull's edge directions,
    vectorized; shapely's ``minimum_rotated_rectangle`` was seen to return a flat
    rectangle for a valid polygon, so cadquad finds its own."""
    from scipy.spatial import ConvexHull

    hull = points[ConvexHull(points).vertices]
    e = np.roll(hull, -1, axis=0) - hull
    u = e / np.hypot(*e.T)[:, None]  # (H, 2) candidate directions
    v = np.column_stack([-u[:, 1], u[:, 0]])
    pu, pv = hull @ u.T, hull @ v.T  # (P, H)
    lo_u, hi_u, lo_v, hi_v = pu.min(axis=0), pu.max(axis=0), pv.min(axis=0), pv.max(axis=0)
    k = int(np.argmin((hi_u - lo_u) * (hi_v - lo_v)))
    corner = lo_u[k] * u[k] + lo_v[k] * v[k]
    return corner, (hi_u[k] - lo_u[k]) * u[k], (hi_v[k] - lo_v[k]) * v[k]


@dataclass
class _Interior:
    """Interior nodes, and the lattice cells deep inside, which are pieces as they are."""

    inner: NDArray[np.float64]
    deep: NDArray[np.bool_]  # nodes all of whose cells are direct: not triangulated
    direct: NDArray[np.int64]  # (D, 4) direct cells, indices into inner, counter-clockwise
    lattice: _Lattice | None
    direct_mask: NDArray[np.bool_] | None
    outer: NDArray[np.int64] | None = None  # (E, 2) the direct region's outer edges, into inner
    qhull: Any = None  # the band's incremental Qhull triangulation, while nodes are only added


def _interior(
    polygon: shapely.Polygon,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    spacing: float,
    direct: bool = True,
    segments: NDArray[np.int64] | None = None,
    loop: NDArray[np.int64] | None = None,
) -> _Interior:
    """Interior nodes: a rectangular lattice over the polygon's minimum rotated
    rectangle (spacings ``<= spacing`` dividing its sides exactly, so a rectangle's
    lattice meets its boundary nodes), refined like a quadtree towards boundary
    segments shorter than the spacing, kept clear of the boundary; and the lattice
    cells deep inside, which are pieces as they are.

    One nearest-boundary query per lattice cell decides, for most of the face, what
    the exact tests would: a cell far from the boundary is not refined, its corner
    nodes need no clearance test, and it may be taken as it is.
    """
    from scipy.spatial import cKDTree

    none = _Interior(np.zeros((0, 2)), np.zeros(0, dtype=bool), np.zeros((0, 4), dtype=np.int64), None, None)
    corner, ex, ey = _min_rectangle(np.asarray(polygon.exterior.coords)[:-1])
    lx, ly = float(np.hypot(*ex)), float(np.hypot(*ey))
    if lx == 0 or ly == 0:
        return none
    mx = max(1, math.ceil(lx / spacing - TOL.count))
    my = max(1, math.ceil(ly / spacing - TOL.count))
    step = max(lx / mx, ly / my)
    grid = _Lattice(corner, ex, ey, mx, my)
    seg = np.hypot(*(b - a).T)
    half = 0.5 * seg
    mid = 0.5 * (a + b)
    # The boundary, sampled every quarter segment: distances to it within a sixteenth
    # of a segment.
    t = np.linspace(0.0, 1.0, 5)
    dense = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)
    dense_len = np.repeat(seg, len(t))
    # A short segment refines as if MIN_REFINED spacings long, so one very short edge
    # does not blow up the count; but a whole small loop (a small hole) is graded to
    # its own size, or its quads would be flat.
    floor = np.full(len(seg), MIN_REFINED * spacing)
    if segments is not None:
        if loop is None:
            loop = _loop_of_segment(segments)
        n_loops = int(loop.max()) + 1
        lo = np.full((n_loops, 2), np.inf)
        hi = np.full((n_loops, 2), -np.inf)
        np.minimum.at(lo, loop, a)
        np.maximum.at(hi, loop, a)
        diameter = np.hypot(*(hi - lo).T)
        floor[diameter[loop] < SMALL_LOOP * spacing] = 0.0
    dense_floor = np.repeat(floor, len(t))
    tree = cKDTree(dense)
    mid_tree = cKDTree(mid)
    kq = min(16, len(dense))

    def size_at(p: NDArray[np.float64]) -> NDArray[np.float64]:
        d, j = tree.query(p, k=kq)
        d, j = d.reshape(len(p), kq), j.reshape(len(p), kq)
        return np.minimum((np.maximum(dense_len[j], dense_floor[j]) + GRADING * d).min(axis=1), spacing)

    ci, cj = np.meshgrid(np.arange(mx), np.arange(my), indexing="ij")
    cells = np.column_stack([ci.ravel(), cj.ravel()]).astype(np.int64)
    centre = grid.xy(cells + 0.5)
    d0, in0 = _cell_distances(centre, dense, tree, polygon, grid, (FAR + 1.0) * step)
    # The size field is at least MIN_REFINED spacings plus GRADING times the distance:
    # only cells near the boundary can need refining.
    near = (d0 < FAR * step).ravel()
    flagged0 = np.zeros(mx * my, dtype=bool)
    flagged0[near] = size_at(centre[near]) < SPLIT_BELOW * step
    flagged0 = flagged0.reshape(mx, my)
    nodes, level_of = [], []  # refined nodes, in level-0 cells, and their levels
    cells = cells[flagged0.ravel()]
    for level in range(1, 40):
        if not len(cells) or step / 2**level < TOL.finest * max(lx, ly):
            break
        kids = (2 * cells[:, None, :] + np.array([[1, 0], [0, 1], [1, 1], [2, 1], [1, 2]])).reshape(-1, 2)
        kids = np.unique(kids, axis=0)
        nodes.append(kids.astype(np.float64) / 2**level)
        level_of.append(np.full(len(kids), float(level)))
        cells = (2 * cells[:, None, :] + np.array([[0, 0], [1, 0], [0, 1], [1, 1]])).reshape(-1, 2)
        cells = cells[size_at(grid.xy(cells + 0.5, 2**level)) < SPLIT_BELOW * step / 2**level]
    # Level-0 nodes: safe (no test needed) when every cell around is inside and far.
    pad_d = np.pad(d0, 1, constant_values=-np.inf)
    pad_in = np.pad(in0, 1, constant_values=False)
    around_d = np.minimum.reduce([pad_d[1:, 1:], pad_d[:-1, 1:], pad_d[1:, :-1], pad_d[:-1, :-1]])
    around_in = pad_in[1:, 1:] & pad_in[:-1, 1:] & pad_in[1:, :-1] & pad_in[:-1, :-1]
    safe = (around_d >= FAR * step) & around_in  # (mx + 1, my + 1)
    ni, nj = np.meshgrid(np.arange(mx + 1), np.arange(my + 1), indexing="ij")
    lat = np.flatnonzero(~safe.ravel())
    cand_ij = np.concatenate([np.column_stack([ni.ravel()[lat], nj.ravel()[lat]]).astype(np.float64), *nodes])
    cand_level = np.concatenate([np.zeros(len(lat)), *level_of])
    cand_lat = np.r_[lat, np.full(len(cand_ij) - len(lat), -1)]
    cand = grid.xy(cand_ij)
    keep = shapely.contains_xy(polygon, cand[:, 0], cand[:, 1])
    if keep.any():
        own = step / 2**cand_level
        idx = np.flatnonzero(keep)
        # Clearance: BOUNDARY_CLEARANCE of the node's own spacing, or of the nearest
        # segment's length if that is shorter (but at least half its spacing's share).
        d, k = tree.query(cand[idx])
        local = np.minimum(own[idx], dense_len[k])
        ok = d >= BOUNDARY_CLEARANCE * np.maximum(local, 0.5 * own[idx])
        ok &= _off_diametral_circles(cand[idx], mid_tree, half)
        keep[idx] = ok
    layer = np.zeros((0, 2))
    if LAYER and segments is not None and keep.any():

        def snap(q: NDArray[np.float64]) -> NDArray[np.float64]:
            # A layer node near a lattice node takes its place exactly: a face whose
            # sides follow the lattice keeps its perfect grid.
            u, v = grid.uv(q)
            snapped = grid.xy(np.column_stack([np.rint(u), np.rint(v)]))
            close = np.hypot(*(snapped - q).T) < LAYER_SNAP * step
            return np.where(close[:, None], snapped, q)

        layer = _layer_nodes(a, b, segments, polygon, tree, mid_tree, half, snap)
        if len(layer):
            # Lattice nodes give way to the layer: none within LAYER_CLEARANCE of their
            # own spacing of a layer node.
            idx = np.flatnonzero(keep)
            own = step / 2 ** cand_level[idx]
            d = cKDTree(layer).query(cand[idx])[0]
            keep[idx] = d >= LAYER_CLEARANCE * own
    safe_id = np.flatnonzero(safe.ravel())
    inner = np.concatenate(
        [
            grid.xy(np.column_stack([safe_id // (my + 1), safe_id % (my + 1)]).astype(np.float64)),
            cand[keep],
            layer,
        ]
    )
    lat_id = np.r_[safe_id, cand_lat[keep], np.full(len(layer), -1)]
    lattice = replace(grid, flagged=flagged0)
    state = _no_direct(
        _Interior(inner, np.zeros(0, dtype=bool), np.zeros((0, 4), dtype=np.int64), lattice, None)
    )
    if not direct or mx < 3 or my < 3:
        return state
    # Direct cells: far inside, not refined, no refined neighbour, all corners present.
    node_at = np.full((mx + 1) * (my + 1), -1, dtype=np.int64)
    ok = lat_id >= 0
    node_at[lat_id[ok]] = np.flatnonzero(ok)
    node_at = node_at.reshape(mx + 1, my + 1)
    f = np.pad(flagged0, 1)
    refined_near = np.zeros((mx, my), dtype=bool)
    for di in (0, 1, 2):  # a loop over the 3 x 3 stencil
        for dj in (0, 1, 2):
            refined_near |= f[di : di + mx, dj : dj + my]
    ci, cj = np.nonzero(~refined_near & in0 & (d0 >= DIRECT_CLEARANCE * step))
    corners = np.stack(
        [node_at[ci, cj], node_at[ci + 1, cj], node_at[ci + 1, cj + 1], node_at[ci, cj + 1]], axis=1
    )
    ok = (corners >= 0).all(axis=1)
    ci, cj, corners = ci[ok], cj[ok], corners[ok]
    if not len(corners):
        return state
    mask = np.zeros((mx, my), dtype=bool)
    mask[ci, cj] = True
    # The direct region's outer edges, for the check that the triangulation has them:
    # sides whose neighbour cell is not direct (side k joins corners k and k + 1).
    pm = np.pad(mask, 1)
    neighbour = [
        pm[1 + ci, cj],
        pm[2 + ci, 1 + cj],
        pm[1 + ci, 2 + cj],
        pm[ci, 1 + cj],
    ]  # below, right, above, left
    outer = [corners[~nb][:, [k, (k + 1) % 4]] for k, nb in enumerate(neighbour)]
    if ex[0] * ey[1] - ex[1] * ey[0] < 0:
        corners = corners[:, ::-1]
    deep = np.bincount(corners.ravel(), minlength=len(inner)) == 4
    return replace(state, deep=deep, direct=corners, direct_mask=mask, outer=np.concatenate(outer))


def _off_diametral_circles(
    p: NDArray[np.float64], mid_tree: Any, half: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Which points lie outside the diametral circle of every boundary segment (so each
    segment stays a Gabriel edge with respect to them), checked against the nearest
    few segment midpoints (``mid_tree``; ``half``: the segments' half-lengths); the
    triangulation checks the rest."""
    k = min(8, mid_tree.n)
    d, j = mid_tree.query(p, k=k)
    return ~(d.reshape(len(p), k) < half[j.reshape(len(p), k)]).any(axis=1)


def _layer_nodes(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    tree: Any,
    mid_tree: Any,
    half: NDArray[np.float64],
    snap: Any = None,
) -> NDArray[np.float64]:
    """One node inside each coarse boundary node, along the bisector of its two
    segments' inward normals, as far from each segment as the segments are long; those
    outside, too near the boundary elsewhere (thin parts), inside a segment's diametral
    circle, or too near another layer node are left out."""
    from scipy.spatial import cKDTree

    n = int(segments.max()) + 1
    prev = np.empty(n, dtype=np.int64)
    prev[segments[:, 1]] = np.arange(len(segments))  # the segment ending at each node
    seg = b - a
    length = np.hypot(*seg.T)
    normal = np.column_stack([-seg[:, 1], seg[:, 0]]) / length[:, None]  # the face is on the left
    out_seg = np.empty(n, dtype=np.int64)
    out_seg[segments[:, 0]] = np.arange(len(segments))
    n_out, n_in = normal[out_seg], normal[prev]
    cos_turn = (n_out * n_in).sum(axis=1)
    bis = n_out + n_in
    norm = np.hypot(*bis.T)
    # A node where touching loops meet starts two segments: it has no one bisector.
    single = np.bincount(segments[:, 0], minlength=n) == 1
    ok = (cos_turn > -0.5) & single  # no node at a corner sharper than 60 degrees (or turning back)
    bis = bis / np.maximum(norm, TOL.divisor)[:, None]
    d = 0.5 * (length[out_seg] + length[prev]) * LAYER_DEPTH
    reach = d / np.maximum(np.sqrt(0.5 * (1 + cos_turn)), 0.5)
    p = a[out_seg] + reach[:, None] * bis
    if LAYER_REFLEX:
        # At a reflex corner (a right turn, the face on the left) also a node along each
        # segment's own normal: the corner's 270 degrees then split into three quads.
        d_in, d_out = seg[prev], seg[out_seg]
        right = (
            d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
            < -TOL.sin_collinear * length[prev] * length[out_seg]
        )
        even = np.minimum(length[prev], length[out_seg]) >= 0.25 * np.maximum(length[prev], length[out_seg])
        # A real corner (not a curve's gentle turn) between segments of like length (not a
        # very short edge, whose extra nodes would only crowd it).
        reflex = np.flatnonzero(right & (cos_turn < REFLEX_COS) & even & single)
        corner = a[out_seg][reflex]
        extra = np.concatenate(
            [corner + d[reflex, None] * n_in[reflex], corner + d[reflex, None] * n_out[reflex]]
        )
        p = np.concatenate([p, extra])
        ok = np.concatenate([ok, np.ones(len(extra), dtype=bool)])
        d = np.concatenate([d, d[reflex], d[reflex]])
    if snap is not None:
        p = snap(p)
    ok &= shapely.contains_xy(polygon, p[:, 0], p[:, 1])
    dist = tree.query(p)[0]
    ok &= dist >= 0.8 * d
    ok &= _off_diametral_circles(p, mid_tree, half)
    p, d = p[ok], d[ok]
    p, first = np.unique(p, axis=0, return_index=True)  # snapped onto the same lattice node
    d = d[first]
    if len(p) > 1:
        # Of two layer nodes closer than half their depth, the later goes.
        pairs = cKDTree(p).query_pairs(r=0.5 * float(d.min()), output_type="ndarray")
        close = pairs[
            np.hypot(*(p[pairs[:, 0]] - p[pairs[:, 1]]).T) < 0.5 * np.minimum(d[pairs[:, 0]], d[pairs[:, 1]])
        ]
        drop = np.zeros(len(p), dtype=bool)
        drop[np.maximum(close[:, 0], close[:, 1])] = True
        p = p[~drop]
    return p


def triangulate(
    coarse: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    spacing: float,
    *,
    state: _Interior | None = None,
    add: NDArray[np.float64] | None = None,
    direct: bool = True,
    loop: NDArray[np.int64] | None = None,
) -> tuple[PlanarPieces, _Interior]:
    """Delaunay triangles of the boundary nodes ``coarse`` and a lattice of interior
    nodes, the boundary ``segments`` (pairs of indices into ``coarse``, the domain
    on their left) all recovered as edges. Lattice cells well inside (clear of the
    boundary by :data:`DIRECT_CLEARANCE` spacings and of any refined cell) are
    quadrilateral pieces as they are; only the rest is triangulated. ``state`` and
    ``add``: the interior of an earlier call, and nodes to add to it. ``loop``: which
    boundary loop each segment is on, when touching loops share nodes (so the loops
    cannot be told from the segments' order).

    Raises
    ------
    MissingSegments
        Listing the segments that are not edges of the triangulation.
    """

    a, b = coarse[segments[:, 0]], coarse[segments[:, 1]]
    mid = 0.5 * (a + b)
    half = 0.5 * np.hypot(*(b - a).T)
    if state is None:
        state = _interior(polygon, a, b, spacing, direct, segments, loop)
    elif add is not None and len(add):
        state = replace(
            state, inner=np.vstack([state.inner, add]), deep=np.r_[state.deep, np.zeros(len(add), dtype=bool)]
        )
    nb = len(coarse)
    while True:
        for _ in range(3):
            band = np.flatnonzero(~state.deep)
            sub = np.vstack([coarse, state.inner[band]])
            to_full = np.r_[np.arange(nb), nb + band]
            tri, missing = _delaunay_inside(sub, segments, polygon, state)
            tri = to_full[tri]
            if not missing.size:
                break
            # Interior nodes inside a missed segment's diametral circle go, and again.
            far = np.ones(len(state.inner), dtype=bool)
            for s in missing:  # a loop over the (few) missed segments
                far &= np.hypot(*(state.inner - mid[s]).T) >= half[s]
            far |= state.deep
            if far.all():
                break
            state = _drop_nodes(state, far)
        if missing.size:
            raise MissingSegments(missing)
        pts = np.vstack([coarse, state.inner])
        direct_quads = nb + state.direct
        if not len(direct_quads) or _staircase_recovered(tri, nb + state.outer, len(pts)):
            return PlanarPieces(pts, tri, direct_quads, len(direct_quads)), state
        # An edge of the deep cells is not a Delaunay edge: triangulate every node.
        state = _no_direct(state)


def _drop_nodes(state: _Interior, keep: NDArray[np.bool_]) -> _Interior:
    """``state`` without the nodes not in ``keep`` (Qhull's triangulation starts again)."""
    new = np.cumsum(keep) - 1
    outer = None if state.outer is None else new[state.outer]
    return replace(
        state,
        inner=state.inner[keep],
        deep=state.deep[keep],
        direct=new[state.direct],
        outer=outer,
        qhull=None,
    )


def _no_direct(state: _Interior) -> _Interior:
    """``state`` with every node triangulated: no direct cells."""
    return replace(
        state,
        deep=np.zeros(len(state.inner), dtype=bool),
        direct=np.zeros((0, 4), dtype=np.int64),
        direct_mask=None,
        outer=None,
        qhull=None,
    )


def _keys(pairs: NDArray[np.int64], n: int, *, directed: bool = True) -> NDArray[np.int64]:
    """One int64 key per node pair ``a * n + b`` (``directed=False``: smaller node first)."""
    a, b = pairs[:, 0], pairs[:, 1]
    if not directed:
        a, b = np.minimum(a, b), np.maximum(a, b)
    return a * np.int64(n) + b


def _find(
    sorted_keys: NDArray[np.int64], keys: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Where each of ``keys`` is in ``sorted_keys``, and whether it is there at all."""
    if not len(sorted_keys):
        return np.zeros(len(keys), dtype=np.int64), np.zeros(len(keys), dtype=bool)
    pos = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return pos, sorted_keys[pos] == keys


def _staircase_recovered(tri: NDArray[np.int64], outer: NDArray[np.int64], n_points: int) -> bool:
    """Whether every outer edge of the direct cells is an edge of a triangle."""
    have = np.sort(_keys(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), n_points, directed=False))
    return bool(_find(have, _keys(outer, n_points, directed=False))[1].all())


def _delaunay_inside(
    pts: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    state: _Interior | None = None,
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
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c, r = 0.5 * (lo + hi), 2.0 * float(np.max(hi - lo))
        far = c + r * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        qh = Delaunay(np.vstack([pts, far]), qhull_options="Qc Q12 Qt", incremental=True)
        n0 = len(pts)
        if state is not None:
            state.qhull = (qh, n0)
    raw = qh.simplices.astype(np.int64)
    # Qhull's points: the first n0, the four far corners, then the added ones.
    index = np.r_[np.arange(n0), np.full(4, -1), n0 + np.arange(qh.npoints - n0 - 4)]
    tri = index[raw]
    tri = tri[(tri >= 0).all(axis=1)]
    p = pts[tri]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flip = cross < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    tri = tri[cross != 0]
    g = pts[tri].mean(axis=1)
    keep = shapely.contains_xy(polygon, g[:, 0], g[:, 1])
    if state is not None and state.direct_mask is not None:
        i, j = state.lattice.cell_of(g)  # type: ignore[union-attr]
        mx, my = state.direct_mask.shape
        inside = (i >= 0) & (i < mx) & (j >= 0) & (j < my)
        in_direct = np.zeros(len(g), dtype=bool)
        in_direct[inside] = state.direct_mask[i[inside], j[inside]]
        keep &= ~in_direct
    tri = tri[keep]
    have = np.sort(_keys(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), len(pts)))
    return tri, np.flatnonzero(~_find(have, _keys(segments, len(pts)))[1])


def merge_pairs(pieces: PlanarPieces, min_sj: float | None = None) -> PlanarPieces:
    """Merge pairs of triangles sharing an edge into convex quadrilaterals, best first."""
    tri = pieces.triangles
    pts = pieces.points
    nt = len(tri)
    if nt < 2:
        return pieces
    n = np.int64(len(pts))
    # Half-edges: triangle t, local edge j runs tri[t, j] -> tri[t, j+1]; opposite tri[t, j+2].
    he = tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(nt), 3)
    opp = tri[:, [2, 0, 1]].reshape(-1)
    key = _keys(he, n)
    order = np.argsort(key)
    pos, has_twin = _find(key[order], _keys(he[:, ::-1], n))
    twin = np.where(has_twin, order[pos], -1)
    # Each interior edge once: the half-edge with the smaller index.
    cand = np.flatnonzero(twin > np.arange(len(he)))
    t1, t2 = owner[cand], owner[twin[cand]]
    # Quad a -> d -> b -> c where edge a -> b is in t1 with opposite c, and t2 holds b -> a opposite d.
    a, b = he[cand, 0], he[cand, 1]
    c, d = opp[cand], opp[twin[cand]]
    quad = np.stack([a, d, b, c], axis=1)
    sj = scaled_jacobian(pts[quad])
    ok = sj >= (MERGE_MIN_SJ if min_sj is None else min_sj)
    cand_t1, cand_t2, quad, sj = t1[ok], t2[ok], quad[ok], sj[ok]
    # Distinct integer weights: the rank by quality, ties broken by position, so no
    # two pairs ever tie (a tie could let both take the same triangle).
    weight = np.empty(len(sj), dtype=np.int64)
    weight[np.argsort(-sj, kind="stable")] = np.arange(len(sj), 0, -1)
    alive = np.ones(len(sj), dtype=bool)
    free = np.ones(nt, dtype=bool)
    chosen = np.zeros(len(sj), dtype=bool)
    while alive.any():
        idx = np.flatnonzero(alive)
        best = np.full(nt, -1, dtype=np.int64)
        np.maximum.at(best, cand_t1[idx], weight[idx])
        np.maximum.at(best, cand_t2[idx], weight[idx])
        win = idx[(best[cand_t1[idx]] == weight[idx]) & (best[cand_t2[idx]] == weight[idx])]
        if not win.size:  # cannot happen: the best live pair is best for both its triangles
            break
        chosen[win] = True
        free[cand_t1[win]] = False
        free[cand_t2[win]] = False
        alive &= free[cand_t1] & free[cand_t2]
    return PlanarPieces(pts, tri[free], np.concatenate([pieces.quads, quad[chosen]]), pieces.n_direct)


def _split_quality(
    points: NDArray[np.float64], polys: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The worst scaled Jacobian and the longest edge of the n = 2 split of each convex
    k-gon (straight-edge midpoints), as :func:`split_pieces` would make it."""
    k = polys.shape[1]
    p = points[polys]  # (M, k, 2)
    centre = p.mean(axis=1)
    mid = 0.5 * (p + np.roll(p, -1, axis=1))  # mid[:, j]: the edge j -> j + 1
    quads = np.stack([p, mid, np.broadcast_to(centre[:, None, :], p.shape), np.roll(mid, 1, axis=1)], axis=2)
    q = quads.reshape(-1, 4, 2)
    longest = np.sqrt(((np.roll(q, -1, axis=1) - q) ** 2).sum(axis=-1)).max(axis=1)
    return scaled_jacobian(q).reshape(-1, k).min(axis=1), longest.reshape(-1, k).max(axis=1)


def absorb_triangles(pieces: PlanarPieces, size: float) -> PlanarPieces:
    """Merge each triangle left over by :func:`merge_pairs` into a neighbouring merged
    quadrilateral where the convex pentagon they make splits into better quads than the
    two did (a triangle's three quads are the worst of a mesh) and no quad edge passes
    ``size``: in one round, triangles and quadrilaterals that picked each other."""
    tri, qd, nd = pieces.triangles, pieces.quads, pieces.n_direct
    pts = pieces.points
    if not len(tri) or len(qd) <= nd:
        return pieces
    n = np.int64(len(pts))
    merged = np.arange(nd, len(qd))
    # Triangle edge a -> b (opposite corner c) against quad edge b -> a.
    t_idx = np.repeat(np.arange(len(tri)), 3)
    a = tri.ravel()
    b = tri[:, [1, 2, 0]].ravel()
    c = tri[:, [2, 0, 1]].ravel()
    q_idx = np.repeat(merged, 4)
    qa = qd[merged].ravel()
    qb = qd[merged][:, [1, 2, 3, 0]].ravel()
    pos = np.repeat(np.arange(4)[None, :], len(merged), axis=0).ravel()
    qkey = qb * n + qa  # as the triangle would run it
    order = np.argsort(qkey)
    at, hit = _find(qkey[order], a * n + b)
    if not hit.any():
        return pieces
    t = t_idx[hit]
    slot = order[at[hit]]
    q, i = q_idx[slot], pos[slot]
    quad = qd[q]
    rows = np.arange(len(q))
    # The pentagon a, x, y, b, c: the quad from a round to b, then the triangle's corner.
    pent = np.stack(
        [quad[rows, (i + 1) % 4], quad[rows, (i + 2) % 4], quad[rows, (i + 3) % 4], quad[rows, i], c[hit]],
        axis=1,
    )
    xy = pts[pent]
    e = np.roll(xy, -1, axis=1) - xy
    prev = np.roll(e, 1, axis=1)
    convex = ((prev[..., 0] * e[..., 1] - prev[..., 1] * e[..., 0]) > 0).all(axis=1)
    new, longest = _split_quality(pts, pent)
    old = np.minimum(_split_quality(pts, tri)[0][t], _split_quality(pts, qd[q])[0])
    gain = np.where(convex & (longest <= size * (1 + TOL.size)), new - old, -np.inf)
    ok = gain > 1e-3
    if not ok.any():
        return pieces
    t, q, pent, gain = t[ok], q[ok], pent[ok], gain[ok]
    weight = np.empty(len(gain), dtype=np.int64)
    weight[np.argsort(-gain, kind="stable")] = np.arange(len(gain), 0, -1)
    best_t = np.full(len(tri), -1, dtype=np.int64)
    best_q = np.full(len(qd), -1, dtype=np.int64)
    np.maximum.at(best_t, t, weight)
    np.maximum.at(best_q, q, weight)
    take = (best_t[t] == weight) & (best_q[q] == weight)
    keep_t = np.ones(len(tri), dtype=bool)
    keep_t[t[take]] = False
    keep_q = np.ones(len(qd), dtype=bool)
    keep_q[q[take]] = False  # never a direct cell: only merged quads were candidates
    return PlanarPieces(pts, tri[keep_t], qd[keep_q], nd, np.concatenate([pieces.pentagons, pent[take]]))


def split_pieces(
    pieces: PlanarPieces, boundary_mid: NDArray[np.int64], segments: NDArray[np.int64], n_fixed: int
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The paper's split at n = 2 of every piece: triangles into 3 quads, quadrilaterals into 4.

    ``boundary_mid[i]`` is the node (numbered ``>= len(pieces.points)`` by the caller's
    convention: an index into the caller's midpoint block, see below) of boundary
    segment ``segments[i]``. Nodes are numbered: the pieces' points, then the
    boundary midpoints (``n_fixed`` of them, in the caller's order), then the interior
    edge midpoints, then the piece centres.

    Returns
    -------
    points : (N, 2) float64
        With the boundary midpoints' rows left as zeros for the caller to fill.
    quads : (M, 4) int64
    piece_of_quad : (M,) int64
        Which piece each quad came from (triangles first, then quadrilaterals).
    """
    pts = pieces.points
    groups = [pieces.triangles, pieces.quads, pieces.pentagons]  # k = 3, 4, 5 corners
    npts = len(pts)
    n = np.int64(npts)
    rings = [
        g[:, np.stack([np.arange(g.shape[1]), np.roll(np.arange(g.shape[1]), -1)], axis=1).ravel()]
        for g in groups
    ]
    edges = np.concatenate([r.reshape(-1, 2) for r in rings])
    key = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    ukey, inv = np.unique(key, return_inverse=True)
    inv = inv.ravel()
    ue = np.stack([ukey // n, ukey % n], axis=1)
    # Boundary segments take the caller's midpoints; the other edges get new ones.
    seg_key = np.minimum(segments[:, 0], segments[:, 1]) * n + np.maximum(segments[:, 0], segments[:, 1])
    is_boundary = np.zeros(len(ukey), dtype=bool)
    where = np.searchsorted(ukey, seg_key)
    is_boundary[where] = True
    mid_node = np.empty(len(ukey), dtype=np.int64)
    mid_node[where] = npts + boundary_mid
    inner_edges = np.flatnonzero(~is_boundary)
    mid_node[inner_edges] = npts + n_fixed + np.arange(len(inner_edges))
    n_mid = npts + n_fixed + len(inner_edges)
    n_pieces = sum(len(g) for g in groups)
    out = np.zeros((n_mid + n_pieces, 2))
    out[:npts] = pts
    out[npts + n_fixed : n_mid] = 0.5 * (pts[ue[inner_edges, 0]] + pts[ue[inner_edges, 1]])
    quads, piece = [], []
    e_off, p_off = 0, 0
    for g in groups:  # a loop over the three piece shapes
        k, count = g.shape[1], len(g)
        m = mid_node[inv[e_off : e_off + k * count]].reshape(-1, k)  # midpoints of edges j -> j + 1
        centre = n_mid + p_off + np.arange(count)
        out[centre] = pts[g].mean(axis=1)
        # Corner j's quad: corner, midpoint of the edge leaving it, centre, midpoint of the edge arriving.
        quads.append(
            np.stack(
                [np.stack([g[:, j], m[:, j], centre, m[:, (j - 1) % k]], axis=1) for j in range(k)], axis=1
            ).reshape(-1, 4)
        )
        piece.append(p_off + np.repeat(np.arange(count), k))
        e_off += k * count
        p_off += count
    return out, np.concatenate(quads), np.concatenate(piece)


@dataclass(frozen=True)
class FaceMesh:
    """The quads of one face: nodes ``0 .. n_boundary - 1`` are the caller's boundary
    nodes (the coarse nodes of every loop, then their midpoints, in loop order)."""

    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    n_boundary: int
    pieces: PlanarPieces
    #: The quads that smoothing moved (the triangulated band; the lattice cells taken
    #: as they are stay): where :func:`improve_faces` works.
    band: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    #: With ``shared=True``: the node of each of the caller's coarse nodes (loops that
    #: touch give the touching point once); ``None`` when each is its own node, in order.
    coarse_node: NDArray[np.int64] | None = None


def improve_faces(faces: list[FaceMesh], size: float) -> list[NDArray[np.float64]]:
    """Each face's points after :func:`cadquad.kernels.smoothing.improve_worst` on its band, all
    faces in one call (so its rounds are paid once, not once per face). The band's
    own boundary (the face's boundary, and where the band meets the lattice cells)
    stays put."""
    from cadquad.kernels import topology
    from cadquad.kernels.smoothing import improve_worst

    out = [f.points.copy() for f in faces]
    work = [k for k, f in enumerate(faces) if len(f.band)]
    if not IMPROVE_WORST or not work:
        return out
    pts, quads, group, nodes_of = [], [], [], []
    offset = 0
    for k in work:
        f = faces[k]
        nodes, local = np.unique(f.quads[f.band], return_inverse=True)
        pts.append(f.points[nodes])
        quads.append(local.reshape(-1, 4) + offset)
        group.append(np.full(len(f.band), k))
        nodes_of.append(nodes)
        offset += len(nodes)
    band_points, band_quads = np.concatenate(pts), np.concatenate(quads).astype(np.int64)
    free = np.ones(offset, dtype=bool)
    free[topology.boundary_edges(band_quads, offset).ravel()] = False
    moved = improve_worst(band_points, band_quads, free, max_edge=size, group=np.concatenate(group))
    for k, nodes, lo in zip(work, nodes_of, np.cumsum([0] + [len(n) for n in nodes_of])[:-1], strict=True):
        out[k][nodes] = moved[lo : lo + len(nodes)]
    return out


def mesh_loops(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float,
    *,
    smooth: bool | str = True,
    merge: bool = True,
    improve: bool = True,
    shared: bool = False,
) -> FaceMesh:
    """Mesh the face bounded by ``loops`` with quads no longer than ``size``.

    Parameters
    ----------
    loops : list of (coarse, mid)
        Each closed loop as its coarse nodes ``(m, 2)`` (segment ``i`` joins node ``i``
        to node ``i + 1``, the last back to the first) and the ``(m, 2)`` midpoint of
        each segment (on the true curve). The outer loop first and counter-clockwise,
        then the holes, clockwise: the face lies on the left of every segment. No
        coarse segment may be longer than ``2 size``.
    size : float
        No quad edge longer than this.
    smooth : bool or str
        Smooth the interior nodes (:func:`cadquad.kernels.smoothing.smooth`'s methods).
    merge : bool
        Merge triangle pairs into quadrilateral pieces (else every piece is a triangle,
        split into three quads as in the paper).
    improve : bool
        After smoothing, raise the worst quads (:func:`improve_faces`). ``False`` leaves
        that to the caller, who may do many faces at once.
    shared : bool
        Loops may touch: a coarse node given in two loops at exactly the same
        coordinates is one node (:attr:`FaceMesh.coarse_node` says which).
    """
    mids_given = np.concatenate([m for _, m in loops])
    # Work in unit coordinates: Qhull's and the clearance tests' tolerances are then
    # the same for a part in metres or micrometres.
    allc = np.concatenate([c for c, _ in loops])
    shift = 0.5 * (allc.min(axis=0) + allc.max(axis=0))
    unit = float(np.max(allc.max(axis=0) - allc.min(axis=0))) or 1.0
    loops = [((c - shift) / unit, (m - shift) / unit) for c, m in loops]
    node = _shared_nodes(allc) if shared else None
    out = _mesh_unit_loops(loops, size / unit, smooth, merge, node)
    points = out.points * unit + shift
    # Boundary nodes exactly as the caller gave them.
    distinct = allc if node is None else allc[np.unique(node, return_index=True)[1]]
    points[: len(distinct)] = distinct
    points[len(distinct) : out.n_boundary] = mids_given
    fm = FaceMesh(points, out.quads, out.n_boundary, out.pieces, out.band, node)
    if improve and len(fm.band):
        fm = replace(fm, points=improve_faces([fm], size)[0])
    return fm


def _shared_nodes(coarse: NDArray[np.float64]) -> NDArray[np.int64] | None:
    """The node of each coarse node when loops touch: the first of equal points (exactly
    equal: the caller gives a touching point the same coordinates in both loops) stands
    for all, numbered in order of first appearance; ``None`` when all are distinct."""
    _, first, inv = np.unique(coarse + 0.0, axis=0, return_index=True, return_inverse=True)
    if len(first) == len(coarse):
        return None
    keep = np.zeros(len(coarse), dtype=bool)
    keep[first] = True
    return (np.cumsum(keep) - 1)[first[inv.ravel()]]


def _mesh_unit_loops(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float,
    smooth: bool | str,
    merge: bool,
    node: NDArray[np.int64] | None = None,
) -> FaceMesh:
    from cadquad.kernels import smoothing

    coarse = np.concatenate([c for c, _ in loops])
    mids = np.concatenate([m for _, m in loops])
    starts = np.cumsum([0] + [len(c) for c, _ in loops])
    segments = np.concatenate(
        [
            np.stack([np.arange(lo, hi), np.r_[np.arange(lo + 1, hi), lo]], axis=1)
            for lo, hi in zip(starts[:-1], starts[1:], strict=True)
        ]
    ).astype(np.int64)
    polygon = shapely.Polygon(loops[0][0], [c for c, _ in loops[1:]])
    if not polygon.is_valid:
        raise DomainError(f"the face's boundary is not a valid polygon: {shapely.is_valid_reason(polygon)}")
    loop = _loop_of_segment(segments)
    if node is not None:  # touching loops: one node where they touch
        coarse = coarse[np.unique(node, return_index=True)[1]]
        segments = node[segments]
    nb = len(coarse)
    split: tuple[PlanarPieces, tuple[Any, Any, Any]] | None = None
    for attempt in range(6):
        spacing = 2.0 * size * 0.85**attempt
        state, add = None, None
        before = math.inf
        for _ in range(6):
            pieces, state = triangulate(coarse, segments, polygon, spacing, state=state, add=add, loop=loop)
            if merge:
                pieces = merge_pairs(pieces)
                for _ in range(int(ABSORB_TRIANGLES)):  # rounds
                    pieces = absorb_triangles(pieces, size)
            add = _long_edge_midpoints(pieces, 2.0 * size, nb)
            if not len(add):
                # A boundary midpoint on a convex curve sits beyond its chord, which can
                # stretch the quads of its piece past size: those pieces get a node at
                # their centre.
                points, quads, piece = split_pieces(pieces, np.arange(len(mids)), segments, len(mids))
                points[len(pieces.points) : len(pieces.points) + len(mids)] = mids
                split = (pieces, (points, quads, piece))  # reused below if these pieces stay
                add = _overlong_piece_centres(pieces, points, quads, piece, size)
            if not len(add) or len(add) >= before:
                break
            # Piece edges longer than 2 size would give quad edges longer than size:
            # their midpoints join the interior nodes, and the pieces are made again.
            before = len(add)
        if not len(add):
            break
        # A midpoint that would hide a boundary segment was refused: start again,
        # finer.
    if split is None or split[0] is not pieces:
        points, quads, piece = split_pieces(pieces, np.arange(len(mids)), segments, len(mids))
        points[len(pieces.points) : len(pieces.points) + len(mids)] = mids
    else:
        points, quads, piece = split[1]
    # Renumber so that the boundary (coarse nodes, then midpoints) comes first.
    n_in = len(pieces.points) - nb
    order = np.r_[
        np.arange(nb),
        len(pieces.points) + np.arange(len(mids)),
        nb + np.arange(n_in),
        np.arange(len(pieces.points) + len(mids), len(points)),
    ]
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    points, quads = points[order], rank[quads]
    band = np.zeros(0, dtype=np.int64)
    if smooth:
        # Only the quads of triangulated pieces move: the lattice cells taken as they
        # are stay (their nodes on the band's edge are the band's fixed boundary).
        t = len(pieces.triangles)
        band = np.flatnonzero((piece < t) | (piece >= t + pieces.n_direct))
        if len(band):
            sub = quads[band]
            nodes, local = np.unique(sub, return_inverse=True)
            method = smooth if isinstance(smooth, str) else smoothing.DEFAULT_SMOOTHING
            moved, _report = smoothing.smooth(
                points[nodes], local.reshape(-1, 4), method=method, max_edge=size
            )
            points[nodes] = moved
    return FaceMesh(points, quads, nb + len(mids), pieces, band)


def _overlong_piece_centres(
    pieces: PlanarPieces,
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    piece: NDArray[np.int64],
    size: float,
) -> NDArray[np.float64]:
    """Centres of the pieces whose split quads have an edge longer than ``size``."""
    xy = points[quads]
    longest = np.sqrt(((np.roll(xy, -1, axis=1) - xy) ** 2).sum(axis=-1)).max(axis=1)
    bad = np.unique(piece[longest > size * (1 + TOL.size)])
    if not len(bad):
        return np.zeros((0, 2))
    t, q = len(pieces.triangles), len(pieces.quads)
    tri = bad[bad < t]
    qd = bad[(bad >= t) & (bad < t + q)] - t
    pe = bad[bad >= t + q] - t - q
    p = pieces.points
    return np.concatenate(
        [
            p[pieces.triangles[tri]].mean(axis=1),
            p[pieces.quads[qd]].mean(axis=1),
            p[pieces.pentagons[pe]].mean(axis=1),
        ]
    )


def _long_edge_midpoints(pieces: PlanarPieces, limit: float, n_boundary: int = 0) -> NDArray[np.float64]:
    """Points splitting the piece edges longer than ``limit``: the midpoint, or for an
    edge from the boundary inwards the point at 0.4 of it from the inner end (so the
    new node keeps clear of the boundary segments' circles). Direct lattice cells are
    no longer than the spacing and are not looked at."""
    band_quads = pieces.quads[pieces.n_direct :]
    e = np.concatenate(
        [
            pieces.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2),
            band_quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2),
        ]
    )
    p = pieces.points
    long = np.hypot(*(p[e[:, 0]] - p[e[:, 1]]).T) > limit * (1 + TOL.size)
    e = np.unique(np.sort(e[long], axis=1), axis=0)  # the smaller index first: a boundary node if any
    t = np.where((e[:, 0] < n_boundary) & (e[:, 1] >= n_boundary), 0.6, 0.5)[:, None]
    return p[e[:, 0]] + t * (p[e[:, 1]] - p[e[:, 0]])
