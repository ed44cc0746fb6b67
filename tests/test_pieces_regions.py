"""General planar regions: concave polygons and holes, meshed by pieces (scheme "pieces" / "triangles")."""

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st

import cadquad
from cadquad import errors

L_SHAPE = [(0, 0), (6, 0), (6, 1), (1, 1), (1, 4), (0, 4)]
NOTCH = [(0, 0), (10, 0), (10, 10), (6, 10), (5, 3), (4, 10), (0, 10)]
PLATE = shapely.box(0, 0, 100, 60).difference(
    shapely.unary_union([shapely.Point(x, y).buffer(5, quad_segs=8) for x in (15, 85) for y in (10, 50)])
)
DISK = shapely.Point(0, 0).buffer(10, quad_segs=32).difference(shapely.Point(3, 0).buffer(3, quad_segs=16))


def longest_edge(m):
    e = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    return float(np.hypot(*e.T).max())


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
@pytest.mark.parametrize(
    "domain, size, holes",
    [(L_SHAPE, 0.2, 0), (NOTCH, 0.4, 0), (PLATE, 3.0, 4), (DISK, 0.8, 1)],
    ids=["L", "notch", "plate", "disk"],
)
def test_every_invariant_holds(domain, size, holes, scheme):
    m = cadquad.mesh(domain, size=size, scheme=scheme)
    m.validate()  # convex CCW quads, conformity, no duplicate/unused nodes, area, boundary, Euler
    region = shapely.Polygon(domain) if not isinstance(domain, shapely.Polygon) else domain
    assert m.area == pytest.approx(region.area, rel=1e-10)
    assert len(m.points) - len(m.edges) + len(m.quads) == 1 - holes
    assert longest_edge(m) <= size * (1 + 1e-9)
    # No quad centroid inside a hole (nor outside the region).
    c = m.points[m.quads].mean(axis=1)
    assert shapely.contains_xy(region, c[:, 0], c[:, 1]).all()
    for hole in region.interiors:
        assert not shapely.contains_xy(shapely.Polygon(hole), c[:, 0], c[:, 1]).any()


def test_the_default_takes_concave_polygons_and_holes():
    assert cadquad.mesh(L_SHAPE, size=0.5).scheme == "pieces"
    assert cadquad.mesh(PLATE, size=5.0).scheme == "pieces"
    assert cadquad.mesh("six_sided").scheme == "mapped"  # convex input keeps its scheme


def test_point_sets_follow_each_side_and_hole():
    m = cadquad.mesh(PLATE, size=4.0)
    ext = np.asarray(shapely.orient_polygons(PLATE).exterior.coords)
    for i in range(len(ext) - 1):
        nodes = m.point_sets[f"side_{i}"]
        a, b = ext[i], ext[i + 1]
        p = m.points[nodes]
        cross = (b[0] - a[0]) * (p[:, 1] - a[1]) - (b[1] - a[1]) * (p[:, 0] - a[0])
        assert np.abs(cross).max() <= 1e-9 * np.hypot(*(b - a)) * 100
        np.testing.assert_allclose(p[0], a, atol=1e-12)
        np.testing.assert_allclose(p[-1], b, atol=1e-12)
    hole_sides = [k for k in m.point_sets if k.startswith("hole")]
    assert len(hole_sides) == sum(len(r.coords) - 1 for r in PLATE.interiors)


def test_merging_beats_the_plain_split():
    merged = cadquad.quality(cadquad.mesh(PLATE, size=2.0, scheme="pieces")).scaled_jacobian
    split = cadquad.quality(cadquad.mesh(PLATE, size=2.0, scheme="triangles")).scaled_jacobian
    assert merged.mean() > split.mean() + 0.1
    assert merged.min() > 0.3


def test_a_rectangle_is_a_perfect_grid():
    m = cadquad.mesh(shapely.box(0, 0, 3, 2), size=0.25, scheme="pieces")
    assert cadquad.quality(m).scaled_jacobian.min() == pytest.approx(1.0)
    assert len(m.quads) == 12 * 8


@pytest.mark.parametrize(
    "name, domain",
    [
        ("sliver", shapely.box(0, 0, 40, 0.5)),
        ("short edge 1e-3", shapely.Polygon([(0, 0), (5, 0), (5, 5 - 1e-3), (5 - 1e-3, 5), (0, 5)])),
        (
            "short edge 1e-6",
            shapely.Polygon([(0, 0), (6, 0), (6, 1), (1, 1), (1, 1 + 1e-6), (1 - 1e-6, 4), (0, 4)]),
        ),
    ],
)
def test_short_edges_and_slivers_do_not_blow_up_the_count(name, domain):
    side = math.sqrt(domain.area)
    square = len(cadquad.mesh(shapely.box(0, 0, side, side), size=0.5).quads)
    m = cadquad.mesh(domain, size=0.5).validate()
    assert len(m.quads) <= 3 * square, (name, len(m.quads), square)


def test_multipolygon_parts_are_separate_cell_sets():
    mp = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(3, 0, 5, 1)])
    m = cadquad.mesh(mp, size=0.25).validate()
    assert set(m.cell_sets) == {"part0", "part1"}
    assert len(m.cell_sets["part0"]) + len(m.cell_sets["part1"]) == len(m.quads)


def test_bad_general_input():
    with pytest.raises(errors.SelfIntersectionError, match="Self-intersection"):
        cadquad.mesh([(0, 0), (2, 2), (2, 0), (0, 2)], scheme="pieces")
    with pytest.raises(errors.ParameterError, match="positive"):
        cadquad.mesh(L_SHAPE, size=0.0)
    with pytest.raises(errors.ParameterError, match="unknown scheme"):
        cadquad.mesh(L_SHAPE, scheme="paving")


@st.composite
def star_with_hole(draw):
    k = draw(st.integers(5, 14))
    r = np.array(draw(st.lists(st.floats(0.4, 1.0), min_size=k, max_size=k)))
    gaps = np.array(draw(st.lists(st.floats(0.1, 1.0), min_size=k, max_size=k)))
    t = 2 * np.pi * np.cumsum(gaps) / gaps.sum()  # angles at least a few degrees apart
    poly = shapely.Polygon(np.column_stack([r * np.cos(t), r * np.sin(t)]))
    if not poly.is_valid or poly.area < 0.05:
        poly = shapely.Point(0, 0).buffer(0.8, quad_segs=4)
    if draw(st.booleans()):
        hole = shapely.Point(0, 0).buffer(draw(st.floats(0.05, 0.2)), quad_segs=draw(st.integers(1, 6)))
        if poly.buffer(-0.05).contains(hole):
            poly = poly.difference(hole)
    scale = draw(st.sampled_from([1e-3, 1.0, 1e4]))
    return shapely.affinity.scale(poly, scale, scale, origin=(0, 0)), scale


@pytest.mark.slow
@settings(deadline=None)
@given(star_with_hole(), st.sampled_from([0.05, 0.1, 0.2]))
def test_random_concave_regions(case, rel_size):
    poly, scale = case
    m = cadquad.mesh(poly, size=rel_size * scale)
    m.validate()
    assert longest_edge(m) <= rel_size * scale * (1 + 1e-9)


def test_size_on_a_star_with_a_thin_spike():
    # Found by the property test: shapely's minimum_rotated_rectangle returned a flat
    # rectangle for this (valid) polygon at this scale, so the face had no lattice.
    r = np.array([0.673, 0.578, 0.734, 0.779, 0.579, 0.865, 0.905, 0.415])
    gaps = np.array([0.19, 0.551, 0.153, 0.276, 0.885, 0.999, 0.858, 0.248])
    t = 2 * np.pi * np.cumsum(gaps) / gaps.sum()
    poly = shapely.Polygon(np.column_stack([r * np.cos(t), r * np.sin(t)]))
    m = cadquad.mesh(shapely.affinity.scale(poly, 1e-3, 1e-3, origin=(0, 0)), size=5e-5)
    assert longest_edge(m) <= 5e-5 * (1 + 1e-9)


def test_a_tiny_hole_is_graded_not_flattened():
    region = shapely.box(0, 0, 20, 10).difference(shapely.Point(5, 5).buffer(0.01, quad_segs=8))
    for size in (4.0, 1.0):
        m = cadquad.mesh(region, size=size).validate()
        assert cadquad.quality(m).scaled_jacobian.min() > 0.25, size  # 0.005 before small loops were graded
        assert longest_edge(m) <= size * (1 + 1e-9)


def test_a_long_thin_slot_is_not_graded_like_a_small_hole():
    # Its perimeter is short next to a coarse size, but it is long: grading it to its
    # 0.05 ends once gave 556 quads and a worst scaled Jacobian of 0.011 here.
    region = shapely.box(0, 0, 20, 10).difference(shapely.box(2.5, 4.975, 17.5, 5.025))
    m = cadquad.mesh(region, size=4.0).validate()
    assert len(m.quads) < 100
    assert cadquad.quality(m).scaled_jacobian.min() > 0.3


def test_improve_worst_never_collapses_a_side():
    # Found by the property test: on this 1e-6 sliver, longer trial steps let a side
    # shrink by a quarter per round against the then-current shortest side, to 1e-9
    # of the part. The floor is now the node's shortest side when the search starts.
    from cadquad.kernels.smoothing import improve_worst

    poly = np.array(
        [[8.95617672e-07, 1.09641941e-08], [9.98463808e-07, 1.66532029e-08], [9.84461628e-07, 1.86871874e-08],
         [9.26706311e-07, 1.97003894e-08], [3.44122599e-07, 1.53115894e-08], [-5.32195945e-07, -6.90249367e-10],
         [-9.43564921e-07, -1.29270482e-08], [-9.08136275e-07, -1.98102787e-08], [-4.93521412e-07, -1.71899761e-08],
         [4.02162129e-07, -2.23698346e-09]]
    )  # fmt: skip
    scale = float(np.hypot(*(poly.max(0) - poly.min(0))))
    m = cadquad.mesh(poly, size=scale / 8)
    side = np.linalg.norm(m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]], axis=1)
    assert side.min() > 1e-4 * scale
    # And directly: a quarter of each node's shortest side at the start is the floor.
    p = m.points.copy()
    before = np.linalg.norm(p[m.edges[:, 0]] - p[m.edges[:, 1]], axis=1).min()
    free = np.ones(len(p), dtype=bool)
    free[m.boundary_edges.ravel()] = False
    q = improve_worst(p, m.quads, free, below=1.0, rounds=400)
    after = np.linalg.norm(q[m.edges[:, 0]] - q[m.edges[:, 1]], axis=1).min()
    assert after >= 0.25 * before * (1 - 1e-12)


# -- sharp corners, tiny holes: meshed, or the feature named (issue 17) ---------------------

SHARP_HOLE = shapely.Polygon(
    [(0.2973, 0.051821), (0.168265, 0.089956), (-0.039227, 0.102478), (-0.242402, 0.073157), (-0.329116, 0.029861),
     (-0.331258, -0.027648), (-0.193507, -0.085265), (0.06464, -0.101312), (0.235155, -0.075256), (0.343839, 0.0)],
    [[(0.051955, 0.019874), (0.147983, -0.007732), (0.173358, 0.003578)]],
)  # fmt: skip


def test_a_hole_with_a_sharp_corner_is_meshed():
    # Found by the property run: the hole's sides meet at 8.4 deg, and divided evenly (0.05
    # and 0.061 long) a node of one lay in a segment's diametral circle of the other, by
    # turns, however often they were halved ("a gap narrower than the tolerance?"). Divided
    # alike at the corner, their nodes pair up across it.
    m = cadquad.mesh(SHARP_HOLE).validate()
    assert m.area == pytest.approx(SHARP_HOLE.area, rel=1e-10)
    assert len(m.points) - len(m.edges) + len(m.quads) == 0
    corner = np.asarray(shapely.orient_polygons(SHARP_HOLE).interiors[0].coords[0])
    np.testing.assert_allclose(m.points[m.point_sets["hole0_side_0"][0]], corner, rtol=0, atol=1e-15)


def test_a_sliver_triangle_is_meshed_by_the_pieces():
    # Sides meeting at 0.007 and 0.012 deg; refused before as a side "divided more than 64
    # times finer than size asks".
    tri = shapely.Polygon([(0.108076, 4e-5), (0.192643, 5.915e-5), (-0.036095, 5.499e-5)])
    for size in (0.136, 0.01):
        m = cadquad.mesh(tri, size=size, scheme="pieces").validate()
        assert longest_edge(m) <= size * (1 + 1e-9)


def test_a_tiny_hole_is_named_with_its_size_and_place():
    # Qhull's Delaunay test cannot resolve a hole a millionth of the size; the error said
    # "a gap or sliver far narrower than the size".
    region = shapely.box(0, 0, 2, 2).difference(shapely.Point(1, 1).buffer(1e-7, quad_segs=2))
    with pytest.raises(
        errors.DomainError,
        match=r"hole 0 is 2e-07 across at \(x=1, y=1\), 1e\+06 times smaller than size=0.2",
    ):
        cadquad.mesh(region, size=0.2)


def test_sides_divided_alike_have_no_zero_length_segment():
    # Found by the property run: at a sharp corner between sides of (nearly) one length, the
    # shorter side's far vertex, copied onto the longer, landed a hair from its end (a
    # segment 1e-15 long, whose normal was NaN).
    from cadquad.schemes.pieces.boundary import matched_loop as _matched_loop

    a = np.radians(3.0)
    apex = (1 + 1e-15) * np.array([np.cos(a), np.sin(a)])
    ring = np.array([(0.0, 0.0), (1.0, 0.0), apex, (0.0, 0.0)])  # sharp at vertex 0
    for factor in (1, 2, 8):
        coarse, mid, side = _matched_loop(ring, 0.1, np.array([True, False, False]), factor)
        seg = np.hypot(*(np.roll(coarse, -1, axis=0) - coarse).T)
        assert seg.min() > 1e-6 * seg.max()
        assert np.array_equal(coarse[np.r_[True, side[1:] != side[:-1]]], ring[:-1])  # vertices as given
        # The nodes pair up across the corner: the same distances from it on both sides.
        d0 = np.hypot(*coarse[side == 0][1:].T)
        d2 = np.sort(np.hypot(*coarse[side == 2][1:].T))
        np.testing.assert_allclose(d0, d2, rtol=1e-12)
        np.testing.assert_allclose(mid, 0.5 * (coarse + np.roll(coarse, -1, axis=0)), rtol=0, atol=1e-15)


def test_nodes_are_paired_across_a_sliver():
    # Found by the property run: a star squashed 1e4 times, with a diamond hole, whose sides
    # run a few 1e-5 apart over their whole length (corners of 0.01 deg). Halved sides, or
    # sides divided alike at the corners, kept nodes inside the other side's diametral
    # circles; each node's foot on the other side, a node too, pairs them up.
    region = shapely.from_wkt(
        "POLYGON ((1.6198415 -7e-5, 1.2037618 -0.0001167, 0.3338191 -8.7687659e-5, 0.8481008 -5.6917779e-6, "
        "1.4227446 -3.6756032e-6, 1.6198415 -7e-5), (0.9128528 -2.7178525e-5, 0.7806279 -4.0401018e-5, "
        "0.9128528 -5.362351e-5, 1.0450778 -4.0401018e-5, 0.9128528 -2.7178525e-5))"
    )
    m = cadquad.mesh(region).validate()
    assert len(m.points) - len(m.edges) + len(m.quads) == 0
    assert m.area == pytest.approx(region.area, rel=1e-10)


def test_a_squashed_star_with_a_sharp_hole_corner_meshes():
    # Found by the property run: a star squashed 1e3 times with two small squashed holes;
    # hole 1's sides meet at 0.115 deg. It was refused, naming that corner (a 64-times
    # message before, then an IndexError), because the tries that recovered its boundary
    # left interior nodes in no piece; with those dropped (band.triangulate) it meshes.
    region = shapely.from_wkt(
        "POLYGON ((0.9998476951563913 1.7452406437284153e-5, 0.8359829098123113 -0.0005487554778786, 0.72"
        "89046223050655 -0.00068461525807, 0.1399089165667093 -0.0009901643778005, -0.013991071018449 -0."
        "0009999021201756, -0.6170319382141616 -0.0007869381088902, -0.9834757712608181 -0.00018103979491"
        "52, -0.9545453212864093 0.000298065814226, -0.6209072389324546 0.0007838840479569, -0.1461804518"
        "341957 0.0009892579418441, 0.5341069388167256 0.0008454169254917, 0.9366173191187277 0.000350354"
        "1030541, 0.9810154083560126 0.0001939298031972, 0.9998476951563913 1.7452406437284153e-5), (-0.0"
        "354603438970833 -0.0004723711416015, -0.0457189236970127 -0.0004487780233034, -0.069655688976806"
        "3 -0.0004393490807073, -0.0932488072749023 -0.0004496076605073, -0.1026777498709491 -0.000473544"
        "4257871, -0.0924191700710196 -0.0004971375440852, -0.0684824047912261 -0.0005065664866812, -0.04"
        "488928649313 -0.0004963079068813, -0.0354603438970833 -0.0004723711416015), (-0.2177728863025044"
        " 0.0003594330048147, -0.332603312648444 0.0004703234585433, -0.4434937663770283 0.00035549303219"
        "73, -0.3286633400310887 0.0002446025784688, -0.2177728863025044 0.0003594330048147))"
    )
    m = cadquad.mesh(region).validate()
    assert m.area == pytest.approx(region.area, rel=1e-10)
