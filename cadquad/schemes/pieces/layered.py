"""One face with boundary-aligned layers: rows along its loops, the pieces inside.

:func:`mesh_layered` makes the rows of :func:`~cadquad.schemes.pieces.layers.grow_rows`
from the loops' nodes as the pieces mesher divides them (coarse nodes and midpoints
alternating), then meshes the region inside the innermost rings by
:func:`~cadquad.schemes.pieces.loops.mesh_loops` with those rings as its loops: every
second ring node a coarse node, the ones between the midpoints that the paper's split
puts on every boundary piece side (so the pieces conform to the rows exactly). The rows
and the pieces' band are then smoothed together and their worst quads raised; the
face's own boundary nodes stay where the caller put them, numbered first as
:class:`~cadquad.schemes.pieces.values.FaceMesh` says.

Where a row that ends part-way leaves a quad at its step worse than
:attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_min_sj` (the pieces can give the
old node after the step's one quad: its corner there the old ring's, 180 degrees on a
straight facet), the rows are made again with that end moved to another node; where it
leaves one in a gap (an old corner there a midpoint of the pieces), with that loop's row
not part-way. A result made again is kept only where its worst quad is better.

Where the worst quad is still below
:attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_regrade_below`, the region inside
is meshed again with its lattice graded down to the rings' own segments
(:attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_min_refined`, at each grading of
:attr:`~cadquad.schemes.pieces.params.PiecesParams.layer_regradings` in turn while the worst
stays below), each kept where its worst is higher: a ring much finer than the size otherwise met lattice nodes joined to
several of its segments (docs/graded.md).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.domains.sizing import EDGE_SLACK, Field
from cadquad.errors import DomainError
from cadquad.kernels import smoothing
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.schemes.pieces.improve import improve_faces
from cadquad.schemes.pieces.layers import coarse_first, grow_rows
from cadquad.schemes.pieces.loops import band_edge_caps, mesh_loops
from cadquad.schemes.pieces.params import DEFAULT, PiecesParams
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["mesh_layered"]

#: Times the rows are made again with a part-way row's bad ends moved (each time the
#: ends that left a bad quad are avoided, with those of the times before).
_END_RETRIES = 3


def _interleave(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    out = np.empty((2 * len(a), *a.shape[1:]), dtype=a.dtype)
    out[0::2], out[1::2] = a, b
    return out


def mesh_layered(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    rows: int,
    *,
    smooth: bool | str = True,
    merge: bool = True,
    params: PiecesParams = DEFAULT,
    closure: bool = True,
) -> tuple[FaceMesh | None, list[str]]:
    """The face bounded by ``loops`` (as :func:`~cadquad.schemes.pieces.loops.mesh_loops`
    takes them, loops that do not touch) with up to ``rows`` rows of quads along each loop;
    and a note for each loop that got fewer rows. ``None`` (and the notes) when no loop
    got a row: the caller meshes the face without. ``closure``: rows may end part-way
    along a loop (:func:`~cadquad.schemes.pieces.layers.grow_rows`).

    Raises what :func:`~cadquad.schemes.pieces.loops.mesh_loops` raises for the region
    inside the rows (:class:`~cadquad.schemes.pieces.values.MissingSegments`: the caller
    meshes the face without rows).
    """

    def attempt(avoid: dict[tuple[int, int], frozenset[int]], how: PiecesParams = params) -> Any:
        try:
            made = _layered(loops, size, rows, smooth, merge, how, closure, avoid)
        except DomainError:  # (the region inside those rows cannot be meshed)
            return None
        return made if made[0] is not None else None

    avoid: dict[tuple[int, int], frozenset[int]] = {}
    said: list[str] = []
    out, notes, steps = _layered(loops, size, rows, smooth, merge, params, closure, avoid)
    for _try in range(_END_RETRIES):  # a loop over the ends a part-way row may take
        if out is None:
            break
        sj = scaled_jacobian(out.points[out.quads])
        bad = np.zeros(len(out.points), dtype=bool)
        bad[out.quads[sj < params.layer_min_sj].ravel()] = True
        # A bad quad at a step's old node: that end moved; at an old node in a gap (its
        # parity flipped there, a corner of the old ring a midpoint of the pieces): that
        # row not part-way at all.
        worse = {
            key: (frozenset(old[bad[at]].tolist()), n)
            for key, old, at, n, gap in steps
            if bad[at].any() or bad[gap].any()
        }
        if not worse:
            break
        full = {key: frozenset(range(n)) for key, (_, n) in worse.items()}
        moved = avoid | {
            key: avoid.get(key, frozenset()) | ends if ends else full[key] for key, (ends, _) in worse.items()
        }
        whole = avoid | full
        # (Kept only where its worst quad is better: never worse than the rows as first made.)
        for trial in (moved, whole):  # a loop over two ways of avoiding them
            again = attempt(trial)
            if again is not None and scaled_jacobian(again[0].points[again[0].quads]).min() > sj.min():
                break
            again = None
        if again is None:
            break
        avoid = trial
        out, notes, steps = again
        for r, k in worse:  # a loop over the rows whose ends left a bad quad
            name = "the outer loop" if r == 0 else f"hole {r - 1}"
            how = "is not made part-way" if len(trial[r, k]) == worse[r, k][1] else "ends elsewhere"
            said.append(
                f"{name}: row {k + 1} of its rows {how} (a quad at an end or in a gap under SJ {params.layer_min_sj:g})"
            )
    if out is not None:
        # A worst quad below layer_regrade_below: the region inside meshed again, its
        # lattice graded down to the rings' own segments; kept only where its worst is higher.
        worst = float(scaled_jacobian(out.points[out.quads]).min())
        for grading in params.layer_regradings:  # a loop over the tries, steeper first
            if worst >= params.layer_regrade_below:
                break
            again = attempt(avoid, replace(params, min_refined=params.layer_min_refined, grading=grading))
            if again is not None and float(scaled_jacobian(again[0].points[again[0].quads]).min()) > worst:
                out, notes = again[0], again[1]
                worst = float(scaled_jacobian(out.points[out.quads]).min())
    return out, [*notes, *dict.fromkeys(said)]


def _layered(
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    rows: int,
    smooth: bool | str,
    merge: bool,
    params: PiecesParams,
    closure: bool,
    avoid: dict[tuple[int, int], frozenset[int]],
) -> tuple[FaceMesh | None, list[str], list[Any]]:
    """:func:`mesh_layered` once, its part-way rows not ending at the old nodes ``avoid``
    (as :func:`~cadquad.schemes.pieces.layers.grow_rows` takes it); also each part-way
    row's (loop, row number), its ends' old ring nodes, their nodes in the mesh, the old
    ring's node count and the mesh nodes of the old ring its next ring keeps (the gaps)."""
    graded = isinstance(size, Field)

    def sizes(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return size(p) if graded else np.full(len(p), float(size))  # type: ignore[operator]

    counts = [len(c) for c, _ in loops]
    nb = sum(counts)
    first = np.cumsum([0] + counts[:-1])
    rings = [_interleave(c, m) for c, m in loops]
    ring_ids = [
        _interleave(s + np.arange(k), nb + s + np.arange(k)) for s, k in zip(first, counts, strict=True)
    ]
    made, notes = grow_rows(rings, rows, sizes, params, 1.0, EDGE_SLACK if graded else 1.0, closure, avoid)
    if not any(made):
        return None, notes, []
    points = [np.concatenate([c for c, _ in loops]), np.concatenate([m for _, m in loops])]
    quads = []
    next_id = 2 * nb
    inner_ids, inner_loops, steps = [], [], []
    for r, (ids, ring, row_list) in enumerate(zip(ring_ids, rings, made, strict=True)):  # a loop over loops
        xy = ring
        for k, row in enumerate(row_list):  # a loop over its rows
            if row.share < 1.0:
                gap = ids[row.ring[row.ring < len(ids)]]
                steps.append(((r, k), row.ends.ravel(), ids[row.ends.ravel()], len(ids), gap))
            both = np.concatenate([ids, next_id + np.arange(len(row.points))])
            points.append(row.points)
            quads.append(both[row.quads])
            # (A row that ends part-way: its ring runs back along the old one there.)
            ids, xy = both[row.ring], np.vstack([xy, row.points])[row.ring]
            next_id += len(row.points)
        # (A row that ends part-way starts its ring at a coarse node, see ``_partial``.)
        s = coarse_first(xy) if not row_list or row_list[-1].share == 1.0 else 0
        ids, xy = np.roll(ids, -s), np.roll(xy, -s, axis=0)
        inner_ids.append(ids)
        inner_loops.append((xy[0::2], xy[1::2]))
    # The pieces inside take coarse segments up to twice the size (each split in two).
    chords = np.concatenate([np.roll(c, -1, axis=0) - c for c, _ in inner_loops])
    centres = np.concatenate([c + 0.5 * (np.roll(c, -1, axis=0) - c) for c, _ in inner_loops])
    over = float((np.hypot(*chords.T) / (2.0 * sizes(centres))).max())
    if over > 1.0 + TOL.size:
        return (
            None,
            [*notes, f"no rows: a segment of the region inside is {over:.2f} times twice the size"],
            [],
        )
    inside = shapely.Polygon(inner_loops[0][0], [c for c, _ in inner_loops[1:]])
    if not inside.is_valid:
        return (
            None,
            [*notes, f"the region inside the rows is not valid ({shapely.is_valid_reason(inside)})"],
            [],
        )
    fm = mesh_loops(inner_loops, size, smooth=smooth, merge=merge, improve=False, params=params)
    coarse_ids = np.concatenate([ids[0::2] for ids in inner_ids])
    mid_ids = np.concatenate([ids[1::2] for ids in inner_ids])
    n_in = len(fm.points) - fm.n_boundary
    remap = np.concatenate([coarse_ids, mid_ids, next_id + np.arange(n_in)])
    points.append(fm.points[fm.n_boundary :])
    all_points = np.concatenate(points)
    layer_quads = np.concatenate(quads)
    all_quads = np.concatenate([layer_quads, remap[fm.quads]])
    band = np.concatenate([np.arange(len(layer_quads)), len(layer_quads) + fm.band])
    out = FaceMesh(all_points, all_quads, 2 * nb, fm.pieces, band)
    if smooth:
        # The rows and the pieces' band together: the interface between them moves too.
        nodes, local = np.unique(all_quads[band], return_inverse=True)
        method = smooth if isinstance(smooth, str) else smoothing.DEFAULT_SMOOTHING
        cap = band_edge_caps(out, size, params) if graded else float(size)  # type: ignore[arg-type]
        moved, _report = smoothing.smooth(
            all_points[nodes], local.reshape(-1, 4), method=method, max_edge=cap, shorten=params.shorten_moves
        )
        all_points = all_points.copy()
        all_points[nodes] = moved
        out = replace(out, points=all_points)
    caps = band_edge_caps(out, size, params) if graded else float(size)  # type: ignore[arg-type]
    out = replace(out, points=improve_faces([out], caps)[0])
    return out, notes, steps
