"""Zero-degree corners: two tangent curves meeting in a cusp (a horn's tip, a crescent).

At a cusp the chords from the corner meet at a small but positive angle, and the fine
boundary (the coarse nodes and the curves' midpoints) is a simple polygon there; but on
the curve bending into the face the midpoint sits beyond the chord, so the paper's split
of the corner's piece (corner, midpoints, the piece's centre) gives quads that are not
convex, at every size alike (the curves' gap and the sagitta both grow as the square of
the distance from the tip). :func:`open_cusps` places the split's interior nodes there
anew: one quad whose sharp corner is the cusp, and its neighbours, strictly convex
(the cusp quad's angle is the boundary's own there, between its first mesh edge on
each curve: a fraction of a degree on ``tests/data/corpus/horn_plate``; no quad at the
tip can do better).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels.geometry import corner_cross, scaled_jacobian

__all__ = ["cusp_starts", "open_cusps"]

#: The nodes near a cusp that move: those of the quads within this many rings of it.
RINGS = 4

#: Positions tried per node and sweep (vectorized), and sweeps per try.
CANDIDATES = 256
SWEEPS = 30

#: A try ends after this many sweeps in a row gained nothing (each halving the box).
IDLE_SWEEPS = 4

#: The tries' first boxes, as fractions of the zone's extent (along and across the tip).
START_BOXES = (0.1, 0.3, 0.03)

#: A quad counts towards the search's score with its scaled Jacobian up to this: above it,
#: a quad is good enough, and the others' gains count.
GOOD = 0.3


def cusp_starts(
    coarse: NDArray[np.float64], segments: NDArray[np.int64], loop: NDArray[np.int64], limit: float
) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64]]:
    """Whether the chords meet at less than ``limit`` degrees at the start of each segment
    (with the segment before it in its loop), shape (S,) bool; and each segment's previous
    and next segment in its loop."""
    d = coarse[segments[:, 1]] - coarse[segments[:, 0]]
    first = np.flatnonzero(np.concatenate([[True], loop[1:] != loop[:-1]]))
    last = np.concatenate([first[1:], [len(segments)]]) - 1
    prev = np.arange(len(segments)) - 1
    prev[first] = last
    nxt = np.empty_like(prev)
    nxt[prev] = np.arange(len(segments))
    cross = d[prev, 0] * d[:, 1] - d[prev, 1] * d[:, 0]
    angle = np.degrees(np.arctan2(np.abs(cross), -(d[prev] * d).sum(axis=1)))
    return angle < limit, prev, nxt


def open_cusps(
    points: NDArray[np.float64],
    quads: NDArray[np.int64],
    n_boundary: int,
    corners: NDArray[np.int64],
    caps: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``points`` with the interior nodes near each cusp corner (node indices ``corners``)
    moved so that the quads there are as good as a search finds, where that is better
    than they are, at the corners whose quads are not all strictly convex: the sum of the quads' scaled Jacobians, each counted up to
    :data:`GOOD`, raised (so every quad not convex is pulled up, not only the worst).

    The nodes moved are the interior nodes of the quads within :data:`RINGS` rings of the
    corner; each in turn tries :data:`CANDIDATES` positions in a box in the cusp's frame
    (along the tip's bisector, and across it at the scale of the gap: the positions that
    work are a thin sliver), the box halved after a sweep that gains nothing; up to three tries. No position is taken that makes a
    quad's side longer than its ``caps`` entry (the size: one per quad).
    """
    p = points.copy()
    rng = np.random.default_rng(0)
    for c in corners:  # a loop over cusp corners (a few a face)
        zone = np.zeros(len(p), dtype=bool)
        zone[c] = True
        for _ in range(RINGS):
            zone[quads[zone[quads].any(axis=1)]] = True
        near = zone[quads].any(axis=1)
        free = np.flatnonzero(zone)
        free = free[free >= n_boundary]
        held = np.flatnonzero(np.isin(quads, free).any(axis=1))
        if not len(free) or (scaled_jacobian(p[quads[held]]) > 0).all():
            continue  # convex already (a sharp corner between straight sides): left as it is
        if _stuck(p[quads[held]], np.isin(quads[held], free)).any():
            continue  # a corner no free node moves is not convex: no search can help
        tip = quads[np.flatnonzero((quads == c).any(axis=1))[0]]
        k = int(np.flatnonzero(tip == c)[0])
        a, b = p[tip[(k + 1) % 4]] - p[c], p[tip[(k - 1) % 4]] - p[c]
        u = a / np.hypot(*a) + b / np.hypot(*b)
        u /= np.hypot(*u)
        v = np.array([-u[1], u[0]])
        local, at = np.unique(quads[held], return_inverse=True)
        at = at.reshape(-1, 4)
        rel = p[quads[near]].reshape(-1, 2) - p[c]
        box = np.array([float(np.abs(rel @ u).max()), 0.0])
        box[1] = float(np.abs(rel @ v).max()) or box[0]
        cap = caps[held][:, None]
        # No node is taken nearer another than this (the smallest distance between nodes
        # near the tip, a thousandth of it): none may coincide (validate() refuses that).
        q0 = p[local]
        gaps = np.hypot(*(q0[:, None] - q0[None]).transpose(2, 0, 1))
        sep = 1e-3 * float(gaps[gaps > 0].min())
        for start in START_BOXES:  # a few tries, from boxes of these fractions of the zone
            q = _search(q0, at, np.searchsorted(local, free), cap, box * start, u, v, sep, rng)
            if (scaled_jacobian(q[at]) > 0).all():  # else the face stays as it was (and is named)
                p[local] = q
                break
    return p


def _search(
    q: NDArray[np.float64],
    at: NDArray[np.int64],
    free: NDArray[np.int64],
    cap: NDArray[np.float64],
    half: NDArray[np.float64],
    u: NDArray[np.float64],
    v: NDArray[np.float64],
    sep: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """:func:`open_cusps`' search on the local nodes ``q`` (quads ``at``, the nodes ``free``
    moving): sweeps over the free nodes, each trying :data:`CANDIDATES` positions in the
    box ``half`` (along ``u``, ``v``) about it; a sweep that gains nothing halves the box."""
    q = q.copy()
    score = _score(q[at], cap)
    # A trial moves one node: only its quads' terms change. Each quad's term and whether its
    # sides are within its cap are kept, and a trial recomputes those of the moved node's
    # quads only: the same floats, summed in the same (column-major) order as when every
    # quad was recomputed, so the same search to the bit at a fraction of the cost.
    term, fits = _terms(q[at], cap)
    idle = 0
    for _ in range(SWEEPS):
        if idle == IDLE_SWEEPS:  # the box halved this often for nothing: settled
            break
        gained = False
        for f in free:  # a loop over a few nodes
            du = rng.uniform(-1, 1, (CANDIDATES, 1)) * half[0]
            dv = rng.uniform(-1, 1, (CANDIDATES, 1)) * half[1]
            moved = q[f] + (du * u + dv * v)  # (K, 2)
            mine = np.flatnonzero((at == f).any(axis=1))
            xy = np.broadcast_to(q[at[mine]], (CANDIDATES, len(mine), 4, 2)).copy()
            xy[:, at[mine] == f] = moved[:, None]
            t, ok = _terms(xy, cap[mine])
            all_t = np.empty((CANDIDATES, len(term)), order="F")  # the order the sums had
            all_t[:] = term
            all_t[:, mine] = t
            all_ok = np.broadcast_to(fits, (CANDIDATES, len(fits))).copy()
            all_ok[:, mine] = ok
            got = np.where(all_ok.all(axis=-1), all_t.sum(axis=-1), -np.inf)
            near_f = np.hypot(*(moved[:, None] - q[None]).transpose(2, 0, 1))  # (K, local)
            near_f[:, f] = np.inf
            got = np.where(near_f.min(axis=1) > sep, got, -np.inf)
            j = int(got.argmax())
            if got[j] > score:
                score, gained = float(got[j]), True
                q = q.copy()
                q[f] = moved[j]
                term[mine], fits[mine] = t[j], ok[j]
        idle = 0 if gained else idle + 1
        if not gained:
            half = half * 0.5
    return q


def _stuck(xy: NDArray[np.float64], moves: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Whether each quad ``xy`` (M, 4, 2) has a corner that is not strictly convex (its cross
    product ``a_k``, the one :func:`scaled_jacobian` tests, is not positive) whose three
    nodes (the corner and its two neighbours) all stay where they are (``moves`` (M, 4)
    false): a flat corner between boundary nodes beside a narrow gap, say. The search's
    result is kept only if every quad is strictly convex, so it would be thrown away."""
    held = ~(moves | np.roll(moves, 1, axis=1) | np.roll(moves, -1, axis=1))
    return ((corner_cross(xy) <= 0) & held).any(axis=1)


def _terms(xy: NDArray[np.float64], cap: NDArray[np.float64]) -> tuple[Any, Any]:
    """Each quad's term of :func:`_score` (its scaled Jacobian up to :data:`GOOD`) and
    whether its sides are within its ``cap``, shapes (..., M)."""
    side = np.sqrt(((xy[..., [1, 2, 3, 0], :] - xy) ** 2).sum(axis=-1))  # (..., M, 4)
    return np.minimum(scaled_jacobian(xy), GOOD), (side <= cap).all(axis=-1)


def _score(xy: NDArray[np.float64], cap: NDArray[np.float64]) -> Any:
    """The search's score of quads ``xy`` (..., M, 4, 2): their scaled Jacobians summed,
    each up to :data:`GOOD`; ``-inf`` where a side is longer than its quad's ``cap``."""
    term, fits = _terms(xy, cap)
    return np.where(fits.all(axis=-1), term.sum(axis=-1), -np.inf)
