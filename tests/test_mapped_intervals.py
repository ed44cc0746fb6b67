"""Interval assignment for scheme="mapped": the solver on hand-made layouts, and sized mapped
meshes on random convex polygons (every invariant, the size met, the count bounded, every
fallback recorded)."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import cadquad
from cadquad._base.tolerance import TOL
from cadquad.api import FALLBACKS, MAPPED_BLOWUP
from cadquad.schemes.mapped.intervals import assign, needed
from cadquad.schemes.mapped.layouts import Layout, layouts

from helpers import assert_no_worse_than_the_pieces, check_mesh


def _poly(*pts):
    return np.array(pts, dtype=float)


def _sides(d):
    out = {}
    for (a, b), p in d.items():
        out[(a, b)] = _poly(*p)
        out[(b, a)] = out[(a, b)][::-1]
    return out


def test_needed_counts_each_segment_of_a_chain():
    # 0.9 and 2.1 long with h = 1: one and three pieces, not ceil(3.0) = 3 for the whole.
    assert needed(_poly((0, 0), (0.9, 0), (3.0, 0)), 1.0) == 4
    assert needed(_poly((0, 0), (2.0, 0)), 1.0) == 2  # a whole multiple: no extra piece


def test_two_patches_tie_their_counts_through_the_shared_side():
    # Two unit squares side by side, then a 1 x 3 strip on top of the right one: the
    # strip's height (3) must reach the left square through the shared sides.
    sides = _sides(
        {
            (0, 1): [(0, 0), (1, 0)],
            (1, 2): [(1, 0), (2, 0)],
            (0, 3): [(0, 0), (0, 1)],
            (1, 4): [(1, 0), (1, 1)],
            (2, 5): [(2, 0), (2, 1)],
            (3, 4): [(0, 1), (1, 1)],
            (4, 5): [(1, 1), (2, 1)],
            (4, 6): [(1, 1), (1, 4)],
            (5, 7): [(2, 1), (2, 4)],
            (6, 7): [(1, 4), (2, 4)],
        }
    )
    lay = Layout("hand", sides=sides, patches=[(0, 1, 4, 3), (1, 2, 5, 4), (4, 5, 7, 6)])
    n = assign(lay.sides, lay.constraints(), 0.5)
    assert n[(4, 6)] == n[(5, 7)] == 6  # the strip: 3 / 0.5
    assert n[(0, 3)] == n[(1, 4)] == n[(2, 5)] == 2  # the squares' heights stay their own
    assert n[(0, 1)] == n[(3, 4)] == 2
    assert n[(1, 2)] == n[(4, 5)] == n[(6, 7)] == 2  # the right column ties its widths
    for left, right in lay.constraints():
        assert sum(n[k] for k in left) == sum(n[k] for k in right)


def test_a_composite_side_is_met_by_the_sum_of_its_parts():
    # A 4 x 1 block whose top is made of two sides (0.5 and 3.5 long) meeting at corner 4:
    # the bottom needs 8 pieces at h = 0.5; the parts need 1 and 7, so they sum to 8.
    sides = _sides(
        {
            (0, 1): [(0, 0), (4, 0)],
            (1, 2): [(4, 0), (4, 1)],
            (3, 4): [(0, 1), (0.5, 1)],
            (4, 2): [(0.5, 1), (4, 1)],
            (0, 3): [(0, 0), (0, 1)],
        }
    )
    lay = Layout("hand", sides=sides, patches=[(0, 1, 2, 3)])
    lay.join([3, 4, 2])
    n = assign(lay.sides, lay.constraints(), 0.5)
    assert n[(0, 1)] == 8 and n[(3, 4)] + n[(4, 2)] == 8
    assert n[(3, 4)] >= 1 and n[(4, 2)] >= 7
    # A longer bottom (12 pieces) forces the parts up; the long part takes the extra
    # (its pieces stay closest to h), the short one keeps its own count.
    sides[(0, 1)] = _poly((0, 0), (6, 0))
    sides[(1, 0)] = sides[(0, 1)][::-1]
    n = assign(lay.sides, lay.constraints(), 0.5)
    assert n[(0, 1)] == 12 and (n[(3, 4)], n[(4, 2)]) == (1, 11)


def test_minimum_raises_a_side_and_its_ties():
    sides = _sides(
        {
            (0, 1): [(0, 0), (1, 0)],
            (1, 2): [(1, 0), (1, 1)],
            (3, 2): [(0, 1), (1, 1)],
            (0, 3): [(0, 0), (0, 1)],
        }
    )
    lay = Layout("hand", sides=sides, patches=[(0, 1, 2, 3)])
    n = assign(lay.sides, lay.constraints(), 1.0, {(1, 0): 5})
    assert n[(0, 1)] == n[(3, 2)] == 5 and n[(1, 2)] == 1


@pytest.mark.parametrize("name", ["six_sided", "eight_sided", "moin", "equilateral_triangle"])
def test_every_sized_layout_meets_its_constraints_and_the_size(name):
    v = np.asarray(cadquad.models.load(name).vertices, dtype=float)
    area = shapely.Polygon(v).area
    h = math.sqrt(area / 400)
    for lay in layouts(v, [v.mean(axis=0)], h, sized=True):
        for left, right in lay.constraints():
            assert sum(lay.count[k] for k in left) == sum(lay.count[k] for k in right), lay.name
        for key, poly in lay.sides.items():
            assert lay.count[key] >= needed(poly, h), (lay.name, key)


@pytest.mark.parametrize("name", ["moin", "six_sided", "seven_sided"])
def test_sized_default_on_models_that_fell_back_before_is_mapped(name):
    # These ended "pieces" (too-fine) before interval assignment at about 3000 x area / h^2.
    v = np.asarray(cadquad.models.load(name).vertices, dtype=float)
    h = math.sqrt(shapely.Polygon(v).area / 3000)
    m = cadquad.mesh(name, size=h)
    assert m.scheme == "mapped" and m.info.fallbacks == ()
    assert len(m.quads) <= MAPPED_BLOWUP * shapely.Polygon(v).area / h**2


def test_divisions_keep_every_patch_side_in_n():
    for name in ("six_sided", "eight_sided", "moin", "triangle"):
        for n in (2, 4, 8):
            m = cadquad.mesh(name, scheme="mapped", divisions=n)
            assert m.info.divisions == n
            assert len(m.quads) % (n * n) == 0  # every patch an n x n grid (the caps' block n x 2n)


@st.composite
def convex_polygons(draw):
    """Hulls of random points in a box of random aspect (down to 10:1), optionally with a
    vertex inserted exactly on a side (collinear), and a size from area / h^2 in [20, 600]."""
    k = draw(st.integers(5, 24))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    aspect = draw(st.sampled_from([1.0, 0.5, 0.2, 0.1]))
    xy = rng.uniform(0, 1, (k, 2)) * [1.0, aspect]
    hull = shapely.MultiPoint(xy).convex_hull
    v = np.asarray(hull.exterior.coords)[:-1]
    if draw(st.booleans()):
        v = np.insert(v, 1, 0.5 * (v[0] + v[1]), axis=0)
    area = hull.area
    per = draw(st.floats(20, 600))
    return v, math.sqrt(area / per)


@settings(derandomize=True)
@given(convex_polygons())
def test_sized_default_mesh_properties(case):
    v, h = case
    m = cadquad.mesh(v, size=h)
    m.validate()
    check_mesh(m, v)
    assert m.quads.shape[1] == 4 and m.triangles6 is None
    ends = m.points[m.edges]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= h * (1 + TOL.size)
    rules = {f.why.split("(")[-1].split(":")[0] for f in m.info.fallbacks}
    assert rules <= set(FALLBACKS)
    if m.scheme == "mapped":
        if m.info.decisions:  # over the cap, kept: no worse than the pieces' mesh
            assert m.info.fallbacks == ()
            assert_no_worse_than_the_pieces(m, cadquad.mesh(v, size=h, scheme="pieces"))
        elif not m.info.fallbacks:  # the cap held: within MAPPED_BLOWUP x area / h^2
            assert len(m.quads) <= MAPPED_BLOWUP * shapely.Polygon(v).area / h**2 + 1e-9
    else:  # anything else was a recorded fallback, never silent
        assert m.info.fallbacks and m.info.fallbacks[0].from_scheme == "mapped"
