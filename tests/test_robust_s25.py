"""Reproducers of the failures the seeded sweep (``benchmarks/fuzz.py``) found, one test each.

Each test is the smallest input found for its failure; each failed before its fix.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import cadquad


@pytest.mark.parametrize("flag", [["--tolerance", "0.1"], ["--strict"]])
def test_cli_refuses_cad_options_on_a_polygon(tmp_path, flag):
    """The CLI used to drop --tolerance and --strict for a polygon and mesh it (exit 0), where
    the API refuses them: the option given is named on one line, exit 2, nothing written."""
    out = tmp_path / "m.inp"
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "six_sided", *flag, "-o", str(out), "--no-picture"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and flag[0].lstrip("-") in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("scheme", [None, "quads", "fan", "pieces", "mapped"])
def test_a_polygon_far_from_the_origin_meshes_valid(scheme):
    """A unit triangle 1e8 from the origin: float64 puts a node on a slanted side only to
    within an ulp of 1e8 (1.5e-8), past validate's 1e-9-of-the-size tolerance, so every
    scheme's mesh was refused (mesh() raised InvalidMeshError, or the pieces fell back and
    failed). The check now allows the coordinates' rounding, and no more."""
    tri = np.array([(0.0, 0.0), (1.0, 0.1), (0.3, 0.9)]) + (1e8, -7e7)
    m = cadquad.mesh(tri, size=0.05, scheme=scheme).validate()
    assert m.info.scheme in ("pieces", "mapped", "quads", "fan")
    assert not m.info.fallbacks or scheme is None  # the default's too-fine note only


def test_far_off_check_still_catches_a_node_off_the_side():
    """The rounding allowance is ulps of the coordinates, not a looser tolerance: a boundary
    node moved 1e-6 off its side of the far-off triangle is still refused."""
    tri = np.array([(0.0, 0.0), (1.0, 0.1), (0.3, 0.9)]) + (1e8, -7e7)
    m = cadquad.mesh(tri, size=0.05, scheme="quads")
    side = m.point_sets["side_0"]
    p = np.array(m.points)
    p[side[len(side) // 2], 1] -= 1e-6  # outward, below the side y = 0.1 x
    with pytest.raises(cadquad.errors.InvalidMeshError, match="off the boundary"):
        replace(m, points=p).validate()


def test_a_side_of_a_few_ulps_far_off_is_refused_not_meshed_inverted():
    """A 3e-9 pentagon 245 from the origin with a side of 6 ulps (1.3e-15): above the
    tolerance relative to its size (4.6e-19), so accepted, and the fan's quads at that side,
    rounded to the coordinates, came out inverted (validate refused mesh()'s result). The
    side is now two coinciding vertices, named with the rounding."""
    v = [
        (-1.1871636043086085, 245.48665018047265),
        (-1.1871636075447443, 245.48665018377287),
        (-1.187163610600121, 245.48665018058895),
        (-1.1871636075671288, 245.4866501774808),
        (-1.1871636075671275, 245.4866501774808),
    ]
    with pytest.raises(cadquad.errors.DegenerateDomainError, match=r"vertices 3 and 4 coincide.*rounding"):
        cadquad.mesh(v, scheme="fan", size=1.1122407417629616e-09)


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
def test_graded_pieces_leave_no_node_out_at_a_tiny_side(scheme):
    """A pentagon with a 1.2e-7 side and a size graded from a far corner: the graded
    lattice put a cluster of interior nodes at the tiny side that no triangle took
    (mesh() raised InvalidMeshError, '9 unused node(s)'). They are dropped before the
    pieces are made."""
    ring = [
        (-0.5300919329872952, 0.8479401762988902),
        (-0.3150049735053409, 0.9490900203178303),
        (-0.3150048547897297, 0.9490900586933272),
        (-0.3001452787643519, 0.9538935012020312),
        (0.31753313075621453, -0.9482471781514337),
    ]
    size = cadquad.Refine(near=[(0.0769345115110831, -0.9970361482607093)], size=0.0467521, growth=2.0)
    m = cadquad.mesh(ring, scheme=scheme, size=size).validate()
    assert np.bincount(m.quads.ravel(), minlength=len(m.points)).min() > 0


def _square_with_a_short_side(length):
    """The unit square with a vertex ``length`` from its corner (0, 1): a top side that short."""
    return [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (length, 1.0), (0.0, 1.0)]


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
@pytest.mark.parametrize("graded", [False, True])
def test_a_side_too_short_to_halve_is_refused_by_name(scheme, graded):
    """A side of 2.5e-10 on the unit square: above the tolerance for coinciding vertices
    (1.4e-10), so accepted, but the pieces put a node at its midpoint, 1.25e-10 from each
    end, and validate took them for one node (mesh() raised InvalidMeshError, 'nodes 16
    and 36 coincide'; the sweep's 201-gon, polygon case 6480868, had a 6.2e-10 side). The
    side is now refused, named with its length and the least that can be halved."""
    size = (lambda xy: 0.05 + 0.1 * np.asarray(xy)[:, 0]) if graded else 0.1
    with pytest.raises(
        cadquad.errors.DegenerateDomainError, match=r"side 3 .* 2\.5e-10 long, too short to halve"
    ):
        cadquad.mesh(_square_with_a_short_side(2.5e-10), scheme=scheme, size=size)


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
def test_a_side_just_long_enough_to_halve_still_meshes(scheme):
    """The refusal is no wider than the check it spares: a 3.2e-10 side (halves of 1.6e-10,
    past the 1.41e-10 tolerance) meshes, and validly."""
    m = cadquad.mesh(_square_with_a_short_side(3.2e-10), scheme=scheme, size=0.1).validate()
    assert len(m.point_sets["side_3"]) == 3  # its ends and its midpoint, distinct


def test_close_hits_among_flagged_segments_are_the_full_pairs_with_one_flagged():
    """The rows' closeness check asks only about the new row's segments (asking about all,
    on a 203-gon divided 64 times finer with rows=2, took 98 % of 59 s, polygon case 6451401,
    and then the rows were not made): the pairs it finds are exactly the full query's
    pairs with a flagged segment, each once, none lost or doubled."""
    from cadquad.schemes.pieces.closeness import close_hits

    # A thin slot (its two long sides close) and a hole near one of them, finely divided.
    t = np.linspace(0.0, 1.0, 120, endpoint=False)
    slot = np.vstack(
        [np.column_stack([4 * t, 0 * t]), [(4.0, 0.2)], np.column_stack([4 - 4 * t, 0.2 + 0 * t])]
    )
    hole = np.array([(1.0, 0.3), (1.0, 0.5), (1.4, 0.5), (1.4, 0.3)])
    rings = [slot, hole]
    sizes = lambda xy: np.full(len(xy), 0.3)  # noqa: E731
    a, b, which = close_hits(rings, sizes, 1.0)
    assert len(a) > 1000 and (which[a] != which[b]).any() and (which[a] == which[b]).any()
    rng = np.random.default_rng(4)
    for among in (rng.random(len(which)) < 0.3, np.ones(len(which), bool), np.zeros(len(which), bool)):
        fa, fb, _ = close_hits(rings, sizes, 1.0, among=among)
        want = {(x, y) for x, y in zip(a.tolist(), b.tolist(), strict=True) if among[x] or among[y]}
        got = list(zip(fa.tolist(), fb.tolist(), strict=True))
        assert len(got) == len(set(got)) and set(got) == want
        assert all(x < y for x, y in got)
