"""Convex boundary corners of the pieces mesher end in one quad (issue 14).

Every piece splits at its centre and edge midpoints, so a corner gets one quad per piece
at it: a right-angled corner in two triangles merged apart got two quads of about 45
degrees there (scaled Jacobian about 0.7), where a solver reads the peak stress. The two
triangles at such a corner now merge first (``merge_pairs``).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.pieces.merge import corner_nodes, merge_pairs
from cadquad.schemes.pieces.values import PlanarPieces

R, W = 1.0, 10.0


def _plate(h: float, k: float) -> tuple[shapely.Polygon, list]:
    """The quarter plate with a hole of ``benchmarks/kt_plate.py``, refined near the arc."""
    n = max(4, int(np.ceil((0.5 * np.pi * R) / (2.0 * h / k))))
    t = np.linspace(0.0, 0.5 * np.pi, n + 1)
    arc = list(zip(R * np.cos(t), R * np.sin(t), strict=True))
    near = cadquad.Refine(near=shapely.LineString(arc), size=h / k, growth=1.2)
    return shapely.Polygon([*arc, (0.0, W), (W, W), (W, 0.0)][::-1]), [h, near]


def _quads_at(m: cadquad.QuadMesh, xy: tuple[float, float]) -> np.ndarray:
    node = np.argmin(np.hypot(*(m.points - np.asarray(xy)).T))
    assert np.hypot(*(m.points[node] - xy)) < 1e-9  # the corner is a node of the mesh
    return np.flatnonzero((m.quads == node).any(axis=1))


# Every case here had a right-angled corner in two quads before the fix (checked).
@pytest.mark.parametrize("h", [0.5, 0.7, 0.8, 1.0])
def test_quarter_plate_corners_in_one_quad(h: float) -> None:
    polygon, size = _plate(h, 8.0)
    m = cadquad.mesh(polygon, size=size).validate()
    for corner in [(0.0, R), (R, 0.0), (0.0, W), (W, W), (W, 0.0)]:
        at = _quads_at(m, corner)
        assert len(at) == 1, f"corner {corner} is in {len(at)} quads"
    # The hole's top, where Kt is read: one quad with the corner's whole right angle.
    (q,) = _quads_at(m, (0.0, R))
    xy = m.points[m.quads[q]]
    j = int(np.argmin(np.hypot(*(xy - (0.0, R)).T)))
    u, v = xy[(j + 1) % 4] - xy[j], xy[j - 1] - xy[j]
    angle = np.degrees(np.arctan2(u[0] * v[1] - u[1] * v[0], u @ v))
    assert 60.0 < angle < 120.0, angle


@pytest.mark.parametrize("h", [0.45, 0.55, 1.0])
def test_quarter_plate_constant_size_corners(h: float) -> None:
    n = max(4, int(np.ceil((0.5 * np.pi * R) / (2.0 * h))))
    t = np.linspace(0.0, 0.5 * np.pi, n + 1)
    polygon = shapely.Polygon(
        [*zip(R * np.cos(t), R * np.sin(t), strict=True), (0.0, W), (W, W), (W, 0.0)][::-1]
    )
    m = cadquad.mesh(polygon, size=h).validate()
    for corner in [(0.0, R), (R, 0.0), (0.0, W), (W, W), (W, 0.0)]:
        assert len(_quads_at(m, corner)) == 1, corner


def _fan() -> PlanarPieces:
    """A right-angled corner 0 in two triangles (0, 1, 3) and (0, 3, 2), and a triangle
    (1, 4, 3) beside the first (and (1, 5, 4), so that node 1 is no corner): the pair (0, 1, 4, 3) is the better quad (scaled Jacobian
    0.71 against 0.58), but would split the corner's angle in two."""
    pts = np.array([[0.0, 0], [1, 0], [0, 1], [0.66, 0.66], [1.0, 0.55], [2.0, 0.0]])
    tri = np.array([[0, 1, 3], [0, 3, 2], [1, 4, 3], [1, 5, 4]])
    return PlanarPieces(pts, tri, np.zeros((0, 4), dtype=np.int64))


def test_corner_nodes() -> None:
    p = _fan()
    # Node 0: 90 degrees in two triangles; nodes 2 and 5 are corners in one piece, node 1
    # is in three, node 3 is inside, node 4 is on the boundary at more than 130 degrees.
    assert corner_nodes(p, 130.0, count=2).tolist() == [True, False, False, False, False, False]
    assert corner_nodes(p, 130.0, count=1).tolist() == [False, False, True, False, False, True]
    assert not corner_nodes(p, 80.0, count=2).any()  # 90 is over 80


def test_corner_pair_merges_first() -> None:
    p = _fan()
    sj = scaled_jacobian(p.points[[[0, 1, 3, 2], [0, 1, 4, 3]]])
    assert 0.5 <= sj[0] < sj[1] - 0.1  # best-first alone would take the other pair
    merged = merge_pairs(p)
    in_corner = (merged.quads == 0).any(axis=1).sum() + (merged.triangles == 0).any(axis=1).sum()
    assert in_corner == 1
    assert sorted(merged.quads[(merged.quads == 0).any(axis=1)][0].tolist()) == [0, 1, 2, 3]
