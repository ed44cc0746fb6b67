"""The steps after the pieces' smoothing: the band's worst raised, left-over triangles
re-paired (:mod:`cadquad.schemes.pieces.repair`), the clean-up and smoothing again, none
below the raised worst (``PiecesParams.repair``, ``cleanup``, ``resmooth``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from cadquad.domains.region import as_region
from cadquad.kernels import validity
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.pieces.params import DEFAULT
from cadquad.schemes.pieces.region import mesh_pieces
from cadquad.schemes.pieces.repair import repair_triangles
from cadquad.schemes.pieces.split import split_pieces
from cadquad.schemes.pieces.values import PlanarPieces

#: None of the steps after smoothing: the pieces as in session 28.
PLAIN = replace(DEFAULT, repair=False, cleanup=False, resmooth=None)
#: All three (off by default: docs/graded.md, "Where the mean is lost").
ON = replace(DEFAULT, repair=True, cleanup=True, resmooth="laplace")


def _strip(apex: float = 0.3) -> tuple[np.ndarray, np.ndarray, PlanarPieces, shapely.Polygon]:
    """A unit square between two triangles (on its left and right sides), split. The square's
    corners are 121-degree boundary corners (ideally in one quad, as the change leaves two of
    them; with 140-degree ones, ideally in two, the change is refused)."""
    pts = np.array([[0.0, 0], [1, 0], [1 + apex, 0.5], [1, 1], [0, 1], [-apex, 0.5]])
    pieces = PlanarPieces(
        pts,
        np.array([[1, 2, 3], [4, 5, 0]]),
        np.array([[0, 1, 3, 4]]),
        0,
    )
    segments = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0]])
    points, quads, _ = split_pieces(pieces, np.arange(6), segments, 6)
    a, b = pts[segments[:, 0]], pts[segments[:, 1]]
    points[6:12] = 0.5 * (a + b)
    return points, quads, pieces, shapely.Polygon(pts)


def test_a_triangle_pair_triangle_becomes_two_pairs():
    points, quads, pieces, outline = _strip()
    assert len(quads) == 10
    p, q, band, done = repair_triangles(points, quads, pieces, 12, 10.0, floor=-1.0)
    assert done == 1
    assert len(q) == 8 and np.array_equal(band, np.arange(8))
    assert not validity.problems(p, q, region=outline)
    # No node in three quads is left inside (the two triangles' centres are gone).
    valence = np.bincount(q.ravel(), minlength=len(p))
    assert (valence[12:] == 4).all()
    assert np.array_equal(p[:12], points[:12])  # the boundary where it was


def test_no_boundary_corner_left_with_fewer_quads_than_its_angle_asks():
    # 140-degree corners (ideally in two quads, as the split has them): the change would
    # leave two of them in one quad each, a 140-degree quad corner. Refused, whatever the floor.
    points, quads, pieces, _ = _strip(apex=0.6)
    p, q, _, done = repair_triangles(points, quads, pieces, 12, 10.0, floor=-1.0)
    assert done == 0 and p is points and q is quads
    valence = np.bincount(q.ravel(), minlength=len(p))
    assert (valence[[0, 1, 3, 4]] == 2).all()


def test_no_change_below_the_floor_nor_past_the_cap():
    points, quads, pieces, _ = _strip()
    p, q, _, done = repair_triangles(points, quads, pieces, 12, 10.0, floor=-1.0)
    worst = float(scaled_jacobian(p[q]).min())
    # A floor above what the change can reach, or a cap under its edges: nothing done.
    for floor, cap in ((worst + 0.01, 10.0), (-1.0, 0.3)):
        p2, q2, _, none = repair_triangles(points, quads, pieces, 12, cap, floor=floor)
        assert none == 0 and p2 is points and q2 is quads


def test_repair_makes_fewer_triangle_centres_on_a_plate():
    plate = shapely.box(0, 0, 10, 6).difference(shapely.Point(3, 3).buffer(1.0, quad_segs=16))
    plate = plate.difference(shapely.Point(7, 3).buffer(1.5, quad_segs=16))
    off = mesh_pieces(as_region(plate), size=0.4, params=PLAIN)
    on = mesh_pieces(as_region(plate), size=0.4, params=replace(PLAIN, repair=True))
    on.validate()
    assert len(on.quads) < len(off.quads)  # each change: ten quads become eight

    def threes(m):  # interior nodes in three quads
        boundary = np.zeros(len(m.points), dtype=bool)
        boundary[np.unique(m.boundary_edges)] = True
        return int(((np.bincount(m.quads.ravel()) == 3) & ~boundary).sum())

    assert threes(on) < threes(off)


def random_plate(seed: int) -> tuple[shapely.Polygon, float]:
    """A random plate with round and square holes and a random size."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(8, 30, 2)
    plate = shapely.box(0, 0, w, h)
    for _ in range(rng.integers(1, 6)):
        r = rng.uniform(0.5, 3)
        c = rng.uniform(0.15, 0.85, 2) * [w, h]
        hole = shapely.Point(*c).buffer(r, quad_segs=int(rng.integers(3, 16)))
        if rng.random() < 0.4:
            hole = shapely.affinity.rotate(shapely.box(*(c - r), *(c + r)), rng.uniform(0, 90))
        cut = plate.difference(hole)
        if cut.geom_type == "Polygon" and len(cut.interiors) == len(plate.interiors) + 1:
            if cut.exterior.equals(plate.exterior):
                plate = cut
    return plate, float(np.hypot(w, h) / rng.uniform(10, 40))


@pytest.mark.parametrize("seed", range(12))
def test_the_worst_quad_never_falls_and_the_mean_rises(seed):
    plate, size = random_plate(seed)
    off = mesh_pieces(as_region(plate), size=size, params=PLAIN)
    on = mesh_pieces(as_region(plate), size=size, params=ON)  # all three steps
    on.validate()
    sj_on, sj_off = (scaled_jacobian(m.points[m.quads]) for m in (on, off))
    # To rounding: the floor is taken in the face's unit coordinates.
    assert sj_on.min() >= sj_off.min() - 1e-12
    assert sj_on.mean() > sj_off.mean()
    longest = np.hypot(*(on.points[on.edges[:, 0]] - on.points[on.edges[:, 1]]).T).max()
    assert longest <= size * (1 + 1e-9)
