"""Edge-case domains (issue 17): each gives a mesh that ``validate()`` accepts, or a clear error.

Touching parts and holes, extreme scales, repeated vertices, options that do not apply,
GeoJSON holes, and ``validate()`` itself (non-finite nodes, memory on many sides).
"""

import json
import tracemalloc

import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

import cadquad
from cadquad import errors
from cadquad.cli import main

SQUARE = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
L_SHAPE = np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)])


def check_region_mesh(m, region, euler):
    """Every invariant of a region's mesh, checked without ``validate()``."""
    p, q = m.points, m.quads
    assert np.isfinite(p).all()
    assert np.array_equal(np.unique(q), np.arange(len(p)))  # every node used
    scale = float(np.hypot(*(p.max(0) - p.min(0))))
    pairs = cKDTree(p).query_pairs(1e-9 * scale)
    assert not pairs, f"coincident nodes {sorted(pairs)[:3]}"
    xy = p[q] - p[q[:, :1]]
    e = np.roll(xy, -1, axis=1) - xy
    cross = np.roll(e, 1, axis=1)[..., 0] * e[..., 1] - np.roll(e, 1, axis=1)[..., 1] * e[..., 0]
    assert (cross > 0).all()
    directed = q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    assert len(np.unique(directed, axis=0)) == len(directed)
    und, cnt = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert cnt.max() <= 2
    assert len(p) - len(und) + len(q) == euler
    quads = shapely.polygons(p[q])
    assert shapely.area(quads).sum() == pytest.approx(region.area, rel=1e-10)
    assert shapely.union_all(quads).symmetric_difference(region).area <= 1e-9 * region.area


# -- touching parts and holes ------------------------------------------------------------


def test_parts_touching_at_a_corner_share_their_node():
    # Meshed part by part and concatenated, they had two nodes at (1, 1): validate() failed.
    region = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(1, 1, 2, 2)])
    m = cadquad.mesh(region, size=0.25).validate()
    at = np.flatnonzero((m.points == [1.0, 1.0]).all(axis=1))
    assert len(at) == 1
    in_part = [np.isin(at[0], m.quads[m.cell_sets[f"part{i}"]]) for i in (0, 1)]
    assert all(in_part)  # both parts' quads hold the one node
    check_region_mesh(m, region, euler=1)  # two discs joined at a point: 2 - 1


def test_a_vertex_touching_another_parts_side_is_a_node_of_both():
    # The triangle's apex (0.5, 1) lies inside the square's top side: that side gets a node
    # there, and its point set still runs from vertex to vertex.
    tri = shapely.Polygon([(0.5, 1.0), (0.9, 1.8), (0.1, 1.8)])
    region = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), tri])
    m = cadquad.mesh(region, size=0.2).validate()
    check_region_mesh(m, region, euler=1)
    top = m.points[m.point_sets["part0_side_1"]]  # the box's side 1: (1, 1) -> (0, 1)
    assert top[0].tolist() == [1.0, 1.0] and top[-1].tolist() == [0.0, 1.0]
    assert [0.5, 1.0] in top.tolist()


def test_three_parts_meeting_at_a_point():
    region = shapely.MultiPolygon(
        [
            shapely.box(0, 0, 1, 1),
            shapely.Polygon([(1, 1), (2, 1), (1, 2)]),
            shapely.Polygon([(1, 1), (0.2, 1.9), (0.1, 1.2)]),
            shapely.box(3, 0, 4, 1),  # and one apart
        ]
    )
    m = cadquad.mesh(region, size=0.25).validate()
    assert np.flatnonzero((m.points == [1.0, 1.0]).all(axis=1)).size == 1
    check_region_mesh(m, region, euler=2)  # 4 parts; the three at (1, 1) count 3 - 1 = 2 less


def test_a_hole_touching_the_exterior():
    # Refused before with "a gap narrower than the tolerance?".
    region = shapely.Polygon(4 * SQUARE, [[(0, 2), (1, 1.5), (1, 2.5)]])
    m = cadquad.mesh(region, size=0.5).validate()
    check_region_mesh(m, region, euler=0)  # 1 - 1 hole, touching or not
    at = np.flatnonzero((m.points == [0.0, 2.0]).all(axis=1))
    assert len(at) == 1
    # Quads on both sides of the hole meet at the touching point.
    centres = m.points[m.quads[np.isin(m.quads, at).any(axis=1)]].mean(axis=1)
    assert (centres[:, 1] < 2).any() and (centres[:, 1] > 2).any()


def test_two_holes_touching_each_other():
    # Refused before as "divided more than 64 times finer than size asks".
    region = shapely.Polygon(4 * SQUARE, [[(1, 1), (2, 1), (2, 2), (1, 2)], [(2, 2), (3, 2), (3, 3), (2, 3)]])
    m = cadquad.mesh(region, size=0.5).validate()
    check_region_mesh(m, region, euler=-1)


def test_rings_closer_than_the_tolerance_without_touching_are_refused():
    gap = 1e-13
    region = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(1 + gap, 0, 2, 1)])
    with pytest.raises(
        errors.DomainError,
        match=r"part 0 exterior vertex 0 at \(x=1, y=0\) is 9.99e-14 from part 1 exterior without touching it",
    ):
        cadquad.mesh(region, size=0.25)


# -- scale ---------------------------------------------------------------------------------


@pytest.mark.parametrize("side", [1e-300, 1e-200, 1e-160, 1e105, 1e154, 1e200, 1.7e308])
@pytest.mark.parametrize("kind", ["square", "L"])
def test_extreme_scales_mesh_and_validate(side, kind):
    # 1e-160 failed validate() (subnormal areas), 1e105 overflowed (OverflowError), 1e154
    # and beyond were "vertices coincide".
    shape = SQUARE if kind == "square" else L_SHAPE / 2
    m = cadquad.mesh(shape * side, size=0.2 * side).validate()
    assert m.points.min(axis=0).tolist() == [0.0, 0.0]
    assert m.points.max(axis=0).tolist() == [side, side]


@pytest.mark.parametrize("k", [-1000, -600, -340, 340, 600, 1000])
def test_a_domain_scaled_by_a_power_of_two_gives_the_same_mesh_scaled(k):
    # The scaling is exact: the mesh of 2**k * domain is 2**k * (the mesh of the domain),
    # bit for bit, for every path (mapped, the paper's, pieces, holes, touching parts).
    plate = shapely.box(0, 0, 1, 0.6).difference(shapely.Point(0.3, 0.3).buffer(0.1, quad_segs=8))
    touching = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(1, 1, 2, 2)])
    for domain, kw in [
        (SQUARE, {}),
        (SQUARE, {"scheme": "quads", "size": 0.1, "interior_point": (0.3, 0.4)}),
        (L_SHAPE, {"size": 0.2}),
        (plate, {"size": 0.05}),
        (touching, {"size": 0.3}),
    ]:
        ref = cadquad.mesh(domain, **kw)
        big = (
            shapely.transform(domain, lambda c: np.ldexp(c, k))
            if isinstance(domain, shapely.Geometry)
            else np.ldexp(domain, k)
        )
        kw2 = {
            key: np.ldexp(np.asarray(v, float), k) if key in ("size", "interior_point") else v
            for key, v in kw.items()
        }
        m = cadquad.mesh(big, **kw2).validate()
        assert np.array_equal(m.points, np.ldexp(ref.points, k)) and np.array_equal(m.quads, ref.quads)
        assert m.point_sets.keys() == ref.point_sets.keys()


def test_beyond_float64s_range_a_clear_error():
    with pytest.raises(errors.DomainError, match=r"shortest edge would be 1.25e-311 long, below 2.23e-308"):
        cadquad.mesh(SQUARE * 1e-310)
    with pytest.raises(errors.MeshTooLargeError, match=r"size=1e\+280 asks for about 1e20 elements across"):
        cadquad.mesh(SQUARE * 1e300, size=1e280)


def test_errors_on_extreme_domains_give_the_users_numbers():
    with pytest.raises(
        errors.InteriorPointError,
        match=r"\(x=2e-300, y=5e-301\) lies outside the polygon, at distance 1e-300",
    ):
        cadquad.mesh(SQUARE * 1e-300, interior_point=(2e-300, 0.5e-300))
    with pytest.raises(errors.SelfIntersectionError, match=r"Self-intersection\[5e\+299 5e\+299\]"):
        cadquad.mesh(shapely.Polygon(SQUARE[[0, 2, 1, 3]] * 1e300), scheme="pieces")
    with pytest.raises(errors.NonConvexError, match=r"at vertex 3 \(x=5e-301, y=4e-301\)"):
        cadquad.mesh(np.array([(0, 0), (1, 0), (1, 1), (0.5, 0.4), (0, 1)]) * 1e-300, scheme="quads")


def test_validate_checks_extreme_meshes_in_scaled_coordinates():
    m = cadquad.mesh(SQUARE * 1e-160, divisions=4, scheme="quads").validate()
    bad = cadquad.QuadMesh(m.points, m.quads[:, ::-1], polygon=m.polygon)  # every quad clockwise
    with pytest.raises(
        errors.InvalidMeshError, match=r"(?s)not strictly convex and counter-clockwise.*scaled by 2\*\*531"
    ):
        bad.validate()


# -- validate() itself ---------------------------------------------------------------------


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_validate_refuses_non_finite_nodes(value):
    m = cadquad.mesh(SQUARE, divisions=2, scheme="quads")
    p = m.points.copy()
    p[5] = value
    with pytest.raises(
        errors.InvalidMeshError, match=r"1 node\(s\) with non-finite coordinates, first node 5"
    ) as ei:
        cadquad.QuadMesh(p, m.quads, polygon=m.polygon).validate()
    assert "coincide" not in str(ei.value)


def test_validate_memory_grows_with_points_plus_sides():
    # A dense points x sides array took 1.1 GiB on this 3,000-sided polygon (1.5-6 GiB on
    # 10,000 sides); a nearest-side search takes a few MiB.
    t = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    m = cadquad.mesh(np.column_stack([np.cos(t), np.sin(t)]), divisions=2, scheme="fan")
    tracemalloc.start()
    try:
        m.validate()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20, peak
    # And the check still finds a boundary node off the boundary.
    p = m.points.copy()
    p[m.boundary_edges[0, 0]] *= 1.01
    with pytest.raises(errors.InvalidMeshError, match="off the boundary"):
        cadquad.QuadMesh(p, m.quads, polygon=m.polygon).validate()


# -- input ----------------------------------------------------------------------------------


def test_a_repeated_vertex_with_a_hole_is_named():
    # Reached scipy with NaN before ("'x' must be finite").
    outer = [(0, 0), (4, 0), (4, 0), (4, 4), (0, 4)]
    with pytest.raises(
        errors.DegenerateDomainError, match=r"the exterior: vertices 1 and 2 coincide at \(x=4, y=0\)"
    ):
        cadquad.mesh(shapely.Polygon(outer, [[(1, 1), (2, 1), (2, 2), (1, 2)]]), size=0.5)
    with pytest.raises(
        errors.DegenerateDomainError, match=r"hole 0: vertices 1 and 2 coincide at \(x=2, y=1\)"
    ):
        cadquad.mesh(shapely.Polygon(4 * SQUARE, [[(1, 1), (2, 1), (2, 1), (2, 2), (1, 2)]]), size=0.5)


@pytest.mark.parametrize(
    "vertices, what",
    [
        ([("0", "0"), ("1", "0"), ("1", "1"), ("0", "1")], "strings"),
        ([(0, 0), (1, 0), (1, "1"), (0, 1)], "strings"),
        ([(False, False), (True, False), (True, True)], "booleans"),
        ([(0, 0), (1, 0), (1, 1 + 1j), (0, 1)], "complex numbers"),
    ],
)
@pytest.mark.parametrize("scheme", [None, "pieces"])
def test_coordinates_must_be_numbers(vertices, what, scheme):
    # numpy turned the strings into numbers silently.
    with pytest.raises(errors.DomainError, match=f"coordinates must be real numbers, got {what}"):
        cadquad.mesh(vertices, scheme=scheme)


HOLED = shapely.Polygon(4 * SQUARE, [[(1, 1), (2, 1), (2, 2), (1, 2)]])


@pytest.mark.parametrize(
    "domain, kw, pattern",
    [
        (
            L_SHAPE,
            {"interior_point": (0.5, 0.5)},
            r"interior_point=\(0.5, 0.5\) is not used for a concave polygon",
        ),
        (L_SHAPE, {"interior_point": (np.nan, 9)}, r"interior_point=\(nan, 9\) is not used"),
        (HOLED, {"interior_point": "centroid"}, r"not used for a polygon with 1 hole\(s\)"),
        (
            shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(2, 0, 3, 1)]),
            {"interior_point": (0.5, 0.5)},
            "not used for a region of 2 parts",
        ),
        (SQUARE, {"scheme": "pieces", "interior_point": (0.5, 0.5)}, "not used by scheme 'pieces'"),
        (SQUARE, {"smooth": 5}, r"smooth must be True, False, None or a method .*, got 5 \(int\)"),
        (SQUARE, {"smooth": "laplacian"}, r"got 'laplacian'"),
        (
            L_SHAPE,
            {"tolerance": 0.01},
            r"tolerance=0.01 is the chord tolerance on a CAD shape's curved edges",
        ),
        (SQUARE, {"strict": True}, r"strict=True refuses a CAD shape's non-planar faces"),
    ],
)
def test_options_that_do_not_apply_are_refused(domain, kw, pattern):
    # Each was silently ignored.
    with pytest.raises(errors.ParameterError, match=pattern):
        cadquad.mesh(domain, **kw)


def test_an_interior_point_given_keeps_the_convex_scheme():
    # A mapped mesh over the count cap (a right triangle's kites: 2.5 x area / h^2; a very
    # short side did it before interval assignment) sends a convex polygon to the pieces,
    # which have no interior point; with a point given, the mapped mesh stays.
    poly = [(0, 0), (5, 0), (0, 5)]
    assert cadquad.mesh(poly, size=0.2).scheme == "pieces"
    m = cadquad.mesh(poly, size=0.2, interior_point=(1.5, 1.5))
    assert m.scheme != "pieces" and m.interior_point.tolist() == [1.5, 1.5]


# -- GeoJSON and the command line -----------------------------------------------------------

RING = [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]
HOLE = [[1, 1], [2, 1], [2, 2], [1, 2], [1, 1]]


@pytest.mark.parametrize(
    "geometry, parts, holes",
    [
        ({"type": "Polygon", "coordinates": [RING, HOLE]}, 1, 1),
        ({"type": "MultiPolygon", "coordinates": [[RING, HOLE], [[[5, 0], [6, 0], [6, 1], [5, 0]]]]}, 2, 1),
        (
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "Polygon", "coordinates": [RING, HOLE]},
            },
            1,
            1,
        ),
    ],
)
def test_geojson_holes_and_parts_are_meshed(tmp_path, geometry, parts, holes):
    # Refused before ("the convex core meshes polygons without holes"), though shapely
    # polygons with holes were meshed.
    f = tmp_path / "p.geojson"
    f.write_text(json.dumps(geometry))
    m = cadquad.mesh(f, size=0.5).validate()
    assert m.scheme == "pieces"
    assert len(m.points) - len(m.edges) + len(m.quads) == parts - holes
    with pytest.raises(errors.DomainError, match="convex core"):
        cadquad.mesh(f, scheme="quads")
    assert main(["mesh", str(f), "--size", "0.5", "-o", str(tmp_path / "p.obj"), "--no-picture", "-q"]) == 0
    assert len(cadquad.read(tmp_path / "p.obj").quads) == len(m.quads)


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
def test_cli_general_schemes_on_a_convex_model(tmp_path, scheme, capsys):
    # The CLI passed a checked convex Domain, which the general path did not take.
    out = tmp_path / "m.obj"
    assert main(["mesh", "six_sided", "--scheme", scheme, "-o", str(out), "--no-picture", "-q"]) == 0
    want = cadquad.mesh("six_sided", scheme=scheme)
    got = cadquad.read(out)
    assert len(got.quads) == len(want.quads)
    np.testing.assert_allclose(got.points[:, :2], want.points, rtol=0, atol=1e-12)


def test_cli_refuses_a_picture_that_is_not_a_picture(tmp_path, capsys):
    # --picture p.obj wrote a mesh where a picture was asked for.
    code = main(["mesh", "six_sided", "-o", str(tmp_path / "m.obj"), "--picture", str(tmp_path / "p.obj")])
    assert code == 2
    err = capsys.readouterr().err
    assert "a picture is a .png, .svg or .pdf file, not '.obj'" in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing written
