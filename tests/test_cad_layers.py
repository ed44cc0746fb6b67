"""``layers=`` on CAD faces (issue 14): rows of quads along the loops of every face the
pieces mesh, conforming with the neighbouring faces, rows cut short named by face."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import cadquad

bd = pytest.importorskip("build123d")


def _plate(rng: np.random.Generator) -> tuple[object, float, float]:
    """A 40 x 30 plate with a hole of random radius at the origin and a smaller one
    beside it; and the hole's radius and a size."""
    r = float(rng.uniform(3.5, 6.0))
    plate = bd.Box(40, 30, 3) - bd.Cylinder(r, 3) - bd.Pos(13, 8, 0) * bd.Cylinder(2.5, 3)
    return plate, r, float(rng.uniform(0.7, 1.6))


def _mesh(shape, **kw) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the holes' cylinders are not planar: not meshed
        return cadquad.mesh(shape, **kw)


def _first_ring_depths(m: cadquad.QuadMesh, face: str, r: float) -> np.ndarray:
    """How far from the hole of radius ``r`` the nodes one quad edge in from it lie."""
    q = m.quads[m.cell_sets[face]]
    rad = np.hypot(m.points[:, 0], m.points[:, 1])
    on = np.abs(rad - r) < 0.02 * r
    e = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    e = np.concatenate([e, e[:, ::-1]])
    inner = np.unique(e[on[e[:, 0]] & ~on[e[:, 1]], 1])
    return rad[inner] - r


@pytest.mark.parametrize("seed", range(8))
def test_rows_ring_the_hole_of_a_cad_face(seed):
    shape, r, h = _plate(np.random.default_rng(seed))
    m = _mesh(shape, size=h, layers=2).validate()
    flat = _mesh(shape, size=h).validate()
    top = "face_2"
    assert m.cad.face_schemes[m.cad.faces.index(top)] == "pieces"
    # With rows the nodes next to the hole lie on a ring (one depth); the pieces alone
    # put them anywhere between the hole and a size away.
    ring, loose = _first_ring_depths(m, top, r), _first_ring_depths(flat, top, r)
    assert np.ptp(ring) < 0.3 * h, (np.ptp(ring) / h, m.info.fallbacks)
    assert np.ptp(ring) < 0.75 * np.ptp(loose)
    # Still conforming: every mesh edge of a CAD edge shared by two meshed faces is a
    # side of a quad of each.
    assert len(m.quads) > len(flat.quads)
    for name, pairs in m.edge_sets.items():
        faces = [f for f in m.cad.faces if np.isin(pairs, m.quads[m.cell_sets[f]]).all(axis=1).all()]
        assert faces, name


def test_rows_cut_short_are_named_by_face():
    shape, _, _ = _plate(np.random.default_rng(0))
    m = _mesh(shape, size=1.5, layers=3)
    cut = [f.why for f in m.info.fallbacks if "layers-cut" in f.why]
    assert cut, m.info.fallbacks
    assert all(w.split(": ")[1].startswith("face_") for w in cut), cut
    assert {w.split(": ")[1] for w in cut} <= set(m.cad.faces)


def test_structured_cad_faces_need_no_rows():
    box = _mesh(bd.Box(4, 3, 2), size=0.5, layers=2).validate()
    same = _mesh(bd.Box(4, 3, 2), size=0.5)
    assert set(box.cad.face_schemes) == {"grid"}
    np.testing.assert_array_equal(box.quads, same.quads)
    np.testing.assert_array_equal(box.points, same.points)
    assert not box.info.fallbacks


def test_rows_on_a_conformed_assembly_name_the_original_faces():
    plate = bd.Box(40, 30, 3) - bd.Cylinder(5, 3)
    pair = bd.Compound([plate, bd.Pos(12, 0, 3.5) * bd.Box(8, 8, 4)])
    m = _mesh(pair, size=1.5, layers=3, conform=True).validate()
    assert m.cad.conformed
    for f in m.info.fallbacks:
        named = f.why.split(": ")[1]
        assert named.startswith(("face_", "a part of face_", "the part face_")), f.why


def test_the_cli_takes_layers_for_a_cad_part(tmp_path):
    import subprocess
    import sys

    meshio = pytest.importorskip("meshio")
    shape, _, _ = _plate(np.random.default_rng(3))
    step = tmp_path / "plate.step"
    bd.export_step(shape, str(step))
    out = tmp_path / "plate.inp"
    run = [
        sys.executable,
        "-m",
        "cadquad",
        "mesh",
        str(step),
        "--size",
        "1.2",
        "--no-picture",
        "-o",
        str(out),
    ]
    rows = subprocess.run([*run, "--layers", "2"], capture_output=True, text=True)
    assert rows.returncode == 0, rows.stderr
    got = sum(len(c.data) for c in meshio.read(out).cells if c.type == "quad")
    m = _mesh(step, size=1.2, layers=2)
    assert got == len(m.quads) != len(_mesh(step, size=1.2).quads)
    # The rows cut short are shown, as the mesh records them (before: not at all).
    assert m.info.fallbacks
    assert all(f"fallback: {f}" in rows.stdout for f in m.info.fallbacks), rows.stdout
    bad = subprocess.run([*run, "--layers", "-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "layers must be" in bad.stderr
