"""Step 1 of the pieces mesher: the interior nodes, a lattice refined towards the boundary.

A lattice aligned with the face's minimum-area rectangle (spacing ``s``, matched to the
rectangle so that a rectangle's lattice meets its boundary nodes exactly), refined like
a quadtree towards short boundary segments (never below
:attr:`~cadquad.schemes.pieces.params.PiecesParams.min_refined` spacings, except around
a small hole), kept clear of the boundary and outside every boundary segment's
diametral circle; plus a layer of nodes one segment length inside the boundary
(:func:`layer_nodes`). Lattice cells far inside are pieces as they are (a distance
transform finds them). :func:`interior` runs the steps: the size field
(:class:`SizeField`), the refinement levels, the candidates kept clear of the
boundary, the layer, the cells taken as they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.rows import row_all
from cadquad.kernels.topology import unique_pairs
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.values import loop_of_segment

__all__ = ["Interior", "Lattice", "SizeField", "interior", "layer_nodes", "drop_nodes", "no_direct"]


@dataclass(frozen=True)
class Lattice:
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


@dataclass
class Interior:
    """Interior nodes, and the lattice cells deep inside, which are pieces as they are."""

    inner: NDArray[np.float64]
    deep: NDArray[np.bool_]  # nodes all of whose cells are direct: not triangulated
    direct: NDArray[np.int64]  # (D, 4) direct cells, indices into inner, counter-clockwise
    lattice: Lattice | None
    direct_mask: NDArray[np.bool_] | None
    outer: NDArray[np.int64] | None = None  # (E, 2) the direct region's outer edges, into inner
    qhull: Any = None  # the band's incremental Qhull triangulation, while nodes are only added


@dataclass(frozen=True)
class SizeField:
    """The boundary as the lattice sees it: its segments ``a -> b`` sampled every quarter
    segment (distances to it within a sixteenth of a segment), k-d trees of the samples and
    of the segment midpoints, and the size field ``min_j (len_j + grading * distance)``
    capped at the spacing, where short segments count as ``min_refined`` spacings long
    unless their whole loop is small (a small hole is graded to its own size, or its quads
    would be flat)."""

    half: NDArray[np.float64]  # (S,) half of each segment's length
    dense: NDArray[np.float64]  # (5 S, 2) the samples
    dense_len: NDArray[np.float64]  # (5 S,) the length of each sample's segment
    dense_floor: NDArray[np.float64]  # (5 S,) the length each sample's segment refines as, at least
    tree: Any  # cKDTree of the samples
    mid_tree: Any  # cKDTree of the segment midpoints
    spacing: float
    grading: float
    user: Any = None  # a graded lattice spacing (a callable on points), or None

    @classmethod
    def of(
        cls,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        spacing: float,
        segments: NDArray[np.int64] | None,
        loop: NDArray[np.int64] | None,
        params: PiecesParams,
        user: Any = None,
    ) -> SizeField:
        from scipy.spatial import cKDTree

        seg = np.hypot(*(b - a).T)
        half = 0.5 * seg
        mid = 0.5 * (a + b)
        t = np.linspace(0.0, 1.0, 5)
        dense = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)
        dense_len = np.repeat(seg, len(t))
        floor = np.full(len(seg), params.min_refined * spacing)
        if segments is not None:
            if loop is None:
                loop = loop_of_segment(segments)
            n_loops = int(loop.max()) + 1
            lo = np.full((n_loops, 2), np.inf)
            hi = np.full((n_loops, 2), -np.inf)
            np.minimum.at(lo, loop, a)
            np.maximum.at(hi, loop, a)
            diameter = np.hypot(*(hi - lo).T)
            floor[diameter[loop] < params.small_loop * spacing] = 0.0
        dense_floor = np.repeat(floor, len(t))
        return cls(
            half, dense, dense_len, dense_floor, cKDTree(dense), cKDTree(mid), spacing, params.grading, user
        )

    def at(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """The size field at points ``p`` (N, 2), from the nearest 16 samples."""
        kq = min(16, len(self.dense))
        d, j = self.tree.query(p, k=kq)
        d, j = d.reshape(len(p), kq), j.reshape(len(p), kq)
        out = np.minimum(
            (np.maximum(self.dense_len[j], self.dense_floor[j]) + self.grading * d).min(axis=1), self.spacing
        )
        return out if self.user is None else np.minimum(out, self.user(p))


def interior(
    polygon: shapely.Polygon,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    spacing: float,
    direct: bool = True,
    segments: NDArray[np.int64] | None = None,
    loop: NDArray[np.int64] | None = None,
    params: PiecesParams = DEFAULT,
    sizes: Any = None,
) -> Interior:
    """Interior nodes: a rectangular lattice over the polygon's minimum rotated
    rectangle (spacings ``<= spacing`` dividing its sides exactly, so a rectangle's
    lattice meets its boundary nodes), refined like a quadtree towards boundary
    segments shorter than the spacing, kept clear of the boundary; and the lattice
    cells deep inside, which are pieces as they are.

    ``sizes``: a graded lattice spacing (a callable on points); the quadtree then
    refines wherever it is below the spacing too, not only near the boundary.

    One nearest-boundary query per lattice cell decides, for most of the face, what
    the exact tests would: a cell far from the boundary is not refined, its corner
    nodes need no clearance test, and it may be taken as it is.
    """
    none = Interior(np.zeros((0, 2)), np.zeros(0, dtype=bool), np.zeros((0, 4), dtype=np.int64), None, None)
    corner, ex, ey = _min_rectangle(np.asarray(polygon.exterior.coords)[:-1])
    lx, ly = float(np.hypot(*ex)), float(np.hypot(*ey))
    if lx == 0 or ly == 0:
        return none
    mx = max(1, math.ceil(lx / spacing - TOL.count))
    my = max(1, math.ceil(ly / spacing - TOL.count))
    step = max(lx / mx, ly / my)
    grid = Lattice(corner, ex, ey, mx, my)
    field = SizeField.of(a, b, spacing, segments, loop, params, sizes)
    # The cells in row-major (i, j) order, as meshgrid(indexing="ij") would list them;
    # built from divmod, which is cheaper per face.
    flat = np.arange(mx * my, dtype=np.int64)
    cells = np.column_stack([flat // my, flat % my])
    centre = grid.xy(cells + 0.5)
    d0, in0 = _cell_distances(centre, field.dense, field.tree, polygon, grid, (params.far + 1.0) * step)
    # The size field is at least min_refined spacings plus grading times the distance:
    # only cells near the boundary can need refining.
    # (A graded size refines anywhere: every cell is looked at.)
    near = (d0 < params.far * step).ravel() | (sizes is not None)
    flagged0 = np.zeros(mx * my, dtype=bool)
    f0 = field.at(centre[near])
    flagged0[near] = f0 < params.split_below * step
    flagged0 = flagged0.reshape(mx, my)
    # (A graded size's half levels need the field at the flagged cells' centres.)
    at_flagged = f0[f0 < params.split_below * step] if sizes is not None and params.half_levels else None
    nodes, level_of = _refined_nodes(
        grid, cells[flagged0.ravel()], field, step, max(lx, ly), params, at_flagged
    )
    # Level-0 nodes: safe (no test needed) when every cell around is inside and far.
    pad_d = np.full((mx + 2, my + 2), -np.inf)  # np.pad's result, without its overhead
    pad_d[1:-1, 1:-1] = d0
    pad_in = np.zeros((mx + 2, my + 2), dtype=bool)
    pad_in[1:-1, 1:-1] = in0
    around_d = np.minimum.reduce([pad_d[1:, 1:], pad_d[:-1, 1:], pad_d[1:, :-1], pad_d[:-1, :-1]])
    around_in = pad_in[1:, 1:] & pad_in[:-1, 1:] & pad_in[1:, :-1] & pad_in[:-1, :-1]
    safe = (around_d >= params.far * step) & around_in  # (mx + 1, my + 1)
    lat = np.flatnonzero(~safe.ravel())
    cand_ij = np.concatenate([np.column_stack([lat // (my + 1), lat % (my + 1)]).astype(np.float64), *nodes])
    cand_level = np.concatenate([np.zeros(len(lat)), *level_of])
    cand_lat = np.concatenate([lat, np.full(len(cand_ij) - len(lat), -1)])  # not np.r_: its overhead
    cand = grid.xy(cand_ij)
    own = step / 2**cand_level
    keep = _clear_of_boundary(cand, own, polygon, field, params)
    layer = np.zeros((0, 2))
    if segments is not None and keep.any():
        layer = layer_nodes(a, b, segments, polygon, field, _snap_to(grid, params.layer_snap * step), params)
        if len(layer):
            # Lattice nodes give way to the layer: none within layer_clearance of their
            # own spacing of a layer node.
            from scipy.spatial import cKDTree

            idx = np.flatnonzero(keep)
            d = cKDTree(layer).query(cand[idx])[0]
            keep[idx] = d >= params.layer_clearance * (step / 2 ** cand_level[idx])
    safe_id = np.flatnonzero(safe.ravel())
    inner = np.concatenate(
        [
            grid.xy(np.column_stack([safe_id // (my + 1), safe_id % (my + 1)]).astype(np.float64)),
            cand[keep],
            layer,
        ]
    )
    lat_id = np.concatenate([safe_id, cand_lat[keep], np.full(len(layer), -1)])
    state = no_direct(
        Interior(
            inner,
            np.zeros(0, dtype=bool),
            np.zeros((0, 4), dtype=np.int64),
            replace(grid, flagged=flagged0),
            None,
        )
    )
    if not direct or mx < 3 or my < 3:
        return state
    return _with_direct_cells(state, lat_id, flagged0, in0, d0 >= params.direct_clearance * step)


def _refined_nodes(
    grid: Lattice,
    cells: NDArray[np.int64],
    field: SizeField,
    step: float,
    longer: float,
    params: PiecesParams,
    at_cells: NDArray[np.float64] | None = None,
) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
    """The nodes the quadtree adds (in level-0 cells) and their levels: each flagged cell
    split in four, its children flagged again while the size field at their centre stays
    below ``split_below`` of their side (a loop over levels, at most 39).

    ``at_cells``: the size field at the flagged cells' centres, given for half levels (a
    graded size): a flagged cell whose field is at least ``split_below`` of its side over
    ``sqrt 2`` gets its centre node only, which with its corners is a lattice turned 45
    degrees, ``sqrt 2`` finer; the levels then step by ``sqrt 2``, not 2, and the cells
    keep nearer the size (every graded node is triangulated: the band pairs the turned
    lattice's triangles into squares as it does the upright one's).
    """
    nodes, level_of = [], []
    half = at_cells is not None
    for level in range(1, 40):
        if not len(cells) or step / 2**level < TOL.finest * longer:
            break
        if half:
            only = at_cells >= params.split_below * step / 2 ** (level - 1) / math.sqrt(2.0)
            nodes.append((2 * cells[only] + 1).astype(np.float64) / 2**level)
            level_of.append(np.full(int(only.sum()), level - 0.5))
            cells = cells[~only]
        kids = (2 * cells[:, None, :] + np.array([[1, 0], [0, 1], [1, 1], [2, 1], [1, 2]])).reshape(-1, 2)
        kids = unique_pairs(kids)
        nodes.append(kids.astype(np.float64) / 2**level)
        level_of.append(np.full(len(kids), float(level)))
        cells = (2 * cells[:, None, :] + np.array([[0, 0], [1, 0], [0, 1], [1, 1]])).reshape(-1, 2)
        f = field.at(grid.xy(cells + 0.5, 2**level))
        split = f < params.split_below * step / 2**level
        cells, at_cells = cells[split], (f[split] if half else None)
    return nodes, level_of


def _clear_of_boundary(
    cand: NDArray[np.float64],
    own: NDArray[np.float64],
    polygon: shapely.Polygon,
    field: SizeField,
    params: PiecesParams,
) -> NDArray[np.bool_]:
    """Which candidate nodes (with their own spacings ``own``) are inside and clear of the
    boundary: ``boundary_clearance`` of the node's own spacing, or of the nearest
    segment's length if that is shorter (but at least half its spacing's share), and
    outside every segment's diametral circle."""
    keep = shapely.contains_xy(polygon, cand[:, 0], cand[:, 1])
    if keep.any():
        idx = np.flatnonzero(keep)
        d, k = field.tree.query(cand[idx])
        local = np.minimum(own[idx], field.dense_len[k])
        ok = d >= params.boundary_clearance * np.maximum(local, 0.5 * own[idx])
        ok &= _off_diametral_circles(cand[idx], field.mid_tree, field.half)
        keep[idx] = ok
    return keep


def _snap_to(grid: Lattice, within: float) -> Any:
    """A function moving points within ``within`` of a lattice node onto it exactly: a
    face whose sides follow the lattice keeps its perfect grid."""

    def snap(q: NDArray[np.float64]) -> NDArray[np.float64]:
        u, v = grid.uv(q)
        snapped = grid.xy(np.column_stack([np.rint(u), np.rint(v)]))
        close = np.hypot(*(snapped - q).T) < within
        return np.where(close[:, None], snapped, q)

    return snap


def _with_direct_cells(
    state: Interior,
    lat_id: NDArray[np.int64],
    flagged0: NDArray[np.bool_],
    in0: NDArray[np.bool_],
    deep_enough: NDArray[np.bool_],
) -> Interior:
    """``state`` with the direct cells: far inside (``deep_enough``), not refined, no
    refined neighbour, all corners present; and the direct region's outer edges."""
    grid = state.lattice
    mx, my = grid.mx, grid.my  # type: ignore[union-attr]
    ex, ey = grid.ex, grid.ey  # type: ignore[union-attr]
    node_at = np.full((mx + 1) * (my + 1), -1, dtype=np.int64)
    ok = lat_id >= 0
    node_at[lat_id[ok]] = np.flatnonzero(ok)
    node_at = node_at.reshape(mx + 1, my + 1)
    f = np.pad(flagged0, 1)
    refined_near = np.zeros((mx, my), dtype=bool)
    for di in (0, 1, 2):  # a loop over the 3 x 3 stencil
        for dj in (0, 1, 2):
            refined_near |= f[di : di + mx, dj : dj + my]
    ci, cj = np.nonzero(~refined_near & in0 & deep_enough)
    corners = np.stack(
        [node_at[ci, cj], node_at[ci + 1, cj], node_at[ci + 1, cj + 1], node_at[ci, cj + 1]], axis=1
    )
    ok = row_all(corners >= 0)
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
    deep = np.bincount(corners.ravel(), minlength=len(state.inner)) == 4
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


def layer_nodes(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    segments: NDArray[np.int64],
    polygon: shapely.Polygon,
    field: SizeField,
    snap: Any = None,
    params: PiecesParams = DEFAULT,
) -> NDArray[np.float64]:
    """One node inside each coarse boundary node, along the bisector of its two
    segments' inward normals, as far from each segment as the segments are long; those
    outside, too near the boundary elsewhere (thin parts), inside a segment's diametral
    circle, or too near another layer node are left out. At a reflex corner two more,
    along the segments' own normals; ``snap`` moves them onto lattice nodes nearby."""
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
    d = 0.5 * (length[out_seg] + length[prev]) * params.layer_depth
    reach = d / np.maximum(np.sqrt(0.5 * (1 + cos_turn)), 0.5)
    p = a[out_seg] + reach[:, None] * bis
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
    reflex = np.flatnonzero(right & (cos_turn < params.reflex_cos) & even & single)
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
    dist = field.tree.query(p)[0]
    ok &= dist >= 0.8 * d
    ok &= _off_diametral_circles(p, field.mid_tree, field.half)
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


def _cell_distances(
    centre: NDArray[np.float64],
    dense: NDArray[np.float64],
    tree: Any,
    polygon: shapely.Polygon,
    lattice: Lattice,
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


def drop_nodes(state: Interior, keep: NDArray[np.bool_]) -> Interior:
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


def no_direct(state: Interior) -> Interior:
    """``state`` with every node triangulated: no direct cells."""
    return replace(
        state,
        deep=np.zeros(len(state.inner), dtype=bool),
        direct=np.zeros((0, 4), dtype=np.int64),
        direct_mask=None,
        outer=None,
        qhull=None,
    )
