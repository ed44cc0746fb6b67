"""Boundary-aligned layers in the pieces mesher (``PiecesParams.rows``).

Checked on every layered mesh: it validates; no edge is longer than the size (a graded
size: ``EDGE_SLACK`` times the size at its midpoint); rows cut short are recorded in
``info.fallbacks``. With rows, every boundary node off the corners is in exactly two
quads (without, the pieces put some in one or three).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from cadquad.domains.region import as_region
from cadquad.domains.sizing import EDGE_SLACK, Refine, size_field
from cadquad.schemes.pieces.params import DEFAULT
from cadquad.schemes.pieces.region import LAYERS_RULE, edge_size_ratio, longest_edge, mesh_pieces

PLATE = shapely.box(0, 0, 10, 6).difference(shapely.Point(3, 3).buffer(1.0, quad_segs=8))


def mesh_rows(region, size, rows):
    return mesh_pieces(as_region(region), size=size, params=replace(DEFAULT, rows=rows))


def boundary_valence(m):
    """Quads at each boundary node, and whether the node is a corner of the outer loop
    (the holes' polygon vertices are a smooth boundary here)."""
    nodes = np.unique(m.boundary_edges)
    per_node = np.bincount(m.quads.ravel(), minlength=len(m.points))
    corners = shapely.get_coordinates(m.region.exterior)
    d = np.hypot(*(m.points[nodes][:, None, :] - corners[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    return per_node[nodes], d < 1e-9


def layer_notes(m):
    return [f.why for f in m.info.fallbacks if LAYERS_RULE in f.why]


def test_rows_put_every_smooth_boundary_node_in_two_quads():
    for rows in (1, 2, 3):
        m = mesh_rows(PLATE, 0.4, rows)
        m.validate()
        assert not layer_notes(m), layer_notes(m)
        valence, corner = boundary_valence(m)
        assert (valence[~corner] == 2).all(), np.unique(valence[~corner], return_counts=True)
        assert (valence[corner] == 1).all()  # the rectangle's four corners: one corner quad
        assert longest_edge(m) <= 0.4 * (1 + 1e-9)


def test_without_rows_the_pieces_leave_irregular_boundary_nodes():
    # The property above is the rows' doing: the pieces alone do not have it.
    valence, corner = boundary_valence(mesh_rows(PLATE, 0.4, 0))
    assert (valence[~corner] != 2).any()


def test_thin_wall_cuts_the_rows_and_says_so():
    # Two holes 0.3 apart at size 0.4: the rings between them would meet.
    region = shapely.box(0, 0, 8, 4).difference(
        shapely.MultiPolygon([shapely.Point(2.5, 2, 0).buffer(1.0), shapely.Point(4.8, 2).buffer(1.0)])
    )
    m = mesh_rows(region, 0.4, 3)
    m.validate()
    notes = layer_notes(m)
    assert notes and all("rows" in n for n in notes), notes
    assert any("hole" in n for n in notes)


def test_reentrant_corner_gets_a_fan():
    ell = shapely.Polygon([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)])
    m = mesh_rows(ell, 0.3, 2)
    m.validate()
    assert not layer_notes(m), layer_notes(m)
    at = int(np.argmin(np.hypot(*(m.points - [2.0, 2.0]).T)))
    # The re-entrant corner node is in three quads (the fan's one between its sides' rows).
    assert int((m.quads == at).any(axis=1).sum()) == 3
    # Its neighbours along the sides are in two, as every other node off the corners (no
    # ring growth beside the fan: the fan's placeholder node once made them grow).
    valence, corner = boundary_valence(m)
    nodes = np.unique(m.boundary_edges)
    off = ~corner
    assert (valence[off] == 2).all(), m.points[nodes[off][valence[off] != 2]].tolist()


@st.composite
def regions(draw):
    w, hgt = draw(st.floats(3.0, 8.0)), draw(st.floats(2.0, 6.0))
    outer = shapely.box(0, 0, w, hgt)
    kind = draw(st.sampled_from(["holes", "slot", "disc", "notch"]))
    if kind == "holes":
        holes = []
        for _ in range(draw(st.integers(1, 3))):
            r = draw(st.floats(0.15, 0.3 * min(w, hgt)))
            x, y = draw(st.floats(r + 0.05, w - r - 0.05)), draw(st.floats(r + 0.05, hgt - r - 0.05))
            holes.append(shapely.Point(x, y).buffer(r, quad_segs=draw(st.integers(2, 12))))
        region = outer.difference(shapely.union_all(holes))
    elif kind == "slot":
        t = draw(st.floats(0.05, 0.6))
        region = outer.difference(shapely.box(0.3 * w, 0.5 * hgt - 0.5 * t, w + 1, 0.5 * hgt + 0.5 * t))
    elif kind == "disc":
        region = shapely.Point(0, 0).buffer(0.5 * w, quad_segs=draw(st.integers(3, 16)))
    else:
        region = outer.difference(shapely.box(0.5 * w, 0.5 * hgt, w + 1, hgt + 1))
    if isinstance(region, shapely.MultiPolygon):
        region = max(region.geoms, key=lambda g: g.area)
    h = draw(st.floats(0.15, 0.8))
    graded = draw(st.booleans())
    size = (
        [h, Refine(near=[(draw(st.floats(0, w)), draw(st.floats(0, hgt)))], size=0.4 * h, growth=1.3)]
        if graded
        else h
    )
    return region, size, draw(st.integers(1, 4))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(regions())
def test_random_layered_regions(case):
    region, size, rows = case
    m = mesh_rows(region, size, rows)
    m.validate()
    if isinstance(size, list):
        field = size_field(size, region.bounds)
        assert edge_size_ratio(m.points, m.edges, field).max() <= EDGE_SLACK
    else:
        assert longest_edge(m) <= size * (1 + 1e-9)
    assert abs(m.area - region.area) <= 1e-9 * region.area
    for why in layer_notes(m):
        assert "rows" in why


def test_mesh_keyword_layers():
    import pytest

    import cadquad
    from cadquad.errors import ParameterError

    m = cadquad.mesh(PLATE, size=0.4, layers=2)
    assert np.array_equal(m.quads, mesh_rows(PLATE, 0.4, 2).quads)
    assert not np.array_equal(cadquad.mesh(PLATE, size=0.4).quads.shape, m.quads.shape)
    # Rows cut short reach the mesh's provenance through cadquad.mesh too.
    slot = shapely.box(0, 0, 6, 3).difference(shapely.box(2, 1.4, 7, 1.6))
    cut = cadquad.mesh(slot, size=0.4, layers=3)
    cut.validate()
    assert layer_notes(cut)
    for bad in (-1, 1.5, "2", True, 65):
        with pytest.raises(ParameterError, match="layers must be"):
            cadquad.mesh(PLATE, size=0.4, layers=bad)


def test_a_convex_polygon_with_layers_is_meshed_by_pieces_with_rows():
    # Before, the default mapped scheme took it and made no rows, silently.
    import pytest

    import cadquad
    from cadquad.errors import ParameterError

    square = [(0, 0), (4, 0), (4, 3), (0, 3)]
    m = cadquad.mesh(square, size=0.5, layers=2).validate()
    assert m.scheme == "pieces" and m.info.asked is None
    valence, corner = boundary_valence(m)
    assert (valence[~corner] == 2).all() and (valence[corner] == 1).all()
    for scheme in ("mapped", "quads", "fan"):
        with pytest.raises(ParameterError, match="takes no rows"):
            cadquad.mesh(square, size=0.5, layers=2, scheme=scheme)


def _square_at_outline(m, region):
    """The share of the outer loop's boundary edges whose quad has both its angles there
    within 90 +- 20 degrees."""
    q = m.quads
    a, b = q, np.roll(q, -1, axis=1)
    outer = shapely.LinearRing(shapely.get_coordinates(region.exterior))
    on = shapely.distance(shapely.points(m.points), outer) < 1e-9
    mid = shapely.points((0.5 * (m.points[a] + m.points[b])).reshape(-1, 2))
    side = on[a] & on[b] & (shapely.distance(mid, outer).reshape(a.shape) < 1e-9)
    xy = m.points[q]
    vp, vn = np.roll(xy, 1, axis=1) - xy, np.roll(xy, -1, axis=1) - xy
    cos = (vp * vn).sum(axis=2) / (np.hypot(*vp.transpose(2, 0, 1)) * np.hypot(*vn.transpose(2, 0, 1)))
    ang = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    ok = (np.abs(ang - 90) <= 20) & (np.abs(np.roll(ang, -1, axis=1) - 90) <= 20)
    return float(ok[side].mean())


def test_a_hole_near_the_outline_keeps_the_rows_part_way():
    # Seeded plates with a hole 0.2-0.9 sizes from the bottom side: the first row of the
    # outer loop (and of the hole) would come too close there. Before row closure the row
    # stopped for the whole loop (no rows at all on these); now it ends on each side of
    # the hole and runs along the rest, and the mesh still keeps every invariant.
    import re

    rng = np.random.default_rng(7)
    kept = better = 0
    for _case in range(12):
        w, hgt = rng.uniform(5, 9), rng.uniform(3, 6)
        h, r = rng.uniform(0.25, 0.5), rng.uniform(0.5, 1.2)
        d = rng.uniform(0.2, 0.9) * h
        x = rng.uniform(r + 1, w - r - 1)
        region = shapely.box(0, 0, w, hgt).difference(shapely.Point(x, r + d).buffer(r, quad_segs=8))
        # (Without the regrade of layer_regrade_below: it meshes the pieces in the gaps
        # again, graded to the outline's segments, which raised the worst quad on 6 of
        # these 12 and made the outline's quads square on 6 of them, not 8: this test is
        # about the rows that end part-way.)
        no_regrade = replace(DEFAULT, rows=2, layer_regrade_below=0.0)
        m = mesh_pieces(as_region(region), size=h, params=no_regrade)
        m.validate()
        assert longest_edge(m) <= h * (1 + 1e-9)
        assert abs(m.area - region.area) <= 1e-9 * region.area
        notes = " ".join(layer_notes(m))
        along = re.findall(r"the outer loop: 0 of 2 rows, row 1 along (\d+) % of the loop", notes)
        if not along:
            continue
        kept += 1
        share = int(along[0]) / 100
        assert 0.5 < share < 1.0, notes
        # The row is there: along the share it runs, the quads at the outline are square
        # (all but the leaned ends), on most plates more of them than the pieces alone make
        # (8 of the 12 since the pieces put a right-angled corner in one quad: their
        # corner quads at the outline are square too).
        square = _square_at_outline(m, region)
        assert square >= share - 0.05, (square, share)
        better += square > _square_at_outline(mesh_rows(region, h, 0), region)
    assert kept >= 9, kept
    assert better > kept / 2, (better, kept)


def test_the_regrade_inside_the_rows_never_lowers_the_worst_quad():
    # Seeded plates with 1-3 holes whose 64-gons' facets are a fifth to a third of the
    # size: the pieces inside one row meet rings much finer than the size. Where the worst
    # quad is under layer_regrade_below, the region inside is meshed again graded to the
    # rings' segments and kept only where its worst is higher: never lower than without,
    # higher on some, and every mesh valid.
    from cadquad.kernels.geometry import scaled_jacobian

    rng = np.random.default_rng(14)
    raised = 0
    for _case in range(6):
        w, hgt, h = rng.uniform(8, 12), rng.uniform(6, 8), rng.uniform(0.35, 0.45)
        holes = []
        for _ in range(int(rng.integers(1, 4))):  # rejection sampling of the holes
            r = rng.uniform(0.7, 1.3)
            disc = shapely.Point(rng.uniform(r + 1, w - r - 1), rng.uniform(r + 1, hgt - r - 1)).buffer(r, 16)
            if all(disc.distance(o) > 1.0 for o in holes):
                holes.append(disc)
        region = shapely.box(0, 0, w, hgt).difference(shapely.union_all(holes))
        worst = {}
        for below in (0.0, 0.5):  # without the regrade, and as by default
            m = mesh_pieces(
                as_region(region), size=h, params=replace(DEFAULT, rows=1, layer_regrade_below=below)
            )
            m.validate()
            assert longest_edge(m) <= h * (1 + 1e-9)
            worst[below] = float(scaled_jacobian(m.points[m.quads]).min())
        assert worst[0.5] >= worst[0.0], worst
        raised += worst[0.5] > worst[0.0]
    assert raised >= 1, raised
