"""``scheme="mapped"``, the layouts: logical quadrilaterals covering a convex polygon.

The polygon is covered by a few *patches*, each a logical quadrilateral meshed
directly as a structured grid by transfinite interpolation of its four sides;
a side of a patch may run along several polygon sides (a *chain*: CUBIT's submap
idea), every polygon vertex on it being a node. Three layouts are built and the
one whose quads are best (after smoothing) is kept:

``kites``
    around the interior point ``P``, one kite ``(P, X_c-1, V_c, X_c)`` per *sharp*
    vertex ``V_c`` (interior angle below 150 degrees), ``X_c`` the middle of the
    chain to the next sharp vertex; flatter vertices lie inside chains. The paper's
    quadrilateral subregions, cut at side midpoints so every corner is a polygon
    vertex, the interior point or a midpoint.
``block``
    one structured grid, its four corners at the four sharpest vertices (thin and
    four-sided shapes).
``ogrid``
    an inner quadrilateral around ``P`` and four ring patches out to four boundary
    points spaced by arc length: round, many-sided polygons.

:mod:`~cadquad.schemes.mapped.grid` meshes a layout's patches and picks the best;
:mod:`~cadquad.schemes.mapped.assemble` makes the mesh of the polygon.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import interior_angles

__all__ = ["Layout", "layouts", "with_divisions", "FLAT_ANGLE"]

FLAT_ANGLE = 150.0  # degrees: vertices at least this flat sit inside a chain


@dataclass
class Layout:
    """Corners, patch sides as polylines (with their division counts), and patches.

    ``sides[(a, b)]`` is the polyline from corner ``a`` to corner ``b`` (both
    included, any polygon vertices between); ``count[(a, b)]`` its divisions.
    Patches are counter-clockwise ``(a, b, c, d)``; opposite sides have equal counts.
    """

    name: str
    corners: list[NDArray[np.float64]] = field(default_factory=list)
    sides: dict[tuple[int, int], NDArray[np.float64]] = field(default_factory=dict)
    count: dict[tuple[int, int], int] = field(default_factory=dict)
    patches: list[tuple[int, int, int, int]] = field(default_factory=list)
    #: Patch sides made of several sides: ``composite[(a, b)]`` lists the corners a .. b.
    composite: dict[tuple[int, int], list[int]] = field(default_factory=dict)
    #: The element size the counts were made for (None: fixed divisions).
    h: float | None = None

    def join(self, chain: list[int]) -> None:
        """Declare the patch side ``chain[0] -> chain[-1]`` made of the sides between them."""
        self.composite[(chain[0], chain[-1])] = list(chain)
        self.composite[(chain[-1], chain[0])] = list(chain[::-1])

    def divisions(self, a: int, b: int) -> int:
        if (a, b) in self.composite:
            c = self.composite[(a, b)]
            return sum(self.count[(c[i], c[i + 1])] for i in range(len(c) - 1))
        return self.count[(a, b)]

    def corner(self, xy: NDArray[np.float64]) -> int:
        self.corners.append(np.asarray(xy, dtype=np.float64))
        return len(self.corners) - 1

    def side(self, a: int, b: int, poly: NDArray[np.float64] | None = None) -> None:
        pts = np.vstack([self.corners[a], self.corners[b]]) if poly is None else poly
        self.sides[(a, b)] = pts
        self.sides[(b, a)] = pts[::-1]

    def length(self, a: int, b: int) -> float:
        d = np.diff(self.sides[(a, b)], axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())


def _needed(poly: NDArray[np.float64], h: float) -> int:
    """Divisions a polyline needs so no piece is longer than ``h``: each of its segments
    at least ``ceil(length / h)`` (and one)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    return int(np.maximum(1, np.ceil(seg / h - TOL.count)).sum())


def _boundary_walk(v: NDArray[np.float64], s0: float, s1: float) -> NDArray[np.float64]:
    """The boundary polyline between arc-length positions ``s0`` and ``s1`` (CCW, wrapping)."""
    k = len(v)
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    per = cum[-1]
    if s1 <= s0:
        s1 += per
    pts = [_at(v, cum, s0 % per)]
    start = np.searchsorted(cum, s0 % per, side="right")
    s = cum[start] + (s0 // per) * per if (s0 % per) < cum[start] else s0
    i = start
    base = (s0 // per) * per
    while True:
        pos = base + cum[i % k] + (per if i >= k else 0.0) * (i // k)
        if pos >= s1 - TOL.exact * per:
            break
        if pos > s0 + TOL.exact * per:
            pts.append(v[i % k])
        i += 1
    pts.append(_at(v, cum, s1 % per))
    del s
    return np.array(pts)


def _at(v: NDArray[np.float64], cum: NDArray[np.float64], s: float) -> NDArray[np.float64]:
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(v) - 1))
    t = (s - cum[i]) / max(cum[i + 1] - cum[i], TOL.divisor)
    return v[i] + t * (v[(i + 1) % len(v)] - v[i])


def _arc(v: NDArray[np.float64]) -> NDArray[np.float64]:
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def _closest_on(poly: NDArray[np.float64], p: NDArray[np.float64]) -> float:
    """Arc length along ``poly`` of its point closest to ``p``."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), TOL.divisor), 0.0, 1.0)
    d = np.hypot(*(a + t[:, None] * ab - p).T)
    i = int(np.argmin(d))
    seg = np.hypot(*ab.T)
    return float(seg[:i].sum() + t[i] * seg[i])


def _kites(
    v: NDArray[np.float64],
    p: NDArray[np.float64],
    angles: NDArray[np.float64],
    h: float,
    flat: float,
    foot: bool,
) -> Layout | None:
    """Kites around ``p`` at the vertices sharper than ``flat`` degrees; ``X`` on each
    chain at its middle, or (``foot``) at the chain's point nearest ``p``, which makes
    the kite's corners there right angles (kept at least a fifth of the chain from its ends)."""
    sharp = np.flatnonzero(angles < flat)
    if len(sharp) < 3:
        return None
    cum = _arc(v)
    per = cum[-1]
    lay = Layout(f"kites<{flat:g}{' foot' if foot else ''}")
    ip = lay.corner(p)
    vc = [lay.corner(v[i]) for i in sharp]
    xs = []
    for j, i in enumerate(sharp):
        s0, s1 = cum[i], cum[sharp[(j + 1) % len(sharp)]]
        if s1 <= s0:
            s1 += per
        x = 0.5 * (s0 + s1)
        if foot:
            f = s0 + _closest_on(_boundary_walk(v, s0 % per, s1 % per), p)
            x = float(np.clip(f, s0 + 0.2 * (s1 - s0), s1 - 0.2 * (s1 - s0)))
        xs.append(x)
    xc = [lay.corner(_at(v, cum, s % per)) for s in xs]
    for j, i in enumerate(sharp):
        nxt = (j + 1) % len(sharp)
        lay.side(vc[j], xc[j], _boundary_walk(v, cum[i], xs[j] % per))
        lay.side(xc[j], vc[nxt], _boundary_walk(v, xs[j] % per, cum[sharp[nxt]]))
        lay.side(ip, xc[j])
    for j in range(len(sharp)):
        lay.patches.append((ip, xc[j - 1], vc[j], xc[j]))
    # Every side the same count (the kite ring ties them all together).
    m = max(2, *(_needed(lay.sides[key], h) for key in lay.sides))
    for key in lay.sides:
        lay.count[key] = m
    return lay


def _caps(v: NDArray[np.float64], angles: NDArray[np.float64], h: float) -> Layout | None:
    """Elongated shapes with two sharp tips: a cap triangle at each tip (three kites
    around its centroid) and one block between the chords that cut the caps off."""
    sharp = np.flatnonzero(angles < FLAT_ANGLE)
    k = len(v)
    if len(sharp) != 2:
        return None
    ia, ib = int(sharp[0]), int(sharp[1])
    chain1 = [(ia + j) % k for j in range(1, (ib - ia) % k)]  # strictly between A and B, CCW
    chain2 = [(ib + j) % k for j in range(1, (ia - ib) % k)]
    if len(chain1) < 2 or len(chain2) < 2:
        return None
    lay = Layout("caps")
    cid = {i: lay.corner(v[i]) for i in {ia, ib, chain1[0], chain1[-1], chain2[0], chain2[-1]}}

    def cap(left: int, tip: int, right: int) -> tuple[int, int, int]:
        """Kites of the triangle (left, tip, right); returns the chord's corners and midpoint."""
        tri = [cid[left], cid[tip], cid[right]]
        centre = lay.corner(np.mean([v[left], v[tip], v[right]], axis=0))
        mids = []
        for j in range(3):
            a, b = tri[j], tri[(j + 1) % 3]
            x = lay.corner(0.5 * (lay.corners[a] + lay.corners[b]))
            lay.side(a, x)
            lay.side(x, b)
            lay.side(centre, x)
            mids.append(x)
        for j in range(3):
            lay.patches.append((centre, mids[j - 1], tri[j], mids[j]))
        return tri[2], mids[2], tri[0]  # chord right -> left, through its midpoint

    r_a, x_a, l_a = cap(chain2[-1], ia, chain1[0])  # chord chain1[0] -> chain2[-1]
    r_b, x_b, l_b = cap(chain1[-1], ib, chain2[0])
    c1, c1e, c2, c2e = cid[chain1[0]], cid[chain1[-1]], cid[chain2[0]], cid[chain2[-1]]
    lay.side(c1, c1e, v[chain1])
    lay.side(c2, c2e, v[chain2])
    lay.join([c1e, x_b, c2])  # the chord of cap B, as the block sees it
    lay.join([c2e, x_a, c1])
    lay.patches.append((c1, c1e, c2, c2e))
    # Counts: the caps' kites share one m; the block's chord sides then have 2m, and its
    # boundary chains a.
    chains = {(c1, c1e), (c1e, c1), (c2, c2e), (c2e, c2)}
    cap_sides = [key for key in lay.sides if key not in chains]
    m = max(2, *(_needed(lay.sides[key], h) for key in cap_sides))
    a = max(2, _needed(lay.sides[(c1, c1e)], h), _needed(lay.sides[(c2, c2e)], h))
    for key in cap_sides:
        lay.count[key] = m
    for key in chains:
        lay.count[key] = a
    del r_a, l_a, r_b, l_b
    return lay


def _four_corners(v: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arc-length positions of four boundary corners: the four sharpest vertices when
    they are clearly sharper than the rest, else four points a quarter apart."""
    cum = _arc(v)
    order = np.argsort(angles)
    if len(v) == 4 or (len(v) > 4 and angles[order[3]] < 135.0):
        return np.sort(cum[np.sort(order[:4])])
    s0 = cum[int(order[0])]
    return (s0 + cum[-1] * np.arange(4) / 4) % cum[-1]


def _block_or_ogrid(
    v: NDArray[np.float64], p: NDArray[np.float64], angles: NDArray[np.float64], h: float, ogrid: bool
) -> Layout:
    cum = _arc(v)
    s = np.sort(_four_corners(v, angles))
    lay = Layout("ogrid" if ogrid else "block")
    c = [lay.corner(_at(v, cum, si)) for si in s]
    for j in range(4):
        lay.side(c[j], c[(j + 1) % 4], _boundary_walk(v, s[j], s[(j + 1) % 4]))
    a = max(2, _needed(lay.sides[(c[0], c[1])], h), _needed(lay.sides[(c[2], c[3])], h))
    b = max(2, _needed(lay.sides[(c[1], c[2])], h), _needed(lay.sides[(c[3], c[0])], h))
    for j in range(4):
        lay.count[(c[j], c[(j + 1) % 4])] = lay.count[(c[(j + 1) % 4], c[j])] = a if j % 2 == 0 else b
    if not ogrid:
        lay.patches.append((c[0], c[1], c[2], c[3]))
        return lay
    q = [lay.corner(p + 0.45 * (lay.corners[ci] - p)) for ci in c]
    depth = max(float(np.hypot(*(lay.corners[ci] - lay.corners[qi]))) for ci, qi in zip(c, q, strict=True))
    r = max(1, int(np.ceil(depth / h)))
    for j in range(4):
        lay.side(q[j], q[(j + 1) % 4])
        lay.count[(q[j], q[(j + 1) % 4])] = lay.count[(q[(j + 1) % 4], q[j])] = a if j % 2 == 0 else b
        lay.side(q[j], c[j])
        lay.count[(q[j], c[j])] = lay.count[(c[j], q[j])] = r
    lay.patches.append((q[0], q[1], q[2], q[3]))
    for j in range(4):
        lay.patches.append((q[j], c[j], c[(j + 1) % 4], q[(j + 1) % 4]))
    return lay


def layouts(v: NDArray[np.float64], points: list[NDArray[np.float64]], h: float) -> list[Layout]:
    """Every applicable layout of the convex CCW polygon ``v`` for element size ``h``:
    kites around each candidate interior point with three flatness thresholds and two
    ways of placing ``X``, one block, and (five sides or more) an O-grid."""
    angles, _ = interior_angles(v)
    out = []
    for p in points:
        seen = set()
        for flat in (125.0, FLAT_ANGLE, 179.0):
            key = tuple(np.flatnonzero(angles < flat))
            if key in seen:
                continue
            seen.add(key)
            for foot in (False, True):
                kites = _kites(v, p, angles, h, flat, foot)
                if kites is not None:
                    out.append(kites)
    caps = _caps(v, angles, h)
    if caps is not None:
        out.append(caps)
    out.append(_block_or_ogrid(v, points[0], angles, h, ogrid=False))
    if len(v) >= 5:
        out.append(_block_or_ogrid(v, points[0], angles, h, ogrid=True))
    for lay in out:
        lay.h = h
    return out


def with_divisions(lay: Layout, n: int) -> Layout | None:
    """The layout with every patch side divided into ``n`` parts (a side made of two,
    as the caps' chords seen from the block, into ``n`` per part); None when a side runs
    along more polygon sides than ``n``."""
    if any(len(lay.sides[key]) - 1 > n for key in lay.sides):
        return None
    out = Layout(
        lay.name, lay.corners, lay.sides, {key: n for key in lay.count}, lay.patches, lay.composite, None
    )
    return out
