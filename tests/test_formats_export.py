"""FEA formats through the real readers (meshio, Gmsh), second-order elements, renumbering."""

import os

import gmsh
import meshio
import numpy as np
import pytest

import cadquad
from cadquad import errors

FORMATS = {  # extension: element types the format holds
    "msh": ("quad", "quad8", "quad9", "triangle6"),
    "vtu": ("quad", "quad8", "quad9", "triangle6"),
    "vtk": ("quad", "quad8", "quad9", "triangle6"),
    "xdmf": ("quad", "quad8", "quad9", "triangle6"),
    "med": ("quad", "quad8", "triangle6"),
    "bdf": ("quad", "quad8", "triangle6"),
}


@pytest.fixture(scope="module")
def linear():
    return cadquad.mesh("seven_sided", divisions=6, scheme="quads")


def variant(m, kind):
    return m if kind == "quad" else m.second_order(kind)


@pytest.mark.parametrize("ext", list(FORMATS))
@pytest.mark.parametrize("kind", ["quad", "quad8", "quad9", "triangle6"])
def test_meshio_round_trip(linear, ext, kind, tmp_path):
    m = variant(linear, kind)
    f = tmp_path / f"m.{ext}"
    if kind not in FORMATS[ext]:
        with pytest.raises(errors.FormatError, match=f"cannot hold {kind}"):
            m.write(f)
        assert os.listdir(tmp_path) == []
        return
    m.write(f)
    r = meshio.read(f)
    faces = [c for c in r.cells if c.type == kind]
    assert len(faces) == 1
    want = m.cells[1]
    assert len(r.points) == len(np.unique(want))  # six-node triangles drop the unused centroids
    assert len(faces[0].data) == len(want)
    # Element by element, node by node, the same coordinates (Gmsh files group nodes by
    # entity, so numbers may differ; Nastran's large fields keep 12 digits).
    atol = 1e-11 if ext == "bdf" else 0.0
    np.testing.assert_allclose(r.points[faces[0].data][..., :2], m.points[want], rtol=0, atol=atol)
    assert r.points.shape[1] == 2 or np.all(r.points[:, 2] == 0)
    lines = sum(len(c.data) for c in r.cells if c.type in ("line", "line3"))
    boundary = sum(len(e) for e in m.edge_sets.values())
    if ext in ("msh", "vtu", "vtk", "med"):
        assert lines == (boundary // 2 if kind == "triangle6" else boundary)


def test_gmsh_opens_msh_with_physical_groups(linear, tmp_path):
    f = tmp_path / "m.msh"
    linear.write(f)
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(f))
        groups = {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()}
        assert set(groups) == {"domain", *linear.edge_sets}
        types, tags, _ = gmsh.model.mesh.getElements(2)
        assert list(types) == [3] and len(tags[0]) == len(linear.quads)  # 3 = 4-node quadrangle
        for name, e in linear.edge_sets.items():
            d, t = groups[name]
            (entity,) = gmsh.model.getEntitiesForPhysicalGroup(d, t)
            _, etags, enodes = gmsh.model.mesh.getElements(1, entity)
            assert len(etags[0]) == len(e)
            got = np.sort(np.asarray(enodes[0]).reshape(-1, 2) - 1, axis=1)
            np.testing.assert_array_equal(np.sort(got, axis=0), np.sort(np.sort(e, axis=1), axis=0))
    finally:
        gmsh.finalize()


def test_msh_reads_back_with_named_edge_sets(linear, tmp_path):
    f = tmp_path / "m.msh"
    linear.write(f)
    back = cadquad.read(f)
    np.testing.assert_array_equal(back.points[back.quads], linear.points[linear.quads])
    assert set(back.edge_sets) == set(linear.edge_sets)
    for name, e in linear.edge_sets.items():
        got = np.sort(np.sort(back.points[back.edge_sets[name]], axis=1), axis=0)
        np.testing.assert_array_equal(got, np.sort(np.sort(linear.points[e], axis=1), axis=0))
    back.validate()


@pytest.mark.parametrize("kind", ["quad8", "quad9"])
def test_second_order_quads(linear, kind):
    m = linear.second_order(kind)
    n, e = len(linear.points), len(linear.edges)
    conn = m.cells[1]
    assert conn.shape == (len(linear.quads), 8 if kind == "quad8" else 9)
    assert len(m.points) == n + e + (len(linear.quads) if kind == "quad9" else 0)
    np.testing.assert_array_equal(conn[:, :4], linear.quads)
    p = m.points
    for k in range(4):  # mid-edge node k sits halfway along edge k -> k+1
        np.testing.assert_allclose(
            p[conn[:, 4 + k]], 0.5 * (p[conn[:, k]] + p[conn[:, (k + 1) % 4]]), atol=1e-15
        )
    # Shared once: every mid-edge node in as many elements as its edge.
    counts = np.bincount(conn[:, 4:8].ravel(), minlength=len(p))[n : n + e]
    np.testing.assert_array_equal(np.sort(counts), np.sort(linear.edge_counts))
    if kind == "quad9":
        np.testing.assert_allclose(p[conn[:, 8]], p[conn[:, :4]].mean(axis=1), atol=1e-15)
    # Side point sets now run corner, mid, corner, ... along the side.
    for name, nodes in m.point_sets.items():
        assert len(nodes) == 2 * len(linear.point_sets[name]) - 1
        t = (p[nodes] - p[nodes[0]]) @ (p[nodes[-1]] - p[nodes[0]])
        assert np.all(np.diff(t) > 0)


def test_six_node_triangles_are_the_papers(linear):
    m = linear.second_order("triangle6")
    np.testing.assert_array_equal(m.cells[1], linear.triangles6[:, :6])
    assert m.order == 2


def test_linear_only_formats_refuse_second_order(linear, tmp_path):
    with pytest.raises(errors.FormatError, match=r"obj cannot hold second-order elements \(quad8\).*gmsh"):
        linear.second_order().write(tmp_path / "m.obj")
    assert os.listdir(tmp_path) == []
    with pytest.raises(errors.ParameterError, match="unknown second-order element 'quad6'"):
        linear.second_order("quad6")


@pytest.mark.parametrize("kind", ["quad", "quad8"])
def test_rcm_renumbering(kind):
    m = variant(cadquad.mesh("eight_sided", divisions=24, scheme="quads"), kind)
    r = m.renumbered()
    assert r.bandwidth < m.bandwidth / 4
    # Same elements and sets, in the same places.
    np.testing.assert_array_equal(r.points[r.cells[1]], m.points[m.cells[1]])
    for name in m.point_sets:
        np.testing.assert_array_equal(r.points[r.point_sets[name]], m.points[m.point_sets[name]])
    np.testing.assert_array_equal(r.points[r.triangles6], m.points[m.triangles6])
    if kind == "quad":
        r.validate()


def test_inp_reads_back_through_meshio(linear, tmp_path):
    f = tmp_path / "m.inp"
    linear.write(f)
    back = cadquad.read(f)
    np.testing.assert_array_equal(back.quads, linear.quads)
    np.testing.assert_allclose(back.points, linear.points, rtol=0, atol=1e-17)
    for name, nodes in linear.point_sets.items():
        np.testing.assert_array_equal(np.sort(back.point_sets[name]), np.sort(nodes))
