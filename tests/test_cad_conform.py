"""``conform=True``: touching solids imprinted, their shared faces and edges meshed once.

Each assembly is built with build123d and meshed both ways: with ``conform=True`` the
mesh conforms (no coincident nodes; every solid a closed surface on shared nodes; the
quads two solids share cover exactly the area where they touch), is valid and keeps the
original faces', edges' and solids' sets; meshed solid by solid (the default) the same
checks fail, so each test fails without the option.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import warnings
from dataclasses import replace

import numpy as np
import pytest

import cadquad
from cadquad.cad import load_shape, topology
from cadquad.kernels.geometry import quad_areas_3d
from cadquad.kernels.validity import coincident_pair

bd = pytest.importorskip("build123d")

MIN = (bd.Align.MIN, bd.Align.MIN, bd.Align.MIN)


def offset_pair():
    """A 10 x 10 x 1 plate and a 10 x 4 x 2 bar on it, half hanging over its edge: they
    touch on 5 x 4."""
    plate = bd.Box(10, 10, 1, align=MIN)
    bar = bd.Pos(5, 3, 1) * bd.Box(10, 4, 2, align=MIN)
    return bd.Compound([plate, bar]), {(0, 1): 20.0}


def stack_of_three():
    """Three boxes of shrinking footprints stacked: each sits inside the one below."""
    a = bd.Box(12, 8, 1, align=MIN)
    b = bd.Pos(2, 1, 1) * bd.Box(8, 6, 1.5, align=MIN)
    c = bd.Pos(3, 2, 2.5) * bd.Box(4, 3, 1, align=MIN)
    return bd.Compound([a, b, c]), {(0, 1): 48.0, (1, 2): 12.0}


def box_on_plate_with_hole():
    """A 20 x 12 x 1 plate with a hole of radius 2 at (6, 6); a 6 x 6 x 3 box on it from
    x = 6, over half the hole: the hole's circle is cut where the box's edge crosses it."""
    plate = bd.Box(20, 12, 1, align=MIN) - bd.Pos(6, 6, 0) * bd.Cylinder(
        2, 1, align=(bd.Align.CENTER,) * 2 + (bd.Align.MIN,)
    )
    box = bd.Pos(6, 3, 1) * bd.Box(6, 6, 3, align=MIN)
    return bd.Compound([plate, box]), {(0, 1): 36.0 - np.pi * 2**2 / 2}


def on_the_hole(xyz: np.ndarray) -> np.ndarray:
    """Points on the hole's wall (not meshed: a cylinder), where the plate's mesh is open."""
    return np.abs(np.hypot(xyz[:, 0] - 6, xyz[:, 1] - 6) - 2) < 0.05  # chords cut inside


ASSEMBLIES = {
    "offset_pair": offset_pair,
    "stack_of_three": stack_of_three,
    "box_on_plate": box_on_plate_with_hole,
}


def mesh(shape, **kw) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*non-planar face")
        return cadquad.mesh(shape, size=0.8, **kw)


def conformity_failures(m: cadquad.QuadMesh, contact: dict[tuple[int, int], float]) -> list[str]:
    """What keeps ``m`` from conforming: coincident nodes, a solid whose quads do not form
    a closed surface on their own nodes, or touching solids whose shared quads do not
    cover the area where they touch (a mesh edge where they touch not in both)."""
    out = []
    if coincident_pair(m.points, 1e-9 * np.ptp(m.points)) is not None:
        out.append("coincident nodes")
    for k in range(m.cad.bodies):
        q = m.quads[m.cell_sets[f"solid_{k}"]]
        sides = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
        edges, count = np.unique(sides, axis=0, return_counts=True)
        middle = m.points[edges].mean(axis=1)
        if not ((count == 2) | ((count == 1) & on_the_hole(middle))).all():
            out.append(f"solid_{k} not closed")
    for (a, b), area in contact.items():
        both = np.intersect1d(m.cell_sets[f"solid_{a}"], m.cell_sets[f"solid_{b}"])
        got = float(quad_areas_3d(m.points, m.quads[both]).sum())
        if abs(got - area) > 1e-9 * area + m.cad.area_slack.max():
            out.append(f"solids {a} and {b} share quads of area {got:.6g}, they touch on {area:.6g}")
    return out


@pytest.mark.parametrize("name", list(ASSEMBLIES))
def test_conform_meshes_touching_solids_once(name):
    shape, contact = ASSEMBLIES[name]()
    m = mesh(shape, conform=True).validate()
    assert m.cad.conformed and m.cad.bodies == len(shape.solids())
    assert conformity_failures(m, contact) == []
    # Where solids touch, mesh edges lie on three (or four) quads: one mesh, not one per solid.
    assert (m.edge_counts > 2).any()
    apart = mesh(shape)  # solid by solid, the default
    assert not apart.cad.conformed
    assert conformity_failures(apart, contact) != []


@pytest.mark.parametrize("name", list(ASSEMBLIES))
def test_conform_keeps_the_original_sets(name):
    """``face_i``, ``edge_j`` and ``solid_k`` name the original shape's faces, edges and
    solids: the same names, areas, normals, edge ends and directions as the mesh made
    solid by solid, and a face two solids share in both faces' and both solids' sets."""
    shape, contact = ASSEMBLIES[name]()
    m, apart = mesh(shape, conform=True), mesh(shape)
    topo = topology(load_shape(shape))
    assert m.cad.faces == apart.cad.faces
    assert sorted(m.cell_sets) == sorted(apart.cell_sets)
    assert sorted(m.edge_sets) == sorted(apart.edge_sets)
    np.testing.assert_array_equal(m.cad.normals, apart.cad.normals)
    for name_ in m.cad.faces:  # a loop over CAD faces: each face's quads cover it
        i = int(name_[5:])
        got = quad_areas_3d(m.points, m.quads[m.cell_sets[name_]]).sum()
        slack = apart.cad.area_slack[apart.cad.faces.index(name_)]  # the hole's chords cut inside
        assert got == pytest.approx(topo.faces[i].area, rel=1e-9, abs=slack), name_
        assert set(m.point_sets[name_]) == set(np.unique(m.quads[m.cell_sets[name_]]))
    for e in m.edge_sets:  # each edge runs from the same end to the same end
        pairs, ref = m.edge_sets[e], apart.edge_sets[e]
        ends = m.points[[pairs[0, 0], pairs[-1, 1]]]
        np.testing.assert_allclose(ends, apart.points[[ref[0, 0], ref[-1, 1]]], atol=1e-12)
        step, ref_step = (x.points[p[0, 1]] - x.points[p[0, 0]] for x, p in ((m, pairs), (apart, ref)))
        assert step @ ref_step > 0  # the same way round (a closed edge too)
        assert (pairs[1:, 0] == pairs[:-1, 1]).all()  # a chain, in order
        sides = np.sort(m.quads[m.cell_sets[e]][:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
        assert np.isin(np.sort(pairs, axis=1).view("i8,i8"), sides.view("i8,i8")).all()
    for a, b in contact:  # the quads both solids hold are in a face of each
        both = np.intersect1d(m.cell_sets[f"solid_{a}"], m.cell_sets[f"solid_{b}"])
        holders = [f for f in m.cad.faces if np.isin(both, m.cell_sets[f]).any()]
        solids_of = {
            k for f in holders for k in (a, b) if np.isin(m.cell_sets[f], m.cell_sets[f"solid_{k}"]).all()
        }
        assert len(holders) >= 2 and solids_of == {a, b}
    assert set(np.concatenate([m.cell_sets[f"solid_{k}"] for k in range(m.cad.bodies)])) == set(
        range(len(m.quads))
    )


def test_shared_face_is_oriented_for_one_solid_and_checked_per_solid():
    """The quads two solids share face out of one of them; validate() turns them over
    for the other. Turning a quad of one solid alone, recording no bodies, adding a quad
    to the wrong solid or a copy of a node each make the mesh invalid, with the numbers."""
    shape, contact = offset_pair()
    m = mesh(shape, conform=True)
    both = np.intersect1d(m.cell_sets["solid_0"], m.cell_sets["solid_1"])
    n0, n1 = (m.cad.normals[m.cad.faces.index(f)] for f in ("face_5", "face_10"))  # plate top, bar bottom
    np.testing.assert_allclose([n0, n1], [[0, 0, 1], [0, 0, -1]], atol=1e-12)
    xyz = m.points[m.quads[both]]
    up = np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 1]) @ n0
    assert (up > 0).all() or (up < 0).all()  # one way for all: outward of one solid

    # Turned over as a whole, the shared quads face out of the other solid: as valid.
    quads = m.quads.copy()
    quads[both] = quads[both, ::-1]
    replace(m, quads=quads).validate()
    # A shared quad clockwise about the normals of both faces holding it is not.
    normals = m.cad.normals.copy()
    normals[m.cad.faces.index("face_5" if (up > 0).all() else "face_10")] *= -1  # the face they face out of
    with pytest.raises(
        cadquad.errors.InvalidMeshError, match=r"\d+ quad\(s\) shared by solids clockwise about"
    ):
        replace(m, cad=replace(m.cad, normals=normals)).validate()

    alone = np.setdiff1d(m.cell_sets["solid_1"], both)[0]
    quads = m.quads.copy()
    quads[alone] = quads[alone, ::-1]
    with pytest.raises(
        cadquad.errors.InvalidMeshError, match=r"solid_1: its quads are not consistently oriented"
    ):
        replace(m, quads=quads).validate()
    with pytest.raises(cadquad.errors.InvalidMeshError, match=r"\d+ edge\(s\) shared by more than two quads"):
        replace(m, cad=replace(m.cad, bodies=0)).validate()
    # A quad of the bar next to the shared face put in the plate's set too: 3 of the plate's quads on an edge.
    rim = np.setdiff1d(m.cell_sets["face_8"], both)  # the bar's side y = 3
    sets = dict(m.cell_sets, solid_0=np.union1d(m.cell_sets["solid_0"], rim))
    with pytest.raises(
        cadquad.errors.InvalidMeshError, match=r"solid_0: \d+ edge\(s\) shared by more than two of its quads"
    ):
        replace(m, cell_sets=sets).validate()
    # Conformed: a node copied, even one in two solids, is a coincident node.
    q0 = both[0]
    quads = m.quads.copy()
    quads[q0, 0] = len(m.points)
    pts = np.concatenate([m.points, m.points[m.quads[q0, 0]][None]])
    psets = dict(m.point_sets, solid_0=np.append(m.point_sets["solid_0"], len(m.points)))
    with pytest.raises(cadquad.errors.InvalidMeshError, match=r"coincide"):
        replace(m, points=pts, quads=quads, point_sets=psets).validate()


@pytest.mark.parametrize(
    "shape",
    [
        bd.Box(4, 3, 2),
        bd.Compound([bd.Box(4, 3, 2)]),
        bd.Box(4, 3, 2).faces()[0],
        bd.Pos(0, 0, 0) * bd.Cylinder(2, 3),
    ],
    ids=["box", "compound_of_one", "face", "cylinder"],
)
def test_conform_on_a_single_solid_is_the_same_mesh(shape):
    a, b = mesh(shape), mesh(shape, conform=True)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.quads, b.quads)
    assert sorted(a.cell_sets) == sorted(b.cell_sets) and a.cad.faces == b.cad.faces
    np.testing.assert_array_equal(a.cad.normals, b.cad.normals)
    assert not b.cad.conformed


def test_solids_apart_conform_to_nothing():
    """Two boxes 1e-3 apart do not touch: conform=True leaves both whole, no shared quad."""
    shape = bd.Compound([bd.Box(2, 2, 1, align=MIN), bd.Pos(0, 0, 1.001) * bd.Box(2, 2, 1, align=MIN)])
    m = mesh(shape, conform=True).validate()
    assert m.cad.conformed and not np.intersect1d(m.cell_sets["solid_0"], m.cell_sets["solid_1"]).size
    assert len(m.quads) == len(mesh(shape).quads)


def test_overlapping_solids_are_refused():
    shape = bd.Compound([bd.Box(2, 2, 2, align=MIN), bd.Pos(1, 1, 1) * bd.Box(2, 2, 2, align=MIN)])
    with pytest.raises(
        cadquad.errors.DomainError, match=r"solid_0 overlaps another solid: the fuse splits it into 2"
    ):
        mesh(shape, conform=True)


def test_conform_is_refused_for_a_polygon():
    with pytest.raises(cadquad.errors.ParameterError, match=r"conform=True imprints the touching solids"):
        cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], conform=True)
    with pytest.raises(cadquad.errors.ParameterError, match=r"conform must be True or False, got 'yes'"):
        cadquad.mesh(bd.Box(1, 1, 1), conform="yes")
    with pytest.raises(cadquad.errors.ParameterError, match=r"conform=True imprints"):
        cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], size=lambda x, y: 0.1 + 0 * x, conform=True)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    )
    return subprocess.run([sys.executable, "-m", "cadquad", *args], capture_output=True, text=True, env=env)


ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def test_cli_conform_flag(tmp_path):
    """``cadquad mesh --conform`` on a STEP assembly writes a conforming deck (read back by
    meshio); on a polygon it is refused with exit status 2 and one line."""
    meshio = pytest.importorskip("meshio")
    shape, _ = stack_of_three()
    step = tmp_path / "stack.step"
    bd.export_step(shape, str(step))
    for flag, coincide in (("--conform", False), (None, True)):
        out = tmp_path / f"stack{flag or ''}.inp"
        r = run_cli(
            "mesh", str(step), "--size", "0.8", "-o", str(out), "--no-picture", "-q", *filter(None, [flag])
        )
        assert r.returncode == 0, r.stderr
        back = meshio.read(out, file_format="abaqus")
        assert (coincident_pair(back.points, 1e-9 * np.ptp(back.points)) is not None) == coincide
    polygon = tmp_path / "square.json"
    polygon.write_text("[[0, 0], [1, 0], [1, 1], [0, 1]]")
    r = run_cli("mesh", str(polygon), "--conform", "-o", str(tmp_path / "sq.inp"), "--no-picture")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "conform=True" in r.stderr


@pytest.fixture(scope="module")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail(
            "CalculiX's solver 'ccx' is not on PATH (apt-get install -y calculix-ccx); this test must run"
        )
    return exe


def shell_reaction(ccx: str, folder, m: cadquad.QuadMesh, fixed: str, loaded: str) -> tuple[float, str]:
    """One CalculiX run of the assembly's faces as S4 shells (1 mm steel): ``fixed``'s
    nodes clamped, 1000 N down on ``loaded``'s nodes; the total vertical reaction (or
    nan) and ccx's output."""
    folder.mkdir()
    m.write(folder / "mesh.inp", element="S4")
    nodes = m.point_sets[loaded]
    deck = (
        "*INCLUDE, INPUT=mesh.inp\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n"
        "*SHELL SECTION, ELSET=EALL, MATERIAL=STEEL\n1.\n"
        f"*BOUNDARY\nN_{fixed}, 1, 6, 0.\n*STEP\n*STATIC\n*CLOAD\n"
        + "".join(f"{i + 1}, 3, {-1000.0 / len(nodes)!r}\n" for i in nodes)
        + f"*NODE PRINT, NSET=N_{fixed}, TOTALS=ONLY\nRF\n*END STEP\n"
    )
    (folder / "run.inp").write_text(deck)
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run([ccx, "-i", "run"], cwd=folder, capture_output=True, text=True, env=env, timeout=600)
    dat = (folder / "run.dat").read_text() if (folder / "run.dat").is_file() else ""
    found = re.search(r"total force.*\n\n\s+(\S+)\s+(\S+)\s+(\S+)", dat)
    return (float(found[3]) if found and r.returncode == 0 else float("nan")), r.stdout[-2000:]


def test_calculix_carries_the_load_through_the_shared_face(ccx, tmp_path):
    """The stack as shells, the bottom box's floor clamped, the top box's roof pushed down:
    conformed, the load reaches the clamp through the shared faces (reaction 1000 N); meshed
    solid by solid the upper boxes float free and CalculiX gets no answer."""
    shape, _ = stack_of_three()
    m = mesh(shape, conform=True)
    floor = next(
        f
        for f in m.cad.faces
        if np.allclose(m.cad.normals[m.cad.faces.index(f)], [0, 0, -1])
        and np.isin(m.cell_sets[f], m.cell_sets["solid_0"]).all()
    )
    roof = next(
        f
        for f in m.cad.faces
        if np.allclose(m.cad.normals[m.cad.faces.index(f)], [0, 0, 1])
        and np.isin(m.cell_sets[f], m.cell_sets["solid_2"]).all()
    )
    rz, out = shell_reaction(ccx, tmp_path / "conformed", m, floor, roof)
    assert rz == pytest.approx(1000.0, rel=1e-6), out
    rz, _ = shell_reaction(ccx, tmp_path / "apart", mesh(shape), floor, roof)
    assert not rz == pytest.approx(1000.0, rel=1e-6)


CORPUS = ROOT / "tests" / "data" / "corpus"


def test_a_face_that_cannot_be_meshed_is_left_out_whole():
    """horn_plate's crescent faces end in a 0-degree cusp and cannot be meshed. A bar lying
    along its top face (a line contact) cuts that face in two: the part without the cusp
    could be meshed, but half a face is never given, so it is left out with the rest,
    named by the original face; the bar's faces are all meshed, every quad is in a face's
    set, and strict=True refuses the part, naming the original faces."""
    horn = bd.Solid(load_shape(CORPUS / "horn_plate.step"))
    bar = bd.Pos(15, 0, 3 + 0.5 * 2**0.5) * bd.Rot(45, 0, 0) * bd.Box(40, 1, 1)
    shape = bd.Compound([horn, bar])
    with pytest.warns(cadquad.cad.FaceNotMeshedWarning, match=r"face_5: left out whole, a part of it: "):
        m = mesh(shape, conform=True).validate()
    assert "face_5" not in m.cad.faces and "face_5" not in m.cell_sets
    assert {f"face_{i}" for i in range(6, 12)} <= set(m.cad.faces)
    in_a_face = np.zeros(len(m.quads), dtype=bool)
    for f in m.cad.faces:
        in_a_face[m.cell_sets[f]] = True
    assert in_a_face.all()
    assert [f.split(":")[0] for f in m.cad.failed] == ["face_4", "face_5"]
    with pytest.raises(
        cadquad.errors.DomainError, match=r"not meshed: face_0 \(CYLINDER\), face_2 .*\(strict=True\)"
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cadquad.mesh(shape, size=0.8, conform=True, strict=True)


ASSEMBLY_PARTS = [
    "stacked_boxes",
    "bolt_plate_stack",
    "pcb_components",
    "tile_grid",
    "keyed_hub",
    "qfn16",
    "soic16_assembly",
]


@pytest.mark.parametrize("part", ASSEMBLY_PARTS)
def test_corpus_assemblies_conform(part):
    """The corpus's assemblies (STEP files of touching solids): conformed, every planar
    face meshed, valid, no coincident nodes, and the solids share quads where they touch
    (solid by solid they share none)."""
    path = CORPUS / f"{part}.step"
    size = float(f"{topology(load_shape(path)).diagonal / 25:.3g}")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*non-planar face")
        m = cadquad.mesh(path, size=size, conform=True).validate()
        apart = cadquad.mesh(path, size=size)
    assert m.cad.faces == apart.cad.faces and not m.cad.failed
    assert coincident_pair(m.points, 1e-9 * np.ptp(m.points)) is None

    def shared(x: cadquad.QuadMesh) -> int:
        member = np.concatenate([x.cell_sets[f"solid_{k}"] for k in range(x.cad.bodies)])
        return int((np.bincount(member) > 1).sum())

    assert shared(m) > 0 and shared(apart) == 0
