"""Faces of four straight sides with matched opposite sides get their grid directly.

:func:`cadquad.schemes.pieces.grid.grid_face` replaces the pieces mesher on such faces
(most faces of machined parts, fins and leads): the grid must keep every invariant, put
the boundary nodes exactly where they were given, and be recorded in
``m.cad.face_schemes``; any other face must be refused (``None``) and meshed by pieces.
"""

import math

import numpy as np
import pytest

import cadquad
from cadquad.kernels.geometry import corner_cross, quad_areas, scaled_jacobian, signed_area
from cadquad.schemes.pieces.grid import MIN_CORNER_SINE, grid_face

bd = pytest.importorskip("build123d")


def loop(corners, counts):
    """A counter-clockwise loop through ``corners``, side k divided into ``counts[k]``
    coarse segments: its coarse nodes and segment midpoints."""
    corners = np.asarray(corners, dtype=float)
    pts = []
    for k, c in enumerate(counts):
        a, b = corners[k], corners[(k + 1) % len(corners)]
        t = np.arange(c)[:, None] / c
        pts.append(a + t * (b - a))
    coarse = np.concatenate(pts)
    return coarse, 0.5 * (coarse + np.roll(coarse, -1, axis=0))


def check_grid(fm, coarse, mids, area):
    m = len(coarse)
    assert fm.n_boundary == 2 * m
    np.testing.assert_array_equal(fm.points[:m], coarse)  # exactly as given
    np.testing.assert_array_equal(fm.points[m : 2 * m], mids)
    xy = fm.points[fm.quads]
    assert (corner_cross(xy - xy[:, :1]) > 0).all()  # strictly convex, counter-clockwise
    assert math.isclose(float(quad_areas(fm.points, fm.quads).sum()), area, rel_tol=1e-12)
    assert len(np.unique(fm.quads)) == len(fm.points)  # no unused node
    # Conforming: every side in two quads, but the boundary's 2m sides in one.
    side = np.sort(fm.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    _, count = np.unique(side, axis=0, return_counts=True)
    assert set(count.tolist()) <= {1, 2} and int((count == 1).sum()) == 2 * m
    assert not len(fm.band)  # nothing for smoothing to move


def test_rectangle_is_its_grid():
    coarse, mids = loop([(0, 0), (6, 0), (6, 2), (0, 2)], [3, 1, 3, 1])
    fm = grid_face(coarse, mids)
    check_grid(fm, coarse, mids, 12.0)
    assert len(fm.quads) == 6 * 2
    np.testing.assert_allclose(scaled_jacobian(fm.points[fm.quads]), 1.0, rtol=0, atol=1e-12)


def test_loop_starting_mid_side_and_collinear_vertices():
    # The loop starts in the middle of the bottom side, and the top side runs over a
    # vertex where two collinear edges meet (a node, not a corner).
    coarse, mids = loop([(3, 0), (6, 0), (6, 2), (3, 2), (0, 2), (0, 0)], [2, 1, 2, 2, 1, 2])
    fm = grid_face(coarse, mids)
    check_grid(fm, coarse, mids, 12.0)
    assert len(fm.quads) == 8 * 2


def test_trapezoid_with_aligned_sides():
    coarse, mids = loop([(0, 0), (4, 0), (3.5, 2), (0.5, 2)], [2, 1, 2, 1])
    fm = grid_face(coarse, mids)
    check_grid(fm, coarse, mids, signed_area([(0, 0), (4, 0), (3.5, 2), (0.5, 2)]))


@pytest.mark.parametrize(
    "corners, counts, why",
    [
        ([(0, 0), (4, 0), (4, 2), (0, 2)], [2, 1, 3, 1], "opposite sides with different counts"),
        ([(0, 0), (3, 0), (4, 0), (4, 2), (0, 2)], [2, 1, 1, 3, 1], "matched counts, unmatched spacing"),
        ([(0, 0), (4, 0), (2, 3)], [2, 2, 2], "a triangle"),
        ([(0, 0), (4, 0), (4, 2), (2, 1), (0, 2)], [2, 1, 1, 1, 1], "a reflex corner"),
        ([(0, 0), (4, 0), (6, 2), (2, 2)], [2, 1, 2, 1], "corners of 45 degrees"),
    ],
)
def test_not_a_grid_face(corners, counts, why):
    assert grid_face(*loop(corners, counts)) is None, why


def test_skew_limit():
    # A parallelogram just inside and just outside the 30-degree limit.
    for angle, ok in ((61.0, True), (59.0, False)):
        dx = 2 * math.cos(math.radians(angle))
        dy = 2 * math.sin(math.radians(angle))
        corners = [(0, 0), (4, 0), (4 + dx, dy), (dx, dy)]
        got = grid_face(*loop(corners, [2, 1, 2, 1]))
        assert (got is not None) == ok, angle
        if ok:
            assert scaled_jacobian(got.points[got.quads]).min() >= MIN_CORNER_SINE - 1e-9


@pytest.mark.parametrize("dims, size", [((7, 2.5, 0.6), 0.7), ((10, 3, 1), 1.3), ((10, 3, 1), 0.45)])
def test_box_faces_are_grids_and_recorded(dims, size):
    m = cadquad.mesh(bd.Box(*dims), size=size)
    m.validate()
    assert m.cad.face_schemes == ("grid",) * 6
    assert m.is_watertight
    # Every quad a perfect rectangle: the pieces mesher left some at scaled Jacobians of
    # 0.47, 0.73 and 0.72 on these boxes.
    np.testing.assert_allclose(cadquad.quality(m).scaled_jacobian, 1.0, rtol=0, atol=1e-9)


def test_faces_with_holes_or_curves_stay_pieces():
    part = bd.Box(10, 6, 2) - bd.Cylinder(1.5, 2)
    m = cadquad.mesh(part, size=0.8)
    m.validate()
    by_face = dict(zip(m.cad.faces, m.cad.face_schemes, strict=True))
    flat_with_hole = [f for f in m.cad.faces if len(m.cell_sets[f]) and by_face[f] == "pieces"]
    assert len(flat_with_hole) == 2  # top and bottom hold the hole: too skewed an O-grid (docs/mapped.md)
    assert (
        all("not an O-grid: its patches' worst quad" in u for u in m.cad.unmapped)
        and len(m.cad.unmapped) == 2
    )
    assert sum(s == "grid" for s in m.cad.face_schemes) == 4
    tri = cadquad.mesh(bd.Box(10, 3, 1), size=0.7, scheme="triangles")
    assert tri.cad.face_schemes == ("triangles",) * 6  # the scheme asked for: no grid
