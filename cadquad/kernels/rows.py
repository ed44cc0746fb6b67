"""Reductions along each row of a short last axis, column by column, and down the few
columns of a long (N, k) array, one column at a time.

numpy 2.4 reduces ``a.min(axis=1)`` over a short last axis (a quad's 4 corners, an
edge's 2 nodes) 10-40 x slower than the same ufunc applied column by column once there
are a few hundred rows (120 us against 3 us for 5,000 edges). These fold the columns
left to right, as the reduction does, so the values are the same to the bit (a minimum
or maximum is exact, NaN comes out as the reduction gives it; where a row holds both zeros
and its extreme is zero, the fold gives the zero a left-to-right order does, which numpy's own
reduction, in another order, need not). A sum over a short last axis is folded left to right
by numpy too (``a[..., 0] + a[..., 1] + ...``, checked on seeded shapes from (1, 2) to
(2000, 4, 2)): :func:`row_sum` gives its bits.

Down the columns it is worse: ``p.min(axis=0)`` of (N, 2 | 3) points costs 1 ms at 5,000
points and 24 ms at 130,000, the columns' own minima 9 us and 0.7 ms (numpy 2.4.6, this
machine): :func:`column_min` and :func:`column_max` take them, exact, so the same values (the
same bits but which zero comes out of a column whose extreme is zero and holds both: used
where that cannot change a result, as a span or a box's centre).

Gathering rows is slow too: ``p[quads]`` of (N, 2) points takes 265 us for 4,900 quads and
24 ms for 250,000, ``np.take(p, quads, axis=0)`` 16 us and 2 ms; ``quads[idx]`` 41 us
against 4 us (numpy 2.4.6, this machine, a structured mesh's numbering): :func:`gather`
takes them, the same values (a copy). A 1-D array's gather costs the same either way.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["row_min", "row_max", "row_any", "row_all", "row_sum", "column_min", "column_max", "gather"]


def _fold(ufunc: np.ufunc, a: NDArray) -> NDArray:
    out = a[..., 0]
    for j in range(1, a.shape[-1]):  # a loop over the (few) columns
        out = ufunc(out, a[..., j])
    return out


def row_min(a: NDArray) -> NDArray:
    """``a.min(axis=-1)``, column by column.

    Examples
    --------
    >>> row_min(np.array([[3, 1, 2], [0, 5, -1]])).tolist()
    [1, -1]
    """
    return _fold(np.minimum, a)


def row_max(a: NDArray) -> NDArray:
    """``a.max(axis=-1)``, column by column.

    Examples
    --------
    >>> row_max(np.array([[3.0, 1, 2], [0, 5, -1]])).tolist()
    [3.0, 5.0]
    """
    return _fold(np.maximum, a)


def row_any(a: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``a.any(axis=-1)`` of a boolean array, column by column.

    Examples
    --------
    >>> row_any(np.array([[False, True], [False, False]])).tolist()
    [True, False]
    """
    return _fold(np.logical_or, a)


def row_all(a: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``a.all(axis=-1)`` of a boolean array, column by column.

    Examples
    --------
    >>> row_all(np.array([[True, True], [False, True]])).tolist()
    [True, False]
    """
    return _fold(np.logical_and, a)


def row_sum(a: NDArray) -> NDArray:
    """``a.sum(axis=-1)`` over a short last axis, column by column, left to right (the
    order numpy's reduction adds them in: the same bits).

    Examples
    --------
    >>> row_sum(np.array([[3.0, 1, 2], [0, 5, -1]])).tolist()
    [6.0, 4.0]
    """
    return _fold(np.add, a)


def column_min(a: NDArray) -> NDArray:
    """``a.min(axis=0)`` of an (N, k) array with few columns, one column at a time.

    Examples
    --------
    >>> column_min(np.array([[3.0, 1], [0, 5], [2, -1]])).tolist()
    [0.0, -1.0]
    """
    return np.array([c.min() for c in a.T])  # a loop over the (few) columns


def column_max(a: NDArray) -> NDArray:
    """``a.max(axis=0)`` of an (N, k) array with few columns, one column at a time.

    Examples
    --------
    >>> column_max(np.array([[3.0, 1], [0, 5], [2, -1]])).tolist()
    [3.0, 5.0]
    """
    return np.array([c.max() for c in a.T])  # a loop over the (few) columns


def gather(a: NDArray, index: NDArray[np.integer]) -> NDArray:
    """``a[index]`` for an integer ``index`` (any shape), by ``np.take`` along the first
    axis: the same array, 4-12 x faster for the rows of an (N, k) array (module docstring).
    A boolean mask is not an index here: pass ``np.flatnonzero(mask)``.

    Examples
    --------
    >>> p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    >>> gather(p, np.array([[0, 1, 2, 3]])).shape
    (1, 4, 2)
    >>> gather(p, np.array([3, 0])).tolist()
    [[0.0, 1.0], [0.0, 0.0]]
    """
    if getattr(index, "dtype", None) == np.bool_:  # take would read it as indices 0 and 1
        raise TypeError("gather takes integer indices, not a boolean mask")
    return np.take(a, index, axis=0)
