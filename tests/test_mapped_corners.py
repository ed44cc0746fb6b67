"""The sized mapped scheme's block with its corners at polygon vertices
(``cadquad/schemes/mapped/corners.py``): a rescue for polygons with no clearly sharp
vertices, where the quarter-point block's corners sit inside sides and always fold."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from test_mapped_transition import FAMILIES, _polygon, sized_checked

import cadquad
from cadquad._base.tolerance import TOL
from cadquad.api import MAPPED_BLOWUP
from cadquad.kernels.geometry import interior_angles, scaled_jacobian
from cadquad.schemes.mapped import grid, layouts
from cadquad.schemes.mapped.corners import CLEARLY_SHARP, vertex_corners

from helpers import check_mesh

# ``benchmarks/mapped_vs_blossom.py``'s hull-281 (seed 13): its fourth sharpest vertex is
# about 138 degrees, so the block's corners went to quarter points, three inside sides.
HULL = [
    [0.579071, 0.049453],
    [0.914378, 0.095069],
    [0.977125, 0.295993],
    [0.823462, 0.679075],
    [0.419812, 0.683406],
    [0.226310, 0.670980],
    [0.046898, 0.466964],
    [0.017499, 0.402996],
    [0.055297, 0.115846],
    [0.108974, 0.085446],
    [0.240201, 0.029682],
]
HULL_H = 0.1116242737012273


def _arc_positions(v: np.ndarray) -> np.ndarray:
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    return np.concatenate([[0.0], np.cumsum(seg)[:-1]])


def test_the_quarter_point_block_of_a_flat_cornered_polygon_never_has_a_valid_grid():
    v = np.asarray(HULL)
    lays = [lay for lay in layouts.layouts(v, [v.mean(axis=0)], HULL_H, sized=True) if lay is not None]
    block = next(lay for lay in lays if lay.name == "block").untransitioned()
    at_vertex = [np.hypot(*(v - c).T).min() < 1e-12 for c in block.corners]
    assert sum(at_vertex) == 1  # the sharpest vertex; the others inside sides
    pts, quads = grid.refine_layout(block)
    assert not grid._valid(pts, quads, shapely.Polygon(v).area)
    snapped = next(lay for lay in lays if lay.name == "block@vertices").untransitioned()
    assert all(np.hypot(*(v - c).T).min() < 1e-12 for c in snapped.corners)
    pts, quads = grid.refine_layout(snapped)
    assert grid._valid(pts, quads, shapely.Polygon(v).area)


def test_a_polygon_that_folded_is_mapped_at_its_vertices_and_no_worse_than_the_pieces(monkeypatch):
    area = shapely.Polygon(HULL).area
    m = cadquad.mesh(HULL, size=HULL_H)
    assert m.scheme == "mapped" and m.info.fallbacks == () and m.info.layout == "block"
    m.validate()
    check_mesh(m, HULL)
    assert len(m.quads) <= MAPPED_BLOWUP * area / HULL_H**2
    ends = m.points[m.edges]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= HULL_H * (1 + TOL.size)
    monkeypatch.setattr(grid, "VERTEX_BLOCK_MIN_SJ", (2.0, 2.0))  # no rescue: over the cap, as before
    before = cadquad.mesh(HULL, size=HULL_H)
    assert before.info.decisions or "too-fine" in before.info.fallbacks[0].why
    pieces = cadquad.mesh(HULL, size=HULL_H, scheme="pieces")
    sj, sj_pieces = (scaled_jacobian(x.points[x.quads]) for x in (m, pieces))
    assert sj.min() >= sj_pieces.min() and sj.mean() >= sj_pieces.mean()
    assert len(m.quads) <= len(pieces.quads)


@pytest.mark.parametrize("seed", range(6))
def test_vertex_corners_are_the_sharpest_vertex_in_each_quarter(seed):
    rng = np.random.default_rng(seed)
    for _ in range(10):
        v = _polygon(str(rng.choice(["round", "many", "hull"])), rng)
        angles, _ = interior_angles(v)
        s = vertex_corners(v, angles)
        if len(v) <= 4 or np.sort(angles)[3] < CLEARLY_SHARP:
            assert s is None
            continue
        if s is None:  # a window without a vertex
            continue
        pos = _arc_positions(v)
        idx = [int(np.argmin(np.abs(pos - si))) for si in s]
        assert np.allclose(pos[idx], s) and len(set(idx)) == 4
        assert int(np.argmin(angles)) in idx
        per = pos[-1] + np.hypot(*(v[0] - v[-1]))
        gaps = np.diff(np.r_[s, s[0] + per])
        assert gaps.max() < 0.5 * per + 1e-9  # one corner in each quarter's window


@pytest.mark.parametrize("family", FAMILIES)
def test_sized_meshes_with_the_vertex_block_keep_every_invariant(family, monkeypatch):
    # No floor: the block at vertices wherever it is valid and no tied layout is (most
    # round, many-sided and hull draws), so these meshes exercise it.
    monkeypatch.setattr(grid, "VERTEX_BLOCK_MIN_SJ", (0.0, 0.0))
    rng = np.random.default_rng(29 + FAMILIES.index(family))
    for _ in range(6):
        sized_checked(_polygon(family, rng), rng)


def test_without_its_floor_the_vertex_block_maps_polygons_the_pieces_had(monkeypatch):
    rng = np.random.default_rng(31)
    rescued = 0
    for _ in range(8):
        v = _polygon("round", rng)
        h = math.sqrt(shapely.Polygon(v).area / 300.0)
        monkeypatch.setattr(grid, "VERTEX_BLOCK_MIN_SJ", (2.0, 2.0))
        before = cadquad.mesh(v, size=h)
        monkeypatch.setattr(grid, "VERTEX_BLOCK_MIN_SJ", (0.0, 0.0))
        m = cadquad.mesh(v, size=h)
        if before.scheme == "pieces":
            rescued += m.scheme == "mapped" and m.info.layout == "block"
        monkeypatch.undo()
        if before.scheme == "mapped":  # at the floor, a mesh mapped before is left alone
            m = cadquad.mesh(v, size=h)
            assert np.array_equal(m.quads, before.quads) and np.array_equal(m.points, before.points)
    assert rescued
