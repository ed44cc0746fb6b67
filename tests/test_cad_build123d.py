"""CAD faces through build123d (real shapes and STEP files, no mocks)."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad import errors

bd = pytest.importorskip("build123d")
from cadquad.cad import NonPlanarFaceWarning  # noqa: E402

MODELS = Path(__file__).resolve().parent.parent / "models" / "cad"
NAMES = ["plate_with_holes", "slotted_plate", "l_bracket", "flange_hex", "fillet_sketch", "tilted_face"]

# Fingerprints at size = 4: (quads, points, meshed faces, watertight, mesh area). The
# counts come from a Delaunay triangulation (scipy's Qhull): they are compared within 2%
# so that a Qhull release that breaks a tie differently does not fail the run; the area
# depends only on the boundary nodes and is compared to 1e-9.
FINGERPRINTS = {
    "plate_with_holes": (2192, 2282, 6, False, 13938.8343),
    "slotted_plate": (1972, 2022, 14, False, 12969.4171),
    "l_bracket": (672, 672, 12, True, 7568.0000),
    "flange_hex": (2284, 2480, 8, False, 8921.0208),
    "fillet_sketch": (536, 590, 1, False, 3588.2353),
    "tilted_face": (261, 300, 1, False, 1522.3543),
}


def mesh(name, size=4.0, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)
        return cadquad.mesh(MODELS / f"{name}.step", size=size, **kw)


@pytest.fixture(scope="module", params=NAMES)
def model(request):
    name = request.param
    shape = bd.import_step(MODELS / f"{name}.step")
    return name, shape, mesh(name)


def test_fingerprint(model):
    name, _shape, m = model
    quads, points, faces, watertight, area = FINGERPRINTS[name]
    assert len(m.quads) == pytest.approx(quads, rel=0.02)
    assert len(m.points) == pytest.approx(points, rel=0.02)
    assert m.area == pytest.approx(area, abs=1e-4)
    assert m.points.shape[1] == 3 and m.quads.shape[1] == 4
    assert len(m.cad.faces) == faces
    assert m.is_watertight == watertight
    m.validate()  # nodes used and distinct, orientation consistent, quads convex CCW about the normal
    edges = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    assert np.linalg.norm(edges, axis=1).max() <= 4.0 * (1 + 1e-9)


def test_area_per_face(model):
    _name, shape, m = model
    faces = shape.faces()
    for name in m.cad.faces:
        face = faces[int(name.split("_")[1])]
        p = m.points[m.quads[m.cell_sets[name]]]
        got = 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1).sum()
        curved = [e for e in face.edges() if e.geom_type != bd.GeomType.LINE]
        if not curved:
            assert got == pytest.approx(face.area, rel=1e-9)
        else:  # chords inside each curve: the difference is within tolerance x curve length
            slack = m.cad.tolerance * sum(e.length for e in curved)
            assert abs(got - face.area) <= slack


def test_boundary_nodes_lie_on_their_cad_edges(model):
    _name, shape, m = model
    edges = shape.edges()
    for key, nodes in m.point_sets.items():
        if not key.startswith("edge_"):
            continue
        e = edges[int(key.split("_")[1])]
        sample = nodes[:: max(1, len(nodes) // 6)]
        d = [e.distance_to(bd.Vector(*m.points[i])) for i in sample]  # build123d measures
        assert max(d) <= 1e-7 * max(1.0, e.length), key


def test_orientation_follows_the_outward_normal(model):
    _name, shape, m = model
    faces = shape.faces()
    for name in m.cad.faces:
        face = faces[int(name.split("_")[1])]
        q = m.quads[m.cell_sets[name]][:5]
        p = m.points[q]
        n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        for c, nq in zip(p.mean(axis=1), n, strict=True):
            want = face.normal_at(bd.Vector(*c))
            assert np.dot(nq, tuple(want)) > 0, name


def test_shared_edges_have_the_same_nodes_in_both_faces():
    m = mesh("l_bracket")
    shape = bd.import_step(MODELS / "l_bracket.step")
    faces = shape.faces()
    for j, e in enumerate(shape.edges()):
        owners = [i for i, f in enumerate(faces) if any(e.is_same(x) for x in f.edges())]
        assert len(owners) == 2
        nodes = set(m.point_sets[f"edge_{j}"].tolist())
        for i in owners:
            assert nodes <= set(m.point_sets[f"face_{i}"].tolist())


def test_no_quad_centroid_inside_a_hole():
    m = mesh("plate_with_holes", size=2.0)
    c = m.points[m.quads].mean(axis=1)
    for x in (-35, 35):
        for y in (-20, 20):
            r = np.hypot(c[:, 0] - x, c[:, 1] - y)
            top_or_bottom = np.abs(np.abs(c[:, 2]) - 4) < 1e-9
            assert r[top_or_bottom].min() > 5.0


def test_a_box_is_watertight_and_conforming():
    m = cadquad.mesh(bd.Box(3, 2, 1), size=0.25)
    assert m.is_watertight
    assert len(m.points) - len(m.edges) + len(m.quads) == 2  # a sphere's Euler characteristic
    assert m.area == pytest.approx(2 * (6 + 3 + 2))


def test_build123d_objects_are_taken_directly():
    with bd.BuildSketch() as sk:
        bd.Rectangle(40, 20)
        bd.Circle(4, mode=bd.Mode.SUBTRACT)
    m = cadquad.mesh(sk.sketch, size=2.0).validate()
    assert len(m.cad.faces) == 1
    assert m.area == pytest.approx(sk.sketch.area, abs=m.cad.tolerance * 2 * np.pi * 4)
    m2 = cadquad.mesh(sk.sketch.faces()[0], size=2.0)
    assert len(m2.quads) == len(m.quads)
    part = bd.extrude(sk.sketch, 5)
    with pytest.warns(NonPlanarFaceWarning, match=r"face_\d+ \(CYLINDER\)"):
        cadquad.mesh(part, size=2.0)
    with pytest.raises(errors.DomainError, match="strict=True"):
        cadquad.mesh(part, size=2.0, strict=True)


def test_tilted_face_points_lie_in_its_plane():
    m = mesh("tilted_face", size=2.0)
    n, o = m.cad.normals[0], m.cad.origins[0]
    assert np.abs((m.points - o) @ n).max() < 1e-9 * 60
    assert n == pytest.approx([0.171, -0.470, 0.866], abs=1e-3)


def test_step_round_trip(tmp_path):
    m = mesh("l_bracket", size=8.0)
    out = tmp_path / "mesh.step"
    m.write(out)
    back = bd.import_step(out)
    assert len(back.faces()) == len(m.quads)
    assert sum(f.area for f in back.faces()) == pytest.approx(m.area, rel=1e-9)


def test_cad_errors(tmp_path):
    with pytest.raises(errors.FormatError, match="no such CAD file"):
        cadquad.mesh(tmp_path / "missing.step", size=1.0)
    junk = tmp_path / "junk.step"
    junk.write_text("this is not STEP\n")
    with pytest.raises(errors.FormatError, match="junk.step"):
        cadquad.mesh(junk, size=1.0)
    with pytest.raises(errors.DomainError, match="no planar face: face_0 \\(SPHERE\\)"):
        cadquad.mesh(bd.Sphere(1), size=0.5)
    with pytest.raises(errors.DomainError, match="open"):
        cadquad.mesh(bd.Polyline((0, 0), (1, 0), (1, 1)), size=0.1)
    box = bd.Box(1, 2, 3)
    with pytest.raises(errors.ParameterError, match="larger than the shape"):
        cadquad.mesh(box, size=10.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(errors.ParameterError, match="positive"):
            cadquad.mesh(box, size=bad)
    tiny = bd.Pos(5, 0) * bd.Face(bd.Rectangle(1e-9, 1e-9).wire())
    with pytest.raises(errors.DegenerateDomainError, match="smaller than the tolerance"):
        cadquad.mesh(bd.Compound([bd.Face(bd.Rectangle(10, 10).wire()), tiny]), size=1.0)
    with pytest.raises(errors.ParameterError, match="divisions"):
        cadquad.mesh(box, divisions=4)


@pytest.mark.parametrize("kind", ["quad8", "quad9"])
def test_second_order_face_sets_hold_every_node_of_their_elements(kind):
    # A face's node set is no chain: before, second_order kept its corners only, so a
    # support on N_face_k in a CPS8 deck held 244 of the face's 704 nodes.
    m = mesh("plate_with_holes", size=4.0)
    q = m.second_order(kind)
    faces = [k for k in q.point_sets if k.startswith("face_")]
    assert faces
    for k in faces:
        in_face = np.isin(q.quads, m.point_sets[k]).all(axis=1)
        want = np.unique(q.elements[in_face])
        assert np.array_equal(np.unique(q.point_sets[k]), want), k
        assert len(q.point_sets[k]) == len(want), k  # no node twice


def test_second_order_nodes_lie_on_the_cad_curves():
    m = mesh("fillet_sketch", size=3.0)
    q8 = m.second_order("quad8")
    q8.validate()
    edges = bd.import_step(MODELS / "fillet_sketch.step").edges()
    curved = 0
    for key, nodes in q8.point_sets.items():
        if not key.startswith("edge_"):
            continue
        e = edges[int(key.split("_")[1])]
        mids = nodes[1::2]  # corner, mid-edge, corner, ... along the edge
        d = max(e.distance_to(bd.Vector(*q8.points[i])) for i in mids)
        assert d <= 1e-9 * max(1.0, e.length), key
        if e.geom_type != bd.GeomType.LINE:
            curved += 1
            corners = nodes[0::2]  # a closed edge lists its seam node once
            chord = 0.5 * (q8.points[corners[:-1]] + q8.points[corners[1:]])
            assert max(e.distance_to(bd.Vector(*c)) for c in chord) > 1e-3  # a chord midpoint would be off
    assert curved >= 5


@pytest.mark.parametrize("which", ["ellipse", "spline", "cylinder caps"])
def test_curves_meet_the_size_with_nodes_on_the_curve(which):
    if which == "ellipse":
        with bd.BuildSketch() as sk:
            bd.Ellipse(10, 4)
            bd.Rectangle(3, 1, mode=bd.Mode.SUBTRACT)
        shape, h = sk.sketch, 0.4
    elif which == "spline":
        with bd.BuildSketch() as sk:
            with bd.BuildLine():
                bd.Spline((0, 0), (5, 3), (10, -1), (15, 2), (20, 0))
                bd.Polyline((20, 0), (20, -8), (0, -8), (0, 0))
            bd.make_face()
        shape, h = sk.sketch, 0.4
    else:
        shape, h = bd.Cylinder(3, 5), 0.12
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)
        m = cadquad.mesh(shape, size=h).validate()
    e = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    assert np.linalg.norm(e, axis=1).max() <= h * (1 + 1e-9)
    edges = shape.edges()
    for key, nodes in m.point_sets.items():
        if key.startswith("edge_") and edges[int(key.split("_")[1])].geom_type != bd.GeomType.LINE:
            curve = edges[int(key.split("_")[1])]
            p = m.points[nodes]
            assert max(curve.distance_to(bd.Vector(*x)) for x in p[:: max(1, len(p) // 8)]) < 1e-9
            gaps = np.linalg.norm(np.diff(p, axis=0), axis=1)
            assert gaps.max() <= 1.01 * gaps.min() + 1e-12  # equal arc lengths: near-equal chords


def test_without_ocp_the_error_names_the_extra(monkeypatch, tmp_path):
    # Seen for real in a venv with only cadquad[plot]; here the import is made to fail.
    # CAD files are read with OCP (build123d's OpenCascade binding), not build123d.
    import importlib

    real = importlib.import_module

    def no_ocp(name, *args):
        if name.split(".")[0] == "OCP":
            raise ImportError("No module named 'OCP'")
        return real(name, *args)

    monkeypatch.setattr(importlib, "import_module", no_ocp)
    with pytest.raises(errors.MissingDependencyError, match=r"needs OCP.*pip install 'cadquad\[cad\]'"):
        cadquad.mesh(MODELS / "l_bracket.step", size=4.0)


def test_renumbering_keeps_second_order_nodes_on_the_curves():
    m = mesh("fillet_sketch", size=3.0).renumbered()
    q8 = m.second_order("quad8").validate()
    edges = bd.import_step(MODELS / "fillet_sketch.step").edges()
    for key, nodes in q8.point_sets.items():
        if key.startswith("edge_"):
            e = edges[int(key.split("_")[1])]
            assert max(e.distance_to(bd.Vector(*q8.points[i])) for i in nodes[1::2]) <= 1e-9 * max(
                1.0, e.length
            )


def test_cell_sets_per_cad_edge_hold_the_quads_along_it():
    m = mesh("l_bracket", size=4.0)
    for key, pairs in m.edge_sets.items():
        cells = m.cell_sets[key]
        assert len(cells) == 2 * len(pairs)  # every edge of a closed solid lies on two faces
        sides = np.sort(m.quads[cells][:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 4, 2), axis=2)
        on_edge = (sides[:, :, None, :] == np.sort(pairs, axis=1)[None, None]).all(axis=3).any(axis=2)
        assert on_edge.any(axis=1).all()


def test_a_self_intersecting_wire_is_named():
    with pytest.raises(errors.SelfIntersectionError, match=r"crosses itself near \(1, 1, 0\)"):
        cadquad.mesh(bd.Polyline((0, 0), (2, 2), (2, 0), (0, 2), close=True), size=0.2)
