"""The kites' counts on padded arrays (cadquad/schemes/mapped/kites.py) against the per-side
code they replace in the balancing rounds: the same walks, widths, counts and corners, bit for
bit, on random convex polygons and split points; and a layout built alone is the one of the list."""

import math

import numpy as np
import pytest

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import interior_angles
from cadquad.schemes.mapped import layouts as L
from cadquad.schemes.mapped.kites import Chains, _along, kite_counts, widest


def _polygon(rng, k, aspect=1.0):
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    t = np.unique(np.round(t, 6))
    return np.c_[np.cos(t), aspect * np.sin(t)] * rng.uniform(0.5, 20.0) + rng.uniform(-5, 5, 2)


def _walk_loop(v, s0, s1):
    """The boundary walk vertex by vertex (the loop the array version replaced): the oracle."""
    k = len(v)
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    per = cum[-1]
    if s1 <= s0:
        s1 += per
    pts = [L._at(v, cum, s0 % per)]
    i = int(np.searchsorted(cum, s0 % per, side="right"))
    base = (s0 // per) * per
    while True:
        pos = base + cum[i % k] + (per if i >= k else 0.0) * (i // k)
        if pos >= s1 - TOL.exact * per:
            break
        if pos > s0 + TOL.exact * per:
            pts.append(v[i % k])
        i += 1
    pts.append(L._at(v, cum, s1 % per))
    return np.array(pts)


def _widest_interp(left, right):
    """The widest chord with numpy.interp, one polyline at a time (the per-side code)."""
    t = np.linspace(0.0, 1.0, 9)
    d = L._along(left, t) - L._along(right, t)
    return float(np.hypot(d[:, 0], d[:, 1]).max())


@pytest.mark.parametrize("seed", range(6))
def test_walks_match_the_vertex_by_vertex_walk(seed):
    rng = np.random.default_rng(seed)
    v = _polygon(rng, int(rng.integers(3, 30)))
    ch = Chains(v)
    # Ends anywhere, on vertices, within a hair of them, and wrapping past vertex 0.
    s0 = np.concatenate([rng.uniform(0, ch.per, 20), ch.cum[:-1], ch.cum[1:-1] - 1e-14 * ch.per])
    s1 = rng.permutation(np.concatenate([rng.uniform(0, ch.per, 20), ch.cum[:-1], ch.cum[1:-1] + 1e-13]))
    rows, size = ch.walks(s0, s1)
    for r in range(len(s0)):
        want = _walk_loop(v, float(s0[r]), float(s1[r]))
        assert rows[r, : size[r]].tobytes() == want.tobytes()
        assert (rows[r, size[r] :] == want[-1]).all()  # the padding repeats the last point


@pytest.mark.parametrize("seed", range(6))
def test_widths_match_numpy_interp_bit_for_bit(seed):
    rng = np.random.default_rng(100 + seed)
    v = _polygon(rng, int(rng.integers(5, 40)), float(rng.uniform(0.1, 1.0)))
    ch = Chains(v)
    rows, size = ch.walks(rng.uniform(0, ch.per, 30), rng.uniform(0, ch.per, 30))
    polys = [rows[r, : size[r]] for r in range(30)]
    polys.append(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]]))  # a zero-length segment
    pairs = [(polys[i], polys[(i * 7 + 3) % len(polys)]) for i in range(len(polys))]
    got = widest(pairs)
    assert got is not None
    assert [float(w) for w in got] == [_widest_interp(a, b) for a, b in pairs]
    t = np.linspace(0.0, 1.0, 9)
    a = _along(rows, t)
    for r in range(30):
        assert a[r].tobytes() == L._along(polys[r], t).tobytes()


@pytest.mark.parametrize("seed", range(12))
def test_kite_counts_match_interval_assignment_of_the_built_kites(seed):
    rng = np.random.default_rng(200 + seed)
    v = _polygon(rng, int(rng.integers(3, 25)), float(rng.uniform(0.2, 1.0)))
    ch = Chains(v)
    angles, _ = interior_angles(v)
    sharp = np.flatnonzero(angles < 179.0)
    k = len(sharp)
    area = 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1])))
    p = v.mean(axis=0) + rng.uniform(-0.25, 0.25, 2) * math.sqrt(area)
    for _ in range(8):
        xs = []
        for j, i in enumerate(sharp):  # split points anywhere inside their chains
            s0, s1 = ch.cum[i], ch.cum[sharp[(j + 1) % k]]
            s1 = s1 + ch.per if s1 <= s0 else s1
            xs.append(s0 + (s1 - s0) * float(rng.uniform(0.05, 0.95)))
        h = math.sqrt(area / float(np.exp(rng.uniform(np.log(30), np.log(3000)))))
        fast = kite_counts(ch, p, sharp, xs, h)
        assert fast is not None
        slow = L._kite_layout(v, p, sharp, xs, h, "slow")  # the sides one by one, interval assignment
        built = L._kite_layout(v, p, sharp, xs, h, "fast", fast)
        assert list(built.count.items()) == list(slow.count.items())
        assert [c.tobytes() for c in built.corners] == [c.tobytes() for c in slow.corners]
        assert {key: s.tobytes() for key, s in built.sides.items()} == {
            key: s.tobytes() for key, s in slow.sides.items()
        }
        # The widths across each kite (rarely the largest need of their class, so checked here).
        for j in range(k):
            ip, a, b, c = slow.patches[j]
            for got, left, right in (
                (fast.widths[0, j], slow.polyline(ip, c), slow.polyline(a, b)),
                (fast.widths[1, j], slow.polyline(ip, a), slow.polyline(c, b)),
            ):
                assert got == max(1, int(np.ceil(_widest_interp(left, right) / h - TOL.count)))
        assert fast.quads == L._quads(slow)
        assert fast.shape == L._patch_shape(slow)


@pytest.mark.parametrize("seed", range(4))
def test_a_layout_built_alone_is_the_one_in_the_list(seed):
    rng = np.random.default_rng(300 + seed)
    v = _polygon(rng, int(rng.integers(4, 12)))
    points = [v.mean(axis=0), 0.9 * v.mean(axis=0) + 0.1 * v[0]]
    h = 0.05 * float(np.ptp(v, axis=0).max())
    full = L.layouts(v, points, h, sized=True)
    for i, lay in enumerate(full):
        alone = L.layouts(v, points, h, sized=True, only=i)
        assert [a is None for a in alone] == [j != i for j in range(len(full))]
        assert alone[i].name == lay.name
        assert list(alone[i].count.items()) == list(lay.count.items())
        assert [c.tobytes() for c in alone[i].corners] == [c.tobytes() for c in lay.corners]
