"""Every format cadquad reads, every element type it writes there: write, then read back.

Through :func:`cadquad.read` a file must give back exactly the mesh written (points
bit for bit, the same numbering, the same elements, edge sets by name where the
format carries names); through the real third-party reader (meshio, Gmsh, and for
Nastran meshio's bulk-data reader) the same geometry and connectivity, modulo the
reader's own numbering, mapped here by coordinates or node tags. Meshes: a 2-D
polygon, a 3-D CAD part, and the same polygon thin, tiny, huge and far off.
Nastran's 16-character fields are checked against an independent oracle built on
Python's correctly rounded ``%e`` and ``Decimal``.
"""

from __future__ import annotations

import os
import warnings
from decimal import Decimal
from functools import cache

import gmsh
import meshio
import numpy as np
import pytest

import cadquad
from cadquad import errors

# -- meshes ----------------------------------------------------------------------------

ISSUE_POLYGON = [(-1.234567, -2.7654321), (3.3, -1.1), (2.2, 2.9)]


@cache
def base() -> cadquad.QuadMesh:
    return cadquad.mesh(ISSUE_POLYGON, divisions=4, scheme="quads")


@cache
def cad() -> cadquad.QuadMesh:
    return cadquad.mesh("models/cad/l_bracket.step", size=8)


def moved(m: cadquad.QuadMesh, scale, offset) -> cadquad.QuadMesh:
    return cadquad.QuadMesh(
        np.asarray(m.points) * scale + offset,
        m.quads,
        point_sets=m.point_sets,
        edge_sets=m.edge_sets,
        cell_sets=m.cell_sets,
    )


GEOMETRIES = {
    "2d": lambda: base(),
    "cad": lambda: cad(),
    "thin": lambda: moved(base(), np.array([1.0, 1e-6]), 0.0),
    "tiny": lambda: moved(base(), 1e-140, 3e-140),
    "huge": lambda: moved(base(), 1e140, -7e140),
    "far": lambda: moved(base(), 1e-3, np.array([1.2345678e8, -9.87654321e7])),
    "cad_far": lambda: moved(cad(), 1.0, np.array([-3.3e6, 1e-7, 7.77e5])),
}


def variant(m: cadquad.QuadMesh, kind: str) -> cadquad.QuadMesh:
    return m if kind == "quad" else m.second_order(kind)


def assert_bits_equal(got, want) -> None:
    got = np.ascontiguousarray(got, dtype=np.float64)
    want = np.ascontiguousarray(want, dtype=np.float64)
    assert got.shape == want.shape
    bad = got.view(np.uint64) != want.view(np.uint64)
    assert not bad.any(), (
        f"{int(bad.sum())} values differ; first: read {got[bad][0]!r}, wrote {want[bad][0]!r}"
    )


def lifted(p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def mapping_by_coordinates(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    """``index`` with ``got[index[i]]`` bit-identical to ``want[i]`` (the points are distinct)."""
    got, want = lifted(got), lifted(want)
    assert got.shape == want.shape
    g = np.lexsort(got.T[::-1])
    w = np.lexsort(want.T[::-1])
    assert_bits_equal(got[g], want[w])
    index = np.empty(len(want), dtype=np.int64)
    index[w] = g
    return index


def _second(m: cadquad.QuadMesh) -> dict:
    return {} if m.element_type == "quad" else {"element_type": m.element_type, "elements": m.cells[1]}


def assert_same_mesh(back: cadquad.QuadMesh, m: cadquad.QuadMesh, *, edge_sets: bool) -> None:
    assert_bits_equal(back.points, m.points)
    assert back.element_type == m.element_type
    np.testing.assert_array_equal(back.cells[1], m.cells[1])
    if edge_sets:
        assert list(back.edge_sets) == list(m.edge_sets)
        for name, e in m.edge_sets.items():
            np.testing.assert_array_equal(back.edge_sets[name], e, err_msg=name)
    else:  # the format carries no names: nothing is made up either
        assert back.edge_sets == {}


# -- what each format gives back through cadquad.read -----------------------------------

#: extension -> (element types it takes, whether edge sets come back by name)
READABLE = {
    "msh": (("quad", "quad8", "quad9"), True),
    "vtu": (("quad", "quad8", "quad9"), False),
    "vtk": (("quad", "quad8", "quad9"), False),
    "xdmf": (("quad", "quad8", "quad9"), False),
    "med": (("quad", "quad8"), False),
    "bdf": (("quad", "quad8"), False),
    "inp": (("quad", "quad8"), True),
    "obj": (("quad",), False),
}


def test_the_readable_formats_are_all_here():
    readable = {f.name for f in cadquad.formats.known_formats().values() if f.reader}
    assert readable == {"gmsh", "vtu", "vtk", "xdmf", "med", "nastran", "abaqus", "obj"}


@pytest.mark.parametrize(
    ("ext", "kind", "geometry"),
    [(e, k, g) for e, (kinds, _) in READABLE.items() for k in kinds for g in GEOMETRIES],
)
def test_cadquad_reads_back_what_it_wrote(ext, kind, geometry, tmp_path):
    named = READABLE[ext][1]
    m = variant(GEOMETRIES[geometry](), kind)
    f = tmp_path / f"m.{ext}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # meshio: "VTK ASCII files are only meant for debugging"
        m.write(f)
    back = cadquad.read(f)
    if ext == "bdf":  # 16-character fields: exact where the shortest decimal fits
        check_nastran_fields(f, lifted(m.points))
        assert_bits_equal(lifted(back.points), nastran_oracle_values(lifted(m.points)))
        assert back.element_type == m.element_type
        np.testing.assert_array_equal(back.cells[1], m.cells[1])
        assert back.edge_sets == {}
        return
    if ext == "inp":  # 20-character fields (CalculiX): exact where the shortest decimal fits
        fits = np.array([len(repr(v)) <= 20 for v in m.points.ravel().tolist()]).reshape(m.points.shape)
        assert_bits_equal(back.points[fits], m.points[fits])
        np.testing.assert_allclose(back.points, m.points, rtol=1e-13, atol=0)
        np.testing.assert_array_equal(back.cells[1], m.cells[1])
        if geometry.startswith("cad"):
            # abaqus.py gives an edge shared by two CAD faces back once per face (its
            # own reader, not this test's subject): the edge sets are not compared here.
            return
        m = cadquad.QuadMesh(back.points, m.quads, edge_sets=m.edge_sets, **_second(m))
    assert_same_mesh(back, m, edge_sets=named)


@pytest.mark.parametrize(
    ("ext", "kind"),
    [("med", "quad9"), ("bdf", "quad9"), ("inp", "quad9"), ("obj", "quad8"), ("obj", "triangle6")],
)
def test_refused_element_types_write_nothing(ext, kind, tmp_path):
    m = variant(base(), kind)
    with pytest.raises(errors.FormatError, match=rf"(cannot hold|have no|has no) .*{kind}"):
        m.write(tmp_path / f"m.{ext}")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("ext", ["msh", "vtu", "vtk", "xdmf", "med", "bdf"])
def test_six_node_triangles_are_written_but_not_read_as_quads(ext, tmp_path):
    m = base().second_order("triangle6")
    f = tmp_path / f"m.{ext}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.write(f)
        r = meshio.read(f)
    (faces,) = [c for c in r.cells if c.type == "triangle6"]
    used = np.unique(m.cells[1])  # the quads' centroids are left out
    want = m.points[used]
    index = mapping_by_coordinates(r.points, nastran_oracle_values(lifted(want)) if ext == "bdf" else want)
    remap = np.full(len(m.points), -1)
    remap[used] = index
    np.testing.assert_array_equal(faces.data, remap[m.cells[1]])
    with pytest.raises(errors.FormatError, match="six-node triangle mesh cannot be read back as quads"):
        cadquad.read(f)


# -- the third-party readers ------------------------------------------------------------


@pytest.mark.parametrize(
    ("ext", "kind", "geometry"),
    [
        (e, k, g)
        for e in ("msh", "vtu", "vtk", "xdmf", "med")
        for k in READABLE[e][0]
        for g in ("2d", "cad", "tiny", "huge", "far")
    ],
)
def test_meshio_reads_the_same_geometry(ext, kind, geometry, tmp_path):
    m = variant(GEOMETRIES[geometry](), kind)
    f = tmp_path / f"m.{ext}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.write(f)
        r = meshio.read(f)
    index = mapping_by_coordinates(r.points, m.points)  # bit for bit, as a set of points
    (faces,) = [c for c in r.cells if c.type == kind]
    np.testing.assert_array_equal(faces.data, index[m.cells[1]])
    if ext != "xdmf":  # XDMF for FEniCS: the facets go in a file of their own
        lines = np.concatenate([c.data[:, :2] for c in r.cells if c.type in ("line", "line3")])
        want = np.concatenate([index[e] for e in m.edge_sets.values()])
        np.testing.assert_array_equal(lines, want)


def gmsh_model_of(path) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """What Gmsh itself reads: node tags and coordinates, element blocks of dimension 2
    (type -> node tags) and the lines of every named physical curve group."""
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        types, _, nodes = gmsh.model.mesh.getElements(2)
        faces = {int(t): np.asarray(n, dtype=np.int64) for t, n in zip(types, nodes, strict=True)}
        groups = {}
        for d, t in gmsh.model.getPhysicalGroups(1):
            name = gmsh.model.getPhysicalName(d, t)
            parts = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(d, t):
                _, _, en = gmsh.model.mesh.getElements(1, entity)
                parts.append(np.asarray(en[0], dtype=np.int64))
            groups[name] = np.concatenate(parts)
        return np.asarray(tags, dtype=np.int64), np.asarray(xyz).reshape(-1, 3), faces, groups
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("geometry", ["2d", "cad", "tiny", "huge", "far"])
@pytest.mark.parametrize(("kind", "gmsh_type"), [("quad", 3), ("quad8", 16), ("quad9", 10)])
def test_gmsh_opens_the_file_with_our_numbering(kind, gmsh_type, geometry, tmp_path):
    m = variant(GEOMETRIES[geometry](), kind)
    m.write(tmp_path / "m.msh")
    tags, xyz, faces, groups = gmsh_model_of(tmp_path / "m.msh")
    order = np.argsort(tags)
    np.testing.assert_array_equal(tags[order], np.arange(1, len(m.points) + 1))
    assert_bits_equal(xyz[order], lifted(m.points))
    assert list(faces) == [gmsh_type]
    np.testing.assert_array_equal(faces[gmsh_type].reshape(m.cells[1].shape), m.cells[1] + 1)
    assert set(groups) == set(m.edge_sets)
    width = 2 if kind == "quad" else 3
    for name, e in m.edge_sets.items():
        np.testing.assert_array_equal(groups[name].reshape(-1, width)[:, :2], e + 1)


# -- Gmsh files that Gmsh wrote -----------------------------------------------------------


def gmsh_rectangle(path, *, order: int = 1, incomplete: bool = False, recombine: bool = True) -> dict:
    """A recombined rectangle meshed by Gmsh with named physical groups, written by
    ``gmsh.write`` (ASCII 4.1); returns what Gmsh reads from that file, to compare with."""
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 0)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1 if incomplete else 0)
        gmsh.model.add("plate")
        surface = gmsh.model.occ.addRectangle(0.1, -0.3, 0, 3.7, 1.3)
        gmsh.model.occ.synchronize()
        curves = [t for _, t in gmsh.model.getBoundary([(2, surface)], oriented=False)]
        gmsh.model.addPhysicalGroup(1, [curves[0]], name="bottom")
        gmsh.model.addPhysicalGroup(1, curves[1:3], name="right_and_top")
        gmsh.model.addPhysicalGroup(2, [surface], name="plate")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.35)
        if recombine:
            gmsh.model.mesh.setRecombine(2, surface)
        gmsh.model.mesh.generate(2)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        gmsh.write(str(path))
        # Gmsh writes 16 significant digits (not always exact): compare with what Gmsh
        # reads back from its own file.
        gmsh.clear()
        gmsh.open(str(path))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        types, etags, enodes = gmsh.model.mesh.getElements(2)
        lines = {}
        for name, group in (("bottom", 1), ("right_and_top", 2)):
            parts = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(1, group):
                _, _, en = gmsh.model.mesh.getElements(1, entity)
                parts.append(np.asarray(en[0], dtype=np.int64))
            lines[name] = np.concatenate(parts)
        return {
            "tags": np.asarray(tags, dtype=np.int64),
            "xyz": np.asarray(xyz).reshape(-1, 3),
            "types": [int(t) for t in types],
            "elements": [np.asarray(n, dtype=np.int64) for n in enodes],
            "element_tags": [np.asarray(t, dtype=np.int64) for t in etags],
            "lines": lines,
        }
    finally:
        gmsh.finalize()


@pytest.mark.parametrize(
    ("order", "incomplete", "kind", "gmsh_type"),
    [(1, False, "quad", 3), (2, True, "quad8", 16), (2, False, "quad9", 10)],
)
def test_a_file_gmsh_wrote_reads_in_gmsh_numbering(order, incomplete, kind, gmsh_type, tmp_path):
    f = tmp_path / "plate.msh"
    g = gmsh_rectangle(f, order=order, incomplete=incomplete)
    assert g["types"] == [gmsh_type]
    back = cadquad.read(f)
    # Node i is the node with the i-th smallest tag (here Gmsh's tags are 1 .. N).
    order_ = np.argsort(g["tags"])
    np.testing.assert_array_equal(g["tags"][order_], np.arange(1, len(order_) + 1))
    assert_bits_equal(back.points, g["xyz"][order_][:, :2])
    assert back.element_type == kind
    conn = g["elements"][0].reshape(len(g["element_tags"][0]), -1) - 1
    np.testing.assert_array_equal(back.cells[1], conn[np.argsort(g["element_tags"][0])])
    width = 2 if order == 1 else 3
    assert sorted(back.edge_sets) == ["bottom", "right_and_top"]
    for name, lines in g["lines"].items():
        np.testing.assert_array_equal(back.edge_sets[name], lines.reshape(-1, width)[:, :2] - 1)
    assert list(back.cell_sets) == ["plate"]
    np.testing.assert_array_equal(back.cell_sets["plate"], np.arange(len(conn)))
    if kind == "quad":
        back.validate()
        assert back.area == pytest.approx(3.7 * 1.3, rel=1e-12)


def test_a_gmsh_file_with_triangles_is_refused_with_the_counts(tmp_path):
    f = tmp_path / "tri.msh"
    g = gmsh_rectangle(f, recombine=False)
    assert g["types"] == [2]
    n = len(g["element_tags"][0])
    with pytest.raises(errors.FormatError, match=rf"tri\.msh.*holds {n} triangle"):
        cadquad.read(f)


def test_a_binary_msh_still_reads_through_meshio(tmp_path):
    m = base()
    m.write(tmp_path / "b.msh", binary=True)
    back = cadquad.read(tmp_path / "b.msh")
    index = mapping_by_coordinates(back.points, m.points)  # meshio's numbering: the file's order
    np.testing.assert_array_equal(back.quads, index[m.quads])
    assert sorted(back.edge_sets) == sorted(m.edge_sets)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("$Nodes\n1 2 1 2\n2 1 0 2\n1\n2\n0 0 0\n", r"\$Nodes: expected 6 numbers, the file holds 3"),
        ("$Nodes\n1 1 1 1\n2 1 0 1\n1\n0 0 0\n$EndNodes\n", r"has no \$Elements section"),
        (
            "$Nodes\n1 1 1 1\n2 1 0 1\n1\n0 0 0\n$EndNodes\n$Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 4\n$EndElements\n",
            r"refers to node 2, which \$Nodes does not hold",
        ),
        (
            "$Nodes\n1 2 1 2\n2 1 0 2\n1\n1\n0 0 0\n1 0 0\n$EndNodes\n"
            "$Elements\n1 1 1 1\n2 1 3 1\n1 1 1 1 1\n$EndElements\n",
            r"lists node tag 1 more than once",
        ),
        ("$Elements\n1 1 1 1\n2 1 99 1\n1 1\n$EndElements\n", r"Gmsh element type 99"),
    ],
)
def test_broken_msh_files_name_the_problem(text, match, tmp_path):
    f = tmp_path / "bad.msh"
    f.write_text("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n" + text)
    with pytest.raises(errors.FormatError, match=r"bad\.msh.*" + match):
        cadquad.read(f)


# -- Nastran -------------------------------------------------------------------------------


def nastran_text_value(s: str) -> Decimal:
    """The exact decimal a Nastran real stands for (``1.5-3`` is ``1.5E-3``)."""
    s = s.strip()
    at = max(s.rfind("+"), s.rfind("-"))
    if at > 0 and s[at - 1] not in "eE":
        s = s[:at] + "E" + s[at:]
    return Decimal(s)


def _fits(d: Decimal) -> bool:
    """Whether a decimal has a plain or exponent form (no E) of at most 16 characters."""
    sign, digits, exp = d.as_tuple()
    k = len(digits)
    e10 = exp + k - 1
    plain = sign + max(e10, 0) + 2 + max(k - e10 - 1, 0)
    expo = sign + k + 1 + 1 + len(str(abs(e10)))
    return min(plain, expo) <= 16


def nastran_oracle(v: float) -> Decimal:
    """The value the module docstring promises: the shortest exact decimal if it fits,
    else the correctly rounded decimal of the most significant digits that fit."""
    if v == 0:
        return Decimal(repr(v))
    shortest = Decimal(repr(v)).normalize()
    if _fits(shortest):
        return shortest
    for p in range(16, 0, -1):
        rounded = Decimal(f"{v:.{p - 1}e}").normalize()  # Python rounds correctly from the binary value
        if _fits(rounded):
            return rounded
    raise AssertionError(v)


def nastran_oracle_values(p: np.ndarray) -> np.ndarray:
    return np.array([float(nastran_oracle(v)) for v in p.ravel().tolist()]).reshape(p.shape)


def check_nastran_fields(path, want: np.ndarray) -> None:
    """Every GRID* coordinate field: 16 characters, with a decimal point, read by meshio as
    the oracle's value; the field holds at least 10 significant digits."""
    lines = path.read_text().splitlines()
    first = [ln for ln in lines if ln.startswith("GRID*")]
    second = [ln for ln in lines if ln.startswith("*")]
    assert len(first) == len(second) == len(want)
    fields = np.array([[ln[40:56], ln[56:72], s[8:24]] for ln, s in zip(first, second, strict=True)])
    assert all(len(ln) == 72 for ln in first) and all(len(s) == 24 for s in second)
    for s, v in zip(fields.ravel().tolist(), want.ravel().tolist(), strict=True):
        assert "." in s and s == s.strip().rjust(16), s
        got = nastran_text_value(s)
        if abs(v) < 2.2250738585072014e-308 and _fits(Decimal(repr(v))):
            assert float(got) == v, (s, repr(v))  # subnormals: exact, not always the shortest
            continue
        assert got == nastran_oracle(v), (s, repr(v))
        if got != Decimal(repr(v)):
            assert len(got.normalize().as_tuple().digits) >= 10 or _fits(got.normalize()), (s, repr(v))
    from meshio.nastran._nastran import _nastran_string_to_float

    parsed = np.array([_nastran_string_to_float(s) for s in fields.ravel()]).reshape(want.shape)
    assert_bits_equal(parsed, nastran_oracle_values(want))


def test_the_nastran_oracle_is_correctly_rounded():
    assert nastran_oracle(-0.3759252499999999) == Decimal("-0.37592525")  # 14 digits fit: rounded
    assert nastran_oracle(0.1) == Decimal("0.1")
    assert nastran_oracle(-(2.0**-60)) == Decimal("-8.6736173799E-19")
    assert nastran_text_value("-1.5-3") == Decimal("-0.0015") and nastran_text_value("2.+10") == 2e10


def test_the_issue_triangle_writes_as_nastran(tmp_path):
    """meshio's writer raised a bare AssertionError on this mesh (negative values that
    need 12 digits do not fit its 16-character field)."""
    m = base()
    m.write(tmp_path / "x.bdf")
    check_nastran_fields(tmp_path / "x.bdf", lifted(m.points))
    r = meshio.read(tmp_path / "x.bdf")
    assert [c.type for c in r.cells] == ["quad"]
    np.testing.assert_array_equal(r.cells[0].data, m.quads)  # meshio keeps the file's numbering: ours
    back = cadquad.read(tmp_path / "x.bdf")
    np.testing.assert_array_equal(back.quads, m.quads)
    assert np.abs(back.points - m.points).max() <= 1e-14 * np.abs(m.points).max()


@pytest.mark.parametrize("kind", ["quad8", "triangle6"])
def test_nastran_second_order_cards(kind, tmp_path):
    m = base().second_order(kind)
    f = tmp_path / "m.bdf"
    m.write(f)
    text = f.read_text()
    card = {"quad8": "CQUAD8", "triangle6": "CTRIA6"}[kind]
    cards = [ln for ln in text.splitlines() if ln.startswith(card)]
    assert len(cards) == len(m.cells[1])
    assert all(len(ln) == (73 if kind == "quad8" else 72) for ln in cards)  # 8-character fields
    r = meshio.read(f)
    (faces,) = r.cells
    assert faces.type == kind
    used = np.unique(m.cells[1])
    remap = np.full(len(m.points), -1)
    remap[used] = np.arange(len(used))  # six-node triangles drop the centroids, in order
    np.testing.assert_array_equal(faces.data, remap[m.cells[1]])


def test_nastran_fields_on_values_that_need_17_digits(tmp_path):
    """Random float64s of every magnitude, both signs, zeros, the extremes: each field is
    the shortest exact decimal where it fits and else correctly rounded to the most
    digits that fit (checked against Python's own rounding)."""
    rng = np.random.default_rng(11)
    bits = rng.integers(0, 0x7FF0000000000000, 1500, dtype=np.int64).view(np.float64)
    values = np.concatenate(
        [
            bits * rng.choice([-1.0, 1.0], len(bits)),
            rng.uniform(-1, 1, 600) * 10.0 ** rng.integers(-20, 20, 600),
            np.nextafter(10.0 ** np.arange(-30, 31), 0),
            -(10.0 ** np.arange(-30, 31)),
            [0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308, -2.2250738585072014e-308, 1e23, 0.1, -1e-5],
        ]
    )
    values = values[: len(values) // 3 * 3].reshape(-1, 3)
    m = cadquad.QuadMesh(values, np.arange(len(values) // 4 * 4).reshape(-1, 4))
    m.write(tmp_path / "v.bdf")
    check_nastran_fields(tmp_path / "v.bdf", values)
    assert_bits_equal(meshio.read(tmp_path / "v.bdf").points, nastran_oracle_values(values))


def test_nastran_refuses_non_finite_coordinates_and_writes_nothing(tmp_path):
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, np.nan], [0.0, 1.0]])
    with pytest.raises(errors.FormatError, match=r"1 node\(s\) with non-finite coordinates; first: node 3"):
        cadquad.QuadMesh(p, [[0, 1, 2, 3]]).write(tmp_path / "m.bdf")
    assert os.listdir(tmp_path) == []


def test_nastran_ids_beyond_eight_digits_are_refused():
    from cadquad.formats import nastran

    nastran._check_ids(nastran.MAX_ID, "nodes")
    with pytest.raises(errors.FormatError, match=r"ids up to 99,999,999; this mesh has 100,000,000 nodes"):
        nastran._check_ids(nastran.MAX_ID + 1, "nodes")


# -- sets that list a member twice ---------------------------------------------------------


@pytest.mark.parametrize("ext", ["msh", "vtu", "vtk", "med", "xdmf"])
def test_a_repeated_edge_is_refused_not_written_twice(ext, tmp_path):
    """A repeated edge in an edge set became a repeated boundary line in .msh / .vtu
    (validate() reports such sets); now nothing is written."""
    m = base()
    e = m.edge_sets["side_0"]
    twice = cadquad.QuadMesh(
        m.points, m.quads, edge_sets={**m.edge_sets, "side_0": np.vstack([e, e[1:2, ::-1]])}
    )
    with pytest.raises(errors.FormatError, match=r"edge set 'side_0' lists 1 edge\(s\) more than once"):
        twice.write(tmp_path / f"m.{ext}")
    assert os.listdir(tmp_path) == []
    with pytest.raises(errors.FormatError, match=r"point set 'p' lists 1 node\(s\) more than once"):
        cadquad.QuadMesh(m.points, m.quads, point_sets={"p": [0, 1, 0]}).to_meshio()
