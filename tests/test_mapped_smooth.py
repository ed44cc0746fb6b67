"""scheme="mapped" (structured patches) and smoothing: every invariant, and smoothing never inverts."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cadquad
from cadquad import errors, models
from cadquad.kernels.geometry import scaled_jacobian

from helpers import check_mesh

NAMES = [n for n in models.names() if n not in models.ALIASES]
ROUND = np.column_stack([np.cos(np.arange(24) * np.pi / 12), np.sin(np.arange(24) * np.pi / 12)])


@pytest.mark.parametrize("name", NAMES)
def test_mapped_on_every_model(name):
    v = np.array(models.load(name).vertices)
    m = cadquad.mesh(name, scheme="mapped", size=0.05 * np.hypot(*np.ptp(v, axis=0)))
    check_mesh(m, models.load(name).vertices)
    assert m.triangles6 is None and m.scheme == "mapped"
    m.validate()


def test_mapped_beats_the_split_on_the_papers_polygons():
    for name in ("six_sided", "eight_sided", "moin"):
        split = cadquad.mesh(name, divisions=16, scheme="quads")
        mapped = cadquad.mesh(name, scheme="mapped", divisions=16)
        assert (
            scaled_jacobian(mapped.points[mapped.quads]).min()
            > scaled_jacobian(split.points[split.quads]).min()
        )


def test_mapped_structured_grid_of_a_rectangle_is_perfect():
    m = cadquad.mesh([(0, 0), (10, 0), (10, 1), (0, 1)], scheme="mapped", size=0.25)
    assert np.allclose(scaled_jacobian(m.points[m.quads]), 1.0)
    assert len(m.quads) == 40 * 4
    e = m.points[m.quads] - m.points[np.roll(m.quads, -1, axis=1)]
    assert np.hypot(e[..., 0], e[..., 1]).max() <= 0.25 + 1e-12


def test_mapped_round_polygon_uses_an_o_grid():
    m = cadquad.mesh(ROUND, scheme="mapped", size=0.1)
    check_mesh(m, ROUND)
    assert scaled_jacobian(m.points[m.quads]).min() > 0.7  # a single block would have 165-degree corners


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 20), aspect=st.sampled_from([1.0, 0.3, 0.1]))
def test_mapped_on_random_convex_polygons(seed, k, aspect):
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.2, 1.0, size=k)
    t = np.cumsum(gaps / gaps.sum() * 2 * np.pi)
    poly = np.column_stack([np.cos(t), aspect * np.sin(t)])
    m = cadquad.mesh(poly, scheme="mapped", size=0.15)
    check_mesh(m, poly)


@pytest.mark.parametrize("method", ["centroid", "laplace", "condition"])
@pytest.mark.parametrize("scheme", ["quads", "fan", "mapped"])
def test_smoothing_never_inverts_or_lowers_the_worst(method, scheme):
    for name in ("eight_sided", "moin", "triangle"):
        m = cadquad.mesh(name, divisions=8, scheme=scheme)
        s = m.smoothed(method)
        before, after = scaled_jacobian(m.points[m.quads]), scaled_jacobian(s.points[s.quads])
        assert after.min() >= before.min() - 1e-12
        assert after.mean() >= before.mean() - 1e-12
        assert s.smoothing.method == method and s.smoothing.min_sj_after == pytest.approx(after.min())
        check_mesh(s, models.load(name).vertices)
        # Corners stay; sliding boundary nodes stay on their side.
        k = len(s.polygon)
        assert np.array_equal(s.points[:k], m.points[:k]) or scheme == "mapped"
        np.testing.assert_array_equal(s.quads, m.quads)


def test_smoothing_improves_the_papers_split():
    m = cadquad.mesh("eight_sided", divisions=16, scheme="quads")
    s = cadquad.mesh("eight_sided", divisions=16, scheme="quads", smooth=True)
    assert scaled_jacobian(s.points[s.quads]).mean() > scaled_jacobian(m.points[m.quads]).mean() + 0.03
    assert "scaled Jacobian min" in str(s.smoothing)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), amount=st.floats(0.05, 0.45))
def test_smoothing_never_inverts_a_jittered_mesh(seed, amount):
    m = cadquad.mesh("six_sided", divisions=8, scheme="mapped")
    rng = np.random.default_rng(seed)
    p = m.points.copy()
    interior = np.setdiff1d(np.arange(len(p)), m.boundary_edges.ravel())
    h = 0.02
    p[interior] += rng.uniform(-amount, amount, size=(len(interior), 2)) * h
    jittered = cadquad.QuadMesh(p, m.quads, point_sets=m.point_sets, polygon=m.polygon)
    sj0 = scaled_jacobian(p[m.quads])
    if sj0.min() <= 0:
        return  # the jitter itself inverted something: nothing to smooth from
    s = jittered.smoothed()
    assert scaled_jacobian(s.points[s.quads]).min() >= sj0.min() - 1e-12
    s.validate()


def test_bad_smoothing_options():
    m = cadquad.mesh("triangle")
    with pytest.raises(errors.ParameterError, match="unknown smoothing method 'jiggle'"):
        m.smoothed("jiggle")
    with pytest.raises(errors.ParameterError, match="smooth the linear mesh"):
        m.second_order().smoothed()
    with pytest.raises(errors.ParameterError, match="numbering='paper'"):
        cadquad.mesh("quadrilateral", scheme="mapped", numbering="paper")
