"""The mapped grid's building made faster without changing a bit (session 29): the blocked
convexity check against the whole-array formula, the boundary ring from the layout against
list ranking, the blocked transfinite interpolation against its one-expression form, the
batched kites' counts against each layout's alone, and the blocked longest edge against the
edge table; on seeded random inputs, across block boundaries."""

import math

import numpy as np
import pytest

from cadquad._base.tolerance import TOL
from cadquad.kernels import convexity, topology
from cadquad.kernels.geometry import corner_cross, edge_lengths, interior_angles
from cadquad.quadmesh import QuadMesh
from cadquad.schemes.mapped import grid, layouts
from cadquad.schemes.mapped.kites import Chains, balanced_counts, kite_counts, kite_counts_many
from cadquad.schemes.mapped.transition import grid_quads, tfi
from cadquad.schemes.pieces.region import longest_edge


def _polygon(rng, k, aspect=1.0):
    t = np.unique(np.round(np.sort(rng.uniform(0, 2 * np.pi, k)), 6))
    return np.c_[np.cos(t), aspect * np.sin(t)] * rng.uniform(0.5, 20.0) + rng.uniform(-5, 5, 2)


def _area(v):
    return 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1])))


def _whole_array(xy):
    """The check as one expression on the whole array (what the blocks replace): the oracle."""
    cross = corner_cross(xy - xy[:, :1])
    ln = edge_lengths(xy)
    sine = np.abs(cross) / np.maximum(ln[:, [3, 0, 1, 2]] * ln, TOL.divisor)
    return (cross <= 0).any(axis=1) | (sine < TOL.corner_sine).any(axis=1), ln


@pytest.mark.parametrize("seed", range(6))
def test_blocked_convexity_is_the_whole_array_check(seed):
    rng = np.random.default_rng(900 + seed)
    for m in (
        1,
        7,
        convexity.BLOCK - 1,
        convexity.BLOCK,
        convexity.BLOCK + 1,
        int(rng.integers(2, 3 * convexity.BLOCK)),
    ):
        square = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
        xy = (square + rng.normal(scale=10 ** rng.uniform(-9, -0.5), size=(m, 4, 2))) * 10.0 ** rng.uniform(
            -100, 100
        )
        pick = rng.random(m)
        xy[pick < 0.02, 2] = xy[pick < 0.02, 1]  # a zero-length edge
        xy[(pick > 0.5) & (pick < 0.52)] *= [1.0, -1.0]  # clockwise
        with np.errstate(all="ignore"):
            want, ln = _whole_array(xy)
            got_ln = np.empty((m, 4))
            got = convexity.not_strictly_convex(xy, got_ln)
        if m > 100:  # both verdicts among them
            assert want.any() and not want.all()
        assert np.array_equal(got, want)
        assert got_ln.tobytes() == ln.tobytes()
        assert convexity.strictly_convex(xy) == (not want.any())


def _layouts_of(seed, n=4):
    rng = np.random.default_rng(300 + seed)
    for _ in range(n):
        v = _polygon(rng, int(rng.integers(3, 30)), float(rng.uniform(0.15, 1.0)))
        v = v - v.mean(axis=0)
        h = math.sqrt(_area(v) / float(np.exp(rng.uniform(np.log(30), np.log(3000)))))
        for lay in layouts.layouts(v, [np.zeros(2), 0.2 * v[0]], h, sized=True, relax_over=0.0):
            if lay is not None:
                yield v, lay
                yield v, lay.untransitioned()


@pytest.mark.parametrize("seed", range(6))
def test_the_boundary_from_the_layout_is_the_ring_list_ranking_finds(seed):
    names = set()
    for _, lay in _layouts_of(seed):
        pts, quads = grid.refine_layout(lay)
        assert np.array_equal(grid.boundary_nodes(lay), topology.boundary_ring(quads, len(pts)))
        names.add(lay.name.split("<")[0].split("@")[0])
    assert {"kites", "block"} <= names


def test_blocked_tfi_is_the_one_expression():
    rng = np.random.default_rng(11)
    for mu, mv in ((2, 2), (1, 6), (5, 1), (3, 9000), (9000, 3), (300, 200), (8193, 2)):
        xb, xt = rng.normal(size=(mu + 1, 2)), rng.normal(size=(mu + 1, 2))
        xl, xr = rng.normal(size=(mv + 1, 2)), rng.normal(size=(mv + 1, 2))
        r = (np.arange(1, mu) / mu)[None, :, None]
        s = (np.arange(1, mv) / mv)[:, None, None]
        want = (
            (1 - s) * xb[None, 1:-1]
            + s * xt[None, 1:-1]
            + (1 - r) * xl[1:-1, None]
            + r * xr[1:-1, None]
            - ((1 - r) * (1 - s) * xb[0] + r * (1 - s) * xb[-1] + r * s * xt[-1] + (1 - r) * s * xt[0])
        ).reshape(-1, 2)
        assert tfi(xb, xt, xl, xr).tobytes() == want.tobytes()
        out = np.full((len(want) + 2, 2), np.nan)
        tfi(xb, xt, xl, xr, out=out[1:-1])
        assert out[1:-1].tobytes() == want.tobytes() and np.isnan(out[[0, -1]]).all()
        ids = [np.arange(n) + 10 * j for j, n in enumerate((mu + 1, mu + 1, mv + 1, mv + 1))]
        q = grid_quads(*ids, first=100)
        g = np.empty((mv + 1, mu + 1), dtype=np.int64)
        g[0], g[-1], g[:, 0], g[:, -1] = ids
        g[1:-1, 1:-1] = np.arange(100, 100 + (mu - 1) * (mv - 1)).reshape(mv - 1, mu - 1)
        want_q = np.stack(
            [g[:-1, :-1].ravel(), g[:-1, 1:].ravel(), g[1:, 1:].ravel(), g[1:, :-1].ravel()], axis=1
        )
        assert np.array_equal(q, want_q)


@pytest.mark.parametrize("seed", range(6))
def test_batched_kite_counts_are_each_layouts_own(seed):
    rng = np.random.default_rng(500 + seed)
    v = _polygon(rng, int(rng.integers(3, 40)), float(rng.uniform(0.2, 1.0)))
    ch = Chains(v)
    angles, _ = interior_angles(v)
    h = math.sqrt(_area(v) / float(np.exp(rng.uniform(np.log(30), np.log(3000)))))
    kites = []
    for _ in range(int(rng.integers(1, 6))):
        sharp = np.flatnonzero(angles < rng.choice([125.0, 150.0, 179.0]))
        if len(sharp) < 3:
            sharp = np.arange(len(v))
        ends = [(ch.cum[i], ch.cum[sharp[(j + 1) % len(sharp)]]) for j, i in enumerate(sharp)]
        ends = [(s0, s1 + ch.per if s1 <= s0 else s1) for s0, s1 in ends]
        xs = [s0 + (s1 - s0) * float(rng.uniform(0.2, 0.8)) for s0, s1 in ends]
        kites.append((v.mean(axis=0) + rng.uniform(-0.2, 0.2, 2) * math.sqrt(_area(v)), sharp, xs, ends))
    together = kite_counts_many(ch, [k[:3] for k in kites], h)
    for (p, sharp, xs, _), got in zip(kites, together, strict=True):
        alone = kite_counts(ch, p, sharp, xs, h)
        assert (got is None) == (alone is None)
        if got is None:
            continue
        assert got.s.tolist() == alone.s.tolist() and got.x.tobytes() == alone.x.tobytes()
        assert (got.quads, got.shape, got.widths.tolist()) == (
            alone.quads,
            alone.shape,
            alone.widths.tolist(),
        )
        for part in ("first", "last"):
            (a, na), (b, nb) = getattr(got, part), getattr(alone, part)
            assert na.tolist() == nb.tolist()
            assert all(a[j, :n].tobytes() == b[j, :n].tobytes() for j, n in enumerate(na))
    ok = [(k[0], k[1], k[3], c) for k, c in zip(kites, together, strict=True) if c is not None]
    side_by_side = balanced_counts(ch, ok, h)
    for item, got in zip(ok, side_by_side, strict=True):
        (alone,) = balanced_counts(ch, [item], h)
        assert (got is None) == (alone is None)
        if got is not None:
            assert (got.xs, got.s.tolist(), got.quads) == (alone.xs, alone.s.tolist(), alone.quads)


@pytest.mark.parametrize("seed", range(4))
def test_blocked_longest_edge_is_the_edge_tables(seed):
    for _, lay in _layouts_of(seed, n=2):
        pts, quads = grid.refine_layout(lay)
        m = QuadMesh(points=pts, quads=quads)
        e = m.points[m.edges]
        d = e[:, 1] - e[:, 0]  # (a side either way round: the same squares)
        assert longest_edge(m) == float(np.sqrt((d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]).max()))
