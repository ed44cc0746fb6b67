"""``scheme="mapped"``, a block's four corners at polygon vertices when none is clearly sharp.

When fewer than four vertices are clearly sharper than the rest, the block layout puts
its corners at four points a quarter of the perimeter apart
(:func:`~cadquad.schemes.mapped.layouts._four_corners`). Three of them then usually sit
inside a polygon side, where the block's corner quad has an interior angle of 180
degrees: the grid is never valid (on ``benchmarks/mapped_vs_blossom.py``'s random set,
all 84 tied block layouts under the count cap that folded, and no smoothing can help: a
corner quad's angle there is the polygon's). :func:`vertex_corners` picks instead, near
each quarter point, the sharpest vertex; that block's worst corner is the sine of its
flattest corner angle, so :mod:`~cadquad.schemes.mapped.grid` takes it only as a rescue.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["vertex_corners", "CLEARLY_SHARP"]

#: Degrees: four vertices all sharper than this are the block's corners as they are.
CLEARLY_SHARP = 135.0


def vertex_corners(v: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Arc-length positions (sorted, (4,)) of four vertices of the CCW polygon ``v`` for a
    block: the sharpest vertex, and in each eighth of the perimeter either side of the
    three quarter points from it the sharpest vertex (the nearest to the quarter point
    among equals). None when the block's own corners are vertices already (four-sided, or
    four clearly sharp vertices) or a window holds no vertex.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0 * np.pi, 13)[:-1]  # a regular 12-gon: every angle 150
    >>> v = np.c_[np.cos(t), np.sin(t)]
    >>> s = vertex_corners(v, np.full(12, 150.0))  # vertices 0, 3, 6 and 9
    >>> np.round(s / s[1], 9)
    array([0., 1., 2., 3.])
    """
    n = len(v)
    order = np.argsort(angles, kind="stable")
    if n <= 4 or angles[order[3]] < CLEARLY_SHARP:
        return None
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    per = float(seg.sum())
    pos = np.concatenate([[0.0], np.cumsum(seg)[:-1]])  # each vertex's arc position
    target = (pos[order[0]] + per * np.arange(4) / 4.0) % per
    off = (pos[None, :] - target[:, None] + 0.5 * per) % per - 0.5 * per  # signed, circular
    window = (off >= -per / 8.0) & (off < per / 8.0)  # half-open: no vertex in two windows
    if not window.any(axis=1).all():
        return None
    # Sharpest first, then nearest: the distance breaks ties only (it is under a degree).
    score = np.where(window, angles[None, :] + np.abs(off) / per, np.inf)
    return np.sort(pos[np.argmin(score, axis=1)])
