"""Graded sizes on CAD shapes (cadquad.cad.graded), on real build123d parts: no mocks.

Seeded parts (boxes with holes, filleted plates, plates with a slot) meshed with
``Refine`` near an edge or a hole's face: each mesh must be valid, conforming across
faces (every mesh edge on a CAD edge between two meshed faces in exactly two quads),
keep the promise (no edge longer than ``EDGE_SLACK`` times the size at its midpoint),
and be finer near the feature than away from it. Before graded CAD sizes these raised
``ParameterError``.
"""

import math
import warnings

import numpy as np
import pytest

import cadquad
from cadquad.cad import NonPlanarFaceWarning
from cadquad.domains.sizing import EDGE_SLACK, Refine, surface_points
from cadquad.errors import MeshTooLargeError, ParameterError

bd = pytest.importorskip("build123d")


def _part(seed: int):
    """A seeded part: a box with one or two holes, a filleted plate with a hole, or a plate
    with a slot; and the feature to refine near (a hole's face, or one of its edges)."""
    rng = np.random.default_rng(seed)
    kind = seed % 3
    lx, ly, t = float(rng.uniform(12, 20)), float(rng.uniform(6, 10)), float(rng.uniform(1, 3))
    part = bd.Box(lx, ly, t)
    if kind == 1:
        part = bd.fillet(part.edges().filter_by(bd.Axis.Z), radius=float(rng.uniform(0.8, 2.0)))
    if kind == 2:
        slot = bd.extrude(bd.SlotCenterToCenter(float(rng.uniform(3, 5)), float(rng.uniform(1, 2))), t)
        part = part - bd.Pos(float(rng.uniform(-2, 2)), 0, -t / 2) * slot
    else:
        for k in range(1 + seed % 2):
            x = (-0.25 + 0.5 * k) * lx + float(rng.uniform(-1, 1))
            part = part - bd.Pos(x, float(rng.uniform(-1, 1)), 0) * bd.Cylinder(
                float(rng.uniform(0.8, 1.6)), t
            )
    curved = [f for f in part.faces() if f.geom_type != bd.GeomType.PLANE and abs(f.center().Z) < 1e-9]
    if kind == 1:
        curved = [f for f in curved if f.area < 2 * math.pi * 1.7 * t]  # the hole, not a fillet
    hole = max(curved, key=lambda f: f.area) if kind != 1 else min(curved, key=lambda f: abs(f.center().X))
    near = hole if seed % 2 else max(hole.edges(), key=lambda e: e.center().Z)  # the face, or its top edge
    return part, near


def _mesh(part, size):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)  # the holes' and fillets' walls
        return cadquad.mesh(part, size=size)


SEEDS = range(12)


@pytest.mark.parametrize("seed", SEEDS)
def test_refine_near_a_feature(seed):
    part, near = _part(seed)
    h = 1.2
    refine = Refine(near=near, size=0.2, growth=1.25)
    m = _mesh(part, [h, refine])
    m.validate()
    assert m.info.size is None  # a graded mesh, as for regions
    # The promise, measured with the Refine itself in 3-D.
    a, b = m.points[m.edges[:, 0]], m.points[m.edges[:, 1]]
    local = np.minimum(h, refine(0.5 * (a + b)))
    ratio = np.linalg.norm(b - a, axis=1) / local
    assert ratio.max() <= EDGE_SLACK, ratio.max()
    # Conforming: a mesh edge on a CAD edge between two meshed faces is in two quads, one each.
    side = np.sort(m.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    keys, uses = np.unique(side, axis=0, return_counts=True)
    assert uses.max() <= 2
    meshed = set(m.cad.faces)
    for name, pairs in m.edge_sets.items():
        faces = {f for f in meshed if len(np.intersect1d(m.cell_sets[f], m.cell_sets[name]))}
        if len(faces) == 2:
            found = np.searchsorted(keys.view("i8,i8").ravel(), np.sort(pairs, axis=1).view("i8,i8").ravel())
            assert (uses[found] == 2).all(), name
    # Finer near the feature than away from it: the quads' mean area by their distance.
    centre = m.points[m.quads].mean(axis=1)
    d = refine.distance(centre)
    area = _areas(m)
    close, far = area[d < 0.5], area[d > (h - 0.2) / 0.25 + 1.0]
    assert len(close) and len(far)
    assert close.mean() < 0.25 * far.mean(), (close.mean(), far.mean())
    # The same part at the constant size h: fewer quads.
    assert len(m.quads) > len(_mesh(part, h).quads)


def _areas(m):
    xyz = m.points[m.quads]
    return 0.5 * (
        np.linalg.norm(np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 0]), axis=1)
        + np.linalg.norm(np.cross(xyz[:, 2] - xyz[:, 0], xyz[:, 3] - xyz[:, 0]), axis=1)
    )


def test_edge_nodes_follow_the_size():
    """Along a straight CAD edge refined at one end the node spacing grows away from it,
    each mesh edge within the size at its midpoint; the edge's nodes are shared by its two faces."""
    box = bd.Box(10, 2, 2)
    corner = np.array([[-5.0, -1.0, -1.0]])
    r = Refine(near=corner, size=0.1, growth=1.3)
    m = _mesh(box, [1.0, r])
    m.validate()
    spans = []
    for name, pairs in m.edge_sets.items():
        p = m.points[pairs]
        if np.ptp(p[:, :, 0]) > 9:  # an edge along x
            length = np.linalg.norm(p[:, 1] - p[:, 0], axis=1)
            mid = p.mean(axis=1)
            assert (length <= np.minimum(1.0, r(mid)) * (1 + 1e-9)).all(), name
            spans.append(length[np.argsort(np.abs(mid[:, 0] + 5))])
    assert len(spans) == 4
    close = [s for s in spans if s[0] < 0.2]
    assert close and all(s[-1] > 5 * s[0] for s in close)


def test_callable_on_3d_points():
    """A callable takes (N, 3) points on a CAD shape: finer where z is high."""
    box = bd.Box(6, 6, 6)
    seen = []

    def f(p):
        seen.append(p.shape[1])
        return 0.3 + 0.2 * (3.0 - p[:, 2])

    m = _mesh(box, f)
    m.validate()
    assert set(seen) == {3}
    areas, z = _areas(m), m.points[m.quads].mean(axis=1)[:, 2]
    assert areas[z > 2.5].mean() < 0.5 * areas[z < -2.5].mean()


def test_a_numbers_only_list_is_constant():
    box = bd.Box(4, 2, 1)
    a, b = _mesh(box, [0.5, 0.8]), _mesh(box, 0.5)
    assert np.array_equal(a.quads, b.quads) and np.array_equal(a.points, b.points)
    assert a.info.size is None and b.info.size == 0.5


def test_bad_graded_sizes_are_named():
    box = bd.Box(4, 2, 1)
    with pytest.raises(ParameterError, match="positive and finite"):
        _mesh(box, lambda p: -np.ones(len(p)))
    with pytest.raises(ParameterError, match="one size per point"):
        _mesh(box, lambda p: np.ones(3))
    with pytest.raises(ParameterError, match="divisions or size"):
        cadquad.mesh(box, size=[Refine(near=[(0, 0, 0)], size=0.1)], divisions=4)
    with pytest.raises(ParameterError, match=r"Face of area 12.5664 sampled every 2.5e-07 .* over 4,000,000"):
        Refine(near=bd.Sphere(1).faces(), size=1e-6)  # a sphere is sampled
    # Planes are measured exactly: no samples, however small the size.
    assert Refine(near=box.faces(), size=1e-6).distance([[0.0, 0.0, 3.5]])[0] == pytest.approx(3.0)
    with pytest.raises(MeshTooLargeError, match="the size field on 6 planar face"):
        _mesh(box, [Refine(near=box.edges(), size=1e-6)])


def test_surface_points_cover_thin_triangles():
    """Rows along each triangle's longest side: every point within sqrt(5) / 2 spacing, and
    about area / spacing^2 points however thin the triangle (a lattice by the longest side
    would put ~ (L / spacing)^2 / 2 on it)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(3)
    v = np.array([[0, 0, 0], [20, 0, 0], [0, 0.05, 0], [7, 3, 2.0]])
    t = np.array([[0, 1, 2], [0, 1, 3]])
    pts = surface_points(v, t, 0.1)
    tree = cKDTree(pts)
    for tri in t:
        u = rng.random((20000, 2))
        u[u.sum(axis=1) > 1] = 1 - u[u.sum(axis=1) > 1]
        x = v[tri[0]] + u[:, :1] * (v[tri[1]] - v[tri[0]]) + u[:, 1:] * (v[tri[2]] - v[tri[0]])
        assert tree.query(x)[0].max() <= 0.1 * math.sqrt(5) / 2
    assert len(pts) < 3 * (0.5 * 20 * 0.05 + 0.5 * np.linalg.norm(np.cross(v[1], v[3]))) / 0.01 + 2000


def test_refine_near_a_face_measures_to_its_surface():
    """A hole's face as near=: the distance is to its surface (its middle too), not to its edges."""
    plate = bd.Box(10, 10, 4) - bd.Cylinder(1.0, 4)
    hole = [f for f in plate.faces() if f.geom_type == bd.GeomType.CYLINDER][0]
    r = Refine(near=hole, size=0.2, growth=1.2)
    a = np.linspace(0.1, 6.2, 50)
    mid = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])  # halfway down the hole's wall
    assert r.distance(mid).max() <= 0.05 * math.sqrt(5) / 2 + 0.2 / 20
    assert r.distance(3 * mid).min() >= 2.0 - 0.01
    # Its edges alone (the hole's two circles and its seam at x = 1) are 2 away from the
    # middle of the wall's far side.
    assert Refine(near=hole.edges(), size=0.2).distance([[-1.0, 0.0, 0.0]])[0] >= 2.0 - 1e-9


def _plate_step(tmp_path):
    plate = bd.Box(12, 8, 2) - bd.Pos(2, 1, 0) * bd.Cylinder(1.5, 2)
    path = tmp_path / "plate.step"
    bd.export_step(plate, str(path))
    hole = [i for i, f in enumerate(plate.faces()) if f.geom_type == bd.GeomType.CYLINDER]
    top = [j for j, e in enumerate(plate.edges()) if e.geom_type == bd.GeomType.CIRCLE and e.center().Z > 0.5]
    return str(path), hole[0], top[0], len(plate.edges()), len(plate.faces())


def test_cli_refine_near_cad_faces_and_edges(tmp_path, capsys):
    from cadquad.cli import main

    path, hole, top, _, _ = _plate_step(tmp_path)
    out = tmp_path / "m.inp"
    args = ["mesh", path, "-o", str(out), "--no-picture", "-q", "--size", "1"]
    assert main(args) == 0
    plain = cadquad.read(out)
    for extra, near in (
        (["--refine-near-faces", str(hole)], "face"),
        (["--refine-near-edges", str(top)], "edge"),
        (["--refine-near", "3.5,1,1"], "point"),
    ):
        assert main(args + extra + ["--refine-size", "0.15", "--growth", "1.2"]) == 0, near
        m = cadquad.read(out)
        assert len(m.quads) > 1.5 * len(plain.quads), near
        a, b = m.points[m.edges[:, 0]], m.points[m.edges[:, 1]]
        mid, length = 0.5 * (a + b), np.linalg.norm(b - a, axis=1)
        if near == "face":  # the distance to the hole's wall
            d = np.abs(np.hypot(mid[:, 0] - 2, mid[:, 1] - 1) - 1.5)
        elif near == "edge":  # to its top circle
            d = np.hypot(np.hypot(mid[:, 0] - 2, mid[:, 1] - 1) - 1.5, mid[:, 2] - 1)
        else:
            d = np.linalg.norm(mid - [3.5, 1, 1], axis=1)
        # The sampled features (every size / 4, a tessellation within size / 20): a little slack.
        assert (length <= EDGE_SLACK * np.minimum(1.0, 0.15 + 0.2 * d) + 0.01).all(), near
        assert length[d < 0.1].max() < 0.3, near
    assert capsys.readouterr().err.count("warning") == 4  # the hole's wall, not meshed, each time


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--refine-near-edges", "99", "--refine-size", "0.1"],
            "--refine-near-edges 99: the part has {edges} edges",
        ),
        (
            ["--refine-near-faces", "-1", "--refine-size", "0.1"],
            "--refine-near-faces -1: the part has {faces} faces",
        ),
        (["--refine-near-faces", "1.5", "--refine-size", "0.1"], "give face indices"),
        (
            ["--refine-near", "1,2", "--refine-size", "0.1"],
            "give triples X,Y,Z for a CAD part (got 2 numbers)",
        ),
        (["--refine-near-edges", "1"], "go together"),
    ],
)
def test_cli_refine_near_cad_errors(tmp_path, capsys, extra, message):
    from cadquad.cli import main

    path, _, _, edges, faces = _plate_step(tmp_path)
    out = tmp_path / "m.inp"
    assert main(["mesh", path, "-o", str(out), "--no-picture", "-q", "--size", "1"] + extra) == 2
    err = capsys.readouterr().err
    assert message.format(edges=edges, faces=faces) in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_cli_refine_near_edges_of_a_polygon_is_refused(tmp_path, capsys):
    from cadquad.cli import main

    out = tmp_path / "m.inp"
    args = ["mesh", "six_sided", "-o", str(out), "--no-picture", "-q", "--refine-near-edges", "1"]
    assert main(args + ["--refine-size", "0.1"]) == 2
    assert "--refine-near-edges names a CAD part's edges; this input is a polygon" in capsys.readouterr().err
    assert not out.exists()


def _occ_distance(shape, points) -> np.ndarray:
    """OpenCascade's exact distance (BRepExtrema) from each point to a face or an edge."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    out = []
    for p in points:  # a reference, point by point
        v = BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, p))).Vertex()
        out.append(BRepExtrema_DistShapeShape(v, shape.wrapped).Value())
    return np.asarray(out)


@pytest.mark.parametrize("seed", range(4))
def test_refine_near_planes_cylinders_lines_and_circles_is_exact(seed):
    """Planes, whole cylinders (an arc of one too), lines and circles are measured exactly:
    OpenCascade's distance to 1e-9 (a plane within s / 40 by its region's tessellation).
    Before, their samples put the distance up to 0.61 s too far."""
    rng = np.random.default_rng(seed)
    part = bd.Box(12, 9, 4) - bd.Pos(2, 1, 0) * bd.Cylinder(float(rng.uniform(1, 2)), 4)
    part = part + bd.Pos(-6, 0, 0) * bd.Cylinder(3, 4, arc_size=float(rng.uniform(60, 300)))
    part = bd.Pos(*rng.uniform(-5, 5, 3)) * bd.Rot(*rng.uniform(0, 90, 3)) * part
    lo, hi = np.array(tuple(part.bounding_box().min)) - 4, np.array(tuple(part.bounding_box().max)) + 4
    s = 0.5
    for feature in [*part.faces(), *part.edges()]:  # a loop over the part's faces and edges
        r = Refine(near=feature, size=s)
        assert r._points is None, (feature.geom_type, r)  # nothing sampled
        pts = lo + rng.random((60, 3)) * (hi - lo)
        err = np.abs(r.distance(pts) - _occ_distance(feature, pts))
        assert err.max() <= (s / 40 if feature.geom_type == bd.GeomType.PLANE else 1e-9), feature.geom_type


def test_a_cylinder_with_a_hole_in_it_is_sampled():
    """A wall with a hole cut through it is not a whole parameter rectangle: sampled, within
    the samples' bound (at most 0.61 s above the distance, s / 20 below: chords)."""
    tube = bd.Cylinder(5, 10) - bd.Rot(0, 90, 0) * bd.Cylinder(1.5, 20)
    wall = max(tube.faces().filter_by(bd.GeomType.CYLINDER), key=lambda f: f.area)
    s = 0.4
    r = Refine(near=wall, size=s)
    assert r._points is not None
    pts = np.random.default_rng(0).uniform(-8, 8, (200, 3))
    gap = r.distance(pts) - _occ_distance(wall, pts)
    assert gap.min() >= -s / 20 and gap.max() <= 0.61 * s
    # Across the hole the exact distance is to the hole's rim, not the uncut cylinder.
    assert r.distance([[5.0, 0.0, 0.0]])[0] > 1.0


def test_the_promise_near_a_large_curved_face():
    """flange_hex.step refined near its outer wall (radius 40, area 2513; before: 41,000
    samples in a k-d tree, 14 s): the promise against the exact distance, 40 - rho, and the
    quads by the wall near the refined size."""
    flange = bd.import_step("models/cad/flange_hex.step")
    wall = max(flange.faces().filter_by(bd.GeomType.CYLINDER), key=lambda f: f.area)
    h, s = 5.7, 1.14
    m = _mesh(flange, [h, Refine(near=wall, size=s, growth=1.2)]).validate()
    e = np.stack([m.quads, np.roll(m.quads, -1, axis=1)], axis=-1).reshape(-1, 2)
    a, b = m.points[e[:, 0]], m.points[e[:, 1]]
    mid = 0.5 * (a + b)
    size = np.minimum(h, s + 0.2 * (40.0 - np.hypot(mid[:, 0], mid[:, 1])))
    ratio = np.linalg.norm(b - a, axis=1) / size
    assert ratio.max() <= EDGE_SLACK
    by_wall = np.hypot(mid[:, 0], mid[:, 1]) > 40.0 - 0.5 * s
    assert np.linalg.norm(b - a, axis=1)[by_wall].max() <= EDGE_SLACK * (s + 0.1 * s)
    assert np.median(np.linalg.norm(b - a, axis=1)[by_wall]) < 1.05 * s


def test_a_size_far_too_small_is_refused_before_the_edges_are_refined(monkeypatch):
    """The memory check runs on the integral's counts, before each edge's nodes are placed
    and checked against the size (at 1e-6 on a 4-long edge that placing took half a minute
    of a refusal's time): the edges are never refined."""
    from cadquad.cad.graded import GradedEdges

    refined: list[int] = []
    monkeypatch.setattr(GradedEdges, "refine", lambda self: refined.append(1))
    box = bd.Box(4, 2, 1)
    with pytest.raises(MeshTooLargeError, match="the size field on 6 planar face"):
        _mesh(box, [Refine(near=box.edges(), size=1e-6)])
    assert refined == []
