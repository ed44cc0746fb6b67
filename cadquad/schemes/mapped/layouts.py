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
    one structured grid, its corners at the four sharpest vertices (thin, four-sided
    shapes); sized, ``block@vertices`` too (:mod:`~.corners`: a rescue).
``ogrid``
    an inner quadrilateral around ``P`` and four ring patches out to four boundary
    points spaced by arc length: round, many-sided polygons.

:mod:`~.grid` meshes a layout's patches and picks the best; :mod:`~.assemble` makes the polygon's mesh.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import interior_angles, scaled_jacobian
from cadquad.schemes.mapped.corners import CLEARLY_SHARP, vertex_corners
from cadquad.schemes.mapped.intervals import assign, needed, relaxed
from cadquad.schemes.mapped.kites import (
    Chains,
    KiteCounts,
    balanced_counts,
    closest_on,
    kite_counts_many,
    split_points,
    widest,
)
from cadquad.schemes.mapped.transition import CARRY_SMALLER, patch_counts

__all__ = ["Layout", "layouts", "with_divisions", "relax_layout", "FLAT_ANGLE"]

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
    #: Per patch, the least count its grid may carry across each pair of opposite sides
    #: (bottom / top, right / left; :meth:`relax`; empty: no transition patches).
    thresholds: list[tuple[int, int]] = field(default_factory=list)
    #: With transition patches, the counts with every patch's opposite counts tied.
    tied: dict[tuple[int, int], int] = field(default_factory=dict)
    #: One-piece-deep transition patches keep templates out of their rows' end cells.
    inset: bool = False

    def untransitioned(self) -> Layout:
        """This layout with its tied counts (no transition patches)."""
        if not self.thresholds:
            return self
        return replace(
            self, name=self.name.removesuffix("+transitions"), count=self.tied, thresholds=[], tied={}
        )

    def join(self, chain: list[int]) -> None:
        """Declare the patch side ``chain[0] -> chain[-1]`` made of the sides between them."""
        self.composite[(chain[0], chain[-1])] = list(chain)
        self.composite[(chain[-1], chain[0])] = list(chain[::-1])

    def divisions(self, a: int, b: int) -> int:
        if (a, b) in self.composite:
            c = self.composite[(a, b)]
            return sum(self.count[(c[i], c[i + 1])] for i in range(len(c) - 1))
        return self.count[(a, b)]

    def constraints(self) -> list[tuple[list[tuple[int, int]], list[tuple[int, int]]]]:
        """The mappability constraints of the patches: opposite sides' counts equal, a
        composite side counting its parts (for :func:`~cadquad.schemes.mapped.intervals.assign`)."""

        def parts(a: int, b: int) -> list[tuple[int, int]]:
            c = self.composite.get((a, b))
            return [(a, b)] if c is None else [(c[i], c[i + 1]) for i in range(len(c) - 1)]

        out = []
        for a, b, c, d in self.patches:
            out.append((parts(a, b), parts(d, c)))
            out.append((parts(b, c), parts(a, d)))
        return out

    def assign(self, h: float) -> None:
        """Every side's count from the size ``h`` by interval assignment: its sides' own
        needs, and each patch's widths across (a grid line from one side to its opposite
        is at least as long as the chord between them: a hexagon's block is wider in the
        middle than at its ends)."""
        keys, pairs = [], []
        for a, b, c, d in self.patches:
            for (p, q), (r, t), across in (
                ((a, b), (d, c), (self.polyline(a, d), self.polyline(b, c))),
                ((b, c), (a, d), (self.polyline(a, b), self.polyline(d, c))),
            ):
                key = (
                    (p, q)
                    if (p, q) not in self.composite
                    else (r, t)
                    if (r, t) not in self.composite
                    else None
                )
                if key is None:  # both composite (the caps' straight chords): their sides suffice
                    continue
                keys.append(key)
                pairs.append(across)
        w = widest(pairs) if pairs else None
        minimum: dict[tuple[int, int], int] = {}
        for i, (key, across) in enumerate(zip(keys, pairs, strict=True)):
            m = int(np.ceil((_widest(*across) if w is None else float(w[i])) / h - TOL.count))
            minimum[key] = max(minimum.get(key, 1), m)
        self.count = assign(self.sides, self.constraints(), h, minimum)

    def relax(self, h: float, dense: bool) -> None:
        """The counts with transition patches allowed (opposite sides' counts may differ,
        :func:`~cadquad.schemes.mapped.intervals.relaxed`), and each patch's
        :attr:`thresholds`.

        A pair's threshold ``T`` is the least count a grid may carry across it: its
        width across and either side's length over ``h``. A width bounds the pair's
        longer side; ``dense``: where a side needs more than ``T`` (polygon vertices
        closer than ``h``), both sides at least ``T``, so the patch's grid can carry the
        smaller count and its template row sit along the dense side."""
        pairs, where = [], []
        for a, b, c, d in self.patches:
            pairs.append((self.polyline(a, d), self.polyline(b, c)))
            where.append(((a, b), (d, c)))
            pairs.append((self.polyline(a, b), self.polyline(d, c)))
            where.append(((b, c), (a, d)))
        w = widest(pairs)
        minimum: dict[tuple[int, int], int] = {}
        thresholds: list[int] = []
        for i, (sides, across) in enumerate(zip(where, pairs, strict=True)):
            width = int(np.ceil((_widest(*across) if w is None else float(w[i])) / h - TOL.count))
            lines = [self.polyline(*key) for key in sides]
            ln = [float(np.hypot(*np.diff(q, axis=0).T).sum()) for q in lines]
            t = max(width, 1, *(int(np.ceil(x / h - TOL.count)) for x in ln))
            thresholds.append(t)
            plain = [k for k in sorted(sides, key=lambda k: -ln[sides.index(k)]) if k not in self.composite]
            if plain:  # the width: on the longer side (a composite's parts have their own needs)
                minimum[plain[0]] = max(minimum.get(plain[0], 1), width)
            if dense and max(needed(q, h) for q in lines) > t:
                for key in plain:
                    minimum[key] = max(minimum.get(key, 1), t)
        self.count = relaxed(self.sides, self.constraints(), h, minimum)
        self.thresholds = [(thresholds[2 * j], thresholds[2 * j + 1]) for j in range(len(self.patches))]

    def geometry(self, i: int) -> tuple | None:
        """Patch ``i``'s sides as polylines (bottom, right, top, left) and the size
        (for graded transition rows; None without a size)."""
        if self.h is None:
            return None
        a, b, c, d = self.patches[i]
        return (self.polyline(a, b), self.polyline(b, c), self.polyline(d, c), self.polyline(a, d), self.h)

    def polyline(self, a: int, b: int) -> NDArray[np.float64]:
        """The patch side ``a -> b`` as one polyline (a composite one's parts joined)."""
        c = self.composite.get((a, b))
        if c is None:
            return self.sides[(a, b)]
        return np.vstack(
            [self.sides[(c[0], c[1])]] + [self.sides[(c[i], c[i + 1])][1:] for i in range(1, len(c) - 1)]
        )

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


def _boundary_walk(
    v: NDArray[np.float64], s0: float, s1: float, ch: Chains | None = None
) -> NDArray[np.float64]:
    """The boundary polyline between arc-length positions ``s0`` and ``s1`` (CCW, wrapping;
    ``ch``: the polygon's :class:`~cadquad.schemes.mapped.kites.Chains`, if made)."""
    rows, size = (Chains(v) if ch is None else ch).walks(np.array([s0]), np.array([s1]))
    return rows[0, : size[0]]


def _along(poly: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points at fractions ``t`` of a polyline's length."""
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poly, axis=0).T))])
    s = t * cum[-1]
    return np.stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])], axis=1)


def _widest(left: NDArray[np.float64], right: NDArray[np.float64]) -> float:
    """The longest chord between points at equal fractions of two polylines (a patch's
    opposite sides, both from the same end): the width its grid lines must span."""
    t = np.linspace(0.0, 1.0, 9)
    d = _along(left, t) - _along(right, t)
    return float(np.hypot(d[:, 0], d[:, 1]).max())


def _at(v: NDArray[np.float64], cum: NDArray[np.float64], s: float) -> NDArray[np.float64]:
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(v) - 1))
    t = (s - cum[i]) / max(cum[i + 1] - cum[i], TOL.divisor)
    return v[i] + t * (v[(i + 1) % len(v)] - v[i])


def _arc(v: NDArray[np.float64]) -> NDArray[np.float64]:
    seg = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def _kites_plan(
    v: NDArray[np.float64],
    p: NDArray[np.float64],
    angles: NDArray[np.float64],
    flat: float,
    foot: bool,
    ch: Chains,
) -> tuple | None:
    """Kites around ``p`` at the vertices sharper than ``flat`` degrees, before their
    counts: ``(p, sharp, xs, ends, name)`` (None: fewer than three sharp vertices); ``X`` on
    each chain (arc lengths ``xs``; ``ends``: the chains') at its middle, or (``foot``) at
    the chain's point nearest ``p``, which makes the kite's corners there right angles
    (kept at least a fifth of the chain from its ends). ``ch``: the polygon's
    :class:`~cadquad.schemes.mapped.kites.Chains`."""
    sharp = np.flatnonzero(angles < flat)
    if len(sharp) < 3:
        return None
    cum, per = ch.cum, ch.per
    ends = []
    for j, i in enumerate(sharp):
        s0, s1 = cum[i], cum[sharp[(j + 1) % len(sharp)]]
        ends.append((s0, s1 + per if s1 <= s0 else s1))
    xs = [0.5 * (s0 + s1) for s0, s1 in ends]
    if foot:  # every chain's walk at once
        rows, size = ch.walks(np.array([s0 % per for s0, _ in ends]), np.array([s1 % per for _, s1 in ends]))
        for j, ((s0, s1), at) in enumerate(zip(ends, closest_on(rows, size, p), strict=True)):
            xs[j] = float(min(max(s0 + at, s0 + 0.2 * (s1 - s0)), s1 - 0.2 * (s1 - s0)))
    return p, sharp, xs, ends, f"kites<{flat:g}{' foot' if foot else ''}"


def _kites_made(
    v: NDArray[np.float64], ch: Chains, plan: tuple, h: float, sized: bool, counts: KiteCounts | None
) -> Layout:
    """The kites layout of ``plan`` (:func:`_kites_plan`) with its ``counts`` at the plan's
    split points (:func:`~cadquad.schemes.mapped.kites.kite_counts`; None: degenerate
    chains, the per-side code). ``sized``: the counts come from ``h`` (interval
    assignment), and each ``X`` then moves along its chain so the chain's two counts share
    it evenly (:func:`_balanced_kites`; ``counts`` a list ``[balanced]`` when done already,
    as :func:`layouts` does for all its kites layouts at once)."""
    p, sharp, xs, ends, name = plan
    if counts is None:  # degenerate chains: the per-side code
        lay = _kite_layout(v, p, sharp, xs, h, name)
        return _balanced_kites(v, p, sharp, ends, lay, h) if sized else lay
    if sized:
        counts = (
            counts[0] if isinstance(counts, list) else balanced_counts(ch, [(p, sharp, ends, counts)], h)[0]
        )
    if counts is None:  # degenerate chains at some split points: the per-side code
        return _balanced_kites(v, p, sharp, ends, _kite_layout(v, p, sharp, xs, h, name), h)
    return _kite_layout(v, p, sharp, counts.xs, h, name, counts)


def _kite_layout(
    v: NDArray[np.float64],
    p: NDArray[np.float64],
    sharp: NDArray[np.int64],
    xs: list[float],
    h: float,
    name: str,
    counts: KiteCounts | None = None,
) -> Layout:
    """The kites with the chain points ``X`` at arc-length positions ``xs``, counts for ``h``
    (interval assignment; or ``counts``, the same made for many ``xs`` at once by
    :func:`~cadquad.schemes.mapped.kites.kite_counts`, with their polylines)."""
    lay = Layout(name)
    ip = lay.corner(p)
    vc = [lay.corner(v[i]) for i in sharp]
    k = len(sharp)
    if counts is None:
        cum = _arc(v)
        per = cum[-1]
        xc = [lay.corner(_at(v, cum, s % per)) for s in xs]
        first = [_boundary_walk(v, cum[i], xs[j] % per) for j, i in enumerate(sharp)]
        last = [_boundary_walk(v, xs[j] % per, cum[sharp[(j + 1) % k]]) for j in range(k)]
    else:
        xc = [lay.corner(x) for x in counts.x.copy()]
        first = [counts.first[0][j, : counts.first[1][j]].copy() for j in range(k)]
        last = [counts.last[0][j, : counts.last[1][j]].copy() for j in range(k)]
    for j in range(k):
        nxt = (j + 1) % k
        lay.side(vc[j], xc[j], first[j])
        lay.side(xc[j], vc[nxt], last[j])
        lay.side(ip, xc[j])
    for j in range(k):
        lay.patches.append((ip, xc[j - 1], vc[j], xc[j]))
    if counts is None:
        lay.assign(h)
        return lay
    # Spoke j, chain j+1's first part and chain j-1's last part: one class, count s[j]
    # (the keys in interval assignment's order, both directions).
    s = [int(c) for c in counts.s]
    of = {}
    for j in range(k):
        of[(ip, xc[j])] = s[j]
        of[(vc[j], xc[j])] = s[j - 1]
        of[(vc[(j + 1) % k], xc[j])] = s[(j + 1) % k]
    for key in sorted(of):
        lay.count[key] = lay.count[key[::-1]] = of[key]
    return lay


def _balanced_kites(
    v: NDArray[np.float64],
    p: NDArray[np.float64],
    sharp: NDArray[np.int64],
    ends: list[tuple[float, float]],
    lay: Layout,
    h: float,
) -> Layout:
    """Move each chain's split point to match its two counts, a few rounds, the fewest quads kept.

    Kite ``j`` is a grid of ``s[j-1] x s[j]`` (``s``: the spokes' counts, the free
    variables); chain ``j`` carries ``s[j-1]`` pieces before ``X_j`` and ``s[j+1]`` after.
    With ``X_j`` where the chain's pieces are all alike long, a chain whose halves needed
    unequal counts no longer forces its shorter half's spoke up; the spokes' lengths
    change with ``X``, so the counts are assigned again (a fixed-point iteration, kept
    within :data:`~cadquad.schemes.mapped.kites.SPLIT_WINDOW` of the chain's ends so no kite gets a sliver corner).
    The layouts built one by one (degenerate chains); :func:`~cadquad.schemes.mapped.kites.balanced_counts` otherwise."""
    k = len(sharp)
    ip, xc = 0, list(range(1 + k, 1 + 2 * k))
    best, best_q = lay, _quads(lay)
    shape = _patch_shape(lay)
    for _ in range(6):
        s = [lay.count[(ip, xc[j])] for j in range(k)]
        lay = _kite_layout(v, p, sharp, split_points(s, ends), h, best.name)
        q = _quads(lay)
        if q >= best_q or _patch_shape(lay) < min(0.9 * shape, 0.5):
            break  # no fewer quads, or kites misshapen (a kite's corner nearly flat)
        best, best_q = lay, q
    return best


def _patch_shape(lay: Layout) -> float:
    """The worst scaled Jacobian of the patches' corner quadrilaterals (the kites' shapes)."""
    corners = np.array(lay.corners)
    return float(scaled_jacobian(corners[np.array(lay.patches)]).min())


def _quads(lay: Layout) -> int:
    """The layout's quads (a transition patch's as :func:`~cadquad.schemes.mapped.transition.patch_counts` counts them)."""
    total = 0
    for i, (a, b, c, d) in enumerate(lay.patches):  # a loop over patches
        n = (lay.divisions(a, b), lay.divisions(b, c), lay.divisions(d, c), lay.divisions(a, d))
        same = n[0] == n[2] and n[1] == n[3]
        total += n[0] * n[1] if same else patch_counts(n, lay.thresholds[i], lay.geometry(i))[1]
    return total


def _tips(angles: NDArray[np.float64]) -> tuple[int, int, list[int], list[int]] | None:
    """The caps' two sharp tips and the vertices strictly between them (each way round,
    CCW), or None when the polygon has no caps layout."""
    sharp = np.flatnonzero(angles < FLAT_ANGLE)
    k = len(angles)
    if len(sharp) != 2:
        return None
    ia, ib = int(sharp[0]), int(sharp[1])
    chain1 = [(ia + j) % k for j in range(1, (ib - ia) % k)]  # strictly between A and B, CCW
    chain2 = [(ib + j) % k for j in range(1, (ia - ib) % k)]
    if len(chain1) < 2 or len(chain2) < 2:
        return None
    return ia, ib, chain1, chain2


def _caps(v: NDArray[np.float64], angles: NDArray[np.float64], h: float) -> Layout | None:
    """Elongated shapes with two sharp tips: a cap triangle at each tip (three kites
    around its centroid) and one block between the chords that cut the caps off."""
    tips = _tips(angles)
    if tips is None:
        return None
    ia, ib, chain1, chain2 = tips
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
    # Counts: the caps' chords, seen from the block, are sums of two cap sides each.
    lay.assign(h)
    del r_a, l_a, r_b, l_b
    return lay


def _four_corners(v: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arc-length positions of four boundary corners: the four sharpest vertices when
    they are clearly sharper than the rest, else four points a quarter apart."""
    cum = _arc(v)
    order = np.argsort(angles)
    if len(v) == 4 or (len(v) > 4 and angles[order[3]] < CLEARLY_SHARP):
        return np.sort(cum[np.sort(order[:4])])
    s0 = cum[int(order[0])]
    return (s0 + cum[-1] * np.arange(4) / 4) % cum[-1]


def _block_or_ogrid(
    v: NDArray[np.float64],
    p: NDArray[np.float64],
    angles: NDArray[np.float64],
    h: float,
    ogrid: bool,
    inner: float = 0.45,
    at: NDArray[np.float64] | None = None,
) -> Layout:
    cum = _arc(v)
    s = np.sort(_four_corners(v, angles) if at is None else at)
    lay = Layout("ogrid" if ogrid else "block" if at is None else "block@vertices")
    c = [lay.corner(_at(v, cum, si)) for si in s]
    rows, size = Chains(v).walks(s, np.roll(s, -1))
    for j in range(4):
        lay.side(c[j], c[(j + 1) % 4], rows[j, : size[j]].copy())
    if not ogrid:
        lay.patches.append((c[0], c[1], c[2], c[3]))
        lay.assign(h)
        return lay
    if inner != 0.45:
        lay.name = f"ogrid{inner:g}"
    q = [lay.corner(p + inner * (lay.corners[ci] - p)) for ci in c]
    for j in range(4):
        lay.side(q[j], q[(j + 1) % 4])
        lay.side(q[j], c[j])
    lay.patches.append((q[0], q[1], q[2], q[3]))
    for j in range(4):
        lay.patches.append((q[j], c[j], c[(j + 1) % 4], q[(j + 1) % 4]))
    lay.assign(h)
    return lay


def layouts(
    v: NDArray[np.float64],
    points: list[NDArray[np.float64]],
    h: float,
    sized: bool = False,
    only: int | Collection[int] | None = None,
    relax_over: float | None = None,
) -> list[Layout | None]:
    """Every applicable layout of the convex CCW polygon ``v`` for element size ``h``:
    kites around each candidate interior point with three flatness thresholds and two
    ways of placing ``X``, one block, and (five sides or more) an O-grid.

    ``sized``: the counts will be used as assigned (not replaced by
    :func:`with_divisions`), so the kites' split points may move to suit them.
    ``relax_over``: a sized layout needing more quads than that gets its counts again with
    transition patches allowed (:func:`relax_layout`; None: never).
    ``only``: build that one of the list alone, or those (the others None; the list is the same
    length, which layouts apply is known before any is built)."""
    angles, _ = interior_angles(v)
    ch = Chains(v)
    makers: list[Callable[[], Layout | None] | None] = []
    kites: dict[
        int, tuple[NDArray[np.float64], NDArray[np.float64], float, bool]
    ] = {}  # made together, below
    for p in points:
        seen = set()
        for flat in (125.0, FLAT_ANGLE, 179.0):
            key = tuple(np.flatnonzero(angles < flat))
            if key in seen:
                continue
            seen.add(key)
            if len(key) < 3:  # no kites at fewer than three sharp vertices
                continue
            for foot in (False, True):
                kites[len(makers)] = (p, angles, flat, foot)
                makers.append(None)
    if _tips(angles) is not None:
        makers.append(partial(_caps, v, angles, h))
    makers.append(partial(_block_or_ogrid, v, points[0], angles, h, ogrid=False))
    if len(v) >= 5:
        makers.append(partial(_block_or_ogrid, v, points[0], angles, h, ogrid=True))
        if sized:  # the inner block's sides take the ring's counts: larger, it is less over-refined
            makers.append(partial(_block_or_ogrid, v, points[0], angles, h, ogrid=True, inner=0.7))
    if sized and (at := vertex_corners(v, angles)) is not None:  # last: the others keep their index
        makers.append(partial(_block_or_ogrid, v, points[0], angles, h, ogrid=False, at=at))
    if sized and len(v) >= 5:  # the O-grid whose ring steps its counts down (:mod:`~.ring`: off)
        from cadquad.schemes.mapped import ring  # (it imports this module)

        if ring.BANDS:
            makers.append(partial(ring.banded_ogrid, v, points[0], h))
    wanted = range(len(makers)) if only is None else {only} if isinstance(only, int) else set(only)
    # The kites layouts' counts all at once (kite_counts_many, balanced_counts: a round's
    # calls for all of them), then each layout built from its own.
    plans = {i: _kites_plan(v, *kites[i], ch) for i in kites if i in wanted}
    made = kite_counts_many(ch, [q[:3] for q in plans.values()], h) if plans else []
    counts: dict[int, Any] = dict(zip(plans, made, strict=True))
    if sized and plans:
        ok = [i for i in plans if counts[i] is not None]
        balanced = balanced_counts(ch, [(*plans[i][:2], plans[i][3], counts[i]) for i in ok], h)
        counts.update({i: [c] for i, c in zip(ok, balanced, strict=True)})
    out = [
        None
        if i not in wanted
        else _kites_made(v, ch, plans[i], h, sized, counts[i])
        if make is None
        else make()
        for i, make in enumerate(makers)
    ]
    for lay in out:
        if lay is not None:
            lay.h = h
            if sized and TRANSITIONS and relax_over is not None and _quads(lay) > relax_over:
                relax_layout(lay, h)  # (grid.py's _relaxes says the same of a layout made unrelaxed)
    return out


#: With ``size``, patches may have unequal opposite counts (transition templates,
#: :mod:`~cadquad.schemes.mapped.transition`) where that saves quads. False: every
#: patch's opposite counts equal, as before the templates (for comparisons).
TRANSITIONS = True


def relax_layout(lay: Layout, h: float) -> None:
    """The layout's counts assigned again with transition patches allowed (both ways:
    carrying the larger counts, and with dense sides' opposites raised so the smaller
    can be carried), the fewest quads kept (the tied counts when none needs fewer)."""
    if lay.name.startswith("ogrid@bands"):  # made with its own transition counts
        return
    tied = dict(lay.count)
    best, best_q = (tied, []), _quads(lay)
    for dense in (False,) if CARRY_SMALLER == np.inf else (False, True):
        lay.relax(h, dense)
        q = _quads(lay)
        if q < best_q:
            best, best_q = (lay.count, lay.thresholds), q
    lay.count, lay.thresholds = best[0], best[1]
    if best[1]:
        lay.name += "+transitions"
        lay.tied = tied


def with_divisions(lay: Layout, n: int) -> Layout | None:
    """The layout with every patch side divided into ``n`` parts (a side made of two,
    as the caps' chords seen from the block, into ``n`` per part); None when a side runs
    along more polygon sides than ``n``."""
    if any(len(lay.sides[key]) - 1 > n for key in lay.sides):
        return None
    return Layout(
        lay.name, lay.corners, lay.sides, {key: n for key in lay.count}, lay.patches, lay.composite, None
    )
