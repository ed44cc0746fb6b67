"""The sized O-grid whose ring steps its counts down (``cadquad/schemes/mapped/ring.py``,
``ogrid@bands+transitions``, off by default: ``ring.BANDS``): on seeded random
many-sided polygons its grid is all quads, conforming, strictly convex, within the
size, every polygon vertex a node, with fewer quads than its tied counts; and with the
layout on, ``cadquad.mesh`` keeps every invariant and its floors (a rescue)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from test_mapped_transition import _polygon, sized_checked

import cadquad
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.mapped import grid, ring, transition
from cadquad.schemes.mapped.layouts import Layout

from helpers import check_mesh


def _band_layout(v: np.ndarray, h: float) -> Layout | None:
    return ring.banded_ogrid(v, v.mean(axis=0), h)


def _grid_mesh(lay: Layout, v: np.ndarray) -> cadquad.QuadMesh:
    pts, quads = grid.refine_layout(lay)
    return cadquad.QuadMesh(points=pts, quads=quads, polygon=v)


@pytest.mark.parametrize("seed", range(6))
def test_the_band_grid_is_valid_within_the_size_and_needs_fewer_quads_than_tied(seed):
    rng = np.random.default_rng(300 + seed)
    made = 0
    for _ in range(6):  # a loop over random polygons
        v = _polygon("many", rng)
        area = shapely.Polygon(v).area
        h = math.sqrt(area / float(np.exp(rng.uniform(np.log(30), np.log(1500)))))
        lay = _band_layout(v, h)
        if lay is None:
            continue
        made += 1
        m = _grid_mesh(lay, v)
        m.validate()
        check_mesh(m, v)
        assert grid._valid(m.points, m.quads, area)
        assert len(m.quads) == grid.layout_counts(lay)[1]
        assert len(m.quads) < grid.layout_counts(lay.untransitioned())[1]  # it saves quads
        # The grid as built (before the size loop of cadquad.mesh tightens h, as for every
        # mapped grid): edges measured up to 1.63 h on these 36 polygons (the outer ring's
        # transfinite rows between a chain's bulge and the ring side's uneven nodes).
        ends = m.points[m.edges]
        assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= 1.75 * h
        # Every polygon vertex a node of the grid.
        assert np.hypot(*(m.points[None, :, :] - v[:, None, :]).transpose(2, 0, 1)).min(axis=1).max() < 1e-9
        # The band: each block side of its ring side's parity, at most twice finer.
        for j in range(4):  # a loop over the band's patches
            q0, r0, r1, q1 = lay.patches[4 + j]
            n, mm = lay.count[(r0, r1)], lay.count[(q0, q1)]
            assert mm <= n <= ring.BAND_RATIO * mm and (n - mm) % 2 == 0
            assert lay.count[(q0, r0)] == 1
    assert made >= 4  # most many-sided polygons have one


def test_band_rows_keep_templates_out_of_their_end_cells():
    for fine, coarse in ((9, 5), (14, 8), (20, 11), (7, 5), (16, 8), (40, 21)):
        t = transition.templates(fine, coarse, inset=True)
        assert int(t.sum()) == (fine - coarse) // 2
        assert not t[0] and not t[-1]
        if (fine - coarse) // 2 <= (coarse - 2) // 2:
            assert not np.any(t[1:] & t[:-1])  # never two side by side
    assert transition.templates(16, 8)[0]  # the default row may start with one (its meshes unchanged)


def test_the_band_corners_are_on_the_boundary_in_order():
    rng = np.random.default_rng(5)
    v = _polygon("many", rng)
    p = v.mean(axis=0)
    for turn in ring.TURNS:
        got = ring.ring_corners(v, p, ring.RING_DEPTH, turn)
        assert got is not None
        at, q = got
        assert np.all(np.diff(at) > 0) and at[-1] < shapely.Polygon(v).length
        inside = shapely.Polygon(v)
        assert all(inside.contains(shapely.Point(x)) for x in q)
        # Q at the ring's depth from the boundary.
        depth = ring.RING_DEPTH * inside.exterior.distance(shapely.Point(p))
        assert np.allclose([inside.exterior.distance(shapely.Point(x)) for x in q], depth, rtol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_with_the_bands_on_meshes_keep_every_invariant_and_only_rescues_change(seed, monkeypatch):
    rng = np.random.default_rng(40 + seed)
    for _ in range(4):  # a loop over random polygons
        v = _polygon("many", rng)
        state = rng.bit_generator.state
        monkeypatch.setattr(ring, "BANDS", True)
        m, h = sized_checked(v, rng)
        if m.scheme != "mapped":  # a fallback, recorded
            assert m.info.fallbacks and m.info.fallbacks[-1].to_scheme == m.scheme
        band = m.info.subregions and len(m.info.subregions) == 9 and m.info.layout == "ogrid+transitions"
        if band:  # taken as a rescue: on its floor
            assert scaled_jacobian(m.points[m.quads]).min() >= grid.TRANSITION_MIN_SJ - 1e-9
        monkeypatch.setattr(ring, "BANDS", False)
        rng.bit_generator.state = state
        off, _ = sized_checked(v, rng)
        if not band:  # the layout only rescues: any other mesh is the one without it
            assert off.scheme == m.scheme and np.array_equal(off.quads, m.quads)
            assert np.array_equal(off.points, m.points)
