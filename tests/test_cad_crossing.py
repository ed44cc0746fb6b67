"""Boundary chords that cross each other (issue 15): divided finer, not a lost face.

A curve's chords cut across the curve by their sagitta. Where another loop comes closer
to the curve than that (a square hole whose corner is a hair from a round outline), the
face's discretized boundary crosses itself. That used to leave the face out ("the face's
boundary is not a valid polygon: Self-intersection"); the crossing segments are now
divided finer and the face meshed again, as for the segments a triangulation misses.
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad.cad import FaceNotMeshedWarning
from cadquad.schemes.pieces.loops import crossing_segments

build123d = pytest.importorskip("build123d")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"


def disc_with_square_hole(radius: float, side: float, gap: float, turn: float):
    """A disc plate with a square hole, one corner pointing out at ``gap`` from the rim,
    the hole at angle ``turn`` (degrees) about the disc's centre."""
    from build123d import Circle, Pos, Rectangle, Rot, extrude

    reach = radius - gap - side / math.sqrt(2)  # the hole's centre, from the disc's
    hole = Rot(0, 0, turn) * Pos(reach, 0) * Rot(0, 0, 45) * Rectangle(side, side)
    return extrude(Circle(radius) - hole, 1.0)


def mesh_quietly(shape, **kw) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cadquad.mesh(shape, **kw)


@pytest.mark.parametrize("seed", range(6))
def test_a_corner_near_a_round_rim_keeps_its_faces(seed):
    rng = np.random.default_rng(seed)
    radius = float(rng.uniform(5, 20))
    side = float(rng.uniform(0.1, 0.25)) * radius
    h = float(rng.uniform(0.2, 0.45)) * radius
    # Closer to the rim than the sagitta of a chord of length h: the outline's chords cut
    # across the hole's corner unless they are divided finer.
    gap = float(rng.uniform(0.15, 0.5)) * h**2 / (8 * radius)
    turn = float(rng.uniform(0, 360))
    part = disc_with_square_hole(radius, side, gap, turn)
    m = mesh_quietly(part, size=h).validate()
    assert m.cad.failed == ()
    assert len(m.cad.faces) == 6  # the two caps and the hole's four walls
    # the hole's outer corner, a hair from the rim, is a node of both caps
    t = math.radians(turn)
    corner = (radius - gap) * np.array([math.cos(t), math.sin(t)])
    for z in (0.0, 1.0):
        assert np.linalg.norm(m.points - [*corner, z], axis=1).min() < 1e-6 * radius


def test_the_faces_are_meshed_where_they_crossed_before():
    # A case the old code lost (both caps: "Self-intersection"), at three sizes.
    part = disc_with_square_hole(10.0, 2.0, 0.05, 45.0)
    for h in (2.0, 3.0, 4.0):
        m = mesh_quietly(part, size=h).validate()
        assert m.cad.failed == ()
        longest = np.linalg.norm(np.diff(m.points[m.quads[:, [0, 1, 2, 3, 0]]], axis=1), axis=2).max()
        assert longest <= h * (1 + 1e-9)


def test_crossing_segments_names_the_crossing_pair_first():
    outer = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    hole = np.array([[3.5, 1.0], [4.5, 2.0], [3.5, 3.0], [2.5, 2.0]])  # its corner pokes out
    coarse = np.concatenate([outer, hole])
    ring = np.arange(4)
    segments = np.concatenate(
        [np.stack([ring, np.roll(ring, -1)], axis=1), 4 + np.stack([ring, np.roll(ring, -1)], axis=1)]
    )
    got = crossing_segments(coarse, segments)
    assert set(got.tolist()) == {1, 4, 5}  # the outline's right side, the hole's two sides at (4.5, 2)
    import shapely

    a, b = shapely.linestrings(coarse[segments[got[:2]]])
    assert a.crosses(b)


def test_neighbours_and_touching_loops_are_not_crossings():
    rng = np.random.default_rng(3)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 12))
    outer = np.stack([np.cos(angles), np.sin(angles)], axis=1) * 5
    hole = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    coarse = np.concatenate([outer, hole])
    r1, r2 = np.arange(12), np.arange(4)
    segments = np.concatenate(
        [np.stack([r1, np.roll(r1, -1)], axis=1), 12 + np.stack([r2, np.roll(r2, -1)], axis=1)]
    )
    assert len(crossing_segments(coarse, segments)) == 0
    # a hole touching the outline at one of its vertices: touching, not crossing
    touch = outer[0] * np.array([[1.0], [0.8], [0.8]]) + np.array([[0, 0], [0.3, 0.0], [0.0, 0.3]])
    coarse2 = np.concatenate([outer, touch])
    r3 = np.arange(3)
    seg2 = np.concatenate(
        [np.stack([r1, np.roll(r1, -1)], axis=1), 12 + np.stack([r3, np.roll(r3, -1)], axis=1)]
    )
    assert len(crossing_segments(coarse2, seg2)) == 0


def test_a_crossing_that_stays_is_named_as_such():
    # The corpus' horn: two tangent arcs of a half circle each meet in a 0-degree tip. At
    # this size both get the same count, their first chords from the tip lie on one line,
    # and dividing both finer keeps it so: the faces are left out with that reason.
    sys.path.insert(0, str(CORPUS.parents[2] / "benchmarks"))
    from cad_corpus import describe

    path = CORPUS / "horn_plate.step"
    h = describe(path).diagonal / 16
    with pytest.warns(FaceNotMeshedWarning, match="cross each other"):
        m = cadquad.mesh(str(path), size=h)
    assert m.cad.failed and all("cross each other" in f for f in m.cad.failed)
    m.validate()
