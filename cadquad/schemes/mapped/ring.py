"""``scheme="mapped"``, the O-grid whose ring steps its counts down (``ogrid@bands``, sized only).

The O-grid of :mod:`~cadquad.schemes.mapped.layouts` ties its inner block's sides to
the boundary's counts (each ring patch's inner side is opposite a boundary chain): a
polygon with many vertices, every one a node, puts that many pieces on every line of
the block. Here the ring is two layers around the block ``Q``:

- an *outer ring* of four patches from the boundary chains to the quadrilateral ``R``
  (tied: each chain's count ``N_j`` on ``R``'s side ``j``, rows across it enough for its
  widest chord, the chains' bulge over their chords);
- a *band* of four patches between ``R`` and ``Q``, one piece deep (:data:`BAND_DEPTH` of
  the size along the bisectors at the corners, at most half the ring's depth): each a row of 3-to-1 templates
  (:mod:`~cadquad.schemes.mapped.transition`) joining ``N_j`` to the block's count
  ``M_j``, as the block needs (its sides' lengths and widths over the size), of ``N_j``'s
  parity, ``N_j <= 2 M_j`` so no two templates are side by side (:data:`BAND_RATIO`);
- the block, ``M_0 x M_1`` (``M_0 = M_2``, ``M_1 = M_3``).

The corners: each inner one ``Q_j`` on a ray from the interior point ``P`` in a direction
of the polygon's principal frame (its second moments of area: ``(+-s1 cos a, +-s2 sin a)``,
``s`` the principal radii of gyration, ``a`` the one of :data:`TURNS` whose chains bulge
least over their chords) at a distance from the boundary a fraction of ``P``'s
(:data:`RING_DEPTH`), and its outer one ``C_j`` where the bisector of the block's outside
angle at ``Q_j`` meets the boundary (the ring patches' corners there about 135 degrees).
Like every layout with templates it only rescues (:data:`~cadquad.schemes.mapped.grid.RESCUE_ONLY`), on its floor
(:data:`~cadquad.schemes.mapped.grid.TRANSITION_MIN_SJ`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.schemes.mapped.transition import templates

__all__ = ["ring_corners", "banded_ogrid", "BANDS", "RING_DEPTH", "TURNS", "BAND_RATIO", "BAND_DEPTH"]

#: The layout among the sized ones (a rescue). Off, as measured (docs/mapped.md): on the
#: random polygons of ``benchmarks/mapped_vs_blossom.py`` it is never taken (on the 50
#: many-sided ones its worst scaled Jacobian is 0.35 to 0.51 unsmoothed, against the
#: template floor's 0.5 and the pieces' 0.6 to 0.7), so no mesh changes with it on.
BANDS = False

#: The ring's depth at the corners ``Q_j``: a fraction of ``P``'s distance to the nearest side.
RING_DEPTH = 0.45

#: The rays' angles ``a`` (degrees) tried in the principal frame.
TURNS = (20.0, 30.0, 40.0, 45.0)

#: A band's fine count at most this many times its coarse one (2: no two templates side
#: by side; up to 3 a row joins, :func:`~cadquad.schemes.mapped.transition.templates`).
BAND_RATIO = 2.0

#: The band's radial pieces (along the block's outside bisectors) over the size.
BAND_DEPTH = 0.65


def _frame(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The principal axes (2, 2: rows the unit axes) and radii of gyration (2,) of the
    CCW polygon ``v``'s area (a fan of triangles from its first vertex)."""
    a, b = v[1:-1] - v[0], v[2:] - v[0]
    w = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])  # the triangles' areas
    c = (a + b) / 3.0
    centre = (w[:, None] * c).sum(axis=0) / w.sum()
    # Each triangle's second moment about the polygon's centroid (its vertices 0, a, b).
    pts = np.stack([np.zeros_like(a), a, b], axis=1) - centre  # (t, 3, 2)
    s = pts.sum(axis=1)
    m = (np.einsum("tij,tik->tjk", pts, pts) + np.einsum("tj,tk->tjk", s, s)) / 12.0
    second = (w[:, None, None] * m).sum(axis=0) / w.sum()
    val, vec = np.linalg.eigh(second)
    return vec.T[::-1], np.sqrt(np.maximum(val[::-1], 0.0))


def ring_corners(
    v: NDArray[np.float64], p: NDArray[np.float64], depth: float, turn: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The arc-length positions (4,) of the outer corners ``C_j`` (CCW, the first the
    least) and the inner corners ``Q_j`` (4, 2) at ``depth`` (a fraction of ``P``'s
    distance to the nearest side) from the boundary around ``p`` in the convex CCW polygon
    ``v``, the rays along ``(+-s1 cos turn, +-s2 sin turn)`` in its principal frame
    (:func:`_frame`). None when two outer corners fall on one point."""
    e = np.roll(v, -1, axis=0) - v
    ln = np.hypot(e[:, 0], e[:, 1])
    n = np.stack([e[:, 1], -e[:, 0]], axis=1) / ln[:, None]  # outward unit normals (CCW)
    dist = ((v - p) * n).sum(axis=1)  # P's distance to every side's line
    d = depth * float(dist.min())
    axes, radii = _frame(v)
    r = radii * [np.cos(np.radians(turn)), np.sin(np.radians(turn))]
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    u = (signs * r) @ axes  # the four rays' directions (CCW in the frame when it turns CCW)
    u /= np.hypot(u[:, 0], u[:, 1])[:, None]
    if u[0, 0] * u[1, 1] - u[0, 1] * u[1, 0] < 0:  # a reflected frame: the rays the other way round
        u = u[::-1]
    # Along a ray p + s u the distance to side i's line is dist_i - s (u . n_i): the
    # boundary is at distance D first where that is least over the sides it approaches.
    un = u @ n.T  # (4, k)
    s = np.where(un > TOL.divisor, (dist[None, :] - d) / np.where(un > TOL.divisor, un, 1.0), np.inf)
    q = p + s.min(axis=1)[:, None] * u
    # Each outer corner where the ray from Q along the bisector of the block's outside
    # angle there meets the boundary (the ring patches' corners at Q alike, 135 degrees
    # at a right-angled block).
    fwd = np.roll(q, -1, axis=0) - q
    back = np.roll(q, 1, axis=0) - q
    w = -(fwd / np.hypot(*fwd.T)[:, None] + back / np.hypot(*back.T)[:, None])
    w /= np.maximum(np.hypot(w[:, 0], w[:, 1]), TOL.divisor)[:, None]
    gap = ((v[None, :, :] - q[:, None, :]) * n[None]).sum(axis=2)  # Q's distance to each side's line
    wn = w @ n.T
    reach = np.where(wn > TOL.divisor, gap / np.where(wn > TOL.divisor, wn, 1.0), np.inf)
    side = np.argmin(reach, axis=1)
    hit = q + reach[np.arange(4), side][:, None] * w
    t = ((hit - v[side]) * e[side]).sum(axis=1) / ln[side] ** 2
    cum = np.concatenate([[0.0], np.cumsum(ln)])
    at = cum[side] + np.clip(t, 0.0, 1.0) * ln[side]
    first = int(np.argmin(at))
    order = (np.arange(4) + first) % 4
    at, q = at[order], q[order]
    if np.any(np.diff(at) <= TOL.layout_edge * cum[-1]):
        return None
    return at, q


def _bulge(v: NDArray[np.float64], at: NDArray[np.float64]) -> float:
    """The most a boundary chain between outer corners (arc positions ``at``) bulges over
    its chord: the farthest vertex from the chord's line, over the chord's length."""
    from cadquad.schemes.mapped.kites import Chains  # (it is imported by layouts)

    rows, size = Chains(v).walks(at, np.roll(at, -1))
    worst = 0.0
    for j in range(4):  # a loop over the chains
        x = rows[j, : size[j]]
        d = x[-1] - x[0]
        ln = float(np.hypot(*d))
        off = np.abs(d[0] * (x[:, 1] - x[0, 1]) - d[1] * (x[:, 0] - x[0, 0])) / max(ln, TOL.divisor)
        worst = max(worst, float(off.max()) / max(ln, TOL.divisor))
    return worst


def _stepped(lay, block: list[tuple[int, int]], ring: list[tuple[int, int]], least: list[int]) -> bool:  # noqa: ANN001
    """The band's counts: each block side ``M_j`` of its ring side's ``N_j``'s parity, at
    most ``N_j``, at least ``least[j]`` (the ring side's length over the size: its plain
    cells' pieces, one per block piece, :func:`banded_ogrid`) and ``N_j <= BAND_RATIO x
    M_j``, raising counts only (a ring side's raise is its chain's: they are tied),
    opposite block sides equal. False when the band saves nothing (every ``M_j = N_j``)."""
    n = [lay.count[k] for k in ring]
    m = [max(lay.count[k], x) for k, x in zip(block, least, strict=True)]
    for _ in range(8):  # a few rounds (the counts only rise, each pair settles in one or two)
        before = (list(n), list(m))
        for a, b in ((0, 2), (1, 3)):  # the pairs of opposite block sides
            if n[a] % 2 != n[b] % 2:
                n[min((a, b), key=lambda i: n[i])] += 1
            mm = max(m[a], m[b], 2, int(np.ceil(max(n[a], n[b]) / BAND_RATIO - TOL.count)))
            mm += (mm - n[a]) % 2
            for i in (a, b):
                n[i], m[i] = max(n[i], mm), mm
        if (n, m) == before:
            break
    for k, x in [*zip(ring, n, strict=True), *zip(block, m, strict=True)]:
        lay.count[k] = lay.count[k[::-1]] = x
    rules = all(x >= y and (x - y) % 2 == 0 and x <= BAND_RATIO * y for x, y in zip(n, m, strict=True))
    return rules and m[0] == m[2] and m[1] == m[3] and n != m


def banded_ogrid(v: NDArray[np.float64], p: NDArray[np.float64], h: float):  # noqa: ANN201
    """The ``ogrid@bands+transitions`` layout of the convex CCW polygon ``v`` around ``p``
    for size ``h`` (the module docstring), or None: degenerate corners, a ring too shallow
    for a band, or a band that saves nothing."""
    from cadquad.schemes.mapped.kites import Chains
    from cadquad.schemes.mapped.layouts import Layout, _at  # (layouts imports this module lazily)

    made = [ring_corners(v, p, RING_DEPTH, t) for t in TURNS]
    made = [x for x in made if x is not None]
    if not made:
        return None
    at, q = min(made, key=lambda x: _bulge(v, x[0]))
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*(np.roll(v, -1, axis=0) - v).T))])
    c = np.array([_at(v, cum, s) for s in at])
    out = c - q
    depth = np.hypot(out[:, 0], out[:, 1])
    # The band about a piece deep (its radial pieces, along the bisectors, within the size).
    reach = min(BAND_DEPTH * h, 0.5 * float(depth.min()))
    if not reach > TOL.layout_edge * float(cum[-1]):
        return None
    r = q + reach * out / depth[:, None]
    lay = Layout("ogrid@bands+transitions")
    ci = [lay.corner(x) for x in c]
    ri = [lay.corner(x) for x in r]
    qi = [lay.corner(x) for x in q]
    rows, size = Chains(v).walks(at, np.roll(at, -1))
    for j in range(4):  # a loop over the ring's four sides
        k = (j + 1) % 4
        lay.side(ci[j], ci[k], rows[j, : size[j]].copy())
        lay.side(ri[j], ri[k])
        lay.side(qi[j], qi[k])
        lay.side(ri[j], ci[j])
        lay.side(qi[j], ri[j])
    outer = [(ri[j], ci[j], ci[(j + 1) % 4], ri[(j + 1) % 4]) for j in range(4)]
    band = [(qi[j], ri[j], ri[(j + 1) % 4], qi[(j + 1) % 4]) for j in range(4)]
    lay.patches = [*outer, *band, (qi[0], qi[1], qi[2], qi[3])]
    lay.assign(h)  # every patch tied: the O-grid with a band, for untransitioned()
    tied = dict(lay.count)
    lay.patches = [*outer, (qi[0], qi[1], qi[2], qi[3])]  # the band's counts free ...
    lay.assign(h)
    lay.patches = [*outer, *band, (qi[0], qi[1], qi[2], qi[3])]
    ring = [(ri[j], ri[(j + 1) % 4]) for j in range(4)]
    block = [(qi[j], qi[(j + 1) % 4]) for j in range(4)]
    if any(lay.count[(qi[j], ri[j])] != 1 for j in range(4)):
        return None  # (a band piece longer than the size: never, its reach is under h)
    least = [int(np.ceil(float(np.hypot(*(r[(j + 1) % 4] - r[j]))) / h - TOL.count)) for j in range(4)]
    if not _stepped(lay, block, ring, least):  # ... then stepped down from the ring's
        return None
    for j in range(4):  # the ring sides' raises onto their chains (tied one to one)
        lay.count[(ci[j], ci[(j + 1) % 4])] = lay.count[(ci[(j + 1) % 4], ci[j])] = lay.count[ring[j]]
    for j in range(4):  # the ring sides' nodes over the block's, as the band's row joins them
        n, m = lay.count[ring[j]], lay.count[block[j]]
        width = 1 + 2 * templates(n, m, inset=True)
        cell = np.repeat(np.arange(m), width)  # each fine piece's cell: 1 or 3 pieces under it
        piece = np.arange(n) - (np.cumsum(width) - width)[cell]
        f = np.append((cell + piece / width[cell]) / m, 1.0)
        lay.side(*ring[j], r[j] + f[:, None] * (r[(j + 1) % 4] - r[j]))
    lay.thresholds = [(1, 1)] * len(lay.patches)
    lay.inset = True
    lay.tied = tied
    return lay
