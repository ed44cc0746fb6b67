"""Graded meshes that do not over-refine (issue 14): the uniform zone far from a
``Refine`` keeps edges near its size, and the count follows the integral of ``1 / size^2``.

Before the fix, the rounds adding nodes to a face stopped when the pieces' centres (one
kind of added node) outnumbered the previous round's edge midpoints (another kind), and
the whole face was meshed again with a lattice 0.85 times finer: at far size 0.25 the far
zone came out at 0.71 of the size, 2.4 times the integral.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.domains.sizing import EDGE_SLACK, Refine, size_field
from cadquad.schemes.pieces.region import edge_size_ratio, graded_count

W, R = 10.0, 1.0


def _plate_refine(h: float, k: float = 16.0) -> tuple[cadquad.QuadMesh, shapely.Polygon, list]:
    """The quarter plate of ``benchmarks/kt_plate.py``: ``h`` far away, ``h / k`` at the hole."""
    n = max(4, int(np.ceil((0.5 * np.pi * R) / (2.0 * h / k))))
    t = np.linspace(0.0, 0.5 * np.pi, n + 1)
    arc = list(zip(R * np.cos(t), R * np.sin(t), strict=True))
    region = shapely.Polygon([*arc, (0.0, W), (W, W), (W, 0.0)][::-1])
    size = [h, Refine(near=shapely.LineString(arc), size=h / k, growth=1.2)]
    return cadquad.mesh(region, size=size), region, size


@pytest.mark.parametrize("h", [0.25, 0.35])
def test_far_zone_edges_near_the_size(h):
    m, region, size = _plate_refine(h)
    m.validate()
    field = size_field(size, region.bounds)
    ratio = edge_size_ratio(m.points, m.edges, field)
    assert ratio.max() <= EDGE_SLACK
    mid = m.points[m.edges].mean(axis=1)
    # Where the size is the far size h (the Refine reaches h 1.2 from the hole) and away
    # from the outline's layer.
    far = (np.hypot(*mid.T) > 4.0) & (mid.max(axis=1) < W - 2.0 * h)
    median = float(np.median(ratio[far]))
    assert median >= 0.85, f"the far zone's edges are at a median {median:.3f} of the size"
    count = len(m.quads) / graded_count(region, field)
    assert count <= 1.8, f"{len(m.quads)} quads, {count:.2f} times the integral of 1/size^2"


def test_count_grows_as_the_far_size_falls():
    ratios, counts = [], []
    for h in (0.35, 0.25, 0.18):
        m, region, size = _plate_refine(h)
        counts.append(len(m.quads))
        ratios.append(len(m.quads) / graded_count(region, size_field(size, region.bounds)))
    assert counts[0] < counts[1] < counts[2], counts
    # Quads per unit of the integral stay within a band, not 2.4 at one size and 1.4 at
    # the next.
    assert max(ratios) / min(ratios) <= 1.3, ratios


def _holed_plate(seed: int) -> tuple[shapely.Polygon, list | object]:
    """A seeded rectangle with one or two round holes, each faceted at about twice the size
    asked for there, sized by ``Refine`` near the first hole (even seeds) or by a callable
    rising across the plate (odd seeds)."""
    rng = np.random.default_rng(seed)
    w, hgt = rng.uniform(6.0, 10.0), rng.uniform(4.0, 7.0)
    h = float(rng.uniform(0.3, 0.5))
    holes = []
    for j in range(1 + seed % 2):
        r = rng.uniform(0.4, 0.9)
        c = (rng.uniform(r + 0.6, w - r - 0.6), rng.uniform(r + 0.6, hgt - r - 0.6))
        local = h / 8.0 if seed % 2 == 0 and j == 0 else h * (0.3 + 0.7 * (c[0] - r) / w)
        t = np.linspace(0.0, 2.0 * np.pi, max(6, int(np.ceil(np.pi * r / local))), endpoint=False)
        hole = shapely.Polygon(np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)]))
        if all(hole.distance(o) > 0.3 for o in holes):
            holes.append(hole)
    region = shapely.box(0.0, 0.0, w, hgt).difference(shapely.union_all(holes))
    if seed % 2 == 0:
        return region, [h, Refine(near=holes[0].exterior, size=h / 8.0, growth=1.2)]
    return region, lambda p: h * (0.3 + 0.7 * np.clip(p[:, 0] / w, 0.0, 1.0))


def test_half_levels_and_the_cell_allowance_lower_the_count():
    """The quadtree's sqrt 2 steps and cells up to ``graded_cell`` sizes (issue 14): fewer
    quads than the old quadtree (steps of 2, cells up to the size itself, the same
    parameters otherwise) on every plate, by 8 % or more on average, and every edge still
    within the promise."""
    from dataclasses import replace

    from cadquad.domains.region import as_region
    from cadquad.schemes.pieces.params import DEFAULT
    from cadquad.schemes.pieces.region import mesh_pieces

    old = replace(DEFAULT, graded_cell=1.0, graded_stretch=1.0, half_levels=False)
    falls = []
    for seed in range(6):
        region, size = _holed_plate(seed)
        field = size_field(size, region.bounds)
        counts = []
        for params in (old, DEFAULT):
            m = mesh_pieces(as_region(region), size=size, params=params)
            m.validate()
            ratio = edge_size_ratio(m.points, m.edges, field)
            assert ratio.max() <= EDGE_SLACK, (seed, float(ratio.max()))
            counts.append(len(m.quads) / graded_count(region, field))
        assert counts[1] < counts[0], (seed, counts)
        falls.append(counts[1] / counts[0])
    assert float(np.mean(falls)) <= 0.92, falls
