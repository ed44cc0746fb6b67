"""Interval assignment across a whole CAD part: edge counts that make the mappable faces structured.

Every CAD edge gets a coarse count from the size and chord rules
(:func:`cadquad.cad.faces._initial_count`; the edge is then divided into twice that
many pieces), each on its own. A planar face is *mappable* when its boundary is one loop
with exactly four corners, vertices where the loop turns by 90 +- :data:`CORNER_DEG`
degrees, every other vertex nearly straight (turning at most :data:`STRAIGHT_DEG`):
its four logical sides are chains of CAD edges, straight or curved (a rectangle, a
strip between two arcs, a slot's wall, a box's side broken by a vertex). Such a face is
a structured grid (:func:`cadquad.schemes.pieces.submap.submap_face`) when the two
opposite sides' counts sum equal.

:func:`assign` chooses the counts of the whole part at once, as CUBIT's interval
assignment does: every edge is one integer variable ``n_e`` shared by the faces holding
it (so the faces still conform), ``n_e >= lo_e`` (its initial count), and on every
mappable face ``sum(side 0) = sum(side 2)`` and ``sum(side 1) = sum(side 3)``. Among
those, the counts of least total relative refinement ``sum n_e / lo_e`` are taken. The
part splits into independent components (edges tied by some face); a component already
balanced at its initial counts costs nothing, one tied only side-to-side by single edges
is solved by classes of tied edges (each at its largest member's count, which is then
optimal), and any other is a small integer program (HiGHS, :func:`scipy.optimize.milp`),
as :mod:`cadquad.schemes.mapped.intervals` does for polygons.

A *submapped* face (:func:`cadquad.cad.turns.face_turns`: one loop of ends, sides and
corners, an L, T, U or staircase) joins the same program with its edges grouped by
logical direction instead of sides: the i+ edges' counts sum equal the i- ones', the j+
the j- ones', and each cut from a corner covers its length
(:func:`cadquad.cad.turns.cut_needs`); :attr:`Assignment.turns` lists those left in.

With ``size``, each pair of opposite sides must also cover the face's width across over
``2 size`` (the grid's lines across are divided as those sides are): first the Hausdorff
distance between the other two sides, then, solved again up to
:data:`_PREDICTION_ROUNDS` times, the longest line across that the counts' grid makes
(:func:`_lines_across`: a side of unevenly divided edges puts its nodes at other
fractions than its opposite's, and the lines slant).

Greedy repairs keep the rest of the part as it was asked for, each leaving a face out of
the mappable set and solving its component again: when no counts satisfy the
equalities, the face an elastic program relaxes most; when the counts would divide some
edge more than :data:`MAX_REFINEMENT` times as finely as its own rules ask, the face of
the largest extra refinement ``sum (n_e - lo_e) / lo_e``; a face whose grid lines across
would be more than :data:`MAX_SLANT` times its width (a sheared grid). Each is named with
why in :attr:`Assignment.dropped` (recorded on the mesh as ``m.cad.unmapped``) and meshed
by the pieces mesher.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.cad import ogrid as _ogrid
from cadquad.cad import ogrid_mesh as _ogrid_mesh
from cadquad.cad.topology import Topology
from cadquad.cad.turns import CORNER_DEG, STRAIGHT_DEG, cut_needs, face_turns, fine_turns
from cadquad.cad.turns import all_loop_turns as _all_turns
from cadquad.cad.turns import directions as _directions
from cadquad.cad.turns import edge_uv as _edge_uv
from cadquad.cad.turns import least_count as _least
from cadquad.cad.turns import loop_turns as _turns

__all__ = [
    "Assignment",
    "assign",
    "reassign",
    "face_sides",
    "face_turns",
    "fine_turns",
    "fine_corners",
    "CORNER_DEG",
    "STRAIGHT_DEG",
    "MAX_REFINEMENT",
    "MAX_SLANT",
]

#: A face is not mapped when that would divide an edge more than this many times as
#: finely as the size and chord rules ask (a strip between arcs of radii 1 and 4 at size
#: 0.3 would divide the inner arc 2.75 times finer): the pieces mesher serves it better.
MAX_REFINEMENT = 2.0

#: A face is not mapped when a line of its grid across (joining opposite sides' nodes of the
#: same index) would be more than this many times as long as the face is wide: opposite
#: sides whose nodes do not line up shear the grid (by about 50 degrees at this ratio).
MAX_SLANT = 1.5

#: How many times a component's counts are solved again for the lines across its faces'
#: grids (:func:`_lines_across`); after that, a face whose lines are still too long is left
#: to the pieces mesher when its grid is checked.
_PREDICTION_ROUNDS = 3


@dataclass(frozen=True)
class Assignment:
    """The counts of a part's edges and its mappable faces' corners.

    Attributes
    ----------
    counts : dict of int -> int
        Every edge's coarse count, at least its initial one.
    corners : dict of int -> tuple of int
        Each face left mappable: the positions in its loop's chain of the four edges that
        start a logical side, increasing.
    dropped : dict of int -> str
        Faces that are mappable in shape but whose counts could not be matched, each
        with why (``"face_i: ..."``).
    turns : dict of int -> tuple of int
        Each face left submappable: its vertices' turns (:func:`face_turns`).
    ogrids : dict of int -> OGrid
        Each face left an O-grid (:mod:`cadquad.cad.ogrid`), with its counts.
    split : frozenset of int
        The hole edges every O-grid candidate divides at its cuts' ends, kept or not.
    """

    counts: dict[int, int]
    corners: dict[int, tuple[int, int, int, int]] = field(default_factory=dict)
    dropped: dict[int, str] = field(default_factory=dict)
    turns: dict[int, tuple[int, ...]] = field(default_factory=dict)
    ogrids: dict[int, _ogrid.OGrid] = field(default_factory=dict)
    split: frozenset[int] = frozenset()


def face_sides(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], cache: dict | None = None
) -> tuple[int, int, int, int] | None:
    """Face ``i``'s four logical sides, or ``None`` when it is not mappable.

    Parameters
    ----------
    topo : Topology
    i : int
        The face (its frame gives the plane the angles are measured in).
    chain : sequence of (edge, forward)
        Its one loop, as :func:`cadquad.cad.faces._chain` walks it.
    cache : dict, optional
        Edge points already sampled (shared between faces).

    Returns
    -------
    tuple of 4 int or None
        The positions in ``chain`` of the edges that start each side (increasing), when
        the loop turns by 90 +- :data:`CORNER_DEG` degrees at exactly four vertices and by
        at most :data:`STRAIGHT_DEG` at the others.
    """
    turn = _turns(topo, i, chain, {} if cache is None else cache)
    if turn is None:
        return None
    corner = np.abs(turn - 90.0) <= CORNER_DEG
    straight = np.abs(turn) <= STRAIGHT_DEG
    if int(corner.sum()) != 4 or not (corner | straight).all():
        return None
    c = np.flatnonzero(corner)
    return int(c[0]), int(c[1]), int(c[2]), int(c[3])


def _sides(corners: tuple[int, int, int, int], edges: list[int]) -> list[list[int]]:
    """The edges of the four sides."""
    k = len(edges)
    cuts = list(corners) + [corners[0] + k]
    return [[edges[p % k] for p in range(cuts[s], cuts[s + 1])] for s in range(4)]


def fine_corners(
    chain: Sequence[tuple[int, bool]], counts: dict[int, int], corners: Sequence[int], flip: bool
) -> NDArray[np.int64]:
    """The positions of a face's four corners among its loop's nodes (each edge divided
    into ``2 counts[j]``; ``flip``: the loop walked the other way, from the same first node,
    as :func:`cadquad.cad.faces._loop_nodes` walks it), increasing."""
    start = np.concatenate([[0], np.cumsum([2 * counts[j] for j, _ in chain])])
    pos = start[list(corners)]
    if flip:
        pos = (start[-1] - pos) % start[-1]
    return np.sort(pos)


def assign(
    topo: Topology,
    faces: Sequence[int],
    loops: dict[int, list[list[tuple[int, bool]]]],
    counts: dict[int, int],
    size: float | None = None,
) -> Assignment:
    """The edge counts of the whole part that make its mappable faces structured.

    Parameters
    ----------
    topo : Topology
    faces : sequence of int
        The faces to be meshed.
    loops : dict of int -> list of chains
        Each face's loops, as :func:`cadquad.cad.faces._chain` walks them.
    counts : dict of int -> int
        Every edge's initial coarse count (a lower bound).
    size : float, optional
        The mesh size: the grid lines across a face are divided as its sides are, so two
        opposite sides' counts also add up to at least the distance between the other
        two sides (their Hausdorff distance) over ``2 size``: a strip whose middle is
        wider than its ends gets its size met inside too.

    Returns
    -------
    Assignment
        See :class:`Assignment`; edges of no mappable face keep their counts.
    """
    cache: dict = {}
    sides: dict[int, list[list[int]]] = {}
    corners: dict[int, tuple[int, int, int, int]] = {}
    width: dict[int, tuple[float, float]] = {}  # across the lines divided by sides 0 and 1
    across: dict[int, tuple[int, int]] = {}  # the least count of sides 0 and 2, 1 and 3
    turns: dict[int, tuple[int, ...]] = {}
    cuts: dict[int, list[tuple[dict[int, float], int]]] = {}  # a submapped face's cuts' least counts
    dropped: dict[int, str] = {}
    ogrids, lo, free = _ogrids(topo, faces, loops, counts, size, cache, dropped)
    pseudo: dict[int, int] = {}  # each patch's face
    for og in ogrids.values():  # each patch one more face of four sides
        for k, (sd, need) in og.patches().items():
            sides[k], across[k], pseudo[k] = sd, need, og.face
    _all_turns(topo, [(i, loops[i][0]) for i in faces if len(loops[i]) == 1], cache)
    for i in faces:  # a loop over CAD faces
        if len(loops[i]) != 1:
            continue
        c = face_sides(topo, i, loops[i][0], cache)
        t = None if c is not None else face_turns(topo, i, loops[i][0], cache)
        if t is not None:  # submapped: the sums of its edges in opposite directions equal
            turns[i] = t
            sides[i] = _directions(t, [j for j, _ in loops[i][0]])
            if size is not None:
                cuts[i] = cut_needs(topo, i, loops[i][0], t, size, cache)
        if c is not None:
            corners[i] = c
            sides[i] = _sides(c, [j for j, _ in loops[i][0]])
            # Four straight edges, evenly divided: a line across joins two opposite sides at
            # equal fractions, so it is no longer than the longer of the other two sides (the
            # norm of an affine function is largest at an end), whose own counts cover it.
            straight = all(len(sd) == 1 and topo.edges[sd[0]].kind == "LINE" for sd in sides[i])
            if size is not None and not straight:
                width[i] = _widths(topo, i, loops[i][0], c, cache)
                across[i] = (_least(width[i][0], size), _least(width[i][1], size))
    out = dict(counts)
    todo, across0 = _components(sides), dict(across)
    while todo:  # a loop over groups of faces tied by their edges
        group, rounds = todo.pop(), 0
        while group:
            n, why = _solve({i: sides[i] for i in group}, lo, across, cuts, free)
            if not why and size is not None and rounds < _PREDICTION_ROUNDS:
                # The grid's lines across slant where opposite sides' nodes do not line up
                # (a side of unevenly divided edges): raise the faces' bounds to what these
                # counts' grids need and solve again; a face sheared too much is left out.
                why, grown = {}, False
                for i in (i for i in group if i in width):
                    line = _lines_across(topo, i, loops[i][0], corners[i], n, cache)
                    if line is None:
                        continue
                    slant = [line[s] / max(width[i][s], TOL.divisor) for s in range(2)]
                    if max(slant) > MAX_SLANT:
                        s = int(np.argmax(slant))
                        why[i] = (
                            f"its opposite sides' nodes do not line up: a grid line across would be "
                            f"{line[s]:.4g} long where the face is {width[i][s]:.4g} wide (at most {MAX_SLANT:.3g} times)"
                        )
                        continue
                    need = (_least(line[0], size), _least(line[1], size))
                    if need[0] > across[i][0] or need[1] > across[i][1]:
                        across[i] = (max(need[0], across[i][0]), max(need[1], across[i][1]))
                        grown = True
                rounds += 1
                if grown and not why:
                    continue
            if not why:  # the O-grid faces' arcs and patches on these counts
                why = _ogrid_checks(topo, ogrids, pseudo, group, n, lo, out, size)
            if not why:
                out.update(n)
                break
            if any(i in pseudo for i in why):  # an O-grid face left out: the others solved as if
                # it had never been in (their components, their bounds as they were)
                i = next(i for i in why if i in pseudo)
                f, reason = pseudo[i], why[i]
                dropped[f] = reason if reason.startswith("face_") else f"face_{f}: not an O-grid: {reason}"
                rest = [g for g in group if pseudo.get(g) != f]
                across.update({g: across0[g] for g in rest if g in across0})
                todo.extend(_components({g: sides[g] for g in rest}))
                break
            for i, reason in why.items():
                dropped[i] = f"face_{i}: not {'submapped' if i in turns else 'mapped'}: {reason}"
                group.remove(i)
    kept = {f: og.counted(out) for f, og in ogrids.items() if f not in dropped}
    for og in kept.values():
        out.update(og.edge_counts())
    return Assignment(
        {j: c for j, c in out.items() if j >= 0},
        {i: c for i, c in corners.items() if i not in dropped},
        dropped,
        {i: t for i, t in turns.items() if i not in dropped},
        kept,
        frozenset(j for og in ogrids.values() for j in og.split),
    )


def _ogrids(
    topo: Topology,
    faces: Sequence[int],
    loops: dict[int, list[list[tuple[int, bool]]]],
    counts: dict[int, int],
    size: float | None,
    cache: dict,
    dropped: dict[int, str],
) -> tuple[dict[int, _ogrid.OGrid], dict[int, int], set[int]]:
    """The O-grid candidates (:func:`cadquad.cad.ogrid.detect`; the refused ones into
    ``dropped``), the least counts with theirs, and the variables whose refinement the
    program does not bound."""
    ogrids: dict[int, _ogrid.OGrid] = {}
    lo, free = dict(counts), set()
    holders: dict[int, list[int]] = {}
    for i in faces:  # a loop over CAD faces: who holds each edge
        for j in {j for loop in loops[i] for j, _ in loop}:
            holders.setdefault(j, []).append(i)
    for i in faces if size is not None else ():
        if len(loops[i]) != 2:
            continue
        c = face_sides(topo, i, loops[i][0], cache)
        og = None if c is None else _ogrid.detect(topo, i, loops[i], c, counts, size, holders)
        if isinstance(og, str):
            dropped[i] = og
        elif og is not None:
            ogrids[i] = og
            lo.update(og.lo)
            free |= og.free
    return ogrids, lo, free


def _ogrid_checks(
    topo: Topology,
    ogrids: dict[int, _ogrid.OGrid],
    pseudo: dict[int, int],
    group: list[int],
    n: dict[int, int],
    lo: dict[int, int],
    counts: dict[int, int],
    size: float | None,
) -> dict[int, str]:
    """The first O-grid face of the group whose arcs these counts divide too finely or whose
    patches' grids are refused, by one of its patches, with why."""
    for f in sorted({pseudo[i] for i in group if i in pseudo}):  # a loop over O-grid faces
        og = ogrids[f]
        why = _ogrid.too_fine(og, n, lo)
        if not why:
            og = og.counted(n)
            why = _ogrid_mesh.check(topo, og, {**counts, **n, **og.edge_counts()}, size)  # type: ignore[arg-type]
        if why:
            return {next(i for i in group if pseudo.get(i) == f): why}
    return {}


def reassign(
    topo: Topology,
    faces: Sequence[int],
    loops: dict[int, list[list[tuple[int, bool]]]],
    counts: dict[int, int],
    changed: set[int],
    size: float | None = None,
) -> tuple[Assignment, set[int]]:
    """:func:`assign` again after some edges' counts were raised (the boundary recovery
    divides edges finer): ``counts`` is updated in place to the new assignment, and the
    edges whose counts changed since are returned with ``changed`` (their faces are to
    be meshed again)."""
    plan = assign(topo, faces, loops, counts, size)
    changed = changed | {j for j, c in plan.counts.items() if c != counts[j]}
    counts.update(plan.counts)
    return plan, changed


def _runs(corners: Sequence[int], k: int) -> list[range]:
    """The chain positions of each side's edges."""
    cuts = [*corners, corners[0] + k]
    return [range(cuts[s], cuts[s + 1]) for s in range(4)]


def _widths(
    topo: Topology, i: int, chain: Sequence[tuple[int, bool]], corners: Sequence[int], cache: dict
) -> tuple[float, float]:
    """How far apart sides 1 and 3 are, and sides 0 and 2 (their Hausdorff distance, on the
    edges' sampled points): the grid lines across, divided as sides 0 and 1 are, are at
    least this long, so the counts must cover it (a bound before any count is known)."""
    import shapely

    uv = _edge_uv(topo, i, chain, cache)
    k = len(chain)
    line = [shapely.LineString(np.concatenate([uv[p % k] for p in run])) for run in _runs(corners, k)]
    return line[1].hausdorff_distance(line[3]), line[0].hausdorff_distance(line[2])


def _lines_across(
    topo: Topology,
    i: int,
    chain: Sequence[tuple[int, bool]],
    corners: Sequence[int],
    counts: dict[int, int],
    cache: dict,
) -> tuple[float, float] | None:
    """The longest grid line across face ``i`` these counts make, between sides 1 and 3
    and between sides 0 and 2 (``None`` when its sides do not match): the lines join the
    nodes of opposite sides with the same index, which a side of several unevenly divided
    edges puts at other fractions than its opposite, so they slant."""
    uv = _edge_uv(topo, i, chain, cache)
    k = len(chain)
    side = []
    for run in _runs(corners, k):  # four sides, each a loop over its CAD edges
        nodes = []
        for p in run:
            q, c = uv[p % k], 2 * counts[chain[p % k][0]]
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])
            at = np.linspace(0.0, arc[-1], c + 1)[:-1]  # equal arc length, as the edges are divided
            nodes.append(np.stack([np.interp(at, arc, q[:, 0]), np.interp(at, arc, q[:, 1])], axis=1))
        nodes.append(uv[(run[-1]) % k][-1:])
        side.append(np.concatenate(nodes))
    if len(side[0]) != len(side[2]) or len(side[1]) != len(side[3]):
        return None
    a, b = (float(np.hypot(*(side[u] - side[v][::-1]).T).max()) for u, v in ((1, 3), (0, 2)))
    return a, b


def _components(sides: dict[int, list[list[int]]]) -> list[list[int]]:
    """The faces in groups that share no edge with another group (union-find on edges)."""
    parent: dict[int, int] = {}

    def root(j: int) -> int:
        while parent.setdefault(j, j) != j:
            parent[j] = parent[parent[j]]
            j = parent[j]
        return j

    for sd in sides.values():  # a loop over faces
        first = root(sd[0][0])
        for j in (j for side in sd for j in side):
            parent[root(j)] = first
    groups: dict[int, list[int]] = {}
    for i, sd in sides.items():
        groups.setdefault(root(sd[0][0]), []).append(i)
    return list(groups.values())


def _solve(
    sides: dict[int, list[list[int]]],
    lo_counts: dict[int, int],
    across: dict[int, tuple[int, int]],
    cuts: dict[int, list[tuple[dict[int, float], int]]] | None = None,
    free: set[int] | None = None,
) -> tuple[dict[int, int], dict[int, str]]:
    """One component's counts, or the faces to leave out and why (``cuts``: submapped
    faces' further bounds, :func:`cadquad.cad.turns.cut_needs`; ``free``: variables whose
    refinement :data:`MAX_REFINEMENT` does not bound, an O-grid's hole and cuts)."""
    edges = sorted({j for sd in sides.values() for side in sd for j in side})
    index = {j: k for k, j in enumerate(edges)}
    lo = np.array([lo_counts[j] for j in edges], dtype=np.int64)
    rows = np.zeros((2 * len(sides), len(edges)))  # side 0 - side 2, side 1 - side 3 = 0
    wide = np.zeros((2 * len(sides), len(edges)))  # side 0, side 1 >= need
    need = np.ones(2 * len(sides))
    for r, (i, sd) in enumerate(sides.items()):  # a loop over faces
        for s in range(2):
            for j in sd[s]:
                rows[2 * r + s, index[j]] += 1.0
                wide[2 * r + s, index[j]] += 1.0
            for j in sd[s + 2]:
                rows[2 * r + s, index[j]] -= 1.0
            need[2 * r + s] = across.get(i, (1, 1))[s]
    bounds = [c for i in sides for c in (cuts or {}).get(i, ())]
    if bounds:
        more = np.zeros((len(bounds), len(edges)))
        for r, (coef, _) in enumerate(bounds):  # a loop over cuts
            for j, c in coef.items():
                more[r, index[j]] = c
        wide = np.vstack([wide, more])
        need = np.concatenate([need, [float(b) for _, b in bounds]])
    if not (rows @ lo).any() and (wide @ lo >= need).all():  # balanced as they are
        return dict(zip(edges, lo.tolist(), strict=True)), {}
    if all(len(side) == 1 for sd in sides.values() for side in sd):
        # A side of one edge: its least count is a bound on that edge.
        floor = lo.copy()
        np.maximum.at(floor, np.argmax(wide, axis=1), need.astype(np.int64))
        n = _tied_classes(sides, index, floor)
    else:
        n = _milp(rows, lo, wide, need)
        if n is None:
            return {}, _conflicts(rows, lo, list(sides))
    ratio = n / lo
    if free:
        ratio[np.array([j in free for j in edges])] = 1.0
    if ratio.max() <= MAX_REFINEMENT:
        return dict(zip(edges, n.tolist(), strict=True)), {}
    extra = {i: sum(ratio[index[j]] - 1.0 for side in sd for j in side) for i, sd in sides.items()}
    worst = max(extra, key=lambda i: (extra[i], -i))
    k = max((index[j] for side in sides[worst] for j in side), key=lambda k: ratio[k])
    return {}, {
        worst: (
            f"matching its opposite sides would divide edge_{edges[k]} into {int(n[k])} coarse pieces "
            f"instead of {int(lo[k])} ({ratio[k]:.3g} times finer; at most {MAX_REFINEMENT:g})"
        )
    }


def _tied_classes(
    sides: dict[int, list[list[int]]], index: dict[int, int], lo: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Only single edges tied to single edges: each class of tied edges at its largest
    lower bound (optimal: every member must reach it, and none need more)."""
    parent = list(range(len(lo)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for sd in sides.values():  # a loop over faces
        for s in range(2):
            parent[root(index[sd[s][0]])] = root(index[sd[s + 2][0]])
    roots = np.array([root(k) for k in range(len(lo))])
    top = np.zeros(len(lo), dtype=np.int64)
    np.maximum.at(top, roots, lo)
    return top[roots]


def _milp(
    rows: NDArray[np.float64], lo: NDArray[np.int64], wide: NDArray[np.float64], need: NDArray[np.float64]
) -> NDArray[np.int64] | None:
    """Least ``sum n / lo`` with ``rows @ n = 0``, ``wide @ n >= need``, ``n >= lo``
    integer (HiGHS), or ``None`` when no counts satisfy the equalities."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    res = milp(
        c=1.0 / lo,
        constraints=[LinearConstraint(rows, 0.0, 0.0), LinearConstraint(wide, need, np.inf)],
        integrality=np.ones(len(lo)),
        bounds=Bounds(lo.astype(float), np.inf),
    )
    if res.x is None:
        return None
    n = np.round(res.x).astype(np.int64)
    if (rows @ n).any() or (wide @ n < need).any() or (n < lo).any():
        return None
    return n


def _conflicts(rows: NDArray[np.float64], lo: NDArray[np.int64], faces: list[int]) -> dict[int, str]:
    """When no counts satisfy all the equalities: the face whose equalities an elastic
    program relaxes most (each relaxed piece costs more than any refinement)."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    nr, ne = rows.shape
    # Variables: the counts, then each row's slack up and down (rows @ n + up - down = 0).
    a = np.hstack([rows, np.eye(nr), -np.eye(nr)])
    big = 1.0 + float((1.0 / lo).sum()) * 1e3
    res = milp(
        c=np.concatenate([1.0 / lo, np.full(2 * nr, big)]),
        constraints=LinearConstraint(a, 0.0, 0.0),
        integrality=np.concatenate([np.ones(ne), np.zeros(2 * nr)]),
        bounds=Bounds(np.concatenate([lo.astype(float), np.zeros(2 * nr)]), np.inf),
    )
    slack = np.zeros(nr) if res.x is None else res.x[ne : ne + nr] + res.x[ne + nr :]
    # Greedy: only the face relaxed most is left out (the others may then be solvable).
    per_face = slack.reshape(-1, 2).sum(axis=1)
    worst = faces[int(np.argmax(per_face))]
    return {
        worst: "its opposite sides' counts cannot be matched together with its neighbours' "
        f"(no edge counts satisfy all their faces: {per_face.max():.3g} pieces short)"
    }
