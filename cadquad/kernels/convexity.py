"""Strict convexity of many 2-D quads, checked in cache-sized blocks.

The check :meth:`cadquad.QuadMesh.validate` makes of every corner (its cross product
positive, its sine at least ``TOL.corner_sine``), as
:func:`cadquad.kernels.validity.not_strictly_convex` states it, computed corner by corner
on blocks of :data:`BLOCK` quads. Over a whole 300k-quad array every numpy temporary is
megabytes and each of the check's few dozen steps streams through memory; on blocks they
stay in the cache: 4-5x less CPU at 300k quads. The steps are elementwise and in the
same order, so the values (and the verdicts) are the same to the bit.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL

__all__ = ["not_strictly_convex", "strictly_convex", "corner_blocks", "refused", "BLOCK"]

#: Quads per block: 8192 quads' corner columns (64 kB each) and their temporaries fit
#: in a core's L2 cache (measured 2048 / 8192 / 32768: 25 / 17 / 17 ms at 302k quads,
#: 92 ms on the whole array at once).
BLOCK = 8192


def corner_blocks(
    points: NDArray[np.float64], quads: NDArray[np.int64]
) -> Iterator[tuple[int, list[NDArray[np.float64]], list[NDArray[np.float64]]]]:
    """The quads' corner coordinates, block by block: ``(start, x, y)``, ``x[k]`` and
    ``y[k]`` corner ``k``'s coordinates of quads ``start .. start + BLOCK`` (gathered from
    the points' own coordinate columns: a sixth of ``points[quads]``'s CPU at 300k quads).

    Examples
    --------
    >>> [(a, x[2].tolist()) for a, x, y in corner_blocks(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]]), np.array([[0, 1, 2, 3]]))]
    [(0, [1.0])]
    """
    px, py = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    for a in range(0, len(quads), BLOCK):  # a loop over blocks
        q = quads[a : a + BLOCK]
        yield a, [px[q[:, k]] for k in range(4)], [py[q[:, k]] for k in range(4)]


def refused(
    x: list[NDArray[np.float64]], y: list[NDArray[np.float64]], lengths: NDArray[np.float64] | None = None
) -> NDArray[np.bool_]:
    """The verdicts of one block, its corners' coordinates ``x[k]``, ``y[k]`` (each (M,));
    its edge lengths written to ``lengths`` (M, 4) if given."""
    # Cross products of the corners relative to corner 0 (validity's ``xy - xy[:, :1]``).
    dx, dy = [c - x[0] for c in x], [c - y[0] for c in y]
    ex = [dx[(k + 1) % 4] - dx[k] for k in range(4)]
    ey = [dy[(k + 1) % 4] - dy[k] for k in range(4)]
    ln = []
    for k in range(4):  # the edge lengths, from the coordinates themselves
        a, b = x[(k + 1) % 4] - x[k], y[(k + 1) % 4] - y[k]
        ln.append(np.sqrt(a * a + b * b))
        if lengths is not None:
            lengths[:, k] = ln[k]
    bad = None
    for k in range(4):  # a loop over the four corners
        cross = ex[k - 1] * ey[k] - ey[k - 1] * ex[k]
        sine = np.abs(cross) / np.maximum(ln[k - 1] * ln[k], TOL.divisor)
        flag = (cross <= 0) | (sine < TOL.corner_sine)
        bad = flag if bad is None else bad | flag
    return bad


def _block(xy: NDArray[np.float64], lengths: NDArray[np.float64] | None) -> NDArray[np.bool_]:
    return refused([xy[:, k, 0] for k in range(4)], [xy[:, k, 1] for k in range(4)], lengths)


def not_strictly_convex(
    xy: NDArray[np.float64], lengths: NDArray[np.float64] | None = None
) -> NDArray[np.bool_]:
    """Per 2-D quad of ``xy`` (M, 4, 2): whether a corner's cross product is not positive
    or its sine is under ``TOL.corner_sine``. ``lengths``: an (M, 4) array to receive the
    edge lengths ``|L_k|`` (edge ``k`` leaves corner ``k``), as
    :func:`~cadquad.kernels.geometry.edge_lengths` gives them.

    Examples
    --------
    >>> not_strictly_convex(np.array([[[0.0, 0], [1, 0], [1, 1], [0, 1]], [[0, 0], [1, 0], [2, 0], [0, 1]]]))
    array([False,  True])
    """
    out = np.empty(len(xy), dtype=bool)
    for a in range(0, len(xy), BLOCK):  # a loop over blocks
        out[a : a + BLOCK] = _block(xy[a : a + BLOCK], None if lengths is None else lengths[a : a + BLOCK])
    return out


def strictly_convex(xy: NDArray[np.float64]) -> bool:
    """Whether no quad of ``xy`` (M, 4, 2) is :func:`not_strictly_convex` (stops at the
    first block holding one).

    Examples
    --------
    >>> strictly_convex(np.array([[[0.0, 0], [1, 0], [2, 0], [0, 1]]]))  # a triangle
    False
    """
    return not any(_block(xy[a : a + BLOCK], None).any() for a in range(0, len(xy), BLOCK))
