"""cadquad.kernels.geometry on small hand-made arrays: areas, corners, the scaled Jacobian."""

import numpy as np
import pytest

from cadquad.kernels import geometry as g

SQUARE = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
# A quad with a zero-length edge: corners 2 and 3 coincide.
COLLAPSED = np.array([[0.0, 0], [1, 0], [1, 1], [1, 1]])


def test_signed_area_follows_orientation():
    assert g.signed_area(SQUARE) == 1.0
    assert g.signed_area(SQUARE[::-1]) == -1.0
    tri = np.array([[0.0, 0], [4, 0], [0, 3]])
    assert g.signed_area(tri) == 6.0


def test_corner_cross_and_edge_lengths_of_a_rectangle():
    rect = np.array([[0.0, 0], [3, 0], [3, 2], [0, 2]])
    assert g.corner_cross(rect).tolist() == [6.0, 6.0, 6.0, 6.0]
    assert g.edge_lengths(rect).tolist() == [3.0, 2.0, 3.0, 2.0]
    # A reflex corner of a dart (corner 2 points inward) has a negative cross product.
    dart = np.array([[0.0, 0], [2, 1], [0, 0.5], [-2, 1]])
    cc = g.corner_cross(dart)
    assert cc[2] < 0 and (np.delete(cc, 2) > 0).all()


def test_the_scaled_jacobian_of_known_quads():
    assert float(g.scaled_jacobian(SQUARE)) == 1.0
    assert float(g.scaled_jacobian(SQUARE[::-1])) == -1.0  # clockwise: every corner negative
    rhombus = np.array([[0.0, 0], [1, 0], [1.5, np.sqrt(3) / 2], [0.5, np.sqrt(3) / 2]])  # 60 degrees
    assert float(g.scaled_jacobian(rhombus)) == pytest.approx(np.sin(np.radians(60)), rel=1e-14)
    # Vectorized over quads: a batch gives each quad's own value.
    batch = np.stack([SQUARE, rhombus, SQUARE[::-1]])
    assert g.scaled_jacobian(batch) == pytest.approx([1.0, np.sqrt(3) / 2, -1.0], rel=1e-14)


def test_one_scaled_jacobian_on_a_zero_length_edge():
    # The meshers rank a collapsed quad below every proper one (-1); quality reports
    # Verdict's 0. One function, the caller's value explicit.
    assert float(g.scaled_jacobian(COLLAPSED)) == -1.0
    assert float(g.scaled_jacobian(COLLAPSED, degenerate=0.0)) == 0.0
    # The same through the corner-area form, and only the collapsed quad is affected.
    both = np.stack([SQUARE, COLLAPSED])
    alpha, lengths = g.corner_cross(both), g.edge_lengths(both)
    assert g.scaled_jacobian_of(alpha, lengths).tolist() == [1.0, -1.0]
    assert g.scaled_jacobian_of(alpha, lengths, degenerate=0.0).tolist() == [1.0, 0.0]


def test_scaled_jacobian_is_scale_and_translation_invariant():
    rng = np.random.default_rng(3)
    q = SQUARE + rng.uniform(-0.2, 0.2, SQUARE.shape)
    ref = float(g.scaled_jacobian(q))
    for s, t in ((1e-6, 5.0), (1e6, -3.0)):
        assert float(g.scaled_jacobian(q * s + t)) == pytest.approx(ref, rel=1e-9)


def test_quad_areas_in_2d_and_3d():
    pts = np.array([[0.0, 0], [2, 0], [2, 1], [0, 1], [4, 0], [4, 1]])
    quads = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])
    assert g.quad_areas(pts, quads).tolist() == [2.0, 2.0]
    # The same quads tilted into 3-D about the x axis keep their areas.
    c, s = np.cos(0.7), np.sin(0.7)
    p3 = np.column_stack([pts[:, 0], pts[:, 1] * c, pts[:, 1] * s])
    assert g.quad_areas_3d(p3, quads) == pytest.approx([2.0, 2.0], rel=1e-14)


def test_interior_angles_of_a_square_and_a_triangle():
    angles, _ = g.interior_angles(SQUARE)
    assert angles == pytest.approx([90.0] * 4)
    tri = np.array([[0.0, 0], [1, 0], [0.5, np.sqrt(3) / 2]])
    assert g.interior_angles(tri)[0] == pytest.approx([60.0] * 3)


@pytest.mark.parametrize("shape", [(4, 2), (3, 2), (7, 2), (200, 4, 2), (50, 3, 2), (5, 6, 4, 2), (0, 4, 2)])
def test_corner_kernels_bit_for_bit_the_textbook_formulas(shape):
    # The kernels work coordinate by coordinate (cheaper gathers); the values must be the
    # textbook arithmetic's to the bit, every mesh's fingerprint rests on them. Oracle:
    # np.roll's neighbours, one formula per corner, at scales from 1e-8 to 1e8.
    rng = np.random.default_rng(sum(shape))
    xy = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 9, size=shape[:-2] + (1, 1))
    nxt = np.roll(xy, -1, axis=-2) - xy  # L_k = P_{k+1} - P_k
    prev = np.roll(nxt, 1, axis=-2)  # L_{k-1}
    cross = prev[..., 0] * nxt[..., 1] - prev[..., 1] * nxt[..., 0]
    lengths = np.sqrt(nxt[..., 0] * nxt[..., 0] + nxt[..., 1] * nxt[..., 1])
    assert g.corner_cross(xy).tobytes() == cross.tobytes()
    assert g.edge_lengths(xy).tobytes() == lengths.tobytes()
    xyz = np.concatenate([xy, rng.normal(size=shape[:-1] + (1,))], axis=-1)
    e3 = np.roll(xyz, -1, axis=-2) - xyz
    want = np.sqrt(e3[..., 0] * e3[..., 0] + e3[..., 1] * e3[..., 1] + e3[..., 2] * e3[..., 2])
    assert g.edge_lengths(xyz).tobytes() == want.tobytes()


def test_corner_quad_areas_is_quad_areas_on_the_corners():
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(60, 2)) * 1e3 + 7.0
    quads = rng.integers(0, 60, size=(40, 4))
    rel = pts[quads] - pts[0]
    assert g.corner_quad_areas(rel).tobytes() == g.quad_areas(pts, quads).tobytes()
    assert g.corner_quad_areas(SQUARE[None]).tolist() == [1.0]
    assert g.corner_quad_areas(SQUARE[::-1][None]).tolist() == [-1.0]
