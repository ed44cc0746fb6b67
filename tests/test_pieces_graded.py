"""Graded sizes through the pieces mesher: ``size`` as a callable, ``Refine`` objects or a list.

The meaning checked on every graded mesh: it validates; no edge is longer than
``EDGE_SLACK`` times the size at its midpoint; its quad count is within a small factor of
the integral of ``1 / size^2``; and it is graded (quads near the refinement smaller).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import cadquad
from cadquad.domains.sizing import EDGE_SLACK, Refine, Sizing, size_field
from cadquad.errors import ParameterError
from cadquad.schemes.pieces.region import edge_size_ratio, graded_count

PLATE = shapely.box(0, 0, 10, 10).difference(shapely.Point(0, 0).buffer(1.0, quad_segs=32))


def kt_size(h: float):
    return lambda p: h * (0.25 + 0.75 * np.minimum(1.0, (np.hypot(p[:, 0], p[:, 1]) - 1.0) / 5.0))


def check_graded(m: cadquad.QuadMesh, size, region, max_ratio: float = 3.0) -> tuple[float, float]:
    """Every invariant, the edge rule and the count rule; the worst edge ratio and count ratio."""
    m.validate()
    field = size_field(size, region.bounds)
    r = edge_size_ratio(m.points, m.edges, field)
    assert r.max() <= EDGE_SLACK, f"an edge is {r.max():.3f} times the size at its midpoint"
    count = len(m.quads) / graded_count(region, field)
    assert 0.5 <= count <= max_ratio, f"{len(m.quads)} quads for an integral of 1/size^2 ratio {count:.2f}"
    return float(r.max()), count


def test_refine_formula_and_growth():
    r = Refine(near=[(0.0, 0.0)], size=0.1, growth=1.3)
    d = np.array([0.0, 1.0, 2.5])
    assert np.allclose(r(np.column_stack([d, np.zeros(3)])), 0.1 + 0.3 * d)
    ring = Refine(near=shapely.Point(0, 0).buffer(1.0).exterior, size=0.2)
    assert np.allclose(ring(np.array([[3.0, 0.0]])), 0.2 + 0.2 * 2.0, atol=1e-3)


def test_callable_graded_to_growth():
    # A step from 0.05 to 1 at x = 1: graded, the field climbs with slope growth - 1 = 0.2.
    f = size_field(Sizing(lambda p: np.where(p[:, 0] < 1.0, 0.05, 1.0), growth=1.2), (0, 0, 4, 1))
    x = np.linspace(0.0, 4.0, 4001)
    v = f(np.column_stack([x, np.full_like(x, 0.5)]))
    # One element on, the size is at most growth times larger, up to the grid's step
    # where f itself jumps inside a grid cell (the module's docstring).
    ahead = f(np.column_stack([x + v, np.full_like(x, 0.5)]))
    step = f.grid.step
    assert (ahead / v).max() <= 1.2 + 0.2 * step / v[np.argmax(ahead / v)] + 1e-9
    assert (ahead / v)[x > 1.2].max() <= 1.2 + 1e-9  # away from the jump: exactly the growth
    assert v[x >= 3.9].min() < 1.0  # lowered near the step, still rising at x = 4
    assert np.allclose(v[x < 0.99], 0.05)


def test_constant_callable_gives_the_constant_mesh():
    a = cadquad.mesh(PLATE, size=0.5)
    b = cadquad.mesh(PLATE, size=lambda p: np.full(len(p), 0.5))
    assert len(a.quads) == len(b.quads)
    assert np.allclose(np.sort(a.points, axis=0), np.sort(b.points, axis=0))


@pytest.mark.parametrize("h", [1.0, 0.5, 0.25])
def test_kt_plate_size_field(h):
    size = kt_size(h)
    m = cadquad.mesh(PLATE, size=size)
    check_graded(m, size, PLATE, max_ratio=6.0 if h >= 1.0 else 3.0)
    # Graded: the edges at the hole are much shorter than those at the far corner.
    edge = np.hypot(*(m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]).T)
    mid = 0.5 * (m.points[m.edges[:, 0]] + m.points[m.edges[:, 1]])
    near = np.hypot(*mid.T) < 1.5
    far = np.hypot(*mid.T) > 8.0
    assert edge[near].mean() < 0.5 * edge[far].mean()
    assert np.isclose(m.area, PLATE.area, rtol=1e-9)


def test_refine_point_inside_square_and_sets():
    size = [0.5, Refine(near=[(2.0, 2.0)], size=0.05, growth=1.2)]
    sq = shapely.box(0, 0, 4, 4)
    m = cadquad.mesh([(0, 0), (4, 0), (4, 4), (0, 4)], size=size)  # convex: graded sizes go to pieces
    assert m.scheme == "pieces"
    check_graded(m, size, sq)
    assert set(m.point_sets) == {f"side_{i}" for i in range(4)}
    # The side sets still run along the whole side, graded or not.
    assert np.isclose(m.points[m.point_sets["side_0"], 0].min(), 0.0)
    assert np.isclose(m.points[m.point_sets["side_0"], 0].max(), 4.0)


def test_graded_tiny_units_scaled_back():
    # A region 2**-20 the size: meshed scaled by an exact power of two, the same mesh.
    s = 2.0**-20
    region = shapely.affinity.scale(PLATE, s, s, origin=(0, 0))
    big = kt_size(0.5)
    m = cadquad.mesh(region, size=lambda p: s * big(p / s))
    ref = cadquad.mesh(PLATE, size=big)
    assert len(m.quads) == len(ref.quads)
    assert np.array_equal(m.points, ref.points * s)
    # And in units that are no power of two: still every rule.
    t = 1e-6
    tiny = shapely.affinity.scale(PLATE, t, t, origin=(0, 0))
    size = Sizing(lambda p: t * big(p / t))
    m = cadquad.mesh(tiny, size=size)
    check_graded(m, size, tiny)


def test_graded_errors():
    with pytest.raises(ParameterError, match="cannot follow a graded size"):
        cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], size=kt_size(0.2), scheme="mapped")
    with pytest.raises(ParameterError, match="positive and finite"):
        cadquad.mesh(PLATE, size=lambda p: -np.ones(len(p)))
    with pytest.raises(ParameterError, match="one size per point"):
        cadquad.mesh(PLATE, size=lambda p: np.ones((len(p), 2)))
    with pytest.raises(ParameterError, match="growth must be at least 1"):
        Refine(near=(0, 0), size=0.1, growth=0.9)
    with pytest.raises(ParameterError, match="Refine size"):
        Refine(near=(0, 0), size=0.0)
    with pytest.raises(ParameterError, match="divisions or size"):
        cadquad.mesh(PLATE, size=kt_size(0.5), divisions=4)


@st.composite
def regions_and_fields(draw):
    w = draw(st.floats(2.0, 6.0))
    hgt = draw(st.floats(2.0, 6.0))
    outer = shapely.box(0, 0, w, hgt)
    kind = draw(st.sampled_from(["hole", "notch", "none"]))
    h = draw(st.floats(0.15, 0.6))
    fine = draw(st.floats(0.3, 1.0)) * h
    if kind == "hole":
        # Facets about the finest size long: every vertex is a node, so a hole faceted much
        # finer than the size forces its own count (up to 50 x the integral, docs/graded.md).
        r = draw(st.floats(0.3, 0.25 * min(w, hgt)))
        segs = max(3, math.ceil(0.5 * math.pi * r / fine))
        region = outer.difference(shapely.Point(0.5 * w, 0.5 * hgt).buffer(r, quad_segs=segs))
    elif kind == "notch":
        region = outer.difference(shapely.box(0.5 * w, 0.5 * hgt, w + 1, hgt + 1))
    else:
        region = outer
    growth = draw(st.floats(1.1, 1.6))
    px, py = draw(st.floats(0, w)), draw(st.floats(0, hgt))
    if draw(st.booleans()):
        size = [h, Refine(near=[(px, py)], size=fine, growth=growth)]
    else:
        size = Sizing(lambda p: fine + (h - fine) * np.abs(np.sin(p[:, 0] + p[:, 1])), growth=growth)
    return region, size


#: The count over the integral of 1/size^2 that graded meshes keep. Measured on 300 seeded
#: cases of this strategy: median 2.5 (3.0 with a hole), 90th percentile 2.9 (4.3), at most
#: 6.2 (7.7): the quadtree's power-of-two levels and, near a hole, the pieces grading down
#: to its facets (the shortfall docs/graded.md reports against the issue's "close to").
MAX_COUNT_RATIO = 10.0


@settings(max_examples=12, deadline=None, derandomize=True)
@given(regions_and_fields())
def test_random_graded_regions(case):
    region, size = case
    m = cadquad.mesh(region, size=size)
    check_graded(m, size, region, max_ratio=MAX_COUNT_RATIO)
