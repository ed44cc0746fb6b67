"""One mesh per distinct face: faces given the same boundary share the work.

A part often repeats a face exactly: the 16 leads of a QFN package, the pockets of a
block, a heat sink's fins, each face's loops the same coordinates in its own frame, bit
for bit. The face meshers are pure functions of their input (the pieces' rounds are
seeded), so :func:`once` meshes such a face once and hands each repeat its own copy of
the result: the same mesh, bit for bit, at the cost of a copy. At 5k quads, qfn16's 52
pieces faces are 26 distinct ones and its 98 grid candidates 20; the heat sink's 138
grid candidates 71.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.domains.sizing import Field
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["once", "mesh_loops_once"]


def once(memo: dict[Any, Any] | None, fn: Callable[..., Any], *args: Any, **options: Any) -> Any:
    """``fn(*args, **options)``, run once per distinct input within ``memo`` (a dict the
    caller keeps for one meshing call; ``None``: run every time).

    The key is ``fn`` and the exact bytes, dtypes and shapes of the array arguments (in
    tuples and lists too) and the other arguments' values, so a hit is an input ``fn`` has
    seen bit for bit. ``fn`` must be a pure function returning a :class:`FaceMesh`, a
    tuple holding one, or values that are not changed in place (``None``, strings); a hit
    gets a copy of the result (every array its own), so no face's mesh is another's. A
    call that raises stores nothing.
    """
    if memo is None:
        return fn(*args, **options)
    key = (fn.__module__, fn.__qualname__, _key(args), _key(tuple(sorted(options.items()))))
    if key not in memo:
        out = fn(*args, **options)
        memo[key] = _copy(out)  # kept apart from the caller's, which it may change
        return out
    return _copy(memo[key])


def mesh_loops_once(
    memo: dict[Any, Any] | None,
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    **options: Any,
) -> FaceMesh:
    """:func:`~cadquad.schemes.pieces.loops.mesh_loops` ``(loops, size, **options)`` by
    :func:`once`; a graded size (a :class:`Field`, made per face) is meshed every time."""
    if isinstance(size, Field):
        return mesh_loops(loops, size, **options)
    return once(memo, mesh_loops, loops, size, **options)


def _key(value: Any) -> Any:
    """A hashable stand-in for an argument that is equal only for the same bits."""
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, tuple | list):
        return (type(value).__name__, *(_key(v) for v in value))  # a loop over a few arguments
    hash(value)  # anything else must be a plain value (a TypeError otherwise)
    return (type(value).__name__, value)


def _copy(value: Any) -> Any:
    """``value`` with every array of a :class:`FaceMesh` in it copied (the pieces' too)."""
    if isinstance(value, tuple):
        return tuple(_copy(v) for v in value)
    if not isinstance(value, FaceMesh):
        return value
    p = value.pieces
    pieces = replace(
        p,
        points=p.points.copy(),
        triangles=p.triangles.copy(),
        quads=p.quads.copy(),
        pentagons=p.pentagons.copy(),
    )
    return replace(
        value,
        points=value.points.copy(),
        quads=value.quads.copy(),
        pieces=pieces,
        band=value.band.copy(),
        coarse_node=None if value.coarse_node is None else value.coarse_node.copy(),
    )
