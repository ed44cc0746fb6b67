"""``layers=`` on CAD faces (issue 14): rows of quads along the loops of every face the
pieces mesh, conforming with the neighbouring faces, rows cut short named by face."""

from __future__ import annotations

import math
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


def _top(m: cadquad.QuadMesh) -> str:
    """The face set of the plate's top (the face of most quads at the largest z)."""
    z = m.points[:, 2].max()
    on = [f for f in m.cad.faces if np.allclose(m.points[m.quads[m.cell_sets[f]], 2], z)]
    return max(on, key=lambda f: len(m.cell_sets[f]))


def _hole_has_rows(m: cadquad.QuadMesh, face: str, centre, r: float, h: float) -> bool:
    """Whether the nodes one quad edge in from the hole lie on a ring (a row along it)."""
    shifted = m.points - np.r_[centre, 0.0]
    moved = cadquad.QuadMesh(shifted, m.quads, cell_sets=m.cell_sets)
    return bool(np.ptp(_first_ring_depths(moved, face, r)) < 0.3 * h)


def _cut(m: cadquad.QuadMesh) -> dict[str, int]:
    """The loops of the top with fewer rows than asked (``"hole 0": 1``, ...)."""
    out = {}
    for f in m.info.fallbacks:
        if "layers-cut" in f.why and " of " in f.why:
            loop, got = f.why.split(": ")[2], f.why.split(": ")[3].split(" of ")[0]
            out[loop] = int(got)
    return out


def test_the_bundled_plate_with_holes_gets_rows_around_its_holes():
    # A 5 mm ligament between each hole and a long side: rows from both sides do not
    # fit, but the holes' do (before: both taken back, no rows on the face at all).
    step = "models/cad/plate_with_holes.step"
    m = _mesh(step, size=2, layers=2).validate()
    top = _top(m)
    assert _cut(m) == {"the outer loop": 0}, m.info.fallbacks
    for x in (-35.0, 35.0):
        for y in (-20.0, 20.0):
            assert _hole_has_rows(m, top, (x, y), 5.0, 2.0)
    # At size 4 a hole's row (its 12 segments: 1.3 deep) leaves 3.7 of the 5 mm, under one
    # size (layer_gap) for the pieces between, the outer loop's (3.75 deep) 1.25 mm: the
    # rows end part-way there (row closure) and run along the rest (before: no rows).
    coarse = _mesh(step, size=4, layers=1).validate()
    assert "row 1 along" in " ".join(f.why for f in coarse.info.fallbacks)


def _random_plate(rng: np.random.Generator, rows: int):
    """A plate with 2 or 3 holes: each farther than ``rows + 1`` sizes from the plate's
    sides, one of them (the first) nearer than ``2 rows + 1`` sizes (rows from both sides
    do not fit), the holes ``2 rows + 2`` sizes apart or more; and the holes (centre,
    radius, clearance to the sides) and the size."""
    h = float(rng.uniform(0.8, 1.4))
    w, d = float(rng.uniform(40, 55)), float(rng.uniform(28, 36))
    holes = []
    while len(holes) < int(rng.integers(2, 4)):  # a loop over holes placed (rejection)
        r = float(rng.uniform(2.0, 4.0))
        if not holes:  # the first near the side y = -d / 2
            c_out = float(rng.uniform(rows + 1.2, 2 * rows + 0.8)) * h
            centre = (float(rng.uniform(-w / 4, w / 4)), -d / 2 + r + c_out)
        else:
            centre = (float(rng.uniform(-w / 2 + r, w / 2 - r)), float(rng.uniform(-d / 2 + r, d / 2 - r)))
            c_out = min(w / 2 - abs(centre[0]), d / 2 - abs(centre[1])) - r
            if c_out < (rows + 1.2) * h:
                continue
        if all(math.dist(centre, c) - r - q > (2 * rows + 2) * h for c, q, _ in holes):
            holes.append((centre, r, c_out))
    plate = bd.Box(w, d, 3)
    for (x, y), r, _ in holes:  # a loop over holes
        plate = plate - bd.Pos(x, y, 0) * bd.Cylinder(r, 3)
    return plate, holes, h


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("rows", [1, 2])
def test_rows_where_the_clearance_allows_on_random_plates(seed, rows):
    shape, holes, h = _random_plate(np.random.default_rng(100 + seed), rows)
    m = _mesh(shape, size=h, layers=rows).validate()
    # A hole more than rows + 1 sizes from every other loop gets rows: of a close pair,
    # one gives way, not both (the rows made, as the mesh records them per loop).
    cut = _cut(m)
    assert not any(k.startswith("hole") and got == 0 for k, got in cut.items()), (cut, holes, h)
    assert "none could be made" not in " ".join(f.why for f in m.info.fallbacks)
    # A hole more than 2 rows + 1 sizes from every loop gets all its rows: only those
    # nearer can be cut short.
    near = sum(c < (2 * rows + 1) * h for _, _, c in holes)
    assert sum(k.startswith("hole") for k in cut) <= near, (cut, holes, h)


def test_of_two_close_loops_one_gives_way():
    from cadquad.schemes.pieces.closeness import take_back

    def back(pairs, proposed):
        return take_back(np.array(pairs, dtype=np.int64).reshape(-1, 2), set(proposed))

    assert back([(0, 1), (0, 2)], {0, 1, 2}) == [0]  # the outer loop near two holes
    assert back([(1, 2)], {0, 1, 2}) == [1]  # a tie: the lower
    assert back([(1, 1)], {0, 1}) == [1]  # close to itself (a slot's sides)
    assert back([(0, 1)], {1}) == [1]  # near a ring whose rows stopped
    assert back([(0, 1)], {2}) == []  # two old rings, as close before
    assert back([(0, 1), (1, 2), (2, 3)], {0, 1, 2, 3}) == [1, 2]
