"""The layout search's shortcuts (cadquad/schemes/mapped/grid.py): a coarse layout's corner
bound is above the worst quad of its grid, the best-first order is the full sort's, and a
layout built alone, or with a few, is the one of the list."""

import numpy as np
import pytest

from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.mapped import grid
from cadquad.schemes.mapped.layouts import layouts


def _polygon(rng, k, aspect):
    t = np.unique(np.round(np.sort(rng.uniform(0, 2 * np.pi, k)), 6))
    r = rng.uniform(0, np.pi)
    rot = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
    return (np.c_[np.cos(t), aspect * np.sin(t)] @ rot.T) * rng.uniform(0.5, 20.0)


@pytest.mark.parametrize("seed", range(6))
def test_the_corner_bound_is_above_every_tied_layouts_worst_quad(seed):
    rng = np.random.default_rng(seed)
    v = _polygon(rng, int(rng.integers(4, 20)), float(rng.uniform(0.2, 1.0)))
    area = 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1])))
    h = float(np.sqrt(area / rng.uniform(100, 800)))
    bounded = tight = 0
    for lay in layouts(v, [v.mean(axis=0)], h, sized=True):
        reach = grid._reach(lay, relax=False)
        if not np.isfinite(reach):
            continue
        pts, quads = grid.refine_layout(lay)
        worst = float(scaled_jacobian(pts[quads]).min())
        assert worst <= reach, (lay.name, worst, reach)
        bounded += 1
        tight += reach - worst < 1e-6  # the worst quad at a patch corner: the bound is its value
    assert bounded  # kites and the block are tied: bounded
    assert tight  # and on some layout it is the worst quad's, to the margin (what prunes)


def test_a_layout_with_transition_patches_has_no_bound():
    v = np.array([[0.0, 0], [3, 0], [2, 1], [1, 1]])
    lay = layouts(v, [v.mean(axis=0)], 0.25, sized=True)[0]
    assert np.isfinite(grid._reach(lay, relax=False))
    assert grid._reach(lay, relax=True) == np.inf


@pytest.mark.parametrize("seed", range(20))
def test_best_first_gives_the_full_sorts_order_and_scores_fewer(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 12))
    worst = np.round(rng.choice([0.3, 0.5, 0.7, 0.8], n) + rng.choice([0.0, 0.01], n), 9)
    scores = [
        None if rng.random() < 0.2 else (float(w), float(np.round(rng.choice([0.9, 0.95]), 9)), -int(q))
        for w, q in zip(worst, rng.integers(100, 110, n), strict=True)
    ]
    slack = rng.choice([0.0, 1e-8, 0.2, np.inf], n)  # an exact bound, a loose one, none
    cands = [grid._Candidate(i, None, False, True, float(worst[i] + slack[i])) for i in range(n)]
    scored = []

    def evaluate(c):
        scored.append(c.i)
        return scores[c.i]

    got = list(grid._best_first(cands, evaluate))
    want = sorted(((s, i) for i, s in enumerate(scores) if s is not None), key=lambda c: c[0], reverse=True)
    assert got == want
    assert sorted(scored) == list(range(n))  # consumed to the end, every one is scored once
    scored.clear()
    first = next(grid._best_first(cands, evaluate), None)
    assert first == (want[0] if want else None)
    below = [i for i in range(n) if cands[i].reach < (want[0][0][0] if want else -np.inf)]
    assert not set(below) & set(scored)  # none whose bound is below the best is scored for it


def test_layouts_built_a_few_at_a_time_are_those_of_the_list():
    rng = np.random.default_rng(3)
    v = _polygon(rng, 9, 0.6)
    pts = [v.mean(axis=0), v.mean(axis=0) + 0.01]
    every = layouts(v, pts, 0.1, sized=True)
    some = [0, 3, len(every) - 1]
    few = layouts(v, pts, 0.1, sized=True, only=some)
    assert len(few) == len(every)
    for i, (a, b) in enumerate(zip(every, few, strict=True)):
        if i not in some:
            assert b is None
            continue
        assert a.name == b.name and a.count == b.count and a.patches == b.patches
        assert all(np.array_equal(a.sides[key], b.sides[key]) for key in a.sides)
