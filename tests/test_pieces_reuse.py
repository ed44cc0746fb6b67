"""Faces repeated exactly are meshed once (cadquad.schemes.pieces.reuse): the same mesh, bit
for bit, and every face its own arrays."""

from __future__ import annotations

import numpy as np

from cadquad.domains.sizing import Field, cad_size_field
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.reuse import _key, mesh_loops_once, once


def _loops() -> list[tuple[np.ndarray, np.ndarray]]:
    """An L-shaped outline (counter-clockwise) with a square hole (clockwise), as coarse
    nodes and segment midpoints (a loop over the polygon's sides)."""
    outer = np.array([[0, 0], [4, 0], [4, 1.5], [1.5, 1.5], [1.5, 3], [0, 3]], dtype=np.float64)
    hole = np.array([[0.4, 0.4], [0.4, 0.9], [0.9, 0.9], [0.9, 0.4]], dtype=np.float64)
    out = []
    for corners in (outer, hole):
        # Each side in pieces of at most 0.25, so any size from 0.125 up may mesh it.
        nxt = np.roll(corners, -1, axis=0)
        k = np.ceil(np.linalg.norm(nxt - corners, axis=1) / 0.25).astype(int)
        c = np.concatenate(
            [a + np.arange(n)[:, None] / n * (b - a) for a, b, n in zip(corners, nxt, k, strict=True)]
        )
        out.append((c, 0.5 * (c + np.roll(c, -1, axis=0))))
    return out


def _arrays(fm) -> list[np.ndarray]:
    p = fm.pieces
    return [fm.points, fm.quads, fm.band, p.points, p.triangles, p.quads, p.pentagons]


OPTIONS = {"smooth": True, "merge": True, "improve": False, "shared": False}


def test_a_repeated_face_gets_the_same_mesh_bit_for_bit_and_its_own_arrays():
    memo: dict = {}
    first = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)
    again = mesh_loops_once(memo, _loops(), 0.35, **OPTIONS)  # equal loops, other arrays
    fresh = mesh_loops(_loops(), 0.35, **OPTIONS)
    assert len(memo) == 1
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
    moved = [(c + 1e-12, m + 1e-12) for c, m in _loops()]  # not the same bits
    mesh_loops_once(memo, moved, 0.35, **OPTIONS)
    b = mesh_loops_once(memo, _loops(), 0.2, **OPTIONS)
    c = mesh_loops_once(memo, _loops(), 0.35, **{**OPTIONS, "merge": False})
    assert len(memo) == 4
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
