"""``scheme="pieces"`` and ``"triangles"`` on a region: every part meshed, sets named.

:func:`mesh_pieces` is the scheme (what :func:`cadquad.mesh` calls for a region):
the size, the memory check, :func:`mesh_region` and the checks of the result.
:func:`mesh_region` meshes each part of a region (holes and touching rings shared) by
:func:`~cadquad.schemes.pieces.loops.mesh_loops`, dividing its boundary
(:mod:`~cadquad.schemes.pieces.boundary`) finer, or alike at sharp corners, or paired
across narrow gaps until the triangulation recovers it; an error names the feature
that defeats every try.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base import memory
from cadquad._base.tolerance import TOL, model_scale, size_met
from cadquad.domains.region import ring_arrays, ring_name
from cadquad.domains.sizing import EDGE_SLACK, Field, is_graded, size_field
from cadquad.errors import (
    DomainError,
    MeshTooLargeError,
    ParameterError,
)
from cadquad.kernels import validity
from cadquad.kernels.convexity import corner_blocks
from cadquad.quadmesh import Fallback, MeshInfo, QuadMesh
from cadquad.schemes.pieces.boundary import (
    flat_vertex_mids,
    half_sides,
    matched_loop,
    paired_loops,
    ring_loop,
    sharp_corners,
    untouched,
    with_touch_points,
)
from cadquad.schemes.pieces.layered import mesh_layered
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.sides import check_halvable, refuse_invalid, sizes_at
from cadquad.schemes.pieces.values import MissingSegments

__all__ = [
    "mesh_with_rows",
    "LAYERS_RULE",
    "mesh_pieces",
    "mesh_region",
    "size_for_divisions",
    "default_size",
    "longest_edge",
    "edge_size_ratio",
    "graded_count",
]

#: The name of the provenance rule for rows along the boundary cut short or left out
#: (``mesh.info.fallbacks``, pieces to pieces: the mesh has fewer rows there than asked).
LAYERS_RULE = "layers-cut"


def mesh_pieces(
    region: shapely.Polygon | shapely.MultiPolygon,
    *,
    divisions: int | None = None,
    size: float | None = None,
    numbering: str = "default",
    smooth: bool | str = True,
    scheme: str = "pieces",
    params: PiecesParams = DEFAULT,
) -> QuadMesh:
    """The mesh of a validated region (:func:`~cadquad.domains.region.as_region`) by
    ``scheme="pieces"`` or ``"triangles"`` (every piece a triangle): no quad edge longer
    than ``size`` (default: the longest side divided into ``divisions``, or a twentieth of
    the bounding box's diagonal); smoothed unless ``smooth`` is False (or a method name). Checked against
    memory before, and against every invariant of :meth:`QuadMesh.validate` after.

    Examples
    --------
    >>> import shapely
    >>> from cadquad.domains.region import as_region
    >>> m = mesh_pieces(as_region(shapely.box(0, 0, 4, 2).difference(shapely.box(1, 0.5, 2, 1.5))), size=0.5)
    >>> m.scheme, m.region.area, bool(m.validate())
    ('pieces', 7.0, True)
    """
    if numbering != "default":
        raise ParameterError(
            f"numbering='paper' is the paper's numbering of a quadrilateral; not for {scheme!r}"
        )
    check_halvable(region)
    if size is None:
        size = size_for_divisions(region, divisions) if divisions is not None else default_size(region)
    if is_graded(size):
        return _mesh_graded(region, size_field(size, region.bounds), scheme, smooth, params)
    n_nodes, n_quads = _estimate(region, float(size))
    memory.check_mesh(
        n_nodes, n_quads, memory.GENERAL_BYTES_PER_QUAD * n_quads + 64 * n_nodes, f"size = {float(size):.3g}"
    )
    out = mesh_region(region, float(size), scheme, smooth, params)
    longest = longest_edge(out)
    if not size_met(longest, float(size), float(np.abs(out.points).max(initial=0.0))):
        raise MeshTooLargeError(f"could not meet size={size!r}: the longest edge is {longest!r}")
    refuse_invalid(region, float(size), out, f"at size={float(size):g}")
    return out


def _mesh_graded(
    region: shapely.Polygon | shapely.MultiPolygon,
    size: float | Field,
    scheme: str,
    smooth: Any,
    params: PiecesParams,
) -> QuadMesh:
    """:func:`mesh_pieces` for a graded size: memory checked on the integral of
    ``1 / size^2``, and every edge within :data:`~cadquad.domains.sizing.EDGE_SLACK` of the
    size at its midpoint."""
    if not isinstance(size, Field):  # a list of numbers only: their smallest, constant
        return mesh_pieces(region, size=size, scheme=scheme, smooth=smooth, params=params)
    per_area = graded_count(region, size)
    if not math.isfinite(per_area) or per_area > 1e12:
        raise MeshTooLargeError(f"the size field asks for about {per_area:.3g} quads; far too many")
    n_quads = int(1.5 * per_area) + 16
    memory.check_mesh(
        n_quads, n_quads, memory.GENERAL_BYTES_PER_QUAD * n_quads + 64 * n_quads, "this size field"
    )
    out = mesh_region(region, size, scheme, smooth, params)
    ratio = edge_size_ratio(out.points, out.edges, size)
    if len(ratio) and float(ratio.max()) > EDGE_SLACK:
        i = int(np.argmax(ratio))
        at = 0.5 * (out.points[out.edges[i, 0]] + out.points[out.edges[i, 1]])
        raise MeshTooLargeError(
            f"could not meet the size field: an edge at ({at[0]:.6g}, {at[1]:.6g}) is {float(ratio[i]):.3g} times "
            f"the size at its midpoint (at most {EDGE_SLACK:g} allowed)"
        )
    refuse_invalid(region, size, out, "with the size field")
    return out


def edge_size_ratio(
    points: NDArray[np.float64], edges: NDArray[np.int64], size: Field
) -> NDArray[np.float64]:
    """Each edge's length over the size at its midpoint."""
    a, b = points[edges[:, 0]], points[edges[:, 1]]
    return np.hypot(*(b - a).T) / size(0.5 * (a + b))


def graded_count(region: Any, size: Field, cells: int = 256) -> float:
    """The integral of ``1 / size^2`` over ``region`` (midpoint rule on a grid of ``cells``
    across its longer side, cells whose centre is inside): about the quads a size asks for."""
    x0, y0, x1, y1 = region.bounds
    step = max(x1 - x0, y1 - y0) / cells
    xs = x0 + step * (np.arange(math.ceil((x1 - x0) / step)) + 0.5)
    ys = y0 + step * (np.arange(math.ceil((y1 - y0) / step)) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    inside = shapely.contains_xy(region, gx.ravel(), gy.ravel())
    p = np.column_stack([gx.ravel()[inside], gy.ravel()[inside]])
    if not len(p):
        return 0.0
    return float((step * step / size(p) ** 2).sum())


def _estimate(region: Any, size: float) -> tuple[int, int]:
    """Nodes and quads of a general mesh, about (area / size^2 and the boundary's share)."""
    per_area = region.area / size / size  # not size**2: a size over 1.3e154 overflows that
    per_length = region.length / size
    if not math.isfinite(per_area) or per_area > 1e12:
        raise MeshTooLargeError(
            f"size={size!r} asks for about {per_area:.3g} quads on a region of area {region.area:.6g}; far too many"
        )
    quads = int(1.5 * per_area + 2 * per_length) + 16
    return quads + int(per_length), quads


def longest_edge(m: QuadMesh) -> float:
    """The length of the mesh's longest edge: the longest side of its quads (the same
    value to the bit as over :attr:`QuadMesh.edges`, without sorting the edges: the size
    loop asks this of each grid it makes, 300k quads and more; block by block, each
    block's corners gathered from the coordinate columns)."""
    if not len(m.quads):
        return 0.0
    tops = []
    for _, x, y in corner_blocks(m.points, m.quads):  # a loop over blocks
        for k in range(4):  # a loop over the four sides
            ex, ey = x[(k + 1) % 4] - x[k], y[(k + 1) % 4] - y[k]
            tops.append((ex * ex + ey * ey).max())
    return float(np.sqrt(np.max(tops)))  # (a NaN anywhere comes out, as the whole array's maximum)


def mesh_region(
    region: shapely.Polygon | shapely.MultiPolygon,
    size: float | Field,
    scheme: str = "pieces",
    smooth: Any = True,
    params: PiecesParams = DEFAULT,
) -> QuadMesh:
    """Mesh a region with holes and concave corners; no quad edge longer than ``size``.

    Point and edge sets: ``"side_i"`` for side ``i`` of the exterior (counter-clockwise
    from its first vertex), ``"hole{j}_side_i"`` for the holes' sides (clockwise, the
    region on the left), prefixed ``"part{p}_"`` for each polygon of a MultiPolygon.
    """

    all_points, all_quads, all_boundary = [], [], []
    point_sets: dict[str, NDArray[np.int64]] = {}
    cell_sets: dict[str, NDArray[np.int64]] = {}
    offset = n_quads = 0
    coords = shapely.get_coordinates(region)
    origin = coords.min(axis=0)
    given = ring_arrays(region)
    # Where rings touch, the point is a vertex of each (so a node of each), shared: by
    # one node within a part, and merged across parts below.
    touched, side_of, inside, between = with_touch_points(given, TOL.length * model_scale(coords))
    n_parts = len(given)
    cut: list[Fallback] = []
    local = size.local(origin, 1.0) if isinstance(size, Field) else size
    for p, part in enumerate(touched):
        rings = [r - origin for r in part]
        notes: list[str] = []
        fm, loops, sides, missing, tried = _mesh_part(
            rings, local, scheme, smooth, p in inside, params, notes
        )
        where = f"part {p}, " if n_parts > 1 else ""
        cut.extend(Fallback(scheme, scheme, f"boundary layers ({LAYERS_RULE}): {where}{n}") for n in notes)
        if fm is None:
            flat = _smallest(local, rings)
            raise _unrecovered(p, n_parts, rings, loops, missing, flat, origin, side_of[p], tried, params)
        nb = sum(len(c) for c, _ in loops)
        node = fm.coarse_node if fm.coarse_node is not None else np.arange(nb)
        first_mid = fm.n_boundary - nb  # the midpoints follow the (distinct) coarse nodes
        prefix = f"part{p}_" if n_parts > 1 else ""
        base = 0
        for r, ((coarse, mid), side) in enumerate(zip(loops, sides, strict=True)):
            m = len(coarse)
            # Boundary nodes along the ring: coarse node i, midpoint i, coarse node i + 1 ...
            ids = np.empty(2 * m, dtype=np.int64)
            ids[0::2] = node[base + np.arange(m)]
            ids[1::2] = first_mid + base + np.arange(m)
            # Each half segment's side (half k joins ids[k] to ids[k + 1]); a touching point
            # splits a side in two: one set.
            user_side = side_of[p][r][half_sides(rings[r], mid, side)]
            for s in range(len(given[p][r]) - 1):
                mine = user_side == s
                lo = int(np.flatnonzero(mine & ~np.roll(mine, 1))[0])  # its first half (it may wrap)
                nodes = np.concatenate([ids, ids])[lo : lo + int(mine.sum()) + 1]
                name = f"side_{s}" if r == 0 else f"hole{r - 1}_side_{s}"
                point_sets[prefix + name] = nodes + offset
            base += m
        if n_parts > 1:
            cell_sets[f"part{p}"] = n_quads + np.arange(len(fm.quads))
        all_points.append(fm.points + origin)
        all_quads.append(fm.quads + offset)
        all_boundary.append(offset + np.arange(fm.n_boundary))
        offset += len(fm.points)
        n_quads += len(fm.quads)
    points = np.concatenate(all_points)
    quads = np.concatenate(all_quads)
    if between:
        # Parts touching at a point each have a node there, at exactly the same
        # coordinates (the same vertex, shifted the same way): one node.
        points, remap = _merge_equal(points, np.concatenate(all_boundary))
        quads = remap[quads]
        point_sets = {k: remap[v] for k, v in point_sets.items()}
    edge_sets = {k: np.stack([v[:-1], v[1:]], axis=1) for k, v in point_sets.items()}
    return QuadMesh(
        points=points,
        quads=quads,
        point_sets=point_sets,
        edge_sets=edge_sets,
        cell_sets=cell_sets,
        region=region,
        info=MeshInfo(scheme=scheme, fallbacks=tuple(cut)),
    )


def _unrecovered(
    p: int,
    n_parts: int,
    rings: list[NDArray[np.float64]],
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    missing: NDArray[np.int64],
    size: float,
    origin: NDArray[np.float64],
    side_of: list[NDArray[np.int64]],
    tried: str,
    params: PiecesParams = DEFAULT,
) -> DomainError:
    """The error for boundary segments the triangulation could not recover after
    ``tried``, naming the feature that hides them: a tiny hole, a sharp corner or a
    narrow gap, with where it is (the user's vertex index and coordinates)."""
    where = f"part {p}: " if n_parts > 1 else ""
    coarse = [c for c, _ in loops]
    starts = np.cumsum([0] + [len(c) for c in coarse])
    ring_of = np.searchsorted(starts, missing, side="right") - 1
    ends = [
        (coarse[r][s - starts[r]], coarse[r][(s - starts[r] + 1) % len(coarse[r])])
        for s, r in zip(missing.tolist(), ring_of.tolist(), strict=True)
    ]
    mids = np.array([0.5 * (a + b) for a, b in ends]).reshape(-1, 2)

    def at(xy: NDArray[np.float64]) -> str:
        x, y = xy + origin
        return f"(x={x:.6g}, y={y:.6g})"

    # A tiny loop holding a missed segment.
    for r in np.unique(ring_of).tolist():
        c = coarse[r]
        across = float((c.max(axis=0) - c.min(axis=0)).max())
        if across < params.tiny_loop * size:
            name = ring_name(p, r, n_parts) if r else (f"part {p}" if n_parts > 1 else "the polygon")
            return DomainError(
                f"{name} is {across:.3g} across at {at(0.5 * (c.min(axis=0) + c.max(axis=0)))}, "
                f"{size / across:.3g} times smaller than size={size:.6g}: the triangulation cannot recover "
                f"its boundary ({tried}); use a smaller size, or leave it out"
            )
    # The sharpest corner near the missed segments, among the user's vertices (a touching
    # point put into a side is not one).
    best = None
    for r, ring in enumerate(rings):
        v = ring[:-1]
        angle, _ = sharp_corners(ring, params.sharp_corner)
        user = np.r_[True, side_of[r][1:] != side_of[r][:-1]]
        d = np.hypot(*(v[:, None, :] - mids[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        near = np.flatnonzero(user & (angle < params.sharp_corner) & (d <= 4.0 * size))
        if near.size:
            i = int(near[np.argmin(angle[near])])
            if best is None or angle[i] < best[0]:
                best = (float(angle[i]), r, int(side_of[r][i]), v[i])
    if best is not None:
        angle, r, i, xy = best
        return DomainError(
            f"the triangulation cannot recover the boundary at the sharp corner at vertex {i} of "
            f"{ring_name(p, r, n_parts)} {at(xy)}, where its sides meet at {angle:.3g} deg ({tried}); "
            f"use a smaller size than {size:.6g} there, or blunt the corner"
        )
    # A narrow gap: the nearest boundary node, off the missed segment's own side.
    allc = np.concatenate(coarse)
    gap, at_xy = np.inf, mids[0] if len(mids) else allc[0]
    for (a, b), m in zip(ends, mids, strict=True):
        d = np.hypot(*(allc - m).T)
        d[(np.hypot(*(allc - a).T) == 0) | (np.hypot(*(allc - b).T) == 0)] = np.inf
        if float(d.min()) < gap:
            gap, at_xy = float(d.min()), m
    return DomainError(
        f"{where}the triangulation cannot recover the boundary near {at(at_xy)} ({tried}): another part "
        f"of the boundary comes within {gap:.3g} there, {size / gap:.3g} times narrower than "
        f"size={size:.6g}; use a smaller size"
    )


def _smallest(size: float | Field, rings: list[NDArray[np.float64]]) -> float:
    """A number for the steps that take one size (the fallback divisions, messages): a
    graded size's smallest value along ``rings``."""
    if not isinstance(size, Field):
        return size
    pts = np.concatenate([np.concatenate([r, 0.5 * (r[:-1] + r[1:])]) for r in rings])
    return float(size(pts).min())


def _mesh_part(
    rings: list[NDArray[np.float64]],
    size: float | Field,
    scheme: str,
    smooth: Any,
    shared: bool,
    params: PiecesParams = DEFAULT,
    notes: list[str] | None = None,
) -> tuple[Any, list[Any], list[NDArray[np.int64]], NDArray[np.int64], str]:
    """Mesh one part bounded by ``rings``: its face mesh, loops and the ring side of each
    loop segment; or ``None``, the loops of the last try, the segments it missed and what
    was tried. With ``params.rows``, the layers' notes (rows cut short or left out) go
    into ``notes``."""
    notes = [] if notes is None else notes
    factors = [np.ones(len(r) - 1, dtype=np.int64) for r in rings]
    # The last try's loops with the segments it missed (for the message if all fail).
    report: tuple[list[Any], list[NDArray[np.int64]], NDArray[np.int64]] = (
        [],
        [],
        np.zeros(0, dtype=np.int64),
    )
    tried = "8 tries"

    def attempt(loops: list[Any], sides: list[NDArray[np.int64]], check: bool) -> Any:
        nonlocal report
        if params.rows:
            layered = mesh_with_rows(loops, rings, size, scheme, smooth, shared, params, notes)
            if layered is not None:
                return layered
        try:
            fm = mesh_loops(
                loops, size, smooth=smooth, merge=scheme == "pieces", shared=shared, params=params
            )
        except MissingSegments as exc:
            report = (loops, sides, exc.segments)
            return None
        return fm if not check or _face_valid(fm, rings) else False

    movable = untouched(rings)
    for _attempt in range(8):
        loops, sides, plain = [], [], []
        for ring, factor, free in zip(rings, factors, movable, strict=True):
            plain.append(ring_loop(ring, size, factor))
            coarse, mid, side = flat_vertex_mids(
                *plain[-1], size, params.flat_vertex, *params.flat_short, free
            )
            loops.append((coarse, mid))
            sides.append(side)
        moved = any(c is not p[0] for (c, _), p in zip(loops, plain, strict=True))
        fm = attempt(loops, sides, check=moved)
        if fm is False:  # the flat vertices made midpoints gave an invalid mesh: as divided
            loops, sides = [(c, mid) for c, mid, _ in plain], [side for *_, side in plain]
            fm = attempt(loops, sides, check=False)
        if fm is not None:
            return fm, loops, sides, report[2], ""
        # Other boundary nodes hide these segments from the triangulation (a narrow gap):
        # divide their sides finer and mesh again.
        starts = np.cumsum([0] + [len(c) for c, _ in loops])
        hit = {
            (r, int(sides[r][s_idx - starts[r]]))
            for s_idx in report[2]
            for r in [int(np.searchsorted(starts, s_idx, side="right") - 1)]
        }
        for r, side_index in hit:  # each side once, however many of its segments
            factors[r][side_index] *= 2
        if max(int(f.max()) for f in factors) > 64:
            tried = "sides divided 64 times finer"
            break
    # Sides divided evenly and independently were not recovered. At sharp corners, divide
    # the two sides alike (nodes paired across the corner), evenly finer each try. A mesh
    # from these divisions is checked (their nodes can sit very close across a gap).
    flat = _smallest(size, rings)  # the fallback divisions take one size
    sharp = [sharp_corners(ring, params.sharp_corner)[1] for ring in rings]
    if any(c.any() for c in sharp):
        tried += ", then sides divided alike at sharp corners"
        for factor in (1, 2, 4, 8):
            loops, sides = [], []
            for ring, corners in zip(rings, sharp, strict=True):
                coarse, mid, side = matched_loop(ring, flat, corners, factor)
                loops.append((coarse, mid))
                sides.append(side)
            fm = attempt(loops, sides, check=True)
            if fm:
                return fm, loops, sides, report[2], ""
    # Then, from the even division: a node at the foot of every boundary node that keeps
    # a segment out (a narrow gap, a sliver, a sharp corner), round after round.
    tried += ", then nodes paired across narrow gaps"
    loops, sides = [], []
    for ring in rings:
        coarse, mid, side = ring_loop(ring, size)
        loops.append((coarse, mid))
        sides.append(side)
    cap = params.pairing_nodes * sum(len(c) for c, _ in loops)
    for _try in range(4):
        for _round in range(params.pairing_rounds):  # until no node keeps a segment out (cheap: no meshing)
            loops, sides, added = paired_loops(rings, loops, sides, flat, params.pairing_finest)
            if not added or sum(len(c) for c, _ in loops) > cap:
                break
        fm = attempt(loops, sides, check=True)
        if fm:
            return fm, loops, sides, report[2], ""
        n_nodes = sum(len(c) for c, _ in loops)
        if n_nodes > cap:
            # Past the cap (PiecesParams.pairing_nodes) a boundary that still keeps
            # segments out is refused: each further try paired past it again, a round
            # dearer than the last (a 0.03 deg spike: 11 s of CPU for the same error).
            tried += (
                f" (stopped at {n_nodes} boundary nodes, over the {cap} allowed:"
                f" {params.pairing_nodes} times the even division's)"
            )
            break
        if fm is False or not added:
            # A broken mesh (nodes paired too closely), or nothing left to pair (the
            # interior nodes or Qhull keep the segments out): no use pairing more.
            break
    loops, sides, missing = report
    return None, loops, sides, missing, tried


def mesh_with_rows(
    loops: list[Any],
    rings: list[NDArray[np.float64]],
    size: float | Field,
    scheme: str,
    smooth: Any,
    shared: bool,
    params: PiecesParams,
    notes: list[str],
) -> Any:
    """The part's mesh with ``params.rows`` rows along its loops
    (:func:`~cadquad.schemes.pieces.layered.mesh_layered`), checked; or ``None`` (the
    part is meshed without rows) with why in ``notes``, as are rows cut short."""
    notes.clear()
    if shared:
        notes.append("no rows: the part's boundary loops touch")
        return None
    # A part narrower on average than a row is deep has room for none anywhere (and its
    # closeness tests would pair every segment with thousands: a 6e-5 wide sliver under
    # sizes of 1e-3 spent minutes finding that out).
    xy = np.concatenate(rings)
    part = shapely.Polygon(rings[0], rings[1:])
    width, deep = 2.0 * part.area / max(part.length, TOL.divisor), float(np.median(sizes_at(size, xy)))
    if width < deep:
        notes.append(
            f"no rows: the part is {width:.3g} wide on average (2 area / perimeter), a row {deep:.3g} deep"
        )
        return None
    # Rows that end part-way first; where the region inside their steps cannot be meshed
    # or the mesh is not valid, rows that stop for the whole loop, as before closure.
    for closure in (True, False):  # a loop over two ways of cutting rows
        notes.clear()
        try:
            fm, cut = mesh_layered(
                loops,
                size,
                params.rows,
                smooth=smooth,
                merge=scheme == "pieces",
                params=params,
                closure=closure,
            )
        except DomainError as exc:  # the pieces inside the rows could not be made
            notes.append(f"no rows: the region inside them could not be meshed ({str(exc).splitlines()[0]})")
            continue
        notes.extend(cut)
        if fm is None:
            notes.append("no rows: none could be made")
            continue
        if not _face_valid(fm, rings):  # never an invalid mesh: without rows instead
            notes.clear()
            notes.append("no rows: the mesh with them was not valid")
            continue
        over = _over_size(fm, size)
        if over > 1.0:  # (the pieces beside a row's end can pass it)
            notes.clear()
            notes.append(f"no rows: an edge of the mesh with them was {over:.3f} times the size allowed")
            continue
        return fm
    return None


def _over_size(fm: Any, size: float | Field) -> float:
    """The longest edge of a part's mesh over what the size allows there (above 1: too long)."""
    q = fm.quads
    edges = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    if isinstance(size, Field):
        return float(edge_size_ratio(fm.points, edges, size).max()) / EDGE_SLACK
    d = fm.points[edges[:, 1]] - fm.points[edges[:, 0]]
    return float(np.hypot(*d.T).max()) / (float(size) * (1.0 + TOL.size))


def _face_valid(fm: Any, rings: list[NDArray[np.float64]]) -> bool:
    """Whether a part's mesh from a fallback division (nodes paired or divided alike, on
    faces whose first tries failed) keeps every invariant: such nodes can sit very close
    across a gap, and a mesh that breaks there is refused rather than returned."""
    part = shapely.Polygon(rings[0], rings[1:])
    return not validity.problems(fm.points, fm.quads, region=part)


def _merge_equal(
    points: NDArray[np.float64], candidates: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """``points`` with the ``candidates`` at exactly equal coordinates made one node, and
    the new index of every old node."""
    xy = points[candidates] + 0.0  # -0.0 and 0.0 are the same place
    _, first, inv = np.unique(xy, axis=0, return_index=True, return_inverse=True)
    target = np.arange(len(points))
    target[candidates] = candidates[first[inv.ravel()]]
    keep = target == np.arange(len(points))
    new = np.cumsum(keep) - 1
    return points[keep], new[target]


def size_for_divisions(region: shapely.Polygon | shapely.MultiPolygon, divisions: int) -> float:
    """The size that divides the region's longest side into ``divisions`` edges."""
    longest = 0.0
    polys = list(region.geoms) if isinstance(region, shapely.MultiPolygon) else [region]
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            longest = max(longest, float(np.hypot(*np.diff(c, axis=0).T).max()))
    return longest / divisions


def default_size(region: shapely.Polygon | shapely.MultiPolygon) -> float:
    """Size used when none is given: a twentieth of the bounding box's diagonal."""
    x0, y0, x1, y1 = region.bounds
    return math.hypot(x1 - x0, y1 - y0) / 20.0
