"""``scheme="mapped"``, the grids: a layout's patches meshed by transfinite interpolation.

Nodes on shared patch sides are numbered once, by the side, so the mesh conforms
by construction. Every interior node is regular except the patch corners.
:func:`mapped_mesh` builds every layout of :mod:`~cadquad.schemes.mapped.layouts`
coarse, keeps the one whose quads are best and refines only that one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.validity import strictly_convex
from cadquad.schemes.mapped.layouts import Layout, layouts, relax_layout, with_divisions
from cadquad.schemes.mapped.transition import grid_quads, patch_counts, patch_grid, tfi

__all__ = ["mapped_mesh", "refine_layout", "layout_counts", "LayoutTooFine"]


def _distribute(poly: NDArray[np.float64], count: int, h: float | None = None) -> NDArray[np.float64]:
    """``count + 1`` nodes along a polyline, its vertices among them, spacing as even as
    the vertices allow: each segment first gets what size ``h`` needs (when ``count``
    allows it), the rest by largest remainder."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    nseg = len(seg)
    share = seg / seg.sum() * count
    base = np.ones(nseg, dtype=int)
    if h is not None:
        need = np.maximum(1, np.ceil(seg / h - TOL.count)).astype(int)
        if need.sum() <= count:
            base = need
    per = np.maximum(base, np.floor(share).astype(int))
    while per.sum() > count:
        i = int(np.argmax(np.where(per > base, per - share, -np.inf)))
        per[i] -= 1
    while per.sum() < count:
        per[int(np.argmax(share - per))] += 1
    pts = [poly[:1]]
    for i in range(nseg):
        t = np.arange(1, per[i] + 1)[:, None] / per[i]
        pts.append(poly[i] + t * (poly[i + 1] - poly[i]))
    return np.vstack(pts)


#: Transition patches only in a layout whose tied counts are over the caller's cap (True),
#: and only when no tied layout is a candidate; or wherever they need fewer quads (False).
RESCUE_ONLY = True

#: The least worst scaled Jacobian of a layout with transition patches, on the coarse
#: grid and again refined: on the random polygons of ``benchmarks/mapped_vs_blossom.py`` the rescued
#: meshes below it were worse than the pieces' meshes they replaced (worst 0.04 to 0.43
#: against 0.56 to 0.68, with 30 to 50 % more quads).
TRANSITION_MIN_SJ = 0.5

#: The least worst and mean scaled Jacobian of the ``block@vertices`` layout
#: (:mod:`~.corners`), a rescue as templates are. Its worst quad is at its flattest corner
#: (the sine of that vertex's angle, which smoothing cannot change), and the pieces' worst
#: on the polygons it could rescue was mostly 0.65 to 0.71 (``benchmarks/mapped_vs_blossom.py``):
#: at 0.6, 4 of the 8 rescued meshes were worse than the pieces' they replaced.
VERTEX_BLOCK_MIN_SJ = (0.65, 0.9)


def _floor(lay: Layout) -> tuple[float, float]:
    """The least worst and mean scaled Jacobian ``lay`` may have: none unless a rescue."""
    if lay.name.startswith("block@vertices"):  # with templates too: the stricter floor
        return VERTEX_BLOCK_MIN_SJ
    return (TRANSITION_MIN_SJ, 0.0) if lay.thresholds else (0.0, 0.0)


def _meets(lay: Layout, worst: float, mean: float) -> bool:
    """Whether a grid of ``lay`` with that worst and mean scaled Jacobian is on its floor."""
    least, least_mean = _floor(lay)
    return worst >= least and mean >= least_mean


class LayoutTooFine(Exception):
    """Every mapped layout needs more quads than the caller allows (or the ones under the
    cap fold at this size); ``args[0]``: the fewest quads of a layout over the cap."""


def layout_counts(lay: Layout) -> tuple[int, int]:
    """The nodes and quads :func:`refine_layout` makes of ``lay`` (without making them)."""
    unique = [(a, b) for (a, b) in lay.sides if a < b]
    n_side = sum(lay.count[key] - 1 for key in unique)
    n_inner = n_quads = 0
    for i, (a, b, c, d) in enumerate(lay.patches):  # a loop over patches
        mu, mv, top, left = lay.divisions(a, b), lay.divisions(b, c), lay.divisions(d, c), lay.divisions(a, d)
        if mu == top and mv == left:
            n_inner += (mu - 1) * (mv - 1)
            n_quads += mu * mv
        else:  # unequal opposite counts (sized): a transition patch
            inner, quads = patch_counts((mu, mv, top, left), lay.thresholds[i], lay.geometry(i))
            n_inner += inner
            n_quads += quads
    return len(lay.corners) + n_side + n_inner, n_quads


def refine_layout(lay: Layout) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Structured grids on every patch by transfinite interpolation: points and quads."""
    corners = np.array(lay.corners)
    nc = len(corners)
    unique = [(a, b) for (a, b) in lay.sides if a < b]
    n_nodes, n_quads = layout_counts(lay)
    coords = np.empty((n_nodes, 2), dtype=np.float64)
    quads = np.empty((n_quads, 4), dtype=np.int64)
    coords[:nc] = corners
    ids: dict[tuple[int, int], NDArray[np.int64]] = {}
    nxt = nc
    for a, b in unique:
        inner = _distribute(lay.sides[(a, b)], lay.count[(a, b)], lay.h)[1:-1]
        coords[nxt : nxt + len(inner)] = inner
        idx = np.concatenate([[a], np.arange(nxt, nxt + len(inner)), [b]])
        nxt += len(inner)
        ids[(a, b)] = idx
        ids[(b, a)] = idx[::-1]
    for key, chain in lay.composite.items():
        ids[key] = np.concatenate(
            [ids[(chain[0], chain[1])]]
            + [ids[(chain[i], chain[i + 1])][1:] for i in range(1, len(chain) - 1)]
        )
    q_at = 0
    for i, (a, b, c, d) in enumerate(lay.patches):
        bottom, right = ids[(a, b)], ids[(b, c)]
        top, left = ids[(d, c)], ids[(a, d)]
        xb, xt, xl, xr = coords[bottom], coords[top], coords[left], coords[right]
        if len(bottom) == len(top) and len(left) == len(right):
            inner = tfi(xb, xt, xl, xr)
            block = grid_quads(bottom, top, left, right, nxt)
        else:  # unequal opposite counts (sized): the transition templates' grid
            inner, block = patch_grid(
                (bottom, right, top, left), (xb, xr, xt, xl), nxt, lay.thresholds[i], lay.geometry(i)
            )
        coords[nxt : nxt + len(inner)] = inner
        nxt += len(inner)
        quads[q_at : q_at + len(block)] = block
        q_at += len(block)
    return coords, quads


def _valid(xy: NDArray[np.float64], area: float) -> bool:
    """Every quad strictly convex (no collinear corner either) and counter-clockwise with
    no near-zero edge, and together they cover the polygon once: their areas sum to its
    area (a fold-over would count twice)."""
    if not strictly_convex(xy):  # as validate() takes it: a collinear corner is no corner
        return False
    e = np.roll(xy, -1, axis=1) - xy
    ln = np.sqrt((e * e).sum(axis=-1))
    if ln.min() <= TOL.layout_edge * ln.mean():  # a near-zero edge: nodes all but coincide
        return False
    d1, d2 = xy[:, 2] - xy[:, 0], xy[:, 3] - xy[:, 1]
    total = 0.5 * float(np.sum(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]))
    return abs(total - area) <= TOL.layout_area * area


def mapped_mesh(
    v: NDArray[np.float64],
    points: list[NDArray[np.float64]],
    h: float,
    n: int | None = None,
    choice: dict[str, int] | None = None,
    budget: Callable[[int, int], None] | None = None,
    max_quads: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64], str, tuple[NDArray[np.float64], ...]] | None:
    """The best valid layout's points and quads (worst scaled Jacobian first, then the
    mean, then the fewest quads), or None when no layout gives strictly convex quads.

    Sides get ``ceil(length / h)`` divisions (tied where patches demand), or all ``n``.
    ``choice`` remembers the chosen layout between calls for the same polygon (the size
    loop of :func:`cadquad.mesh` calls again with a smaller ``h``). ``budget(nodes, quads)``
    is called with the chosen layout's counts before its grids are built (it raises to
    refuse them: too many for memory, or for the caller). Layouts needing more than
    ``max_quads`` quads are not built; :class:`LayoutTooFine` says when none is left."""
    # Choose the layout on a coarse version (about 600 quads, or n <= 8), then refine only
    # that one: its quality barely depends on the resolution, its cost does.
    area = 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1])))
    coarse = max(h, float(np.sqrt(area / 600.0)))

    # Sized, the layouts over the cap get transition patches (all that save quads, without
    # the rescue-only rule); the coarse ones only where their fine one has them.
    relax_over = (np.inf if max_quads is None else max_quads) if RESCUE_ONLY else 0.0

    def build(size: float, divisions: int | None, relax: float | None = None) -> list[Layout | None]:
        lays: list[Layout | None] = list(layouts(v, points, size, sized=divisions is None, relax_over=relax))
        if divisions is not None:
            lays = [None if lay is None else with_divisions(lay, divisions) for lay in lays]
        return lays

    # Sized, the counts at h are known before any grid is built (interval assignment is
    # cheap): a layout over the caller's cap is not a candidate at all.
    fine = None
    if n is None and choice is not None and "layout" in choice:
        # The size loop's later calls: the layout chosen before, alone, when still under
        # the cap (else every layout, as on the first call).
        only = layouts(v, points, h, sized=True, only=choice["layout"], relax_over=relax_over)
        lay = only[choice["layout"]]
        if lay is not None and RESCUE_ONLY and not choice.get("transitions"):
            lay = only[choice["layout"]] = lay.untransitioned()  # chosen tied: stays tied
        if lay is not None and (max_quads is None or layout_counts(lay)[1] <= max_quads):
            fine = only
    if n is None and fine is None:
        fine = build(h, None, relax_over)
    over = [False] * (len(fine) if fine is not None else 64)
    if fine is not None and max_quads is not None:
        over = [lay is None or layout_counts(lay)[1] > max_quads for lay in fine]
    scored: list[tuple[tuple[float, float, int], int]] = []
    kept = choice is not None and "layout" in choice and not over[choice["layout"]]
    if kept and RESCUE_ONLY and fine is not None:  # chosen tied, it cannot come back with templates
        kept = bool(fine[choice["layout"]].thresholds) <= bool(choice.get("transitions"))
    if kept:
        scored.append(((0.0, 0.0, 0), choice["layout"]))  # chosen before, still under the cap
    too_fine = 0
    # The fewest quads of a layout over the cap (what the caller's fallback message names).
    least = min(
        (layout_counts(lay)[1] for lay, o in zip(fine or [], over, strict=False) if o and lay is not None),
        default=0,
    )
    remembered = bool(scored)
    for i, lay in enumerate([] if scored else build(coarse, None if n is None else min(n, 8))):
        if lay is None:
            continue
        if fine is not None and fine[i] is not None and fine[i].thresholds:
            relax_layout(lay, coarse)  # judged as it will be built
        else:
            lay = lay.untransitioned()
        if over[i] or (max_quads is not None and layout_counts(lay)[1] > max_quads):
            too_fine += 1  # too many quads at h (or even coarse)
            least = least or layout_counts(lay)[1]
            continue
        pts, quads = refine_layout(lay)
        xy = pts[quads]
        if not _valid(xy, area):
            continue
        sj = scaled_jacobian(xy)
        # Best worst element, then best mean, then fewest quads (ties within 1e-9).
        scored.append(((round(float(sj.min()), 9), round(float(sj.mean()), 9), -len(quads)), i))
    if RESCUE_ONLY and fine is not None and not remembered:
        # Transition patches and the block at vertices only rescue: candidates with them count
        # when no tied layout is one (a polygon meshed mapped before keeps its mesh), and only
        # on their floor (TRANSITION_MIN_SJ, VERTEX_BLOCK_MIN_SJ) coarse: else the pieces do better.
        plain = [c for c in scored if fine[c[1]] is None or not any(_floor(fine[c[1]]))]
        rescue = [c for c in scored if c not in plain and _meets(fine[c[1]], c[0][0], c[0][1])]
        too_fine += len(scored) - len(plain) - len(rescue) if not plain else 0
        scored = plain or rescue
    if not scored:
        if too_fine:
            raise LayoutTooFine(least)  # every layout needs more than max_quads
        return None
    lays = fine if fine is not None else build(h, n)
    # The best first; one that turns invalid refined (rare: a fold the coarse grid missed)
    # gives way to the next.
    for _score, i in sorted(scored, key=lambda c: c[0], reverse=True):
        chosen = lays[i]
        if chosen is None:
            continue
        if budget is not None:
            budget(*layout_counts(chosen))
        pts, quads = refine_layout(chosen)
        # Rescues are held to their floor refined too: a thin row can flatten a template
        # quad to a collinear corner that the coarse grid did not show.
        if _valid(pts[quads], area) and (
            not any(_floor(chosen))
            or _meets(chosen, *(f(scaled_jacobian(pts[quads])) for f in (np.min, np.mean)))
        ):
            break
    else:  # every candidate under the cap folds refined: the cap's fallback, if it refused any
        if choice is not None and choice.pop("layout", None) is not None:  # remembered: choose afresh
            return mapped_mesh(v, points, h, n, choice, budget, max_quads)
        if too_fine:
            raise LayoutTooFine(least)
        return None
    if choice is not None:
        choice["layout"] = i
        choice["transitions"] = int(bool(chosen.thresholds))
    patches = tuple(np.array([chosen.corners[i] for i in patch]) for patch in chosen.patches)
    return pts, quads, chosen.name, patches
