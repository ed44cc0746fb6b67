"""The topological clean-up (:mod:`cadquad.kernels.cleanup`).

Each operation on a small mesh made from a regular grid by its inverse (the clean-up must
give the grid back); on seeded random pieces meshes the invariants: the valence deviation
does not rise (and drops on most), every quad strictly convex, conforming, the area and
the boundary (nodes, coordinates and edges) unchanged, no new edge over the cap; and the
pieces pipeline with ``PiecesParams.cleanup`` on validates.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from cadquad.domains.region import as_region
from cadquad.kernels.cleanup import clean_region, cleanup, irregular
from cadquad.kernels.geometry import quad_areas, scaled_jacobian
from cadquad.kernels.topology import boundary_edges, edge_table
from cadquad.schemes.pieces.params import DEFAULT
from cadquad.schemes.pieces.region import mesh_pieces

#: The pieces without the steps after smoothing (the clean-up alone is what is tested).
PLAIN = replace(DEFAULT, cleanup=False, repair=False, resmooth=None)


def grid(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """A regular grid of nx x ny unit quads; node (i, j) is ``j * (nx + 1) + i``."""
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0))
    p = np.column_stack([x.ravel(), y.ravel()])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    return p, np.column_stack([a, a + 1, a + nx + 2, a + nx + 1])


def node(i: int, j: int, nx: int) -> int:
    return j * (nx + 1) + i


def boundary_mask(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    keep = np.zeros(len(p), dtype=bool)
    keep[boundary_edges(q, len(p)).ravel()] = True
    return keep


def deviation(p: np.ndarray, q: np.ndarray) -> int:
    """Sum of |valence - 4| over the interior nodes."""
    v = np.bincount(q.ravel(), minlength=len(p))
    inside = ~boundary_mask(p, q) & (v > 0)
    return int(np.abs(v[inside] - 4).sum())


def assert_regular_grid(p, q, nx, ny):
    assert len(q) == nx * ny
    assert len(p) == (nx + 1) * (ny + 1)
    assert irregular(q, len(p), boundary_mask(p, q)) == 0
    assert (scaled_jacobian(p[q]) > 0).all()
    assert quad_areas(p, q).sum() == pytest.approx(nx * ny)


def two_triangles():
    """Grid 4 x 4; the 2 x 2 block about its centre re-made as two triangles (SW, NE, NW)
    and (NE, SW, SE), each split in three quads at its centre (nodes 25 and 26): the
    centres in three quads, SW and NE in five."""
    p, q = grid(4, 4)
    sw, ne, nw, se = (node(i, j, 4) for i, j in ((1, 1), (3, 3), (1, 3), (3, 1)))
    m, n_, w, s, e = (node(i, j, 4) for i, j in ((2, 2), (2, 3), (1, 2), (2, 1), (3, 2)))
    c1, c2 = len(p), len(p) + 1
    p = np.vstack([p, [5 / 3, 7 / 3], [7 / 3, 5 / 3]])
    block = np.isin(q, [m]).any(axis=1)
    tri = [[sw, m, c1, w], [ne, n_, c1, m], [nw, w, c1, n_], [ne, m, c2, e], [sw, s, c2, m], [se, e, c2, s]]
    return p, np.vstack([q[~block], tri])


def test_regular_grid_is_left_alone():
    p, q = grid(4, 4)
    p2, q2 = cleanup(p, q, boundary_mask(p, q))
    assert np.array_equal(p2, p) and np.array_equal(q2, q)


def test_swap_undoes_a_swapped_edge():
    # Grid 5 x 5; the edge X-Y between two quads turned to the hexagon's diagonal
    # (2,1)-(3,3): X and Y in three quads, (2,1) and (3,3) in five. X and Y moved off
    # the lines the swapped quads would otherwise be flat on.
    p, q = grid(5, 5)
    x, y = node(2, 2, 5), node(3, 2, 5)
    above = np.flatnonzero((q == x).any(axis=1) & (q == y).any(axis=1) & (p[q][:, :, 1].max(axis=1) > 2.5))[0]
    below = np.flatnonzero((q == x).any(axis=1) & (q == y).any(axis=1) & (p[q][:, :, 1].min(axis=1) < 1.5))[0]
    s, t, u, w = node(2, 1, 5), node(3, 1, 5), node(3, 3, 5), node(2, 3, 5)
    q = q.copy()
    q[below], q[above] = [s, t, y, u], [u, w, x, s]
    p = p.copy()
    p[x], p[y] = (1.7, 2.0), (3.3, 2.0)
    assert (scaled_jacobian(p[q]) > 0).all()
    assert irregular(q, len(p), boundary_mask(p, q)) == 4
    p2, q2 = cleanup(p, q, boundary_mask(p, q))
    assert_regular_grid(p2, q2, 5, 5)
    assert np.array_equal(p2, p)  # a swap moves no node


def test_collapse_undoes_a_split_node():
    # Grid 4 x 4; its centre node split in two (p0 below, p2 above) by a new quad
    # (p0, E, p2, W): p0 and p2 in three quads, E and W in five.
    p, q = grid(4, 4)
    c, e, w = node(2, 2, 4), node(3, 2, 4), node(1, 2, 4)
    p2_node = len(p)
    p = np.vstack([p, [2.0, 2.3]])
    p[c] = (2.0, 1.7)
    upper = (q == c).any(axis=1) & (p[q][:, :, 1].max(axis=1) > 2.5)
    q = q.copy()
    q[upper] = np.where(q[upper] == c, p2_node, q[upper])
    q = np.vstack([q, [c, e, p2_node, w]])
    assert (scaled_jacobian(p[q]) > 0).all()
    assert irregular(q, len(p), boundary_mask(p, q)) == 4
    out_p, out_q = cleanup(p, q, boundary_mask(p, q))
    assert_regular_grid(out_p, out_q, 4, 4)


def test_pair_merge_undoes_two_split_triangles():
    p, q = two_triangles()
    assert (scaled_jacobian(p[q]) > 0).all()
    assert irregular(q, len(p), boundary_mask(p, q)) == 4
    out_p, out_q = cleanup(p, q, boundary_mask(p, q))
    assert_regular_grid(out_p, out_q, 4, 4)


def test_doublet_goes():
    # Grid 3 x 3; its middle quad cut in two at a node d in two quads only (one of its
    # corners reflex: a doublet can never be in two convex quads).
    p, q = grid(3, 3)
    a, x, b, y = node(1, 1, 3), node(2, 1, 3), node(2, 2, 3), node(1, 2, 3)
    middle = np.flatnonzero((q == a).any(axis=1) & (q == b).any(axis=1))[0]
    d = len(p)
    p = np.vstack([p, [1.4, 1.6]])
    q = np.vstack([np.delete(q, middle, axis=0), [[d, a, x, b], [d, b, y, a]]])
    out_p, out_q = cleanup(p, q, boundary_mask(p, q))
    assert_regular_grid(out_p, out_q, 3, 3)


def test_nothing_kept_is_moved_or_removed():
    # The pair-merge case with a triangle's centre (or the middle node) kept: the merge
    # would remove it, so nothing happens.
    for kept in (25, node(2, 2, 4)):
        p, q = two_triangles()
        keep = boundary_mask(p, q)
        keep[kept] = True
        p2, q2 = cleanup(p, q, keep)
        assert np.array_equal(p2, p) and np.array_equal(q2, q)


def random_pieces(seed: int):
    """A pieces mesh (the clean-up off) of a random plate with holes."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(6, 10), rng.uniform(4, 7)
    region = shapely.box(0, 0, w, h)
    for _ in range(rng.integers(1, 4)):
        r = rng.uniform(0.4, 1.0)
        centre = rng.uniform([r + 0.5, r + 0.5], [w - r - 0.5, h - r - 0.5])
        region = region.difference(shapely.Point(*centre).buffer(r, quad_segs=int(rng.integers(4, 12))))
    size = float(rng.uniform(0.25, 0.6))
    m = mesh_pieces(as_region(region), size=size, params=PLAIN)  # raw pieces for the clean-up to work on
    return m, size


@pytest.mark.parametrize("seed", range(8))
def test_random_pieces_meshes_keep_every_invariant(seed):
    m, size = random_pieces(seed)
    p, q = np.asarray(m.points), np.asarray(m.quads)
    keep = boundary_mask(p, q)
    longest = float(np.hypot(*(p[q] - p[np.roll(q, -1, axis=1)]).transpose(2, 0, 1)).max())
    cap = max(size, longest)
    p2, q2 = cleanup(p, q, keep, cap)
    n_keep = int(keep.sum())
    # The kept nodes come first in their order (they were the boundary): same coordinates.
    assert np.array_equal(p2[boundary_mask(p2, q2)], p[keep])
    old_b = {tuple(sorted(map(tuple, p[e]))) for e in boundary_edges(q, len(p))}
    new_b = {tuple(sorted(map(tuple, p2[e]))) for e in boundary_edges(q2, len(p2))}
    assert old_b == new_b and int(boundary_mask(p2, q2).sum()) == n_keep
    assert (scaled_jacobian(p2[q2]) > 0).all()
    _, count = edge_table(q2, len(p2))
    assert count.max() == 2  # conforming: no edge in three quads
    assert np.bincount(q2.ravel(), minlength=len(p2)).min() > 0  # no unused node
    assert quad_areas(p2, q2).sum() == pytest.approx(quad_areas(p, q).sum(), rel=1e-12)
    edges = np.hypot(*(p2[q2] - p2[np.roll(q2, -1, axis=1)]).transpose(2, 0, 1))
    assert edges.max() <= cap * (1 + 1e-9)
    assert deviation(p2, q2) <= deviation(p, q)
    assert irregular(q2, len(p2), boundary_mask(p2, q2)) <= irregular(q, len(p), keep)


def test_random_pieces_meshes_lose_irregular_nodes():
    # Not every mesh need have a 3-3 pair with a 5 beside it, but most have several.
    drops = []
    for seed in range(8):
        m, size = random_pieces(seed)
        p, q = np.asarray(m.points), np.asarray(m.quads)
        keep = boundary_mask(p, q)
        p2, q2 = cleanup(p, q, keep, size)
        drops.append(deviation(p, q) - deviation(p2, q2))
    assert sum(d > 0 for d in drops) >= 6, drops


def test_cap_is_kept():
    # The pair-merge case with a cap shorter than the new node's edges would be (1 long
    # after the merge): nothing happens.
    p, q = two_triangles()
    p2, q2 = cleanup(p, q, boundary_mask(p, q), 0.99)
    assert len(q2) == len(q)


@pytest.mark.parametrize("sweeps", [0, 5])
def test_clean_region_keeps_the_outside(sweeps):
    m, size = random_pieces(3)
    p, q = np.asarray(m.points, dtype=float).copy(), np.asarray(m.quads)
    keep = boundary_mask(p, q)
    order = np.argsort(~keep, kind="stable")  # the boundary nodes first, as the pieces number them
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    p, q = p[order], rank[q]
    n_keep = int(keep.sum())
    # The region: the quads right of the middle, numbered last.
    right = p[q].mean(axis=1)[:, 0] > np.median(p[:, 0])
    q = np.concatenate([q[~right], q[right]])
    region = np.arange(int((~right).sum()), len(q))
    outside = q[: len(q) - len(region)]
    p2, q2, r2 = clean_region(p, q, region, n_keep, size, sweeps=sweeps)
    # The quads outside, their nodes where they were (the interface too, smoothed or not).
    assert np.array_equal(p2[q2[: len(outside)]], p[outside])
    assert np.array_equal(p2[:n_keep], p[:n_keep])
    assert np.array_equal(r2, np.arange(len(outside), len(q2)))
    assert len(q2) < len(q)  # something was done
    _, count = edge_table(q2, len(p2))
    assert count.max() == 2
    assert (scaled_jacobian(p2[q2]) > 0).all()
    assert quad_areas(p2, q2).sum() == pytest.approx(quad_areas(p, q).sum(), rel=1e-12)


def test_the_pipeline_with_cleanup_validates_and_loses_irregular_nodes():
    plate = shapely.box(0, 0, 10, 6).difference(shapely.Point(3, 3).buffer(1.0, quad_segs=16))
    plate = plate.difference(shapely.Point(7, 3).buffer(1.5, quad_segs=16))
    off = mesh_pieces(as_region(plate), size=0.4, params=PLAIN)
    on = mesh_pieces(as_region(plate), size=0.4, params=replace(PLAIN, cleanup=True))
    on.validate()
    assert len(on.quads) < len(off.quads)
    assert irregular(on.quads, len(on.points), np.unique(on.boundary_edges)) < irregular(
        off.quads, len(off.points), np.unique(off.boundary_edges)
    )
    assert np.hypot(*(on.points[on.edges[:, 0]] - on.points[on.edges[:, 1]]).T).max() <= 0.4 * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_no_operation_goes_below_the_floor(seed):
    # The floor at the mesh's worst: the worst does not fall, and what is done is done
    # at that floor or above (min_sj alone lets a quad of 0.8 become one of 0.1).
    m, size = random_pieces(seed)
    p, q = np.asarray(m.points), np.asarray(m.quads)
    keep = boundary_mask(p, q)
    floor = float(scaled_jacobian(p[q]).min())
    p2, q2 = cleanup(p, q, keep, size, floor=floor)
    assert scaled_jacobian(p2[q2]).min() >= floor
    # A floor above the worst: every quad the clean-up made is at it or above.
    high = floor + 0.5 * (1 - floor)
    p3, q3 = cleanup(p, q, keep, size, floor=high)
    made = ~np.isin(
        np.sort(np.round(p3[q3], 12).reshape(len(q3), -1), axis=1).view([("", float)] * 8).ravel(),
        np.sort(np.round(p[q], 12).reshape(len(q), -1), axis=1).view([("", float)] * 8).ravel(),
    )
    assert (scaled_jacobian(p3[q3])[made] >= high).all()


def random_plate(seed: int) -> tuple[shapely.Polygon, float]:
    """A random plate with round and slot-like holes and a random size (issue 14's check:
    the clean-up must not lower the worst quad of such a plate)."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(20, 80, 2)
    plate = shapely.box(0, 0, w, h)
    for _ in range(rng.integers(1, 8)):
        r = rng.uniform(1, 6)
        c = rng.uniform(0.1, 0.9, 2) * [w, h]
        if rng.random() < 0.6:
            hole = shapely.Point(*c).buffer(r, quad_segs=int(rng.integers(4, 16)))
        else:
            box = shapely.box(c[0] - r, c[1] - r / 2, c[0] + r, c[1] + r / 2)
            hole = shapely.affinity.rotate(box, rng.uniform(0, 180))
        cut = plate.difference(hole)
        # Only holes that stay holes: not touching the outline nor another hole.
        if cut.geom_type == "Polygon" and len(cut.interiors) == len(plate.interiors) + 1:
            if cut.exterior.equals(plate.exterior):
                plate = cut
    return plate, float(np.hypot(w, h) / np.exp(rng.uniform(np.log(8), np.log(40))))


@pytest.mark.parametrize("seed", range(20))
def test_the_worst_quad_never_falls_with_cleanup(seed):
    # The old clean-up (operations down to 0.1, then the worst quads raised) lowered the
    # worst on 5 of these 20 plates (seeds 9, 13, 15, 18, 19; by up to 0.02), 30 of 120.
    plate, size = random_plate(seed)
    off = mesh_pieces(as_region(plate), size=size, params=PLAIN)
    on = mesh_pieces(as_region(plate), size=size, params=replace(PLAIN, cleanup=True))
    on.validate()
    # To rounding: the floor is taken in the face's unit coordinates, the result in the
    # caller's (the same quads' values differ in the 15th digit).
    worst_on, worst_off = (scaled_jacobian(m.points[m.quads]).min() for m in (on, off))
    assert worst_on >= worst_off - 1e-12
