"""The invariants of a valid conforming quad mesh, checked on arrays.

:func:`problems` is what :meth:`cadquad.QuadMesh.validate` runs: one message per failed
check, with its numbers. It takes the arrays (and the domain they should cover), never a
mesh value, so a mesher checks a face's quads before any mesh is made of them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL, model_scale
from cadquad.kernels import convexity, higher, topology
from cadquad.kernels.geometry import corner_cross, edge_lengths, quad_areas, quad_areas_3d, signed_area
from cadquad.kernels.rows import column_min, gather, row_all, row_any
from cadquad.kernels.scale import scaled, scaled_geometry, unit_exponent

__all__ = [
    "problems",
    "strictly_convex",
    "repeated_members",
    "coincident_pair",
    "coincident_sets",
    "not_strictly_convex",
    "distance_to_boundary",
    "region_euler",
]


def problems(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    *,
    elements: NDArray[np.int64] | None = None,
    polygon: NDArray[np.float64] | None = None,
    region: Any = None,
    faces: Sequence[tuple[str, NDArray[np.float64], float, float, NDArray[np.int64]]] = (),
    table: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None,
    bodies: Sequence[tuple[NDArray[np.int64], NDArray[np.int64]]] = (),
    conformed: bool = False,
    cracks: NDArray[np.int64] | None = None,
) -> list[str]:
    """One message per failed invariant of the quads (see :meth:`cadquad.QuadMesh.validate`).

    Parameters
    ----------
    points : (N, 2 | 3) float64
    quads : (M, 4) int64
    elements : (M, k) int64, optional
        Second-order connectivity: its nodes count as used.
    polygon : (k, 2) float64, optional
        The convex domain the quads should cover.
    region : shapely.Polygon or shapely.MultiPolygon, optional
        The general domain the quads should cover.
    faces : sequence of (name, normal, area, slack, cells)
        3-D meshes of CAD faces: each face's outward normal, area (and how far the mesh's
        may be from it) and its quads.
    table : (edges, counts), optional
        The quads' :func:`cadquad.kernels.topology.edge_table`, when already known.
    bodies : sequence of (nodes, cells) int64 arrays
        3-D meshes of an assembly of solids: each solid's nodes and quads (``solid_k`` is
        the ``k``-th). Edges in at most two quads and consistent orientation are then
        checked within each solid (and among the quads of none): a mesh edge may lie on
        three or more quads where solids meet, and a quad two solids share (a face they
        touch along, meshed once) faces out of one of them, so it may be clockwise about
        the other's face and is turned over for the other's orientation check. Nodes of
        different solids may coincide (solids meshed one by one, touching) unless
        ``conformed``.
    conformed : bool
        The solids were imprinted and meshed as one (``conform=True``): no two nodes may
        coincide anywhere.
    cracks : (P, 2) int64, optional
        The node pairs of declared cracks (a node and its copy on the crack's other
        side): each pair must coincide exactly, bit for bit, and may; no other nodes may.

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> problems(p, np.array([[0, 1, 2, 3]]))
    []
    >>> problems(p, np.array([[0, 3, 2, 1]]))[0][:40]
    '1 quad(s) not strictly convex and counte'
    """
    p, q = points, quads
    n = len(p)
    if q.size and (q.min() < 0 or q.max() >= n):
        return [f"quad node indices span {q.min()}..{q.max()} but there are {n} points"]
    bad = np.flatnonzero(~row_all(np.isfinite(p)))
    if bad.size:  # every other check would compare NaN or inf: none is meaningful
        i = int(bad[0])
        where = ", ".join(f"{a}={c}" for a, c in zip("xyz", p[i], strict=False))
        return [f"{bad.size} node(s) with non-finite coordinates, first node {i} at ({where})"]
    edges, counts = topology.edge_table(q, n) if table is None else table
    used = q if elements is None else elements
    if p.shape[1] != 2:
        return _problems_3d(p, q, used, counts, faces, bodies, conformed, cracks)
    e = unit_exponent(p)
    if e:
        # A very small or large mesh: its areas and cross products would under- or
        # overflow. Checked on a copy scaled by an exact power of two (the same checks
        # of the same mesh: scaling by 2**e changes only the exponents).
        return [
            f"{problem} (on the mesh scaled by 2**{e})"
            for problem in problems(
                scaled(p, e),
                q,
                elements=elements,
                polygon=None if polygon is None else scaled(polygon, e),
                region=None if region is None else scaled_geometry(region, e),
                table=(edges, counts),
                cracks=cracks,
            )
        ]
    out: list[str] = []
    out += _node_problems(p, used, cracks=cracks) + _curved_problems(p, used)
    scale = model_scale(p) if n else 1.0
    xy = gather(p, q)
    cross = corner_cross(xy - xy[:, :1])
    folded = row_any(cross <= 0)
    bad = np.flatnonzero(folded)
    if bad.size:
        w = int(bad[np.argmin(cross[bad].min(axis=1))])
        out.append(
            f"{bad.size} quad(s) not strictly convex and counter-clockwise, worst quad {w} "
            f"(corner cross products {np.array2string(cross[w], precision=3)})"
        )
    # (A quad convex by the signs alone, a corner's cross product positive by rounding.)
    out += _flat_corners(cross, edge_lengths(xy), ~folded, np.arange(len(q)))
    if (counts > 2).any():
        out.append(f"{int((counts > 2).sum())} edge(s) shared by more than two quads")
    if not topology.directed_once(q, n):
        out.append("an edge is used twice in the same direction (inconsistent orientation)")
    euler = len(topology.distinct(q)) - len(edges) + len(q)  # corner nodes only
    want_euler, what = 1, "1"
    if region is not None:
        want_euler, what = region_euler(region)
    if euler != want_euler:
        out.append(
            f"Euler characteristic V - E + F = {n} - {len(edges)} + {len(q)} = {euler}, expected {what}"
        )
    boundary = edges[counts == 1]
    if region is not None:
        import shapely

        rings = shapely.get_rings(shapely.get_parts(region))
        out += _cover_problems(
            p, q, boundary, float(region.area), [shapely.get_coordinates(r) for r in rings], "region", scale
        )
    if polygon is not None:
        poly = np.asarray(polygon)
        out += _cover_problems(p, q, boundary, signed_area(poly), [poly], "polygon", scale)
    return out


def strictly_convex(xy: NDArray[np.float64]) -> bool:
    """Whether every 2-D quad of ``xy`` (M, 4, 2) passes :func:`problems`' corner checks:
    each corner's cross product positive and its sine at least ``TOL.corner_sine``.

    Examples
    --------
    >>> strictly_convex(np.array([[[0.0, 0], [1, 0], [2, 0], [0, 1]]]))  # a triangle
    False
    """
    return convexity.strictly_convex(xy)


def not_strictly_convex(xy: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Per 2-D quad of ``xy`` (M, 4, 2): whether :func:`problems`' corner checks refuse it:
    ``cross = corner_cross(xy - xy[:, :1])`` not positive at a corner, or its sine
    ``|cross| / (|L_k-1| |L_k|)`` (:func:`~cadquad.kernels.geometry.edge_lengths`) under
    ``TOL.corner_sine``; computed in blocks (:mod:`~cadquad.kernels.convexity`).

    Examples
    --------
    >>> not_strictly_convex(np.array([[[0.0, 0], [1, 0], [1, 1], [0, 1]], [[0, 0], [1, 0], [2, 0], [0, 1]]]))
    array([False,  True])
    """
    return convexity.not_strictly_convex(xy)


def _flat_corners(
    cross: NDArray[np.float64], lengths: NDArray[np.float64], check: NDArray[np.bool_], ids: NDArray[np.int64]
) -> list[str]:
    """Of the quads ``check`` (numbered ``ids``), those with a corner whose sine, ``|cross|``
    over its two edges' ``lengths``, is below ``TOL.corner_sine``: collinear, a triangle
    in disguise (the others are reported as not convex)."""
    sine = np.abs(cross) / np.maximum(lengths[:, _PREV] * lengths, TOL.divisor)
    flat = np.flatnonzero(row_any(sine < TOL.corner_sine) & check)
    if not flat.size:
        return []
    w = int(flat[np.argmin(sine[flat].min(axis=1))])
    return [
        f"{flat.size} quad(s) with a collinear corner (sine below {TOL.corner_sine:g}), worst quad "
        f"{int(ids[w])}, corner {int(np.argmin(sine[w]))} (sine {float(sine[w].min()):.3g})"
    ]


def _cover_problems(
    p: NDArray[np.float64],
    q: NDArray[np.int64],
    boundary: NDArray[np.int64],
    want: float,
    rings: list[NDArray[np.float64]],
    what: str,
    scale: float,
) -> list[str]:
    """The quads' areas add up to the domain's, and every boundary node is on its boundary,
    each to what float64 can hold: a node on a slanted side is off it by the rounding of its
    coordinates, which far from the origin exceeds the tolerances relative to the size."""
    out = []
    reach = max(float(np.abs(p).max(initial=0.0)), *(float(np.abs(r).max(initial=0.0)) for r in rings))
    rounding = TOL.rounding_ulps * np.finfo(np.float64).eps * reach
    ends = p[boundary]
    perimeter = float(np.hypot(*(ends[:, 1] - ends[:, 0]).T).sum()) if len(boundary) else 0.0
    got = float(quad_areas(p, q).sum())
    if abs(got - want) > TOL.area_check * abs(want) + perimeter * rounding:
        out.append(f"quad areas sum to {got:.17g}, the {what}'s area is {want:.17g}")
    bnodes = topology.distinct(boundary)
    d = distance_to_boundary(p[bnodes], rings)
    far = d > max(TOL.length * scale * 10, rounding)
    if far.any():
        i = int(bnodes[np.argmax(d)])
        out.append(
            f"{int(far.sum())} boundary node(s) off the boundary, worst node {i} at distance {d.max():.3g}"
        )
    return out


def _curved_problems(p: NDArray[np.float64], used: NDArray[np.int64]) -> list[str]:
    """Q8 / Q9 elements a curved edge folds (:func:`cadquad.kernels.higher.folded`)."""
    bad, low = higher.folded(p, used) if used.shape[1] in (8, 9) else ((), ())
    if not len(bad):
        return []
    w = int(np.argmin(low))
    return [
        f"{len(bad)} second-order element(s) folded by a curved edge, worst element {bad[w]} "
        f"(scaled Jacobian {low[w]:.3g}, under {TOL.corner_sine:g})"
    ]


def _node_problems(
    p: NDArray[np.float64],
    used: NDArray[np.int64],
    bodies: Sequence[NDArray[np.int64]] = (),
    cracks: NDArray[np.int64] | None = None,
) -> list[str]:
    """Unused nodes (second-order nodes count as used) and coincident nodes (within each
    of ``bodies`` and among the nodes of none, when given), but for the declared
    ``cracks`` pairs, which must coincide exactly."""
    out: list[str] = []
    n = len(p)
    copies = np.zeros(n, dtype=bool)
    if cracks is not None and len(cracks):
        pairs = np.asarray(cracks, dtype=np.int64).reshape(-1, 2)
        if pairs.min() < 0 or pairs.max() >= n:
            return [f"crack node pairs span {pairs.min()}..{pairs.max()} but there are {n} points"]
        apart = np.flatnonzero((p[pairs[:, 0]] != p[pairs[:, 1]]).any(axis=1) | (pairs[:, 0] == pairs[:, 1]))
        if apart.size:
            a, b = (int(v) for v in pairs[apart[0]])
            out.append(
                f"{apart.size} crack node pair(s) not two nodes at the same coordinates, first nodes "
                f"{a} and {b} (distance {float(np.linalg.norm(p[a] - p[b])):.3g})"
            )
        # A copy is checked through its node: a third node on either is found on the node.
        copies[pairs[:, 1]] = True
        if np.bincount(pairs[:, 1], minlength=n)[pairs[:, 1]].max() > 1 or copies[pairs[:, 0]].any():
            out.append("a crack node pair's copy is listed twice or is itself paired as a node")
    unused = np.flatnonzero(np.bincount(used.ravel(), minlength=n) == 0)
    if unused.size:
        out.append(f"{unused.size} unused node(s), first {int(unused[0])}")
    eps = TOL.length * (model_scale(p) if n else 1.0)
    groups = [np.arange(n)]
    if bodies:
        alone = np.ones(n, dtype=bool)
        for b in bodies:  # a loop over solids
            alone[b] = False
        groups = [*bodies, np.flatnonzero(alone)]
    groups = [g[~copies[g]] for g in groups]
    dup = None
    for g in groups:  # a loop over solids
        pair = coincident_pair(gather(p, g), eps)
        if pair is not None:
            dup = (int(g[pair[0]]), int(g[pair[1]]))
            break
    if dup is not None:
        i, j = dup
        where = ", ".join(f"{a}={c:.6g}" for a, c in zip("xyz", p[i], strict=False))
        out.append(f"nodes {i} and {j} coincide at ({where})")
    return out


def _problems_3d(
    p: NDArray[np.float64],
    q: NDArray[np.int64],
    used: NDArray[np.int64],
    counts: NDArray[np.int64],
    faces: Sequence[tuple[str, NDArray[np.float64], float, float, NDArray[np.int64]]],
    bodies: Sequence[tuple[NDArray[np.int64], NDArray[np.int64]]] = (),
    conformed: bool = False,
    cracks: NDArray[np.int64] | None = None,
) -> list[str]:
    """The checks of a 3-D mesh of planar CAD faces: nodes used and distinct, edges in
    at most two quads with consistent orientation (within each solid, when ``bodies``),
    every quad strictly convex and counter-clockwise about its face's outward normal
    (a quad shared by solids: about one of its faces'), and every face's quads adding
    up to its area (within the chord tolerance's share for curved edges)."""
    out: list[str] = []
    out += _node_problems(p, used, () if conformed else [nodes for nodes, _ in bodies], cracks)
    out += _curved_problems(p, used)
    shared = np.zeros(len(q), dtype=bool)
    if bodies:
        out += _body_problems(q, len(p), [cells for _, cells in bodies], shared)
    else:
        if (counts > 2).any():
            out.append(f"{int((counts > 2).sum())} edge(s) shared by more than two quads")
        if not topology.directed_once(q, len(p)):
            out.append("an edge is used twice in the same direction (inconsistent orientation)")
    ccw_once = np.zeros(len(q), dtype=bool)  # a shared quad counter-clockwise about one of its faces
    in_face = np.zeros(len(q), dtype=bool)
    if faces:
        # Every face's quads at once (a face's cells may be another's too, in an assembly):
        # per-face numpy calls cost more than the arithmetic on a few dozen quads each.
        sizes = np.array([len(f[4]) for f in faces], dtype=np.int64)
        cells = np.concatenate([np.asarray(f[4], dtype=np.int64) for f in faces])
        normal = np.repeat(np.array([f[1] for f in faces], dtype=np.float64).reshape(-1, 3), sizes, axis=0)
        # Corner k's cross product L_{k-1} x L_k and its normal component, coordinate by
        # coordinate on (M, 4) arrays: np.cross's arithmetic (a1 b2 - a2 b1, ...) written
        # out, so the same bits, without its copies of (M, 4, 3) arrays and np.roll's.
        qc = gather(q, cells)
        ex, ey, ez = (c[:, _NEXT] - c for c in (p[:, 0][qc], p[:, 1][qc], p[:, 2][qc]))
        ax, ay, az = ex[:, _PREV], ey[:, _PREV], ez[:, _PREV]
        cross = (
            (ay * ez - az * ey) * normal[:, None, 0]
            + (az * ex - ax * ez) * normal[:, None, 1]
            + (ax * ey - ay * ex) * normal[:, None, 2]
        )
        ccw = row_all(cross > 0)
        # A quad two solids share belongs to a face of each, their normals opposite.
        bad = ~ccw & ~(shared[cells] & row_all(cross < 0))
        ccw_once[cells[ccw]] = True
        lengths = np.sqrt(ex * ex + ey * ey + ez * ez)  # edge_lengths' sums, on the same components
        out += _flat_corners(cross, lengths, ~bad, cells)
        in_face[cells] = True
        start = np.concatenate([[0], np.cumsum(sizes)])
        n_bad = np.bincount(np.repeat(np.arange(len(faces)), sizes)[bad], minlength=len(faces))
        quad_area = quad_areas_3d(p, qc)
        got = np.array(
            [quad_area[a:b].sum() for a, b in zip(start[:-1], start[1:], strict=True)]
        )  # per CAD face
        want = np.array([f[2] for f in faces], dtype=np.float64)
        slack = np.array([f[3] for f in faces], dtype=np.float64)
        off = np.abs(got - want) > slack + TOL.area_check * want
        for k in np.flatnonzero((n_bad > 0) | off):  # a loop over the CAD faces with a problem
            name, area = faces[k][0], faces[k][2]
            if n_bad[k]:
                first = int(cells[start[k] + np.flatnonzero(bad[start[k] : start[k + 1]])[0]])
                out.append(
                    f"{name}: {int(n_bad[k])} quad(s) not strictly convex and counter-clockwise about "
                    f"the face's normal, first quad {first}"
                )
            if off[k]:
                out.append(f"{name}: quad areas sum to {float(got[k]):.9g}, the face's area is {area:.9g}")
    backwards = np.flatnonzero(in_face & shared & ~ccw_once)
    if backwards.size:
        out.append(
            f"{backwards.size} quad(s) shared by solids clockwise about the normal of every face "
            f"holding them, first quad {int(backwards[0])}"
        )
    return out


#: Each corner's next and previous one around a quad (gathers: np.roll's values, cheaper).
_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])


def _body_problems(
    q: NDArray[np.int64], n: int, bodies: Sequence[NDArray[np.int64]], shared: NDArray[np.bool_]
) -> list[str]:
    """Edges in at most two quads and consistent orientation, within each solid and among
    the quads of none; marks in ``shared`` the quads of two or more solids."""
    member = np.bincount(np.concatenate([np.asarray(c, dtype=np.int64) for c in bodies]), minlength=len(q))
    shared |= member[: len(q)] >= 2
    groups = [(f"solid_{k}", np.asarray(c, dtype=np.int64)) for k, c in enumerate(bodies)]
    groups.append(("the quads of no solid", np.flatnonzero(member[: len(q)] == 0)))
    out = []
    for name, cells in groups:  # a loop over solids
        if not cells.size:
            continue
        qc = gather(q, cells)
        _, cnt = topology.edge_table(qc, n)
        if (cnt > 2).any():
            out.append(f"{name}: {int((cnt > 2).sum())} edge(s) shared by more than two of its quads")
        elif not _orientable(qc, n, ~shared[cells]):
            out.append(
                f"{name}: its quads are not consistently oriented (an edge used twice in the same "
                "direction), even with the quads it shares with other solids turned over"
            )
    return out


def _orientable(q: NDArray[np.int64], n: int, fixed: NDArray[np.bool_]) -> bool:
    """Whether the quads (no edge on more than two) are consistently oriented once some of
    the quads not ``fixed`` are turned over: a two-colouring of the quads' adjacency,
    each quad a vertex ``+`` (as it is) and ``-`` (turned over); two quads on an edge in
    opposite directions link ``+`` to ``+`` and ``-`` to ``-``, in the same direction ``+``
    to ``-``. Consistent when no quad's ``+`` and ``-`` are joined and no two fixed
    quads must be turned relative to each other."""
    if fixed.all():
        return topology.directed_once(q, n)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(q)
    e = topology.sides(q)
    key = topology.edge_keys(e, max(n, 1))
    order = np.argsort(key, kind="stable")
    pair = np.flatnonzero(key[order][1:] == key[order][:-1])
    i, j = order[pair], order[pair + 1]
    a, b = i // 4, j // 4
    flip = (e[i, 0] == e[j, 0]).astype(np.int64) * m  # the same direction: + to -
    rows = np.concatenate([a, a + m])
    cols = np.concatenate([b + flip, b + m - flip])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * m, 2 * m))
    comp = connected_components(graph, directed=False)[1]
    if (comp[:m] == comp[m:]).any():
        return False
    return not np.intersect1d(
        topology.distinct(comp[:m][fixed]), topology.distinct(comp[m:][fixed]), assume_unique=True
    ).size


def repeated_members(
    n_points: int,
    point_sets: Mapping[str, Any],
    cell_sets: Mapping[str, Any],
    edge_sets: Mapping[str, Any],
) -> list[str]:
    """One message per point, cell or edge set that lists a member more than once.

    A solver sums over a set's list: a node listed twice doubles its load and its
    share of a total reaction. An edge is the same edge either way round.

    Examples
    --------
    >>> repeated_members(4, {"a": [0, 1, 0]}, {}, {"e": [[0, 1], [1, 0]]})
    ["point set 'a' lists 1 node(s) more than once (3 members, 2 distinct), first node 0", "edge set 'e' lists 1 edge(s) more than once (2 members, 1 distinct), first edge (nodes 0, 1)"]
    """
    out = []
    n = np.int64(max(n_points, 1))
    kinds = (("point", "node", point_sets), ("cell", "cell", cell_sets), ("edge", "edge", edge_sets))
    for kind, what, sets in kinds:
        for name, members in sets.items():  # a loop over set names
            m = np.asarray(members, dtype=np.int64)
            key = (m.min(axis=1) * n + m.max(axis=1)) if kind == "edge" and m.ndim == 2 else m.ravel()
            s = np.sort(key)
            twice = topology.distinct(s[1:][s[1:] == s[:-1]])
            if twice.size:
                first = int(twice[0])
                label = f"edge (nodes {first // n}, {first % n})" if kind == "edge" else f"{what} {first}"
                out.append(
                    f"{kind} set {name!r} lists {twice.size} {what}(s) more than once ({len(key)} members, "
                    f"{topology.distinct(s).size} distinct), first {label}"
                )
    return out


#: An odd 64-bit multiplier (the golden ratio's), for :func:`coincident_pair`'s hash.
_HASH_FACTOR = np.int64(-7046029254386353131)


def coincident_pair(p: NDArray[np.float64], eps: float) -> tuple[int, int] | None:
    """Two nodes closer than ``eps`` in every coordinate, found by hashing on the
    ``2**d`` shifted grids of cell ``2 eps`` (any such pair shares a cell in one).

    Examples
    --------
    >>> coincident_pair(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-12]]), 1e-9)
    (1, 2)
    """
    if len(p) < 2:
        return None
    h = 2.0 * eps
    ref = column_min(p)
    d = p.shape[1]
    shifts = np.array(np.meshgrid(*[[0.0, 0.5]] * d, indexing="ij")).reshape(d, -1).T
    u = (p - ref) / h
    # Each coordinate's cell index in the grid shifted by 0 and by half a cell.
    index = [[np.floor(u[:, k] + s).astype(np.int64) for s in (0.0, 0.5)] for k in range(d)]
    for shift in shifts:  # 2^d shifted grids
        # Nodes sharing a cell share its hash (a wrapping product-xor of its indices): a
        # grid with no repeated hash has no shared cell, found by one sort (a lexsort of
        # the cells, below, costs 30 x more, and almost every mesh has no such pair).
        key = index[0][int(shift[0] > 0)]
        for k in range(1, d):  # a loop over the coordinates
            key = key * _HASH_FACTOR ^ index[k][int(shift[k] > 0)]
        key = np.sort(key)
        if not (key[1:] == key[:-1]).any():
            continue
        cell = np.floor((p - ref) / h + shift).astype(np.int64)
        order = np.lexsort(cell.T[::-1])
        c = cell[order]
        same = np.flatnonzero((c[1:] == c[:-1]).all(axis=1))
        for s in same[:16]:
            a, b = int(order[s]), int(order[s + 1])
            if np.all(np.abs(p[a] - p[b]) < eps):
                return min(a, b), max(a, b)
    return None


def distance_to_boundary(x: NDArray[np.float64], rings: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Distance from each point to the nearest side of the closed ``rings`` ((k, 2) arrays,
    a repeated closing vertex allowed): a nearest-neighbour search over the sides
    (shapely's STRtree), so memory grows with points plus sides, not their product.

    Examples
    --------
    >>> square = np.array([[0.0, 0], [2, 0], [2, 2], [0, 2]])
    >>> distance_to_boundary(np.array([[1.0, 0.5], [3.0, 1.0]]), [square]).tolist()
    [0.5, 1.0]
    """
    import shapely

    a = np.concatenate([np.asarray(r, dtype=np.float64)[:, :2] for r in rings])
    b = np.concatenate([np.roll(np.asarray(r, dtype=np.float64)[:, :2], -1, axis=0) for r in rings])
    side = (a != b).any(axis=1)  # a closing vertex repeated gives a side of length 0
    lines = shapely.linestrings(np.stack([a[side], b[side]], axis=1))
    d = np.full(len(x), np.inf)
    if len(x) and len(lines):
        (i, _), dist = shapely.STRtree(lines).query_nearest(
            shapely.points(x), return_distance=True, all_matches=False
        )
        d[i] = dist
    return d


def region_euler(region: Any) -> tuple[int, str]:
    """The Euler characteristic of a region and how it is made up: one per part, less one
    per hole (a hole's open interior taken out of a closed disc lowers it by one, touching
    the boundary or not), less ``k - 1`` for each point where ``k`` parts touch.

    Examples
    --------
    >>> import shapely
    >>> region_euler(shapely.box(0, 0, 4, 4).difference(shapely.box(1, 1, 2, 2)))
    (0, '1 part(s) - 1 hole(s)')
    """
    import shapely

    parts = list(getattr(region, "geoms", [region]))
    holes = sum(len(g.interiors) for g in parts)
    shared = 0
    if len(parts) > 1:
        tree = shapely.STRtree(parts)
        i, j = tree.query(parts, predicate="touches")
        pairs = i < j
        i, j = i[pairs], j[pairs]
        if len(i):
            meet = shapely.intersection(
                shapely.boundary(np.array(parts)[i]), shapely.boundary(np.array(parts)[j])
            )
            xy, which = shapely.get_coordinates(meet, return_index=True)
            at = np.column_stack([np.r_[xy, xy] + 0.0, np.r_[i[which], j[which]]])
            at = np.unique(at, axis=0)  # each (point, part) once
            _, k = np.unique(at[:, :2], axis=0, return_counts=True)
            shared = int((k - 1).sum())
    what = f"{len(parts)} part(s) - {holes} hole(s)"
    if shared:
        what += f" - {shared} for the points where parts touch"
    return len(parts) - holes - shared, what


def coincident_sets(meshes: Sequence[Any], eps: float) -> list[int]:
    """The indices of the meshes (each with ``points`` (n, d)) holding two nodes closer
    than ``eps`` in every coordinate, all at once: each mesh's points get one more
    coordinate, ``4 eps`` apart per mesh, so no pair spans two meshes.

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> coincident_sets([M(points=np.eye(2)), M(points=np.zeros((2, 2)))], 1e-9)
    [1]
    """
    if not meshes:
        return []
    flat = np.concatenate(
        [np.c_[m.points, np.full(len(m.points), 4.0 * eps * k)] for k, m in enumerate(meshes)]
    )
    ends = np.cumsum([len(m.points) for m in meshes])
    left = np.ones(len(flat), dtype=bool)
    found: list[int] = []
    while (pair := coincident_pair(flat[left], eps)) is not None:  # a loop over meshes with such a pair
        k = int(np.searchsorted(ends, np.flatnonzero(left)[pair[0]], side="right"))
        found.append(k)
        left[ends[k] - len(meshes[k].points) : ends[k]] = False
    return sorted(found)
