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


# Two more regions of that benchmark's seeds that had a triangle in disguise.
# layers_default.random_case(np.random.default_rng(6), 11): a star polygon with a hole;
# the outer loop's part-way row left a polygon corner in its gap, a midpoint of the
# pieces there, and the pieces gave the midpoint beside it one quad (SJ 2e-15).
STAR = [
    (3.803236398900518, 3.369819565978568),
    (1.1283214209772077, 5.464797404710213),
    (-1.6054029885314387, 6.806021807207245),
    (-2.6346100133388584, -2.2911606720268183),
    (-1.740369286991899, -2.6042035859678467),
    (1.3727149250032469, -3.138173318573291),
    (2.5790744314719407, -2.43420533232194),
    (4.622370062312339, -2.104496342174406),
    (4.254587030778961, -1.7142760898843818),
]
STAR_HOLE = (0.6917110077644907, 1.2110702472626647, 0.5236501253289709)
# ... and (seed 46, region 3) a plate with one slot, size 0.649: bad with layers=2.
SLOT_PLATE = shapely.box(0.0, 0.0, 10.255046760529396, 4.897380234237401).difference(
    shapely.union_all(
        [
            shapely.Point(x, 2.341976546433926).buffer(0.38505863894246656, quad_segs=3)
            for x in (3.980014943296678, 6.479146926147947)
        ]
        + [shapely.box(3.980014943296678, 1.9569179074914593, 6.479146926147947, 2.7270351853763923)]
    )
)


@pytest.mark.parametrize(
    ("region", "size", "layers"),
    [
        (
            shapely.Polygon(STAR).difference(shapely.Point(*STAR_HOLE[:2]).buffer(STAR_HOLE[2], quad_segs=3)),
            0.625,
            1,
        ),
        (SLOT_PLATE, 0.649, 2),
    ],
)
def test_no_triangle_in_disguise_in_a_gap_or_deeper(region, size, layers):
    m = cadquad.mesh(region, size=size, layers=layers)
    sj = cadquad.quality(m).scaled_jacobian
    assert sj.min() > 0.05, f"quad {int(np.argmin(sj))} has a scaled Jacobian of {sj.min():.3g}"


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


# A convex 14-gon from tests/test_paper_properties.py's strategy (one of 3 in 1500 random
# draws): its smoothed mapped mesh had a quad with a collinear corner (SJ 5e-17) that the
# sign check passed, and mesh() returned it. The mapped grid's own validity test now takes
# quads as validate() does, so that layout is no candidate (the pieces mesh it, too-fine);
# the last safety net after smoothing applies the same test.
FOURTEEN = [
    [0.001533121793627741, -0.001546038505718942],
    [0.0008225583115972897, -0.0016841313160431363],
    [0.00026190430942521926, -0.001374696043826357],
    [0.00010139391240327898, -0.0011387563097370954],
    [3.414217603287808e-05, -0.000959072699992678],
    [6.478916388774278e-05, -0.0003459086388822613],
    [0.00039208776701104165, 9.400422982650328e-05],
    [0.0008468044393839274, 0.0002881958916163978],
    [0.0010708862800437122, 0.00029748440353800237],
    [0.0016198787838245013, 8.469758083242318e-05],
    [0.0019009601543008023, -0.0002660981673670014],
    [0.0019846708051710635, -0.0005255769354592973],
    [0.0018543019403475156, -0.001219777062516681],
    [0.0017516758451802824, -0.0013595327313882977],
]


def test_mesh_never_returns_a_collinear_corner_from_the_mapped_scheme():
    poly = np.array(FOURTEEN)
    scale = float(np.hypot(*(poly.max(0) - poly.min(0))))
    m = cadquad.mesh(poly, size=0.16756058813856867 * scale / 4)
    m.validate()
    assert cadquad.quality(m).scaled_jacobian.min() > 0.05
