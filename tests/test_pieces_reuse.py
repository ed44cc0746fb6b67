"""Faces repeated exactly are meshed once (cadquad.schemes.pieces.reuse): the same mesh, bit
for bit, and every face its own arrays; faces repeated turned by quarter turns and moved get
the first one's mesh turned onto their own boundary."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.domains.sizing import Field, cad_size_field
from cadquad.schemes.pieces import reuse
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.reuse import _key, mesh_loops_once, once


def _loops() -> list[tuple[np.ndarray, np.ndarray]]:
    """An L-shaped outline (counter-clockwise) with a square hole (clockwise), as coarse
    nodes and segment midpoints (a loop over the polygon's sides)."""
    outer = np.array([[0, 0], [4, 0], [4, 1.5], [1.5, 1.5], [1.5, 3], [0, 3]], dtype=np.float64)
    hole = np.array([[0.4, 0.4], [0.4, 0.9], [0.9, 0.9], [0.9, 0.4]], dtype=np.float64)
    # Each side in pieces of at most 0.25, so any size from 0.125 up may mesh it.
    return [_divided(corners, 0.25) for corners in (outer, hole)]


def _divided(corners: np.ndarray, piece: float) -> tuple[np.ndarray, np.ndarray]:
    """A loop's coarse nodes (each side in pieces of at most ``piece``) and their segments'
    midpoints (a loop over the polygon's sides)."""
    nxt = np.roll(corners, -1, axis=0)
    k = np.ceil(np.linalg.norm(nxt - corners, axis=1) / piece).astype(int)
    c = np.concatenate(
        [a + np.arange(n)[:, None] / n * (b - a) for a, b, n in zip(corners, nxt, k, strict=True)]
    )
    return c, 0.5 * (c + np.roll(c, -1, axis=0))


def _arrays(fm) -> list[np.ndarray]:
    p = fm.pieces
    return [fm.points, fm.quads, fm.band, p.points, p.triangles, p.quads, p.pentagons]


OPTIONS = {"smooth": True, "merge": True, "improve": False, "shared": False}


def _count_mesh_loops(monkeypatch) -> list:
    """A list that gets one entry per face :func:`mesh_loops` meshes from now on."""
    calls: list = []

    def counted(*args, **options):
        calls.append(1)
        return mesh_loops(*args, **options)

    monkeypatch.setattr(reuse, "mesh_loops", counted)
    return calls


def test_a_repeated_face_gets_the_same_mesh_bit_for_bit_and_its_own_arrays():
    memo: dict = {}
    first = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)
    again = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)  # equal loops, other arrays
    fresh = mesh_loops(_loops(), 0.35, **OPTIONS)
    assert len(_exact(memo)) == 1
    assert again.n_boundary == fresh.n_boundary == first.n_boundary
    for a, b, c in zip(_arrays(first), _arrays(again), _arrays(fresh), strict=True):
        assert a.dtype == b.dtype == c.dtype
        assert a.tobytes() == b.tobytes() == c.tobytes()
        assert not np.shares_memory(a, b)
    # A caller that changes its face's mesh changes no other face's, nor the next repeat's.
    first.points[:] = np.nan
    again.points[:] = -1.0
    third = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)
    assert third.points.tobytes() == fresh.points.tobytes()


def test_other_loops_sizes_or_options_are_meshed_afresh():
    memo: dict = {}
    a = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)
    wider = [(c * [1.001, 1.0], m * [1.001, 1.0]) for c, m in _loops()]  # not the same shape
    mesh_loops_once(memo, wider, 0.35, **OPTIONS)
    b = mesh_loops_once(memo, _loops(), 0.2, **OPTIONS)
    c = mesh_loops_once(memo, _loops(), 0.35, **{**OPTIONS, "merge": False})
    assert len(_exact(memo)) == 4
    assert len(b.quads) > len(a.quads)  # the finer size's own mesh, not the coarser one's
    assert c.quads.tobytes() == mesh_loops(_loops(), 0.35, **{**OPTIONS, "merge": False}).quads.tobytes()


def test_a_graded_size_or_no_memo_is_never_kept():
    memo: dict = {}
    graded = cad_size_field(lambda p: np.full(len(p), 0.35))
    assert isinstance(graded, Field)
    mesh_loops_once(memo, _loops(), graded, **OPTIONS)
    assert memo == {}
    fm = mesh_loops_once(None, _loops(), 0.35, **OPTIONS)
    assert fm.points.tobytes() == mesh_loops(_loops(), 0.35, **OPTIONS).points.tobytes()


def test_once_keeps_any_pure_face_mesher_and_its_none():
    from cadquad.schemes.pieces.grid import grid_face

    calls = []

    def counted(c, m):  # grid_face, counting the calls that reach it
        calls.append(1)
        return grid_face(c, m)

    c = np.array([[0.0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    m = 0.5 * (c + np.roll(c, -1, axis=0))
    memo: dict = {}
    a, b = once(memo, counted, c, m), once(memo, counted, c.copy(), m.copy())
    assert len(calls) == 1 and a.points.tobytes() == b.points.tobytes()
    assert not np.shares_memory(a.quads, b.quads)
    tri = c[[0, 2, 3]], m[[0, 2, 3]]  # a triangle: not a grid, and that is kept too
    assert once(memo, counted, *tri) is None and once(memo, counted, *tri) is None
    assert len(calls) == 2
    assert len(memo) == 2
    # The same bytes in another shape or dtype are another input.
    keys = {_key(c), _key(c.reshape(3, 4)), _key(c.view(np.int64))}
    assert len(keys) == 3


def _exact(memo: dict) -> list:
    """The memo's entries for inputs seen bit for bit (not the turned faces' table)."""
    return [k for k in memo if k[0] != "congruent"]


def _turn(uv: np.ndarray, k: int) -> np.ndarray:
    """``uv`` turned ``k`` quarter turns counter-clockwise (the test's own arithmetic)."""
    for _ in range(k % 4):
        uv = np.column_stack([-uv[:, 1], uv[:, 0]])
    return uv


def _placed(loops, k: int, at, starts, holes):
    """``loops`` turned ``k`` quarter turns, moved to ``at``, loop r started at its node
    ``starts[r]`` and the holes listed in the order ``holes``."""
    out = []
    for r in (0, *holes):
        c, m = loops[r]
        c, m = _turn(c, k) + at, _turn(m, k) + at
        out.append((np.roll(c, -starts[r], axis=0), np.roll(m, -starts[r], axis=0)))
    return out


def _check_valid(fm, loops) -> None:
    """The face's mesh covers the face once: boundary nodes exactly the loops', every quad
    counter-clockwise and convex, the areas adding up to the face's, no node unused."""
    coarse = np.concatenate([c for c, _ in loops])
    mids = np.concatenate([m for _, m in loops])
    nb = len(coarse)
    assert fm.n_boundary == 2 * nb
    assert fm.points[:nb].tobytes() == coarse.tobytes()
    assert fm.points[nb : 2 * nb].tobytes() == mids.tobytes()
    face = shapely.Polygon(loops[0][0], [c for c, _ in loops[1:]])
    mesh = cadquad.QuadMesh(fm.points, fm.quads, region=face)
    mesh.validate()  # raises, naming the problem, if not valid (Euler: the holes counted)
    # Curved loops would bulge by their midpoints; these are straight: the areas agree.
    assert mesh.area == pytest.approx(face.area, rel=1e-12)
    assert np.array_equal(np.unique(fm.quads), np.arange(len(fm.points)))


def _two_holes() -> list[tuple[np.ndarray, np.ndarray]]:
    """The L with a second, triangular hole, so the holes' order matters."""
    loops = _loops()
    tri = np.array([[2.6, 0.5], [3.4, 1.0], [3.4, 0.5]])  # clockwise
    nxt = np.roll(tri, -1, axis=0)
    c = np.concatenate([a + np.arange(4)[:, None] / 4 * (b - a) for a, b in zip(tri, nxt, strict=True)])
    return [*loops, (c, 0.5 * (c + np.roll(c, -1, axis=0)))]


def test_a_face_turned_and_moved_gets_the_first_ones_mesh_turned(monkeypatch):
    calls = _count_mesh_loops(monkeypatch)
    memo: dict = {}
    loops = _two_holes()
    first = mesh_loops_once(memo, loops, 0.35, **OPTIONS)
    at = np.array([123.25, -40.5])
    for k, starts, holes in [(1, (3, 2, 5), (2, 1)), (2, (0, 1, 1), (1, 2)), (3, (7, 0, 3), (2, 1))]:
        placed = _placed(loops, k, at, starts, holes)
        fm = mesh_loops_once(memo, placed, 0.35, **OPTIONS)
        _check_valid(fm, placed)
        assert len(fm.quads) == len(first.quads) and np.array_equal(fm.band, first.band)
        # The first face's interior nodes, turned and moved, in the same order.
        inner = slice(first.n_boundary, None)
        assert np.allclose(fm.points[inner], _turn(first.points[inner], k) + at, rtol=0, atol=1e-12)
        # The same quads, by where their corners are.
        assert np.allclose(
            fm.points[fm.quads],
            _turn(first.points[first.quads].reshape(-1, 2), k).reshape(-1, 4, 2) + at,
            atol=1e-12,
        )
    assert len(calls) == 1


def test_a_face_close_to_a_turned_one_but_not_it_is_meshed_afresh(monkeypatch):
    calls = _count_mesh_loops(monkeypatch)
    memo: dict = {}
    loops = _loops()
    mesh_loops_once(memo, loops, 0.35, **OPTIONS)
    nudged = _placed(loops, 1, np.zeros(2), (0, 0), (1,))
    nudged[1] = (
        nudged[1][0] + [1e-8, 0],
        nudged[1][1] + [1e-8, 0],
    )  # the hole 1e-8 off: on the key's grid, not a turn
    fm = mesh_loops_once(memo, nudged, 0.35, **OPTIONS)
    _check_valid(fm, nudged)
    mirrored = [(c[::-1] * [-1, 1], np.roll(m[::-1], -1, axis=0) * [-1, 1]) for c, m in loops]  # not a turn
    mesh_loops_once(memo, mirrored, 0.35, **OPTIONS)
    mesh_loops_once(memo, _placed(loops, 2, np.ones(2), (0, 0), (1,)), 0.35, **{**OPTIONS, "smooth": False})
    assert len(calls) == 4


def test_seeded_random_faces_turned_and_moved_get_valid_meshes(monkeypatch):
    calls = _count_mesh_loops(monkeypatch)
    rng = np.random.default_rng(2027)
    for _ in range(6):  # a loop over random faces
        n = int(rng.integers(6, 11))
        angles = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) * (2 * np.pi / n)  # gaps under 1.7 rad
        radii = rng.uniform(3.0, 4.0, n)
        corners = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])  # star-shaped, ccw
        hole = 0.8 * np.array(
            [[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=np.float64
        )  # cw, 2 clear of every side
        loops = [_divided(poly, 0.4) for poly in (corners, hole)]
        memo: dict = {}
        first = mesh_loops_once(memo, loops, 0.3, **OPTIONS)
        _check_valid(first, loops)
        turn = int(rng.integers(1, 4))
        placed = _placed(
            loops,
            turn,
            rng.uniform(-1e3, 1e3, 2),
            tuple(int(rng.integers(0, len(c))) for c, _ in loops),
            (1,),
        )
        fm = mesh_loops_once(memo, placed, 0.3, **OPTIONS)
        _check_valid(fm, placed)
        assert len(fm.quads) == len(first.quads)
        assert len(_exact(memo)) == 2 and sum(k[0] == "congruent" for k in memo) == 1
    assert len(calls) == 6  # each random face meshed once, its turned copy not


def test_turned_faces_end_with_the_best_of_their_worst_quad_searches():
    from dataclasses import replace

    from cadquad.kernels.geometry import scaled_jacobian
    from cadquad.schemes.pieces.improve import improve_faces
    from cadquad.schemes.pieces.params import DEFAULT

    def worst(points, fm) -> float:
        return float(scaled_jacobian(points[fm.quads]).min())

    memo: dict = {}
    loops = _two_holes()
    first = mesh_loops_once(memo, loops, 0.35, **OPTIONS)
    at = np.array([-7.0, 3.5])
    copies = [
        mesh_loops_once(memo, _placed(loops, k, at * k, starts, (2, 1)), 0.35, **OPTIONS)
        for k, starts in [(1, (2, 4, 1)), (2, (5, 0, 3)), (3, (1, 1, 1))]
    ]
    assert all(c.turned is not None and c.turned.source is first for c in copies)
    faces = [first, *copies]
    # The same searches, each face on its own (what the faces would end with unpaired).
    alone = improve_faces([replace(f, turned=None) for f in faces], 0.35)
    raised = improve_faces(faces, 0.35)
    best = max(worst(p, f) for p, f in zip(alone, faces, strict=True))
    assert best > worst(first.points, first)  # the searches raised the worst quad
    for p, f, k in zip(raised, faces, range(4), strict=True):
        assert worst(p, f) == pytest.approx(best, abs=1e-9)
        assert p[: f.n_boundary].tobytes() == f.points[: f.n_boundary].tobytes()  # the boundary stays
        inner = slice(f.n_boundary, None)
        assert np.allclose(p[inner], _turn(raised[0][inner], k) + at * k, rtol=0, atol=1e-12)
    # Without its source among the faces, a turned face is still raised. On faces meshed
    # without the steps after smoothing: with them (the default) the band's worst quads of
    # this small face are raised already (``repair.raise_band``) and the search ties.
    off = replace(DEFAULT, repair=False, cleanup=False, resmooth=None)
    memo_off: dict = {}
    mesh_loops_once(memo_off, loops, 0.35, params=off, **OPTIONS)
    copy = mesh_loops_once(memo_off, _placed(loops, 1, at, (2, 4, 1), (2, 1)), 0.35, params=off, **OPTIONS)
    assert copy.turned is not None
    lone = improve_faces([copy], 0.35)[0]
    assert worst(lone, copy) > worst(copy.points, copy)
