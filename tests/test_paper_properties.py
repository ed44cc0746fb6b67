"""Property tests: every invariant on random convex polygons, including nearly
collinear vertices, clockwise input, thin shapes, tiny and huge coordinates."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cadquad

from helpers import check_mesh, quad_count, shoelace

#: Long property tests: ``-m slow`` selects them (see pyproject's markers).
pytestmark = pytest.mark.slow


@st.composite
def convex_polygons(draw):
    k = draw(st.integers(3, 30))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # Points on an ellipse are in convex position; keep the angles apart.
    gaps = rng.uniform(0.2, 1.0, size=k)
    t = np.cumsum(gaps / gaps.sum() * 2 * np.pi) + rng.uniform(0, 2 * np.pi)
    aspect = draw(st.sampled_from([1.0, 0.5, 0.1, 1e-2, 1e-3]))
    xy = np.column_stack([np.cos(t), aspect * np.sin(t)])
    # Nearly collinear vertices: at most one extra vertex per side, nudged outward,
    # exactly on the side, or a hair inward (within the collinearity tolerance).
    n_extra = draw(st.integers(0, 3))
    sides = sorted(rng.choice(k, size=min(n_extra, k), replace=False).tolist(), reverse=True)
    for i in sides:
        a, b = xy[i], xy[(i + 1) % k]
        e = b - a
        normal = np.array([e[1], -e[0]])  # outward for a CCW ring, |normal| = |e|
        nudge = draw(st.sampled_from([0.0, 1e-6, 1e-9, -1e-14]))
        xy = np.insert(xy, i + 1, a + rng.uniform(0.25, 0.75) * e + nudge * normal, axis=0)
    ang = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    scale = 10.0 ** draw(st.sampled_from([-6, -3, 0, 3, 8]))
    # Far from the origin: float64 keeps about 16 - log10(distance / size) digits of each
    # coordinate, and a thin shape's area loses another log10(1 / aspect); 1e-12 needs
    # distance / size * 1 / aspect below about 1e3.
    far = draw(
        st.sampled_from(
            [0.0, 1.0, 10.0, 1e3] if aspect >= 0.5 else [0.0, 1.0, 10.0] if aspect >= 0.1 else [0.0, 1.0]
        )
    )
    offset = scale * far * np.array([1.0, -0.7])
    xy = (xy @ rot.T) * scale + offset
    if draw(st.booleans()):
        xy = xy[::-1]
    return xy


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(poly=convex_polygons(), n=st.sampled_from([2, 4, 6, 10]), scheme=st.sampled_from(["quads", "fan"]))
def test_invariants_on_random_convex_polygons(poly, n, scheme):
    m = cadquad.mesh(poly, divisions=n, scheme=scheme)
    check_mesh(m, poly)
    assert (len(m.quads), len(m.points)) == quad_count(len(poly), n, scheme)
    m.validate()


@settings()
@given(poly=convex_polygons(), seed=st.integers(0, 2**32 - 1), scheme=st.sampled_from(["quads", "fan"]))
def test_invariants_with_a_given_interior_point(poly, seed, scheme):
    # A convex combination of all vertices with weights bounded away from 0 lies strictly inside.
    k = len(poly)
    w = np.random.default_rng(seed).uniform(0.05, 1.0, size=k)
    p = (w / w.sum()) @ poly
    m = cadquad.mesh(poly, divisions=4, scheme=scheme, interior_point=p)
    check_mesh(m, poly)
    assert (len(m.quads), len(m.points)) == quad_count(k, 4, scheme, with_point=True)


@settings()
@given(poly=convex_polygons(), frac=st.floats(0.01, 2.0))
def test_size_gives_the_smallest_even_n_with_no_edge_longer(poly, frac):
    scale = float(np.hypot(*(poly.max(0) - poly.min(0))))
    size = frac * scale / 4
    m = cadquad.mesh(poly, size=size, scheme="quads")
    e = m.points[m.quads] - m.points[np.roll(m.quads, -1, axis=1)]
    longest = np.hypot(e[..., 0], e[..., 1]).max()
    assert longest <= size * (1 + 1e-9)
    if m.divisions > 2:
        coarser = cadquad.mesh(poly, divisions=m.divisions - 2, scheme="quads")
        e = coarser.points[coarser.quads] - coarser.points[np.roll(coarser.quads, -1, axis=1)]
        assert np.hypot(e[..., 0], e[..., 1]).max() > size


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(poly=convex_polygons(), frac=st.floats(0.05, 0.5))
def test_default_scheme_invariants_on_random_convex_polygons(poly, frac):
    # The default: mapped patches, smoothed. Every invariant of the core, and the size.
    scale = float(np.hypot(*(poly.max(0) - poly.min(0))))
    size = frac * scale / 4
    m = cadquad.mesh(poly, size=size)
    # Smoothing slides boundary nodes along their sides, each landing within an ulp of
    # it; on a sliver each ulp weighs 1 / width, so slivers get 1e-11 (see the README).
    thin = abs(shoelace(poly)) / scale**2 < 1e-2
    check_mesh(m, poly, area_rtol=1e-11 if thin else 1e-12)
    e = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    assert np.sqrt((e * e).sum(axis=1)).max() <= size * (1 + 1e-9)
    m.validate()
