"""O-grid CAD faces: a mappable face with one smooth hole, cut into four transfinite patches.

:func:`cadquad.cad.ogrid.detect` finds the faces and their cuts, the part-wide interval
program (:func:`cadquad.cad.intervals.assign`) matches each patch's outer side with its
arc of the hole and the four cuts with each other, and :func:`cadquad.cad.ogrid_mesh.mesh_face`
meshes them. Checked here on build123d plates: the scheme recorded, conformity with the
walls, every hole node on the hole, no irregular node inside, the counts' constraints,
and the faces refused (an off-centre hole, a hole edge another face holds, a skewed
O-grid, a graded size) meshed by the pieces with why.
"""

import math
import re
import warnings

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.cad import faces as cad_faces
from cadquad.cad import intervals, ogrid
from cadquad.cad.topology import CadEdge, CadFace, Topology
from cadquad.domains.sizing import Refine

bd = pytest.importorskip("build123d")


def bench():
    """``benchmarks/cad_ogrid.py`` as a module (its first ring's aspect)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "cad_ogrid", Path(__file__).parents[1] / "benchmarks" / "cad_ogrid.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def plate(*args, **kwargs):
    """The benchmark's plate with a hole or a slot (``benchmarks/cad_ogrid.py::plate``)."""
    return bench().plate(*args, **kwargs)


def quiet_mesh(shape, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the hole's wall is not planar: not meshed
        return cadquad.mesh(shape, **kw)


def face_names(m, scheme):
    return [f for f, s in zip(m.cad.faces, m.cad.face_schemes, strict=True) if s == scheme]


def edge_use(quads):
    e = np.sort(np.stack([quads, np.roll(quads, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    return np.unique(e, axis=0, return_counts=True)


@pytest.mark.parametrize("size", [1.0, 0.4, 0.15])
def test_plate_with_a_hole_is_two_ogrid_faces_conforming_with_the_walls(size):
    m = quiet_mesh(plate(), size=size)
    m.validate()
    caps = face_names(m, "ogrid")
    assert len(caps) == 2 and m.cad.unmapped == ()
    assert sorted(face_names(m, "grid")) == sorted(f for f in m.cad.faces if f not in caps)
    edges, n = edge_use(m.quads)
    # A closed plate but for the hole's wall (not meshed): every mesh edge is in two quads
    # except the two holes' edges, in one.
    r = np.hypot(*m.points[edges].mean(axis=1)[:, :2].T)
    assert (n[r > 2.0 + 1e-6] == 2).all()
    assert (n[r < 2.0 + 1e-6] == 1).all() and (r < 2.0 + 1e-6).sum() > 0
    for cap in caps:  # a loop over the two O-grid faces
        q = m.quads[m.cell_sets[cap]]
        e, k = edge_use(q)
        boundary = np.unique(e[k == 1])
        p = m.points[boundary]
        rad = np.hypot(p[:, 0], p[:, 1])
        on_hole = rad < 3.0
        # Every hole node on the circle; as many on the hole as on the outer loop.
        assert np.abs(rad[on_hole] - 2.0).max() < 1e-9
        assert on_hole.sum() == (~on_hole).sum()
        # A structured grid: no interior node in other than four quads.
        nodes, val = np.unique(q, return_counts=True)
        assert (val[~np.isin(nodes, boundary)] == 4).all()
        longest = np.hypot(*np.diff(m.points[e], axis=1)[:, 0, :2].T).max()
        assert longest <= size * (1 + 1e-9)
        # The face's sets: its quads' nodes; the hole edge's set: exactly its hole nodes.
        assert np.array_equal(np.sort(m.point_sets[cap]), nodes)
        z = m.points[q[0, 0], 2]
        (hole_set,) = [
            n
            for n, ids in m.point_sets.items()
            if n.startswith("edge_")
            and np.allclose(m.points[ids, 2], z)
            and np.hypot(*m.points[ids, :2].T).max() < 3
        ]
        assert np.array_equal(np.sort(m.point_sets[hole_set]), np.sort(boundary[on_hole]))
    # The second-order midpoints of the hole's segments: on the circle too.
    assert np.abs(np.hypot(*m.cad.curve_points[:, :2].T) - 2.0).max() < 1e-9


def test_slot_and_ellipse_holes():
    m = quiet_mesh(plate(slot=(5.0, 2.0)), size=0.4)
    m.validate()
    caps = face_names(m, "ogrid")
    assert len(caps) == 2
    slot = shapely.LineString([(-1.5, 0), (1.5, 0)]).buffer(1.0, quad_segs=256).exterior
    q = m.quads[m.cell_sets[caps[0]]]
    e, k = edge_use(q)
    p = m.points[np.unique(e[k == 1])]
    near = np.abs(p[:, 0]) < 2.6
    inner = p[near & (np.abs(p[:, 1]) < 1.1)]
    d = shapely.distance(slot, shapely.points(inner[:, :2]))
    assert len(inner) > 8 and d.max() < 1e-3  # on the slot (its arcs sampled 1024 times here)

    with bd.BuildPart() as p:
        with bd.BuildSketch():
            bd.Rectangle(10, 8)
            bd.Ellipse(3, 2, mode=bd.Mode.SUBTRACT)
        bd.extrude(amount=1)
    m = quiet_mesh(p.part, size=0.4)
    m.validate()
    assert len(face_names(m, "ogrid")) == 2
    pts = m.points[np.unique(m.quads[m.cell_sets[face_names(m, "ogrid")[0]]])]
    on = (pts[:, 0] / 3) ** 2 + (pts[:, 1] / 2) ** 2
    assert on.min() > 1 - 1e-6 and np.abs(on[on < 1.02] - 1).max() < 1e-6


def loops_of(topo):
    return {i: [cad_faces._chain(lp, topo.edges, i) for lp in f.loops] for i, f in enumerate(topo.faces)}


def test_the_counts_match_each_patch_and_the_cuts():
    from cadquad.cad.occ import load_shape
    from cadquad.cad.occ_topology import topology

    topo = topology(load_shape(plate(10.0, 9.0, 2.5)))
    planar = [i for i, f in enumerate(topo.faces) if f.planar]
    loops = loops_of(topo)
    counts = {
        j: cad_faces._initial_count(topo.edges[j], 0.5, 0.01)
        for i in planar
        for lp in loops[i]
        for j, _ in lp
    }
    plan = intervals.assign(topo, planar, {i: loops[i] for i in planar}, counts, 0.5)
    assert len(plan.ogrids) == 2
    for og in plan.ogrids.values():
        for side, arc in zip(og.sides(), og.arcs, strict=True):
            assert sum(plan.counts[j] for j in side) == sum(og.counts[og.segs[m][0]] for m in arc)
        lengths = np.hypot(*(og.corner_uv - og.hole_uv).T)
        assert 2 * og.counts[og.cut] * 0.5 >= lengths.max()  # each cut's pieces no longer than size
        # The hole edge's count: its segments' sum, each segment divided evenly.
        (j,) = og.split
        assert plan.counts[j] == sum(og.counts[v] for v, jj, *_ in og.segs if jj == j)


def test_off_centre_hole_goes_to_the_pieces_with_why():
    m = quiet_mesh(plate(at=(2.8, 0.0)), size=0.4)
    m.validate()
    assert face_names(m, "ogrid") == []
    assert len(m.cad.unmapped) == 2
    assert all("not an O-grid: its hole is off-centre" in u for u in m.cad.unmapped)
    assert "at most 2 times" in m.cad.unmapped[0]


def test_a_small_hole_is_not_refined_more_than_four_times():
    # The outer sides (10 long) would put 17 coarse pieces on each quarter of a circle of
    # radius 1, which its own rules (turn and chord) give 4: 4.25 times finer.
    m = quiet_mesh(plate(r=1.0), size=0.3)
    m.validate()
    assert face_names(m, "ogrid") == [] and len(m.cad.unmapped) == 2
    assert all("not an O-grid: its hole's arc" in u and "at most 4)" in u for u in m.cad.unmapped)


def test_skewed_ogrid_goes_to_the_pieces_with_why():
    m = quiet_mesh(plate(20.0, 8.0, slot=(10.0, 3.0)), size=0.5)
    m.validate()
    assert face_names(m, "ogrid") == [] and len(m.cad.unmapped) == 2
    assert all(
        "not an O-grid: its patches' worst quad has a scaled Jacobian of 0.3" in u for u in m.cad.unmapped
    )


def test_an_ogrid_worse_than_its_cut_angles_allow_goes_to_the_pieces():
    # A 12 x 8 plate: the cuts meet the long sides at 34 degrees at least, the patches'
    # worst quad near its sine (0.61 smoothed, against the pieces' 0.74), below 0.65: the pieces.
    m = quiet_mesh(plate(12.0, 8.0, 2.5), size=0.5)
    m.validate()
    assert face_names(m, "ogrid") == [] and len(m.cad.unmapped) == 2
    for why in m.cad.unmapped:
        found = re.search(r"not an O-grid: its patches' worst quad has a scaled Jacobian of ([0-9.]+)", why)
        assert found and 0.5 < float(found.group(1)) < 0.65
        assert "(at least 0.65; its cuts meet its loops at 3" in why
    assert quality_min(m) > 0.65  # the pieces do better


def quality_min(m):
    from cadquad.quality import quality

    return float(quality(m)["scaled_jacobian"].min())


def circle_edge(r, k0=0.0):
    def sample(k):
        t = k0 + np.linspace(0.0, 2 * math.pi, k + 1)
        return np.stack([r * np.cos(t), r * np.sin(t), np.zeros(k + 1)], axis=1)

    return sample


def line_edge(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return lambda k: a + np.linspace(0.0, 1.0, k + 1)[:, None] * (b - a)


def square_with_disk(fill: bool) -> Topology:
    """A square 10 x 10 with a hole of radius 2 and, with ``fill``, the disk in the hole:
    the circle then bounds two meshed faces."""
    v = np.array([[-5, -5, 0], [5, -5, 0], [5, 5, 0], [-5, 5, 0], [2, 0, 0]], dtype=float)
    edges = [CadEdge("LINE", 10.0, k, (k + 1) % 4, line_edge(v[k], v[(k + 1) % 4])) for k in range(4)]
    edges.append(CadEdge("CIRCLE", 4 * math.pi, 4, 4, circle_edge(2.0), radius=2.0))
    faces = [CadFace("PLANE", 100 - 4 * math.pi, ((0, 1, 2, 3), (4,)))]
    if fill:
        faces.append(CadFace("PLANE", 4 * math.pi, ((4,),)))
    return Topology(tuple(faces), tuple(edges), v, np.array([10.0, 10.0, 0.0]))


def test_a_hole_edge_another_face_holds_is_not_divided():
    from cadquad.cad.faces import mesh_topology

    m = mesh_topology(square_with_disk(False), size=0.5)
    m.validate()
    assert m.cad.face_schemes == ("ogrid",)
    m = mesh_topology(square_with_disk(True), size=0.5)
    m.validate()
    assert m.cad.face_schemes == ("pieces", "pieces")
    (why,) = m.cad.unmapped
    assert why == "face_0: not an O-grid: its hole's edge_4, to be divided at a cut's end, also bounds face_1"
    # The circle uniformly divided, as the disk needs it: its nodes at equal angles.
    rad = np.hypot(m.points[:, 0], m.points[:, 1])
    ang = np.sort(np.arctan2(m.points[np.abs(rad - 2) < 1e-9, 1], m.points[np.abs(rad - 2) < 1e-9, 0]))
    assert np.ptp(np.diff(ang)) < 1e-9


def test_detect_refuses_what_is_not_an_ogrid_in_shape():
    from cadquad.cad.occ import load_shape
    from cadquad.cad.occ_topology import topology

    with bd.BuildPart() as p:  # a square hole: corners, not a smooth curve
        with bd.BuildSketch():
            bd.Rectangle(10, 10)
            bd.Rectangle(3, 3, mode=bd.Mode.SUBTRACT)
        bd.extrude(amount=1)
    topo = topology(load_shape(p.part))
    loops = loops_of(topo)
    for i, f in enumerate(topo.faces):
        if len(f.loops) == 2:
            c = intervals.face_sides(topo, i, loops[i][0])
            assert c is not None and ogrid.detect(topo, i, loops[i], c, {}, 0.5, {}) is None
    m = quiet_mesh(p.part, size=0.5)
    assert face_names(m, "ogrid") == [] and not any("O-grid" in u for u in m.cad.unmapped)


def test_graded_size_meshes_the_faces_by_the_pieces():
    m = quiet_mesh(plate(), size=[0.5, Refine(near=[(2.0, 0.0, 1.0)], size=0.15, growth=1.3)])
    m.validate()
    assert face_names(m, "ogrid") == []


@pytest.mark.parametrize(
    ("n", "first", "growth"),
    [(5, 0.1, 1.5), (12, 0.02, 1.25), (40, 0.01, 1.2), (9, 0.2, 1.3), (4, 0.1, 1.25)],
)
def test_graded_pieces_start_at_the_hole_spacing_and_grow_by_at_most_growth(n, first, growth):
    s = ogrid.graded(n, first, growth)
    assert len(s) == n and abs(s.sum() - 1.0) < 1e-12
    ratio = s[1:] / s[:-1]
    assert ratio.min() >= 1.0 - 1e-12 and ratio.max() <= growth * (1.0 + 1e-12)
    if n * first >= 1.0:  # even pieces no longer than the first: even
        assert np.ptp(s) < 1e-12
    elif (first * growth ** np.arange(n)).sum() < 1.0:  # too few: growing by growth from more
        assert s[0] > first and np.allclose(ratio, growth)
    else:
        assert abs(s[0] - first) < 1e-12  # the first one as asked


def test_graded_need_is_the_fewest_pieces_that_reach_the_outer_spacing():
    for length, first, last in [(3.0, 0.1, 0.5), (5.07, 0.0625, 0.25), (1.0, 0.3, 0.4), (2.0, 0.5, 0.1)]:
        n = ogrid.graded_need(length, first, last)
        s = ogrid.graded(n, first / length) * length
        assert s.max() <= max(last, first) * (1.0 + 1e-9)
        if first < last and first < length:
            assert abs(s[0] - first) < 1e-9
            # One piece fewer: the rows cannot stay within the outer spacing.
            assert (ogrid.graded(n - 1, first / length) * length).max() > last * (1.0 + 1e-9)


@pytest.mark.parametrize("size", [1.0, 0.4, 0.15])
@pytest.mark.parametrize("slot", [None, (5.0, 2.0)])
def test_the_first_ring_at_the_hole_is_about_square(size, slot):
    # Evenly divided cuts gave quads 2.7 times deeper than their side on the hole.
    first_ring = bench().first_ring

    m = quiet_mesh(plate(slot=slot), size=size)
    caps = face_names(m, "ogrid")
    assert len(caps) == 2
    for cap in caps:  # a loop over the two O-grid faces
        ring = first_ring(m.points, m.quads[m.cell_sets[cap]])
        assert len(ring) > 8 and 0.5 < ring.min() and ring.max() < 2.0
        assert 0.8 < ring.mean() < 1.3


@pytest.mark.parametrize("size", [1.0, 0.4, 0.15])
def test_the_rows_along_a_cut_grow_by_at_most_growth(size, monkeypatch):
    from cadquad.cad import ogrid_mesh

    def diagonal(m):  # the top face's cut from (5, 5) to the hole: its nodes by radius
        p = m.points
        on = (np.abs(p[:, 2] - p[:, 2].max()) < 1e-9) & (np.abs(p[:, 0] - p[:, 1]) < 1e-9) & (p[:, 0] > 0)
        return np.diff(np.sort(np.hypot(p[on, 0], p[on, 1])))

    monkeypatch.setattr(ogrid_mesh, "_SMOOTH", None, raising=False)  # the grid as the cuts divide it
    gaps = diagonal(quiet_mesh(plate(), size=size))
    assert len(gaps) >= 4 and abs(gaps.sum() - (math.sqrt(50) - 2)) < 1e-9
    ratio = gaps[1:] / gaps[:-1]
    assert ratio.min() > 1 - 1e-9 and ratio.max() < ogrid.GROWTH * (1 + 1e-9)
    assert ratio.max() > 1.1  # graded, not even
    assert gaps.max() <= size * (1 + 1e-9)
    # The first row about the hole's spacing there (a quarter of the circle over the
    # corner's side's pieces).
    m = quiet_mesh(plate(), size=size)
    p = m.points
    top = np.abs(p[:, 2] - p[:, 2].max()) < 1e-9
    spacing = math.pi * 2.0 * 2.0 / (top & (np.abs(np.hypot(p[:, 0], p[:, 1]) - 2.0) < 1e-9)).sum()
    assert 0.5 < gaps[0] / spacing < 2.0


def outlined_part(outline, hole, tilt=None, block=False):
    """A four-cornered outline (a parallelogram, a trapezoid, or a rectangle whose top side
    is an arc), 12 x 10 about, with an off-centre circle or ellipse through it, 1.5 thick;
    with ``block`` a separate box against its bottom side; turned by ``tilt``. Returns the
    shape and the matrix taking its points back to the sketch's frame."""
    with bd.BuildPart() as p:
        with bd.BuildSketch():
            if outline == "parallelogram":
                bd.Polygon((-5.5, -5), (4.5, -5), (5.5, 5), (-4.5, 5), align=None)
            elif outline == "trapezoid":
                bd.Polygon((-6, -5), (6, -5), (5.2, 5), (-5.6, 5), align=None)
            else:
                with bd.BuildLine():
                    bd.Polyline((-6, 5), (-6, -5), (6, -5), (6, 5))
                    bd.ThreePointArc((6, 5), (0, 6), (-6, 5))
                bd.make_face()
            with bd.Locations(HOLE_AT):
                if hole == "ellipse":
                    bd.Ellipse(3.0, 2.2, mode=bd.Mode.SUBTRACT)
                else:
                    bd.Circle(2.6, mode=bd.Mode.SUBTRACT)
        bd.extrude(amount=1.5)
    shape = p.part
    if block:
        box = bd.Box(12, 6, 1.5, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
        shape = bd.Compound([shape, bd.Pos(0, -8, 0) * box])
    back = np.eye(3)
    if tilt:
        rot = bd.Rot(*tilt)
        shape = rot * shape
        back = np.array([tuple((rot * bd.Pos(*e)).position) for e in np.eye(3)]).T
    return shape, back


HOLE_AT = (0.3, -0.2)


def open_edges_by_cad_edge(m):
    """The CAD edges that hold mesh edges in one quad only, and how many such edges no CAD
    edge holds (a seam inside a face where two grids fail to conform)."""
    e, n = edge_use(m.quads)
    key = e[n == 1] @ np.array([len(m.points), 1])
    held = np.zeros(len(key), dtype=bool)
    names = set()
    for name, pairs in m.edge_sets.items():  # a loop over set names
        hit = np.isin(key, np.sort(pairs, axis=1) @ np.array([len(m.points), 1]))
        names |= {name} if hit.any() else set()
        held |= hit
    return names, int((~held).sum())


@pytest.mark.parametrize(
    ("outline", "hole", "tilt", "block"),
    [
        ("parallelogram", "ellipse", None, False),
        ("parallelogram", "circle", (30, -20, 50), True),
        ("trapezoid", "circle", None, False),
        ("trapezoid", "ellipse", (0, 90, 0), False),
        ("arc-topped", "circle", None, True),
        ("arc-topped", "ellipse", (-40, 10, 170), False),
    ],
)
def test_ogrid_faces_on_other_outlines_conform_and_keep_their_promises(
    outline, hole, tilt, block, monkeypatch
):
    # Outlines of the random scan in docs/mapped.md (the O-grid was tuned on rectangles):
    # the faces are O-grids, conform with their walls and with a touching solid (the same
    # CAD edges open as with O-grid faces off), their hole nodes on the hole, no edge
    # longer than the size.
    size = 0.8
    shape, back = outlined_part(outline, hole, tilt, block)
    m = quiet_mesh(shape, size=size, conform=block)
    m.validate()
    caps = face_names(m, "ogrid")
    assert len(caps) == 2 and m.cad.unmapped == () and m.cad.failed == ()
    e, _ = edge_use(m.quads)
    assert np.linalg.norm(np.diff(m.points[e], axis=1)[:, 0], axis=1).max() <= size * (1 + 1e-9)
    monkeypatch.setattr(ogrid, "detect", lambda *a, **k: None)
    pieces = quiet_mesh(shape, size=size, conform=block)
    assert face_names(pieces, "ogrid") == []
    names, loose = open_edges_by_cad_edge(m)
    assert loose == 0 and names == open_edges_by_cad_edge(pieces)[0]
    local = m.points @ back - [*HOLE_AT, 0.0]  # in the sketch's frame, from the hole's centre
    for cap in caps:  # a loop over the two O-grid faces
        q = m.quads[m.cell_sets[cap]]
        fe, k = edge_use(q)
        boundary = np.unique(fe[k == 1])
        x, y = local[boundary, 0], local[boundary, 1]
        on = (x / 3.0) ** 2 + (y / 2.2) ** 2 if hole == "ellipse" else (x / 2.6) ** 2 + (y / 2.6) ** 2
        on_hole = on < 2.0  # the outer loop is farther out than twice the hole's level set
        assert on_hole.sum() == (~on_hole).sum() > 8
        assert np.abs(on[on_hole] - 1.0).max() < 1e-7
        nodes, val = np.unique(q, return_counts=True)
        assert (val[~np.isin(nodes, boundary)] == 4).all()
