"""Augmenting paths after the pieces' best-first pair merge (issue 14: fewer triangles left).

The best-first merge (:func:`~cadquad.schemes.pieces.merge.merge_pairs`) takes the best
pair first and can strand the triangles on either side of it; a flip along a path free
triangle - merged pair(s) - free triangle re-pairs them with one quadrilateral more
(``PiecesParams.augment_min_sj``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import Delaunay

from cadquad.errors import ParameterError
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.pieces.merge import merge_pairs
from cadquad.schemes.pieces.params import DEFAULT
from cadquad.schemes.pieces.values import PlanarPieces

# The strips' end corners (121 degrees in two triangles) are no corners here: only the
# corner test's own right angle is.
ON = replace(DEFAULT, augment_min_sj=DEFAULT.merge_min_sj, corner_max=100.0)
OFF = replace(ON, augment_min_sj=None)
NO_QUADS = np.zeros((0, 4), dtype=np.int64)


def _strip(squares: int) -> PlanarPieces:
    """``squares`` unit squares in a row, each cut by its diagonal from (i + 1, 0) to
    (i, 1), and a flat triangle with its apex 0.3 out on each end (its split's worst quad
    0.38): a chain of triangles whose best pairs are the squares (scaled Jacobian 1),
    which strand the two end triangles, while the pairs one along (an end triangle with
    its square's first half, a square's second half with the next one's first) are quads
    of 0.71, which split better than the end triangles."""
    bottom = np.c_[np.arange(squares + 1), np.zeros(squares + 1)]
    top = np.c_[np.arange(squares + 1), np.ones(squares + 1)]
    pts = np.vstack([bottom, top, [[-0.3, 0.5], [squares + 0.3, 0.5]]])
    b, t = np.arange(squares), squares + 1 + np.arange(squares)  # square i: b[i], b[i]+1, t[i]+1, t[i]
    lower = np.c_[b, b + 1, t]
    upper = np.c_[b + 1, t + 1, t]
    left = [[2 * squares + 2, 0, squares + 1]]
    right = [[squares, 2 * squares + 3, 2 * squares + 1]]
    tri = np.vstack([left, np.c_[lower, upper].reshape(-1, 3), right]).astype(np.int64)
    return PlanarPieces(pts.astype(np.float64), tri, NO_QUADS)


def _random_pieces(seed: int) -> PlanarPieces:
    """The Delaunay triangulation of jittered points of a square grid, counter-clockwise."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 14))
    g = np.stack(np.meshgrid(np.arange(n), np.arange(n)), axis=-1).reshape(-1, 2).astype(np.float64)
    pts = g + rng.uniform(-0.35, 0.35, g.shape)
    tri = Delaunay(pts).simplices.astype(np.int64)
    p = pts[tri]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    tri[cross < 0] = tri[cross < 0][:, [0, 2, 1]]
    return PlanarPieces(pts, tri, NO_QUADS)


def _canonical(tri: np.ndarray) -> set[tuple[int, ...]]:
    return {tuple(sorted(t)) for t in tri.tolist()}


def _check(before: PlanarPieces, after: PlanarPieces, min_sj: float) -> None:
    """Every quad is two of the triangles across their shared edge (a -> d -> b -> c:
    the diagonal from corner 0 to corner 2), each triangle in one quad or left alone,
    every quad strictly convex counter-clockwise and at least ``min_sj``."""
    q = after.quads
    halves = np.vstack([q[:, [0, 2, 3]], q[:, [2, 0, 1]], after.triangles])
    assert len(halves) == len(before.triangles)
    assert _canonical(halves) == _canonical(before.triangles)
    p = after.points[q]
    e = np.roll(p, -1, axis=1) - p
    f = np.roll(e, -1, axis=1)
    assert (e[..., 0] * f[..., 1] - e[..., 1] * f[..., 0] > 0).all()
    assert (scaled_jacobian(p) >= min_sj).all()


def test_the_best_first_merge_strands_a_length_3_path() -> None:
    pieces = _strip(1)
    off = merge_pairs(pieces, OFF)
    assert len(off.triangles) == 2  # the square, and both ends left over
    on = merge_pairs(pieces, ON)
    assert len(on.triangles) == 0
    _check(pieces, on, DEFAULT.merge_min_sj)
    assert sorted(np.round(scaled_jacobian(on.points[on.quads]), 3).tolist()) == [0.707, 0.707]


def test_a_path_through_two_pairs() -> None:
    pieces = _strip(2)  # no free triangle beside either square's pair: only the long path
    assert len(merge_pairs(pieces, OFF).triangles) == 2
    on = merge_pairs(pieces, ON)
    assert len(on.triangles) == 0
    _check(pieces, on, DEFAULT.merge_min_sj)


def _corner() -> PlanarPieces:
    """A right-angled corner 0 in just two triangles, the unit square's halves across its
    diagonal 0 - 2, and a flat triangle on each of the square's far sides (apexes 0.3 out)."""
    pts = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0.5, 1.3], [1.3, 0.5]])
    tri = np.array([[0, 2, 3], [2, 0, 1], [3, 2, 4], [1, 5, 2]], dtype=np.int64)
    return PlanarPieces(pts, tri, NO_QUADS)


def test_a_corner_pair_is_not_flipped() -> None:
    pieces = _corner()
    assert len(merge_pairs(pieces, OFF).triangles) == 2
    on = merge_pairs(pieces, ON)
    assert len(on.triangles) == 2  # the corner keeps its one quad of its whole angle
    assert sorted(on.quads[0].tolist()) == [0, 1, 2, 3]
    # Not a corner at 80 degrees or less: then the path flips.
    flipped = merge_pairs(pieces, replace(ON, corner_max=80.0))
    assert len(flipped.triangles) == 0
    _check(pieces, flipped, DEFAULT.merge_min_sj)


@pytest.mark.parametrize("min_sj", [0.5, 0.3])
def test_random_triangulations(min_sj: float) -> None:
    fewer = 0
    for seed in range(40):  # seeded: the same triangulations every run
        pieces = _random_pieces(seed)
        params = replace(DEFAULT, merge_min_sj=min_sj)
        off = merge_pairs(pieces, replace(params, augment_min_sj=None))
        on = merge_pairs(pieces, replace(params, augment_min_sj=min_sj))
        _check(pieces, on, min_sj)
        _check(pieces, off, min_sj)
        assert len(on.triangles) <= len(off.triangles), seed
        fewer += len(on.triangles) < len(off.triangles)
    assert fewer >= 20  # most of them: the flips do happen


@pytest.mark.parametrize("bad", [0.0, -0.2, 1.5])
def test_a_threshold_out_of_range_is_refused(bad: float) -> None:
    with pytest.raises(ParameterError, match=f"augment_min_sj must be in \\(0, 1\\].*got {bad}"):
        merge_pairs(_strip(1), replace(ON, augment_min_sj=bad))
