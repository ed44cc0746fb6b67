"""The paper's schemes, step 1: cut the polygon into subregions the refinement handles.

Every subregion is a triangle or a quadrilateral; a quadrilateral is cut into
two triangles along a diagonal (the paper's Program 1 maps the two halves of
the unit square on either side of the diagonal ``u + v = 1`` affinely). So a
decomposition is, in the end, a set of *subregion triangles* glued along whole
edges, which is what makes the refined mesh conforming: each edge of the
decomposition is divided once, into ``n`` parts, and both sides use its nodes.

Schemes
-------
``quads`` (the paper, Figs 7-8)
    A triangle is refined directly (Figs 4-5). A quadrilateral with no interior
    point is its own single subregion (Program 1). Otherwise the polygon is cut
    around the interior point ``P`` into quadrilaterals ``(P, V_i, V_i+1, V_i+2)``,
    each taking two consecutive sides (an eight-sided polygon gives four, as in
    Fig. 7). With an odd number of sides one side is left over and becomes the
    triangle ``(P, V_j, V_j+1)``.
``fan`` (the earlier paper, Programs 4-5)
    The triangles ``(P, V_i, V_i+1)``, one per side; a triangle domain is
    refined directly (Program 5's ``nmax == 3`` branch).

Choices the paper leaves open, and how they are made
----------------------------------------------------
*Which diagonal* of each quadrilateral subregion, *where the pairing of sides
starts* (two choices for an even side count; for an odd count, which side is
left over), and for a single quadrilateral which of its two diagonals: all are
chosen to maximise the worst scaled Jacobian of the quads the subregion
triangles split into (all small triangles of a subregion triangle are similar
to it, so that value is exact for the whole mesh). This is also how collinear
vertices (180-degree vertices, as in the paper's Moin polygon) and
near-degenerate subregions are handled: a quadrilateral ``(P, V_i, V_i+1, V_i+2)``
whose middle vertex is collinear would have a zero-area half along the diagonal
``V_i - V_i+2``, so the other diagonal ``P - V_i+1`` is taken; a quadrilateral
that is not convex at ``P`` likewise only admits ``P - V_i+1``. The diagonal
through ``P`` always gives two proper triangles because ``P`` lies strictly
inside, so every decomposition is valid and every quad is strictly convex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels.geometry import scaled_jacobian

__all__ = ["Plan", "decompose", "triangle_split_quality"]


@dataclass(frozen=True)
class Plan:
    """A decomposition.

    Attributes
    ----------
    corners : (c, 2) float64
        The polygon's vertices (corner ``i`` is vertex ``i``), then the interior
        point when one is used.
    triangles : (T, 3) int64
        Subregion triangles as counter-clockwise corner indices ``(A, B, C)``.
    subregions : tuple of tuple of int
        The paper's subregions as corner indices, counter-clockwise, each
        quadrilateral listed so that its diagonal is the paper's ``2-4``.
    interior : int or None
        Corner index of the interior point, if used.
    """

    corners: NDArray[np.float64]
    triangles: NDArray[np.int64]
    subregions: tuple[tuple[int, ...], ...]
    interior: int | None


def triangle_split_quality(tri: NDArray[np.float64]) -> NDArray[np.float64]:
    """Worst scaled Jacobian of the three quads a triangle splits into (eqs. 7-8).

    Parameters
    ----------
    tri : (..., 3, 2) float64
        Triangle corners.

    Returns
    -------
    (...,) float64
        In (0, sqrt(3)/2] for a counter-clockwise triangle; the equilateral
        triangle gives sqrt(3)/2 (its quads have angles 60/90/120/90).

    Examples
    --------
    >>> round(float(triangle_split_quality(np.array([[0, 0], [1, 0], [0.5, 3**0.5 / 2]]))), 6)
    0.866025
    """
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    g = (a + b + c) / 3.0
    mab, mbc, mca = (a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0
    quads = np.stack(
        [
            np.stack([g, mca, a, mab], axis=-2),
            np.stack([g, mab, b, mbc], axis=-2),
            np.stack([g, mbc, c, mca], axis=-2),
        ],
        axis=-3,
    )
    return scaled_jacobian(quads).min(axis=-1)


def decompose(vertices: NDArray[np.float64], scheme: str, interior_point: NDArray[np.float64] | None) -> Plan:
    """Decompose a convex counter-clockwise polygon (see the module docstring)."""
    v = np.asarray(vertices, dtype=np.float64)
    k = len(v)
    if interior_point is None:
        if k == 3:
            return Plan(v.copy(), np.array([[0, 1, 2]], dtype=np.int64), ((0, 1, 2),), None)
        if k == 4 and scheme == "quads":
            return _single_quad(v)
        raise ValueError("an interior point is needed")  # caller resolves one first
    corners = np.vstack([v, interior_point[None, :]])
    p = k
    i = np.arange(k)
    if scheme == "fan":
        tris = np.stack([np.full(k, p), i, (i + 1) % k], axis=1).astype(np.int64)
        return Plan(corners, tris, tuple(map(tuple, tris.tolist())), p)
    return _quads_around(corners, k, p)


def _single_quad(v: NDArray[np.float64]) -> Plan:
    # Diagonal 2-4 (V1-V3) keeps the vertex order; V0-V2 relabels from V1.
    options = [(0, 1, 2, 3), (1, 2, 3, 0)]
    scores = [_quad_score(v, q) for q in options]
    best = options[int(np.argmax(scores))]
    return Plan(v.copy(), _quad_triangles(best), (best,), None)


def _quad_triangles(q: tuple[int, ...]) -> NDArray[np.int64]:
    """The two triangles of quadrilateral ``q`` along its diagonal 2-4 (Program 1:
    ``(Q1, Q2, Q4)`` below ``u + v = 1`` and ``(Q3, Q4, Q2)`` above it)."""
    q1, q2, q3, q4 = q
    return np.array([[q1, q2, q4], [q3, q4, q2]], dtype=np.int64)


def _quad_score(corners: NDArray[np.float64], q: tuple[int, ...]) -> float:
    return float(triangle_split_quality(corners[_quad_triangles(q)]).min())


def _quads_around(corners: NDArray[np.float64], k: int, p: int) -> Plan:
    i = np.arange(k)
    # Candidate quadrilateral Q_i = (P, V_i, V_i+1, V_i+2) with either diagonal.
    via_chord = np.stack([np.full(k, p), i, (i + 1) % k, (i + 2) % k], axis=1)  # diagonal V_i-V_i+2
    via_p = np.roll(via_chord, -1, axis=1)  # (V_i, V_i+1, V_i+2, P): diagonal V_i+1-P
    score_chord = _quads_scores(corners, via_chord)
    score_p = _quads_scores(corners, via_p)
    use_p = score_p > score_chord
    quad_score = np.where(use_p, score_p, score_chord)
    tri = np.stack([np.full(k, p), i, (i + 1) % k], axis=1)  # the leftover triangle on side i
    tri_score = triangle_split_quality(corners[tri])

    if k % 2 == 0:
        starts = np.arange(2)
    else:
        starts = np.arange(k)
    n_quads = k // 2
    members = (starts[:, None] + 2 * np.arange(n_quads)[None, :]) % k  # (S, n_quads)
    offset_score = quad_score[members].min(axis=1)
    if k % 2:
        offset_score = np.minimum(offset_score, tri_score[(starts + k - 1) % k])
    o = int(starts[int(np.argmax(offset_score))])

    subregions: list[tuple[int, ...]] = []
    for j in range(n_quads):
        q = (o + 2 * j) % k
        subregions.append(tuple(int(x) for x in (via_p[q] if use_p[q] else via_chord[q])))
    if k % 2:
        subregions.append(tuple(int(x) for x in tri[(o + k - 1) % k]))
    tris = np.vstack(
        [_quad_triangles(s) if len(s) == 4 else np.array([s], dtype=np.int64) for s in subregions]
    )
    return Plan(corners, tris, tuple(subregions), p)


def _quads_scores(corners: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    t = np.stack([quads[:, [0, 1, 3]], quads[:, [2, 3, 1]]], axis=1)  # (k, 2, 3)
    s = triangle_split_quality(corners[t]).min(axis=1)
    return np.nan_to_num(s, nan=-1.0)
