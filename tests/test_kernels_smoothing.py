"""cadquad.kernels.smoothing on hand-made arrays: smoothing and the worst-quad search."""

import numpy as np
import pytest

from cadquad.errors import ParameterError
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.smoothing import SMOOTHING_METHODS, improve_worst, smooth

# A 3 x 3 node grid with its centre node (4) pulled off towards a corner (every quad still convex).
P = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1.3, 1.2], [2, 1], [0, 2], [1, 2], [2, 2]])
Q = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])


@pytest.mark.parametrize("method", SMOOTHING_METHODS)
def test_smoothing_moves_only_the_interior_and_never_lowers_the_worst(method):
    p, report = smooth(P, Q, method=method)
    assert np.array_equal(np.delete(p, 4, axis=0), np.delete(P, 4, axis=0))  # boundary fixed
    assert report.min_sj_after >= report.min_sj_before
    assert float(scaled_jacobian(p[Q]).min()) == pytest.approx(report.min_sj_after)
    assert np.hypot(*(p[4] - [1, 1])) < np.hypot(*(P[4] - [1, 1]))  # back towards the centre
    assert not p.flags.writeable  # the result is read-only: the mesh value shares it


def test_a_side_node_slides_along_its_side_only():
    p0 = P.copy()
    p0[4] = [1, 1]
    p0[1] = [0.4, 0]  # bottom side's middle node off its place
    p, _ = smooth(p0, Q, sides=[np.array([0, 1, 2])])
    assert p[1, 1] == 0.0  # still on the side y = 0
    assert 0.4 < p[1, 0] <= 0.4 + 0.3 * 0.4 + 1e-12  # at most 30% of its smaller gap


def test_smoothing_refuses_3d_points_and_unknown_methods():
    with pytest.raises(ParameterError, match="2-D"):
        smooth(np.column_stack([P, np.zeros(9)]), Q)
    with pytest.raises(ParameterError, match="unknown smoothing method 'spring'"):
        smooth(P, Q, method="spring")


def test_improve_worst_raises_the_worst_quad_and_keeps_fixed_nodes():
    p0 = P.copy()
    p0[4] = [1.9, 1.9]  # quad 3 nearly collapsed
    free = np.zeros(9, dtype=bool)
    free[4] = True
    before = scaled_jacobian(p0[Q]).min()
    p = improve_worst(p0, Q, free)
    assert scaled_jacobian(p[Q]).min() > before
    assert np.array_equal(p[~free], p0[~free])
    # Nothing below the threshold: nothing moves.
    good = P.copy()
    good[4] = [1, 1]
    assert np.array_equal(improve_worst(good, Q, free), good)


def _smooth_oracle(points, quads, max_edge, sweeps=30, tol=1e-4, reach=True):
    """The back-off as first written: after each put-back, every quad of the mesh is
    tested again (no sliding nodes); with ``reach``, the moves first shortened to the size
    as :func:`smooth` does. Returns the points and the most rounds in a sweep."""
    from cadquad.kernels import smoothing as sm
    from cadquad.kernels.geometry import edge_lengths

    p = np.array(points, dtype=float)
    topo = sm._Topology(p, quads, None)
    sj = scaled_jacobian(p[quads])
    e = topo.edges
    h = float(np.mean(np.hypot(*(p[e[:, 0]] - p[e[:, 1]]).T)))
    len0 = edge_lengths(p[quads]).min(axis=1)
    cap = np.maximum(edge_lengths(p[quads]).max(axis=1), max_edge)
    most = 0
    for _ in range(sweeps):
        cand = np.where(topo.free[:, None], sm._propose(p, topo, "centroid"), p)
        if reach:
            cand = sm._Reach(topo, cap).shorten(p, cand, edge_lengths(p[quads]).max(axis=1))
        moving = topo.free & np.any(cand != p, axis=1)
        limit = np.minimum(sj, max(float(sj.min()), sm.NEAR_DEGENERATE))
        rounds = 0
        while True:
            lengths = edge_lengths(cand[quads])
            new_sj = scaled_jacobian(cand[quads])
            bad = (new_sj < limit) | (lengths.min(axis=1) < 0.25 * len0) | (lengths.max(axis=1) > cap)
            if not bad.any():
                break
            back = np.zeros(len(p), dtype=bool)
            back[quads[bad].ravel()] = True
            back &= moving
            cand[back] = p[back]
            moving &= ~back
            rounds += 1
        most = max(most, rounds)
        step = float(np.max(np.hypot(*(cand - p).T)))
        gain = float(new_sj.mean() - sj.mean())
        p, sj = cand, new_sj
        if step < tol * h or gain < tol * 0.1:
            break
    return p, most


@pytest.mark.parametrize(
    "name, per, size_wave",
    [("eight_sided", 2000.0, True), ("six_sided", 700.0, True), ("moin", 300.0, False)],
)
def test_back_off_retesting_only_touched_quads_matches_retesting_the_whole_mesh(name, per, size_wave):
    # Sized mapped meshes whose edges sit near the size. Unshortened, putting one node
    # back stretches its neighbour's edge past the size: a wave of put-backs many rounds
    # long. Shortened to the size, none of those; moin's wave (of scaled Jacobians below
    # the limit) stays and exercises the incremental re-test.
    import cadquad

    area = cadquad.mesh(name, divisions=2, smooth=False).area
    h = float(np.sqrt(area / per))
    m = cadquad.mesh(name, size=h, scheme="mapped", smooth=False)
    want, most = _smooth_oracle(m.points, m.quads, h)
    got, report = smooth(m.points, m.quads, max_edge=h)
    assert np.array_equal(got, want)  # bit for bit
    _, most_unshortened = _smooth_oracle(m.points, m.quads, h, reach=False)
    if size_wave:
        assert most == 0 and most_unshortened >= 10
    else:
        assert most >= 3
    lengths = np.hypot(*(got[np.roll(m.quads, -1, axis=1)] - got[m.quads]).transpose(2, 0, 1))
    assert lengths.max() <= h
    assert report.min_sj_after >= report.min_sj_before


@pytest.mark.parametrize("seed", range(5))
def test_shortened_moves_keep_every_edge_within_the_size_with_either_end_moved_alone(seed):
    from cadquad.kernels import smoothing as sm
    from cadquad.kernels.geometry import edge_lengths

    rng = np.random.default_rng(seed)
    k = 12
    ij = np.stack(np.meshgrid(np.arange(k + 1.0), np.arange(k + 1.0)), axis=-1).reshape(-1, 2)
    inside = (ij > 0).all(axis=1) & (ij < k).all(axis=1)
    p = ij + np.where(inside[:, None], rng.uniform(-0.2, 0.2, ij.shape), 0.0)
    c = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)[:k, :k].ravel()
    q = np.column_stack([c, c + 1, c + k + 2, c + k + 1])
    topo = sm._Topology(p, q, None)
    lengths = edge_lengths(p[q])
    cap = np.maximum(lengths.max(axis=1), rng.uniform(1.0, 1.4))
    cand = np.where(topo.free[:, None], p + rng.normal(0, 0.3, p.shape), p)
    out = sm._Reach(topo, cap).shorten(p, cand, lengths.max(axis=1))
    d, moved = cand - p, out - p
    has = (d != 0).all(axis=1)
    s = moved[has, 0] / d[has, 0]  # each node's fraction of its move
    assert np.allclose(moved[has], s[:, None] * d[has], atol=1e-12)  # along its move
    assert s.min() >= 0 and s.max() <= 1
    assert s.min() < 1  # some moves were too long: the test bites

    def length(u, v):  # as the smoothing measures it (hypot may differ by an ulp)
        return np.sqrt(((u - v) ** 2).sum(axis=1))

    for k0 in range(4):  # every side, one end moved and the other where it stood
        a, b = q[:, k0], q[:, (k0 + 1) % 4]
        assert (length(out[a], p[b]) <= cap).all()
        assert (length(p[a], out[b]) <= cap).all()


def test_corner_by_corner_helpers_equal_the_geometry_kernels_to_the_bit():
    from cadquad.kernels import smoothing as sm
    from cadquad.kernels.geometry import corner_cross, edge_lengths

    rng = np.random.default_rng(7)
    xy = rng.normal(size=(2000, 4, 2)) * 10.0 ** rng.uniform(-6, 6, size=(2000, 1, 1)) + rng.normal(
        size=(2000, 1, 2)
    )
    xy[::9, 2] = xy[::9, 1]  # zero-length edges
    xy[::13, 3] = xy[::13, 1]  # flat corners
    sj, shortest, longest = sm._judge(xy)
    assert np.array_equal(sj, scaled_jacobian(xy))
    assert np.array_equal(shortest, edge_lengths(xy).min(axis=1))
    assert np.array_equal(longest, edge_lengths(xy).max(axis=1))
    convex = sm._convex(xy)
    assert np.array_equal(convex, corner_cross(xy - xy[:, :1]).min(axis=1) > 0)
    assert 0 < convex.sum() < len(xy)  # both kinds are there


def _jittered_patch(seed, jitter, offset):
    """A 5 x 5 node grid (16 quads) with its interior nodes moved at random (all convex)."""
    rng = np.random.default_rng(seed)
    ij = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), axis=-1).reshape(-1, 2)
    inside = (ij > 0).all(axis=1) & (ij < 4).all(axis=1)
    ij[inside] += rng.uniform(-jitter, jitter, (int(inside.sum()), 2))
    k = np.arange(25).reshape(5, 5)[:4, :4].ravel()
    return ij + [offset, 0.0], np.column_stack([k, k + 1, k + 6, k + 5]), ~inside


def test_improve_worst_groups_need_not_be_contiguous():
    # Two faces' patches in one call, one much worse than the other: each group's worst
    # is its own whatever the order of the quads (a face's quads may come interleaved).
    pa, qa, fa = _jittered_patch(1, 0.45, 0.0)
    pb, qb, fb = _jittered_patch(3, 0.45, 10.0)
    points, fixed = np.vstack([pa, pb]), np.concatenate([fa, fb])
    quads = np.vstack([qa, qb + 25])
    group = np.repeat([0, 1], 16)
    sj0 = scaled_jacobian(points[quads])
    assert sj0[:16].min() < 0.4 < sj0[16:].min() < 0.75  # both have work, at different levels
    p = improve_worst(points, quads, ~fixed, group=group)
    perm = np.column_stack([np.arange(16), np.arange(16, 32)]).ravel()  # a, b, a, b, ...
    p_mixed = improve_worst(points, quads[perm], ~fixed, group=group[perm])
    assert np.array_equal(p_mixed, p)
    sj = scaled_jacobian(p[quads])
    assert sj[:16].min() > sj0[:16].min() and sj[16:].min() > sj0[16:].min()
