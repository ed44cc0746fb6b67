"""Element quality: hand-worked quads, invariances, a loop oracle, Gmsh, the table, the CLI, the picture."""

import argparse
import json
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import cadquad
from cadquad.cli import quality as _cli_quality
from cadquad.errors import CadquadError, FormatError, InvalidMeshError, ParameterError
from cadquad.quality import (
    ACCEPTABLE,
    IDEAL,
    METRICS,
    MetricSummary,
    QuadQuality,
    format_summary,
    quality,
    summary,
)

S3 = math.sqrt(3.0)


def one(corners):
    """The metrics of one quad as plain floats."""
    q = quality(np.asarray(corners, dtype=float))
    return {name: float(q[name][0]) for name in METRICS}


def check(got, expected, *, rel=1e-12, abs_=1e-12, angle_abs=1e-10):
    for name, want in expected.items():
        tol = angle_abs if name.endswith("angle") else abs_
        assert got[name] == pytest.approx(want, rel=rel, abs=tol), (name, got[name], want)


# --- hand-worked quads ------------------------------------------------------------------------------


def test_unit_square_is_ideal():
    # Every corner: |L| = 1, alpha = 1, theta = 90; X1 = (2, 0), X2 = (0, 2), X12 = 0;
    # diagonals sqrt(2): stretch = sqrt(2) * 1 / sqrt(2) = 1.
    got = one([(0, 0), (1, 0), (1, 1), (0, 1)])
    assert got == IDEAL  # exact, not approximately


def test_rhombus_60_120():
    # P = (0,0), (1,0), (1.5, s), (0.5, s) with s = sqrt(3)/2: all sides 1, corners 60/120/60/120.
    # alpha_k = 1 * 1 * sin(theta_k) = sqrt(3)/2 at every corner (sin 60 = sin 120):
    #   scaled Jacobian = sqrt(3)/2; shape = 2 (sqrt(3)/2) / (1 + 1) = sqrt(3)/2.
    # X1 = P1 + P2 - P0 - P3 = (2, 0), X2 = P2 + P3 - P0 - P1 = (1, sqrt 3): |X1| = |X2| = 2:
    #   aspect ratio 1; skew = |X1.X2| / 4 = 2/4 = 0.5 (= cos 60).
    # X12 = P0 + P2 - P1 - P3 = (0, 0): taper 0.
    # Diagonals: |P2 - P0| = sqrt(2.25 + 0.75) = sqrt 3, |P3 - P1| = 1: stretch = sqrt 2 * 1 / sqrt 3.
    # eta = 1 - |90 - 60| / 90 = 2/3.
    got = one([(0, 0), (1, 0), (1.5, S3 / 2), (0.5, S3 / 2)])
    check(
        got,
        {
            "scaled_jacobian": S3 / 2,
            "shape": S3 / 2,
            "aspect_ratio": 1.0,
            "skew": 0.5,
            "taper": 0.0,
            "stretch": math.sqrt(2 / 3),
            "min_angle": 60.0,
            "max_angle": 120.0,
            "eta": 2 / 3,
        },
    )


def test_kite():
    # P = (0,0), (1,-1), (3,0), (1,1); L0 = (1,-1), L1 = (2,1), L2 = (-2,1), L3 = (-1,-1);
    # |L| = sqrt2, sqrt5, sqrt5, sqrt2.
    # alpha_0 = L3 x L0 = 1 + 1 = 2, alpha_1 = L0 x L1 = 1 + 2 = 3, alpha_2 = L1 x L2 = 2 + 2 = 4,
    # alpha_3 = L2 x L3 = 2 + 1 = 3 (sum 12 = 4 * area 3).
    # scaled: 2/2 = 1, 3/sqrt10, 4/5, 3/sqrt10 -> min 0.8.
    # shape: 2*2/(2+2) = 1, 2*3/(2+5) = 6/7, 2*4/(5+5) = 0.8, 6/7 -> min 0.8.
    # Angles: theta_0 = 90; cos theta_2 = -(L1.L2)/5 = 3/5 -> 53.130 deg; cos theta_1 = -(L0.L1)/sqrt10
    # = -1/sqrt10 -> 108.435 deg (= theta_3); eta = 1 - (90 - 53.130)/90.
    # X1 = (3,-2), X2 = (3,2): aspect 1, skew |9 - 4| / 13 = 5/13; X12 = (1, 0): taper 1/sqrt13.
    # Diagonals 3 and 2, shortest edge sqrt2: stretch = sqrt2 sqrt2 / 3 = 2/3.
    theta2 = math.degrees(math.acos(0.6))
    got = one([(0, 0), (1, -1), (3, 0), (1, 1)])
    check(
        got,
        {
            "scaled_jacobian": 0.8,
            "shape": 0.8,
            "aspect_ratio": 1.0,
            "skew": 5 / 13,
            "taper": 1 / math.sqrt(13),
            "stretch": 2 / 3,
            "min_angle": theta2,
            "max_angle": math.degrees(math.acos(-1 / math.sqrt(10))),
            "eta": 1 - (90 - theta2) / 90,
        },
    )
    assert theta2 == pytest.approx(53.130102354)


def test_trapezoid_taper():
    # P = (0,0), (4,0), (3,2), (1,2); L0 = (4,0), L1 = (-1,2), L2 = (-2,0), L3 = (-1,-2).
    # X1 = P1 + P2 - P0 - P3 = (6, 0), X2 = P2 + P3 - P0 - P1 = (0, 4), X12 = P0 + P2 - P1 - P3 = (-2, 0):
    #   taper = 2 / min(6, 4) = 0.5; aspect ratio 6/4 = 1.5; skew 0.
    # alpha = 8, 8, 4, 4 (sum 24 = 4 * area 6); scaled: 8/(sqrt5 * 4) = 2/sqrt5 at P0, P1 and
    # 4/(sqrt5 * 2) = 2/sqrt5 at P2, P3; shape: 2*8/(16+5) = 16/21 at P0, P1, 2*4/(5+4) = 8/9 at P2, P3.
    # Bottom corners: cos = (4,0).(1,2)/(4 sqrt5) = 1/sqrt5 -> 63.435 deg; top corners 116.565 deg.
    # Diagonals both sqrt13, shortest edge 2: stretch = 2 sqrt2 / sqrt13.
    bottom = math.degrees(math.atan2(2, 1))
    got = one([(0, 0), (4, 0), (3, 2), (1, 2)])
    check(
        got,
        {
            "scaled_jacobian": 2 / math.sqrt(5),
            "shape": 16 / 21,
            "aspect_ratio": 1.5,
            "skew": 0.0,
            "taper": 0.5,
            "stretch": 2 * math.sqrt(2) / math.sqrt(13),
            "min_angle": bottom,
            "max_angle": 180 - bottom,
            "eta": 1 - (90 - bottom) / 90,
        },
    )


def test_rectangle_2_by_1():
    # X1 = (4, 0), X2 = (0, 2): aspect ratio (CUBIT's max edge ratio at the centre) = 2.
    # Right angles: scaled Jacobian 1, skew 0, taper 0, eta 1; shape = 2*2/(4+1) = 0.8.
    # Shortest edge 1, diagonals sqrt5: stretch = sqrt2 / sqrt5.
    got = one([(0, 0), (2, 0), (2, 1), (0, 1)])
    check(
        got,
        {
            "scaled_jacobian": 1.0,
            "shape": 0.8,
            "aspect_ratio": 2.0,
            "skew": 0.0,
            "taper": 0.0,
            "stretch": math.sqrt(2 / 5),
            "min_angle": 90.0,
            "max_angle": 90.0,
            "eta": 1.0,
        },
    )


def test_near_degenerate_corner():
    # P1 = (1, -e) almost on the segment P0 P2: L0 = (1,-e), L1 = (1,e), alpha_1 = e + e = 2e,
    # |L0||L1| = 1 + e^2, so the scaled Jacobian is 2e / (1 + e^2); the corner angle there is
    # 180 - 2 atan(e) degrees, and eta = 1 - (90 - 2 atan e) / 90 = 2 atan(e) / 90 (degrees).
    # The other corners: alpha_0 = 1 + e over sqrt2 sqrt(1+e^2), alpha_2 the same, alpha_3 = 2 / 2 = 1.
    e = 1e-6
    got = one([(0, 0), (1, -e), (2, 0), (1, 1)])
    flat = 2 * math.degrees(math.atan(e))
    check(
        got,
        {"scaled_jacobian": 2 * e / (1 + e * e), "max_angle": 180 - flat, "eta": flat / 90},
        rel=1e-9,
        abs_=1e-15,
    )
    assert got["scaled_jacobian"] < ACCEPTABLE["scaled_jacobian"][0]


def test_clockwise_square_is_inverted():
    # Listed clockwise: every corner area is -1, so the scaled Jacobian is -1; shape is clipped at 0
    # as in Verdict; Verdict's max angle is 360 - 90 = 270 when a corner area is negative; eta is
    # negated like Gmsh's for an inverted corner: -(1 - 0/90) = -1.
    got = one([(0, 0), (0, 1), (1, 1), (1, 0)])
    check(got, {"scaled_jacobian": -1.0, "shape": 0.0, "min_angle": 90.0, "max_angle": 270.0, "eta": -1.0})
    # Shape of the quad itself is unchanged: its axes are the square's.
    check(got, {"aspect_ratio": 1.0, "skew": 0.0, "taper": 0.0, "stretch": 1.0})


def test_arrowhead_reflex_corner():
    # P = (0,0), (2,1), (0,2), (0.5,1): reflex at P3. L2 = (0.5,-1), L3 = (-0.5,-1):
    # alpha_3 = 0.5*(-1) - (-1)(-0.5) = -1 over |L2||L3| = 1.25 -> scaled Jacobian -0.8.
    # Unsigned corner angles: P0 and P2 acos(0.8) = 36.87, P1 acos(0.6) = 53.13, P3 acos(-0.6) = 126.87;
    # Verdict's rule takes 360 - 126.87 = 233.13 (the true reflex angle) as the max angle.
    # eta (Gmsh) = -(1 - max|90 - theta| / 90) = -(1 - 53.13/90).
    got = one([(0, 0), (2, 1), (0, 2), (0.5, 1)])
    a = math.degrees(math.acos(0.8))
    check(
        got,
        {
            "scaled_jacobian": -0.8,
            "shape": 0.0,
            "min_angle": a,
            "max_angle": 360 - math.degrees(math.acos(-0.6)),
            "eta": -(1 - (90 - a) / 90),
        },
    )
    assert got["max_angle"] == pytest.approx(233.130102354)


def test_degenerate_fallbacks():
    # A zero-length edge (P2 = P3 repeated as P3 = P2): Verdict's zero scaled Jacobian and shape.
    got = one([(0, 0), (1, 0), (1, 1), (1, 1)])
    assert got["scaled_jacobian"] == 0.0 and got["shape"] == 0.0 and got["min_angle"] == 0.0
    # All four nodes at one point: no axes, no diagonals.
    got = one([(2, 3)] * 4)
    assert got["aspect_ratio"] == math.inf and got["taper"] == math.inf and got["stretch"] == math.inf
    assert got["skew"] == 0.0 and got["scaled_jacobian"] == 0.0


def test_nan_coordinates_propagate():
    got = one([(0, 0), (1, 0), (1, np.nan), (0, 1)])
    assert math.isnan(got["scaled_jacobian"]) and math.isnan(got["min_angle"])
    q = quality(np.array([(0, 0), (1, 0), (1, np.nan), (0, 1)], dtype=float))
    assert q.outside("scaled_jacobian").tolist() == [True]


def test_three_d_quads_in_their_own_plane():
    # The 2 x 1 rectangle stood up in the plane x = 1 and the rhombus tilted 45 deg about the x axis.
    rect = one([(1, 0, 0), (1, 2, 0), (1, 2, 1), (1, 0, 1)])
    check(rect, one([(0, 0), (2, 0), (2, 1), (0, 1)]))
    c = math.sqrt(0.5)
    rhombus = [(0, 0, 0), (1, 0, 0), (1.5, S3 / 2 * c, S3 / 2 * c), (0.5, S3 / 2 * c, S3 / 2 * c)]
    check(one(rhombus), one([(0, 0), (1, 0), (1.5, S3 / 2), (0.5, S3 / 2)]), abs_=1e-12, angle_abs=1e-9)
    # Without a frame of its own, a 3-D quad is measured against its own normal: listed either way
    # it is the same square.
    assert one([(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)])["scaled_jacobian"] == 1.0


# --- invariances (hypothesis) -----------------------------------------------------------------------

coord = st.floats(-0.35, 0.35, allow_nan=False)
SQUARE = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])


def _well_posed(xy):
    """Corners clear of flat (sin > 0.02) and edges clear of zero, so no sign or branch can flip."""
    e = np.roll(xy, -1, axis=0) - xy
    prev = np.roll(e, 1, axis=0)
    cross = prev[:, 0] * e[:, 1] - prev[:, 1] * e[:, 0]
    ln = np.hypot(e[:, 0], e[:, 1])
    return ln.min() > 0.05 and np.all(np.abs(cross) / (ln * np.roll(ln, 1)) > 0.02)


@st.composite
def quads(draw):
    """Perturbed unit squares (convex or not, CCW or not, possibly crossed), stretched at random."""
    big = draw(st.booleans())
    jitter = np.array([[draw(coord), draw(coord)] for _ in range(4)]) * (3.0 if big else 1.0)
    stretch = np.array([1.0, draw(st.floats(0.2, 5.0))])
    xy = (SQUARE + jitter) * stretch
    assume(_well_posed(xy))
    return xy


def _close(a, b):
    for name in METRICS:
        tol = 1e-8 if name.endswith("angle") else 1e-10
        np.testing.assert_allclose(a[name], b[name], rtol=1e-9, atol=tol, err_msg=name)


@given(
    xy=quads(),
    shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    turn=st.floats(0, 2 * math.pi),
    scale=st.floats(1e-3, 1e3),
    r=st.integers(0, 3),
)
def test_invariant_under_similarity_and_relabelling(xy, shift, turn, scale, r):
    base = quality(xy)
    rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    _close(quality(xy + np.array(shift)), base)
    _close(quality(xy @ rot.T), base)
    _close(quality(xy * scale), base)
    _close(quality(np.roll(xy, r, axis=0)), base)
    # All at once; the shift scales too, so a tiny quad is not placed where rounding dominates.
    _close(quality(np.roll(scale * (xy @ rot.T + np.array(shift)), r, axis=0)), base)


@given(xy=quads(), a=st.floats(0, 2 * math.pi), b=st.floats(0, math.pi), c=st.floats(0, 2 * math.pi))
def test_three_d_embedding_matches_two_d(xy, a, b, c):
    # A counter-clockwise quad (positive signed area) lifted into any plane keeps its metrics.
    area2 = (xy[2, 0] - xy[0, 0]) * (xy[3, 1] - xy[1, 1]) - (xy[2, 1] - xy[0, 1]) * (xy[3, 0] - xy[1, 0])
    assume(area2 > 0.05)

    def rz(t):
        return np.array([[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]])

    rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    xyz = np.column_stack([xy, np.zeros(4)]) @ (rz(a) @ rx @ rz(c)).T + np.array([3.0, -2.0, 7.0])
    _close(quality(xyz), quality(xy))


# --- oracles ------------------------------------------------------------------------------------------


def _verdict_loop(p):
    """A slow, literal per-quad transcription of V_QuadMetric.cpp (and Gmsh's qmQuadrangle::eta)."""
    p = [np.array([*c, 0.0][:3], dtype=float) if len(c) == 2 else np.array(c, dtype=float) for c in p]
    edges = [p[(k + 1) % 4] - p[k] for k in range(4)]
    length = [float(np.linalg.norm(v)) for v in edges]
    x1 = p[1] + p[2] - p[3] - p[0]
    x2 = p[2] + p[3] - p[0] - p[1]
    normal = np.cross(edges[0] - edges[2], edges[1] - edges[3])
    normal = normal / np.linalg.norm(normal)
    areas = [float(normal @ np.cross(edges[k - 1], edges[k])) for k in range(4)]
    sj = min(areas[k] / (length[k - 1] * length[k]) for k in range(4))
    shape = max(0.0, 2 * min(areas[k] / (length[k - 1] ** 2 + length[k] ** 2) for k in range(4)))
    l1, l2 = float(np.linalg.norm(x1)), float(np.linalg.norm(x2))
    angles = [
        math.degrees(
            math.acos(
                max(-1.0, min(1.0, -(edges[k] @ edges[(k + 1) % 4]) / (length[k] * length[(k + 1) % 4])))
            )
        )
        for k in range(4)
    ]
    max_angle = max(angles)
    if min(areas) < 0:
        max_angle = 360 - max_angle
    sign = -1.0 if min(areas) < 0 else 1.0
    return {
        "scaled_jacobian": sj,
        "shape": shape,
        "aspect_ratio": max(l1 / l2, l2 / l1),
        "skew": abs(x1 @ x2) / (l1 * l2),
        "taper": float(np.linalg.norm(p[0] + p[2] - p[1] - p[3])) / min(l1, l2),
        "stretch": math.sqrt(2) * min(length) / max(np.linalg.norm(p[2] - p[0]), np.linalg.norm(p[3] - p[1])),
        "min_angle": min(angles),
        "max_angle": max_angle,
        "eta": sign * (1 - max(abs(90 - a) for a in angles) / 90),
    }


def test_matches_a_loop_transcription_of_verdict():
    m = cadquad.mesh("eight_sided", divisions=6, scheme="quads")
    rng = np.random.default_rng(7)
    random = (SQUARE + rng.uniform(-0.45, 0.45, (300, 4, 2))) * np.array([1.0, 2.5])
    d0, d1 = random[:, 2] - random[:, 0], random[:, 3] - random[:, 1]
    area2 = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]
    random = random[area2 > 0.1]  # Verdict's own normal agrees with +z there (non-convex ones included)
    for corners in (m.points[m.quads], random):
        vec = quality(corners)
        loop = [_verdict_loop(c) for c in corners]
        for name in METRICS:
            tol = 1e-6 if name.endswith("angle") else 1e-9  # acos near 0/180 deg loses digits
            np.testing.assert_allclose(vec[name], [r[name] for r in loop], rtol=1e-9, atol=tol, err_msg=name)
    assert (quality(random).scaled_jacobian < 0).any(), "the sample should hold non-convex quads"


def test_shape_and_eta_match_gmsh():
    gmsh = pytest.importorskip("gmsh")
    m = cadquad.mesh("seven_sided", divisions=6, scheme="fan")
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("quality")
        gmsh.model.addDiscreteEntity(2, 1)
        xyz = np.column_stack([m.points, np.zeros(len(m.points))])
        gmsh.model.mesh.addNodes(2, 1, np.arange(1, len(xyz) + 1), xyz.ravel())
        tags = np.arange(1, len(m.quads) + 1)
        gmsh.model.mesh.addElementsByType(1, 3, tags, (m.quads + 1).ravel())
        sicn = np.array(gmsh.model.mesh.getElementQualities(tags, "minSICN"))
        gamma = np.array(gmsh.model.mesh.getElementQualities(tags, "gamma"))
    finally:
        gmsh.finalize()
    q = quality(m)
    np.testing.assert_allclose(q.shape, sicn, atol=1e-12)
    np.testing.assert_allclose(q.eta, gamma, atol=1e-12)


def test_agrees_with_the_core_scaled_jacobian():
    from cadquad.kernels.geometry import scaled_jacobian

    m = cadquad.mesh("moin", divisions=8, scheme="quads")
    np.testing.assert_allclose(quality(m).scaled_jacobian, scaled_jacobian(m.points[m.quads]), atol=1e-14)


def test_far_from_the_origin_keeps_its_digits():
    # Edges ~0.1 long at 3e5 from the origin: the coordinates themselves are good to ~6e-11 / 0.1;
    # measuring relative to each quad's first node keeps that, well within 1e-8.
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads")
    far = quality(cadquad.QuadMesh(m.points + np.array([1e5, -3e5]), m.quads))
    near = quality(m)
    for name in METRICS:
        np.testing.assert_allclose(far[name], near[name], rtol=1e-8, atol=1e-6, err_msg=name)


def test_lifted_mesh_equals_flat_mesh():
    m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    t = math.radians(30)
    lift = np.column_stack([m.points[:, 0], m.points[:, 1] * math.cos(t), m.points[:, 1] * math.sin(t)])
    _close(quality(cadquad.QuadMesh(lift, m.quads)), quality(m))


# --- the value: QuadQuality, summary, table ------------------------------------------------------------


def test_quad_quality_value():
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads")
    q = quality(m)
    assert isinstance(q, QuadQuality) and len(q) == len(m.quads) == 72
    assert q.names == METRICS
    for name in q.names:
        a = q[name]
        assert a.dtype == np.float64 and a.shape == (72,) and not a.flags.writeable
    with pytest.raises(AttributeError):
        q.skew = q.taper  # frozen
    with pytest.raises(
        ParameterError, match=r"unknown metric 'foo'; choose one of: scaled_jacobian, shape, "
    ):
        q["foo"]
    assert set(ACCEPTABLE) <= set(METRICS) and set(IDEAL) == set(METRICS)
    assert "72 quads" in repr(q)


def test_quality_input_checks():
    with pytest.raises(InvalidMeshError, match=r"\(M, 4, 2\|3\)"):
        quality(np.zeros((3, 3, 2)))
    with pytest.raises(InvalidMeshError, match="refer to nodes 0..9, but there are 4 points"):
        quality(cadquad.QuadMesh(SQUARE, [[0, 1, 2, 9]]))
    with pytest.raises(InvalidMeshError):
        quality("not a mesh")
    empty = quality(np.zeros((0, 4, 2)))
    assert len(empty) == 0
    row = empty.summary()[0]
    assert row.count == 0 and row.outside == 0 and math.isnan(row.mean)


def test_summary_rows_by_hand():
    # A unit square and a 5 x 1 rectangle: aspect ratios [1, 5].
    # min 1, max 5, mean 3; linear-interpolated percentiles 1 + 4 * (1, 5, 50)/100 = 1.04, 1.2, 3;
    # 5 > 4 is outside CUBIT's 1..4: 1 quad, a share of 0.5.
    two = np.array([SQUARE, SQUARE * np.array([5.0, 1.0])])
    (row,) = summary(two, ["aspect_ratio"])
    assert isinstance(row, MetricSummary)
    assert (row.count, row.min, row.max, row.mean) == (2, 1.0, 5.0, 3.0)
    assert (row.p1, row.p5, row.median) == pytest.approx((1.04, 1.2, 3.0))
    assert (row.outside, row.share, row.acceptable) == (1, 0.5, (1.0, 4.0))
    # Stretch of the 5 x 1: sqrt2 / sqrt26 = 0.277 > 0.25, inside.
    assert summary(two, ["stretch"])[0].outside == 0
    # The same rows through a QuadQuality, a mesh and the module function.
    q = quality(two)
    assert q.summary() == summary(q) == summary(two)
    assert [r.name for r in q.summary()] == list(METRICS)


def test_range_checks_forgive_rounding():
    # A square turned by 30 deg: its angles are 90 only up to rounding, and still inside 45..90.
    t = math.radians(30)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    q = quality(SQUARE @ rot.T)
    assert not any(q.outside(name)[0] for name in METRICS)


def test_format_summary_table():
    m = cadquad.mesh("six_sided", divisions=8, scheme="quads")
    text = format_summary(m)
    lines = text.splitlines()
    assert lines[0].split() == [
        "metric",
        "min",
        "mean",
        "p1",
        "p5",
        "median",
        "max",
        "outside",
        "%",
        "acceptable",
    ]
    assert [line.split()[0] for line in lines[1:]] == list(METRICS)
    rows = {r.name: r for r in summary(m)}
    sj = lines[1].split()
    assert float(sj[1]) == pytest.approx(rows["scaled_jacobian"].min, rel=1e-3)
    assert int(sj[7]) == rows["scaled_jacobian"].outside
    assert lines[-1].split()[-3:] == ["-", "-", "-"]  # eta: no published range
    assert format_summary(summary(m)) == format_summary(quality(m)) == text


def test_meshes_of_the_scheme_are_valid_everywhere():
    for name in ("eight_sided", "seven_sided", "triangle", "moin"):
        for scheme in cadquad.SCHEMES:
            q = quality(cadquad.mesh(name, divisions=4, scheme=scheme))
            assert q.scaled_jacobian.min() > 0 and q.shape.min() > 0 and q.eta.min() > 0, (name, scheme)
            assert q.max_angle.max() < 180


# --- the command line ---------------------------------------------------------------------------------


def _parser():
    from cadquad.cli import _Parser

    parser = _Parser(prog="cadquad")
    _cli_quality.add_parser(parser.add_subparsers(dest="command", parser_class=_Parser))
    return parser


def _run(argv):
    return _cli_quality.run(_parser().parse_args(["quality", *argv]))


def _table(text):
    return [line for line in text.splitlines() if line.split() and line.split()[0] in METRICS]


def test_cli_model_and_mesh_file_agree(tmp_path, capsys):
    assert _run(["six_sided", "--divisions", "8", "--scheme", "quads"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "p5_case05_six_sided: 288 quads, 313 nodes"
    assert len(_table(out)) == len(METRICS)
    path = tmp_path / "six.obj"
    cadquad.mesh("six_sided", divisions=8, scheme="quads").write(path)
    assert _run([str(path)]) == 0
    again = capsys.readouterr().out
    assert again.splitlines()[0] == "six: 288 quads, 313 nodes"
    assert _table(again) == _table(out)
    q = quality(cadquad.mesh("six_sided", divisions=8, scheme="quads"))
    n = int(q.outside_any().sum())
    assert n == int(
        (
            q.outside("scaled_jacobian")
            | q.outside("skew")
            | q.outside("max_angle")
            | q.outside("min_angle")
            | q.outside("taper")
        ).sum()
    )
    assert f"outside any acceptable range: {n} of 288 quads ({100 * n / 288:.1f}%)" in out


def test_cli_polygon_file_with_size_and_scheme(tmp_path, capsys):
    poly = tmp_path / "hexagon.geojson"
    ring = [[0, 0], [2, 0], [3, 1], [2, 2], [0, 2], [-1, 1], [0, 0]]
    poly.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    assert _run([str(poly), "--size", "0.3", "--scheme", "fan"]) == 0
    out = capsys.readouterr().out
    m = cadquad.mesh(str(poly), size=0.3, scheme="fan")
    assert out.splitlines()[0] == f"hexagon: {len(m.quads)} quads, {len(m.points)} nodes"
    assert _table(out) == _table(format_summary(m))


@pytest.mark.parametrize(
    "suffix, magic", [(".png", b"\x89PNG\r\n\x1a\n"), (".svg", b"<?xml"), (".pdf", b"%PDF")]
)
def test_cli_picture(tmp_path, capsys, suffix, magic):
    pic = tmp_path / f"q{suffix}"
    assert _run(["eight_sided", "-n", "4", "--picture", str(pic), "--metric", "skew"]) == 0
    assert pic.read_bytes().startswith(magic)
    assert f"picture of skew -> {pic}" in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == [pic.name]  # no temporary file left behind


@pytest.mark.parametrize(
    "argv, error, message",
    [
        (
            ["six_sided", "--metric", "foo"],
            ParameterError,
            "unknown metric 'foo'; choose one of: scaled_jacobian",
        ),
        (["six_sided", "-n", "3"], ParameterError, "divisions must be an even integer"),
        (["no_such_model"], CadquadError, "no_such_model"),
        (["{tmp}/missing.obj"], FormatError, "no such file"),
        (["{tmp}/m.obj", "-n", "4"], ParameterError, "--divisions: for polygon input only"),
        (["six_sided", "--picture", "{tmp}/q.jpg"], FormatError, "pictures are .png, .svg, .pdf, got '.jpg'"),
        (["six_sided", "--picture", "{tmp}/no/q.png"], FormatError, "does not exist"),
    ],
)
def test_cli_errors(tmp_path, argv, error, message):
    cadquad.mesh("quadrilateral", divisions=2, scheme="quads").write(tmp_path / "m.obj")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(error, match=message.replace(".", r"\.").replace("(", r"\(")):
        _run(argv)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.obj"]


def test_cli_run_with_a_plain_namespace(capsys):
    args = argparse.Namespace(
        input="triangle", divisions=None, size=None, scheme=None, metric=None, picture=None
    )
    assert _cli_quality.run(args) == 0
    assert "quads" in capsys.readouterr().out.splitlines()[0]


def test_cli_help_lists_the_metrics(capsys):
    with pytest.raises(SystemExit):
        _parser().parse_args(["quality", "--help"])
    assert "stretch" in capsys.readouterr().out


# --- the picture ----------------------------------------------------------------------------------------


def test_quality_figure_colours_each_quad():
    pytest.importorskip("matplotlib")
    from matplotlib.collections import PolyCollection

    from cadquad.plot.quality import quality_figure

    m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    q = quality(m)
    fig = quality_figure(m, "taper", quality_values=q)
    mesh_ax, hist_ax = fig.axes[:2]
    (coll,) = [c for c in mesh_ax.collections if isinstance(c, PolyCollection)]
    np.testing.assert_array_equal(coll.get_array(), q.taper)
    (bars,) = hist_ax.containers
    assert sum(b.get_height() for b in bars) == len(m.quads)
    assert "96 quads" in fig.get_suptitle() and "outside 0..0.7" in fig.get_suptitle()
    with pytest.raises(ParameterError, match="unknown metric"):
        quality_figure(m, "jacobian")
    with pytest.raises(ParameterError, match="has 1 quads, the mesh has 96"):
        quality_figure(m, quality_values=quality(SQUARE))


def test_quality_figure_three_d_and_infinite_values(tmp_path):
    pytest.importorskip("matplotlib")
    from cadquad.plot.quality import quality_figure

    # One collapsed quad (all nodes at one point: infinite taper) beside a good one, in 3-D.
    pts = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0.5), (0, 1, 0.5), (2, 2, 2)], dtype=float)
    m = cadquad.QuadMesh(pts, [[0, 1, 2, 3], [4, 4, 4, 4]])
    fig = quality_figure(m, "taper", edges=True, title="mine")
    assert fig.get_suptitle() == "mine"
    fig = quality_figure(m, "taper")
    assert "1 not finite" in fig.get_suptitle()
    fig.savefig(tmp_path / "q.png")
    assert (tmp_path / "q.png").read_bytes()[:4] == b"\x89PNG"
