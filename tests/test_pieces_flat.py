"""The pieces at flat vertices beside very short sides (session 28).

On the random convex polygons of ``benchmarks/mapped_vs_blossom.py`` a side a few
thousandths of the size long next to a vertex of 170-179 degrees made a sliver triangle
(its apex a size away), which joined the quad beside it as a pentagon: the vertex's whole
angle in one quad, fixed there by its two boundary midpoints (worst scaled Jacobian 0.02).
Such a vertex is now the midpoint of one segment joining its neighbours
(:func:`~cadquad.schemes.pieces.boundary.flat_vertex_mids`), and no pentagon takes a
boundary node's whole angle above ``lone_corner_max``
(:func:`~cadquad.schemes.pieces.merge.absorb_triangles`).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.quality import quality
from cadquad.schemes.pieces.boundary import flat_vertex_mids, half_sides, ring_loop


def _flat_polygon(rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """A random convex polygon (3 to 8 vertices on an ellipse) with a vertex put on most
    sides at 0.002 to 0.2 sizes from one end, pushed out so that it turns 0 to 9 degrees
    (a convex polygon still), and a size giving 30 to 1000 times ``area / size^2``."""
    while True:
        t = np.unique(np.round(np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 9)))), 3))
        base = np.c_[np.cos(t), rng.uniform(0.3, 1.0) * np.sin(t)]
        if len(base) >= 3 and shapely.Polygon(base).area > 0.05:
            break
    h = float(np.sqrt(shapely.Polygon(base).area / np.exp(rng.uniform(np.log(30), np.log(1000)))))
    out = []
    for p, q in zip(base, np.roll(base, -1, axis=0), strict=True):
        out.append(p)
        length = float(np.hypot(*(q - p)))
        s = rng.uniform(0.002, 0.2) * h
        if rng.random() < 0.6 and s < 0.3 * length:
            u = (q - p) / length
            at = p + s * u if rng.random() < 0.5 else q - s * u
            out.append(at + np.array([u[1], -u[0]]) * s * np.tan(np.radians(rng.uniform(0.0, 18.0))) * 0.5)
    return np.array(out), h


def _angles(v: np.ndarray) -> np.ndarray:
    """The interior angle (degrees) at each vertex of a convex polygon."""
    a, b = np.roll(v, -1, axis=0) - v, np.roll(v, 1, axis=0) - v
    cos = (a * b).sum(axis=1) / (np.hypot(*a.T) * np.hypot(*b.T))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _lone_flat(m: cadquad.QuadMesh, v: np.ndarray, above: float) -> int:
    """How many vertices of ``v`` with an interior angle above ``above`` degrees are a corner
    of exactly one quad."""
    in_quads = np.bincount(m.quads.ravel(), minlength=len(m.points))
    node = np.hypot(*(m.points[:, None, :] - v[None]).transpose(2, 0, 1)).argmin(axis=0)
    return int(((_angles(v) > above) & (in_quads[node] == 1)).sum())


# Measured on these 60 polygons (the old code in brackets): the worst quad's lowest 0.058
# (0.030), 13 under 0.3 (33), a flat vertex in one quad on none (9). The lowest, seed 51, is
# as before: a 19-degree corner between two short sides, which this does not touch. The old
# code fails the test on 12 of the 60 (3 under the floor, 9 with a lone flat vertex).
FLOOR = 0.05


@pytest.mark.parametrize("seed", range(60))
def test_flat_vertices_beside_short_sides(seed: int) -> None:
    v, h = _flat_polygon(np.random.default_rng([28, seed]))
    m = cadquad.mesh(shapely.Polygon(v), size=h, scheme="pieces")
    assert m.validate()
    assert _lone_flat(m, v, 160.0) == 0
    assert float(quality(m)["scaled_jacobian"].min()) > FLOOR


def test_flat_vertex_is_a_midpoint() -> None:
    """A 0.01-size side beside a 175-degree vertex: that vertex becomes a segment's
    midpoint, exactly, and the side sets still run vertex to vertex."""
    turn = np.radians(5.0)
    v = np.array(
        [[0.0, 0.0], [4.0, 0.0], [4.0 + 0.01 * np.cos(turn), 0.01 * np.sin(turn)], [4.0, 3.0], [0.0, 3.0]]
    )
    ring = np.vstack([v, v[:1]])
    coarse, mid, side = ring_loop(ring, 1.0)
    c2, m2, s2 = flat_vertex_mids(coarse, mid, side, 1.0, 160.0, 0.25)
    half = half_sides(ring, m2, s2)
    at_mid = half[1::2] != half[0::2]  # the segments whose midpoint ends a side
    assert at_mid.sum() == 1 and np.array_equal(m2[at_mid][0], v[1])
    assert not (c2 == v[1]).all(axis=1).any() and (coarse == v[1]).all(axis=1).any()
    # The 2-long segment before it (over the size) split: no boundary edge over the size.
    seq = np.empty((2 * len(c2), 2))
    seq[0::2], seq[1::2] = c2, m2
    assert np.hypot(*np.diff(np.vstack([seq, seq[:1]]), axis=0).T).max() <= 1.0 + 1e-12
    m = cadquad.mesh(shapely.Polygon(v), size=1.0, scheme="pieces")
    assert m.validate()
    for s in range(len(v)):
        nodes = m.point_sets[f"side_{s}"]
        assert np.array_equal(m.points[nodes[0]], v[s]) and np.array_equal(
            m.points[nodes[-1]], v[(s + 1) % len(v)]
        )
        # every node of the set on the side, in order along it
        d = v[(s + 1) % len(v)] - v[s]
        t = (m.points[nodes] - v[s]) @ d / (d @ d)
        assert np.all(np.diff(t) > 0)
    assert _lone_flat(m, v, 160.0) == 0
