"""Triangle formats (PLY, STL, glTF, GLB), the trimesh view, and STEP / BREP,
each read back by a real reader: ``trimesh.load`` and build123d's importers."""

import json
import math
from collections import Counter

import build123d as bd
import numpy as np
import pytest
import trimesh
from OCP.BRepCheck import BRepCheck_Analyzer

import cadquad
import cadquad._base.optional
import cadquad.formats.step as step
import cadquad.formats.trimesh_formats as tf
from cadquad import errors
from cadquad.formats.trimesh_formats import split_quads, to_trimesh
from cadquad.quadmesh import QuadMesh

FLOAT32_RTOL = 1e-6


# -- helpers ---------------------------------------------------------------------


def lifted(points):
    p = np.asarray(points, dtype=float)
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def triangle_areas(v, f):
    v = np.asarray(v, dtype=float)
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def planar_quad_areas(points, quads):
    c = lifted(points)[quads]
    return 0.5 * np.linalg.norm(np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1]), axis=1)


def quads_of_triangles(quads, triangles, n_points):
    """For each triangle, the quad holding its three nodes (an oracle independent
    of any stored map): match sorted node triples against the quads' four triples."""
    n = np.int64(n_points)

    def key(t):
        t = np.sort(t, axis=-1)
        return (t[..., 0] * n + t[..., 1]) * n + t[..., 2]

    subsets = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    qkeys = key(quads[:, subsets]).ravel()
    order = np.argsort(qkeys)
    tk = key(np.asarray(triangles))
    pos = np.searchsorted(qkeys[order], tk)
    pos = np.minimum(pos, len(qkeys) - 1)
    found = qkeys[order][pos] == tk
    assert found.all(), f"{int((~found).sum())} triangle(s) are not half of any quad"
    return order[pos] // 4


def second_order(m):
    """A quad8 mesh over ``m``: one mid-edge node per edge, appended to the points."""
    sides = m.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2)
    n = np.int64(len(m.points))
    keys = sides.min(axis=2) * n + sides.max(axis=2)
    edge_keys, inverse = np.unique(keys, return_inverse=True)
    a, b = edge_keys // n, edge_keys % n
    points = np.vstack([m.points, 0.5 * (m.points[a] + m.points[b])])
    elements = np.column_stack([m.quads, len(m.points) + inverse.reshape(-1, 4)])
    return QuadMesh(points=points, quads=m.quads, element_type="quad8", elements=elements)


def on_paraboloid(m):
    """``m`` lifted onto ``z = x^2 + y^2``: a 3-D mesh whose quads are not planar."""
    p = m.points
    return QuadMesh(points=np.column_stack([p, (p**2).sum(axis=1)]), quads=m.quads)


def half_bent(m):
    """``m`` lifted onto ``z = max(x, 0)^2``: flat for ``x <= 0``, curved beyond."""
    p = m.points
    return QuadMesh(points=np.column_stack([p, np.maximum(p[:, 0], 0.0) ** 2]), quads=m.quads)


def rotated(m, shift=(10.0, -20.0, 5.0)):
    """``m`` turned into a tilted plane in 3-D: planar quads, the same areas."""
    a, b = 0.7, -0.4
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    r = rz @ rx
    return QuadMesh(points=lifted(m.points) @ r.T + np.array(shift), quads=m.quads), r


@pytest.fixture(
    params=[("eight_sided", 4, "quads"), ("unit_square", 6, "quads"), ("triangle", 4, "fan")],
    ids=["eight_sided", "unit_square", "triangle_fan"],
)
def m(request):
    name, n, scheme = request.param
    return cadquad.mesh(name, divisions=n, scheme=scheme)


# -- the trimesh view --------------------------------------------------------------


def test_view_keeps_numbering_winding_and_map(m):
    tm = to_trimesh(m)
    assert isinstance(tm, trimesh.Trimesh)
    assert np.array_equal(tm.vertices, lifted(m.points))
    assert tm.faces.shape == (2 * len(m.quads), 3)
    qof = tm.metadata["quad_of_face"]
    assert qof.dtype == np.int64
    assert np.array_equal(qof, np.repeat(np.arange(len(m.quads)), 2))
    assert np.array_equal(quads_of_triangles(m.quads, tm.faces, len(m.points)), qof)
    assert np.all(tm.face_normals[:, 2] > 0.999999)  # +z for a CCW 2-D mesh
    assert tm.area == pytest.approx(m.area, rel=1e-12)
    per_quad = np.bincount(qof, weights=triangle_areas(tm.vertices, tm.faces))
    assert np.allclose(per_quad, planar_quad_areas(m.points, m.quads), rtol=1e-12, atol=0)


def test_view_cuts_along_the_shorter_diagonal():
    m = QuadMesh(points=[[0, 0], [2, 0], [3, 1], [0, 1], [4, 0], [4, 3]], quads=[[0, 1, 2, 3], [1, 4, 5, 2]])
    tri, _ = split_quads(m.points, m.quads)
    # Quad 0: |0-2|^2 = 10 > |1-3|^2 = 5, cut 1-3. Quad 1: |1-5|^2 = 13 > |4-2|^2 = 2, cut 4-2.
    assert tri.tolist() == [[1, 2, 3], [1, 3, 0], [4, 5, 2], [4, 2, 1]]
    square = QuadMesh(points=[[0, 0], [1, 0], [1, 1], [0, 1]], quads=[[0, 1, 2, 3]])
    assert split_quads(square.points, square.quads)[0].tolist() == [[0, 1, 2], [0, 2, 3]]  # tie: 0-2


def test_view_of_second_order_mesh_uses_corner_quads():
    lin = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    m2 = second_order(lin)
    assert m2.order == 2
    tm = to_trimesh(m2)
    assert len(tm.vertices) == len(m2.points) > len(lin.points)  # mid nodes kept, unused
    assert np.array_equal(tm.faces, to_trimesh(lin).faces)


def test_view_of_3d_mesh_keeps_points():
    m3 = on_paraboloid(cadquad.mesh("unit_square", divisions=4, scheme="quads"))
    tm = to_trimesh(m3)
    assert np.array_equal(tm.vertices, m3.points)
    c = m3.points[m3.quads]
    d02 = np.linalg.norm(c[:, 2] - c[:, 0], axis=1)
    d13 = np.linalg.norm(c[:, 3] - c[:, 1], axis=1)
    first = tm.faces[0::2]
    cut02 = (first[:, 0] == m3.quads[:, 0]) & (first[:, 2] == m3.quads[:, 2])
    assert np.array_equal(cut02, d02 <= d13)


# -- triangle formats through trimesh.load ----------------------------------------

# format -> (write options, keeps shared vertices, exact float64 coordinates)
TRIANGLE_FORMATS = {
    "obj": ({}, True, True),
    "ply": ({}, True, True),
    "ply_ascii": ({"encoding": "ascii"}, True, True),
    "stl": ({}, False, False),
    "glb": ({}, True, False),
    "gltf": ({}, True, False),
}


@pytest.mark.parametrize("fmt", list(TRIANGLE_FORMATS))
def test_triangle_formats_read_by_trimesh(m, tmp_path, fmt):
    options, shared, exact = TRIANGLE_FORMATS[fmt]
    ext = fmt.split("_")[0]
    f = tmp_path / f"m.{ext}"
    m.write(f, **options)
    assert [p.name for p in tmp_path.iterdir()] == [f.name]  # no .part or side files left
    back = trimesh.load(f, process=False, force="mesh")
    v, tri = np.asarray(back.vertices), np.asarray(back.faces)
    M, N = len(m.quads), len(m.points)
    assert len(tri) == 2 * M
    rtol = 1e-9 if exact else FLOAT32_RTOL
    scale = float(np.ptp(m.points, axis=0).max())
    if shared:
        assert len(v) == N
        if exact:
            assert np.array_equal(v, lifted(m.points))
        else:
            assert np.allclose(v, lifted(m.points), rtol=0, atol=FLOAT32_RTOL * scale)
        qof = quads_of_triangles(m.quads, tri, N)
    else:  # STL: three vertices of its own per triangle, in the view's face order
        assert len(v) == 3 * len(tri)
        view = to_trimesh(m)
        assert np.allclose(v[tri], view.vertices[view.faces], rtol=0, atol=FLOAT32_RTOL * scale)
        qof = view.metadata["quad_of_face"]
    if ext == "ply":  # the quad of each triangle is stored as a face property
        stored = np.ravel(back.metadata["_ply_raw"]["face"]["data"]["quad"])  # (F, 1) from ASCII
        assert np.array_equal(stored, qof)
    assert np.array_equal(np.bincount(qof, minlength=M), np.full(M, 2))
    areas = triangle_areas(v, tri)
    assert math.fsum(areas.tolist()) == pytest.approx(m.area, rel=rtol)
    assert np.allclose(np.bincount(qof, weights=areas), planar_quad_areas(m.points, m.quads), rtol=rtol * 10)
    # Winding survives: every triangle faces +z.
    n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    assert np.all(n[:, 2] > 0)


@pytest.mark.parametrize(
    ("writer", "file_type"),
    [(tf.write_ply, "ply"), (tf.write_stl, "stl"), (tf.write_glb, "glb"), (tf.write_gltf, "gltf")],
)
def test_writers_do_not_guess_the_type_from_the_suffix(tmp_path, writer, file_type):
    m = cadquad.mesh("six_sided", divisions=2, scheme="quads")
    f = tmp_path / ".m.part"  # what the atomic registry hands the writer
    writer(m, str(f))
    with open(f, "rb") as fh:
        back = trimesh.load(fh, file_type=file_type, process=False, force="mesh")
    assert len(back.faces) == 2 * len(m.quads)


def test_ply_of_3d_mesh_is_exact(tmp_path):
    m3 = on_paraboloid(cadquad.mesh("moin", divisions=4, scheme="quads"))
    m3.write(tmp_path / "m.ply")
    back = trimesh.load(tmp_path / "m.ply", process=False)
    assert np.array_equal(back.vertices, m3.points)
    assert np.array_equal(back.faces, to_trimesh(m3).faces)


def test_gltf_is_one_self_contained_file(tmp_path):
    m = cadquad.mesh("eight_sided", divisions=2, scheme="quads")
    m.write(tmp_path / "m.gltf")
    text = (tmp_path / "m.gltf").read_text()
    uris = [b["uri"] for b in json.loads(text)["buffers"]]
    assert uris and all(u.startswith("data:application/octet-stream;base64,") for u in uris)
    assert "quad_of_face" not in text  # the map is the face order, not a JSON list
    assert [p.name for p in tmp_path.iterdir()] == ["m.gltf"]


def test_bad_ply_encoding(tmp_path):
    with pytest.raises(errors.FormatError, match="unknown PLY encoding 'utf8'; choose one of: ascii, binary"):
        cadquad.mesh("triangle", divisions=2, scheme="quads").write(tmp_path / "m.ply", encoding="utf8")
    assert list(tmp_path.iterdir()) == []


def test_triangle_formats_have_no_reader(tmp_path):
    m = cadquad.mesh("triangle", divisions=2, scheme="quads")
    for ext in ("ply", "stl", "glb", "gltf", "step", "stp", "brep"):
        f = tmp_path / f"m.{ext}"
        m.write(f)
        with pytest.raises(errors.FormatError, match="can be written but not read"):
            cadquad.read(f)


# -- STEP and BREP through build123d -------------------------------------------------


def check_cad(shape, m, *, faces=None, area=None):
    faces = len(m.quads) if faces is None else faces
    area = m.area if area is None else area
    assert len(shape.faces()) == faces
    assert len(shape.shells()) == 1
    assert math.fsum(f.area for f in shape.faces()) == pytest.approx(area, rel=1e-9)
    p = lifted(m.points)
    scale = float(np.linalg.norm(np.ptp(p, axis=0)))
    bb = shape.bounding_box()
    got = np.array([[bb.min.X, bb.min.Y, bb.min.Z], [bb.max.X, bb.max.Y, bb.max.Z]])
    assert np.allclose(got, [p.min(axis=0), p.max(axis=0)], rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("ext", ["step", "stp", "brep"])
def test_cad_round_trip(m, tmp_path, ext):
    f = tmp_path / f"m.{ext}"
    m.write(f)
    shape = bd.import_brep(f) if ext == "brep" else bd.import_step(f)
    check_cad(shape, m)
    assert len(shape.edges()) == len(m.edges)  # edges shared, not duplicated per face
    assert len(shape.vertices()) == len(m.points)
    assert all(face.normal_at().Z > 0.999999 for face in shape.faces())
    assert all(face.geom_type == bd.GeomType.PLANE for face in shape.faces())
    assert BRepCheck_Analyzer(shape.wrapped).IsValid()


def test_shell_is_valid_and_connected():
    m = cadquad.mesh("seven_sided", divisions=4, scheme="quads")
    shell = step.to_shell(m)
    assert BRepCheck_Analyzer(shell.wrapped).IsValid()
    check_cad(shell, m)
    # Each interior edge is in two faces, each boundary edge in one, as in the mesh.
    # (build123d shapes hash and compare by the underlying TopoDS shape.)
    faces_of_edge = Counter(e for face in shell.faces() for e in face.edges())
    assert len(faces_of_edge) == len(m.edges)
    assert sorted(faces_of_edge.values()) == sorted(m.edge_counts.tolist())


def test_step_with_pcurves_and_units(tmp_path):
    m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    m.write(tmp_path / "a.step", pcurves=True)
    check_cad(bd.import_step(tmp_path / "a.step"), m)
    # unit is the unit of the coordinates; the file is in millimetres.
    m.write(tmp_path / "m.step", unit="m")
    shape = bd.import_step(tmp_path / "m.step")
    bb = shape.bounding_box()
    assert bb.max.X == pytest.approx(1000.0 * m.points[:, 0].max())
    with pytest.raises(errors.FormatError, match="unknown STEP length unit 'parsec'"):
        m.write(tmp_path / "x.step", unit="parsec")
    assert not (tmp_path / "x.step").exists()


def test_step_of_tilted_planar_3d_mesh(tmp_path):
    m = cadquad.mesh("moin", divisions=4, scheme="quads")
    m3, r = rotated(m)
    m3.write(tmp_path / "m.step")
    shape = bd.import_step(tmp_path / "m.step")
    check_cad(shape, m3, area=m.area)
    normal = r @ [0.0, 0.0, 1.0]
    for face in shape.faces():
        n = face.normal_at()
        assert np.allclose([n.X, n.Y, n.Z], normal, atol=1e-9)


@pytest.mark.parametrize("ext", ["step", "brep"])
def test_non_planar_quads_become_two_triangles(tmp_path, ext):
    m3 = half_bent(cadquad.mesh("unit_square", divisions=4, scheme="quads"))
    _, loops, _, _, qof = step.cad_faces(m3)
    folded = np.bincount(qof) == 2
    flat = (m3.points[m3.quads, 0] <= 0).all(axis=1)
    assert flat.any() and not flat.all()
    assert np.array_equal(folded, ~flat)  # planar quads stay one face, bent ones are split
    m3.write(tmp_path / f"m.{ext}")
    shape = bd.import_brep(tmp_path / "m.brep") if ext == "brep" else bd.import_step(tmp_path / "m.step")
    # The triangles are the trimesh view's; planar quads are the sum of theirs.
    check_cad(shape, m3, faces=len(m3.quads) + int(folded.sum()), area=to_trimesh(m3).area)
    assert BRepCheck_Analyzer(shape.wrapped).IsValid()
    assert len(shape.vertices()) == len(m3.points)
    assert len(shape.edges()) == len(m3.edges) + int(folded.sum())  # plus one diagonal each


def test_second_order_mesh_gives_the_shell_of_its_corner_quads(tmp_path):
    lin = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    m2 = second_order(lin)
    shell = step.to_shell(m2)
    check_cad(shell, lin)
    assert len(shell.vertices()) == len(lin.points)  # mid-edge nodes are not CAD vertices
    # Files would drop the mid-edge nodes, so the registry refuses (like OBJ).
    for ext in ("step", "brep", "ply", "glb"):
        with pytest.raises(errors.FormatError, match="cannot hold second-order elements"):
            m2.write(tmp_path / f"m.{ext}")
    assert list(tmp_path.iterdir()) == []


def test_step_rejects_empty_and_degenerate_meshes(tmp_path):
    empty = QuadMesh(points=np.zeros((0, 2)), quads=np.zeros((0, 4), dtype=np.int64))
    with pytest.raises(errors.FormatError, match="without quads"):
        empty.write(tmp_path / "e.step")
    flat = QuadMesh(points=[[0, 0], [1, 0], [2, 0], [3, 0]], quads=[[0, 1, 2, 3]])
    with pytest.raises(errors.FormatError, match=r"1 face\(s\) of zero area .* nodes \[0, 1, 2, 3\]"):
        flat.write(tmp_path / "f.brep")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("module", "extra", "ext"),
    [("build123d", "cad", "step"), ("build123d", "cad", "brep"), ("trimesh", "export", "glb")],
)
def test_missing_dependency_names_the_extra(monkeypatch, tmp_path, module, extra, ext):
    real = cadquad._base.optional.importlib.import_module

    def fake(name, *args, **kwargs):
        if name.split(".")[0] == module:
            raise ImportError(f"No module named {module!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(cadquad._base.optional.importlib, "import_module", fake)
    with pytest.raises(errors.MissingDependencyError, match=rf"pip install 'cadquad\[{extra}\]'"):
        cadquad.mesh("triangle", divisions=2, scheme="quads").write(tmp_path / f"m.{ext}")
    assert list(tmp_path.iterdir()) == []
