"""The CAD face mesher: every edge divided once, every planar face meshed in its frame, assembled.

:func:`mesh_topology` meshes a :class:`~cadquad.cad.topology.Topology` from any CAD
kernel (see :mod:`cadquad.cad` for the pipeline and the sets it writes).
"""

from __future__ import annotations

import math
import warnings
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base import progress as _progress
from cadquad._base.tolerance import TOL
from cadquad.cad import crack as _crack
from cadquad.cad import intervals as _intervals
from cadquad.cad import ogrid_mesh as _ogrid_mesh
from cadquad.cad import recovery as _recovery
from cadquad.cad.assemble import area_slack, assemble
from cadquad.cad.discretization import Discretization
from cadquad.cad.graded import GradedEdges, face_field
from cadquad.cad.topology import (
    CadEdge,
    CadFace,
    FaceNotMeshedWarning,
    NonPlanarFaceWarning,
    Topology,
)
from cadquad.domains.sizing import Field, cad_size_field
from cadquad.errors import (
    DegenerateDomainError,
    DomainError,
    InvalidMeshError,
    MeshTooLargeError,
    ParameterError,
)
from cadquad.kernels.geometry import edge_lengths, signed_area
from cadquad.kernels.rows import gather, row_sum
from cadquad.kernels.topology import distinct
from cadquad.quadmesh import QuadMesh

RECOVERY_ATTEMPTS = _recovery.RECOVERY_ATTEMPTS
_Overlong = _recovery.Overlong
_reason = _recovery.reason

#: Largest turn of a curved edge over one coarse segment (two mesh edges), degrees.
MAX_TURN_DEG = 30.0

#: Default chord tolerance, as a fraction of ``size``.
DEFAULT_CHORD = 1.0 / 50.0


def _face_problems(
    topo: Topology, faces: Sequence[int], results: dict[int, _FaceResult], chord: float
) -> dict[int, str]:
    """What :meth:`QuadMesh.validate` would reject in each face's mesh, in its own plane
    (nodes apart, quads strictly convex and counter-clockwise, areas adding up to the face's), by
    face (the faces with none left out): checked per face so that one bad face is left
    out, not the part. All faces' quads at once (a face's own numpy calls cost more than
    the arithmetic on its quads), each face's coordinates relative to its first node as
    :func:`~cadquad.kernels.geometry.quad_areas` takes them, so the same bits."""
    from cadquad.kernels.geometry import corner_quad_areas
    from cadquad.kernels.validity import coincident_sets, not_strictly_convex

    if not faces:
        return {}
    meshes = [results[i].mesh for i in faces]
    sizes = np.array([len(m.quads) for m in meshes], dtype=np.int64)
    rel = np.concatenate([gather(m.points, m.quads) - m.points[0] for m in meshes]).reshape(-1, 4, 2)
    bad = not_strictly_convex(rel)  # as validate() takes corners: no fold, no collinear corner
    n_bad = np.bincount(np.repeat(np.arange(len(faces)), sizes)[bad], minlength=len(faces))
    area_of = corner_quad_areas(rel)  # quad_areas of each face's points and quads
    start = np.concatenate([[0], np.cumsum(sizes)])
    eps, plain = TOL.length * topo.diagonal, [k for k, i in enumerate(faces) if not results[i].cracks]
    close = [faces[plain[j]] for j in coincident_sets([meshes[k] for k in plain], eps)]  # (slits: doubled)
    out = dict.fromkeys(close, f"nodes closer than {eps:.3g}, one node to validate() (an edge that short?)")
    for k, i in enumerate(faces):  # a loop over CAD faces
        if i in out:
            continue
        if n_bad[k]:
            out[i] = f"{int(n_bad[k])} of its {int(sizes[k])} quads are not strictly convex"
            continue
        area, got = topo.faces[i].area, float(area_of[start[k] : start[k + 1]].sum())
        if abs(got - area) > area_slack(topo, i, chord) + TOL.area_check * area:
            out[i] = f"its quads' areas sum to {got:.9g}, the face's area is {area:.9g}"
    return out


def _check_scheme(scheme: str) -> None:
    from cadquad.schemes import GENERAL_SCHEMES

    if scheme not in GENERAL_SCHEMES:
        raise ParameterError(
            f"scheme {scheme!r} is for convex polygons; CAD faces take one of: {', '.join(GENERAL_SCHEMES)}"
        )


def mesh_topology(
    topo: Topology,
    *,
    size: Any = None,
    scheme: str = "pieces",
    smooth: bool | str = True,
    strict: bool = False,
    tolerance: float | None = None,
    faces: Sequence[int] | None = None,
    layers: int = 0,
) -> QuadMesh:
    """Mesh the planar faces of a :class:`Topology`; conforming across shared edges.

    Parameters
    ----------
    topo : Topology
        The shape, from :func:`topology` or another CAD kernel's adapter.
    size : float or graded size, optional
        No quad edge longer than this (default: a twentieth of the bounding box's
        diagonal). Must be positive and no larger than the shape. A graded size (a
        callable on ``(N, 3)`` points, :class:`~cadquad.domains.sizing.Refine`, a list):
        see :mod:`cadquad.cad.graded`.
    scheme : {"pieces", "triangles"}
        See :func:`cadquad.mesh`.
    smooth : bool or str
        Smooth each pieces face's interior nodes. Structured faces are not smoothed, but for
        an O-grid face, whose nodes are smoothed by the condition number as part of its grid.
    strict : bool
        Refuse non-planar faces instead of skipping them with a warning.
    tolerance : float, optional
        Chord tolerance: the largest distance from a curved edge to the mesh's
        boundary edges along it (default ``size / 50``).
    faces : sequence of int, optional
        Mesh only these faces (indices into ``topo.faces``; default all). Their
        shared edges are still divided once.
    layers : int
        Rows of quads along every loop of each face meshed by the pieces (as for
        regions, ``docs/graded.md``); structured faces need none. Rows cut short are
        ``layers-cut`` notes in ``info.fallbacks``, naming the face.
    """
    from cadquad.schemes.pieces.improve import improve_faces

    _check_scheme(scheme)
    if not topo.faces:
        raise DomainError("the shape has no faces to mesh")
    chosen = list(range(len(topo.faces))) if faces is None else sorted({int(i) for i in faces})
    bad = [i for i in chosen if not 0 <= i < len(topo.faces)]
    if bad:
        raise ParameterError(
            f"no face {bad[0]}: the shape has {len(topo.faces)} faces (0 to {len(topo.faces) - 1})"
        )
    if not chosen:
        raise ParameterError("no faces chosen to mesh")
    scale = topo.diagonal or 1.0
    extent = float(np.max(topo.bbox))
    size = cad_size_field(scale / 20.0 if size is None else size)
    graded = isinstance(size, Field)  # then each edge is divided by the size along it (cadquad.cad.graded)
    if not graded and size > scale:
        bx, by, bz = (float(v) for v in topo.bbox)
        raise ParameterError(
            f"size={size:.6g} is larger than the shape itself (bounding box {bx:.6g} x "
            f"{by:.6g} x {bz:.6g}, diagonal {scale:.6g})"
        )
    chord = (1.0 if graded else size * DEFAULT_CHORD) if tolerance is None else float(tolerance)
    if not math.isfinite(chord) or chord <= 0:
        raise ParameterError(f"tolerance must be a positive finite number, got {tolerance!r}")

    planar = [i for i in chosen if topo.faces[i].planar]
    skipped = [f"face_{i} ({topo.faces[i].kind})" for i in chosen if not topo.faces[i].planar]
    if not planar:
        raise DomainError(f"the shape has no planar face: {', '.join(skipped)}")
    if skipped:
        msg = f"{len(skipped)} non-planar face(s) not meshed: {', '.join(skipped)}"
        if strict:
            raise DomainError(msg + " (strict=True)")
        warnings.warn(msg, NonPlanarFaceWarning, stacklevel=3)
    tiny = TOL.length * max(scale, extent) * 1e3
    for i in planar:
        a = topo.faces[i].area
        if a <= tiny * tiny:
            raise DegenerateDomainError(
                f"face_{i} is smaller than the tolerance: area {a:.3g} (tolerance {tiny:.3g} squared)"
            )

    # The loops of every planar face: (edge index, forward?) in traversal order. A face
    # whose wires do not close cannot be meshed; the others still are.
    why: dict[int, str] = {}  # the faces that could not be meshed, and why
    face_loops: dict[int, list[list[tuple[int, bool]]]] = {}
    for i in planar:  # a loop over CAD faces
        try:
            face_loops[i] = [_chain(loop, topo.edges, i) for loop in topo.faces[i].loops]
        except DomainError as exc:
            why[i] = _reason(i, exc)
    for i, j, k in _crack.shared_slits(face_loops):
        why[i] = (
            f"face_{i}: its slit along edge {j} also bounds face_{k}: cadquad meshes a slit as a crack "
            "only where no other face holds it; split the faces or mesh them apart"
        )
    meshable = [i for i in planar if i not in why]
    used = sorted({j for i in meshable for loop in face_loops[i] for j, _ in loop})
    divide = GradedEdges(topo, used, size, _initial_count, tolerance) if graded else None
    per_area = divide.quads(topo, meshable, face_loops) if divide else 0.0
    if divide:  # refused on the integral's counts before the edges are refined: a size far too
        # small would otherwise take minutes placing the nodes of edges never meshed
        _check_memory(topo, meshable, used, divide.counts, per_area, "the size field")
        divide.refine()
    counts = divide.counts if divide else {j: _initial_count(topo.edges[j], size, chord) for j in used}
    chord = divide.chord if divide else chord
    # A graded size is followed by the pieces: no interval assignment, no structured faces.
    plan = (
        _intervals.assign(topo, meshable, face_loops, counts, size)
        if scheme == "pieces" and not divide
        else None
    )
    counts = plan.counts if plan else counts  # raised where the mappable faces' sides must match
    _crack.min_counts(counts, {i: face_loops[i] for i in meshable})  # a crack inside a face: 2 or more
    if divide:
        _check_memory(topo, meshable, used, counts, per_area, "the size field")
    else:
        area = sum(topo.faces[i].area for i in meshable)
        _check_memory(topo, meshable, used, counts, area / size**2, f"size={size:.6g}")
    holders: dict[int, list[int]] = {}  # the faces holding each edge
    for i in meshable:
        for j in {j for loop in face_loops[i] for j, _ in loop}:
            holders.setdefault(j, []).append(i)
    samples: dict[tuple[int, int], NDArray[np.float64]] = {}  # an edge's nodes, by edge and count
    memo: dict = {}  # faces repeated exactly (a package's leads): their pieces made once

    def discretize(counts: dict[int, int], plan: Any) -> Discretization:
        if plan:  # the O-grid holes' edges divided at their cuts' ends
            _ogrid_mesh.fill(topo, plan.ogrids, plan.split, samples)
        return Discretization(topo, counts, samples, divide)

    face_meshes, disc, plan = _recovery.mesh_faces(
        meshable,
        counts,
        plan,
        holders,
        why,
        size,
        lambda i, d, p: _mesh_face(topo.faces[i], i, face_loops[i], d, size, scheme, smooth, p, layers, memo),
        discretize,
        lambda c, changed, on: _intervals.reassign(
            topo, meshable if on is None else on, face_loops, c, changed, size
        ),
    )
    # The worst quads of every face raised in one pass, then each face lifted to 3-D.
    _progress.report("raising the worst quads", 0, 1)
    done_faces = [i for i in meshable if i in face_meshes]
    caps = divide.caps([face_meshes[i] for i in done_faces]) if divide else size
    raised = improve_faces([face_meshes[i].mesh for i in done_faces], caps)
    for i, pts in zip(done_faces, raised, strict=True):
        if pts is not face_meshes[i].mesh.points:  # a face with a band: its nodes moved
            face_meshes[i] = replace(face_meshes[i], mesh=replace(face_meshes[i].mesh, points=pts))
    # The part assembled and checked once (validate(): every face's convexity, area, nodes).
    # Only if that fails is each face checked in its own plane (_face_problems), the bad ones
    # left out, the rest assembled again: a seventh of a call at 250k quads, rarely needed.
    checked = False

    def leave_out_bad_faces() -> bool:
        """Check each face in its own plane; leave out the bad ones (why: the check's words)."""
        nonlocal checked
        checked = True
        bad_faces = _face_problems(topo, [i for i in done_faces if i in face_meshes], face_meshes, chord)
        for i, bad in bad_faces.items():
            why[i] = f"face_{i}: {bad}"  # never half a face: the whole face is left out
            del face_meshes[i]
        return bool(bad_faces)

    def refuse() -> None:
        """Raise if no face is left, or with ``strict`` any face is out (all faces' reasons)."""
        if strict or len(why) == len(planar):
            if not checked:
                leave_out_bad_faces()
            failed = tuple(why[i] for i in sorted(why))
            raise DomainError(
                f"{len(failed)} of {len(planar)} planar face(s) could not be meshed"
                + (" (strict=True)" if strict and len(why) < len(planar) else "")
                + ": "
                + "; ".join(failed)
            )

    if why:
        refuse()
    out, problems = _assembled(topo, planar, face_meshes, disc, samples, divide, skipped, why, chord, scheme)
    if problems and leave_out_bad_faces():
        refuse()
        out, problems = _assembled(
            topo, planar, face_meshes, disc, samples, divide, skipped, why, chord, scheme
        )
    if why:
        failed = tuple(why[i] for i in sorted(why))
        warnings.warn(
            f"{len(failed)} of {len(planar)} planar face(s) not meshed (the others are): "
            + "; ".join(failed),
            FaceNotMeshedWarning,
            stacklevel=3,
        )
    planar = [i for i in planar if i in face_meshes]
    # Each quad's sides directly: no global edge table needed.
    longest = float(edge_lengths(gather(out.points, out.quads)).max())
    # A vertex may sit its tolerance away from its edges' curves: an edge ending there may
    # be that much longer than the curve's equal pieces.
    slack = 2.0 * max(topo.faces[i].tolerance for i in planar)
    # A slit's nodes were put back after meshing it open: an edge beside it that much longer.
    slack += 2.0 * max(face_meshes[i].snapped for i in planar)
    if divide:
        divide.check(out.points, out.edges, slack)
    elif longest > size * (1 + TOL.size) + slack:
        raise MeshTooLargeError(f"could not meet size={size!r}: the longest edge is {longest:.6g}")
    if problems:  # never hand out a mesh that validate() rejects: say which faces failed
        raise InvalidMeshError(
            f"cadquad could not mesh every face validly {'with the size field' if graded else f'at size={size:g}'} "
            "(please report the part); " + "; ".join(problems)
        )
    return out


def _assembled(
    topo: Topology,
    planar: list[int],
    face_meshes: dict[int, _FaceResult],
    disc: Discretization,
    samples: dict,
    divide: GradedEdges | None,
    skipped: list[str],
    why: dict[int, str],
    chord: float,
    scheme: str,
) -> tuple[QuadMesh, list[str]]:
    """The meshed faces of ``planar`` assembled on ``disc`` (the edges of left-out faces only
    dropped), slits unzipped, and what :meth:`QuadMesh.validate` rejects in it."""
    planar = [i for i in planar if i in face_meshes]
    kept = {j for i in planar for loop in face_meshes[i].loops for j, _ in loop}
    if len(kept) < len(disc.counts):  # edges of left-out faces only: not in the mesh
        disc = Discretization(topo, {j: c for j, c in disc.counts.items() if j in kept}, samples, divide)
    failed = tuple(why[i] for i in sorted(why))
    out = assemble(topo, planar, face_meshes, disc, skipped, failed, chord, scheme)
    out = _crack.unzip(out, planar, face_meshes, disc, _loop_nodes)  # slits' nodes doubled
    return out, out._problems()


def _check_memory(
    topo: Topology, planar: list[int], used: list[int], counts: dict[int, int], per_area: float, what: str
) -> None:
    """Refuse a size that would not fit in memory before any face is meshed: the quads
    of the faces (about 1.5 per ``size^2`` of area, ``per_area`` the integral of ``1 / size^2``,
    2 per ``size`` of boundary, as the general mesher makes them) at the measured peak bytes per quad."""
    from cadquad._base import memory as _memory

    area = sum(topo.faces[i].area for i in planar)
    boundary = 2.0 * sum(2 * counts[j] for j in used)  # mesh edges on CAD edges, each seen by two faces
    quads = 1.5 * per_area + 2.0 * boundary + 16 * len(planar)
    if not math.isfinite(quads):
        quads = float("inf")
    _memory.check(
        int(min(quads, 1e30) * _memory.GENERAL_BYTES_PER_QUAD),
        f"{what} on {len(planar)} planar face(s) of total area {area:.6g} would give about "
        f"{quads:,.0f} quads, which",
        hint="Use a larger size.",
    )


def _chain(loop: Sequence[int], edges: Sequence[CadEdge], face: int) -> list[tuple[int, bool]]:
    """A wire's edges in traversal order, each with whether the walk runs along its
    own direction: walked by shared vertices, so any CAD kernel's edge order will do.
    (A loop over a wire's CAD edges, not over mesh nodes.)"""
    twice = {j for j, n in Counter(loop).items() if n > 1}  # a slit: meshed as a crack (cadquad.cad.crack)
    left = list(loop)
    j = left.pop(0)
    # Walk on into the next edge listed, if it touches only one end of the first: a
    # kernel that lists a wire's edges in order is then followed in its direction.
    nxt = {edges[left[0]].start, edges[left[0]].end} if left else set()
    fwd = not (edges[j].start in nxt and edges[j].end not in nxt)
    out = [(j, fwd)]
    at, home = (edges[j].end, edges[j].start) if fwd else (edges[j].start, edges[j].end)
    while left:
        for k, e in enumerate(_crack.walk_order(left, twice) if twice else left):
            if edges[e].start == at or edges[e].end == at:
                k = left.index(e) if twice else k
                fwd = edges[e].start == at
                out.append((e, fwd))
                at = edges[e].end if fwd else edges[e].start
                left.pop(k)
                break
        else:
            raise DomainError(f"face_{face}: a wire is not closed: no edge continues from vertex {at}")
    if at != home:
        raise DomainError(f"face_{face}: a wire is not closed: it ends at vertex {at}, not {home}")
    if twice:
        _crack.check_chain(out, edges, face)
    return out


def _initial_count(edge: CadEdge, size: float, chord: float) -> int:
    """Coarse segments of an edge: at most ``2 size`` long; on a curve, turning at
    most :data:`MAX_TURN_DEG` each and with final pieces within the chord tolerance."""
    length = edge.length
    m = max(1, math.ceil(length / (2.0 * size) - TOL.count))
    if edge.kind == "LINE":
        return m
    if edge.kind == "CIRCLE":
        r = edge.radius
        turn = length / r
    else:  # measure the turn on a fine sampling
        d = np.diff(edge.sample(128), axis=0)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), TOL.divisor)
        turn = float(np.arccos(np.clip((d[1:] * d[:-1]).sum(axis=1), -1, 1)).sum())
        r = length / max(turn, TOL.divisor)
    m = max(m, math.ceil(turn / math.radians(MAX_TURN_DEG) - TOL.count))
    if chord < r:
        # A final piece turning phi has sagitta r (1 - cos(phi / 2)) <= chord. A straight
        # curve stored as a B-spline has r so large that phi rounds to 0: no limit then.
        phi = 2.0 * math.acos(1.0 - chord / r)
        if phi > 0.0:
            m = max(m, math.ceil(turn / (2.0 * phi) - TOL.count))
    if edge.start == edge.end:
        m = max(m, 3)  # a closed edge is at least a triangle of coarse segments
    return m


@dataclass(frozen=True)
class _FaceResult:
    mesh: Any  # the face's cadquad.schemes.pieces.values.FaceMesh, in its 2-D frame
    frame: NDArray[np.float64]  # (3, 2): the frame's x and y axes
    loops: list[list[tuple[int, bool]]]  # the face's loops, as _chain gives them
    flips: tuple[bool, ...]  # each loop walked against its chain's direction?
    normal: NDArray[np.float64]
    origin: NDArray[np.float64]
    scheme: str = (
        "pieces"  # how the face was meshed: the scheme asked for, "grid", "mapped", "submapped", "ogrid"
    )
    unmapped: str = ""  # a mappable face meshed by pieces: why
    rows: tuple[str, ...] = ()  # with layers: the rows cut short or left out, and why
    cracks: tuple[int, ...] = ()  # the slit edges meshed as cracks (cadquad.cad.crack)
    snapped: float = 0.0  # the farthest a boundary node was put back after meshing the slits open

    def ids(self, disc: Discretization) -> NDArray[np.int64]:
        """The global id of each local boundary node, in ``disc``'s numbering (the face's
        edges divided as when it was meshed; other edges may have changed since)."""
        coarse, mid = [], []
        for loop, flip in zip(self.loops, self.flips, strict=True):
            gid, _ = _loop_nodes(loop, disc, flip)
            coarse.append(gid[0::2])
            mid.append(gid[1::2])
        c = np.concatenate(coarse)
        if self.mesh.coarse_node is not None:  # touching loops: each shared node once
            c = c[np.unique(self.mesh.coarse_node, return_index=True)[1]]
        return np.concatenate([c, *mid])

    @property
    def points(self) -> NDArray[np.float64]:
        """(n_inner, 3): the face's own new nodes, lifted to 3-D."""
        # frame.T contiguous: BLAS's same product, the same bits, at half the cost (250k quads).
        return self.origin + self.mesh.points[self.mesh.n_boundary :] @ np.ascontiguousarray(self.frame.T)


def _loop_nodes(
    loop: list[tuple[int, bool]], disc: Discretization, flip: bool
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """A loop's nodes (each edge's but its last) and the edge of the segment starting at
    each; ``flip``: reversed, still starting at the same vertex (segment p then runs the
    other way along what was segment K - 1 - p)."""
    gid = np.concatenate([disc.nodes[j][:-1] if fwd else disc.nodes[j][:0:-1] for j, fwd in loop])
    edges = [j for j, _ in loop]
    own = np.repeat(np.array(edges, dtype=np.int64), [2 * disc.counts[j] for j in edges])
    return _flipped(gid, own) if flip else (gid, own)


def _flipped(gid: NDArray[np.int64], own: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """:func:`_loop_nodes`' nodes and edges reversed, from the same first node."""
    return np.roll(gid[::-1], 1), own[::-1]


def _mesh_face(
    face: CadFace,
    index: int,
    loops: list[list[tuple[int, bool]]],
    disc: Discretization,
    size: float | Field,
    scheme: str,
    smooth: Any,
    plan: _intervals.Assignment | None = None,
    layers: int = 0,
    memo: dict | None = None,
) -> _FaceResult:
    from cadquad.schemes.pieces.grid import grid_face
    from cadquad.schemes.pieces.params import DEFAULT
    from cadquad.schemes.pieces.region import mesh_with_rows
    from cadquad.schemes.pieces.reuse import mesh_loops_once, once
    from cadquad.schemes.pieces.submap import submap_face
    from cadquad.schemes.pieces.submapped import submapped_face
    from cadquad.schemes.pieces.values import MissingSegments

    o, z, x = face.origin, face.normal, face.x_dir
    # z x x written out: np.cross's set-up costs more than the arithmetic for one pair of
    # 3-vectors (the same products and differences, so the same bits).
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
    frame = np.stack([x, y], axis=1)
    loops2d, seg_edge, flips, coarse, nodes_uv, owns = [], [], [], [], [], []
    for r, loop in enumerate(loops):
        gid, own = _loop_nodes(loop, disc, False)
        uv = (disc.points[gid] - o) @ frame
        flip = (signed_area(uv) < 0) == (r == 0)  # outer loop counter-clockwise, holes clockwise
        if flip:  # the same nodes reversed: not gathered again
            gid, own = _flipped(gid, own)
            uv = (disc.points[gid] - o) @ frame
        # Every edge has an even number of pieces and the loop starts at an edge's first
        # node, so the coarse nodes are the even positions.
        loops2d.append((uv[0::2], uv[1::2]))
        seg_edge.append(own[0::2])
        flips.append(flip)
        coarse.append(gid[0::2])
        nodes_uv.append(uv)
        owns.append(own)
    slit = _crack.cracked(loops)
    if slit:  # meshed opened, then put back (cadquad.cad.crack)
        fm, notes, moved = _crack.mesh_opened(
            index, loops2d, nodes_uv, owns, slit, (frame, o), size, scheme, smooth, layers
        )
        return _FaceResult(fm, frame, loops, tuple(flips), z, o, scheme, "", notes, slit, moved)
    # Loops touching at a vertex (tangent holes, a hole touching the outline) give that
    # vertex in both: one node, meshed as such.
    c, unmapped = np.concatenate(coarse), ""
    shared = len(distinct(c)) < len(c)  # distinct: np.unique's values by a sort, faster
    if shared:  # the same vertex: the same coordinates, exactly (as mesh_loops asks)
        _, first, inv = np.unique(c, return_index=True, return_inverse=True)
        uv = np.concatenate([u for u, _ in loops2d])[first][inv]
        cuts = np.cumsum([len(g) for g in coarse])[:-1]
        loops2d = [(u, m) for u, (_, m) in zip(np.split(uv, cuts), loops2d, strict=True)]
    elif plan and len(loops) == 2 and (index in plan.ogrids or index in plan.dropped):
        unmapped = plan.dropped.get(index, "")
        if index in plan.ogrids:  # its four patches' grids; else the pieces, named with why
            fm, why = _ogrid_mesh.mesh_face(plan.ogrids[index], loops2d, size)
            if fm is not None:
                return _FaceResult(fm, frame, loops, tuple(flips), z, o, "ogrid")
            unmapped = f"face_{index}: not an O-grid: {why}"
    elif scheme == "pieces" and len(loops) == 1 and not isinstance(size, Field):  # graded: pieces only
        # A rectangle-like face with matched sides: its grid at once, not a few ms of pieces.
        fm = None if any(j in disc.curve_mid for j, _ in loops[0]) else once(memo, grid_face, *loops2d[0])
        if fm is not None:
            return _FaceResult(fm, frame, loops, tuple(flips), z, o, "grid")
        unmapped = plan.dropped.get(index, "") if plan else ""
        if plan and index in plan.corners:  # four logical sides: its transfinite grid
            at = _intervals.fine_corners(loops[0], disc.counts, plan.corners[index], flips[0])
            fm, why = submap_face(*loops2d[0], at, size)
            if fm is not None:
                return _FaceResult(fm, frame, loops, tuple(flips), z, o, "mapped")
            unmapped = f"face_{index}: not mapped: {why}"
        elif plan and index in plan.turns:  # ends, sides and corners: its submapped grid
            fm, why = submapped_face(
                *loops2d[0], *_intervals.fine_turns(loops[0], disc.counts, plan.turns[index], flips[0]), size
            )
            if fm is not None:
                return _FaceResult(fm, frame, loops, tuple(flips), z, o, "submapped")
            unmapped = f"face_{index}: not submapped: {why}"
    if isinstance(size, Field):  # the field in the face's frame
        size = face_field(size, o, frame)
    notes: list[str] = []
    if layers:  # rows along the loops, the pieces inside; or, noted, the pieces alone
        rings = [np.stack([c, m], axis=1).reshape(-1, 2) for c, m in loops2d]
        rows = replace(DEFAULT, rows=layers)
        fm = mesh_with_rows(loops2d, rings, size, scheme, smooth, shared, rows, notes)
        if fm is not None:
            return _FaceResult(fm, frame, loops, tuple(flips), z, o, scheme, unmapped, tuple(notes))
    try:
        fm = mesh_loops_once(
            memo, loops2d, size, smooth=smooth, merge=scheme == "pieces", improve=False, shared=shared
        )
    except MissingSegments as exc:
        seg_owner = np.concatenate(seg_edge)
        exc.edges = {int(j) for j in seg_owner[exc.segments]}  # type: ignore[attr-defined]
        raise
    except DomainError as exc:  # mesh_loops checks the loops: say which face
        raise DomainError(f"face_{index}: {exc}") from None
    if not isinstance(size, Field):
        _check_face_size(fm, size, face.tolerance, np.concatenate([c for c, _ in loops2d]), seg_edge)
    return _FaceResult(fm, frame, loops, tuple(flips), z, o, scheme, unmapped, tuple(notes))


def _check_face_size(
    fm: Any, size: float, tolerance: float, coarse: NDArray[np.float64], seg_edge: list[NDArray[np.int64]]
) -> None:
    """Raise :class:`_Overlong` naming the CAD edges within two sizes of every quad edge of
    the face's pieces longer than ``size`` (the part-wide check's rule and slack), all of
    the face's edges if none is that near."""
    p = gather(fm.points, fm.quads)
    d = np.roll(p, -1, axis=1) - p
    length = np.sqrt(row_sum(d**2))
    over = length > size * (1 + TOL.size) + 2.0 * tolerance
    if not over.any():
        return
    mid = (p + 0.5 * d)[over]  # the long edges' midpoints, few
    owner = np.concatenate(seg_edge)  # coarse node k starts a segment of that CAD edge
    near = (((coarse[None, :, :] - mid[:, None, :]) ** 2).sum(axis=-1) <= (2.0 * size) ** 2).any(axis=0)
    edges = {int(j) for j in owner[near]} or {int(j) for j in owner}
    raise _Overlong(edges, float(length.max()))
