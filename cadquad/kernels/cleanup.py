"""Topological clean-up of a quad mesh: fewer irregular nodes, the same boundary.

A node is irregular when it is in more or fewer quads than its ideal valence: 4 inside,
at a node that must stay (a boundary node, a node on the interface with quads that
must not change) the number of right angles in the mesh's angle there (at least 1). Four
local operations lower the sum of ``|valence - ideal|`` (the first three are ideas of
Kinney's "CleanUp", 1997, and of Staten and Canann; the code is cadquad's own):

- **edge swap**: the interior edge shared by two quads becomes one of the two other
  diagonals of their hexagon (its two ends lose a quad, the new diagonal's gain one);
- **diagonal collapse**: a quad whose two opposite nodes are both free and in three
  quads loses that diagonal: the two nodes become one, in four quads, one quad less;
- **doublet removal**: a free node in exactly two quads goes, its two quads become one;
- **pair merge**: two free nodes in three (or three and four) quads, opposite across a
  free regular node, and that node go; one new node refills their quads' cycle (the
  pieces' split makes no swap or collapse worth it, see :func:`_merges`).

The operations run in rounds. Each round finds every candidate, scores it (the drop of
the valence sum, then the new quads' worst scaled Jacobian), and keeps a set that
overlaps nowhere: each candidate claims the quads it changes and the nodes whose valence
it counts, and is kept when it wins every claim. The kept ones are applied at once. An
operation is taken only if its new quads are strictly convex, no new edge is longer than
the cap of the quads it replaces, and its new quads' worst scaled Jacobian is at least the
old quads' worst or ``min_sj``, whichever is lower, and at least ``floor`` (see
:func:`clean_region`'s ``raise_worst``). Nodes that must stay are never moved nor removed;
the mesh's boundary edges (and those of the quads given) are never changed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad.kernels import smoothing
from cadquad.kernels.cleanup_ops import _NEXT, _PREV, _collapses, _doublets, _merges, _Mesh, _swaps
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.topology import edge_keys

__all__ = ["cleanup", "clean_region", "ideal_valence", "irregular"]


def irregular(quads: ArrayLike, n_points: int, keep: ArrayLike) -> int:
    """How many nodes not in ``keep`` (a boolean mask, or node indices) are in other than
    four quads.

    Examples
    --------
    >>> irregular([[0, 1, 2, 3]], 4, [True] * 4)
    0
    """
    q = np.asarray(quads, dtype=np.int64)
    fixed = np.zeros(n_points, dtype=bool)
    fixed[np.asarray(keep)] = True
    valence = np.bincount(q.ravel(), minlength=n_points)
    return int(((valence != 4) & (valence > 0) & ~fixed).sum())


def cleanup(
    points: ArrayLike,
    quads: ArrayLike,
    keep: ArrayLike,
    cap: float | ArrayLike | None = None,
    *,
    min_sj: float = 0.1,
    floor: float = -1.0,
    rounds: int = 10,
    swaps: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Lower the mesh's irregular nodes by edge swaps, diagonal collapses and doublet
    removals (see the module docstring).

    Parameters
    ----------
    points : (N, 2) float64
    quads : (M, 4) int64
        Counter-clockwise, conforming.
    keep : (N,) bool
        Nodes that must stay where they are (the mesh's boundary nodes always do).
    cap : float or (M,) float64, optional
        The longest edge each quad may have; the quads an operation makes get the
        smallest cap of those it replaces.
    min_sj : float
        An operation's new quads may have a worst scaled Jacobian below their old ones'
        only down to this.
    floor : float
        And never below this.
    rounds : int
        At most this many rounds.
    swaps : bool
        Look for edge swaps (on the pieces' split meshes none gains: every edge there
        has an end at a piece edge's midpoint, in four quads).

    Returns
    -------
    points : (N', 2) float64
        The nodes still in a quad (and every kept one), in their order.
    quads : (M', 4) int64

    Examples
    --------
    A valence-3 pair across one quad of a 3 x 3 grid with a cut corner collapses:

    >>> p = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1], [0, 2], [1, 2], [2, 2]])
    >>> q = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])
    >>> p2, q2 = cleanup(p, q, np.arange(9) != 4)
    >>> len(q2)  # a regular grid: nothing to do
    4
    """
    p = np.array(points, dtype=np.float64)
    q = np.array(quads, dtype=np.int64).reshape(-1, 4)
    fixed = np.zeros(len(p), dtype=bool)
    fixed[np.asarray(keep)] = True
    p, q, _ = _clean(p, q, _with_boundary(q, fixed), cap, min_sj, floor, rounds, swaps)
    used = np.bincount(q.ravel(), minlength=len(p)) > 0
    used |= fixed
    rank = np.cumsum(used) - 1
    return p[used], rank[q]


def clean_region(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    region: NDArray[np.int64],
    n_keep: int,
    cap: float | NDArray[np.float64] | None = None,
    *,
    min_sj: float = 0.1,
    floor: float = -1.0,
    rounds: int = 10,
    swaps: bool = True,
    sweeps: int = 0,
    method: str = smoothing.DEFAULT_SMOOTHING,
    raise_worst: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """:func:`cleanup` of the quads ``region`` only: the nodes ``0 .. n_keep - 1`` and every
    node of a quad outside the region stay, and so do the quads outside. Every node on
    the region's boundary must be one of those (the pieces' band: its boundary is the
    face's, or the lattice cells'). With ``sweeps``, the quads about what changed (those
    within one quad of a node moved or whose valence changed) are smoothed that many
    sweeps (:func:`cadquad.kernels.smoothing.smooth`, ``method``, no edge over the cap):
    an operation places its new node only (none goes below the worst smoothed). With
    ``raise_worst``, when the first round finds work, the worst quads are raised first
    (:func:`~cadquad.kernels.smoothing.improve_worst`) and ``floor`` is the worst left: a
    later raising (never lowering the worst) ends no lower than without the clean-up.

    Returns
    -------
    points, quads
        The nodes still used (the first ``n_keep`` in place), the quads outside the region
        first, in their order, then the region's.
    region : (R',) int64
        Where the region's quads are now.
    """
    inside = np.zeros(len(quads), dtype=bool)
    inside[region] = True
    nodes, local = np.unique(quads[inside], return_inverse=True)
    fixed = nodes < n_keep
    fixed |= np.isin(nodes, quads[~inside])
    sub_cap = cap if cap is None or np.ndim(cap) == 0 else np.asarray(cap)
    before = np.bincount(local.ravel(), minlength=len(nodes))
    start = points[nodes]
    if raise_worst:
        start, floor, rounds = _raised(
            start, local.reshape(-1, 4), fixed, sub_cap, min_sj, floor, rounds, swaps
        )
    moved, sub, caps = _clean(start, local.reshape(-1, 4), fixed, sub_cap, min_sj, floor, rounds, swaps)
    if sweeps and len(sub):
        changed = (np.bincount(sub.ravel(), minlength=len(nodes)) != before) | (moved != start).any(axis=1)
        zone = np.zeros(len(nodes), dtype=bool)
        zone[sub[changed[sub].any(axis=1)]] = True
        near = np.flatnonzero(zone[sub].any(axis=1))
        if len(near):
            few, loc = np.unique(sub[near], return_inverse=True)
            # The zone's own boundary stays: the band's boundary nodes are on it.
            opts = {"method": method, "sweeps": sweeps, "max_edge": caps[near], "shorten": False}
            moved[few] = smoothing.smooth(moved[few], loc.reshape(-1, 4), **opts)[0]
    p = points.copy()
    p[nodes] = moved
    q = np.concatenate([quads[~inside], nodes[sub]])
    used = np.bincount(q.ravel(), minlength=len(p)) > 0
    used[:n_keep] = True
    rank = np.cumsum(used) - 1
    n_out = int((~inside).sum())
    return p[used], rank[q], np.arange(n_out, len(q), dtype=np.int64)


def _raised(p, q, fixed, cap, min_sj, floor, rounds, swaps):  # type: ignore[no-untyped-def]
    """``p`` raised, the worst left as the floor, ``rounds``; with no work (most faces): no rounds."""
    caps = np.broadcast_to(np.inf if cap is None else np.asarray(cap, float), (len(q),))
    if _round(_Mesh(p, q, fixed, caps, ideal_valence(p, q, fixed), min_sj, floor), swaps) is None:
        return p, floor, 0
    p = smoothing.improve_worst(p, q, ~fixed, max_edge=cap)
    return p, max(floor, float(scaled_jacobian(p[q]).min())), rounds


def _with_boundary(q: NDArray[np.int64], fixed: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``fixed`` and the mesh's boundary nodes (those of edges in one quad)."""
    n = len(fixed)
    keys = edge_keys(np.stack([q, q[:, _NEXT]], axis=2).reshape(-1, 2), n)
    uniq, count = np.unique(keys, return_counts=True)
    out = fixed.copy()
    out[uniq[count == 1] // n] = True
    out[uniq[count == 1] % n] = True
    return out


def ideal_valence(
    p: NDArray[np.float64], q: NDArray[np.int64], fixed: NDArray[np.bool_]
) -> NDArray[np.int64]:
    """Each node's ideal valence: 4 when free, else the right angles in the mesh's angle
    there (which no operation changes: kept nodes do not move). Only their quads' angles."""
    q = q[fixed[q].any(axis=1)]
    xy = p[q]
    u = xy[:, _PREV] - xy
    v = xy[:, _NEXT] - xy
    angle = np.arctan2(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0], (u * v).sum(axis=2))
    total = np.bincount(q.ravel(), weights=np.abs(angle).ravel(), minlength=len(p))
    ideal = np.maximum(np.rint(total / (0.5 * np.pi)), 1).astype(np.int64)
    return np.where(fixed, ideal, 4)


def _clean(
    p: NDArray[np.float64],
    q: NDArray[np.int64],
    fixed: NDArray[np.bool_],
    cap: float | ArrayLike | None,
    min_sj: float,
    floor: float,
    rounds: int,
    swaps: bool,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """The rounds (every boundary node in ``fixed``): points, quads and their caps; node
    numbers stay (a removed node is left unused)."""
    p, q = p.copy(), q.copy()
    caps = (
        np.full(len(q), np.inf) if cap is None else np.broadcast_to(np.asarray(cap, float), (len(q),)).copy()
    )
    ideal, seed = ideal_valence(p, q, fixed), None
    for _ in range(rounds):  # rounds
        step = _round(_Mesh(p, q, fixed, caps, ideal, min_sj, floor, seed), swaps)
        if step is None:
            break
        p, q, caps, seed = step
        # The next round looks only near what changed: elsewhere every candidate is as it was
        # (refused; none lost a claim there) and reads only the quads within two of its node.
        for _ in range(3):  # rings
            seed[q[seed[q].any(axis=1)]] = True
    return p, q, caps


def _round(
    mesh: _Mesh, swaps: bool
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]] | None:
    """One round: every candidate, the winners of their claims applied, and the nodes of the
    quads changed or gone; ``None`` when there is none."""
    n, m = mesh.n, len(mesh.q)
    ops = [_collapses(mesh), _merges(mesh, 3), _merges(mesh, 4), _doublets(mesh)]
    ops += [_swaps(mesh)] if swaps else []
    claims = [o[0] for o in ops]
    if not sum(len(c) for c in claims):
        return None
    width = max(c.shape[1] for c in claims)
    # Claims as one id space: nodes 0 .. n - 1, quads n .. n + m - 1, padding n + m.
    claim = np.concatenate(
        [np.pad(c, ((0, 0), (0, width - c.shape[1])), constant_values=n + m) for c in claims]
    )
    score = np.concatenate([o[1] for o in ops])
    prio = np.empty(len(score), dtype=np.int64)
    prio[np.lexsort((-np.arange(len(score)), score))] = np.arange(len(score))
    best = np.full(n + m + 1, -1, dtype=np.int64)
    np.maximum.at(best, claim, prio[:, None])
    won = ((best[claim] == prio[:, None]) | (claim == n + m)).all(axis=1)
    p, q, caps = mesh.p.copy(), mesh.q.copy(), mesh.caps.copy()
    gone = np.zeros(m, dtype=bool)
    lo = 0
    for c, _, apply in ops:  # the kinds of operation
        apply(p, q, caps, gone, won[lo : lo + len(c)])
        lo += len(c)
    # Where the next round may find work: the quads changed, and every candidate that lost
    # (it lost to a claim, maybe of one that lost in turn: no change near it).
    touched = np.zeros(n, dtype=bool)
    touched[mesh.q[gone | (q != mesh.q).any(axis=1)]] = True
    lost = claim[~won].ravel()
    touched[lost[lost < n]] = True
    touched[mesh.q[lost[(lost >= n) & (lost < n + m)] - n]] = True
    return p, q[~gone], caps[~gone], touched
