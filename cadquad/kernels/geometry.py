"""Geometry of polygons and quads, vectorized: arrays in, arrays out.

Conventions (Verdict's): nodes counter-clockwise, edges ``L_k = P_{k+1} - P_k``,
corner cross products ``a_k = L_{k-1} x L_k`` (positive at every corner of a strictly
convex counter-clockwise quad). :func:`scaled_jacobian` is the one scaled Jacobian of
cadquad: the meshers rank quads by it, and :func:`cadquad.quality` reports it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "signed_area",
    "interior_angles",
    "corner_cross",
    "edge_lengths",
    "scaled_jacobian",
    "scaled_jacobian_of",
    "quad_areas",
    "quad_areas_3d",
    "corner_quad_areas",
    "cross2",
    "norm2",
    "distance_inside",
]


def signed_area(v: ArrayLike) -> float:
    """Signed area of a polygon ``v`` (k, 2): positive when counter-clockwise.

    The shoelace about the first vertex, so polygons far from the origin keep their digits.

    Examples
    --------
    >>> signed_area([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
    2.0
    >>> signed_area([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])  # clockwise
    -0.5
    """
    v = np.asarray(v, dtype=np.float64)
    d = v - v[0]
    x, y = d[:, 0], d[:, 1]
    # Rotation by concatenate rather than np.roll (or np.r_): the same values, a fraction
    # of the call overhead (this runs once or twice per CAD face).
    y1, x1 = np.concatenate([y[1:], y[:1]]), np.concatenate([x[1:], x[:1]])
    return 0.5 * float(np.dot(x, y1) - np.dot(x1, y))


def interior_angles(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Interior angle (degrees) at each vertex of a counter-clockwise polygon ``v`` (k, 2),
    and the sine of the turn there (negative at a reflex vertex).

    Examples
    --------
    >>> angle, sin_turn = interior_angles(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]]))
    >>> angle.tolist(), sin_turn.tolist()
    ([90.0, 90.0, 90.0, 90.0], [1.0, 1.0, 1.0, 1.0])
    """
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    dot = (e_in * e_out).sum(axis=1)
    turn = np.degrees(np.arctan2(cross, dot))
    norm = np.hypot(*e_in.T) * np.hypot(*e_out.T)
    return 180.0 - turn, cross / norm


def _shift(k: int, by: int) -> NDArray[np.int64]:
    """Indices ``(j + by) mod k``: a gather by them is ``np.roll(a, -by, axis)`` at a
    fraction of its overhead (these run on small arrays, several times per face)."""
    key = (k, by)
    if key not in _SHIFTS:
        _SHIFTS[key] = (np.arange(k) + by) % k
    return _SHIFTS[key]


_SHIFTS: dict[tuple[int, int], NDArray[np.int64]] = {}


def _edge_components(xy: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """``L_k = P_{k+1} - P_k``, coordinate by coordinate (each (..., k)): gathers on the
    coordinates' own arrays cost half those on (..., k, 2 | 3) with its short last axis,
    the same subtractions, so the same bits."""
    nxt = _shift(xy.shape[-2], 1)
    return [c[..., nxt] - c for c in (xy[..., i] for i in range(xy.shape[-1]))]


def corner_cross(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross products ``a_k = L_{k-1} x L_k`` at the corners of 2-D polygons.

    Parameters
    ----------
    xy : (..., k, 2) float64
        Corner coordinates (quads: ``k = 4``).

    Returns
    -------
    (..., k) float64
        Twice the area of the corner triangles; all positive for a strictly
        convex counter-clockwise polygon.

    Examples
    --------
    >>> corner_cross(np.array([[0., 0], [1, 0], [1, 1], [0, 1]])).tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    ex, ey = _edge_components(xy)
    prev = _shift(xy.shape[-2], -1)
    return ex[..., prev] * ey - ey[..., prev] * ex


def edge_lengths(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lengths ``|L_k|`` of the edges of polygons (..., k, 2|3) (edge ``k`` leaves corner ``k``).

    Examples
    --------
    >>> edge_lengths(np.array([[0.0, 0], [3, 0], [3, 4]])).tolist()
    [3.0, 4.0, 5.0]
    """
    e = _edge_components(xy)
    sq = e[0] * e[0]
    for c in e[1:]:  # over the 2 or 3 coordinates
        sq = sq + c * c
    return np.sqrt(sq)


#: Each corner's previous one around a quad (corner ``k`` lies between edges ``k - 1`` and ``k``).
_PREV_CORNER = np.array([3, 0, 1, 2])


def scaled_jacobian_of(
    alpha: Any,
    lengths: Any,
    *,
    degenerate: float = -1.0,
    corners_first: bool = False,
    scratch: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The scaled Jacobian ``min_k alpha_k / (|L_{k-1}| |L_k|)`` from corner areas and edge lengths.

    The one definition: :func:`scaled_jacobian` computes its corners' values with it,
    :func:`cadquad.quality` its signed corner areas (2-D or 3-D), the worst-quad search
    of :mod:`cadquad.kernels.smoothing` the corners of its trial positions.

    Parameters
    ----------
    alpha : (..., 4) float64, or four arrays
        Signed corner areas ``alpha_k`` (corner ``k`` lies between edges ``k - 1`` and ``k``).
    lengths : (..., 4) float64, or four arrays
        Edge lengths ``|L_k|``.
    degenerate : float
        The value of a quad with a corner whose edge lengths multiply to zero (an edge of
        length zero, or lengths so small their product underflows). The default ``-1``
        ranks such a quad below every proper one (what the meshers need when they compare
        quads); :func:`cadquad.quality` passes ``0``, Verdict's value. NaN coordinates
        give NaN.
    corners_first : bool
        ``alpha`` and ``lengths`` are (4, ...) arrays, corner first: the same values to the
        bit (a minimum is exact, folded corner by corner as here), in a few calls over
        all four corners at once, for the many small sets of the smoothing's back-off.
    scratch : (2, 4, ...) float64, optional
        With ``corners_first``: room for the two (4, ...) temporaries, the same values
        (for the smoothing's sweeps, which judge every quad 30 times: fresh temporaries of
        100 KB and more cost page faults there).

    Examples
    --------
    >>> scaled_jacobian_of(np.array([2.0, 2, 2, 2]), np.array([2.0, 1, 2, 1])).tolist()
    1.0
    >>> scaled_jacobian_of(np.array([0.0, 1, 1, 0]), np.array([1.0, 1, 0, 1])).tolist()
    -1.0
    """
    if corners_first:  # (4, ...) arrays: each step once over all four corners (few calls)
        alpha, lengths = np.asarray(alpha), np.asarray(lengths)
        with np.errstate(divide="ignore", invalid="ignore"):
            if scratch is None:
                d = lengths[_PREV_CORNER] * lengths
                r = alpha / d
            else:  # mode="clip": the same gather, unbuffered (the indices are in range)
                d = np.take(lengths, _PREV_CORNER, axis=0, out=scratch[0], mode="clip")
                r = np.divide(alpha, np.multiply(d, lengths, out=d), out=scratch[1])
        out = np.minimum.reduce(r)
        return out if d.all() else np.where(np.logical_or.reduce(d == 0), degenerate, out)
    if isinstance(alpha, np.ndarray):
        alpha = [alpha[..., k] for k in range(4)]
    if isinstance(lengths, np.ndarray):
        lengths = [lengths[..., k] for k in range(4)]
    out = zero = None
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(4):  # one corner at a time: no big temporaries
            d = lengths[k - 1] * lengths[k]
            r = alpha[k] / d
            out = r if out is None else np.minimum(out, r)
            zero = d == 0 if zero is None else zero | (d == 0)
    return np.where(zero, degenerate, out)


def scaled_jacobian(xy: NDArray[np.float64], *, degenerate: float = -1.0) -> NDArray[np.float64]:
    """Scaled Jacobian ``min_k a_k / (|L_{k-1}| |L_k|)`` of each 2-D quad, in [-1, 1].

    Parameters
    ----------
    xy : (..., 4, 2) float64
        Corner coordinates.
    degenerate : float
        The value of a quad with an edge of length zero (see :func:`scaled_jacobian_of`).

    Examples
    --------
    >>> float(scaled_jacobian(np.array([[0., 0], [2, 0], [2, 1], [0, 1]])))
    1.0
    >>> float(scaled_jacobian(np.array([[0., 0], [1, 0], [1, 1], [1, 1]])))  # a zero-length edge
    -1.0
    >>> float(scaled_jacobian(np.array([[0., 0], [1, 0], [1, 1], [1, 1]]), degenerate=0.0))
    0.0
    """
    x = [xy[..., k, 0] for k in range(4)]
    y = [xy[..., k, 1] for k in range(4)]
    ex = [x[(k + 1) % 4] - x[k] for k in range(4)]  # L_k, one corner at a time: no big temporaries
    ey = [y[(k + 1) % 4] - y[k] for k in range(4)]
    ln = [np.sqrt(ex[k] * ex[k] + ey[k] * ey[k]) for k in range(4)]
    alpha = [ex[k - 1] * ey[k] - ey[k - 1] * ex[k] for k in range(4)]
    return np.asarray(scaled_jacobian_of(alpha, ln, degenerate=degenerate))


def quad_areas(points: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    """Signed area of each quad (positive when counter-clockwise).

    Coordinates are taken relative to the first point so that meshes far from
    the origin keep their precision.

    Examples
    --------
    >>> quad_areas(np.array([[0.0, 0], [2, 0], [2, 1], [0, 1]]), np.array([[0, 1, 2, 3]])).tolist()
    [2.0]
    """
    ref = points[0] if len(points) else np.zeros(2)
    return corner_quad_areas(points[quads] - ref)


def corner_quad_areas(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed area of each quad given by its corners (M, 4, 2), positive when counter-clockwise
    (:func:`quad_areas` on ``points[quads] - points[0]``).

    Examples
    --------
    >>> corner_quad_areas(np.array([[[0.0, 0], [2, 0], [2, 1], [0, 1]]])).tolist()
    [2.0]
    """
    x, y = xy[..., 0], xy[..., 1]
    # Shoelace by the diagonals: 2A = (P2 - P0) x (P3 - P1).
    return 0.5 * ((x[:, 2] - x[:, 0]) * (y[:, 3] - y[:, 1]) - (y[:, 2] - y[:, 0]) * (x[:, 3] - x[:, 1]))


def quad_areas_3d(points: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    """Area of each (planar) quad in 3-D: half the norm of its diagonals' cross product.

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [0, 2, 0], [0, 2, 1], [0, 0, 1]])
    >>> quad_areas_3d(p, np.array([[0, 1, 2, 3]])).tolist()
    [2.0]
    """
    ref = points[0] if len(points) else np.zeros(3)
    # points[quads] - ref, coordinate by coordinate (M, 4): the diagonals' components.
    (ax, bx), (ay, by), (az, bz) = (
        (c[:, 2] - c[:, 0], c[:, 3] - c[:, 1]) for c in (points[:, k][quads] - ref[k] for k in range(3))
    )
    # np.cross's arithmetic written out (the same bits, without its copies of the inputs),
    # and np.linalg.norm's sum of squares left to right, as its reduction over the three adds
    # them (kernels/rows.py: the same bits, without the reduction's cost on a short axis).
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return 0.5 * np.sqrt(cx * cx + cy * cy + cz * cz)


def cross2(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The 2-D cross product ``u_x v_y - u_y v_x`` over the last axis.

    Examples
    --------
    >>> float(cross2(np.array([1.0, 0.0]), np.array([0.0, 2.0])))
    2.0
    """
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def norm2(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """The length of 2-D vectors over the last axis (``np.hypot`` is slower).

    Examples
    --------
    >>> float(norm2(np.array([3.0, 4.0])))
    5.0
    """
    return np.sqrt(u[..., 0] * u[..., 0] + u[..., 1] * u[..., 1])


def distance_inside(v: NDArray[np.float64], p: NDArray[np.float64]) -> float:
    """Signed distance from ``p`` (2,) to the boundary of the convex counter-clockwise
    polygon ``v`` (k, 2): the least distance to a side's supporting line, positive on the
    inner side.

    Examples
    --------
    >>> distance_inside(np.array([[0.0, 0], [4, 0], [4, 2], [0, 2]]), np.array([1.0, 0.5]))
    0.5
    """
    a = v
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * (p[1] - a[:, 1]) - e[:, 1] * (p[0] - a[:, 0])
    return float(np.min(cross / np.hypot(e[:, 0], e[:, 1])))
