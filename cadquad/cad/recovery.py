"""The boundary recovery of CAD faces, in rounds: the edges whose segments a face's
triangulation misses (or whose pieces leave an edge over the size) are divided twice as
finely and the faces that missed them meshed again, up to :data:`RECOVERY_ATTEMPTS` times;
a face still missing segments then is given up. The other faces holding such an edge are
meshed once, on the counts the rounds end with. What only given-up faces asked for is
undone: their edges' counts go back and the faces kept are meshed on them again, or keep
their meshes where that fails (fuzz case 2709140541: an extruded 200-gon 798 across, whose
two caps were given up after 7 doublings, left its 200 side faces 128 times finer along
the caps: 2.55 million quads 140 times longer than wide, 29,664 now).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from cadquad._base import progress as _progress
from cadquad.errors import CadquadError

__all__ = ["RECOVERY_ATTEMPTS", "Overlong", "mesh_faces", "reason"]

#: How many times the edges whose segments the triangulation misses are divided finer
#: (each time twice as fine) before their face is given up.
RECOVERY_ATTEMPTS = 7


class Overlong(Exception):
    """A face's pieces left an edge over the size (interior nodes that would have hidden
    a boundary segment were dropped near a corner): the CAD edges near it, to be divided
    finer as for a missed segment, and the longest edge."""

    def __init__(self, edges: set[int], longest: float):
        super().__init__(f"an edge of {longest:.6g}")
        self.edges, self.longest = edges, longest


def reason(i: int, exc: Exception) -> str:
    """Why face ``i`` could not be meshed, named once."""
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return msg if msg.startswith(f"face_{i}:") else f"face_{i}: {msg}"


def mesh_faces(
    todo: Sequence[int],
    counts: dict[int, int],
    plan: Any,
    holders: dict[int, list[int]],
    why: dict[int, str],
    size: Any,
    mesh_one: Callable[[int, Any, Any], Any],
    discretize: Callable[[dict[int, int], Any], Any],
    reassign: Callable[[dict[int, int], set[int], Sequence[int] | None], tuple[Any, set[int]]],
) -> tuple[dict[int, Any], Any, Any]:
    """Mesh the faces ``todo``, recovering their boundaries in rounds.

    ``mesh_one(i, disc, plan)`` meshes face ``i``; ``discretize(counts, plan)`` divides
    the edges; ``reassign(counts, changed, faces)`` matches the mappable faces' sides
    again after counts changed (in place; the plan and the edges changed), on ``faces``
    (None: all). ``counts`` is updated in place and ``why`` gets the faces given up.
    Returns the faces' meshes, the discretization and the plan they were made on.
    """
    from cadquad.schemes.pieces.values import CrossingSegments, MissingSegments

    base = dict(counts)
    asked: dict[int, set[int]] = {}  # the faces each edge was divided finer for
    meshes: dict[int, Any] = {}
    edges_of: dict[int, set[int]] = {}  # each face's edges
    for j, faces in holders.items():
        for i in faces:
            edges_of.setdefault(i, set()).add(j)
    made_on: dict[int, dict[int, int]] = {}  # the counts of its edges each face's mesh was made on

    def stale(i: int, on: dict[int, int]) -> bool:
        return made_on.get(i) != {j: on[j] for j in edges_of.get(i, ())}

    def run(faces: Sequence[int], disc: Any, plan: Any, on: dict[int, int]) -> tuple[dict, dict, dict]:
        """Mesh ``faces`` on ``disc``: the edges of those that missed segments, the longest
        edge of those overlong, the words of those whose chords cross."""
        missed: dict[int, set[int]] = {}
        overlong: dict[int, float] = {}
        crossed: dict[int, str] = {}
        for done, i in enumerate(faces):
            _progress.report("meshing faces", done, len(faces))
            meshes.pop(i, None)
            try:
                meshes[i] = mesh_one(i, disc, plan)
                made_on[i] = {j: on[j] for j in edges_of.get(i, ())}
            except MissingSegments as exc:
                missed[i] = exc.edges  # type: ignore[attr-defined]
                if isinstance(exc, CrossingSegments):  # chords crossing: said so if it stays
                    crossed[i] = str(exc)
            except Overlong as exc:  # recovered as a missed segment: its edges divided finer
                missed[i], overlong[i] = exc.edges, exc.longest
            except CadquadError as exc:  # this face cannot be meshed: the others still are
                why[i] = reason(i, exc)
        return missed, overlong, crossed

    # Only the faces that missed segments are meshed again each round; the others holding
    # an edge divided finer wait for the counts those recover on (or are given up with),
    # and are meshed once on them: an extruded 200-gon whose caps were given up had its
    # 200 sides meshed in each of 7 rounds, 953 meshings (fuzz case 2807103450).
    waiting: set[int] = set()
    missed: dict[int, set[int]] = {}
    doublings = 0
    while True:  # a loop over rounds
        disc = discretize(counts, plan)
        missed, overlong, crossed = run(todo, disc, plan, counts)
        if not missed:
            todo = sorted(waiting - why.keys())
            waiting = set()
            if todo:  # the faces that waited, on the counts the others recovered on
                continue
            break
        if doublings == RECOVERY_ATTEMPTS:
            times = 2**RECOVERY_ATTEMPTS
            for i, edges in missed.items():
                why[i] = (
                    f"face_{i}: its pieces keep an edge of {overlong[i]:.6g}, over size={size:.6g}, "
                    f"after dividing edges {sorted(edges)} {times} times finer"
                    if i in overlong
                    else f"face_{i}: {crossed[i]} after dividing edges {sorted(edges)} {times} times finer"
                    if i in crossed
                    else f"face_{i}: the triangulation did not recover its boundary along edges "
                    f"{sorted(edges)} after dividing them {times} times finer"
                )
            break
        # Other boundary nodes hide these edges' segments from the triangulation: divide
        # them finer and mesh again the faces that missed them.
        for i, edges in missed.items():
            for j in edges:
                asked.setdefault(j, set()).add(i)
        finer = set().union(*missed.values())
        for j in finer:
            counts[j] *= 2
        if plan:  # the mappable faces' sides matched again, on the doubled counts
            plan, finer = reassign(counts, finer, None)
        doublings += 1
        held = {i for j in finer for i in holders[j] if i not in why}
        todo = sorted(held & missed.keys())
        waiting |= held - missed.keys()
    kept = sorted(i for i in meshes if i not in why)
    back = {j for j, by in asked.items() if by <= why.keys() and counts[j] != base[j]}
    if missed and back:
        # Edges divided finer only for faces now given up: back to their counts for the rest.
        trial = {**counts, **{j: base[j] for j in back}}
        trial_plan, _changed = reassign(trial, back, kept) if plan else (plan, back)
        trial_disc = discretize(trial, trial_plan)
        before = dict(meshes), dict(made_on)
        try:
            for i in [i for i in kept if stale(i, trial)]:  # a loop over faces
                meshes[i] = mesh_one(i, trial_disc, trial_plan)
                made_on[i] = {j: trial[j] for j in edges_of.get(i, ())}
        except (MissingSegments, Overlong, CadquadError):
            meshes.clear()
            meshes.update(before[0])
            made_on.clear()
            made_on.update(before[1])
        else:
            counts.update(trial)
            return meshes, trial_disc, trial_plan
    # The faces kept that waited while others were given up: on the final counts.
    late, _, _ = run([i for i in kept if stale(i, counts)], disc, plan, counts)
    for i, edges in late.items():
        why[i] = f"face_{i}: the triangulation did not recover its boundary along edges {sorted(edges)}"
    return meshes, disc, plan
