"""Submapping: one-loop CAD faces of ends, sides and corners (L, T, U, staircases).

:func:`cadquad.cad.intervals.face_turns` classifies a face's vertices (ends +1, sides 0,
corners -1, summing to 4), :func:`cadquad.cad.intervals.assign` makes the counts of its
edges in opposite logical directions sum equal, and
:func:`cadquad.schemes.pieces.submapped.submapped_face` meshes it as a lattice grid cut
into rectangles. Checked here on seeded random faces built with build123d: the scheme
recorded (``"submapped"``), the constraints on the counts, every quad strictly convex,
every inner node of valence 4, the size met, conformity with four-corner and pieces
neighbours, and a face whose grid fails going to the pieces, named with why.
"""

import warnings

import numpy as np
import pytest

import cadquad
from cadquad.cad import faces as cad_faces
from cadquad.cad import intervals
from cadquad.cad.occ import load_shape
from cadquad.cad.occ_topology import topology
from cadquad.kernels.geometry import corner_cross
from cadquad.schemes.pieces.submapped import submapped_face

bd = pytest.importorskip("build123d")


# --------------------------------------------------------------------------- shapes


def l_shape(rng):
    w, h = rng.uniform(2.0, 5.0, 2)
    a, b = rng.uniform(0.25, 0.75, 2) * (w, h)
    return [(0, 0), (w, 0), (w, b), (a, b), (a, h), (0, h)]


def t_shape(rng):
    w, h = rng.uniform(3.0, 6.0), rng.uniform(2.0, 4.0)
    stem, bar = rng.uniform(0.2, 0.5) * w, rng.uniform(0.2, 0.6) * h
    x0 = rng.uniform(0.1, 0.9) * (w - stem)
    return [
        (x0, 0),
        (x0 + stem, 0),
        (x0 + stem, h - bar),
        (w, h - bar),
        (w, h),
        (0, h),
        (0, h - bar),
        (x0, h - bar),
    ]


def u_shape(rng):
    w, h = rng.uniform(3.0, 6.0), rng.uniform(2.0, 4.0)
    arm, base = rng.uniform(0.15, 0.35, 2) * (w, h)
    return [(0, 0), (w, 0), (w, h), (w - arm, h), (w - arm, base), (arm, base), (arm, h), (0, h)]


def staircase(rng):
    steps = int(rng.integers(2, 5))
    dx, dy = rng.uniform(0.5, 1.5, steps), rng.uniform(0.5, 1.5, steps)
    x, y = np.concatenate([[0], np.cumsum(dx)]), np.concatenate([[0], np.cumsum(dy)])
    pts = [(0.0, 0.0), (x[-1], 0.0)]
    for k in range(steps, 0, -1):  # down the stairs from the top right
        pts += [(x[k], y[steps - k + 1]), (x[k - 1], y[steps - k + 1])]
    return pts[:-1] + [(0.0, y[-1])]


SHAPES = {"L": l_shape, "T": t_shape, "U": u_shape, "staircase": staircase}


def prism(points, height=1.0):
    with bd.BuildPart() as p:
        with bd.BuildSketch():
            bd.Polygon(*points, align=None)
        bd.extrude(amount=height)
    return p.part


def quiet_mesh(shape, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cadquad.mesh(shape, **kw)


def caps(m):
    """The names of the two faces of the prism in z = 0 and z = height."""
    out = []
    for name in (n for n in m.cell_sets if n.startswith("face_")):
        z = m.points[m.quads[m.cell_sets[name]]][..., 2]
        if np.ptp(z) == 0:
            out.append(name)
    return out


def scheme_of(m, name):
    names = [n for n in m.cell_sets if n.startswith("face_")]
    return m.cad.face_schemes[names.index(name)]


def check_grid(m, name, size):
    """The face's quads: strictly convex in its plane, each inner node in four quads, no
    edge longer than the size."""
    q = m.quads[m.cell_sets[name]]
    xy = m.points[q][..., :2]
    # The face's own counter-clockwise sense: quads of the bottom cap face down (-z).
    sense = np.sign(corner_cross(xy - xy[:, :1]).sum(axis=1))
    assert (sense == sense[0]).all()
    assert (corner_cross(xy - xy[:, :1]) * sense[0] > 0).all()
    side = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    sides, count = np.unique(side, axis=0, return_counts=True)
    inner = np.setdiff1d(np.unique(q), np.unique(sides[count == 1]))
    assert len(inner) > 0
    valence = np.bincount(q.ravel(), minlength=len(m.points))
    assert (valence[inner] == 4).all(), np.unique(valence[inner])
    length = np.linalg.norm(np.roll(m.points[q], -1, axis=1) - m.points[q], axis=-1)
    assert length.max() <= size * (1 + 1e-9)


# --------------------------------------------------------------------------- classification


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_turns_found(kind):
    pts = SHAPES[kind](np.random.default_rng(1))
    shape = prism(pts)
    topo = topology(load_shape(shape))
    found = 0
    for i, f in enumerate(topo.faces):  # the caps: submappable; the walls: four corners
        chain = cad_faces._chain(f.loops[0], topo.edges, i)
        t = intervals.face_turns(topo, i, chain)
        if len(chain) == len(pts):
            assert t is not None and sum(t) == 4 and t.count(-1) == (len(pts) - 4) // 2
            found += 1
        else:
            assert t is None and intervals.face_sides(topo, i, chain) is not None
    assert found == 2


def test_turns_refused():
    # A chamfered L (a 45-degree turn) and a rectangle (four corners, face_sides's).
    for pts in (
        [(0, 0), (4, 0), (4, 1), (1.5, 1), (1, 1.5), (1, 3), (0, 3)],
        [(0, 0), (4, 0), (4, 2), (0, 2)],
    ):
        topo = topology(load_shape(prism(pts)))
        face = next(i for i, f in enumerate(topo.faces) if len(f.loops[0]) == len(pts))
        chain = cad_faces._chain(topo.faces[face].loops[0], topo.edges, face)
        assert intervals.face_turns(topo, face, chain) is None


# --------------------------------------------------------------------------- the meshes


@pytest.mark.parametrize("kind", sorted(SHAPES))
@pytest.mark.parametrize("seed", range(4))
def test_random_rectilinear_faces_submapped(kind, seed):
    rng = np.random.default_rng(100 * seed + len(kind))
    pts = SHAPES[kind](rng)
    size = float(rng.uniform(0.12, 0.3))
    shape = prism(pts)
    m = quiet_mesh(shape, size=size)
    m.validate()
    cap = caps(m)
    assert len(cap) == 2
    assert m.cad.unmapped == ()
    for name in cap:
        assert scheme_of(m, name) == "submapped"
        check_grid(m, name, size)
    # The counts: on each cap, the edges in opposite logical directions sum equal (in
    # the mesh's own edge sets) and no edge has fewer pieces than its own rules ask.
    topo = topology(load_shape(shape))
    loops = {i: [cad_faces._chain(lp, topo.edges, i) for lp in f.loops] for i, f in enumerate(topo.faces)}
    for name in cap:
        i = int(name.split("_")[1])
        chain = loops[i][0]
        groups = intervals._directions(intervals.face_turns(topo, i, chain), [j for j, _ in chain])
        n = [sum(len(m.edge_sets[f"edge_{j}"]) for j in g) for g in groups]
        assert n[0] == n[2] and n[1] == n[3], n
        for j, _ in chain:
            lo = cad_faces._initial_count(topo.edges[j], size, size * cad_faces.DEFAULT_CHORD)
            assert len(m.edge_sets[f"edge_{j}"]) >= 2 * lo


def test_submapped_beside_mapped_and_pieces_faces():
    # An L prism with a round hole through its long wall: the caps are submapped, the
    # other walls four-corner grids, the holed wall the pieces; all sharing edges.
    pts = [(0, 0), (4, 0), (4, 1.5), (1.5, 1.5), (1.5, 3), (0, 3)]
    with bd.BuildPart() as p:
        with bd.BuildSketch():
            bd.Polygon(*pts, align=None)
        bd.extrude(amount=1.5)
        with bd.Locations(bd.Location((2.7, 0.75, 0.75), (90, 0, 0))):
            bd.Cylinder(0.4, 4, mode=bd.Mode.SUBTRACT)
    m = quiet_mesh(p.part, size=0.2)  # warns: the hole's cylinder is not planar
    m.validate()
    schemes = m.cad.face_schemes
    assert schemes.count("submapped") == 2
    assert "pieces" in schemes and "grid" in schemes
    for name in caps(m):
        assert scheme_of(m, name) == "submapped"
        check_grid(m, name, 0.2)
    # Conforming: every mesh edge is in two quads, but those round the unmeshed hole.
    q = m.quads
    side = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    sides, count = np.unique(side, axis=0, return_counts=True)
    assert set(count.tolist()) <= {1, 2}
    free = m.points[np.unique(sides[count == 1])]
    r = np.hypot(free[:, 0] - 2.7, free[:, 2] - 0.75)
    assert len(free) > 0 and np.allclose(r, 0.4, atol=1e-6)


@pytest.mark.parametrize(
    "points, why",
    [
        # Widening upwards (corners of 50 and 130 degrees): the bottom would have to be
        # divided 2.67 times as finely as the tops (MAX_REFINEMENT is 2): the program
        # leaves it out.
        ([(0, 0), (1, 0), (2.928, 2.298), (1.171, 2.298), (1.171, 3.298), (0, 3.298)], "times finer"),
        # Less so (60 and 120 degrees): counts found, but the slanting grid's lines
        # across are longer than the size.
        ([(0, 0), (1.5, 0), (3.0, 2.598), (1.2, 2.598), (1.2, 3.598), (0, 3.598)], "longer than size=0.2"),
    ],
)
def test_unsubmappable_face_falls_back_named(points, why):
    shape = prism(points)
    topo = topology(load_shape(shape))
    face = next(i for i, f in enumerate(topo.faces) if len(f.loops[0]) == 6)
    chain = cad_faces._chain(topo.faces[face].loops[0], topo.edges, face)
    assert intervals.face_turns(topo, face, chain) is not None
    m = quiet_mesh(shape, size=0.2)
    m.validate()
    assert m.cad.face_schemes.count("submapped") == 0
    for name in caps(m):
        assert scheme_of(m, name) == "pieces"
    named = [u for u in m.cad.unmapped if "not submapped" in u]
    assert len(named) == 2 and all(why in u for u in named), m.cad.unmapped


def test_submapped_face_refuses_open_and_touching_lattices():
    # Counts that do not close the logical polygon are refused with the numbers.
    corner = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    k = [4, 2, 2, 2, 2, 2]  # the left side one segment short
    fine = np.concatenate(
        [np.linspace(p, q, c + 1)[:-1] for p, q, c in zip(corner, np.roll(corner, -1, 0), k, strict=True)]
    )
    fm, why = submapped_face(
        fine[0::2], fine[1::2], np.cumsum([0] + k[:-1]), np.array([1, 1, 1, -1, 1, 1]), 1.0
    )
    assert fm is None and "do not close: 4 segments i+ against 4 i-, 4 j+ against 2 j-" in why


def staircase_band(k):
    """A band one unit wide climbing ``k`` unit steps: its vertices (counter-clockwise,
    no collinear ones) and their turns."""
    lower = [(0, 0)] + [p for s in range(1, k + 1) for p in ((s, s - 1), (s, s))]
    upper = [(x - 1, y + 1) for x, y in lower][::-1]
    ring = np.array(lower + [(k, k + 1)] + upper + [(-1, 0)], dtype=float)
    a, b = ring - np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0) - ring
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return ring[cross != 0], np.sign(cross[cross != 0]).astype(np.int64)


@pytest.mark.parametrize("k, meshed", [(3, True), (40, False)])
def test_staircase_band_lattice_box(k, meshed):
    # Every side divided into two: the lattice's box grows as k^2, its cells as k; a
    # long band is refused (before its box is allocated), a short one meshed.
    corner, turns = staircase_band(k)
    assert turns.sum() == 4
    nxt = np.roll(corner, -1, axis=0)
    length = np.hypot(*(nxt - corner).T).round().astype(int)
    fine = np.concatenate(
        [np.linspace(p, q, 2 * c + 1)[:-1] for p, q, c in zip(corner, nxt, length, strict=True)]
    )
    at = np.concatenate([[0], np.cumsum(2 * length)[:-1]])
    fm, why = submapped_face(fine[0::2], fine[1::2], at, turns, 1.0)
    if meshed:
        assert why == "" and len(fm.quads) == 4 * (2 * k + 1)  # the band's area, in quarter cells
        xy = fm.points[fm.quads]
        assert (corner_cross(xy - xy[:, :1]) > 0).all()
    else:
        assert fm is None and "lattice's box holds" in why and "at most 16 times" in why
