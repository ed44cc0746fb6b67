"""A row that ends part-way must not leave the pieces a triangle in disguise.

``benchmarks/layers_default.py``'s random region "plate 54" (seed 2025): a plate with
two slots, a rectangle and a hole, size 0.544. With ``layers=1`` the top-left slot's row
ended part-way one arc facet before the cap meets the straight side; the pieces inside
then made a quad of that facet's two ends, its midpoint and one node (a corner of 180
degrees: a triangle, scaled Jacobian 8e-16), which ``validate()`` passed because that
corner's cross product was positive by rounding only.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.errors import InvalidMeshError
from cadquad.kernels.geometry import corner_cross

# The region as layers_default.random_case(np.random.default_rng(2025), 54) makes it:
# the plate, its discs (x, y, r; polygons of 3 segments a quarter), its boxes.
PLATE = [
    (0.0, 0.0),
    (10.295283473564037, 0.0),
    (10.295283473564037, 8.297739392132943),
    (0.0, 8.297739392132943),
]
DISCS = [
    (1.1833129923777377, 7.107937971108563, 0.27019154055366845),
    (3.685789078091019, 7.107937971108563, 0.27019154055366845),
    (3.4608935498615434, 3.0608576460385697, 0.3235395090190662),
    (3.4608935498615434, 5.193780954901228, 0.3235395090190662),
    (7.619063477959673, 1.763646777449771, 0.7851471713365014),
]
BOXES = [
    (6.622523442034206, 3.796732467784254, 8.788700303184466, 6.432072073812629),
    (1.1833129923777377, 6.837746430554895, 3.685789078091019, 7.378129511662231),
    (3.137354040842477, 3.0608576460385697, 3.7844330588806097, 5.193780954901228),
]
SIZE = 0.544


def plate_54() -> shapely.Polygon:
    cut = [shapely.Point(x, y).buffer(r, quad_segs=3) for x, y, r in DISCS]
    return shapely.Polygon(PLATE).difference(shapely.union_all(cut + [shapely.box(*b) for b in BOXES]))


@pytest.mark.parametrize("layers", [1, 2, 3])
def test_no_triangle_in_disguise_at_a_rows_end(layers):
    m = cadquad.mesh(plate_54(), size=SIZE, layers=layers)
    m.validate()
    sj = cadquad.quality(m).scaled_jacobian
    assert sj.min() > 0.05, f"quad {int(np.argmin(sj))} has a scaled Jacobian of {sj.min():.3g}"
    # The rows are still there where they fit (not dropped to hide the bad quad).
    assert any("layers-cut" in f.why for f in m.info.fallbacks)


def test_validate_rejects_a_collinear_corner():
    # A triangle with a node a last bit inside one side's midpoint: every corner's cross
    # product positive by rounding only, so the sign check alone passed it.
    p = np.array([[0.0, 0.0], [0.1, np.nextafter(0.1, 0.0)], [0.2, 0.2], [0.0, 1.0]])
    m = cadquad.QuadMesh(p, np.array([[0, 1, 2, 3]]))
    assert (corner_cross(p - p[0]) > 0).all()
    with pytest.raises(InvalidMeshError, match=r"quad 0, corner 1 .*sine 8\.67e-17"):
        m.validate()


def test_validate_keeps_a_sliver_above_the_threshold():
    # A thin but proper quad (its corner sine 1e-4, well above the threshold) passes.
    p = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1e-4], [0.0, 1.0]])
    cadquad.QuadMesh(p, np.array([[0, 1, 2, 3]])).validate()
