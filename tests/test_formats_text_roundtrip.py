"""Coordinates written by cadquad's text writers, read back by the real readers.

OBJ must come back bit for bit through meshio, trimesh (``process=False``) and
:func:`cadquad.read`, PLY (ASCII and binary) through trimesh and numpy; an Abaqus / CalculiX deck
must give every coordinate in at most 20 characters (CalculiX reads no more),
exactly where its shortest text fits and else correctly rounded to at least 14
significant digits. Meshes are thin, huge, tiny, far off, with columns of very
different magnitude, negative, integer-valued, next to powers of ten. Then real
CalculiX runs: each element's volume as ``ccx`` computes it from the coordinates
it read equals the quad's area times the thickness.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
import warnings
from decimal import Decimal
from functools import cache
from pathlib import Path

import meshio
import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cadquad

# -- meshes ----------------------------------------------------------------------------


def grid_mesh(x: np.ndarray, y: np.ndarray, z: np.ndarray | None = None) -> cadquad.QuadMesh:
    """A structured mesh whose node (i, j) is at ``(x[i, j], y[i, j], z[i, j])``."""
    nx, ny = x.shape[0] - 1, x.shape[1] - 1
    idx = np.arange(x.size).reshape(x.shape)
    q = np.column_stack(
        [idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()]
    )
    cols = [x.ravel(), y.ravel()] + ([] if z is None else [z.ravel()])
    assert q.shape == (nx * ny, 4)
    return cadquad.QuadMesh(np.column_stack(cols), q)


@cache
def eight_sided(n: int) -> cadquad.QuadMesh:
    return cadquad.mesh("eight_sided", divisions=n)


@st.composite
def meshes(draw) -> cadquad.QuadMesh:
    kind = draw(
        st.sampled_from(["thin", "huge", "tiny", "far", "mixed", "integers", "powers_of_ten", "meshed"])
    )
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    dim = draw(st.sampled_from([2, 3]))
    nx, ny = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    u, v = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="ij")
    unit = [u + rng.uniform(-0.3, 0.3, u.shape) / nx, v + rng.uniform(-0.3, 0.3, v.shape) / ny]
    unit.append(rng.uniform(-1, 1, u.shape) * draw(st.sampled_from([0.0, 1.0])))  # z, maybe all zero
    sign = rng.choice([-1.0, 1.0], 3)
    mant = rng.uniform(1, 10, 3)
    if kind == "thin":  # aspect up to 1e6
        size = np.array([1.0, 10.0 ** -draw(st.floats(0, 6)), 1.0]) * mant
        offset = sign * rng.uniform(0, 3, 3)
    elif kind in ("huge", "tiny"):
        e = draw(st.floats(100, 150)) * (1 if kind == "huge" else -1)
        size = 10.0**e * mant
        offset = sign * size * rng.uniform(0, 3, 3)
    elif kind == "far":  # offset up to 1e9, element size down to 1e-3
        size = 10.0 ** -draw(st.floats(0, 3)) * mant * np.array([nx, ny, 1])
        offset = sign * 10.0 ** draw(st.floats(6, 9)) * mant
    elif kind == "mixed":  # each column its own magnitude
        size = 10.0 ** rng.uniform(-150, 150, 3)
        offset = sign * size * rng.uniform(0, 2, 3)
    elif kind == "integers":
        size = np.floor(10.0 ** rng.uniform(0, 15, 3))
        offset = sign * np.floor(10.0 ** rng.uniform(0, 15, 3))
    if kind == "meshed":
        m = eight_sided(draw(st.sampled_from([2, 4])))
        scale, off = 10.0 ** rng.uniform(-20, 20, 3), sign * 10.0 ** rng.uniform(-20, 20, 3)
        p = m.points * scale[:2] + off[:2]
        if dim == 3:
            p = np.column_stack([p, off[2] + scale[2] * m.points[:, 0] * unit[2].max()])
        return cadquad.QuadMesh(p, m.quads)
    if kind == "powers_of_ten":  # values on and next to 10**k: where log10 is off by one
        cols = []
        for _ in range(3):
            base = 10.0 ** rng.integers(-30, 30, u.shape).astype(np.float64) * rng.choice(
                [-1.0, 1.0], u.shape
            )
            steps = rng.integers(-3, 4, u.shape)
            cols.append(base + steps * np.spacing(base))
        return grid_mesh(*cols[:dim])
    cols = [offset[c] + size[c] * unit[c] for c in range(3)]
    if kind == "integers":
        cols = [np.round(c) for c in cols]
    return grid_mesh(*cols[:dim])


def lifted(p: np.ndarray) -> np.ndarray:
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def assert_bits_equal(got: np.ndarray, want: np.ndarray) -> None:
    """Same float64 values, bit for bit (the sign of zero too)."""
    got = np.ascontiguousarray(got, dtype=np.float64)
    want = np.ascontiguousarray(want, dtype=np.float64)
    assert got.shape == want.shape
    bad = got.view(np.uint64) != want.view(np.uint64)
    assert not bad.any(), (
        f"{int(bad.sum())} values differ; first: read {got[bad][0]!r}, wrote {want[bad][0]!r}"
    )


def check_inp(path: Path, want: np.ndarray) -> None:
    """Every coordinate field of the *NODE block in <= 20 characters, read back by
    meshio exactly where the shortest text fits 20, else correctly rounded to >= 14 digits."""
    text = path.read_text()
    node_lines = text.split("*NODE\n", 1)[1].split("\n*", 1)[0].splitlines()
    fields = np.array([ln.split(", ")[1:] for ln in node_lines])
    assert fields.shape == want.shape
    assert max(len(s) for s in fields.ravel()) <= 20
    got = meshio.read(path).points
    assert got.shape == want.shape
    fits = np.array([len(repr(float(v))) <= 20 for v in want.ravel()]).reshape(want.shape)
    assert_bits_equal(got[fits], want[fits])
    for s, v, g in zip(fields[~fits], want[~fits], got[~fits], strict=True):
        assert g == float(s)
        if g == v:
            continue
        digits = Decimal(s).as_tuple().digits
        assert len(digits) >= 14 or digits[-1] == 0 or len(s) < 20, (s, repr(v))
        # Correctly rounded from v's exact binary value, to the digits that were kept.
        assert any(Decimal(s) == Decimal(f"{v:.{p - 1}e}") for p in range(len(digits), 18)), (s, repr(v))


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(m=meshes())
def test_text_files_read_back_exactly(m, tmp_path_factory):
    d = tmp_path_factory.mktemp("rt")
    want = lifted(m.points)
    m.write(d / "m.obj")
    back = cadquad.read(d / "m.obj")
    assert_bits_equal(lifted(back.points), want)
    assert np.array_equal(back.quads, m.quads)
    assert_bits_equal(meshio.read(d / "m.obj").points, want)
    assert_bits_equal(trimesh.load(d / "m.obj", process=False).vertices, want)
    # meshio's PLY reader cannot take the face property "quad" after the vertex list.
    for encoding in ("ascii", "binary"):
        f = d / f"{encoding}.ply"
        m.write(f, encoding=encoding)
        assert_bits_equal(trimesh.load(f, process=False).vertices, want)
    body = (d / "ascii.ply").read_bytes().split(b"end_header\n")[1]
    assert_bits_equal(np.loadtxt(io.BytesIO(body), max_rows=len(want), ndmin=2), want)
    m.write(d / "m.inp")
    check_inp(d / "m.inp", want)


def test_issue_11_shifted_box_reads_back(tmp_path):
    """The user's reproduction: a 1000 x 10 x 1 box moved to x = 1000 came back off by
    about 1.5e3 (an int64 overflow in the old fixed-point formatter), with only a
    numpy warning."""
    import build123d as bd

    m = cadquad.mesh(bd.Pos(1000, 0, 0) * bd.Box(1000, 10, 1), size=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning either
        m.write(tmp_path / "x.inp")
        m.write(tmp_path / "x.obj")
    assert_bits_equal(cadquad.read(tmp_path / "x.obj").points, m.points)
    assert_bits_equal(meshio.read(tmp_path / "x.obj").points, m.points)
    check_inp(tmp_path / "x.inp", m.points)
    got = meshio.read(tmp_path / "x.inp").points
    assert np.abs(got - m.points).max() <= 1e-17  # the only inexact values are below 0.1 in size


def test_ply_ascii_is_text_and_exact(tmp_path):
    m = cadquad.QuadMesh([[0.1, -2e-300], [1e16, 0.0], [1.5, 1 / 3], [-0.0, 7.0]], [[0, 1, 2, 3]])
    m.write(tmp_path / "m.ply", encoding="ascii")
    body = (tmp_path / "m.ply").read_text().split("end_header\n")[1].splitlines()
    assert body[:4] == ["0.1 -2e-300 0.0", "1e+16 0.0 0.0", "1.5 0.3333333333333333 0.0", "-0.0 7.0 0.0"]
    assert body[4:] == ["3 0 1 2 0", "3 0 2 3 0"] or body[4:] == ["3 0 1 3 0", "3 1 2 3 0"]


# -- real CalculiX runs -----------------------------------------------------------------

THICKNESS = 1.0


@pytest.fixture(scope="module")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail("CalculiX's 'ccx' is not on PATH (apt-get install -y calculix-ccx); these tests must run")
    return exe


def element_volumes(ccx: str, folder: Path, m: cadquad.QuadMesh) -> np.ndarray:
    """Write ``m``, run a static step with every node held, return ccx's EVOL per element."""
    shell = m.points.shape[1] == 3
    m.write(folder / "mesh.inp", dialect="calculix")
    section = "*SHELL SECTION" if shell else "*SOLID SECTION"
    (folder / "run.inp").write_text(
        "*INCLUDE, INPUT=mesh.inp\n"
        f"*NSET, NSET=NALL, GENERATE\n1, {len(m.points)}, 1\n"
        "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000.0, 0.3\n"
        f"{section}, ELSET=EALL, MATERIAL=STEEL\n{THICKNESS!r}\n"
        f"*BOUNDARY\nNALL, 1, {6 if shell else 2}, 0.\n"
        "*STEP\n*STATIC\n*EL PRINT, ELSET=EALL\nEVOL\n*END STEP\n"
    )
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run([ccx, "-i", "run"], cwd=folder, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0 and "*ERROR" not in r.stdout, r.stdout[-3000:] + r.stderr
    dat = (folder / "run.dat").read_text()
    found = re.search(r"^ volume \(element, volume\).*\n\n((?:[ \t]+\d.*\n?)+)", dat, re.M)
    assert found, dat[:2000]
    # Fortran drops the E of a three-digit exponent: 5.000000+238.
    rows = re.sub(r"(\d)([-+]\d{3})\b", r"\1E\2", found[1])
    table = np.loadtxt(io.StringIO(rows), ndmin=2)
    assert np.array_equal(table[:, 0], np.arange(1, len(m.quads) + 1))
    return table[:, 1]


def quad_areas(m: cadquad.QuadMesh) -> np.ndarray:
    """Areas of planar quads: half the cross product of the diagonals, about node 0."""
    c = lifted(m.points)[m.quads]
    c = c - c[:, :1]
    scale = np.abs(c).max(axis=(1, 2))[:, None]  # so that a 1e120 part does not overflow
    c = c / scale[:, :, None]
    return 0.5 * np.linalg.norm(np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1]), axis=1) * scale[:, 0] ** 2


def assert_ccx_volumes(ccx: str, folder: Path, m: cadquad.QuadMesh) -> None:
    vol = element_volumes(ccx, folder, m)
    want = quad_areas(m) * THICKNESS
    np.testing.assert_allclose(vol, want, rtol=1e-6)  # ccx prints 7 digits


def test_calculix_reads_the_issue_part(ccx, tmp_path):
    """The shifted box of issue 11 (coarser, for speed; the same coordinates' sizes) as
    S4 shells: ccx expands each into a brick whose volume is area x thickness."""
    import build123d as bd

    m = cadquad.mesh(bd.Pos(1000, 0, 0) * bd.Box(1000, 10, 1), size=5)
    assert np.abs(m.points[:, 0]).max() == 1500 and np.abs(m.points[:, 2]).max() == 0.5
    assert_ccx_volumes(ccx, tmp_path, m)


def test_calculix_reads_a_plate_far_off(ccx, tmp_path):
    o = 1e6
    m = cadquad.mesh([(o, o), (o + 20, o), (o + 20, o + 8), (o, o + 6)], size=1.0)
    assert_ccx_volumes(ccx, tmp_path, m)


def test_calculix_reads_a_tiny_part(ccx, tmp_path):
    """1e-6 across, about the origin: every coordinate needs exponent notation and most
    more than 20 characters, so ccx gets the compact, rounded form."""
    m = cadquad.mesh([(-4e-7, -3e-7), (6e-7, -3e-7), (5e-7, 4e-7), (-3e-7, 5e-7)], size=1e-7)
    m.write(tmp_path / "probe.inp")
    text = (tmp_path / "probe.inp").read_text()
    assert re.search(r", -\d\.\d{13}e-0\d,", text)  # 20 characters, the exponent last
    assert_ccx_volumes(ccx, tmp_path, m)


def test_calculix_reads_a_huge_part(ccx, tmp_path):
    """1e120 across: three-digit exponents, written without their '+' where 20
    characters would not hold the digits otherwise."""
    u = cadquad.mesh(
        [(0, 0), (3, 0), (3, 1.7), (0, 1.3)], divisions=4, scheme="fan", interior_point=(1.3, 0.4)
    )
    m = cadquad.QuadMesh((u.points - [2.1, 0.9]) * 1e120, u.quads)
    m.write(tmp_path / "probe.inp")
    assert re.search(r", -?\d\.\d+e1\d\d,", (tmp_path / "probe.inp").read_text())
    assert_ccx_volumes(ccx, tmp_path, m)


@pytest.mark.parametrize(
    ("ext", "match"),
    [
        ("obj", r"1 non-finite value\(s\) in column 1; first: inf at row 2"),
        ("ply", r"1 non-finite value\(s\) in column 1; first: inf at row 2"),
        ("inp", r"1 node\(s\) with non-finite coordinates, first node 3"),  # the deck writer's own check
    ],
)
def test_non_finite_coordinates_are_refused_and_nothing_is_written(tmp_path, ext, match):
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, np.inf], [0.0, 1.0]])
    options = {"encoding": "ascii"} if ext == "ply" else {}
    with pytest.raises(cadquad.errors.FormatError, match=match):
        cadquad.QuadMesh(p, [[0, 1, 2, 3]]).write(tmp_path / f"m.{ext}", **options)
    assert os.listdir(tmp_path) == []
