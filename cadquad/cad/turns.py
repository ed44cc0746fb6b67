"""A CAD face's loop as turns: the vertex classes of mappable and submappable faces.

:mod:`cadquad.cad.intervals` maps a planar face of one loop when its vertices turn by a
quarter turn at four corners and go straight on at the others (:func:`loop_turns`
measures the turns). *Submapping* (CUBIT's; White, Mingwu and Benzley 1995) takes more:
:func:`face_turns` classifies each vertex as an *end* (+1, turning by about 90
degrees), a *side* (0) or a *corner* (-1, an interior angle of about 270), summing to 4;
:func:`directions` gives every edge its logical direction (i+, j+, i-, j-: the turns
summed up to it), so that the face's logical polygon closes when the counts of opposite
directions sum equal. :func:`cut_needs` adds what its size asks: the grid's cut from
each corner, run on along either of its edges to the boundary opposite, is divided as
the boundary between its ends is, so those counts must cover its length.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.cad.topology import CadFace, Topology

__all__ = [
    "CORNER_DEG",
    "STRAIGHT_DEG",
    "edge_points",
    "end_tangents",
    "loop_turns",
    "all_loop_turns",
    "face_turns",
    "directions",
    "fine_turns",
    "edge_uv",
    "least_count",
    "cut_needs",
]

#: A corner of a mappable face turns by 90 degrees, give or take this (interior angles
#: 50 to 130 degrees: a structured grid's corner quad is then no worse than sin(50)).
CORNER_DEG = 40.0

#: Any other vertex of a mappable face turns by at most this: it lies on a side, where
#: the grid's two quads share its interior angle of 180 +- this.
STRAIGHT_DEG = 25.0

#: Points per curved edge from which its end tangents are estimated (one-sided second
#: differences: within about a degree on a half circle).
_TANGENT_SAMPLES = 16


def edge_points(topo: Topology, j: int, cache: dict) -> NDArray[np.float64]:
    """Edge ``j``'s points along its own direction (3-D): a line's two ends, a curve's
    ``_TANGENT_SAMPLES + 1`` samples; computed once per edge (``cache``)."""
    if j not in cache:
        e = topo.edges[j]
        cache[j] = topo.vertices[[e.start, e.end]] if e.kind == "LINE" else e.sample(_TANGENT_SAMPLES)
    return cache[j]


def end_tangents(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The (unnormalised) tangents at an edge's start and end from its points: one-sided
    second differences on a curve's equal arc-length samples."""
    if len(p) == 2:
        return p[1] - p[0], p[1] - p[0]
    return -3 * p[0] + 4 * p[1] - p[2], 3 * p[-1] - 4 * p[-2] + p[-3]


def _frame(face: CadFace) -> NDArray[np.float64]:
    """The face's frame axes x and y as columns, (3, 2): ``y = normal x x`` written out
    (np.cross's set-up costs more than the arithmetic on one pair of 3-vectors; the same
    products and differences, so the same bits)."""
    x, z = face.x_dir, face.normal
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
    return np.stack([x, y], axis=1)


def _face_frame(topo: Topology, i: int, cache: dict) -> NDArray[np.float64]:
    """:func:`_frame` of face ``i``, once per face (``cache``)."""
    key = ("frame", i)
    if key not in cache:
        cache[key] = _frame(topo.faces[i])
    return cache[key]


def _tangents(
    topo: Topology, cache: dict
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64]]:
    """Every edge's :func:`end_tangents` walked along it and against it, (E, 2, 3) each,
    which rows are filled, and each edge's (start, end) vertex, (E, 2). A line's rows are
    filled for all lines at once: its end's point minus its start's both ways, as
    :func:`end_tangents` takes them from :func:`edge_points` (the same differences, so the
    same bits); a curve's when a loop first walks it (``cache``, as :func:`edge_points`)."""
    if "tangents" not in cache:
        # A loop over CAD edges: their kinds and vertices, once.
        ends = np.array([(e.start, e.end) for e in topo.edges], dtype=np.int64).reshape(-1, 2)
        line = np.array([e.kind == "LINE" for e in topo.edges], dtype=bool)
        p, q = topo.vertices[ends[:, 0]], topo.vertices[ends[:, 1]]
        along = np.repeat((q - p)[:, None, :], 2, axis=1)
        against = np.repeat((p - q)[:, None, :], 2, axis=1)
        cache["tangents"] = (along, against, line.copy(), ends)
    return cache["tangents"]


def loop_turns(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], cache: dict
) -> NDArray[np.float64] | None:
    """How far the loop turns at each vertex (degrees, counter-clockwise positive; vertex
    ``k`` starts ``chain[k]``), or ``None`` for a loop of fewer than four edges, one
    walking an edge twice (a slit) or one with a degenerate edge. Once per face and loop
    (``cache``): a face that is not mappable is asked again whether it is submappable."""
    key = ("turns", i, tuple(chain))
    if key not in cache:
        cache[key] = _loop_turns(topo, i, chain, cache)
    return cache[key]


def all_loop_turns(
    topo: Topology, walks: Sequence[tuple[int, Sequence[tuple[int, bool]]]], cache: dict
) -> None:
    """:func:`loop_turns` of many faces' loops (``walks``: (face, chain) pairs) at once, into
    ``cache``: the same steps on all their vertices together (a few numpy calls for the
    part instead of a few dozen per face: the qfn16's turns at 5k quads 16 -> 6 ms). The
    turns may differ from one loop's in the last bits (the frame's products summed in
    another order; within 1e-14 degree on the corpus), which only their classes read."""
    todo = []
    for i, chain in walks:  # a loop over CAD faces: the loops left, as _loop_turns refuses them
        key = ("turns", i, tuple(chain))
        if key in cache:
            continue
        if len(chain) < 4 or len({j for j, _ in chain}) < len(chain):
            cache[key] = None
        else:
            todo.append((key, i, chain))
    if not todo:
        return
    along, against, filled, vertex = _tangents(topo, cache)
    idx = np.array([j for _, _, chain in todo for j, _ in chain], dtype=np.int64)
    fwd = np.array([f for _, _, chain in todo for _, f in chain], dtype=bool)
    size = np.array([len(chain) for _, _, chain in todo], dtype=np.int64)
    start = np.cumsum(size) - size
    row = np.repeat(np.arange(len(todo)), size)  # each walked edge's loop
    for j in np.unique(idx[~filled[idx]]).tolist():  # a loop over the curved CAD edges not walked before
        p = edge_points(topo, j, cache)
        along[j], against[j] = end_tangents(p), end_tangents(p[::-1])
        filled[j] = True
    x = np.array([topo.faces[i].x_dir for _, i, _ in todo], dtype=np.float64).reshape(-1, 3)
    z = np.array([topo.faces[i].normal for _, i, _ in todo], dtype=np.float64).reshape(-1, 3)
    y = np.stack(
        [
            z[:, 1] * x[:, 2] - z[:, 2] * x[:, 1],
            z[:, 2] * x[:, 0] - z[:, 0] * x[:, 2],
            z[:, 0] * x[:, 1] - z[:, 1] * x[:, 0],
        ],
        axis=1,
    )
    frame = np.stack([x, y], axis=2)  # (L, 3, 2), as _frame's
    ends = np.einsum("nij,njk->nik", np.where(fwd[:, None, None], along[idx], against[idx]), frame[row])
    prev = np.arange(len(idx)) - 1
    prev[start] = start + size - 1  # each loop's first vertex: its last edge's end
    t_in, t_out = ends[prev, 1], ends[:, 0]
    sound = (np.hypot(*t_in.T) > 0) & (np.hypot(*t_out.T) > 0)
    turn = np.degrees(
        np.arctan2(t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0], (t_in * t_out).sum(axis=1))
    )
    # Each loop's sense from its polygon: each edge's points but its last in the walk (a
    # line's first vertex; a curve's samples, as _loop_turns takes them).
    curved = np.array([topo.edges[j].kind != "LINE" for j in idx.tolist()], dtype=bool).reshape(-1)
    pts = [
        edge_points(topo, j, cache)[:: 1 if f else -1][:-1]
        for j, f in zip(idx[curved].tolist(), fwd[curved].tolist(), strict=True)
    ]
    many = np.ones(len(idx), dtype=np.int64)
    many[curved] = [len(q) for q in pts]
    at = np.cumsum(many) - many
    ring = np.empty((int(many.sum()), 3))
    ring[at[~curved]] = topo.vertices[np.where(fwd, vertex[idx, 0], vertex[idx, 1])[~curved]]
    for a, q in zip(at[curved].tolist(), pts, strict=True):  # a loop over the loops' curved CAD edges
        ring[a : a + len(q)] = q
    owner = np.repeat(row, many)
    origin = np.array([topo.faces[i].origin for _, i, _ in todo], dtype=np.float64).reshape(-1, 3)
    uv = np.einsum("nj,njk->nk", ring - origin[owner], frame[owner])
    points = np.bincount(owner, minlength=len(todo))  # each loop's ring
    lo = np.cumsum(points) - points
    nxt = np.arange(1, len(uv) + 1)
    nxt[lo + points - 1] = lo  # each loop closed on itself
    area = np.bincount(owner, uv[:, 0] * uv[nxt, 1] - uv[nxt, 0] * uv[:, 1], minlength=len(todo))
    ok = np.logical_and.reduceat(sound, start)
    sign = np.where(area < 0, -1.0, 1.0)
    for k, (key, _, _) in enumerate(todo):  # a loop over CAD faces: each loop's turns kept
        out = None
        if ok[k]:
            out = turn[start[k] : start[k] + size[k]] * sign[k]
            out.flags.writeable = False
        cache[key] = out


def _loop_turns(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], cache: dict
) -> NDArray[np.float64] | None:
    """:func:`loop_turns`, computed."""
    edges = [j for j, _ in chain]
    if len(edges) < 4 or len(set(edges)) < len(edges):
        return None  # fewer than four vertices, or an edge walked twice (a slit)
    face = topo.faces[i]
    frame = _face_frame(topo, i, cache)
    along, against, filled, vertex = _tangents(topo, cache)
    idx = np.array(edges, dtype=np.int64)
    fwd = np.array([f for _, f in chain], dtype=bool)
    curved = [j for j in edges if not filled[j]]
    for j in curved:  # a loop over the loop's curved CAD edges not walked before
        p = edge_points(topo, j, cache)
        along[j], against[j] = end_tangents(p), end_tangents(p[::-1])
        filled[j] = True
    ends = np.where(fwd[:, None, None], along[idx], against[idx]) @ frame  # (k, 2, 2): each edge's start, end
    # At the vertex starting edge k (the previous edge's end: np.roll's values, by index).
    t_in, t_out = ends[np.arange(-1, len(ends) - 1), 1], ends[:, 0]
    if not ((np.hypot(*t_in.T) > 0) & (np.hypot(*t_out.T) > 0)).all():
        return None  # a degenerate edge
    turn = np.degrees(
        np.arctan2(t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0], (t_in * t_out).sum(axis=1))
    )
    # The loop's sense from its polygon (the vertices and, on curves, their samples):
    # turns are counter-clockwise positive.
    if any(topo.edges[j].kind != "LINE" for j in edges):
        pts = [edge_points(topo, j, cache)[:: 1 if f else -1] for j, f in chain]
        ring = np.concatenate([p[:-1] for p in pts])
    else:  # each line's first vertex in the walk
        ring = topo.vertices[np.where(fwd, vertex[idx, 0], vertex[idx, 1])]
    uv = (ring - face.origin) @ frame
    nxt = np.arange(1, len(uv) + 1) % len(uv)
    area = float((uv[:, 0] * uv[nxt, 1] - uv[nxt, 0] * uv[:, 1]).sum())
    out = -turn if area < 0 else turn
    out.flags.writeable = False  # shared through the cache
    return out


def edge_uv(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], cache: dict
) -> list[NDArray[np.float64]]:
    """Each edge's points in face ``i``'s frame (2-D), in the loop's direction."""
    face = topo.faces[i]
    frame = _face_frame(topo, i, cache)
    return [(edge_points(topo, j, cache)[:: 1 if fwd else -1] - face.origin) @ frame for j, fwd in chain]


def least_count(width: float, size: float) -> int:
    """The least coarse count (pieces of ``2 size``) of a line ``width`` long."""
    return max(1, math.ceil(width / (2.0 * size) - TOL.count))


def face_turns(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], cache: dict | None = None
) -> tuple[int, ...] | None:
    """Face ``i``'s vertex classes for submapping, or ``None`` when it is not submappable.

    Parameters
    ----------
    topo, i, chain, cache
        As :func:`cadquad.cad.intervals.face_sides` takes them.

    Returns
    -------
    tuple of int or None
        Each vertex's turn in quarter turns (vertex ``k`` starts ``chain[k]``): ``+1`` an
        *end* (turning by 90 +- :data:`CORNER_DEG` degrees), ``0`` a *side* (at most
        :data:`STRAIGHT_DEG`), ``-1`` a *corner* (an interior angle of 270 +- :data:`CORNER_DEG`,
        turning by -90), when every vertex is one of them, at least one is a corner and
        the turns sum to 4 (one loop around). Four-corner faces are :func:`cadquad.cad.intervals.face_sides`'s.
    """
    turn = loop_turns(topo, i, chain, {} if cache is None else cache)
    if turn is None:
        return None
    end = np.abs(turn - 90.0) <= CORNER_DEG
    side = np.abs(turn) <= STRAIGHT_DEG
    corner = np.abs(turn + 90.0) <= CORNER_DEG
    if not corner.any() or not (end | side | corner).all() or int(end.sum() - corner.sum()) != 4:
        return None
    return tuple(int(v) for v in end.astype(np.int64) - corner.astype(np.int64))


def directions(turns: Sequence[int], edges: list[int]) -> list[list[int]]:
    """A submapped face's edges by their logical direction (i+, j+, i-, j-: the turns summed
    up to each edge), the four "sides" whose opposite counts must sum equal."""
    d = (np.cumsum(turns) - turns[0]) % 4  # the first edge i+
    return [[edges[k] for k in np.flatnonzero(d == s)] for s in range(4)]


def fine_turns(
    chain: Sequence[tuple[int, bool]], counts: dict[int, int], turns: Sequence[int], flip: bool
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The positions among a face's loop's nodes of its vertices that turn (as
    :func:`cadquad.cad.intervals.fine_corners` places them), increasing, and their turns (:func:`face_turns`)."""
    t = np.asarray(turns, dtype=np.int64)
    k = np.flatnonzero(t)
    start = np.concatenate([[0], np.cumsum([2 * counts[j] for j, _ in chain])])
    pos = start[k]
    if flip:
        pos = (start[-1] - pos) % start[-1]
    order = np.argsort(pos)
    return pos[order], t[k][order]


def cut_needs(
    topo: Topology,
    i: int,
    chain: Sequence[tuple[int, bool]],
    turns: Sequence[int],
    size: float,
    cache: dict,
) -> list[tuple[dict[int, float], int]]:
    """The least counts of a submapped face's cuts: for each corner and each of its two
    edges, the cut run on along that edge into the face (a ray in the plane) meets the
    boundary at an edge across it, ``D`` away; in the logical polygon the cut is then as
    many segments long as the edges between the corner and that edge step along its
    direction, and those (signed) counts must sum to at least ``D / (2 size)``.

    Returns
    -------
    list of (dict of int -> float, int)
        Each cut's coefficients on the edges' coarse counts, and its least sum. A cut
        meeting an edge along it (a ray through a vertex) sets no bound.
    """
    import shapely

    uv = edge_uv(topo, i, chain, cache)
    k = len(chain)
    d = (np.cumsum(turns) - turns[0]) % 4  # each edge's logical direction, the first i+
    ring = np.concatenate([q[:-1] for q in uv])
    owner = np.concatenate([np.full(len(q) - 1, p) for p, q in enumerate(uv)])  # each segment's edge
    a, b = ring, np.roll(ring, -1, axis=0)
    span = float(np.ptp(ring, axis=0).max())
    boundary = shapely.LinearRing(ring)
    out: list[tuple[dict[int, float], int]] = []
    rays = []  # (corner, direction, start, far end): every corner's two cuts
    for v in (v for v in range(k) if turns[v] < 0):  # a loop over the corners
        p0 = uv[v][0]
        back, ahead = uv[v - 1][-1] - uv[v - 1][-2], uv[v][0] - uv[v][1]
        for dc, ray in ((int(d[v - 1]), back), ((int(d[v]) + 2) % 4, ahead)):
            rays.append((v, dc, p0, p0 + ray / max(float(np.hypot(*ray)), TOL.divisor) * 4.0 * span))
    if not rays:
        return out
    # Every cut against the boundary in one vectorized call (the same GEOS intersection
    # of each pair: a third of the qfn16's submapped faces' set-up was shapely's per call).
    crossing = shapely.intersection(boundary, shapely.linestrings([[p0, far] for _, _, p0, far in rays]))
    found, which = shapely.get_coordinates(crossing, return_index=True)
    ab = b - a
    ab2 = np.maximum((ab * ab).sum(axis=1), TOL.divisor)
    for r, (v, dc, p0, far) in enumerate(rays):  # a loop over the cuts
        hits = found[which == r]
        dist = np.hypot(*(hits - p0).T)
        dist = dist[dist > TOL.merge_nodes * span]  # not the corner itself
        if len(dist) == 0:
            continue
        reach = float(dist.min())
        hit = p0 + (far - p0) * (reach / (4.0 * span))
        # The segments through the hit (two at a vertex): the edge across the cut.
        f = np.clip(((hit - a) * ab).sum(axis=1) / ab2, 0, 1)
        gap = np.hypot(*(a + f[:, None] * ab - hit).T)
        near = owner[gap <= gap.min() + TOL.merge_nodes * span]
        across = [int(e) for e in near if d[e] % 2 != dc % 2]
        if not across:
            continue
        axis, sign = dc % 2, 1.0 if dc < 2 else -1.0
        coef: dict[int, float] = {}
        for p in range(v, v + (across[0] - v) % k):  # the edges from the corner to it
            step = 1.0 if d[p % k] == axis else -1.0 if d[p % k] == axis + 2 else 0.0
            if step:
                j = chain[p % k][0]
                coef[j] = coef.get(j, 0.0) + sign * step
        if any(coef.values()):
            out.append((coef, least_count(reach, size)))
    return out
