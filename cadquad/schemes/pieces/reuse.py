"""One mesh per distinct face: faces given the same boundary share the work.

A part often repeats a face exactly: the 16 leads of a QFN package, the pockets of a
block, a heat sink's fins, each face's loops the same coordinates in its own frame, bit
for bit. The face meshers are pure functions of their input (the pieces' rounds are
seeded), so :func:`once` meshes such a face once and hands each repeat its own copy of
the result: the same mesh, bit for bit, at the cost of a copy. At 5k quads, qfn16's 52
pieces faces are 26 distinct ones and its 98 grid candidates 20; the heat sink's 138
grid candidates 71.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL
from cadquad.domains.sizing import Field
from cadquad.kernels.rows import column_max, column_min
from cadquad.schemes.pieces.loops import mesh_loops
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["once", "mesh_loops_once", "Turned"]


def once(memo: dict[Any, Any] | None, fn: Callable[..., Any], *args: Any, **options: Any) -> Any:
    """``fn(*args, **options)``, run once per distinct input within ``memo`` (a dict the
    caller keeps for one meshing call; ``None``: run every time).

    The key is ``fn`` and the exact bytes, dtypes and shapes of the array arguments (in
    tuples and lists too) and the other arguments' values, so a hit is an input ``fn`` has
    seen bit for bit. ``fn`` must be a pure function returning a :class:`FaceMesh`, a
    tuple holding one, or values that are not changed in place (``None``, strings); a hit
    gets a copy of the result (every array its own), so no face's mesh is another's. A
    call that raises stores nothing.
    """
    if memo is None:
        return fn(*args, **options)
    key = (fn.__module__, fn.__qualname__, _key(args), _key(tuple(sorted(options.items()))))
    if key not in memo:
        out = fn(*args, **options)
        memo[key] = _copy(out)  # kept apart from the caller's, which it may change
        return out
    return _copy(memo[key])


def mesh_loops_once(
    memo: dict[Any, Any] | None,
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    size: float | Field,
    **options: Any,
) -> FaceMesh:
    """:func:`~cadquad.schemes.pieces.loops.mesh_loops` ``(loops, size, **options)`` by
    :func:`once`; a graded size (a :class:`Field`, made per face) is meshed every time.

    A face whose loops are another's turned by a multiple of 90 degrees and moved (in
    the unit box :func:`~cadquad.schemes.pieces.loops.mesh_loops` works in; each loop
    started at any of its nodes, the holes in any order) gets that face's mesh turned
    and moved onto its own boundary (:func:`_congruent`): the 16 leads of a package on
    its four sides, a block's pockets facing four ways. Its boundary nodes are its own,
    exactly; the others are the first face's, turned (exact) and scaled back. Its
    :attr:`~cadquad.schemes.pieces.values.FaceMesh.turned` says how, so that its worst
    quads end as the best of their searches
    (:func:`~cadquad.schemes.pieces.improve.improve_faces`), not each its own, which may end lower."""
    if isinstance(size, Field):
        return mesh_loops(loops, size, **options)
    if memo is None or options.get("shared"):  # touching loops: their nodes' numbering is its own
        return once(memo, mesh_loops, loops, size, **options)
    key = (
        mesh_loops.__module__,
        mesh_loops.__qualname__,
        _key((loops, size)),
        _key(tuple(sorted(options.items()))),
    )
    if key in memo:  # the same bits: once's own entry
        return _copy(memo[key])
    form = _Form.of(loops)
    similar = ("congruent", form.key, size, key[3])
    if similar in memo:
        first, fm, source = memo[similar]
        moved = _congruent(fm, source, first, form, loops)
        if moved is not None:
            memo[key] = _copy(moved)
            return moved
    out = once(memo, mesh_loops, loops, size, **options)
    # once's own copy (never handed out) to turn, and the face's own mesh: the one whose
    # raised worst quads the turned faces take (cadquad.schemes.pieces.improve).
    memo.setdefault(similar, (form, memo[key], out))
    return out


#: The grid (in the unit box) the loops are rounded to for :class:`_Form`'s key: it only
#: finds candidates; :func:`_congruent` then checks the match to ``TOL.length``.
_BIN = 1e-7


@dataclass(frozen=True)
class _Form:
    """A face's loops up to quarter turns, moves, each loop's first node and the holes'
    order: ``key`` is equal for faces that are one another's so (on the :data:`_BIN` grid)."""

    key: Any
    shift: NDArray[np.float64]  # the unit box, as mesh_loops takes it: centre ...
    unit: float  # ... and largest extent
    turn: int  # quarter turns (counter-clockwise) taking the unit loops to the key's
    starts: tuple[int, ...]  # each loop's node the key starts it at
    order: tuple[int, ...]  # the loops in the key's order: the outer one, then the holes
    counts: tuple[int, ...]  # each loop's coarse nodes

    @classmethod
    def of(cls, loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> _Form:
        allc = np.concatenate([c for c, _ in loops])
        lo, hi = column_min(allc), column_max(allc)
        shift, unit = 0.5 * (lo + hi), float(np.max(hi - lo)) or 1.0
        # Each loop on the grid, in all four turns at once: (4, n, 2), then started at its
        # lowest node (x, then y) in each turn; rounding is symmetric, so a turn of the
        # rounded nodes is the rounding of the turned ones.
        parts, starts = [], []
        for c, _ in loops:  # a loop over the face's loops
            x, y = np.round((c - shift) / (unit * _BIN)).astype(np.int64).T
            q = np.stack([np.stack(xy, axis=1) for xy in ((x, y), (-y, x), (-x, -y), (y, -x))])
            s = (q[:, :, 0] * (1 << 32) + q[:, :, 1]).argmin(axis=1)  # the unit box is 1e7 wide
            rolled = q[np.arange(4)[:, None], (np.arange(len(c)) + s[:, None]) % len(c)]
            parts.append([r.tobytes() for r in rolled])
            starts.append(s)
        best: tuple[Any, ...] = ()
        for turn in range(4):  # a loop over the quarter turns
            order = (0, *sorted(range(1, len(parts)), key=lambda r: parts[r][turn]))
            key = tuple(parts[r][turn] for r in order)
            if not best or key < best[0]:
                best = (key, turn, tuple(int(s[turn]) for s in starts), order)
        key, turn, first, order = best
        return cls(key, shift, unit, turn, first, order, tuple(len(c) for c, _ in loops))


def _turned(uv: NDArray[np.float64], turn: int) -> NDArray[np.float64]:
    """``uv`` (n, 2) turned ``turn`` quarter turns counter-clockwise about the origin:
    negations and swaps, exact."""
    x, y = uv[:, 0], uv[:, 1]
    return np.column_stack([(x, -y, -x, y)[turn % 4], (y, x, -y, -x)[turn % 4]])


@dataclass(frozen=True)
class Turned:
    """How a face's mesh is another's (``source``, the mesh that face was given) turned by
    quarter turns and moved: :meth:`points` turns any points of ``source``'s onto it."""

    source: FaceMesh
    to: NDArray[np.int64]  # source's node -> this face's
    given: NDArray[np.float64]  # this face's boundary nodes, exactly
    turn: int  # quarter turns, counter-clockwise, in the unit boxes
    shift: tuple[NDArray[np.float64], NDArray[np.float64]]  # the unit boxes' centres: source's, this face's
    unit: tuple[float, float]  # and their extents

    def points(self, source_points: NDArray[np.float64]) -> NDArray[np.float64]:
        """``source_points`` (source's nodes, say after its worst quads were raised) turned
        and moved onto this face, its boundary nodes exactly as given."""
        out = np.empty_like(source_points)
        unit = _turned((source_points - self.shift[0]) / self.unit[0], self.turn)
        out[self.to] = self.shift[1] + self.unit[1] * unit
        out[: len(self.given)] = self.given
        return out

    def back(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """This face's ``points`` turned back onto ``source`` (:meth:`points` undone), its
        boundary nodes exactly as ``source`` has them."""
        unit = _turned((points[self.to] - self.shift[1]) / self.unit[1], -self.turn)
        out = self.shift[0] + self.unit[0] * unit
        nb = len(self.given)
        out[:nb] = self.source.points[:nb]
        return out


def _congruent(
    fm: FaceMesh,
    source: FaceMesh,
    first: _Form,
    form: _Form,
    loops: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
) -> FaceMesh | None:
    """``fm`` (the mesh of the loops ``first`` describes; ``source``: the same mesh as that
    face was given it) turned and moved onto ``loops``
    (described by ``form``, the same key), its boundary nodes renumbered to theirs and put
    exactly where ``loops`` has them; ``None`` when a boundary node of ``loops``, coarse or
    midpoint, is more than ``TOL.length`` (in the unit box) from ``fm``'s turned onto it."""
    nb = sum(form.counts)
    if fm.n_boundary != 2 * nb or fm.coarse_node is not None:
        return None
    starts = np.cumsum((0, *first.counts))
    perm = []  # the coarse node of fm each coarse node of loops is
    for r, (m, s) in enumerate(zip(form.counts, form.starts, strict=True)):  # a loop over loops
        p = first.order[form.order.index(r)]
        perm.append(starts[p] + (np.arange(m) - s + first.starts[p]) % m)
    perm = np.concatenate(perm)
    turn = (first.turn - form.turn) % 4
    coarse = np.concatenate([c for c, _ in loops])
    mids = np.concatenate([m for _, m in loops])
    given = np.concatenate([coarse, mids])
    theirs = _turned((fm.points[np.concatenate([perm, nb + perm])] - first.shift) / first.unit, turn)
    if float(np.abs(theirs - (given - form.shift) / form.unit).max()) > TOL.length:
        return None
    to = np.arange(len(fm.points))  # fm's node -> this face's
    to[perm], to[nb + perm] = np.arange(nb), nb + np.arange(nb)
    how = Turned(source, to, given, turn, (first.shift, form.shift), (first.unit, form.unit))
    p = fm.pieces  # in the unit box: turned only, the coarse nodes renumbered
    pto = np.arange(len(p.points))
    pto[perm] = np.arange(nb)
    pp = np.empty_like(p.points)
    pp[pto] = _turned(p.points, turn)
    pieces = replace(p, points=pp, triangles=pto[p.triangles], quads=pto[p.quads], pentagons=pto[p.pentagons])
    return replace(
        fm, points=how.points(fm.points), quads=to[fm.quads], pieces=pieces, band=fm.band.copy(), turned=how
    )


def _key(value: Any) -> Any:
    """A hashable stand-in for an argument that is equal only for the same bits."""
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, tuple | list):
        return (type(value).__name__, *(_key(v) for v in value))  # a loop over a few arguments
    hash(value)  # anything else must be a plain value (a TypeError otherwise)
    return (type(value).__name__, value)


def _copy(value: Any) -> Any:
    """``value`` with every array of a :class:`FaceMesh` in it copied (the pieces' too)."""
    if isinstance(value, tuple):
        return tuple(_copy(v) for v in value)
    if not isinstance(value, FaceMesh):
        return value
    p = value.pieces
    pieces = replace(
        p,
        points=p.points.copy(),
        triangles=p.triangles.copy(),
        quads=p.quads.copy(),
        pentagons=p.pentagons.copy(),
    )
    return replace(
        value,
        points=value.points.copy(),
        quads=value.quads.copy(),
        pieces=pieces,
        band=value.band.copy(),
        coarse_node=None if value.coarse_node is None else value.coarse_node.copy(),
    )
