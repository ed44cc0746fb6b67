"""Slits meshed as cracks (issue 15): a wire running out along an edge and back along it.

The corpus' ``slit_face`` (40 x 40 mm, a 22 mm slit from (0, 20) to (22, 20), a hole) is
read by OpenCascade; the other shapes are kernel-neutral topologies built here (as the
FreeCAD plugin builds them), so that the walk order, a crack inside a face, a curved
slit, a slit another face holds and the refusals are each tried on their own.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import meshio
import numpy as np
import pytest

import cadquad
from cadquad.cad import CadEdge, CadFace, FaceNotMeshedWarning, Topology, mesh_topology
from cadquad.errors import DomainError, InvalidMeshError
from cadquad.kernels.geometry import corner_cross

SLIT = Path(__file__).resolve().parent / "data" / "corpus" / "slit_face.brep"
ROOT, TIP = np.array([0.0, 20.0, 0.0]), np.array([22.0, 20.0, 0.0])


def at(m: cadquad.QuadMesh, xyz) -> np.ndarray:
    """The nodes exactly at ``xyz``."""
    return np.flatnonzero((m.points == np.asarray(xyz, dtype=float)).all(axis=1))


def closed_up(m: cadquad.QuadMesh) -> np.ndarray:
    """The quads with every crack copy put back on its node: the mesh as if the slit
    were not cut."""
    back = np.arange(len(m.points))
    back[m.cad.crack_pairs[:, 1]] = m.cad.crack_pairs[:, 0]
    return back[m.quads]


def side_counts(q: np.ndarray) -> dict[tuple[int, int], int]:
    s = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    keys, counts = np.unique(s, axis=0, return_counts=True)
    return {tuple(int(v) for v in k): int(c) for k, c in zip(keys, counts, strict=True)}


def check_crack(m: cadquad.QuadMesh, edge: str, tips: int, roots: int) -> None:
    """The crack's invariants on mesh ``m`` of a face with slit ``edge``."""
    m.validate()
    assert edge in m.cad.cracks and m.info.cracks
    pairs = m.cad.crack_pairs
    assert len(pairs) and (pairs[:, 0] != pairs[:, 1]).all()
    assert np.array_equal(m.points[pairs[:, 0]], m.points[pairs[:, 1]])  # bit for bit
    # Both sides in the edge's sets: nodes, mesh edges (each a boundary edge, on one quad).
    nodes = m.point_sets[edge]
    pieces = len(m.edge_sets[edge]) // 2
    assert len(nodes) == 2 * (pieces + 1) - tips  # a tip is one node
    assert np.isin(pairs[:, 0], nodes).all() and np.isin(pairs[:, 1], nodes).all()
    counts = side_counts(m.quads)
    slit_sides = [tuple(sorted(int(v) for v in e)) for e in m.edge_sets[edge]]
    assert len(set(slit_sides)) == 2 * pieces
    assert all(counts[s] == 1 for s in slit_sides)
    assert len(m.cell_sets[edge]) == 2 * pieces  # the quads on both sides
    # Closed up, the slit's sides are shared by two quads (conforming there too) and
    # no boundary side is left along the slit: the crack is the only cut.
    closed = side_counts(closed_up(m))
    assert all(c in (1, 2) for c in closed.values())
    back = np.arange(len(m.points))
    back[pairs[:, 1]] = pairs[:, 0]
    assert all(closed[tuple(sorted(int(v) for v in back[e]))] == 2 for e in m.edge_sets[edge])
    # Every copied node has its partner, and no other two nodes coincide.
    key = {tuple(p) for p in m.points[pairs[:, 0]].tolist()}
    same = np.unique(m.points, axis=0, return_counts=True)
    doubled = same[0][same[1] > 1]
    assert {tuple(p) for p in doubled.tolist()} == key and (same[1] <= 2).all()
    assert len(pairs) == len(np.unique(np.asarray(nodes)[~np.isin(nodes, pairs[:, 1])])) - tips
    assert roots >= 0


def strictly_convex_in_xy(m: cadquad.QuadMesh) -> bool:
    xy = m.points[m.quads][..., :2]
    return bool((corner_cross(xy - xy[:, :1]) > 0).all())


@pytest.mark.parametrize("size", [3.3, 2.26, 1.0, 0.5])
def test_slit_face_is_meshed_as_a_crack(size):
    # Before: refused, "its wire runs along edge 4 twice ... cadquad does not mesh cracks".
    m = cadquad.mesh(SLIT, size=size)
    check_crack(m, "edge_4", tips=1, roots=1)
    assert m.cad.faces == ("face_0",) and m.cad.failed == ()
    assert strictly_convex_in_xy(m)  # the quads beside the slit too, after the snap
    assert len(at(m, TIP)) == 1  # the crack's tip: one node
    assert len(at(m, ROOT)) == 2  # its mouth, on the free left side: opens
    assert abs(m.area - 40 * 40 + np.pi * 16) < 2e-3 * 1600
    # Put back after meshing open, a node beside the slit may have moved up to the
    # opening (1e-3 of the slit's pieces, no longer than the size) farther off.
    longest = np.linalg.norm(np.diff(m.points[m.quads[:, [0, 1, 2, 3, 0]]], axis=1), axis=-1).max()
    assert longest <= size * (1 + 2e-3)
    # The left side's two edges end on different copies of the root: the mouth is open.
    left = [set(m.point_sets[e].tolist()) for e in ("edge_3", "edge_5")]
    assert len(left[0] & left[1]) == 0
    assert set(at(m, ROOT).tolist()) <= left[0] | left[1]


def test_validate_accepts_only_the_declared_crack_pairs():
    m = cadquad.mesh(SLIT, size=2.26)
    assert m.validate() is m
    # Without the declaration, the crack's nodes are coincident nodes (as before).
    bare = replace(m, cad=replace(m.cad, crack_pairs=np.zeros((0, 2), dtype=np.int64)))
    with pytest.raises(InvalidMeshError, match="coincide"):
        bare.validate()
    # A pair that does not coincide is refused, naming it.
    a, b = (int(v) for v in m.cad.crack_pairs[0])
    other = int(np.setdiff1d(np.arange(len(m.points)), m.cad.crack_pairs.ravel())[-1])
    wrong = replace(m, cad=replace(m.cad, crack_pairs=np.array([[a, other], *m.cad.crack_pairs[1:]])))
    with pytest.raises(InvalidMeshError, match="crack node pair"):
        wrong.validate()
    # A node moved onto another one elsewhere is still refused, crack or not.
    pts = np.array(m.points)
    free = int(np.setdiff1d(np.unique(m.quads), m.cad.crack_pairs.ravel())[0])
    pts[free] = pts[a]
    with pytest.raises(InvalidMeshError, match="coincide"):
        replace(m, points=pts).validate()
    del b


def test_renumbered_and_second_order_keep_the_crack():
    m = cadquad.mesh(SLIT, size=2.26)
    r = m.renumbered()
    check_crack(r, "edge_4", tips=1, roots=1)
    q8 = m.second_order("quad8")
    q8.validate()
    # Each side's mid-edge nodes are its own: the crack stays open in the quad8 mesh.
    mids = q8.elements[:, 4:]
    xy = q8.points[mids.ravel()]
    on_slit = (xy[:, 1] == 20.0) & (xy[:, 0] > 0) & (xy[:, 0] < 22)
    ids, n = np.unique(mids.ravel()[on_slit], return_counts=True)
    assert len(ids) == 2 * (len(m.edge_sets["edge_4"]) // 2)
    assert len(np.unique(q8.points[ids], axis=0)) == len(ids) // 2


@pytest.mark.parametrize("ext", ["inp", "msh", "vtu"])
def test_the_crack_survives_a_write_and_read(tmp_path, ext):
    # The coincident, distinct nodes are written and read back as they are (meshio's
    # reader, whatever numbering the file has): as many nodes, the crack's pairs
    # coincident but distinct, the slit's sides boundary edges, each on one quad.
    m = cadquad.mesh(SLIT, size=2.26)
    f = tmp_path / f"slit.{ext}"
    m.write(f)
    mm = meshio.read(f)
    quads = mm.get_cells_type("quad")
    pts = mm.points[:, :3]
    assert len(pts) == len(m.points) and len(quads) == len(m.quads)
    assert np.array_equal(pts[quads], m.points[m.quads])  # every quad where it was
    coords, counts = np.unique(pts, axis=0, return_counts=True)
    assert counts.max() == 2 and (counts == 2).sum() == len(m.cad.crack_pairs)
    sides = side_counts(quads)
    assert sum(c == 1 for c in sides.values()) == len(m.boundary_edges)
    # cadquad's own readers keep the numbering: the slit edge's set holds both sides.
    if ext != "vtu":
        back = cadquad.read(f)
        assert np.array_equal(back.quads, m.quads)
        want = {tuple(sorted(e)) for e in m.edge_sets["edge_4"].tolist()}
        assert {tuple(sorted(e)) for e in back.edge_sets["edge_4"].tolist()} == want
        assert len(want) == len(m.edge_sets["edge_4"])  # the two sides' pieces, none shared


@pytest.fixture(scope="module")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail("CalculiX's solver 'ccx' is not on PATH (apt-get install -y calculix-ccx)")
    return exe


def test_calculix_opens_the_crack_under_tension(ccx, tmp_path):
    """slit_face as a plane-stress plate, 1 mm thick: its bottom side held in y (and one
    corner in x), its top side pulled by 100 MPa. The slit is across the load: ccx must
    see it open (the side above moves up more than the side below), widest at the mouth
    and closing to nothing at the tip, which is one node."""
    m = cadquad.mesh(SLIT, size=2.26)
    m.write(tmp_path / "mesh.inp", element="CPS4")
    bottom, top = "edge_0", "edge_2"
    corner = int(at(m, (0.0, 0.0, 0.0))[0])
    (tmp_path / "job.inp").write_text(
        "*INCLUDE, INPUT=mesh.inp\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n"
        "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n1.\n"
        f"*BOUNDARY\nN_{bottom}, 2, 2, 0.\n{corner + 1}, 1, 1, 0.\n*STEP\n*STATIC\n"
        f"*DLOAD\nS_{top}, P, -100.\n*NODE PRINT, NSET=NALL\nU\n*END STEP\n"
    )
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run([ccx, "-i", "job"], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and "*ERROR" not in r.stdout, r.stdout[-3000:] + r.stderr
    dat = (tmp_path / "job.dat").read_text()
    found = re.search(r"^ displacements \(.*\n\n((?:[ \t]+-?\d.*\n?)+)", dat, re.M)
    assert found, dat[:2000]
    table = np.loadtxt(io.StringIO(found[1]), ndmin=2)
    u = np.full((len(m.points), 3), np.nan)
    u[table[:, 0].astype(np.int64) - 1] = table[:, 1:4]
    pairs = m.cad.crack_pairs
    x = m.points[pairs[:, 0], 0]
    # Which of each pair is above the slit: the one in the quads above it.
    above = np.zeros(len(m.points), dtype=bool)
    cy = m.points[m.quads][:, :, 1].mean(axis=1)
    above[m.quads[cy > 20.0].ravel()] = True
    hi = np.where(above[pairs[:, 0]], pairs[:, 0], pairs[:, 1])
    lo = np.where(above[pairs[:, 0]], pairs[:, 1], pairs[:, 0])
    assert not np.isin(hi, lo).any()
    opening = u[hi, 1] - u[lo, 1]
    pulled = float(np.nanmean(u[m.point_sets[top], 1]))
    assert pulled > 0
    assert (opening > 0).all(), opening  # open all along, the sides never pass each other
    order = np.argsort(x)
    assert np.all(np.diff(opening[order]) < 0), opening[order]  # widest at the mouth
    assert opening[order][0] > 0.2 * pulled  # a crack more than half across: wide open
    # A slit meshed closed (its nodes shared, as Gmsh or a merge of coincident nodes
    # would give) cannot open at all: the copies are what lets it.
    tip = at(m, TIP)
    assert len(tip) == 1 and np.isfinite(u[tip[0]]).all()


# -- kernel-neutral shapes -------------------------------------------------------------


def line(v: np.ndarray, a: int, b: int) -> CadEdge:
    pa, pb = v[a], v[b]
    return CadEdge(
        "LINE",
        float(np.linalg.norm(pb - pa)),
        a,
        b,
        lambda k, pa=pa, pb=pb: pa + np.linspace(0.0, 1.0, k + 1)[:, None] * (pb - pa),
    )


def arc(v: np.ndarray, a: int, b: int, centre, radius: float, t0: float, t1: float) -> CadEdge:
    c = np.asarray(centre, dtype=float)

    def sample(k: int) -> np.ndarray:
        t = np.linspace(t0, t1, k + 1)
        return c + radius * np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])

    return CadEdge("CIRCLE", radius * abs(t1 - t0), a, b, sample, radius)


def flat(
    area: float, loops, normal=(0.0, 0.0, 1.0), x_dir=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)
) -> CadFace:
    return CadFace("PLANE", area, loops, np.array(origin), np.array(normal), np.array(x_dir))


def shape(faces, edges, v) -> Topology:
    return Topology(tuple(faces), tuple(edges), v, np.ptp(v, axis=0))


# A 10 x 10 square with a slit from the middle of its left side, (0, 5), to (6, 5).
SQ = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [0, 5, 0], [6, 5, 0]], dtype=float)
SQ_EDGES = [line(SQ, 0, 1), line(SQ, 1, 2), line(SQ, 2, 3), line(SQ, 3, 4), line(SQ, 4, 5), line(SQ, 4, 0)]


@pytest.mark.parametrize(
    "loop",
    [
        (0, 1, 2, 3, 4, 4, 5),
        (4, 4, 5, 0, 1, 2, 3),
        (4, 0, 5, 1, 4, 3, 2),
        (5, 4, 3, 2, 1, 0, 4),
        (4, 3, 2, 1, 0, 5, 4),
    ],
)
def test_any_listing_of_the_wire_is_walked(loop):
    # Whatever order a kernel lists the wire's edges in (the slit first, its two walks
    # apart, reversed), the walk goes out along the slit and back.
    m = mesh_topology(shape([flat(100.0, (loop,))], SQ_EDGES, SQ), size=1.0)
    check_crack(m, "edge_4", tips=1, roots=1)
    assert len(at(m, (6.0, 5.0, 0.0))) == 1 and len(at(m, (0.0, 5.0, 0.0))) == 2


@pytest.mark.parametrize("size", [2.0, 1.0, 0.8, 0.5])
def test_a_crack_inside_a_face_has_two_tips(size):
    # A wire that is one edge walked out and back, inside the square: a thin lens while
    # meshed, both ends one node each. At 2.0 the 4 mm crack is one coarse piece a side
    # (given two: one would open into no polygon); at 1.0 and 0.5 its pieces are exactly
    # twice the size, which the lens must not lengthen (else the mesher divides the face
    # ever finer: 412 and 1,764 quads were seen, 3 to 4 times the plain square's).
    v = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [3, 5, 0], [7, 5, 0]], dtype=float)
    edges = [line(v, 0, 1), line(v, 1, 2), line(v, 2, 3), line(v, 3, 0), line(v, 4, 5)]
    m = mesh_topology(shape([flat(100.0, ((0, 1, 2, 3), (4, 4)))], edges, v), size=size)
    check_crack(m, "edge_4", tips=2, roots=0)
    assert len(at(m, (3.0, 5.0, 0.0))) == 1 and len(at(m, (7.0, 5.0, 0.0))) == 1
    assert strictly_convex_in_xy(m)
    plain = mesh_topology(shape([flat(100.0, ((0, 1, 2, 3),))], edges[:4], v[:4]), size=size)
    assert len(m.quads) < 2.5 * len(plain.quads)


def test_a_curved_slit_and_its_second_order_nodes():
    # A 60-degree arc of radius 5 from (0, 5): both sides' mid-edge nodes on the arc.
    v = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [0, 5, 0], [0, 0, 0]], dtype=float)
    v[5] = (5 * np.cos(np.radians(-30)), 10 + 5 * np.sin(np.radians(-30)), 0)
    edges = [*SQ_EDGES[:4], arc(v, 4, 5, (0, 10, 0), 5.0, -np.pi / 2, -np.pi / 6), SQ_EDGES[5]]
    m = mesh_topology(shape([flat(100.0, ((0, 1, 2, 3, 4, 4, 5),))], edges, v), size=0.7)
    check_crack(m, "edge_4", tips=1, roots=1)
    q8 = m.second_order("quad8")
    q8.validate()
    e = m.edge_sets["edge_4"]
    assert len(m.cad.curve_edges) >= len(e)  # both sides' pieces have their curve midpoints
    mids = q8.points[len(m.points) :]
    on_arc = np.abs(np.linalg.norm(mids - [0, 10, 0], axis=1) - 5.0) < 1e-9
    assert on_arc.sum() == len(e)  # one mid-edge node per side per piece, none merged


def test_a_mid_node_that_would_fold_one_side_of_a_crack_leaves_both_on_the_chord():
    # The curved slit again, with the curve point of a piece on the slit (both sides')
    # pushed 200 times its sagitta to either side: each time it folds the quad on the side
    # it goes into, so second_order leaves that side's node on the chord; its twin across
    # the crack (same place, the other side's quad, not folded) must follow, else the
    # declared mid-edge pair would be apart and validate() would refuse the mesh.
    v = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [0, 5, 0], [0, 0, 0]], dtype=float)
    v[5] = (5 * np.cos(np.radians(-30)), 10 + 5 * np.sin(np.radians(-30)), 0)
    edges = [*SQ_EDGES[:4], arc(v, 4, 5, (0, 10, 0), 5.0, -np.pi / 2, -np.pi / 6), SQ_EDGES[5]]
    m = mesh_topology(shape([flat(100.0, ((0, 1, 2, 3, 4, 4, 5),))], edges, v), size=0.7)
    ce, cp = m.cad.curve_edges, m.cad.curve_points
    i = int(np.flatnonzero(np.isin(ce, m.point_sets["edge_4"]).all(axis=1))[1])
    chord = m.points[ce[i]].mean(axis=0)
    folds = 0
    for push in (200.0, -200.0):
        bent = cp.copy()
        twins = (cp == cp[i]).all(axis=1)  # the piece's two sides: one curve point each
        assert twins.sum() == 2
        bent[twins] = chord + push * (cp[i] - chord)
        q8 = replace(m, cad=replace(m.cad, curve_points=bent)).second_order("quad8")
        q8.validate()  # the crack's mid-edge pairs coincide, no quad folded
        notes = [f.why for f in q8.info.fallbacks if "curve-chord" in f.why]
        folds += bool(notes)
        assert not notes or ": 2 mid-edge node(s)" in notes[0]  # the folding side's and its twin
    assert folds == 2


def test_a_slit_another_face_holds_is_refused_by_name():
    # A fin standing on the slit (a face in the plane y = 5 with the slit as its base):
    # which side of the crack it joins is not known, so the slit face is left out,
    # named; the fin is meshed.
    v = np.vstack([SQ, [[3.0, 5.0, 4.0]]])
    edges = [*SQ_EDGES, line(v, 5, 6), line(v, 6, 4)]
    fin = flat(12.0, ((4, 6, 7),), normal=(0.0, -1.0, 0.0), origin=(3.0, 5.0, 1.0))
    topo = shape([flat(100.0, ((0, 1, 2, 3, 4, 4, 5),)), fin], edges, v)
    with pytest.warns(FaceNotMeshedWarning, match=r"face_0: its slit along edge 4 also bounds face_1"):
        m = mesh_topology(topo, size=1.0)
    assert m.cad.faces == ("face_1",) and m.cad.cracks == ()
    m.validate()
    with pytest.raises(DomainError, match="strict=True.*edge 4 also bounds face_1"):
        mesh_topology(topo, size=1.0, strict=True)


def test_a_root_another_face_uses_stays_one_node():
    # The slit square beside another square sharing its left side's two edges: the
    # root is on the other face's mesh too, so it stays one node (the crack's mouth is
    # held there); the rest of the slit is doubled and the faces conform.
    v = np.vstack([SQ, [[-10.0, 0.0, 0.0], [-10.0, 10.0, 0.0]]])
    edges = [*SQ_EDGES, line(v, 0, 6), line(v, 6, 7), line(v, 7, 3)]
    left = flat(100.0, ((5, 6, 7, 8, 3),), origin=(-5.0, 5.0, 0.0))
    topo = shape([flat(100.0, ((0, 1, 2, 3, 4, 4, 5),)), left], edges, v)
    m = mesh_topology(topo, size=1.0)
    m.validate()
    assert m.cad.faces == ("face_0", "face_1") and m.cad.cracks == ("edge_4",)
    assert len(at(m, (0.0, 5.0, 0.0))) == 1 and len(at(m, (6.0, 5.0, 0.0))) == 1
    pieces = len(m.edge_sets["edge_4"]) // 2
    assert len(m.cad.crack_pairs) == pieces - 1  # the slit's inner nodes only
    counts = side_counts(m.quads)
    for e in ("edge_3", "edge_5"):  # shared by the two faces: two quads on each piece
        assert all(counts[tuple(sorted(int(x) for x in s))] == 2 for s in m.edge_sets[e])


@pytest.mark.parametrize(
    ("what", "match"),
    [
        ("twice the same way", r"runs along edge 0 2 times the same way"),
        ("branching", r"slits meet at vertex 6"),
    ],
)
def test_slits_cadquad_does_not_mesh_are_refused_by_name(what, match):
    if what == "twice the same way":  # a triangle's wire walked round twice
        v = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0]], dtype=float)
        topo = shape([flat(8.0, ((0, 1, 2, 0, 1, 2),))], [line(v, 0, 1), line(v, 1, 2), line(v, 2, 0)], v)
    else:  # a Y: the slit from (0, 5) to (4, 5) forks to (7, 7) and (7, 3)
        v = np.vstack([SQ[:5], [[0, 0, 0], [4, 5, 0], [7, 7, 0], [7, 3, 0]]])
        edges = [*SQ_EDGES[:4], line(v, 4, 0), line(v, 4, 6), line(v, 6, 7), line(v, 6, 8)]
        topo = shape([flat(100.0, ((0, 1, 2, 3, 5, 6, 6, 7, 7, 5, 4),))], edges, v)
    with pytest.raises(DomainError, match=match):
        mesh_topology(topo, size=1.0)


def test_the_cli_meshes_the_slit_face(tmp_path):
    out = tmp_path / "slit.inp"
    env = dict(os.environ, PYTHONPATH=str(Path(cadquad.__file__).resolve().parent.parent))
    cmd = [
        sys.executable,
        "-m",
        "cadquad",
        "mesh",
        str(SLIT),
        "--size",
        "2.26",
        "-o",
        str(out),
        "--no-picture",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    # The doubled nodes are shown, as the mesh's provenance records them.
    assert "crack: face_0: edge_4" in r.stdout, r.stdout
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = meshio.read(out)
    assert len(back.points) == len(cadquad.mesh(SLIT, size=2.26).points)


@pytest.mark.parametrize(
    "options",
    [
        dict(size=1.0, layers=2),  # rows along the opened slit and round its tip
        dict(size=lambda p: 0.3 + 0.1 * np.linalg.norm(p - TIP, axis=1)),  # graded: finer at the tip
        dict(size=2.26, scheme="triangles"),
        dict(size=2.26, smooth=False),
    ],
    ids=["layers", "graded", "triangles", "unsmoothed"],
)
def test_the_crack_with_other_options(options):
    m = cadquad.mesh(SLIT, **options)
    check_crack(m, "edge_4", tips=1, roots=1)
    assert strictly_convex_in_xy(m)
    assert len(at(m, TIP)) == 1 and len(at(m, ROOT)) == 2
