"""``scheme="mapped"``, the grids: a layout's patches meshed by transfinite interpolation.

Nodes on shared patch sides are numbered once, by the side, so the mesh conforms
by construction. Every interior node is regular except the patch corners.
:func:`mapped_mesh` builds every layout of :mod:`~cadquad.schemes.mapped.layouts`
coarse, keeps the one whose quads are best and refines only that one.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.kernels.convexity import BLOCK, corner_blocks, refused
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.mapped import layouts as _layouts
from cadquad.schemes.mapped.layouts import Layout, layouts, relax_layout, with_divisions
from cadquad.schemes.mapped.transition import grid_quads, patch_counts, patch_grid, tfi

__all__ = ["mapped_mesh", "refine_layout", "boundary_nodes", "layout_counts", "LayoutTooFine"]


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


def _floor(lay: Layout, relaxed: bool = False) -> tuple[float, float]:
    """The least worst and mean scaled Jacobian ``lay`` may have: none unless a rescue
    (``relaxed``: as it will be with transition patches)."""
    if lay.name.startswith("block@vertices"):  # with templates too: the stricter floor
        return VERTEX_BLOCK_MIN_SJ
    return (TRANSITION_MIN_SJ, 0.0) if relaxed or lay.thresholds else (0.0, 0.0)


def _meets(lay: Layout, worst: float, mean: float) -> bool:
    """Whether a grid of ``lay`` with that worst and mean scaled Jacobian is on its floor."""
    least, least_mean = _floor(lay)
    return worst >= least and mean >= least_mean


def relaxes(lay: Layout, relax_over: float) -> bool:
    """Whether :func:`~cadquad.schemes.mapped.layouts.layouts` gives the sized layout ``lay``
    transition patches for ``relax_over``: it needs more quads than that."""
    return _layouts.TRANSITIONS and layout_counts(lay)[1] > relax_over


class LayoutTooFine(Exception):
    """Every mapped layout needs more quads than the caller allows (or the ones under the
    cap fold at this size); ``args``: the fewest quads of a layout over the cap, and of one
    that a larger cap could let win (:meth:`_Search.hopeful`)."""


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


def _side_ids(lay: Layout) -> tuple[dict[tuple[int, int], NDArray[np.int64]], int]:
    """The node ids along every patch side (both directions, composites joined) as
    :func:`refine_layout` numbers them: the corners first, then each side's inner nodes
    side by side; and the first id after them (the patches' inner nodes)."""
    ids: dict[tuple[int, int], NDArray[np.int64]] = {}
    nxt = len(lay.corners)
    for a, b in ((a, b) for (a, b) in lay.sides if a < b):
        idx = np.concatenate([[a], np.arange(nxt, nxt + lay.count[(a, b)] - 1), [b]])
        nxt += lay.count[(a, b)] - 1
        ids[(a, b)] = idx
        ids[(b, a)] = idx[::-1]
    for key, chain in lay.composite.items():
        ids[key] = np.concatenate(
            [ids[(chain[0], chain[1])]]
            + [ids[(chain[i], chain[i + 1])][1:] for i in range(1, len(chain) - 1)]
        )
    return ids, nxt


def refine_layout(lay: Layout) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Structured grids on every patch by transfinite interpolation: points and quads."""
    corners = np.array(lay.corners)
    nc = len(corners)
    n_nodes, n_quads = layout_counts(lay)
    coords = np.empty((n_nodes, 2), dtype=np.float64)
    quads = np.empty((n_quads, 4), dtype=np.int64)
    coords[:nc] = corners
    ids, nxt = _side_ids(lay)
    for a, b in ((a, b) for (a, b) in lay.sides if a < b):
        coords[ids[(a, b)][1:-1]] = _distribute(lay.sides[(a, b)], lay.count[(a, b)], lay.h)[1:-1]
    q_at = 0
    for i, (a, b, c, d) in enumerate(lay.patches):
        bottom, right = ids[(a, b)], ids[(b, c)]
        top, left = ids[(d, c)], ids[(a, d)]
        xb, xt, xl, xr = coords[bottom], coords[top], coords[left], coords[right]
        if len(bottom) == len(top) and len(left) == len(right):  # made in place
            mu, mv = len(bottom) - 1, len(left) - 1
            tfi(xb, xt, xl, xr, out=coords[nxt : nxt + (mu - 1) * (mv - 1)])
            grid_quads(bottom, top, left, right, nxt, out=quads[q_at : q_at + mu * mv])
            nxt, q_at = nxt + (mu - 1) * (mv - 1), q_at + mu * mv
            continue
        # Unequal opposite counts (sized): the transition templates' grid.
        inner, block = patch_grid(
            (bottom, right, top, left),
            (xb, xr, xt, xl),
            nxt,
            lay.thresholds[i],
            lay.geometry(i),
            inset=lay.inset,
        )
        coords[nxt : nxt + len(inner)] = inner
        nxt += len(inner)
        quads[q_at : q_at + len(block)] = block
        q_at += len(block)
    return coords, quads


def boundary_nodes(lay: Layout) -> NDArray[np.int64]:
    """The boundary nodes of :func:`refine_layout`'s grid of ``lay`` counter-clockwise from
    the smallest, as :func:`cadquad.kernels.topology.boundary_ring` finds them, from the
    layout: the patch sides (their parts) in one patch only, each as its patch runs it
    (every node on a patch side is one of that side's; a transition template's extra
    nodes are inside its patch)."""
    held: dict[tuple[int, int], int] = {}
    runs = []
    for a, b, c, d in lay.patches:  # a loop over patches' sides
        for p, q in ((a, b), (b, c), (c, d), (d, a)):
            chain = lay.composite.get((p, q), [p, q])
            for part in zip(chain[:-1], chain[1:], strict=True):
                held[(min(part), max(part))] = held.get((min(part), max(part)), 0) + 1
                runs.append(part)
    out = {a: (a, b) for a, b in runs if held[(min(a, b), max(a, b))] == 1}
    ids, _ = _side_ids(lay)
    start = at = min(out)
    ring = []
    while True:  # a loop over the boundary's patch sides
        part = out[at]
        ring.append(ids[part][:-1])
        at = part[1]
        if at == start:
            break
    ring = np.concatenate(ring)
    return np.roll(ring, -int(np.argmin(ring)))


def _valid(pts: NDArray[np.float64], quads: NDArray[np.int64], area: float) -> bool:
    """Every quad strictly convex (no collinear corner either) and counter-clockwise with
    no near-zero edge, and together they cover the polygon once: their areas sum to its
    area (a fold-over would count twice).

    Block by block (gathered, checked, their edge lengths and areas kept; a block with a
    quad not strictly convex ends it): the cache keeps the temporaries of a 300k-quad
    grid, and the values are those of the whole arrays at once, to the bit."""
    n = len(quads)
    ln = np.empty((n, 4))  # the edge lengths (M, 4): their mean is the whole array's
    cross = np.empty(n)  # twice each quad's area, from its diagonals
    for a, x, y in corner_blocks(pts, quads):  # a loop over blocks
        if refused(x, y, ln[a : a + BLOCK]).any():  # not strictly convex, as validate() takes it
            return False
        cross[a : a + BLOCK] = (x[2] - x[0]) * (y[3] - y[1]) - (y[2] - y[0]) * (x[3] - x[1])
    if ln.min() <= TOL.layout_edge * ln.mean():  # a near-zero edge: nodes all but coincide
        return False
    total = 0.5 * float(np.sum(cross))
    return abs(total - area) <= TOL.layout_area * area


@dataclass
class _Candidate:
    """A coarse layout to score: its index, whether its transition patches are still to be
    assigned (``relax``), whether it is a tied layout (``plain``, not a rescue), and
    ``reach``: above any worst scaled Jacobian its grid can have."""

    i: int
    lay: Layout
    relax: bool
    plain: bool
    reach: float
    checked: bool = True


class _Search:
    """The layout search's bookkeeping: the fine layouts (``unbuilt``: not made yet;
    ``pending``: over the cap, their transition patches not assigned yet), the coarse
    candidates, and what the cap refused (``too_fine``; :meth:`least` the fewest quads).

    ``make(size, only)``: the layouts of those indices at that size; ``fresh``: the fine
    layouts given are as made, without transition patches (else as :func:`layouts` gave them)."""

    def __init__(
        self,
        fine: list[Layout | None] | None,
        unbuilt: set[int],
        h: float,
        coarse: float,
        cap: float | None,
        relax_over: float,
        make: Callable[[float, list[int]], list[Layout | None]],
        fresh: bool,
    ) -> None:
        self.fine, self.unbuilt, self.h, self.coarse, self.cap = fine, unbuilt, h, coarse, cap
        self.relax_over, self.make = relax_over, make
        self.pending: list[int] = []
        self.candidates: list[_Candidate] = []
        self.too_fine = 0
        self.refused: dict[int, int] = {}  # coarse layout -> its quads, where the cap refused it
        self.later: list[tuple[int, Layout | None]] = []  # considered once the fine ones settle
        for i in range(len(fine or [])) if fresh else ():
            if i not in unbuilt:
                self._classify(i)

    def made(self, i: int) -> Layout | None:
        """Fine layout ``i``, made if not yet."""
        if i in self.unbuilt:
            self.fine[i] = self.make(self.h, [i])[i]
            self.unbuilt.discard(i)
            self._classify(i)
        return self.fine[i]

    def _classify(self, i: int) -> None:
        """Fine layout ``i`` over the cap gets its transition patches (as :func:`layouts`
        would give them) only when needed, where that makes it a rescue (over the cap
        still, or on a floor): never a tied candidate, which are chosen first."""
        lay = self.fine[i]
        if lay is not None and relaxes(lay, self.relax_over):
            if RESCUE_ONLY and any(_floor(lay, relaxed=True)):
                self.pending.append(i)
            else:
                relax_layout(lay, self.h)

    def fine_layout(self, i: int) -> Layout | None:
        """Fine layout ``i``, with its transition patches when it is over the cap."""
        lay = self.made(i)
        if i in self.pending:
            relax_layout(lay, self.h)
            self.pending.remove(i)
        return lay

    def over(self, i: int) -> bool:
        """Whether fine layout ``i`` needs more quads than the cap (or does not apply)."""
        if self.fine is None or self.cap is None:
            return False
        lay = self.fine_layout(i)
        return lay is None or layout_counts(lay)[1] > self.cap

    def consider(self, i: int, lay: Layout, partition: bool) -> None:
        """Coarse layout ``i``: a candidate, or refused by the cap (too many quads at h or even
        coarse)."""
        fine = None if self.fine is None else self.fine_layout(i)
        relax = fine is not None and bool(fine.thresholds)
        if relax and (self.over(i) or (self.cap is not None and layout_counts(lay)[1] > self.cap)):
            relax_layout(lay, self.coarse)  # judged as it will be built (its counts decide the cap)
            relax = False
        # (Else its transition patches wait until it is scored: they never add quads, so it
        # stays under the cap, and a rescue is scored only when no tied layout is valid.)
        if self.over(i) or (self.cap is not None and layout_counts(lay)[1] > self.cap):
            self.too_fine += 1
            self.refused[i] = layout_counts(lay)[1]
            return
        plain = not partition or fine is None or not any(_floor(fine))
        self.candidates.append(_Candidate(i, lay, relax, plain, _reach(lay, relax)))

    def provisional(self, i: int, lay: Layout, partition: bool) -> None:
        """Coarse layout ``i`` as a candidate before its fine layout is made: as
        :meth:`consider` takes it when that is tied and under the cap (:meth:`checked`
        says whether it is); else later."""
        if self.cap is not None and layout_counts(lay)[1] > self.cap:
            self.later.append((i, lay))
            return
        plain = not partition or not any(_floor(lay))
        self.candidates.append(_Candidate(i, lay, False, plain, _reach(lay, False), checked=False))

    def checked(self, c: _Candidate) -> bool:
        """Whether candidate ``c`` stands once its fine layout is made: not over the cap and
        tied (else it is taken as :meth:`consider` takes it, later)."""
        if c.checked:
            return True
        c.checked = True
        self.made(c.i)
        if c.i in self.pending or (self.fine[c.i] is not None and self.fine[c.i].thresholds):
            self.candidates.remove(c)
            self.later.append((c.i, c.lay))
            return False
        if self.over(c.i):
            self.candidates.remove(c)
            self.too_fine += 1
            self.refused[c.i] = layout_counts(c.lay)[1]
            return False
        return True

    def settle(self, partition: bool) -> None:
        """Every fine layout made and relaxed where pending, every candidate checked, and the
        coarse layouts left for later (made now where not yet) considered."""
        if self.unbuilt:  # the rest in one call (each call's per-polygon work once)
            lays = self.make(self.h, sorted(self.unbuilt))
            for i in sorted(self.unbuilt):
                self.fine[i] = lays[i]
                self._classify(i)
            self.unbuilt.clear()
        for c in list(self.candidates):
            self.checked(c)
        for i in list(self.pending):
            self.fine_layout(i)
        later, self.later = self.later, []
        todo = [i for i, lay in later if lay is None]
        lays = self.make(self.coarse, todo) if todo else []
        for i, lay in later:
            lay = lays[i] if lay is None else lay
            if lay is not None:
                self.consider(i, lay, partition)

    def least(self) -> int:
        """The fewest quads of a fine layout over the cap, else of the first coarse one
        refused (after :meth:`settle`)."""
        over = [
            layout_counts(lay)[1] for i, lay in enumerate(self.fine or []) if lay is not None and self.over(i)
        ]
        return min(over, default=0) or next((self.refused[i] for i in sorted(self.refused)), 0)

    def hopeful(self) -> float:
        """The fewest quads of a fine layout over the cap that a larger cap could let win: the
        bound :func:`_reach` of its corners (tied: templates do not change the angles at the
        patch corners) above its floor and ``TOL.corner_sine`` (a flat corner never is; inf: none). Without fine
        layouts, :meth:`least`."""
        if self.fine is None:
            return float(self.least())
        return min(
            (
                float(layout_counts(lay)[1])
                for i, lay in enumerate(self.fine)
                if lay is not None
                and self.over(i)
                and _reach(lay.untransitioned(), False) > max(_floor(lay)[0], TOL.corner_sine)
            ),
            default=np.inf,
        )


def _reach(lay: Layout, relax: bool) -> float:
    """Above the worst scaled Jacobian of ``refine_layout(lay)``, from the layout alone.

    In a patch with opposite counts equal, the quad at each patch corner has its corner
    there with its two edges along the first segments of the patch's two sides there
    (the sides' first nodes lie on them): the grid's worst is at most the least sine of
    those corners, up to the rounding of those nodes (allowed for, with the 1e-9 of the
    scores' rounding, by a margin). Transition patches (or ``relax``: some may come) and
    degenerate first segments give no bound (inf)."""
    if relax or lay.thresholds:
        return np.inf
    heads, tails = [], []
    for a, b, c, d in lay.patches:  # a loop over patches
        if lay.divisions(a, b) != lay.divisions(d, c) or lay.divisions(b, c) != lay.divisions(a, d):
            return np.inf  # (a transition patch's grid: templates)
        for at, one, other in ((a, b, d), (b, c, a), (c, d, b), (d, a, c)):
            heads.append(lay.polyline(at, one)[:2])
            tails.append(lay.polyline(at, other)[:2])
    u, w = np.diff(np.array(heads), axis=1)[:, 0], np.diff(np.array(tails), axis=1)[:, 0]
    lu, lw = np.hypot(u[:, 0], u[:, 1]), np.hypot(w[:, 0], w[:, 1])
    shortest = float(np.minimum(lu, lw).min())
    if not shortest > 0.0:
        return np.inf
    sine = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]) / (lu * lw)
    reach = float(np.abs(np.array(lay.corners)).max())
    return float(sine.min()) + 1e-8 + 1e3 * np.finfo(np.float64).eps * reach / shortest


def _best_first(
    candidates: list[_Candidate], evaluate: Callable[[_Candidate], tuple[float, float, int] | None]
) -> Iterator[tuple[tuple[float, float, int], int]]:
    """The valid candidates' ``(score, index)`` in the order of their scores sorted highest
    first (equal scores: the lower index first), scoring a candidate (``evaluate``: its
    score, None when its grid is invalid) only once its :attr:`_Candidate.reach` could
    place it before the best scored so far: the losers' grids are never built."""
    pending = sorted(candidates, key=lambda c: (-c.reach, c.i))
    done: list[tuple[tuple[float, float, int], int]] = []
    while pending or done:
        top = max(done, key=lambda c: (c[0], -c[1])) if done else None
        if pending and (top is None or pending[0].reach >= top[0][0]):
            c = pending.pop(0)
            score = evaluate(c)
            if score is not None:
                done.append((score, c.i))
            continue
        done.remove(top)
        yield top


def mapped_mesh(
    v: NDArray[np.float64],
    points: list[NDArray[np.float64]],
    h: float,
    n: int | None = None,
    choice: dict[str, int] | None = None,
    budget: Callable[[int, int], None] | None = None,
    max_quads: float | None = None,
) -> (
    tuple[NDArray[np.float64], NDArray[np.int64], str, tuple[NDArray[np.float64], ...], NDArray[np.int64]]
    | None
):
    """The best valid layout's points and quads (worst scaled Jacobian first, then the
    mean, then the fewest quads), its name, its patches' corners and its boundary nodes
    (:func:`boundary_nodes`), or None when no layout gives strictly convex quads.

    Sides get ``ceil(length / h)`` divisions (tied where patches demand), or all ``n``.
    ``choice`` remembers the chosen layout between calls for the same polygon (the size
    loop of :func:`cadquad.mesh` calls again with a smaller ``h``); the layouts in the bit
    mask ``choice["excluded"]`` are never chosen (the size loop's: tightened, over the cap).
    ``budget(nodes, quads)`` is called with the chosen layout's counts before its grids are
    built (it raises to refuse them: too many for memory, or for the caller). Layouts needing more than
    ``max_quads`` quads are not built; :class:`LayoutTooFine` says when none is left."""
    # Choose the layout on a coarse version (about 600 quads, or n <= 8), then refine only
    # that one: its quality barely depends on the resolution, its cost does.
    area = 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1])))
    coarse = max(h, float(np.sqrt(area / 600.0)))

    # Sized, the layouts over the cap get transition patches (all that save quads, without
    # the rescue-only rule); the coarse ones only where their fine one has them.
    relax_over = (np.inf if max_quads is None else max_quads) if RESCUE_ONLY else 0.0

    def build(
        size: float, divisions: int | None, relax: float | None = None, only: list[int] | None = None
    ) -> list[Layout | None]:
        lays: list[Layout | None] = list(
            layouts(v, points, size, sized=divisions is None, only=only, relax_over=relax)
        )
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

    def make(size: float, only: list[int]) -> list[Layout | None]:
        return build(size, None if n is None else min(n, 8), only=only)

    # The first call: the fine layouts made only when a coarse one could win (its bound
    # above the best scored), or to rescue; all at once where a relaxed one can be a tied
    # candidate (module constants for comparisons) or a layout is remembered.
    unbuilt: set[int] = set()
    fresh = n is None and fine is None
    if fresh:
        lazy = RESCUE_ONLY and TRANSITION_MIN_SJ > 0 and any(VERTEX_BLOCK_MIN_SJ)
        fine = build(h, None, only=[] if lazy else None)
        unbuilt = set(range(len(fine))) if lazy else set()
    search = _Search(fine, unbuilt, h, coarse, max_quads, relax_over, make, fresh)
    scored: list[tuple[tuple[float, float, int], int]] = []
    if choice is not None and "layout" in choice and not search.over(choice["layout"]):
        # Chosen tied, it cannot come back with templates.
        if not (RESCUE_ONLY and fine is not None) or bool(
            search.fine_layout(choice["layout"]).thresholds
        ) <= bool(choice.get("transitions")):
            scored.append(((0.0, 0.0, 0), choice["layout"]))  # chosen before, still under the cap
    remembered = bool(scored)
    partition = RESCUE_ONLY and fine is not None and not remembered
    excluded = 0 if choice is None else choice.get("excluded", 0)  # a bit mask of layouts
    if not scored:
        if unbuilt:
            for i, lay in enumerate(build(coarse, None)):
                if lay is not None and not excluded >> i & 1:
                    search.provisional(i, lay, partition)
        else:  # the coarse layouts of pending fine ones (never tied candidates) when needed
            pending = search.pending
            only = None if fine is None else [i for i in range(len(fine)) if i not in pending]
            for i, lay in enumerate(build(coarse, None if n is None else min(n, 8), only=only)):
                if excluded >> i & 1:
                    continue
                if i in pending:
                    search.later.append((i, None))
                elif lay is not None:
                    search.consider(i, lay, partition)

    def evaluate(c: _Candidate) -> tuple[float, float, int] | None:
        if not search.checked(c):
            return None  # over the cap, or a rescue: not a tied candidate after all
        if c.relax:
            relax_layout(c.lay, coarse)  # judged as it will be built
        pts, quads = refine_layout(c.lay)
        if not _valid(pts, quads, area):
            return None
        sj = scaled_jacobian(pts[quads])
        # Best worst element, then best mean, then fewest quads (ties within 1e-9).
        return (round(float(sj.min()), 9), round(float(sj.mean()), 9), -len(quads))

    # The candidates best first, as sorting every one's score would give (ties: the lower
    # index first), each scored only when its bound could put it next.
    order = iter(scored) if remembered else _best_first([c for c in search.candidates if c.plain], evaluate)
    first = next(order, None)
    if first is None and partition:
        # Transition patches and the block at vertices only rescue: candidates with them count
        # when no tied layout is one (a polygon meshed mapped before keeps its mesh), and only
        # on their floor (TRANSITION_MIN_SJ, VERTEX_BLOCK_MIN_SJ) coarse: else the pieces do better.
        search.settle(partition)
        valid = [(s, c.i) for c in search.candidates if not c.plain and (s := evaluate(c)) is not None]
        rescue = [(s, i) for s, i in valid if _meets(fine[i], s[0], s[1])]
        search.too_fine += len(valid) - len(rescue)
        order = iter(sorted(rescue, key=lambda c: c[0], reverse=True))
        first = next(order, None)
    if first is None:
        search.settle(partition)
        if search.too_fine:
            raise LayoutTooFine(search.least(), search.hopeful())  # every layout needs more than max_quads
        return None
    lays = fine if fine is not None else build(h, n)
    # The best first; one that turns invalid refined (rare: a fold the coarse grid missed)
    # gives way to the next.
    for _score, i in itertools.chain([first], order):
        chosen = lays[i]
        if chosen is None:
            continue
        if budget is not None:
            budget(*layout_counts(chosen))
        pts, quads = refine_layout(chosen)
        # Rescues are held to their floor refined too: a thin row can flatten a template
        # quad to a collinear corner that the coarse grid did not show.
        if _valid(pts, quads, area) and (
            not any(_floor(chosen))
            or _meets(chosen, *(f(scaled_jacobian(pts[quads])) for f in (np.min, np.mean)))
        ):
            break
    else:  # every candidate under the cap folds refined: the cap's fallback, if it refused any
        if choice is not None and choice.pop("layout", None) is not None:  # remembered: choose afresh
            return mapped_mesh(v, points, h, n, choice, budget, max_quads)
        search.settle(partition)
        if search.too_fine:
            raise LayoutTooFine(search.least(), search.hopeful())
        return None
    if choice is not None:
        choice["layout"] = i
        choice["transitions"] = int(bool(chosen.thresholds))
    patches = tuple(np.array([chosen.corners[i] for i in patch]) for patch in chosen.patches)
    return pts, quads, chosen.name, patches, boundary_nodes(chosen)
