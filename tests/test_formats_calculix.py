"""The Abaqus / CalculiX writer: unit tests, then real CalculiX (``ccx``) runs.

The ccx runs solve a plate in uniform tension, L x H x t, pulled by a total force
F on its right side, fixed in x on its left side and in y at one corner only, so
the Poisson contraction is free. The exact solution is a linear displacement
field, which every element here reproduces on any straight-edged mesh (the
patch test): sigma_xx = F / (H t) everywhere, sigma_yy = tau_xy = 0, and
ux = sigma_xx x / E, uy = -nu sigma_xx y / E (plane stress). So the solver's
answers must match to its print precision (7 digits), on distorted meshes too.

ccx must be installed (``apt-get install -y calculix-ccx``); when it is missing
these tests fail, they do not skip.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import meshio
import numpy as np
import pytest

import cadquad
import cadquad.formats.abaqus  # noqa: F401  (registers the format)
from cadquad import errors
from cadquad.formats.abaqus import write_inp

L, H, T = 4.0, 1.0, 0.1
E, NU = 210000.0, 0.3
F = 100.0
SIGMA = F / (H * T)  # 1000
PLATE = [(0, 0), (L, 0), (L, H), (0, H)]
LEFT, RIGHT = "side_3", "side_1"  # sides of PLATE: 0 bottom, 1 right, 2 top, 3 left
RTOL = 1e-6

MESHES = {
    "single_quad": dict(divisions=4),
    "fan_distorted": dict(divisions=4, scheme="fan", interior_point=(1.3, 0.4)),
}


# -- meshes built by hand: second-order elements and a structured grid --------------


def elevated(m: cadquad.QuadMesh, kind: str) -> cadquad.QuadMesh:
    """``m`` as ``quad8``, ``quad9`` or ``triangle6`` (quads split along diagonal 0-2),
    with a mid-edge node on every edge, and side point sets that include the
    mid-edge nodes; edge sets stay the corner pairs. Vectorized."""
    p, q = m.points, m.quads
    corners = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]) if kind == "triangle6" else q
    k = corners.shape[1]
    e = np.stack([corners, np.roll(corners, -1, axis=1)], axis=-1).reshape(-1, 2)
    n = np.int64(len(p))
    keys, inv = np.unique(e.min(1) * n + e.max(1), return_inverse=True)
    ends = np.stack([keys // n, keys % n], axis=1)
    pts = [p, p[ends].mean(axis=1)]
    mid = len(p) + inv.reshape(-1, k)
    elements = [corners, mid]
    if kind == "quad9":
        pts.append(p[q].mean(axis=1))
        elements.append((len(p) + len(keys) + np.arange(len(q)))[:, None])

    def mids(edges: np.ndarray) -> np.ndarray:
        return len(p) + np.searchsorted(keys, edges.min(1) * n + edges.max(1))

    point_sets = {}
    for side, edges in m.edge_sets.items():
        chain = np.column_stack([edges[:, 0], mids(edges)]).ravel()
        point_sets[side] = np.append(chain, edges[-1, 1])
    return cadquad.QuadMesh(
        np.concatenate(pts),
        q,
        point_sets=point_sets,
        edge_sets=dict(m.edge_sets),
        element_type=kind,
        elements=np.concatenate(elements, axis=1),
    )


def grid(nx: int = 8, ny: int = 4, dim: int = 2) -> cadquad.QuadMesh:
    """A structured nx x ny grid of the plate, each quad's node list rotated by a
    different amount so that the sides fall on every local face number."""
    x, y = np.meshgrid(np.linspace(0, L, nx + 1), np.linspace(0, H, ny + 1), indexing="ij")
    p = np.column_stack([x.ravel(), y.ravel()] + ([np.zeros(x.size)] if dim == 3 else []))
    idx = np.arange(len(p)).reshape(nx + 1, ny + 1)
    q = np.column_stack(
        [idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()]
    )
    shift = np.arange(len(q)) % 4
    q = q[np.arange(len(q))[:, None], (np.arange(4) + shift[:, None]) % 4]
    chains = {"side_0": idx[:, 0], "side_1": idx[-1], "side_2": idx[::-1, -1], "side_3": idx[0, ::-1]}
    return cadquad.QuadMesh(
        p,
        q,
        point_sets=chains,
        edge_sets={k: np.column_stack([c[:-1], c[1:]]) for k, c in chains.items()},
    )


# -- unit tests of the writer ----------------------------------------------------------


@pytest.fixture
def plate() -> cadquad.QuadMesh:
    return cadquad.mesh(PLATE, **MESHES["fan_distorted"])


def read_deck(path: Path) -> list[str]:
    return path.read_text(encoding="ascii").splitlines()


def block(lines: list[str], header: str) -> list[str]:
    """The data lines after the keyword line ``header``."""
    i = lines.index(header) + 1
    j = next((k for k in range(i, len(lines)) if lines[k].startswith("*")), len(lines))
    return lines[i:j]


def surface_faces(lines: list[str], name: str) -> np.ndarray:
    """(n, 2) int: the 1-based element ids and face numbers of the surface of edge set ``name``."""
    rows = [
        re.fullmatch(r"(\d+), [SE](\d)", s) for s in block(lines, f"*SURFACE, TYPE=ELEMENT, NAME=S_{name}")
    ]
    assert all(rows)
    return np.array([[int(r[1]), int(r[2])] for r in rows if r], dtype=np.int64).reshape(-1, 2)


def test_round_trip_through_meshio(plate, tmp_path):
    f = tmp_path / "plate.inp"
    plate.write(f)
    lines = read_deck(f)
    assert "*ELEMENT, TYPE=CPS4, ELSET=EALL" in lines
    mm = meshio.read(f)
    assert np.array_equal(mm.points[:, :2], plate.points)  # repr floats round-trip exactly
    assert np.all(mm.points[:, 2] == 0)
    assert [c.type for c in mm.cells] == ["quad"]
    assert np.array_equal(mm.cells[0].data, plate.quads)
    # meshio sees the deck's names: N_<name> per point set, and NALL (every node).
    assert sorted(mm.point_sets) == sorted(["NALL"] + [f"N_{k}" for k in plate.point_sets])
    for k, v in plate.point_sets.items():
        assert np.array_equal(mm.point_sets[f"N_{k}"], v)
    assert np.array_equal(mm.point_sets["NALL"], np.arange(len(plate.points)))
    assert np.array_equal(mm.cell_sets["EALL"][0], np.arange(len(plate.quads)))
    assert sum(ln.startswith("*SURFACE") for ln in lines) == len(plate.edge_sets)


@pytest.mark.parametrize("name", list(MESHES))
def test_surfaces_hold_exactly_the_side_edges(name, tmp_path):
    m = cadquad.mesh(PLATE, **MESHES[name])
    f = tmp_path / "m.inp"
    m.write(f)
    lines = read_deck(f)
    for side, edges in m.edge_sets.items():
        ef = surface_faces(lines, side) - 1
        face_nodes = m.quads[ef[:, 0][:, None], (ef[:, 1][:, None] + np.array([0, 1])) % 4]
        got = np.unique(np.sort(face_nodes, axis=1), axis=0)
        assert np.array_equal(got, np.unique(np.sort(edges, axis=1), axis=0))


@pytest.mark.parametrize("kind", ["quad8", "quad9", "triangle6"])
def test_second_order_surfaces(plate, kind, tmp_path):
    m = elevated(plate, kind)
    f = tmp_path / "m.inp"
    nine = dict(element="S9R5", dialect="abaqus") if kind == "quad9" else {}
    m.write(f, **nine)
    lines = read_deck(f)
    _, cells = m.cells
    k = 3 if kind == "triangle6" else 4
    for side, edges in m.edge_sets.items():
        ef = surface_faces(lines, side) - 1
        assert len(ef) == len(edges)  # one face per side edge, each once
        a = cells[ef[:, 0], ef[:, 1]]
        b = cells[ef[:, 0], (ef[:, 1] + 1) % k]
        mid = cells[ef[:, 0], k + ef[:, 1]]
        assert np.all(np.isin(np.concatenate([a, b, mid]), m.point_sets[side]))
    # Half edges (corner, mid-edge node), as the corner quads of an elevated mesh give, find the same faces.
    half = {s: np.column_stack([c[:-1], c[1:]]) for s, c in m.point_sets.items()}
    m2 = cadquad.QuadMesh(m.points, m.quads, edge_sets=half, element_type=kind, elements=cells)
    f2 = tmp_path / "m2.inp"
    m2.write(f2, **nine)
    for side in half:
        assert np.array_equal(surface_faces(read_deck(f2), side), surface_faces(lines, side))


def placed(m: cadquad.QuadMesh, where: str) -> cadquad.QuadMesh:
    """``m`` as it is (``"2d"``), with 3-D points at ``z = 0`` (``"flat"``), or at
    ``z = 1`` (``"lifted"``: planar, but not in the x-y plane)."""
    if where == "2d":
        return m
    z = np.zeros(len(m.points)) + (where == "lifted")
    return cadquad.QuadMesh(
        np.column_stack([m.points, z]), m.quads, element_type=m.element_type, elements=m.elements
    )


@pytest.mark.parametrize(
    ("kind", "where", "options", "want"),
    [
        ("quad", "2d", {}, "CPS4"),
        ("quad", "2d", dict(element="cpe4r"), "CPE4R"),
        ("quad", "2d", dict(element="CAX4"), "CAX4"),
        ("quad", "2d", dict(element="S4R"), "S4R"),
        ("quad", "flat", {}, "CPS4"),  # every z == 0: plane stress
        ("quad", "flat", dict(element="s4"), "S4"),  # shells on request
        ("quad", "lifted", {}, "S4"),
        ("quad", "lifted", dict(dialect="abaqus"), "S4"),
        ("quad8", "2d", {}, "CPS8"),
        ("quad8", "2d", dict(element="CAX8R"), "CAX8R"),
        ("quad8", "flat", {}, "CPS8"),
        ("quad8", "lifted", {}, "S8"),  # CalculiX by default
        ("quad8", "lifted", dict(dialect="abaqus"), "S8R"),
        ("quad9", "2d", dict(element="S9R5", dialect="abaqus"), "S9R5"),
        ("quad9", "lifted", dict(dialect="abaqus"), "S9R5"),
        ("triangle6", "2d", {}, "CPS6"),
        ("triangle6", "2d", dict(element="CPE6"), "CPE6"),
        ("triangle6", "lifted", {}, "S6"),
        ("triangle6", "lifted", dict(dialect="abaqus"), "STRI65"),
    ],
)
def test_element_choices(plate, tmp_path, kind, where, options, want):
    m = placed(plate if kind == "quad" else elevated(plate, kind), where)
    f = tmp_path / "m.inp"
    m.write(f, **options)
    lines = read_deck(f)
    assert f"*ELEMENT, TYPE={want}, ELSET=EALL" in lines
    _, cells = m.cells
    rows = np.loadtxt(
        io.StringIO("\n".join(block(lines, f"*ELEMENT, TYPE={want}, ELSET=EALL"))), delimiter=","
    )
    assert np.array_equal(rows[:, 0], np.arange(1, len(cells) + 1))
    assert np.array_equal(rows[:, 1:], cells + 1)


def test_calculix_dialect_names_and_shell_edges(tmp_path):
    g = grid(dim=3)
    f = tmp_path / "g.inp"
    g.write(f, element="S4")  # CalculiX, the default dialect
    assert "*ELEMENT, TYPE=S4, ELSET=EALL" in read_deck(f)
    calculix = surface_faces(read_deck(f), RIGHT)
    g.write(f, element="S4", dialect="abaqus")  # Abaqus: shell edges E1..E4; CalculiX: S3..S6 (S1, S2: faces)
    abaqus = surface_faces(read_deck(f), RIGHT)
    assert "E" in block(read_deck(f), f"*SURFACE, TYPE=ELEMENT, NAME=S_{RIGHT}")[0]
    assert np.array_equal(calculix[:, 1], abaqus[:, 1] + 2)
    assert sorted(set(abaqus[:, 1])) == [1, 2, 3, 4]  # the rotated grid puts the right side on every face
    q8 = elevated(grid(), "quad8")
    q8.write(f, element="S8", dialect="calculix")
    t6 = elevated(grid(), "triangle6")
    t6.write(f, element="S6", dialect="calculix")
    assert "*ELEMENT, TYPE=S6, ELSET=EALL" in read_deck(f)


@pytest.mark.parametrize(
    ("kind", "dim", "options", "match"),
    [
        ("quad", 2, dict(element="CPS8"), r"'CPS8' does not fit quad cells \(4 nodes\).*CPS4, CPS4R, CPE4"),
        (
            "quad",
            2,
            dict(element="C3D8"),
            r"in calculix; choose one of: CPS4, CPS4R, CPE4, CPE4R, CAX4, CAX4R, S4, S4R$",
        ),
        (
            "quad",
            2,
            dict(element="C3D8", dialect="abaqus"),
            r"choose one of: CPS4, CPS4R, CPE4, CPE4R, CAX4, CAX4R, S4, S4R, S4R5",
        ),
        ("quad8", 2, dict(element="CPS4"), r"'CPS4' does not fit quad8 cells \(8 nodes\)"),
        (
            "quad8",
            2,
            dict(element="S8", dialect="abaqus"),
            r"S8 is a calculix element: pass dialect='calculix'",
        ),
        ("quad8", 2, dict(element="S8R5"), r"S8R5 is a abaqus element: pass dialect='abaqus'"),
        ("triangle6", 2, dict(element="S6", dialect="abaqus"), r"S6 is a calculix element"),
        ("triangle6", 2, dict(element="STRI65"), r"STRI65 is a abaqus element"),
        ("quad9", 2, {}, r"no quad9 plane element .*quad8 \(CPS8\).*element='S9R5'"),
        ("quad9", 0, {}, r"no quad9 plane element"),  # 3-D points, every z == 0: a plane mesh
        (
            "quad9",
            2,
            dict(element="CPS9", dialect="abaqus"),
            r"no nine-node plane element.*choose one of: S9R5",
        ),
        ("quad9", 3, {}, r"calculix has no quad9 shell element.*or pass dialect='abaqus' \(S9R5\)"),
        ("quad", 2, dict(dialect="nastran"), r"unknown dialect 'nastran'; choose one of: abaqus, calculix"),
    ],
)
def test_element_errors(plate, tmp_path, kind, dim, options, match):
    m = plate if kind == "quad" else elevated(plate, kind)
    if dim != 2:
        m = placed(m, "lifted" if dim == 3 else "flat")
    with pytest.raises(errors.FormatError, match=match):
        m.write(tmp_path / "m.inp", **options)
    assert os.listdir(tmp_path) == []  # the failed write left nothing behind


def test_point_errors(plate, tmp_path):
    lifted = cadquad.QuadMesh(np.column_stack([plate.points, plate.points[:, 0] * 0.1]), plate.quads)
    with pytest.raises(errors.FormatError, match=r"CPE4 is an in-plane element .* \|z\| = 0\.4 at node 2"):
        lifted.write(tmp_path / "m.inp", element="CPE4")
    shifted = cadquad.QuadMesh(plate.points - [1.0, 0.0], plate.quads)
    with pytest.raises(errors.FormatError, match=r"CAX4 needs radius x >= 0, but node 1 has x = -1"):
        shifted.write(tmp_path / "m.inp", element="CAX4")
    shifted.write(tmp_path / "m.inp", element="CPS4")  # fine off the axis


@pytest.mark.parametrize(
    ("sets", "match"),
    [
        (dict(point_sets={"side 0": [0]}), r"point set name 'side 0' is not an Abaqus name"),
        (dict(point_sets={"0side": [0]}), r"'0side' is not an Abaqus name: it must start with a letter"),
        (
            dict(cell_sets={"a" * 79: [0]}),
            r"at most 78 characters \(it has 79; the deck names it E_<name>, at most 80\)",
        ),
        (dict(point_sets={"Left": [0], "LEFT": [1]}), r"point set names 'LEFT' and 'Left' are the same name"),
        (
            dict(edge_sets={"top": [[0, 1]], "TOP": [[1, 2]]}),
            r"edge set names 'TOP' and 'top' are the same name",
        ),
        (
            dict(point_sets={"p": [3, 1, 3, 3]}),
            r"point set 'p' lists 1 node\(s\) more than once \(4 members, 2 distinct\)",
        ),
        (dict(cell_sets={"c": [0, 2, 2]}), r"cell set 'c' lists 1 cell\(s\) more than once .*first cell 2"),
        (
            dict(point_sets={"p": [0, 99]}),
            r"point set 'p' holds indices 0\.\.99, but there are only 57 points",
        ),
        (
            dict(edge_sets={"e": [[0, 56]]}),
            r"edge set 'e': 1 of its 1 edges lie on no element face.*nodes 1, 57",
        ),
    ],
)
def test_set_errors(plate, tmp_path, sets, match):
    m = cadquad.QuadMesh(plate.points, plate.quads, **sets)
    with pytest.raises(errors.FormatError, match=match):
        m.write(tmp_path / "m.inp")
    assert os.listdir(tmp_path) == []


def test_at_most_16_ids_a_line(plate, tmp_path):
    n = len(plate.points)
    m = cadquad.QuadMesh(
        plate.points,
        plate.quads,
        point_sets={"all_nodes": np.arange(n), "one": [3]},
        cell_sets={"first32": np.arange(32), "odd": np.arange(1, len(plate.quads), 2)},
    )
    f = tmp_path / "m.inp"
    m.write(f)
    lines = read_deck(f)
    counts = [len(s.split(",")) for s in block(lines, "*NSET, NSET=N_all_nodes")]
    assert counts == [16, 16, 16, n - 48]
    assert [len(s.split(",")) for s in block(lines, "*ELSET, ELSET=E_first32")] == [16, 16]
    assert block(lines, "*NSET, NSET=N_one") == ["4"]
    mm = meshio.read(f)
    assert np.array_equal(mm.point_sets["N_all_nodes"], np.arange(n))
    assert np.array_equal(np.concatenate(mm.cell_sets["E_odd"]), np.arange(1, len(plate.quads), 2))


def test_registered_for_inp():
    fmt = cadquad.formats.known_formats()["abaqus"]
    assert fmt.extensions == (".inp",) and fmt.writer is write_inp


# -- real CalculiX runs ----------------------------------------------------------------


@pytest.fixture(scope="session")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail(
            "CalculiX's solver 'ccx' is not on PATH; install it (Debian/Ubuntu: apt-get install -y calculix-ccx). "
            "These tests must run, not skip."
        )
    return exe


def consistent_forces(m: cadquad.QuadMesh, side: str, total: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and x forces equivalent to a uniform traction of resultant ``total`` on a
    straight side of linear elements: half of each edge's share at either end."""
    e = m.edge_sets[side]
    length = np.hypot(*(m.points[e[:, 1]] - m.points[e[:, 0]]).T)
    f = np.bincount(
        e.ravel(), weights=np.repeat(total * length / length.sum() / 2, 2), minlength=len(m.points)
    )
    nodes = np.flatnonzero(f)
    return nodes, f[nodes]


def analysis(m: cadquad.QuadMesh, load: str, shell: bool) -> str:
    """The analysis deck around ``*INCLUDE, INPUT=mesh.inp``."""
    corner = int(np.argmin(np.hypot(*m.points[:, :2].T)))  # the node at (0, 0)
    if load == "dload":
        loading = f"*DLOAD\nS_{RIGHT}, P, {-SIGMA!r}\n"  # negative pressure pulls
    else:
        nodes, fx = consistent_forces(m, RIGHT, F)
        loading = "*CLOAD\n" + ("%d, 1, %r\n" * len(nodes)) % tuple(
            np.column_stack([nodes + 1, fx]).ravel().tolist()
        )
    section = "*SHELL SECTION" if shell else "*SOLID SECTION"
    return (
        "*INCLUDE, INPUT=mesh.inp\n"
        f"*NSET, NSET=NODES, GENERATE\n1, {len(m.points)}, 1\n"
        f"*MATERIAL, NAME=STEEL\n*ELASTIC\n{E!r}, {NU!r}\n"
        f"{section}, ELSET=EALL, MATERIAL=STEEL\n{T!r}\n"
        f"*BOUNDARY\nN_{LEFT}, 1, 1, 0.\n{corner + 1}, 2, 2, 0.\n"
        + ("NODES, 3, 3, 0.\n" if shell else "")
        + f"*STEP\n*STATIC\n{loading}*NODE PRINT, NSET=NODES\nU\n*EL PRINT, ELSET=EALL\nS\n*END STEP\n"
    )


def run_ccx(ccx: str, folder: Path, m: cadquad.QuadMesh, *, load: str = "dload", **options) -> dict:
    """Write ``m``, run ccx on a tension deck, return the nodal displacements and the
    integration-point stresses parsed from the ``.dat`` file."""
    m.write(folder / "mesh.inp", **options)
    shell = (folder / "mesh.inp").read_text().split("TYPE=", 1)[1].startswith("S")
    (folder / "plate.inp").write_text(analysis(m, load, shell))
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run([ccx, "-i", "plate"], cwd=folder, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and "*ERROR" not in r.stdout, r.stdout[-3000:] + r.stderr
    dat = (folder / "plate.dat").read_text()

    def table(what: str, ncols: int) -> np.ndarray:
        found = re.search(rf"^ {what} \(.*\n\n((?:[ \t]+-?\d.*\n?)+)", dat, re.M)
        assert found, f"no {what} in plate.dat:\n{dat[:2000]}"
        return np.loadtxt(io.StringIO(found[1]), usecols=range(ncols), ndmin=2)

    u = table("displacements", 4)
    s = table("stresses", 8)
    disp = np.full((len(m.points), 3), np.nan)
    disp[u[:, 0].astype(np.int64) - 1] = u[:, 1:]
    return {"u": disp, "s": s[:, 2:]}  # s columns: sxx, syy, szz, sxy, sxz, syz


def errors_vs_exact(m: cadquad.QuadMesh, out: dict, plane_strain: bool = False) -> dict[str, float]:
    """Relative errors of the ccx answers against the exact linear solution."""
    used = np.unique(m.cells[1])  # nodes of the elements (ccx reports no others)
    x, y = m.points[used, 0], m.points[used, 1]
    nu, e = (NU / (1 - NU), E / (1 - NU**2)) if plane_strain else (NU, E)
    u = out["u"][used]
    s = out["s"]
    szz = NU * SIGMA if plane_strain else 0.0
    right = np.isin(used, m.point_sets[RIGHT])
    left = np.isin(used, m.point_sets[LEFT])
    return {
        "sxx": float(np.abs(s[:, 0] / SIGMA - 1).max()),
        "syy, szz, sxy": float(np.abs(s[:, [1, 2, 3]] - [0.0, szz, 0.0]).max() / SIGMA),
        "ux right": float(np.abs(u[right, 0] / (SIGMA * L / e) - 1).max()),
        "ux left": float(np.abs(u[left, 0]).max()),
        "ux field": float(np.abs(u[:, 0] - SIGMA * x / e).max() / (SIGMA * L / e)),
        "uy field": float(np.abs(u[:, 1] + nu * SIGMA * y / e).max() / (nu * SIGMA * H / e)),
        "nodes": float(len(used)),
    }


def assert_exact(err: dict[str, float]) -> None:
    assert err["sxx"] <= RTOL, err
    assert err["syy, szz, sxy"] <= RTOL, err
    assert err["ux right"] <= RTOL, err
    assert err["ux left"] == 0.0, err
    assert err["ux field"] <= RTOL and err["uy field"] <= 10 * RTOL, err


@pytest.mark.parametrize("load", ["dload", "cload"])
@pytest.mark.parametrize("name", list(MESHES))
def test_calculix_plate_in_tension(ccx, tmp_path, name, load):
    m = cadquad.mesh(PLATE, **MESHES[name])
    out = run_ccx(ccx, tmp_path, m, load=load, element="CPS4")
    assert_exact(errors_vs_exact(m, out))


def test_calculix_plane_strain(ccx, tmp_path):
    m = cadquad.mesh(PLATE, **MESHES["fan_distorted"])
    out = run_ccx(ccx, tmp_path, m, element="CPE4")
    assert_exact(errors_vs_exact(m, out, plane_strain=True))


@pytest.mark.parametrize(("kind", "element"), [("quad8", "CPS8"), ("triangle6", "CPS6")])
def test_calculix_second_order(ccx, tmp_path, kind, element):
    m = elevated(cadquad.mesh(PLATE, **MESHES["fan_distorted"]), kind)
    out = run_ccx(ccx, tmp_path, m, element=element)
    assert_exact(errors_vs_exact(m, out))


def test_calculix_second_order_of_unordered_sets(ccx, tmp_path):
    # A node set given in no order along its side (as np.unique of its edges makes it)
    # must still get its mid-edge nodes from second_order: before, only chains did, so
    # the support on N_left held the corners alone and sigma_xx was off by 63 %.
    m = cadquad.mesh(PLATE, **MESHES["fan_distorted"])
    rng = np.random.default_rng(7)
    shuffled = {k: rng.permutation(np.unique(e)) for k, e in m.edge_sets.items()}
    q8 = replace(m, point_sets=shuffled).second_order("quad8")
    for k, e in m.edge_sets.items():
        assert len(q8.point_sets[k]) == len(np.unique(e)) + len(e)
    out = run_ccx(ccx, tmp_path, q8, element="CPS8")
    assert_exact(errors_vs_exact(q8, out))


def test_calculix_shell_edge_surface(ccx, tmp_path):
    # CalculiX expands S4 into C3D8I bricks, exact for a constant stress on parallelograms
    # only, so the shell runs on the rotated grid; it checks the CalculiX shell edge labels S3..S6.
    m = grid(dim=3)
    out = run_ccx(ccx, tmp_path, m, element="S4")
    assert_exact(errors_vs_exact(m, out))


# -- every load type through every kind of written set (issue 11) ------------------------
#
# A plate with a hole, fixed at the hole (the node set of a closed curved edge), loaded on
# one outer side: the total reaction at the hole (*NODE PRINT, TOTALS=ONLY) must balance
# the load exactly, whatever the mesh. A node listed twice in the hole's set adds its
# reaction twice (the seam node read 4.5 % high); a surface that shares its name with an
# element set takes no load at all in CalculiX (zero reaction, exit status 0).

PULL = 10.0  # pressure magnitude; *DSLOAD / *DLOAD with P = -PULL pull on the side
FORCE = 1.5  # *CLOAD per node of the loaded side, in x
HOLED = dict(width=10.0, height=4.0, radius=1.0)
MODELS_CAD = Path(__file__).resolve().parent.parent / "models" / "cad"


def holed_plate(placement: str) -> tuple[object, np.ndarray]:
    """A 10 x 4 rectangle with a radius 1 hole at its centre, as a build123d face: in the
    x-y plane (outward normal +z), in it with normal -z (its quads clockwise in x-y),
    or tilted out of it; and the direction of its long axis (the pulled side's outward
    normal)."""
    import build123d as bd

    face = bd.Rectangle(HOLED["width"], HOLED["height"]) - bd.Circle(HOLED["radius"])
    if placement == "xy":
        return face, np.array([1.0, 0.0, 0.0])
    if placement == "-z":
        return bd.Plane.XY.reverse() * face, np.array([1.0, 0.0, 0.0])
    rot = bd.Rot(30, 0, 20)
    return rot * face, np.array(tuple((rot * bd.Pos(1, 0, 0)).position))


def hole_and_side(m: cadquad.QuadMesh, axis: np.ndarray, radius: float, centre=(0.0, 0.0, 0.0)):
    """The CAD edge names of the hole (every node at ``radius`` from ``centre``) and of the
    outer side farthest along ``axis``."""
    xyz = np.column_stack([m.points, np.zeros(len(m.points))]) if m.points.shape[1] == 2 else m.points
    edges = [k for k in m.edge_sets if k.startswith("edge_")]
    dist = {k: np.linalg.norm(xyz[m.point_sets[k]] - centre, axis=1) for k in edges}
    hole = [k for k in edges if np.allclose(dist[k], radius, rtol=1e-9)]
    assert len(hole) == 1, hole
    side = max(edges, key=lambda k: float(xyz[m.point_sets[k]].mean(axis=0) @ axis))
    return hole[0], side


def total_reactions(
    ccx: str, folder: Path, mesh_file: str, *, shell: bool, fixed: str, load: str, elements: str = "EALL"
) -> np.ndarray:
    """Run ccx on an analysis deck around ``mesh_file`` (in ``folder``): the section on
    element set ``elements``, ``fixed`` held in x, y and z, ``load`` applied; return the
    total reaction force over ``fixed``."""
    section = "*SHELL SECTION" if shell else "*SOLID SECTION"
    (folder / "job.inp").write_text(
        f"*INCLUDE, INPUT={mesh_file}\n*MATERIAL, NAME=STEEL\n*ELASTIC\n{E!r}, {NU!r}\n"
        f"{section}, ELSET={elements}, MATERIAL=STEEL\n{T!r}\n*STEP\n*STATIC\n*BOUNDARY\n{fixed}, 1, 3, 0.\n"
        f"{load}*NODE PRINT, NSET={fixed}, TOTALS=ONLY\nRF\n*END STEP\n"
    )
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run([ccx, "-i", "job"], cwd=folder, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and "*ERROR" not in r.stdout, r.stdout[-3000:] + r.stderr
    dat = (folder / "job.dat").read_text()
    found = re.search(rf"total force \(fx,fy,fz\) for set {fixed.upper()} and time.*\n\s*\n(.*)\n", dat)
    assert found, dat[:2000]
    return np.array(found[1].split(), dtype=float)


def loads_on(side: str, m: cadquad.QuadMesh) -> dict[str, tuple[str, float]]:
    """Each load type on CAD edge ``side``: the deck lines and the total force's size
    along the side's outward normal (pressure x side length x thickness; CLOAD per node)."""
    e = m.edge_sets[side]
    length = float(np.linalg.norm(m.points[e[:, 1]] - m.points[e[:, 0]], axis=1).sum())
    return {
        "dsload": (f"*DSLOAD\nS_{side}, P, {-PULL!r}\n", PULL * length * T),
        "dload": (f"*DLOAD\nS_{side}, P, {-PULL!r}\n", PULL * length * T),
        "cload": (f"*CLOAD\nN_{side}, 1, {FORCE!r}\n", FORCE * len(m.point_sets[side])),
    }


def assert_balances(reaction: np.ndarray, want: np.ndarray) -> None:
    assert np.abs(reaction - want).max() <= RTOL * np.linalg.norm(want), (reaction, want)


@pytest.mark.parametrize(
    ("placement", "order", "options", "element"),
    [
        ("xy", "quad", {}, "CPS4"),
        ("xy", "quad8", {}, "CPS8"),
        ("-z", "quad", {}, "CPS4"),  # clockwise in x-y: written mirrored
        ("-z", "quad8", {}, "CPS8"),
        ("xy", "quad", dict(element="S4"), "S4"),  # a flat mesh as shells, on request
        ("xy", "quad8", dict(element="S8"), "S8"),
        ("tilted", "quad", {}, "S4"),
        ("tilted", "quad8", {}, "S8"),
    ],
)
def test_calculix_loads_through_every_set(ccx, tmp_path, placement, order, options, element):
    shape, axis = holed_plate(placement)
    m = cadquad.mesh(shape, size=0.5)
    m = m if order == "quad" else m.second_order(order)
    hole, side = hole_and_side(m, axis, HOLED["radius"])
    m.write(tmp_path / "mesh.inp", **options)  # the public API, default dialect
    assert f"*ELEMENT, TYPE={element}, ELSET=EALL" in read_deck(tmp_path / "mesh.inp")
    for load, (lines, size) in loads_on(side, m).items():
        shell = element[0] == "S"  # the section on the face's element set: E_face_0
        got = total_reactions(
            ccx, tmp_path, "mesh.inp", shell=shell, fixed=f"N_{hole}", load=lines, elements="E_face_0"
        )
        direction = np.array([1.0, 0.0, 0.0]) if load == "cload" else axis
        assert_balances(got, -size * direction)


def test_calculix_same_name_surface_takes_no_load(ccx, tmp_path):
    # Why the prefixes: the deck as cadquad wrote it before, ELSET edge_3 and SURFACE edge_3.
    shape, axis = holed_plate("xy")
    m = cadquad.mesh(shape, size=1.0)
    hole, side = hole_and_side(m, axis, HOLED["radius"])
    m.write(tmp_path / "mesh.inp")
    lines, size = loads_on(side, m)["dsload"]
    assert_balances(
        total_reactions(ccx, tmp_path, "mesh.inp", shell=False, fixed=f"N_{hole}", load=lines), -size * axis
    )
    old = (tmp_path / "mesh.inp").read_text().replace("ELSET=E_", "ELSET=").replace("NAME=S_", "NAME=")
    (tmp_path / "old.inp").write_text(old)
    got = total_reactions(
        ccx, tmp_path, "old.inp", shell=False, fixed=f"N_{hole}", load=lines.replace(f"S_{side}", side)
    )
    assert np.abs(got).max() < 1e-9 * size  # silently nothing


def test_calculix_takes_names_of_80_characters(ccx, tmp_path):
    shape, axis = holed_plate("xy")
    m = cadquad.mesh(shape, size=1.0)
    hole, side = hole_and_side(m, axis, HOLED["radius"])
    long = "s" * 78  # N_ / S_ + 78 = 80 characters, Abaqus' and CalculiX's limit
    m2 = cadquad.QuadMesh(
        m.points,
        m.quads,
        point_sets={"hole": m.point_sets[hole], long: m.point_sets[side]},
        edge_sets={long: m.edge_sets[side]},
    )
    m2.write(tmp_path / "mesh.inp")
    for load, (lines, size) in loads_on(side, m).items():
        lines = lines.replace(side, long)
        got = total_reactions(ccx, tmp_path, "mesh.inp", shell=False, fixed="N_hole", load=lines)
        assert_balances(got, -size * (np.array([1.0, 0.0, 0.0]) if load == "cload" else axis))
    with pytest.raises(errors.FormatError, match="at most 78 characters"):
        cadquad.QuadMesh(m.points, m.quads, edge_sets={long + "s": m.edge_sets[side]}).write(
            tmp_path / "x.inp"
        )


def outward(m: cadquad.QuadMesh, side: str) -> np.ndarray:
    """The outward unit normal, in the face's plane, of a straight side on the convex hull."""
    p = m.points if m.points.shape[1] == 3 else np.column_stack([m.points, np.zeros(len(m.points))])
    q = p[m.quads]
    normal = np.cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1]).sum(axis=0)
    ends = p[m.edge_sets[side]]
    t = (ends[:, 1] - ends[:, 0]).sum(axis=0)
    n = np.cross(t, normal)
    n /= np.linalg.norm(n)
    return n if (ends.mean(axis=(0, 1)) - p.mean(axis=0)) @ n > 0 else -n


@pytest.mark.parametrize(
    ("model", "extra", "element", "radius"),
    [
        ("fillet_sketch", [], "CPS4", 8.0),  # one face in the x-y plane: plane stress
        ("fillet_sketch", ["--second-order", "quad8"], "CPS8", 8.0),
        ("fillet_sketch", ["--element", "S4"], "S4", 8.0),
        ("tilted_face", [], "S4", 5.0),  # out of the x-y plane: shells
        ("tilted_face", ["--second-order", "quad8"], "S8", 5.0),
    ],
)
def test_calculix_loads_on_a_cli_deck(ccx, tmp_path, model, extra, element, radius):
    from cadquad.cli import main

    out = tmp_path / "part.inp"
    step = MODELS_CAD / f"{model}.step"
    assert main(["mesh", str(step), "--size", "4", "-o", str(out), "--no-picture", "-q", *extra]) == 0
    assert f"*ELEMENT, TYPE={element}, ELSET=EALL" in read_deck(out)
    back = cadquad.read(out)  # the deck's sets under the mesh's own names
    m = cadquad.mesh(step, size=4.0)
    assert sorted(back.point_sets) == sorted(m.point_sets) and sorted(back.edge_sets) == sorted(m.edge_sets)
    xyz = (
        back.points
        if back.points.shape[1] == 3
        else np.column_stack([back.points, np.zeros(len(back.points))])
    )
    along = {k: xyz[np.unique(back.point_sets[k])] for k in back.edge_sets if k.startswith("edge_")}

    def full_circle(p: np.ndarray) -> bool:  # equally spaced all round: their mean is the centre
        return len(p) > 3 and np.allclose(np.linalg.norm(p - p.mean(axis=0), axis=1), radius, rtol=1e-9)

    def straight(p: np.ndarray) -> bool:
        return np.linalg.matrix_rank(p - p[0], tol=1e-9 * radius) == 1

    holes = [k for k, p in along.items() if full_circle(p)]
    assert len(holes) == 1, holes
    # Pulled: the longest straight CAD edge (one on the outline's convex hull).
    side = max((k for k, p in along.items() if straight(p)), key=lambda k: np.ptp(along[k], axis=0).max())
    for load, (lines, size) in loads_on(side, back).items():
        got = total_reactions(
            ccx, tmp_path, out.name, shell=element[0] == "S", fixed=f"N_{holes[0]}", load=lines
        )
        assert_balances(got, -size * (np.array([1.0, 0.0, 0.0]) if load == "cload" else outward(back, side)))
