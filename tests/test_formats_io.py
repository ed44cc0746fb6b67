"""Writing and reading: OBJ through real readers (meshio, trimesh), pictures, atomic writes."""

import os
import subprocess
import sys

import meshio
import numpy as np
import pytest
import trimesh

import cadquad
from cadquad import errors, formats


@pytest.fixture
def m():
    return cadquad.mesh("eight_sided", divisions=6)


def test_obj_round_trip_through_cadquad(m, tmp_path):
    f = tmp_path / "m.obj"
    m.write(f)
    back = cadquad.read(f)
    assert np.array_equal(back.quads, m.quads)
    # 18 significant digits for the largest coordinate (1.0 here): exact within a
    # factor ten of it, within 5e-18 of it below that.
    np.testing.assert_allclose(back.points, m.points, rtol=0, atol=1e-17)
    big = np.abs(m.points) >= 0.1
    assert np.array_equal(back.points[big], m.points[big])


def test_obj_read_by_meshio_keeps_quads(m, tmp_path):
    f = tmp_path / "m.obj"
    m.write(f)
    mm = meshio.read(f)
    assert [c.type for c in mm.cells] == ["quad"]
    assert np.array_equal(mm.cells[0].data, m.quads)
    np.testing.assert_allclose(mm.points[:, :2], m.points, rtol=0, atol=1e-17)
    assert np.all(mm.points[:, 2] == 0)


def test_obj_read_by_trimesh(m, tmp_path):
    f = tmp_path / "m.obj"
    m.write(f)
    tm = trimesh.load(f, process=False)
    assert len(tm.vertices) == len(m.points)
    assert len(tm.faces) == 2 * len(m.quads)  # trimesh splits each quad in two
    assert np.isclose(tm.area, m.area, rtol=1e-12)


def test_pictures(m, tmp_path):
    m.write(tmp_path / "m.png")
    m.write(tmp_path / "m.svg")
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in (tmp_path / "m.svg").read_text()[:500]


def test_unknown_extension_lists_the_formats(m, tmp_path):
    with pytest.raises(
        errors.FormatError, match=r"extension '.xyz'; known formats: .*gmsh \(.msh\).*obj \(.obj\).*png"
    ):
        m.write(tmp_path / "m.xyz")
    with pytest.raises(errors.FormatError, match="unknown format 'dxf'"):
        m.write(tmp_path / "m.obj", format="dxf")
    assert os.listdir(tmp_path) == []


def test_missing_folder(m, tmp_path):
    with pytest.raises(errors.FormatError, match="does not exist"):
        m.write(tmp_path / "nope" / "m.obj")


def test_failed_write_leaves_nothing_and_keeps_the_old_file(m, tmp_path, monkeypatch):
    f = tmp_path / "m.obj"
    f.write_text("old contents\n")
    fmt = formats.known_formats()["obj"]

    def broken(mesh, path):
        with open(path, "w") as fh:
            fh.write("v 0 0 0\n")  # half a file ...
        raise OSError("disk full")

    monkeypatch.setitem(formats._FORMATS, "obj", formats.Format("obj", fmt.extensions, broken, fmt.reader))
    with pytest.raises(errors.FormatError, match=r"cannot write '.*m\.obj': disk full"):
        m.write(f)
    assert f.read_text() == "old contents\n"
    assert sorted(os.listdir(tmp_path)) == ["m.obj"]


def test_mesh_is_immutable(m):
    with pytest.raises(ValueError):
        m.points[0, 0] = 1.0
    with pytest.raises(ValueError):
        m.quads[0, 0] = 1
    with pytest.raises(TypeError):
        m.point_sets["side_0"] = np.array([0])
    with pytest.raises(AttributeError):
        m.divisions = 8


def test_user_arrays_are_copied_not_frozen():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    q = np.array([[0, 1, 2, 3]])
    mesh = cadquad.QuadMesh(p, q)
    p[0, 0] = 5.0  # the caller's array stays writable and the mesh is unaffected
    assert mesh.points[0, 0] == 0.0
    assert mesh.validate() is mesh


def test_validate_reports_problems():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [5.0, 5.0]])
    bad = cadquad.QuadMesh(p, np.array([[0, 3, 2, 1]]))  # clockwise, and node 4 unused
    with pytest.raises(
        errors.InvalidMeshError, match=r"1 unused node\(s\), first 4(.|\n)*not strictly convex"
    ):
        bad.validate()


def test_core_import_needs_only_numpy_and_shapely():
    code = (
        "import sys, cadquad; m = cadquad.mesh('eight_sided'); m.validate();"
        "print(sorted(x for x in ('matplotlib', 'meshio', 'trimesh', 'build123d', 'gmsh', 'scipy') if x in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_pictures_of_3d_meshes_are_projected(tmp_path):
    flat = cadquad.mesh("eight_sided", divisions=4)
    tilted = cadquad.QuadMesh(np.column_stack([flat.points, 0.5 * flat.points[:, 0]]), flat.quads)
    from cadquad.plot import view_coordinates

    v = view_coordinates(tilted.points)
    # A planar 3-D mesh is drawn in its own plane: lengths are kept.
    e = tilted.edges
    np.testing.assert_allclose(
        np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1),
        np.linalg.norm(tilted.points[e[:, 0]] - tilted.points[e[:, 1]], axis=1),
    )
    tilted.write(tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 1000


def test_obj_reader_takes_index_triples_and_refuses_what_it_cannot_hold(tmp_path):
    square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    (tmp_path / "a.obj").write_text(square + "vt 0 0\nf 1/1/1 2/2/2 3/3/3 -1/4/4\n")
    assert cadquad.read(tmp_path / "a.obj").quads.tolist() == [[0, 1, 2, 3]]
    (tmp_path / "b.obj").write_text(square + "v 2 0 0\nf 1 2 3 4\nf 2 5 3\n")
    with pytest.raises(errors.FormatError, match="face 1 has 3 vertices; cadquad reads quads only"):
        cadquad.read(tmp_path / "b.obj")
    (tmp_path / "c.obj").write_text("v 0 x 0\n")
    with pytest.raises(errors.FormatError, match="malformed OBJ"):
        cadquad.read(tmp_path / "c.obj")


def test_picture_title_names_the_element_type():
    import matplotlib

    matplotlib.use("Agg")
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads")
    assert "four-noded quadrilateral" in m.plot().get_title()
    q8 = m.second_order("quad8")
    assert (
        f"{len(q8.quads)} eight-noded quadrilateral elements & nodes = {len(q8.points)}"
        in q8.plot().get_title()
    )
    t6 = m.second_order("triangle6")
    assert f"{len(t6.elements)} six-noded triangular" in t6.plot().get_title()
