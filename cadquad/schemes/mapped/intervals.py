"""``scheme="mapped"``, interval assignment: the division count of every patch side from ``size``.

CUBIT's interval assignment, for the layouts of :mod:`~cadquad.schemes.mapped.layouts`:
every logical side ``e`` (a polyline between two layout corners) gets an integer count
``n_e`` of pieces, subject to

- *size*: ``n_e >= need_e``, the pieces each polyline segment needs to be no longer
  than ``h`` (``ceil(segment / h)``, summed over the polygon sides the chain runs along);
- *mappability*: the opposite sides of every structured patch have equal counts, a
  patch side made of several sides (a composite: the caps' chords seen from the block)
  counting the sum of its parts; a side shared by two patches is one variable, so the
  counts conform by construction.

Among the counts that satisfy these, the one with the least relative refinement
``sum n_e / ideal_e`` (``ideal_e = max(1, length_e / h)``) is taken: where a side
must be refined beyond its own need to match its opposite, the cost says to refine
the long sides (whose pieces are closest to ``h``) rather than the short ones. The
equalities are homogeneous with positive coefficients and the bounds are lower bounds
only, so a solution always exists (every count ``m`` large enough is one, for the
layouts here); it is a tiny integer program (tens of variables), solved exactly by
HiGHS through :func:`scipy.optimize.milp` when a composite side couples the sums,
and by classes of tied sides otherwise (each class at the largest need of its members,
which is then optimal).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL

__all__ = ["needed", "needed_rows", "padded", "assign", "relaxed", "Constraint"]

#: One mappability constraint: the sides of the left sum equal those of the right.
Constraint = tuple[list[tuple[int, int]], list[tuple[int, int]]]


def needed(poly: NDArray[np.float64], h: float) -> int:
    """Pieces a polyline needs so no piece is longer than ``h``: each of its segments
    at least ``ceil(length / h)`` (and one)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    return int(np.maximum(1, np.ceil(seg / h - TOL.count)).sum())


def padded(polys: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Polylines as the rows of one array, each padded by repeating its last point."""
    m = max(len(q) for q in polys)
    rows = np.empty((len(polys), m, 2))
    for r, q in enumerate(polys):  # a loop over patch sides
        rows[r, : len(q)] = q
        rows[r, len(q) :] = q[-1]
    return rows


def needed_rows(rows: NDArray[np.float64], size: NDArray, h: float) -> NDArray[np.int64]:
    """:func:`needed` of each polyline ``rows[r, :size[r]]`` of :func:`padded` rows, in one
    set of calls (the padding's segments left out; sums of whole numbers: exact in any order)."""
    d = rows[:, 1:] - rows[:, :-1]
    per_seg = np.maximum(1, np.ceil(np.hypot(d[..., 0], d[..., 1]) / h - TOL.count))
    real = np.arange(rows.shape[1] - 1) < (size - 1)[:, None]
    return np.where(real, per_seg, 0.0).sum(axis=1).astype(np.int64)


def _length(poly: NDArray[np.float64]) -> float:
    return float(np.hypot(*np.diff(poly, axis=0).T).sum())


def assign(
    sides: dict[tuple[int, int], NDArray[np.float64]],
    constraints: list[Constraint],
    h: float,
    minimum: dict[tuple[int, int], int] | None = None,
) -> dict[tuple[int, int], int]:
    """Counts of every side (both directions) meeting ``h`` and the ``constraints``.

    Parameters
    ----------
    sides : dict of (a, b) -> (p, 2) float64
        Each side's polyline, under both ``(a, b)`` and ``(b, a)``.
    constraints : list of (left, right)
        Lists of sides (either direction) whose counts must sum equal.
    h : float
        The element size: every piece at most ``h`` long (on the side's polyline).
    minimum : dict of (a, b) -> int, optional
        Extra lower bounds (either direction).

    Returns
    -------
    dict of (a, b) -> int
        The count of each side, under both directions.

    Examples
    --------
    A 3 x 1 rectangle as one patch, ``h = 0.5``: six pieces along, two across.

    >>> c = {(0, 1): [[0, 0], [3, 0]], (1, 2): [[3, 0], [3, 1]], (3, 2): [[0, 1], [3, 1]], (0, 3): [[0, 0], [0, 1]]}
    >>> c = {k: np.array(p, dtype=float) for k, p in c.items()}
    >>> n = assign(c, [([(0, 1)], [(3, 2)]), ([(1, 2)], [(0, 3)])], 0.5)
    >>> n[(0, 1)], n[(2, 3)], n[(1, 2)]
    (6, 6, 2)
    """
    keys = sorted({(min(a, b), max(a, b)) for a, b in sides})
    index = {k: i for i, k in enumerate(keys)}
    polys = [sides[k] if k in sides else sides[k[::-1]] for k in keys]
    lo = needed_rows(padded(polys), np.array([len(q) for q in polys]), h)
    for (a, b), m in (minimum or {}).items():
        i = index[(min(a, b), max(a, b))]
        lo[i] = max(lo[i], int(m))

    def var(key: tuple[int, int]) -> int:
        return index[(min(key), max(key))]

    if all(len(left) == 1 and len(right) == 1 for left, right in constraints):
        # Only ties between single sides: classes of tied sides, each at its largest need.
        parent = list(range(len(keys)))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for left, right in constraints:
            parent[root(var(left[0]))] = root(var(right[0]))
        roots = np.array([root(i) for i in range(len(keys))])
        top = np.zeros(len(keys), dtype=np.int64)
        np.maximum.at(top, roots, lo)
        n = top[roots]
    else:
        ideal = np.array([max(1.0, _length(q) / h) for q in polys])
        n = _milp(constraints, var, lo, ideal, len(keys))
    out: dict[tuple[int, int], int] = {}
    for k, c in zip(keys, n, strict=True):
        out[k] = out[k[::-1]] = int(c)
    return out


def _milp(constraints, var, lo, ideal, nvar) -> NDArray[np.int64]:  # noqa: ANN001
    """The integer program: minimise ``sum n / ideal`` subject to the equalities and
    ``n >= lo`` (HiGHS, exact; the problem has tens of variables)."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    rows = np.zeros((len(constraints), nvar))
    for r, (left, right) in enumerate(constraints):
        for key in left:
            rows[r, var(key)] += 1.0
        for key in right:
            rows[r, var(key)] -= 1.0
    res = milp(
        c=1.0 / ideal,
        constraints=LinearConstraint(rows, 0.0, 0.0),
        integrality=np.ones(nvar),
        bounds=Bounds(lo.astype(float), np.inf),
    )
    if res.x is None:  # cannot happen for the layouts here (uniform large counts solve them)
        raise RuntimeError(f"interval assignment found no counts: {res.message}")
    n = np.round(res.x).astype(np.int64)
    if np.any(rows @ n != 0) or np.any(n < lo):
        raise RuntimeError("interval assignment's integer solution does not meet its constraints")
    return n


def relaxed(
    sides: dict[tuple[int, int], NDArray[np.float64]],
    constraints: list[Constraint],
    h: float,
    minimum: dict[tuple[int, int], int] | None = None,
) -> dict[tuple[int, int], int]:
    """Counts as :func:`assign`'s, but each constraint's two sums may differ by an even
    number, the larger at most ``3 x smaller - 2`` (a transition patch,
    :mod:`~cadquad.schemes.mapped.transition`, joins them).

    The least such counts: every side starts at its need (and ``minimum``), and a
    constraint whose sums break the rule raises its smaller sum (its longest part) just
    enough, until none does. A raise never takes the smaller above the larger, so the
    largest count never grows and the rounds end; the counts only rise, so the first
    counts meeting every rule are the least (the integer program with these rules took
    HiGHS about a second per layout).

    Examples
    --------
    A trapezoid, bottom 3, top 1, height 1, ``h = 0.5``: the top takes four pieces
    against the bottom's six (one 3-to-1 template), not six.

    >>> c = {(0, 1): [[0, 0], [3, 0]], (1, 2): [[3, 0], [2, 1]], (3, 2): [[1, 1], [2, 1]], (0, 3): [[0, 0], [1, 1]]}
    >>> c = {k: np.array(p, dtype=float) for k, p in c.items()}
    >>> n = relaxed(c, [([(0, 1)], [(3, 2)]), ([(1, 2)], [(0, 3)])], 0.5)
    >>> n[(0, 1)], n[(2, 3)], n[(1, 2)], n[(0, 3)]
    (6, 4, 3, 3)
    """
    keys = sorted({(min(a, b), max(a, b)) for a, b in sides})
    index = {k: i for i, k in enumerate(keys)}
    poly = [sides[k] if k in sides else sides[k[::-1]] for k in keys]
    n = np.array([needed(q, h) for q in poly], dtype=np.int64)
    length = np.array([_length(q) for q in poly])
    for (a, b), m in (minimum or {}).items():
        i = index[(min(a, b), max(a, b))]
        n[i] = max(n[i], int(m))
    ties = [
        ([index[(min(k), max(k))] for k in left], [index[(min(k), max(k))] for k in right])
        for left, right in constraints
    ]
    # Parity first: sides tied one to one form classes of one parity (a ring of patches
    # can hold both an odd and an even side, which raising only the smaller of each pair
    # would settle by raising every count to the largest); each class takes the parity
    # whose raises by one cost the least (a raise weighs its count: a larger side is more
    # likely the one a patch's grid carries, whose raise adds a row).
    parent = np.arange(len(keys))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    for left, right in ties:
        if len(left) == 1 and len(right) == 1:
            parent[root(left[0])] = root(right[0])
    roots = np.array([root(i) for i in range(len(keys))])
    odd = np.zeros(len(keys))
    np.add.at(odd, roots, np.where(n % 2 == 0, n, 0))  # the cost of making the class odd
    even = np.zeros(len(keys))
    np.add.at(even, roots, np.where(n % 2 == 1, n, 0))
    want_odd = odd[roots] < even[roots]
    n += (n % 2 == 1) != want_odd
    changed = True
    while changed:
        changed = False
        for left, right in ties:  # a loop over patch sides' constraints
            lo_side, hi_side = (left, right) if n[left].sum() < n[right].sum() else (right, left)
            small, big = int(n[lo_side].sum()), int(n[hi_side].sum())
            want = max(small + (big - small) % 2, -(-(big + 2) // 3))
            want += (big - want) % 2  # the same parity as the larger
            if want > small:
                n[lo_side[int(np.argmax(length[lo_side]))]] += want - small
                changed = True
    out: dict[tuple[int, int], int] = {}
    for k, c in zip(keys, n, strict=True):
        out[k] = out[k[::-1]] = int(c)
    return out
