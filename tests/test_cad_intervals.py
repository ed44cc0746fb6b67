"""Interval assignment across a CAD part: mappable faces become structured grids.

:mod:`cadquad.cad.intervals` finds the faces of four logical sides (chains of edges,
straight or curved) and raises edge counts so that every such face's opposite sides sum
equal; :func:`cadquad.schemes.pieces.submap.submap_face` then meshes it as its
transfinite grid. Checked here: the corners found, the constraints and lower bounds of
the counts, the grids themselves (every interior node of valence 4, valid, conforming with
the neighbours, the size met), and the faces left to the pieces mesher being named with
why in ``m.cad.unmapped``.
"""

from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad.cad import faces as cad_faces
from cadquad.cad import intervals
from cadquad.cad.topology import CadEdge, CadFace, Topology
from cadquad.kernels.geometry import corner_cross
from cadquad.schemes.pieces.submap import submap_face

CORPUS = Path(__file__).parent / "data" / "corpus"


# --------------------------------------------------------------------------- helpers


def flat_topology(points, faces):
    """A kernel-neutral topology of straight-edged faces in the plane z = 0: ``faces`` as
    lists of vertex indices, counter-clockwise; an edge per consecutive pair, shared by
    the faces that walk it."""
    v = np.array([(x, y, 0.0) for x, y in points])
    edges, index, loops = [], {}, []
    for f in faces:
        loop = []
        for a, b in zip(f, f[1:] + f[:1], strict=True):
            key = (min(a, b), max(a, b))
            if key not in index:
                p, q = v[key[0]], v[key[1]]
                sample = lambda k, p=p, q=q: p + np.linspace(0.0, 1.0, k + 1)[:, None] * (q - p)  # noqa: E731
                index[key] = len(edges)
                edges.append(CadEdge("LINE", float(np.linalg.norm(q - p)), key[0], key[1], sample))
            loop.append(index[key])
        loops.append(tuple(loop))
    out = []
    for f, loop in zip(faces, loops, strict=True):
        xy = np.array([points[k] for k in f])
        area = 0.5 * float((xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1]).sum())
        out.append(CadFace("PLANE", area, (loop,), origin=np.zeros(3)))
    bbox = v.max(axis=0) - v.min(axis=0)
    return Topology(tuple(out), tuple(edges), v, bbox)


def chains(topo):
    return {i: [cad_faces._chain(loop, topo.edges, i) for loop in f.loops] for i, f in enumerate(topo.faces)}


def initial(topo, size):
    return {
        j: cad_faces._initial_count(e, size, size * cad_faces.DEFAULT_CHORD) for j, e in enumerate(topo.edges)
    }


def face_quads(m, name):
    return m.quads[m.cell_sets[name]]


def check_structured(m, name):
    """The face's quads are a structured grid: every node not on the face's boundary
    is in exactly four of them."""
    q = face_quads(m, name)
    side = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    sides, count = np.unique(side, axis=0, return_counts=True)
    boundary = np.unique(sides[count == 1])
    valence = np.bincount(q.ravel(), minlength=len(m.points))
    inner = np.setdiff1d(np.unique(q), boundary)
    assert len(inner) > 0
    assert (valence[inner] == 4).all(), np.unique(valence[inner])


def check_sides_match(m, topo, name):
    """The mesh edges along each logical side of a mapped face: opposite sides equal."""
    i = int(name.split("_")[1])
    chain = cad_faces._chain(topo.faces[i].loops[0], topo.edges, i)
    c = intervals.face_sides(topo, i, chain)
    assert c is not None
    k = len(chain)
    n = [
        sum(len(m.edge_sets[f"edge_{chain[p % k][0]}"]) for p in range(c[s], (c + (c[0] + k,))[s + 1]))
        for s in range(4)
    ]
    assert n[0] == n[2] and n[1] == n[3], n


def longest_edge(m):
    xyz = m.points[m.quads]
    return float(np.linalg.norm(np.roll(xyz, -1, axis=1) - xyz, axis=-1).max())


# --------------------------------------------------------------------------- the corners


@pytest.mark.parametrize(
    "points, corners",
    [
        ([(0, 0), (4, 0), (4, 2), (0, 2)], (0, 1, 2, 3)),
        # A vertex in the middle of the bottom and one on the top: sides of two edges.
        ([(0, 0), (2, 0), (4, 0), (4, 2), (1, 2), (0, 2)], (0, 2, 3, 5)),
        # Corners 50 degrees off square are still corners (the window is 90 +- 40).
        ([(0, 0), (4, 0), (5.5, 1.8), (1.5, 1.8)], (0, 1, 2, 3)),
        # A vertex turning 20 degrees is on a side.
        ([(0, 0), (2, 0), (4, 0.728), (4, 2), (0, 2)], (0, 2, 3, 4)),
    ],
)
def test_face_sides_found(points, corners):
    topo = flat_topology(points, [list(range(len(points)))])
    assert intervals.face_sides(topo, 0, chains(topo)[0][0]) == corners


@pytest.mark.parametrize(
    "points, why",
    [
        ([(0, 0), (4, 0), (2, 3)], "a triangle"),
        ([(0, 0), (4, 0), (4, 1), (2, 1), (2, 2), (0, 2)], "an L: six corners, one reflex"),
        ([(0, 0), (4, 0), (4, 1.5), (3.5, 2), (0, 2)], "a chamfered corner: two 45-degree turns"),
        ([(0, 0), (4, 0), (6, 2), (0, 2)], "a corner of 45 degrees"),
    ],
)
def test_face_sides_refused(points, why):
    topo = flat_topology(points, [list(range(len(points)))])
    assert intervals.face_sides(topo, 0, chains(topo)[0][0]) is None, why


def test_face_sides_clockwise_loop():
    # The same rectangle walked clockwise: the same four corners, none reflex.
    topo = flat_topology([(0, 0), (0, 2), (4, 2), (4, 0)], [[0, 1, 2, 3]])
    assert intervals.face_sides(topo, 0, chains(topo)[0][0]) == (0, 1, 2, 3)


# --------------------------------------------------------------------------- the assignment

# Two rectangles side by side under a third whose bottom side is their two tops:
#
#   5 ------------------ 4
#   |         C          |
#   0 -------- 1 ------- 2 ... (the tops of A and B: 2.2 and 2.6 long, C's top 4.8)
#   |    A     |    B    |
#   6 -------- 7 ------- 3
STACK = [(0, 0.9), (2.2, 0.9), (4.8, 0.9), (4.8, 0), (4.8, 1.8), (0, 1.8), (0, 0), (2.2, 0)]
STACK_FACES = [[6, 7, 1, 0], [7, 3, 2, 1], [0, 1, 2, 4, 5]]


def test_assignment_matches_a_chain_side():
    topo = flat_topology(STACK, STACK_FACES)
    lo = initial(topo, 0.5)  # coarse pieces of at most 1: A's and B's tops 3 each, C's top 5
    plan = intervals.assign(topo, [0, 1, 2], chains(topo), lo, 0.5)
    assert set(plan.corners) == {0, 1, 2} and not plan.dropped
    top = {j for j, e in enumerate(topo.edges) if {e.start, e.end} == {4, 5}}.pop()
    assert lo[top] == 5 and plan.counts[top] == 6  # raised to the chain's 3 + 3
    assert all(plan.counts[j] >= c for j, c in lo.items())
    for i, c in plan.corners.items():  # every face's opposite sides sum equal
        chain = [j for j, _ in chains(topo)[i][0]]
        k = len(chain)
        cuts = [*c, c[0] + k]
        s = [sum(plan.counts[chain[p % k]] for p in range(cuts[r], cuts[r + 1])) for r in range(4)]
        assert s[0] == s[2] and s[1] == s[3], (i, s)
    assert sum(plan.counts.values()) == sum(lo.values()) + 1  # the least refinement: one piece


def test_chain_side_meshed_mapped_and_conforming():
    topo = flat_topology(STACK, STACK_FACES)
    m = cad_faces.mesh_topology(topo, size=0.5)
    m.validate()
    schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    # C's bottom nodes sit at other fractions than its top's (3 + 3 pieces over 2.2 and
    # 2.6 against 6 equal ones over 4.8): the grid's fast path refuses it, the map takes it.
    assert schemes["face_2"] == "mapped" and schemes["face_0"] == schemes["face_1"] == "grid"
    for f in m.cad.faces:
        check_structured(m, f)
        check_sides_match(m, topo, f)
    assert longest_edge(m) <= 0.5 * (1 + 1e-9)
    assert m.cad.unmapped == ()


def test_slanted_grid_lines_get_their_count():
    # The same stack 1.0 high: C's ends are 1.0 long, one coarse piece (two of exactly
    # 0.5) at size 0.5, but its grid's lines across slant (its bottom's nodes are not
    # under its top's: 0.2 off at the junction), 1.02 long: the assignment predicts that
    # from the counts and gives C's ends two coarse pieces, so C is still mapped.
    pts = [(x, {0.9: 1.0, 1.8: 2.0}.get(y, y)) for x, y in STACK]
    topo = flat_topology(pts, STACK_FACES)
    m = cad_faces.mesh_topology(topo, size=0.5)
    m.validate()
    assert m.cad.face_schemes == ("grid", "grid", "mapped") and m.cad.unmapped == ()
    ends = [j for j, e in enumerate(topo.edges) if {e.start, e.end} in ({2, 4}, {0, 5})]
    assert [len(m.edge_sets[f"edge_{j}"]) for j in ends] == [4, 4]
    check_structured(m, "face_2")
    assert longest_edge(m) <= 0.5 * (1 + 1e-9)


def test_misaligned_sides_fall_to_pieces_recorded():
    # C 0.3 high over A (0.2 wide) and B (4.6): C's bottom's third node is at x = 0.2, its
    # top's at 0.8 (its top's 12 pieces even), so a grid line across would run 0.67 for
    # C's 0.3: a sheared grid. C is left to the pieces mesher, named, and its top keeps
    # its own count (5, not the 6 that matching would take).
    pts = [(0, 0.9), (0.2, 0.9), (4.8, 0.9), (4.8, 0), (4.8, 1.2), (0, 1.2), (0, 0), (0.2, 0)]
    topo = flat_topology(pts, STACK_FACES)
    m = cad_faces.mesh_topology(topo, size=0.5)
    m.validate()
    assert m.cad.face_schemes == ("grid", "grid", "pieces")
    assert len(m.cad.unmapped) == 1 and m.cad.unmapped[0].startswith("face_2: not mapped: ")
    assert "do not line up" in m.cad.unmapped[0] and "0.3 wide" in m.cad.unmapped[0]
    top = next(j for j, e in enumerate(topo.edges) if {e.start, e.end} == {4, 5})
    assert len(m.edge_sets[f"edge_{top}"]) == 10
    assert longest_edge(m) <= 0.5 * (1 + 1e-9)


def test_conflicting_faces_are_dropped():
    # Face 0: e0 = e1 + e2; face 1: e1 = e0 + e3. Together e2 + e3 = 0: no counts do,
    # so the elastic program leaves one face out and the other is solved.
    sides = {0: [[0], [4], [1, 2], [5]], 1: [[1], [6], [0, 3], [7]]}
    lo = dict.fromkeys(range(8), 1)
    n, why = intervals._solve(sides, lo, {})
    assert not n and len(why) == 1 and "cannot be matched" in next(iter(why.values()))
    rest = {i: s for i, s in sides.items() if i not in why}
    n, why = intervals._solve(rest, lo, {})
    assert not why
    ((i, sd),) = rest.items()
    assert sum(n[j] for j in sd[0]) == sum(n[j] for j in sd[2])


def test_balanced_part_keeps_its_counts():
    # Every box face is balanced at its initial counts: nothing is raised.
    bd = pytest.importorskip("build123d")
    from cadquad.cad.occ_topology import topology

    topo = topology(bd.Box(7, 2.5, 0.6))
    lo = initial(topo, 0.7)
    plan = intervals.assign(topo, range(6), chains(topo), lo, 0.7)
    assert plan.counts == lo and len(plan.corners) == 6


# --------------------------------------------------------------------------- real parts


def annulus_sector(r_in, r_out, bd):
    with bd.BuildPart() as p:
        with bd.BuildSketch():
            bd.Circle(r_out)
            bd.Circle(r_in, mode=bd.Mode.SUBTRACT)
            bd.Rectangle(2 * r_out, 2 * r_out, align=(bd.Align.MIN, bd.Align.MIN), mode=bd.Mode.INTERSECT)
        bd.extrude(amount=1.0)
    return p.part


def test_strip_between_arcs_is_mapped():
    bd = pytest.importorskip("build123d")
    with pytest.warns(cadquad.cad.NonPlanarFaceWarning):
        m = cadquad.mesh(annulus_sector(3.0, 5.0, bd), size=0.3)
    m.validate()
    schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    arcs = [f for f, s in schemes.items() if s == "mapped"]
    assert len(arcs) == 2  # the top and bottom strips; the radial ends are grids
    assert sorted(schemes.values()) == ["grid", "grid", "mapped", "mapped"]
    for f in m.cad.faces:
        check_structured(m, f)
    assert longest_edge(m) <= 0.3 * (1 + 1e-9)
    # Conforming with the grids of the ends: the radial edges carry the same nodes.
    assert m.cad.unmapped == ()
    assert cadquad.quality(m).scaled_jacobian.min() > 0.9


def test_strip_too_uneven_falls_to_pieces_recorded():
    # Radii 1 and 4 at size 0.3: matching the arcs would divide the inner one 11 / 4 times
    # as finely as its own rules ask (more than MAX_REFINEMENT): left to the pieces.
    bd = pytest.importorskip("build123d")
    with pytest.warns(cadquad.cad.NonPlanarFaceWarning):
        m = cadquad.mesh(annulus_sector(1.0, 4.0, bd), size=0.3)
    m.validate()
    schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    assert sorted(schemes.values()) == ["grid", "grid", "pieces", "pieces"]
    assert len(m.cad.unmapped) == 2
    for why in m.cad.unmapped:
        name = why.split(":")[0]
        assert schemes[name] == "pieces" and "times finer" in why, why


def test_slotted_plate_walls_and_box_with_filleted_top():
    bd = pytest.importorskip("build123d")
    with bd.BuildPart() as p:
        bd.Box(20, 10, 2)
        with bd.BuildSketch(bd.Plane.XY.offset(1)):
            bd.SlotCenterToCenter(8, 3)
        bd.extrude(amount=-2, mode=bd.Mode.SUBTRACT)
    box = bd.Box(10, 6, 3)
    filleted = bd.fillet(box.edges().group_by(bd.Axis.Z)[-1], 1.0)
    for part, size in ((p.part, 0.6), (filleted, 0.45)):
        with pytest.warns(cadquad.cad.NonPlanarFaceWarning):
            m = cadquad.mesh(part, size=size)
        m.validate()
        schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
        for f, s in schemes.items():
            if s in ("grid", "mapped"):
                check_structured(m, f)
        assert longest_edge(m) <= size * (1 + 1e-9)
        # Every one-loop face is structured; only the plate's faces with the slot are not.
        loops = {f"face_{i}": len(face.loops) for i, face in enumerate(cad_topology(part).faces)}
        assert all(s in ("grid", "mapped") for f, s in schemes.items() if loops[f] == 1)
        assert sum(s == "pieces" for s in schemes.values()) == (2 if part is p.part else 0)


def cad_topology(part):
    from cadquad.cad.occ_topology import topology

    return topology(part)


def test_chamfered_flats_meet_the_size_inside():
    # The flange's two milled flats: four logical sides, the top one a line between two
    # hyperbolas (the chamfer's cone cut), 1.5 higher in the middle than at the ends.
    # Divided only as the 10.5-long ends ask (2 pieces of 5.25), the grid lines across
    # the middle would be 6.3 long at size 5.57: the assignment counts the middle's width.
    path = CORPUS / "flange_chamfered.step"
    topo = cad_topology(cadquad.cad.occ.load_shape(str(path)))
    size = float(f"{topo.diagonal / 25:.3g}")
    with pytest.warns(cadquad.cad.NonPlanarFaceWarning):
        m = cadquad.mesh(path, size=size)
    m.validate()
    schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    assert schemes["face_7"] == schemes["face_10"] == "mapped"
    for f in ("face_7", "face_10"):
        check_structured(m, f)
        check_sides_match(m, topo, f)
    assert longest_edge(m) <= size * (1 + 1e-9)


# --------------------------------------------------------------------------- the grid itself


def rect_loop(nb, nt, nr, nl, w=2.0, h=1.0):
    """A w x h rectangle's nodes: nb (bottom), nr, nt, nl pieces, the bottom's split
    unevenly (the first piece half the rest)."""
    sb = np.concatenate([[0.0], np.cumsum(np.r_[0.5, np.ones(nb - 1)])])
    sb /= sb[-1]
    bottom = np.c_[w * sb[:-1], np.zeros(nb)]
    right = np.c_[np.full(nr, w), h * np.arange(nr) / nr]
    top = np.c_[w * (1 - np.arange(nt) / nt), np.full(nt, h)]
    left = np.c_[np.zeros(nl), h * (1 - np.arange(nl) / nl)]
    fine = np.concatenate([bottom, right, top, left])
    corners = np.cumsum([0, nb, nr, nt])
    return fine, corners


def test_submap_grid_is_valid_and_keeps_the_boundary():
    fine, corners = rect_loop(6, 6, 4, 4)
    fm, why = submap_face(fine[0::2], fine[1::2], corners, 1.0)
    assert why == ""
    n = len(fine)
    np.testing.assert_array_equal(fm.points[: n // 2], fine[0::2])
    np.testing.assert_array_equal(fm.points[n // 2 : n], fine[1::2])
    xy = fm.points[fm.quads]
    assert (corner_cross(xy - xy[:, :1]) > 0).all()
    assert len(fm.quads) == 6 * 4
    assert np.isclose(cadquad.kernels.geometry.quad_areas(fm.points, fm.quads).sum(), 2.0, rtol=1e-12)
    # The interior nodes lie between the bottom's and the top's spacing.
    assert 0 < fm.points[n:, 0].min() and fm.points[n:, 0].max() < 2.0


def test_submap_refusals_name_the_numbers():
    fine, corners = rect_loop(6, 4, 4, 4)  # bottom 6, top 4: unequal
    fm, why = submap_face(fine[0::2], fine[1::2], corners, 1.0)
    assert fm is None and "6 and 4" in why
    fine, corners = rect_loop(4, 4, 2, 2, w=8.0, h=1.0)
    fm, why = submap_face(fine[0::2], fine[1::2], corners, 1.0)  # pieces of 2 along: too long
    assert fm is None and "longer than size=1" in why
    # A top side pushed down through the bottom: the grid folds over.
    fine, corners = rect_loop(4, 4, 2, 2)
    fine[[7, 8, 9]] = [[1.5, -0.5], [1.0, -0.5], [0.5, -0.5]]
    fm, why = submap_face(fine[0::2], fine[1::2], corners, 10.0)
    assert fm is None and "not strictly convex" in why


def test_recovered_edges_keep_their_faces_mapped():
    # pocketed_block at diagonal / 25: the pieces mesher of the pockets' floors divides
    # some floor edges finer to recover them; the walls holding those edges get their
    # counts matched again (14 walls fell to the pieces mesher when they were not).
    path = CORPUS / "pocketed_block.step"
    topo = cad_topology(cadquad.cad.occ.load_shape(str(path)))
    size = float(f"{topo.diagonal / 25:.3g}")
    m = cadquad.mesh(path, size=size)
    m.validate()
    assert m.cad.unmapped == ()
    plan = intervals.assign(topo, range(len(topo.faces)), chains(topo), initial(topo, size), size)
    schemes = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    assert all(schemes[f"face_{i}"] in ("grid", "mapped") for i in plan.corners)
    for i in plan.corners:
        check_sides_match(m, topo, f"face_{i}")
