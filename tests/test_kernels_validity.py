"""The validity kernels' fast paths give what the plain numpy forms give, element for element."""

import numpy as np
import pytest

from cadquad.kernels import topology, validity
from cadquad.kernels.geometry import quad_areas_3d


def _lexsort_pair(p, eps):
    """coincident_pair without its hash filter: every shifted grid's cells lexsorted."""
    h, ref, d = 2.0 * eps, p.min(axis=0), p.shape[1]
    for shift in np.array(np.meshgrid(*[[0.0, 0.5]] * d, indexing="ij")).reshape(d, -1).T:
        cell = np.floor((p - ref) / h + shift).astype(np.int64)
        order = np.lexsort(cell.T[::-1])
        c = cell[order]
        for s in np.flatnonzero((c[1:] == c[:-1]).all(axis=1))[:16]:
            a, b = int(order[s]), int(order[s + 1])
            if np.all(np.abs(p[a] - p[b]) < eps):
                return min(a, b), max(a, b)
    return None


def _clouds():
    rng = np.random.default_rng(7)
    for d in (2, 3):
        for trial in range(40):
            n = int(rng.integers(2, 400))
            # Points on a coarse lattice (many shared coordinates, as on CAD faces) or anywhere.
            p = rng.integers(0, 12, (n, d)) * 0.25 if trial % 2 else rng.random((n, d))
            p = np.unique(p, axis=0)
            if trial % 3 == 0 and len(p) > 3:  # plant near copies, some across a cell border
                k = rng.integers(0, len(p), 2)
                p = np.vstack([p, p[k] + rng.uniform(-0.9e-9, 0.9e-9, (2, d))])
            yield p[rng.permutation(len(p))]


@pytest.mark.parametrize("weak_hash", [False, True])
def test_coincident_pair_is_the_lexsort_search(monkeypatch, weak_hash):
    if weak_hash:  # every node's hash its last cell index: the filter passes, the search decides
        monkeypatch.setattr(validity, "_HASH_FACTOR", np.int64(0))
    found = 0
    for p in _clouds():
        got, want = validity.coincident_pair(p, 1e-9), _lexsort_pair(p, 1e-9)
        assert got == want
        found += want is not None
    assert found >= 10  # the planted pairs are found, not only the clouds without


def test_distinct_is_numpy_unique():
    rng = np.random.default_rng(3)
    for shape in [(0,), (1,), (7,), (50, 4), (3000,)]:
        for dtype in (np.int64, np.int32):
            a = rng.integers(-20, 40, shape).astype(dtype)
            got, want = topology.distinct(a), np.unique(a)
            assert got.dtype == want.dtype and np.array_equal(got, want)


def test_directed_once_against_unique_count():
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = rng.integers(0, 9, (int(rng.integers(1, 6)), 4))
        keys = topology.edge_keys(topology.sides(q), 9, directed=True)
        assert topology.directed_once(q, 9) == (len(np.unique(keys)) == len(keys))


def test_quad_areas_3d_is_the_cross_product_norm_to_the_bit():
    rng = np.random.default_rng(11)
    for _ in range(20):
        p = rng.normal(size=(300, 3)) * 10 ** rng.uniform(-4, 4) + rng.normal(size=3) * 1e3
        q = rng.integers(0, 300, (500, 4))
        r = p[q] - p[0]
        want = 0.5 * np.linalg.norm(np.cross(r[:, 2] - r[:, 0], r[:, 3] - r[:, 1]), axis=1)
        assert np.array_equal(quad_areas_3d(p, q).view(np.int64), want.view(np.int64))


def test_a_quad_turned_over_on_a_face_is_reported():
    # Two unit squares on the plane z = 1, normal +z; the second clockwise about it.
    p = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1], [2, 0, 1], [2, 1, 1.0]])
    q = np.array([[0, 1, 2, 3], [1, 2, 5, 4]])
    faces = [("face_0", np.array([0.0, 0.0, 1.0]), 2.0, 0.0, np.array([0, 1]))]
    out = validity.problems(p, q, faces=faces)
    assert any("face_0: 1 quad(s) not strictly convex" in m and "first quad 1" in m for m in out)
    ok = validity.problems(p, np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), faces=faces)
    assert ok == []


def test_row_reductions_are_numpy_reductions_to_the_bit():
    from cadquad.kernels.rows import row_all, row_any, row_max, row_min

    rng = np.random.default_rng(13)
    values = np.array([0.0, -0.0, 1.0, -1.0, np.nan, np.inf, -np.inf, 2.5])
    for k in (2, 3, 4, 5):
        f = rng.choice(values, size=(400, k))
        # where a row's extreme is zero and the row holds both zeros, which zero comes out is the
        # reduction order's: numpy 2.4.6 reduces 5 columns in another order than a left-to-right
        # fold, so there only the value (a zero) must agree, elsewhere every bit
        bits = f.view(np.int64)
        both_zeros = (bits == 0).any(axis=1) & (bits == np.int64(-(2**63))).any(axis=1)
        for mine, numpy_form in ((row_min, np.min), (row_max, np.max)):
            got, want = mine(f), numpy_form(f, axis=-1)
            signed = ~(both_zeros & (want == 0))
            assert np.array_equal(got[signed].view(np.int64), want[signed].view(np.int64))
            assert np.all(got[~signed] == 0)
        i = rng.integers(-5, 5, (400, k))
        assert np.array_equal(row_min(i), i.min(axis=1)) and np.array_equal(row_max(i), i.max(axis=1))
        b = rng.random((400, k)) < 0.3
        assert np.array_equal(row_any(b), b.any(axis=1)) and np.array_equal(row_all(b), b.all(axis=1))


def test_column_reductions_and_row_sum_are_numpy_reductions_to_the_bit():
    """column_min / column_max against ``a.min(axis=0)`` / ``a.max(axis=0)`` (every bit but a
    zero's sign where a column's extreme is zero and it holds both zeros) and row_sum against
    ``a.sum(axis=-1)`` (every bit), on seeded shapes and values from 1e-8 to 1e8."""
    from cadquad.kernels.rows import column_max, column_min, row_sum

    rng = np.random.default_rng(17)
    for shape in [(1, 2), (3, 3), (40, 2), (1000, 3), (5000, 2)]:
        a = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 8, size=shape)
        a[rng.random(shape) < 0.05] = 0.0
        a[rng.random(shape) < 0.05] = -0.0
        for mine, numpy_form in ((column_min, np.min), (column_max, np.max)):
            got, want = mine(a), numpy_form(a, axis=0)
            assert got.dtype == want.dtype and got.shape == want.shape
            signed = want != 0
            assert np.array_equal(got[signed].view(np.int64), want[signed].view(np.int64))
            assert np.all(got[~signed] == 0)
        i = rng.integers(-50, 50, shape)
        assert np.array_equal(column_min(i), i.min(axis=0)) and np.array_equal(column_max(i), i.max(axis=0))
    for shape in [(1, 2), (7, 3), (300, 4), (2000, 4, 2), (50, 4, 3), (20, 5, 4)]:
        a = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 8, size=shape)
        assert np.array_equal(row_sum(a).view(np.int64), a.sum(axis=-1).view(np.int64))


def test_gather_is_fancy_indexing_to_the_bit():
    """gather against ``a[index]`` on seeded (N,), (N, 2), (N, 3) and (M, 4) arrays, with
    index arrays of several shapes (negative indices too), and a boolean mask refused
    (``np.take`` would read it as the indices 0 and 1)."""
    from cadquad.kernels.rows import gather

    rng = np.random.default_rng(23)
    for shape in [(1,), (50,), (7, 2), (400, 3), (300, 4)]:
        a = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 8, size=shape)
        if len(shape) == 2 and shape[1] == 4:
            a = rng.integers(0, 10**6, size=shape)
        for ishape in [(0,), (5,), (30, 4), (6, 7, 3)]:
            index = rng.integers(-shape[0], shape[0], size=ishape)
            got, want = gather(a, index), a[index]
            assert got.dtype == want.dtype and got.shape == want.shape and got.flags.c_contiguous
            assert np.array_equal(got.view(np.uint8), want.view(np.uint8))
    with pytest.raises(TypeError, match="boolean mask"):
        gather(np.zeros((3, 2)), np.array([True, False, True]))
