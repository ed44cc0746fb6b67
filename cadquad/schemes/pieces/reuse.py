"""One pieces mesh per distinct face: faces given the same loops share the work.

A part often repeats a face exactly: the 16 leads of a QFN package, the pockets of a
block, each face's loops the same coordinates in its own frame, bit for bit. The pieces
mesher is a pure function of its input (its rounds are seeded), so
:func:`mesh_loops_once` meshes such a face once and hands each repeat its own copy of
the result: the same mesh, bit for bit, at the cost of a copy (on qfn16 at 5k quads,
52 pieces faces are 26 distinct ones).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.domains.sizing import Field
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["mesh_loops_once"]


def mesh_loops_once(
    memo: dict[Any, FaceMesh] | None,
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    **options: Any,
) -> FaceMesh:
    """:func:`~cadquad.schemes.pieces.loops.mesh_loops` ``(loops, size, **options)``, run
    once per distinct input within ``memo`` (a dict the caller keeps for one meshing call).

    The key is the loops' exact bytes and shapes, the size and the options, so a hit is an
    input the mesher has seen bit for bit; it gets a copy of that result (every array its
    own), so no face's mesh is another's. A graded size (a :class:`Field`, made per face)
    or ``memo=None`` meshes every time. A call that raises stores nothing.
    """
    if memo is None or isinstance(size, Field):
        return mesh_loops(loops, size, **options)
    key = (
        float(size),
        tuple(sorted(options.items())),
        tuple((c.dtype.str, c.shape, c.tobytes(), m.dtype.str, m.shape, m.tobytes()) for c, m in loops),
    )
    seen = memo.get(key)
    if seen is None:
        fm = mesh_loops(loops, size, **options)
        memo[key] = _copy(fm)  # kept apart from the caller's, which it may change
        return fm
    return _copy(seen)


def _copy(fm: FaceMesh) -> FaceMesh:
    """``fm`` with every array copied (the pieces' too)."""
    p = fm.pieces
    pieces = replace(
        p,
        points=p.points.copy(),
        triangles=p.triangles.copy(),
        quads=p.quads.copy(),
        pentagons=p.pentagons.copy(),
    )
    return replace(
        fm,
        points=fm.points.copy(),
        quads=fm.quads.copy(),
        pieces=pieces,
        band=fm.band.copy(),
        coarse_node=None if fm.coarse_node is None else fm.coarse_node.copy(),
    )
