"""Session 29's sweep (``benchmarks/fuzz.py``, seeds 2901-2912) and session 28's slow leftovers: what was found, each tested."""

import numpy as np
import pytest
import shapely

from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.pieces import closeness, cusp

# Rows beside a notch 2e-4 from its far side (fuzz 2806238069) spent 35 s of CPU in the
# cusp search at the notch's tip: 45 free nodes, 3 tries of up to 30 sweeps of 256
# candidates, every candidate scoring all 66 quads; and every try was thrown away, for a
# quad beside the gap had a flat corner between three boundary nodes, which no free node
# moves. Now such a corner is not searched, and a candidate rescores the moved node's
# quads only (the same search to the bit). 0.8 s, the same mesh.


def _full_search(q, at, free, cap, half, u, v, sep, rng):
    """The search as it was (every quad scored for every candidate): the oracle."""
    q = q.copy()
    score = cusp._score(q[at], cap)
    idle = 0
    for _ in range(cusp.SWEEPS):
        if idle == cusp.IDLE_SWEEPS:
            break
        gained = False
        for f in free:
            du = rng.uniform(-1, 1, (cusp.CANDIDATES, 1)) * half[0]
            dv = rng.uniform(-1, 1, (cusp.CANDIDATES, 1)) * half[1]
            trial = np.broadcast_to(q, (cusp.CANDIDATES, *q.shape)).copy()
            trial[:, f] += du * u + dv * v
            got = cusp._score(trial[:, at], cap)
            near_f = np.hypot(*(trial[:, f, None] - trial).transpose(2, 0, 1))
            near_f[:, f] = np.inf
            got = np.where(near_f.min(axis=1) > sep, got, -np.inf)
            j = int(got.argmax())
            if got[j] > score:
                score, q, gained = float(got[j]), trial[j], True
        idle = 0 if gained else idle + 1
        if not gained:
            half = half * 0.5
    return q


def _grid(n, rng, jitter):
    """An n x n grid of quads on [0, 1]^2, interior nodes jittered: (points, quads, interior)."""
    x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    p = np.column_stack([x.ravel(), y.ravel()])
    inside = (p > 0).all(axis=1) & (p < 1).all(axis=1)
    p[inside] += rng.uniform(-jitter, jitter, (int(inside.sum()), 2)) / n
    i = np.arange(n)[:, None] * (n + 1) + np.arange(n)
    quads = np.stack([i, i + 1, i + n + 2, i + n + 1], axis=-1).reshape(-1, 4)
    return p, quads, np.flatnonzero(inside)


@pytest.mark.parametrize("seed", range(4))
def test_the_cusp_search_is_the_full_score_search_to_the_bit(seed, monkeypatch):
    """Rescoring only the moved node's quads (summed in the old order) gives the very same
    placement as scoring every quad, on grids of 25-64 quads some of them folded."""
    monkeypatch.setattr(cusp, "SWEEPS", 2)
    rng = np.random.default_rng(seed)
    p, quads, free = _grid(5 + seed, rng, 1.2)
    assert (scaled_jacobian(p[quads]) <= 0).any()  # folded quads to mend
    cap = np.full((len(quads), 1), 2.0)
    u, v = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    args = (p, quads, free, cap, np.array([0.05, 0.02]), u, v, 1e-6)
    want = _full_search(*args, np.random.default_rng(seed))
    got = cusp._search(*args, np.random.default_rng(seed))
    assert np.array_equal(got, want)
    assert not np.array_equal(got, p)  # it moved something: the comparison means something


def test_a_cusp_whose_quad_has_a_flat_corner_of_fixed_nodes_is_not_searched(monkeypatch):
    """A quad not convex at a corner whose three nodes are fixed cannot be mended by moving
    others; the search's result would be thrown away (it keeps only all-convex ones)."""
    p, quads, inside = _grid(3, np.random.default_rng(0), 0.0)
    order = np.concatenate([np.setdiff1d(np.arange(len(p)), inside), inside])  # boundary first
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    p, quads = p[order], rank[quads]
    corner = int(rank[0])  # the grid's (0, 0): moved onto the line of its two neighbours
    p[corner] = (1 / 6, 1 / 6)
    assert scaled_jacobian(p[quads]).min() <= 0

    def no_search(*a, **k):
        raise AssertionError("searched a corner no free node can mend")

    monkeypatch.setattr(cusp, "_search", no_search)
    caps = np.full(len(quads), 1.0)
    out = cusp.open_cusps(p, quads, len(p) - len(inside), np.array([corner]), caps)
    assert np.array_equal(out, p)
    stuck = cusp._stuck(p[quads], np.isin(quads, np.arange(len(p) - len(inside), len(p))))
    assert stuck.sum() == 1 and (scaled_jacobian(p[quads[stuck]]) <= 0).all()


# Rows beside a notch 7e-10 from its far side under a Refine (fuzz 2804024250) spent over
# 95 s in the rows' closeness check: the boundary divided up to 64 times finer than the
# size, each segment was within the gap of hundreds of its own ring's neighbours (11
# million pairs for 10,000 segments, 12 s a query), all dropped after. Now the tree holds
# runs of 32 segments and drops a run of its own ring near it along the ring whole: the
# same pairs; that case is refused with the same DomainError in 21 s (not 95+).


def _brute_close_hits(rings, sizes, gap, among):
    """Every pair of segments measured: the pairs close_hits promises."""
    seg_a = np.concatenate(rings)
    seg_b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    which = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    step = np.hypot(*(seg_b - seg_a).T)
    arc = np.concatenate([np.r_[0.0, np.cumsum(np.hypot(*np.diff(r, axis=0).T))] for r in rings])
    total = np.bincount(which, weights=step)[which]
    cap = gap * sizes(0.5 * (seg_a + seg_b))
    a, b = np.triu_indices(len(seg_a), 1)
    flagged = np.ones(len(seg_a), bool) if among is None else among
    a, b = a[flagged[a] | flagged[b]], b[flagged[a] | flagged[b]]
    along = np.abs(arc[a] - arc[b])
    along = np.minimum(along, total[a] - along) - np.maximum(step[a], step[b])
    limit = np.minimum(cap[a], cap[b])
    lines = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))
    ok = ((which[a] != which[b]) | (along > 2 * limit)) & (shapely.distance(lines[a], lines[b]) < limit)
    return set(zip(a[ok].tolist(), b[ok].tolist(), strict=True))


@pytest.mark.parametrize("seed", range(6))
def test_close_hits_are_every_close_pair_measured_one_by_one(seed):
    """Fine, graded rings (a wavy outline divided finely, holes): the pairs found with runs
    of segments in the tree are exactly those of measuring every pair."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([60, 300, 700]))
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.3 * rng.random() * np.sin(int(rng.integers(1, 6)) * t)
    rings = [np.column_stack([r * np.cos(t), r * np.sin(t)])]
    for _ in range(int(rng.integers(0, 3))):
        k = int(rng.choice([4, 40, 200]))
        tt = np.linspace(0, 2 * np.pi, k, endpoint=False)[::-1]
        rings.append(
            rng.uniform(-0.3, 0.3, 2) + rng.uniform(0.05, 0.3) * np.column_stack([np.cos(tt), np.sin(tt)])
        )
    base, grad = rng.uniform(0.01, 0.3), rng.random()
    sizes = lambda xy: base * (1 + 3 * grad * (xy[:, 0] + 2))  # noqa: E731
    m = sum(len(x) for x in rings)
    among = [None, rng.random(m) < 0.5][seed % 2]
    gap = float(rng.choice([0.5, 1.0, 2.0]))
    a, b, _ = closeness.close_hits(rings, sizes, gap, among=among)
    got = list(zip(a.tolist(), b.tolist(), strict=True))
    assert len(got) == len(set(got)) and set(got) == _brute_close_hits(rings, sizes, gap, among)


def test_close_hits_drop_a_fine_rings_own_neighbours_a_run_at_a_time():
    """A circle of 4,000 segments at a gap 100 segments wide: the candidate pairs measured
    are a few runs' worth a segment, not the 200 neighbours each has within the gap."""
    t = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    step = 2 * np.pi / 4000
    cap = np.full(4000, 100 * step)
    seg_a, seg_b = ring, np.roll(ring, -1, axis=0)
    which = np.zeros(4000, dtype=np.int64)
    arc = np.arange(4000) * step
    total = np.full(4000, 2 * np.pi)
    a, _ = closeness._candidates(seg_a, seg_b, which, arc, total, np.full(4000, step), cap, np.arange(4000))
    assert len(a) < 4 * closeness.CHUNK * 4000 < 200 * 4000
    assert len(closeness.close_hits([ring], lambda xy: np.full(len(xy), 100 * step), 1.0)[0]) == 0


# A box 3e-3 across with chamfers 1.3e-8 (cadwide 2907119590): its chamfer edges, under
# OpenCascade's precision 1e-7, crashed mesh() in GCPnts_AbscissaPoint with OCP's
# Standard_ConstructionError (the CLI said "internal error"). Now a DegenerateDomainError
# names the edge, its length and the precision.
@pytest.mark.parametrize("length", [1.3e-8, 5e-8])
def test_an_edge_under_opencascades_precision_is_named(length):
    import build123d as bd

    import cadquad
    from cadquad.errors import DegenerateDomainError

    box = bd.Box(3e-3, 2e-3, 1e-3)
    part = bd.chamfer(box.edges().filter_by(bd.Axis.Z), length=length)
    with pytest.raises(DegenerateDomainError, match=r"long, under OpenCascade's precision 1e-07") as e:
        cadquad.mesh(part, size=3e-4)
    shown = float(str(e.value).split(" is ")[1].split(" long")[0])
    assert length < shown < 2 * length  # a chamfer's edge: its length times sqrt(2)


def _take_back_row_by_row(pairs, proposed):
    """take_back as it was, a Python loop over every row (one per close segment pair)."""
    back = set()
    for a, b in pairs.tolist():
        if a == b or a not in proposed or b not in proposed:
            back |= {r for r in (a, b) if r in proposed}
    left = [(a, b) for a, b in pairs.tolist() if {a, b} <= proposed and not {a, b} & back]
    while left:
        count: dict[int, int] = {}
        for a, b in left:
            count[a], count[b] = count.get(a, 0) + 1, count.get(b, 0) + 1
        r = min(count, key=lambda k: (-count[k], k))
        back.add(r)
        left = [(a, b) for a, b in left if r not in (a, b)]
    return sorted(back)


@pytest.mark.parametrize("seed", range(20))
def test_take_back_on_each_pair_of_rings_once_is_the_row_by_row_cover(seed):
    """A plate with holes 0.009 apart under rows (cadwide 2907151266) spent 47 s in
    take_back's loop over one row per close segment pair: the pairs of rings taken once,
    weighted by their rows, give the same rows taken back (the greedy cover's ties too)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    pairs = np.sort(rng.integers(0, n, (int(rng.integers(0, 300)), 2)), axis=1)
    pairs = np.repeat(pairs, rng.integers(1, 5, len(pairs)), axis=0)  # segment pairs: repeats
    proposed = {int(r) for r in np.flatnonzero(rng.random(n) < 0.7)}
    assert closeness.take_back(pairs, proposed) == _take_back_row_by_row(pairs, proposed)
