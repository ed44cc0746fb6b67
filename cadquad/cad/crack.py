"""Slits meshed as cracks: a face whose wire runs out along an edge and back along it.

A zero-width slit (a saw cut, a split line) is a wire that walks one edge, or a chain of
edges, twice, once each way. To an FEA user it is a crack: the face is meshed as if the
slit were open, and the nodes along it are doubled, one copy for each side, at the same
coordinates bit for bit, so the two faces of the crack share no node and no mesh edge.
A tip (where the walk turns straight back) is one node. A root, where the slit meets the
rest of the wire, is doubled too (the crack's mouth opens), unless another meshed face
uses that vertex: then it is kept one node.

How (:func:`open_loops`, :func:`snap`, :func:`unzip`): the face's loops are opened by
:data:`OPENING` of the slit's shortest piece on each side (each side moved to the left of
the walk, into the face's material; a root slid along its other edge onto the moved
side; the tip kept), meshed by the pieces mesher like any face, and every boundary node
put back exactly where it was. The face's mesh is assembled like the others (both sides
on the edge's nodes), then the nodes of the second walk along the slit are given their
own copies. The quads beside the slit are checked strictly convex after the snap like
every face's (a face that fails is left out and named).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.cad.topology import CadEdge
from cadquad.errors import DomainError
from cadquad.quadmesh import QuadMesh

__all__ = ["OPENING", "walk_order", "check_chain", "cracked", "open_loops", "snap", "unzip"]

#: Each side of a slit is moved this fraction of the slit's shortest mesh piece off it
#: while the face is meshed (then put back): small enough that the snap moves no quad
#: corner far, large against the length tolerance.
OPENING = 1e-3


def walk_order(left: list[int], twice: set[int]) -> list[int]:
    """The edges left to walk, in the order to try at a vertex: out along a slit first
    (an edge with both of its walks left: out and back returns to the same vertex), then
    the other edges, then a slit's way back (so the walk does not turn back early)."""
    n = Counter(left)
    rank = [0 if n[e] > 1 else 2 if e in twice else 1 for e in left]
    return [left[k] for k in np.argsort(rank, kind="stable")]


def check_chain(chain: list[tuple[int, bool]], edges: Sequence[CadEdge], face: int) -> None:
    """Refuse a wire's walk along edges walked twice that is not a slit cadquad meshes:
    each such edge walked once each way, not closed on itself, and no vertex where the
    slit branches (three or more of its edges' ends) or where two slits leave the wire."""
    walks: dict[int, list[bool]] = {}
    for j, fwd in chain:  # a loop over a wire's CAD edges
        walks.setdefault(j, []).append(fwd)
    for j, ways in walks.items():
        e = edges[j]
        if len(ways) > 2 or (len(ways) == 2 and ways[0] == ways[1]):
            raise DomainError(
                f"face_{face}: its wire runs along edge {j} {len(ways)} times"
                + ("" if len(ways) > 2 else " the same way")
                + ": not a slit (out and back once); cadquad meshes only such slits as cracks"
            )
        if len(ways) == 2 and e.start == e.end:
            raise DomainError(f"face_{face}: its wire runs twice along the closed edge {j}: not a slit")
    slit = [j for j, w in walks.items() if len(w) == 2]
    ends = Counter(v for j in slit for v in (edges[j].start, edges[j].end))
    other = {v for j, w in walks.items() if len(w) == 1 for v in (edges[j].start, edges[j].end)}
    for v, k in ends.items():  # a loop over the slit's vertices
        if k > 2 or (k == 2 and v in other):
            raise DomainError(
                f"face_{face}: slits meet at vertex {v} ({k} slit edges end there, "
                f"{', '.join(str(j) for j in slit if v in (edges[j].start, edges[j].end))}): "
                "cadquad meshes a slit that does not branch as a crack; split the face there"
            )


def min_counts(counts: dict[int, int], face_loops: dict[int, list[list[tuple[int, bool]]]]) -> None:
    """At least two coarse segments on each edge of a loop that is all slit (a crack inside
    a face), so that the loop opened is a polygon of four corners or more (in place)."""
    for loops in face_loops.values():  # a loop over CAD faces
        for loop in loops:
            if len(loop) > 1 and all(n == 2 for n in Counter(j for j, _ in loop).values()):
                for j, _ in loop:
                    counts[j] = max(counts[j], 2)


def cracked(loops: list[list[tuple[int, bool]]]) -> tuple[int, ...]:
    """The edges a face's chained loops walk twice (its slits), sorted."""
    return tuple(sorted(j for j, n in Counter(j for loop in loops for j, _ in loop).items() if n > 1))


def open_loops(
    uv: list[NDArray[np.float64]], owns: list[NDArray[np.int64]], slit: tuple[int, ...], face: int
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The face's loops with their slits opened: each loop as ``(coarse, mid)`` for the
    pieces mesher, from its nodes ``uv`` ((2K, 2): coarse nodes at even positions) and the
    edge ``owns[r][p]`` of the segment starting at node ``p``.

    Each side of a slit with a tip is turned rigidly about the tip, away from the other
    side, so that its root moves :data:`OPENING` of the slit's shortest piece: a rigid
    turn keeps every piece's length bit for bit but for rounding (the pieces mesher takes
    no boundary piece longer than twice the size, and many are exactly that long). A slit
    with two tips (a crack inside the face) is opened into a thin lens, one without a tip
    (a cut joining two loops) moved that distance to the left of the walk, its roots slid
    along their other edges."""
    out = []
    for pts, own in zip(uv, owns, strict=True):  # a loop over the face's loops
        on = np.isin(own, slit)
        prev_on = np.roll(on, 1)
        moved = pts.copy()
        if on.any():
            after, before = np.roll(pts, -1, axis=0), np.roll(pts, 1, axis=0)
            piece = np.linalg.norm(after - pts, axis=1)
            delta = OPENING * float(piece[on].min())
            through = after - before
            left = np.stack([-through[:, 1], through[:, 0]], axis=1)  # to the left of the walk
            norm = np.linalg.norm(left, axis=1)
            tip = on & prev_on & (norm == 0.0)  # the walk turns straight back: the tip stays
            run = _runs(on | prev_on)
            for k in np.unique(run[run >= 0]):  # a loop over the loop's slits (a few)
                nodes = _in_walk_order(np.flatnonzero(run == k), len(pts))
                tips = nodes[tip[nodes]]
                if len(tips) == 1:
                    _turn_sides(moved, pts, nodes, int(tips[0]), left, on & prev_on, delta, face)
                else:
                    inside = nodes[prev_on[nodes] & on[nodes] & ~tip[nodes]]
                    frac = np.ones(len(pts))
                    if len(tips):
                        frac[nodes] = _lens(pts, nodes, tips)
                    moved[inside] += (delta * frac[inside] / norm[inside])[:, None] * left[inside]
                    if len(tips) == 2:  # shrunk about its middle until no piece is longer than it was
                        nxt = np.roll(nodes, -1)
                        grown = np.linalg.norm(moved[nxt] - moved[nodes], axis=1) / piece[nodes]
                        mid = 0.5 * (pts[tips[0]] + pts[tips[1]])
                        moved[nodes] = mid + (moved[nodes] - mid) / max(1.0, float(grown.max()))
                ends = nodes[on[nodes] ^ prev_on[nodes]]  # its roots
                for p in ends:  # a loop over the slit's roots (two at most)
                    _root(moved, pts, int(p), bool(on[p]), len(tips) == 1, own, delta, face)
        out.append((moved[0::2], moved[1::2]))
    return out


def _runs(slit: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Which slit each node of a loop is on (its nodes one after another, round the
    loop's start too), -1 off the slits."""
    start = slit & ~np.roll(slit, 1)
    run = np.cumsum(start) - 1
    if not start.any():  # the whole loop is one slit (a crack inside the face)
        return np.where(slit, 0, -1)
    run[run < 0] = run.max()  # the slit running round the loop's start
    return np.where(slit, run, -1)


def _in_walk_order(nodes: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """A slit's node positions in walk order (a slit running round the loop's start comes
    after the loop's end)."""
    gap = np.flatnonzero(np.diff(nodes) > 1)
    return nodes if not len(gap) else np.roll(nodes, -(int(gap[0]) + 1))


def _turn_sides(
    moved: NDArray[np.float64],
    pts: NDArray[np.float64],
    nodes: NDArray[np.int64],
    tip: int,
    left: NDArray[np.float64],
    slit_inside: NDArray[np.bool_],
    delta: float,
    face: int,
) -> None:
    """Turn each side of a slit with one tip rigidly about the tip, to the left of the
    walk, by the angle that moves its farthest node ``delta``."""
    at = int(np.flatnonzero(nodes == tip)[0])
    for side in (nodes[:at], nodes[at + 1 :]):  # the walk out to the tip, and back
        if not len(side):
            continue
        r = pts[side] - pts[tip]
        phi = delta / float(np.linalg.norm(r, axis=1).max())
        perp = np.stack([-r[:, 1], r[:, 0]], axis=1)  # where a counter-clockwise turn moves them
        sign = 1.0 if float((perp * left[side]).sum()) > 0 else -1.0
        c, s = np.cos(phi), sign * np.sin(phi)
        turned = pts[tip] + np.stack([c * r[:, 0] - s * r[:, 1], s * r[:, 0] + c * r[:, 1]], axis=1)
        inside = slit_inside[side]  # a root's own walk turns there: not looked at
        if ((turned - pts[side]) * left[side]).sum(axis=1)[inside].min(initial=1.0) <= 0:
            raise DomainError(
                f"face_{face}: a slit bends by more than a right angle seen from its tip: "
                "cadquad meshes straighter slits as cracks; split the slit into its own faces"
            )
        moved[side] = turned


def _lens(pts: NDArray[np.float64], nodes: NDArray[np.int64], tips: NDArray[np.int64]) -> NDArray[np.float64]:
    """For a slit with two tips: each node's distance along the walk to the nearer tip
    over the largest such distance (the lens closes at both tips)."""
    seg = np.linalg.norm(pts[np.roll(nodes, -1)] - pts[nodes], axis=1)
    at = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    total = float(seg.sum())
    d = np.abs(at[:, None] - at[np.isin(nodes, tips)][None, :])
    d = np.minimum(d, total - d).min(axis=1)
    return d / max(float(d.max()), np.finfo(float).tiny)


def _root(
    moved: NDArray[np.float64],
    pts: NDArray[np.float64],
    p: int,
    ahead: bool,
    turned: bool,
    own: NDArray[np.int64],
    delta: float,
    face: int,
) -> None:
    """A root of a slit (where it meets another edge): a turned side moved it already
    (the other edge must then get shorter), else it slides along the other edge until
    it is ``delta`` off the slit."""
    q = p + 1 if ahead else p - 1  # its neighbour on the slit
    nxt = (p - 1 if ahead else p + 1) % len(pts)  # and on the other edge
    along = pts[q % len(pts)] - pts[p] if ahead else pts[p] - pts[q]
    other = pts[nxt] - pts[p]
    n = np.array([-along[1], along[0]]) / np.linalg.norm(along)
    t = other / np.linalg.norm(other)
    cos = float(t @ (moved[p] - pts[p]) / np.linalg.norm(moved[p] - pts[p])) if turned else float(t @ n)
    if cos < OPENING:  # the other edge runs along the slit or across the material
        edge = int(own[p - 1] if ahead else own[p])
        raise DomainError(
            f"face_{face}: a slit meets edge {edge} at an angle of "
            f"{np.degrees(np.arcsin(min(1.0, abs(cos)))):.3g} deg: too narrow to mesh as a crack"
        )
    if not turned:
        moved[p] += (delta / cos) * t


def mesh_opened(
    index: int,
    loops2d: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    nodes_uv: list[NDArray[np.float64]],
    owns: list[NDArray[np.int64]],
    slit: tuple[int, ...],
    place: tuple[NDArray[np.float64], NDArray[np.float64]],
    size: Any,
    scheme: str,
    smooth: Any,
    layers: int,
) -> tuple[Any, tuple[str, ...], float]:
    """Face ``index`` with its slits meshed by the pieces opened (:func:`open_loops`),
    every boundary node then put back (:func:`snap`): its mesh in its frame (``place``:
    the frame's axes and origin), the notes of rows cut short (with ``layers``) and the
    farthest a node was put back (a quad edge beside a slit may be up to twice that longer
    than the pieces made it)."""
    from cadquad.cad.graded import face_field
    from cadquad.domains.sizing import Field
    from cadquad.schemes.pieces.loops import mesh_loops
    from cadquad.schemes.pieces.params import DEFAULT
    from cadquad.schemes.pieces.region import mesh_with_rows
    from cadquad.schemes.pieces.values import MissingSegments

    opened = open_loops(nodes_uv, owns, slit, index)
    allc = np.concatenate([c for c, _ in opened])
    shared = len(np.unique(allc, axis=0)) < len(allc)  # loops touching at a vertex
    if isinstance(size, Field):
        size = face_field(size, place[1], place[0])
    notes: list[str] = []
    fm = None
    try:
        if layers:
            rings = [np.stack([c, m], axis=1).reshape(-1, 2) for c, m in opened]
            rows = replace(DEFAULT, rows=layers)
            fm = mesh_with_rows(opened, rings, size, scheme, smooth, shared, rows, notes)
        if fm is None:
            fm = mesh_loops(
                opened, size, smooth=smooth, merge=scheme == "pieces", improve=False, shared=shared
            )
    except MissingSegments as exc:
        seg_owner = np.concatenate([own[0::2] for own in owns])
        exc.edges = {int(j) for j in seg_owner[exc.segments]}  # type: ignore[attr-defined]
        raise
    except DomainError as exc:
        raise DomainError(f"face_{index}: with its slit opened: {exc}") from None
    back = snap(fm, loops2d)
    moved = float(np.linalg.norm(back.points[: fm.n_boundary] - fm.points[: fm.n_boundary], axis=1).max())
    return back, tuple(notes), moved


def snap(fm: Any, loops2d: list[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> Any:
    """The face's mesh (a :class:`~cadquad.schemes.pieces.values.FaceMesh`) with every
    boundary node put back where ``loops2d`` (the loops before opening) has it."""
    coarse = np.concatenate([c for c, _ in loops2d])
    if fm.coarse_node is not None:
        coarse = coarse[np.unique(fm.coarse_node, return_index=True)[1]]
    points = fm.points.copy()
    points[: fm.n_boundary] = np.concatenate([coarse, *[m for _, m in loops2d]])
    return replace(fm, points=points)


def unzip(
    out: QuadMesh,
    planar: list[int],
    results: dict[int, Any],
    disc: Any,
    loop_nodes: Callable[..., tuple[NDArray[np.int64], NDArray[np.int64]]],
) -> QuadMesh:
    """The assembled mesh ``out`` with each slit's nodes doubled: the nodes of a slit's
    second walk given copies (the quads on that side moved onto them), except its tips
    and the vertices other faces use; the sets of the edges touched rebuilt (a slit
    edge's ``edge_j`` holds both sides), the crack recorded in ``cad`` and ``info``."""
    from cadquad.cad.assemble import _edge_cells

    faces = [i for i in planar if results[i].cracks]
    if not faces:
        return out
    quads = np.array(out.quads)
    n = len(out.points)
    orig: list[NDArray[np.int64]] = []
    point_sets, edge_sets, cell_sets = dict(out.point_sets), dict(out.edge_sets), dict(out.cell_sets)
    rebuilt: dict[str, NDArray[np.int64]] = {}
    notes = []
    for i in faces:  # a loop over the cracked CAD faces
        r = results[i]
        others = [k for k in planar if k != i]
        held = {
            int(v)
            for k in others
            for loop in results[k].loops
            for j, _ in loop
            for v in disc.nodes[j][[0, -1]]
        }
        gids, owns = zip(
            *(loop_nodes(loop, disc, flip) for loop, flip in zip(r.loops, r.flips, strict=True)), strict=True
        )
        gid, own = np.concatenate(gids), np.concatenate(owns)
        # The face's local node of each loop position (coarse nodes, then midpoints).
        sizes = np.array([len(g) for g in gids])
        start = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        pos = np.arange(len(gid)) - np.repeat(start, sizes)
        loop_of = np.repeat(np.arange(len(gids)), sizes)
        cbase = np.concatenate([[0], np.cumsum(sizes // 2)[:-1]])[loop_of]
        local = np.where(pos % 2 == 0, cbase + pos // 2, 0)
        coarse_node = r.mesh.coarse_node
        if coarse_node is not None:
            local = np.where(pos % 2 == 0, coarse_node[local], 0)
            n_coarse = len(np.unique(coarse_node))
        else:
            n_coarse = int((sizes // 2).sum())
        local = np.where(pos % 2 == 1, n_coarse + cbase + pos // 2, local)
        # Positions on a slit: the segment from there, or the one to there, on a slit edge.
        prev = np.concatenate([np.roll(o, 1) for o in owns])
        on = np.isin(own, r.cracks) | np.isin(prev, r.cracks)
        at = np.flatnonzero(on)
        _, first = np.unique(gid[at], return_index=True)
        second = np.setdiff1d(at, at[first])  # the later walk past a node: its copy
        second = second[~np.isin(gid[second], list(held))]
        new = n + np.arange(len(second))
        n += len(second)
        orig.append(gid[second])
        final = gid.copy()
        final[second] = new
        lut = np.full(len(r.mesh.points), -1, dtype=np.int64)
        lut[local[second]] = new
        cells = out.cell_sets[f"face_{i}"]
        moved = lut[r.mesh.quads]
        quads[cells] = np.where(moved >= 0, moved, quads[cells])
        point_sets[f"face_{i}"] = np.unique(quads[cells])
        # Every edge the copies touch: its nodes and mesh edges from the walks along it.
        ends = np.concatenate([np.roll(final[s : s + z], -1) for s, z in zip(start, sizes, strict=True)])
        raw_ends = np.concatenate([np.roll(g, -1) for g in gids])
        changed = (final != gid) | (ends != raw_ends)
        for j in sorted({int(j) for j in own[changed]}):  # a loop over CAD edges
            walks = []
            for s, z in zip(start, sizes, strict=True):  # a loop over the face's loops
                run = s + np.flatnonzero(own[s : s + z] == j)
                # Its walks along j, each 2 count positions (two walks may follow on at a tip).
                for part in run.reshape(-1, 2 * disc.counts[j]):
                    ids = np.append(final[part], ends[part[-1]])
                    raw = np.append(gid[part], raw_ends[part[-1]])
                    # In the edge's own direction (its second node is one of its own).
                    walks.append(ids if raw[1] == disc.nodes[j][1] else ids[::-1])
            seq = walks[0]
            members = seq[:-1] if seq[0] == seq[-1] else seq
            for w in walks[1:]:
                members = np.concatenate([members, w[~np.isin(w, members)]])
            point_sets[f"edge_{j}"] = members
            edge_sets[f"edge_{j}"] = np.concatenate([np.stack([w[:-1], w[1:]], axis=1) for w in walks])
            rebuilt[f"edge_{j}"] = edge_sets[f"edge_{j}"]
        for j in r.cracks:  # a loop over the slit's edges
            e = disc.nodes[j]
            length = float(np.linalg.norm(np.diff(disc.points[disc.nodes[j]], axis=0), axis=1).sum())
            notes.append(
                f"face_{i}: edge_{j} ({length:.6g} long) meshed as a crack: "
                f"{int(np.isin(e, gid[second]).sum())} of its {len(e)} nodes doubled"
            )
    pairs = np.stack([np.concatenate(orig), np.arange(len(out.points), n)], axis=1)
    points = np.concatenate([out.points, out.points[pairs[:, 0]]])
    cell_sets.update(_edge_cells(quads, rebuilt, n))
    copy = np.full(n, -1, dtype=np.int64)
    copy[pairs[:, 0]] = pairs[:, 1]
    for name, members in point_sets.items():  # a loop over set names: solids gain the copies
        if name.startswith("solid_"):
            extra = copy[members][copy[members] >= 0]
            point_sets[name] = np.unique(np.concatenate([members, extra]))
    cad = out.cad
    curve = [j for j in disc.curve_mid]
    curve_edges = np.concatenate([np.zeros((0, 2), dtype=np.int64)] + [edge_sets[f"edge_{j}"] for j in curve])
    curve_points = np.concatenate(
        [np.zeros((0, 3))]
        + [
            np.tile(disc.curve_mid[j], (len(edge_sets[f"edge_{j}"]) // len(disc.curve_mid[j]), 1))
            for j in curve
        ]
    )
    slits = tuple(f"edge_{j}" for i in faces for j in results[i].cracks)
    cad = replace(cad, curve_edges=curve_edges, curve_points=curve_points, cracks=slits, crack_pairs=pairs)
    return replace(
        out,
        points=points,
        quads=quads,
        point_sets=point_sets,
        edge_sets=edge_sets,
        cell_sets=cell_sets,
        cad=cad,
        info=replace(out.info, cracks=(*out.info.cracks, *notes)),
    )


def shared_slits(face_loops: dict[int, list[list[tuple[int, bool]]]]) -> list[tuple[int, int, int]]:
    """``(face, edge, other face)`` for each slit edge of a face that another face's loops
    also hold: which side of the crack the other face joins is not known, so the slit
    face is left out (named)."""
    holders: dict[int, list[int]] = {}
    for i, loops in face_loops.items():  # a loop over CAD faces
        for j in {j for loop in loops for j, _ in loop}:
            holders.setdefault(j, []).append(i)
    out = []
    for i, loops in face_loops.items():  # a loop over CAD faces
        for j in cracked(loops):
            others = [k for k in holders[j] if k != i]
            if others:
                out.append((i, j, others[0]))
                break
    return out
