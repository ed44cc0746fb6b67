"""Session 30's sweep (``benchmarks/fuzz.py``, seeds 3001-3012) and session 29's leftovers: what was found, each tested."""

import collections
import warnings

import numpy as np
import pytest

import cadquad
from cadquad.cad import recovery
from cadquad.schemes.pieces.values import MissingSegments

# The boundary recovery of CAD faces meshed again, each round, every face holding an edge
# divided finer: an extruded random 200-gon (fuzz case 2807103450) whose two caps missed
# segments in each of the 7 rounds (and were given up) had its 200 side faces meshed in
# every round and once more on the counts put back: 953 meshings, 41 s of CPU. Now only
# the faces that missed are meshed again each round; the others wait for the counts the
# rounds end with: 216 meshings, 6 s, the same mesh to the bit.


def _faces(needs):
    """Faces sharing edge 7 with face 0; face ``i`` misses its segments while edge 7 has
    fewer than ``needs[i]`` segments (``None``: always). The calls made, by face."""
    calls = collections.defaultdict(list)

    def mesh_one(i, disc, plan):
        calls[i].append(disc[7])
        if needs[i] is None or disc[7] < needs[i]:
            exc = MissingSegments(np.zeros(1, dtype=np.int64))
            exc.edges = {7}
            raise exc
        return (i, disc[7])

    holders = {7: sorted(needs), **{10 + i: [i] for i in needs}}
    counts = {j: 3 for j in holders}
    return mesh_one, (lambda c, plan: dict(c)), holders, counts, calls


@pytest.mark.parametrize("n_sides", [1, 5])
def test_faces_beside_a_face_given_up_are_meshed_once(n_sides):
    needs = {0: None, **{i: 0 for i in range(1, n_sides + 1)}}
    mesh_one, discretize, holders, counts, calls = _faces(needs)
    why = {}
    meshes, disc, _ = recovery.mesh_faces(
        sorted(needs), counts, None, holders, why, 1.0, mesh_one, discretize, None
    )
    assert list(why) == [0] and len(calls[0]) == recovery.RECOVERY_ATTEMPTS + 1
    assert disc[7] == 3 and meshes == {i: (i, 3) for i in range(1, n_sides + 1)}
    assert all(calls[i] == [3] for i in range(1, n_sides + 1))  # once, on the edge as it was


def test_faces_beside_a_face_recovered_are_meshed_on_its_final_counts():
    # Face 0 recovers at 24 segments on edge 7 (3 doublings), face 2 needs 12 itself.
    mesh_one, discretize, holders, counts, calls = _faces({0: 24, 1: 0, 2: 12})
    why = {}
    meshes, disc, _ = recovery.mesh_faces(
        [0, 1, 2], counts, None, holders, why, 1.0, mesh_one, discretize, None
    )
    assert not why and disc[7] == 24 and meshes == {0: (0, 24), 1: (1, 24), 2: (2, 24)}
    assert calls[0] == [3, 6, 12, 24] and calls[1] == [3, 24] and calls[2][-1] == 24


def test_a_face_that_waited_and_misses_then_divides_further():
    # Face 1 misses below 48 segments: it is meshed again with face 0 while both miss, waits
    # once face 0 recovers (at 12), asks for two more rounds itself, and face 0 follows.
    mesh_one, discretize, holders, counts, calls = _faces({0: 12, 1: 48})
    why = {}
    meshes, disc, _ = recovery.mesh_faces([0, 1], counts, None, holders, why, 1.0, mesh_one, discretize, None)
    assert not why and disc[7] == 48 and meshes == {0: (0, 48), 1: (1, 48)}
    assert calls[0][-1] == 48 and calls[1][-1] == 48


def test_the_extruded_200_gon_meshes_its_sides_once():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import fuzz

    rng = np.random.default_rng(2807103450)
    rng.random()  # (the write case's draw: a CAD part)
    part, _ = fuzz.random_part(rng)
    diam = float(part.bounding_box().diagonal)
    size = diam / float(rng.choice([6, 12, 25, 50]))
    rng.random()
    size = cadquad.Refine(near=part.edges()[:2], size=size / 3)
    meshed = collections.Counter()
    mesh_faces = recovery.mesh_faces

    def counting(todo, counts, plan, holders, why, size, mesh_one, *rest):
        def one(i, disc, plan):
            meshed[i] += 1
            return mesh_one(i, disc, plan)

        return mesh_faces(todo, counts, plan, holders, why, size, one, *rest)

    recovery.mesh_faces = counting
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = cadquad.mesh(part, size=size, layers=2)
    finally:
        recovery.mesh_faces = mesh_faces
    m.validate()
    failed = {int(w.split(":")[0].removeprefix("face_")) for w in m.cad.failed}  # "face_200: ..."
    assert len(failed) == 2 and len(meshed) == 202
    kept = [i for i in meshed if i not in failed]
    assert max(meshed[i] for i in kept) == 1, meshed  # was up to 9 (the sides, each round)
    assert sum(meshed.values()) <= 202 + 2 * recovery.RECOVERY_ATTEMPTS  # was 953
