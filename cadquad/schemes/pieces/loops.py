"""The pieces mesher for one face: its boundary loops in, its quads out.

:func:`mesh_loops` runs the pipeline on one planar face given by its discretized
boundary loops (in unit coordinates, so that tolerances do not depend on the part's
units):

1. **Interior nodes** (:mod:`~cadquad.schemes.pieces.lattice`): a lattice refined
   towards short boundary segments, a layer of nodes one segment inside the boundary;
   lattice cells far inside are pieces as they are.
2. **Triangles** (:mod:`~cadquad.schemes.pieces.band`): a Delaunay triangulation of
   the band near the boundary, every boundary segment recovered as an edge.
3. **Greedy merge** (:mod:`~cadquad.schemes.pieces.merge`): triangle pairs into convex
   quadrilaterals, best first; left-over triangles into pentagons where that splits better.
4. **The paper's split, n = 2** (:mod:`~cadquad.schemes.pieces.split`): every piece
   into quads at its centre and edge midpoints; pieces too long for the size get more
   nodes and are made again.
5. **Smoothing** of the band's nodes (:mod:`cadquad.kernels.smoothing`); then, as
   ``params`` asks, the band's worst quads raised and, none below the worst left,
   left-over triangles re-paired (:mod:`~cadquad.schemes.pieces.repair`), a topological
   clean-up (:mod:`cadquad.kernels.cleanup`) and smoothing again
   (:func:`_after_smoothing`); then the worst quads raised
   (:mod:`~cadquad.schemes.pieces.improve`); boundary nodes stay on the boundary
   exactly, where the caller put them.

All steps are vectorized; the loops run over rounds (merging, node insertion,
smoothing sweeps), never over nodes or elements. The parameters of every step are one
frozen :class:`~cadquad.schemes.pieces.params.PiecesParams`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.domains.sizing import Field
from cadquad.errors import DomainError
from cadquad.kernels import smoothing, topology
from cadquad.kernels.cleanup import clean_region
from cadquad.kernels.geometry import corner_cross
from cadquad.kernels.rows import column_max, column_min, row_any, row_min
from cadquad.schemes.pieces.band import triangulate
from cadquad.schemes.pieces.cusp import cusp_starts, open_cusps
from cadquad.schemes.pieces.improve import improve_faces
from cadquad.schemes.pieces.merge import absorb_triangles, merge_pairs
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.repair import raise_band, repair_triangles
from cadquad.schemes.pieces.split import long_edge_midpoints, overlong_piece_centres, split_pieces
from cadquad.schemes.pieces.values import (
    BentSegments,
    CrossingSegments,
    FaceMesh,
    PlanarPieces,
    loop_of_segment,
)

__all__ = ["mesh_loops", "band_edge_caps"]


def mesh_loops(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    *,
    smooth: bool | str = True,
    merge: bool = True,
    improve: bool = True,
    shared: bool = False,
    params: PiecesParams = DEFAULT,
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
    size : float or Field
        No quad edge longer than this; a graded size
        (:class:`~cadquad.domains.sizing.Field`, in the loops' coordinates): no edge much
        longer than the size at its midpoint (:data:`~cadquad.domains.sizing.EDGE_SLACK`).
    smooth : bool or str
        Smooth the interior nodes (:func:`cadquad.kernels.smoothing.smooth`'s methods).
    merge : bool
        Merge triangle pairs into quadrilateral pieces (else every piece is a triangle,
        split into three quads as in the paper).
    improve : bool
        After smoothing, raise the worst quads (:func:`~cadquad.schemes.pieces.improve.improve_faces`). ``False`` leaves
        that to the caller, who may do many faces at once.
    shared : bool
        Loops may touch: a coarse node given in two loops at exactly the same
        coordinates is one node (:attr:`FaceMesh.coarse_node` says which).
    params : PiecesParams
        The parameters of every step (:mod:`~cadquad.schemes.pieces.params`).
    """
    mids_given = np.concatenate([m for _, m in loops])
    # Work in unit coordinates: Qhull's and the clearance tests' tolerances are then
    # the same for a part in metres or micrometres.
    allc = np.concatenate([c for c, _ in loops])
    lo, hi = column_min(allc), column_max(allc)
    shift = 0.5 * (lo + hi)
    unit = float(np.max(hi - lo)) or 1.0
    loops = [((c - shift) / unit, (m - shift) / unit) for c, m in loops]
    node = _shared_nodes(allc) if shared else None
    unit_size = size.local(shift, unit) if isinstance(size, Field) else size / unit
    out = _mesh_unit_loops(loops, unit_size, smooth, merge, node, params)
    points = out.points * unit + shift
    # Boundary nodes exactly as the caller gave them.
    distinct = allc if node is None else allc[np.unique(node, return_index=True)[1]]
    points[: len(distinct)] = distinct
    points[len(distinct) : out.n_boundary] = mids_given
    fm = FaceMesh(points, out.quads, out.n_boundary, out.pieces, out.band, node)
    if improve and len(fm.band):
        fm = replace(
            fm,
            points=improve_faces([fm], band_edge_caps(fm, size, params) if isinstance(size, Field) else size)[
                0
            ],
        )
    return fm


def band_edge_caps(fm: FaceMesh, size: Field, params: PiecesParams = DEFAULT) -> NDArray[np.float64]:
    """For a graded size: the longest edge each of the face's band quads may have while its
    worst quads are raised (:func:`~cadquad.schemes.pieces.improve.improve_faces`), the
    size at its edges' midpoints, the smallest, times
    :attr:`~cadquad.schemes.pieces.params.PiecesParams.graded_stretch` (the split's quads
    are allowed that much: a cap at the size itself held the nodes of edges near it
    still, and the worst quads with them)."""
    caps = _quad_caps(fm.points, fm.quads[fm.band], size)
    if not len(caps):
        return caps
    return _varying(float(caps.max()), float(caps.min()), params).graded_stretch * caps


def _quad_caps(points: NDArray[np.float64], quads: NDArray[np.int64], size: Field) -> NDArray[np.float64]:
    """The smallest size at the midpoints of each quad's edges (M,)."""
    xy = points[quads]
    mids = 0.5 * (xy + np.roll(xy, -1, axis=1))
    return row_min(size(mids.reshape(-1, 2)).reshape(-1, 4))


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


def _largest(size: Field, coarse: NDArray[np.float64]) -> tuple[float, float]:
    """A graded size's largest value over the face (the lattice's coarsest spacing is
    twice that) and its smallest: at the boundary nodes and on a 33 x 33 grid over their
    box."""
    lo, hi = column_min(coarse), column_max(coarse)
    t = np.linspace(0.0, 1.0, 33)
    gx, gy = np.meshgrid(lo[0] + t * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1]), indexing="ij")
    v = size(np.vstack([coarse, np.column_stack([gx.ravel(), gy.ravel()])]))
    return float(v.max()), float(v.min())


def _varying(largest: float, smallest: float, params: PiecesParams) -> PiecesParams:
    """``params`` for a size that varies; for one that does not (a constant callable, meshed
    as its number is) without the graded steps: no :attr:`PiecesParams.graded_cell` or
    :attr:`PiecesParams.graded_stretch` allowance, no half levels."""
    if largest > smallest * (1 + TOL.size):
        return params
    return replace(params, graded_cell=1.0, graded_stretch=1.0, half_levels=False)


def _mesh_unit_loops(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    smooth: bool | str,
    merge: bool,
    node: NDArray[np.int64] | None = None,
    params: PiecesParams = DEFAULT,
) -> FaceMesh:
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
        crossing = crossing_segments(coarse, segments)
        if len(crossing):  # chords of curves too coarse for the gap between them: divide finer
            first = _lines(coarse, segments[crossing[:2]])
            raise CrossingSegments(crossing, shapely.get_coordinates(shapely.intersection(*first))[0])
        raise DomainError(f"the face's boundary is not a valid polygon: {shapely.is_valid_reason(polygon)}")
    loop = loop_of_segment(segments)
    if node is not None:  # touching loops: one node where they touch
        coarse = coarse[np.unique(node, return_index=True)[1]]
        segments = node[segments]
    nb = len(coarse)
    split: tuple[PlanarPieces, tuple[Any, Any, Any]] | None = None
    graded = isinstance(size, Field)
    top, least = _largest(size, coarse) if graded else (size, size)  # type: ignore[assignment]
    if graded:
        params = _varying(top, least, params)  # type: ignore[arg-type]
    cell = params.graded_cell if graded else 1.0
    twice = _scaled(size, 2.0 * cell)
    for attempt in range(6):
        spacing = 2.0 * top * 0.85**attempt
        # A graded lattice: cells split while above twice the size (the quadtree splits
        # while the field is below split_below of a cell's side), finer each attempt as a
        # constant one.
        # (A cell exactly twice the size stays whole, not split by rounding.)
        lattice_size = (
            _scaled(size, params.split_below * 2.0 * cell * 0.85**attempt * (1 + TOL.size))
            if graded
            else None
        )
        state, add = None, None
        # The count of each kind of added node the round before: the rounds stop when
        # a kind stops shrinking (a refused node), not when the piece centres, a
        # different kind, outnumber the last round's edge midpoints (which started the
        # whole face again finer: the far zone at 0.72 of the size, issue 14).
        before = {"edges": math.inf, "centres": math.inf}
        for _ in range(6):
            pieces, state = triangulate(
                coarse,
                segments,
                polygon,
                spacing,
                state=state,
                add=add,
                loop=loop,
                params=params,
                sizes=lattice_size,
            )
            if merge:
                pieces = merge_pairs(pieces, params)
                for _ in range(params.absorb_rounds):  # rounds
                    pieces = absorb_triangles(pieces, size, params)
            add = long_edge_midpoints(pieces, twice, nb)
            kind = "edges"
            if not len(add):
                # A boundary midpoint on a convex curve sits beyond its chord, which can
                # stretch the quads of its piece past size: those pieces get a node at
                # their centre.
                points, quads, piece = split_pieces(pieces, np.arange(len(mids)), segments, len(mids))
                points[len(pieces.points) : len(pieces.points) + len(mids)] = mids
                split = (pieces, (points, quads, piece))  # reused below if these pieces stay
                add = overlong_piece_centres(pieces, points, quads, piece, size)
                kind = "centres"
            if not len(add) or len(add) >= before[kind]:
                break
            # Piece edges longer than 2 size would give quad edges longer than size:
            # their midpoints join the interior nodes, and the pieces are made again.
            before[kind] = len(add)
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
    order = np.concatenate(
        [
            np.arange(nb),
            len(pieces.points) + np.arange(len(mids)),
            nb + np.arange(n_in),
            np.arange(len(pieces.points) + len(mids), len(points)),
        ]
    )
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    points, quads = points[order], rank[quads]
    cusp = cusp_starts(coarse, segments, loop, params.cusp_corner)[0]
    if cusp.any():  # a zero-degree corner: its quads placed anew (the split's are not convex)
        caps = (
            params.graded_stretch * _quad_caps(points, quads, size)
            if graded
            else np.full(len(quads), float(size))
        )  # type: ignore[arg-type]
        points = open_cusps(points, quads, nb + len(mids), segments[cusp, 0], caps)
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
            cap = params.graded_stretch * _quad_caps(points, sub, size) if graded else size
            moved, _report = smoothing.smooth(
                points[nodes], local.reshape(-1, 4), method=method, max_edge=cap, shorten=params.shorten_moves
            )
            points[nodes] = moved
    # Judged on the smoothed split, before the steps after it: their raise can make such a
    # quad convex, and the segment (too coarse for the face) would stay with a worst near 0
    # (the horn plate's 0-degree tips at /16: 0.013 where they are refused as crossing).
    bent = _bent_segments(points, quads, coarse, segments, mids, loop, params)
    if len(bent):
        raise BentSegments(bent)
    # Not without merging: "triangles" is the plain three-quad split, every piece a triangle.
    if len(band) and merge and (params.repair or params.cleanup or params.resmooth):
        points, quads, band = _after_smoothing(
            points, quads, band, pieces, nb + len(mids), size, graded, method, params
        )
    return FaceMesh(points, quads, nb + len(mids), pieces, band)


def _after_smoothing(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    band: NDArray[np.int64],
    pieces: PlanarPieces,
    n_keep: int,
    size: float | Field,
    graded: bool,
    method: str,
    params: PiecesParams,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The band's worst quads raised, then (each as ``params`` asks) triangle - pair -
    triangle re-paired (:mod:`~cadquad.schemes.pieces.repair`), the clean-up
    (:mod:`cadquad.kernels.cleanup`) and smoothing again: none takes a quad below the
    worst left by the raise, so the face's worst after the last step (which raises the worst
    quads again, never lowering them) is no lower than without them."""

    def caps_of(q: NDArray[np.int64]) -> Any:
        return params.graded_stretch * _quad_caps(points, q, size) if graded else float(size)  # type: ignore[arg-type]

    points, floor = raise_band(points, quads, band, n_keep, caps_of(quads))
    if params.repair:
        points, quads, band, _ = repair_triangles(
            points, quads, pieces, n_keep, caps_of(quads), floor, sweeps=params.cleanup_sweeps, method=method
        )
    if params.cleanup:  # fewer irregular nodes (cadquad.kernels.cleanup)
        points, quads, band = clean_region(
            points,
            quads,
            band,
            n_keep,
            caps_of(quads[band]),
            min_sj=params.cleanup_min_sj,
            floor=floor,
            rounds=params.cleanup_rounds,
            swaps=params.cleanup_swaps,
            sweeps=params.cleanup_sweeps,
            method=method,
        )
    if params.resmooth:
        # Smoothing never takes a quad below the worst (:func:`cadquad.kernels.smoothing.smooth`):
        # after the raise, a second smoothing raises the mean, the worst kept.
        nodes, local = np.unique(quads[band], return_inverse=True)
        points = points.copy()
        points[nodes] = smoothing.smooth(
            points[nodes],
            local.reshape(-1, 4),
            method=params.resmooth,
            max_edge=caps_of(quads[band]),
            shorten=False,
        )[0]
    return points, quads, band


def _bent_segments(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    coarse: NDArray[np.float64],
    segments: NDArray[np.int64],
    mids: NDArray[np.float64],
    loop: NDArray[np.int64],
    params: PiecesParams,
) -> NDArray[np.int64]:
    """The boundary segments whose midpoint, on a curve off their chord, is a corner of a
    quad that is not strictly convex (after smoothing): a curve bulging into the face
    across a narrow gap (a counterbore 0.5 mm from the outline) puts it beyond the
    piece's middle. Dividing such a segment in two brings its midpoint four times closer
    to the chord, the gap unchanged. Not the segments within two of a cusp, where the
    gap narrows with the segments (:attr:`PiecesParams.cusp_corner`). Numbering as in
    :func:`_mesh_unit_loops`' result: the coarse nodes, then segment ``i``'s midpoint."""
    xy = points[quads]
    bad = row_any(corner_cross(xy - xy[:, :1]) <= 0)
    if not bad.any():
        return np.zeros(0, dtype=np.int64)
    nb = len(coarse)
    held = quads[bad].ravel()
    seg = topology.distinct(held[(held >= nb) & (held < nb + len(mids))] - nb)
    chord_mid = 0.5 * (coarse[segments[seg, 0]] + coarse[segments[seg, 1]])
    seg = seg[np.hypot(*(mids[seg] - chord_mid).T) > TOL.length]  # straight: nothing to gain
    if not len(seg):
        return seg
    cusp, prev, nxt = cusp_starts(coarse, segments, loop, params.cusp_corner)
    near = cusp | cusp[nxt] | cusp[prev] | cusp[nxt[nxt]]  # within two segments of a cusp
    return seg[~near[seg]]


def _scaled(size: float | Field, k: float) -> Any:
    """``k`` times the size: a number, or a callable on points."""
    if isinstance(size, Field):
        return lambda p: k * size(p)
    return k * size


def crossing_segments(coarse: NDArray[np.float64], segments: NDArray[np.int64]) -> NDArray[np.int64]:
    """The boundary segments (indices into ``segments``, node pairs into ``coarse``) whose
    insides meet another segment: two that only share an end (neighbours, loops touching
    at a node) do not count. Sorted so that the first two cross each other."""
    lines = _lines(coarse, segments)
    a, b = shapely.STRtree(lines).query(lines, predicate="intersects")
    keep = (a < b) & ~shapely.touches(lines[a], lines[b])
    pairs = np.stack([a[keep], b[keep]], axis=1)
    if not len(pairs):
        return np.zeros(0, dtype=np.int64)
    rest = np.setdiff1d(pairs[1:].ravel(), pairs[0])
    return np.concatenate([pairs[0], rest]).astype(np.int64)


def _lines(coarse: NDArray[np.float64], segments: NDArray[np.int64]) -> NDArray[Any]:
    return shapely.linestrings(coarse[segments])
