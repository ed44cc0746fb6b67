"""Session 28's sweep (``benchmarks/fuzz.py``, seeds 2801-2816, and the kinds it gained): what it found, each tested."""

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.errors import DomainError

# Narrow gaps: a vertex a hair from a side it does not touch (two holes, a hole and the
# outline, the tip of a notch and the far side of its own ring). Wider than the region's
# tolerance (1e-10 of its size) they were taken as input, but the pieces' quads across the
# gap got a flat corner (or, under twice the tolerance, midpoints one with their ends) and
# the call raised InvalidMeshError "please report it". Now a DomainError names the gap.
OUTER = shapely.box(0, 0, 4, 4)


def _two_circles(gap):
    c1 = shapely.Point(1.5, 2).buffer(0.5)
    c2 = shapely.Point(2.5 + gap, 2).buffer(0.5)
    return shapely.Polygon(OUTER.exterior.coords, [c1.exterior.coords, c2.exterior.coords])


def _hole_at_outline(gap):
    return shapely.Polygon(OUTER.exterior.coords, [[(gap, 2), (1, 1.5), (1, 2.5)]])


def _notch_tip(gap):
    return [(0, 0), (4, 0), (4, 1.9), (gap, 2), (4, 2.1), (4, 4), (0, 4)]


@pytest.mark.parametrize(
    ("make", "gap", "opts"),
    [
        (_two_circles, 1e-9, {"size": 0.2}),  # under twice the tolerance: midpoints coincide
        (_two_circles, 1e-9, {"size": 0.2, "scheme": "triangles"}),
        (_two_circles, 1e-9, {"size": 0.2, "layers": 1}),
        (_two_circles, 1e-9, {"size": cadquad.Refine(near=(2, 2), size=0.05)}),
        (_hole_at_outline, 1e-9, {"size": 0.2}),
        (_notch_tip, 1e-8, {"size": 0.2}),  # flat corners across the gap
        (_notch_tip, 1e-7, {"size": 0.2}),
    ],
)
def test_a_narrow_gap_is_named_not_please_report_it(make, gap, opts):
    with pytest.raises(DomainError, match=r"narrow a gap") as got:
        cadquad.mesh(make(gap), **opts)
    msg = str(got.value)
    assert f"is {gap:.3g} from side" in msg and "please report" not in msg
    assert "widen it to at least" in msg


@pytest.mark.parametrize("seed", range(16))
def test_gaps_either_mesh_validly_or_are_named(seed):
    """Seeded: a triangle hole a random gap (3e-10 .. 1e-4 across 4) from the outline or from
    a square hole, or a notch whose tip comes that near the far side; a random size. Never
    InvalidMeshError: a refusal names the gap (or what the triangulation could not recover
    across it); a mesh validates and has the region's area."""
    rng = np.random.default_rng(2800 + seed)
    gap = 10.0 ** rng.uniform(-9.5, -4)
    size = float(rng.choice([0.1, 0.2, 0.5]))
    y = rng.uniform(1.2, 2.8)
    u = rng.random()
    if u < 1 / 3:
        hole = [(gap, y), (1, y - 0.5), (1, y + 0.5)]
        region = shapely.Polygon(OUTER.exterior.coords, [hole])
    elif u < 2 / 3:
        w = rng.uniform(0.02, 0.3)
        region = shapely.Polygon([(0, 0), (4, 0), (4, y - w), (gap, y), (4, y + w), (4, 4), (0, 4)])
    else:
        square = [(1, 1), (2, 1), (2, 3), (1, 3)]
        region = shapely.Polygon(OUTER.exterior.coords, [square, [(2 + gap, y), (3, y - 0.5), (3, y + 0.5)]])
    try:
        m = cadquad.mesh(region, size=size)
    except DomainError as e:
        named = ("narrow a gap", "times narrower than", "closer than the tolerance", "the sharp corner at")
        assert any(n in str(e) for n in named), str(e)
        return
    m.validate()
    assert abs(m.area - region.area) <= 1e-9 * region.area


# A size above 1.3e154 on an ordinary domain: the pieces' memory estimate squared it
# (Python floats raise OverflowError on ** where they overflow) and mesh() crashed, the CLI
# with "internal error (please report it)". Found by hand widening the sweep's sizes.
@pytest.mark.parametrize("size", [1e200, 1e308, float(np.finfo(np.float64).max)])
@pytest.mark.parametrize("scheme", [None, "pieces", "triangles"])
@pytest.mark.parametrize("domain", ["six_sided", [(0, 0), (2, 0), (2, 1), (1, 0.5), (0, 1)]])
def test_a_size_far_beyond_the_domain_meshes_as_the_coarsest(domain, scheme, size):
    """Any size over the domain's diameter asks for the same, coarsest, mesh."""
    m = cadquad.mesh(domain, size=size, scheme=scheme)
    m.validate()
    coarsest = cadquad.mesh(domain, size=100.0, scheme=scheme)
    assert m.scheme == coarsest.scheme and np.array_equal(m.quads, coarsest.quads)
    assert np.array_equal(m.points, coarsest.points)


def test_the_cli_takes_a_huge_size(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "m.inp"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))  # this checkout's cadquad
    cmd = ["mesh", "six_sided", "--size", "1e308", "-o", str(out), "--no-picture"]
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", *cmd], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert r.returncode == 0, r.stderr
    assert len(cadquad.read(out).quads) == len(cadquad.mesh("six_sided", size=100.0).quads)


# fuzz case 2804071764 (kind wide): a polygon with a side 1.24e-9 long (a near-duplicate
# vertex, 2.2 times the coincidence tolerance 5.65e-10 of its size): the pieces halve it
# and their mesh is valid, but second_order() put mid-edge nodes 3.1e-10 from the ends and
# returned a mesh validate() rejects ("nodes 9 and 163 coincide"). Now refused by name.
@pytest.mark.parametrize("kind", ["quad8", "quad9"])
@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
@pytest.mark.parametrize("side", [1.2e-9, 1.5e-9, 2.0e-9, 2.3e-9, 3e-9])
def test_second_order_of_a_side_too_short_to_halve_twice_is_refused(kind, scheme, side):
    """A 4 x 4 square with its top side split ``side`` from a corner: the coincidence
    tolerance is 1e-10 of the diagonal (5.66e-10); the pieces halve the short side, so
    second order quarters it. Under four tolerances it is refused, else it validates."""
    m = cadquad.mesh([(0, 0), (4, 0), (4, 4), (side, 4), (0, 4)], size=0.5, scheme=scheme)
    m.validate()
    if side < 4 * 1e-10 * np.hypot(4, 4):
        with pytest.raises(cadquad.errors.DegenerateDomainError, match="mid-edge node would coincide"):
            m.second_order(kind)
    else:
        m.second_order(kind).validate()


# fuzz case 2807293505 (kind wide): a part 2.26e-193 across with a Refine near a line.
# GEOS's distance there loses every digit (squares of the differences underflow: NaN), so
# the field's sizes were NaN: a crash in the lattice's k-d tree, or, on a plainer plate,
# a mesh of 4 quads returned for a size a twentieth of the part (the size check compared
# NaN). Refine measures at an exact power-of-two copy near 1: the same mesh at any scale.
@pytest.mark.parametrize("as_points", [False, True])  # a shapely line (GEOS) or its points (a k-d tree)
@pytest.mark.parametrize("k", [-640, -300, 0, 500])
def test_a_refine_gives_the_same_mesh_at_any_power_of_two_scale(k, as_points):
    outer = shapely.box(0, 0, 4, 3).difference(shapely.Point(2, 1.5).buffer(0.5, 16))
    s = 2.0**k
    line = np.column_stack([np.linspace(0, 4, 41), np.zeros(41)])
    near = (lambda xy: xy) if as_points else shapely.LineString
    ref = cadquad.Refine(near=near(line * s), size=0.05 * s, growth=1.1)
    d = ref.distance(np.array([[2.0, 1.0], [1.0, 2.5]]) * s)
    assert np.array_equal(d, np.array([1.0, 2.5]) * s)
    m = cadquad.mesh(shapely.transform(outer, lambda c: c * s), size=ref, scheme="pieces")
    base = cadquad.mesh(outer, size=cadquad.Refine(near=near(line), size=0.05, growth=1.1), scheme="pieces")
    assert len(m.quads) == len(base.quads) > 1000
    assert np.array_equal(m.points / s, base.points)
