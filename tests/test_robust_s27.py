"""Session 27's sweep (``benchmarks/fuzz.py``, seeds 2701-2720): what it found, each tested."""

import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cadquad

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402


@pytest.fixture(scope="module")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail("CalculiX's solver 'ccx' is not on PATH; these tests must run, not skip.")
    return exe


# fuzz case 2623308792: a pocketed part 0.028 across meshed with rows and a Refine; its S4
# deck read back exactly (nodes, elements, sets; normals outward) but ccx stopped in
# gen3dnor. The deck of the same mesh scaled by 30 runs, by 29.6 does not: ccx refuses a
# shell whose Jacobian at a node (an area) is under an absolute 1e-10. The sweep now checks
# that limit exactly instead of leaving out every part under 1e-2 across.
def _solve(m: cadquad.QuadMesh, tmp: Path, exe: str) -> subprocess.CompletedProcess:
    """A cantilever: side_0 held in every degree of freedom, side_2 pulled along y."""
    deck = tmp / "job.inp"
    m.write(deck)
    shell = "*ELEMENT, TYPE=S" in deck.read_text()
    t = float(np.ptp(m.points, axis=0).max()) / 50
    deck.write_text(
        deck.read_text()
        + "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n"
        + f"*{'SHELL' if shell else 'SOLID'} SECTION, ELSET=EALL, MATERIAL=STEEL\n{t:.6g}\n"
        + f"*STEP\n*STATIC\n*BOUNDARY\nN_side_0, 1, {6 if shell else 2}\n*CLOAD\nN_side_2, 2, 1.0\n*END STEP\n"
    )
    return subprocess.run([exe, "-i", "job"], cwd=tmp, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("element", ["quad", "quad8"])
@pytest.mark.parametrize(
    ("side", "z", "limit"),
    [
        (1.9e-5, 1.0, "gen3dnor"),  # shells: each quad's Jacobian side**2 / 4 under 1e-10
        (2.1e-5, 1.0, None),
        (1.9e-5, 0.0, None),  # plane stress: no shell normal to estimate
        (1.2e-6, 0.0, "e_c3d"),  # the expanded solid's side**2 / 4 * thickness / 2 under 1e-20
        (1.35e-6, 0.0, None),
    ],
)
def test_the_sweep_names_ccx_absolute_limits_exactly(ccx, tmp_path, element, side, z, limit):
    """A square meshed 2 x 2, each quad ``side`` long (its Jacobian side**2 / 4 at every
    point, the quad8's too), thickness 2 * side / 50. Lifted to z = 1 it is written as
    shells, else as plane stress. ccx refuses the deck exactly where the sweep says it
    will (each limit just under and just over), and solves it elsewhere."""
    m = cadquad.mesh([(0, 0), (2 * side, 0), (2 * side, 2 * side), (0, 2 * side)], divisions=2)
    if element == "quad8":
        m = m.second_order("quad8")
    if z:
        m = dataclasses.replace(m, points=np.column_stack([m.points, np.full(len(m.points), z)]))
    kind = ("S" if z else "CPS") + ("4" if element == "quad" else "8")
    said = fuzz.ccx_limit(m, kind, 2 * side / 50)
    assert (said or "").split(":")[0] == (limit or "")
    r = _solve(m, tmp_path, ccx)
    if limit:
        assert r.returncode == 201 and f"ERROR in {limit}" in r.stdout, r.stdout[-500:]
    else:
        assert r.returncode == 0 and "ERROR" not in r.stdout, r.stdout[-500:]


def test_shape_derivatives_are_the_shape_functions():
    """The table the check uses: each row sums to zero (the shape functions sum to one) and
    matches central differences of the 4- and 8-node shape functions, at the nodes and at
    random points."""
    xi = np.array([-1, 1, 1, -1, 0, 1, 0, -1.0])
    et = np.array([-1, -1, 1, 1, -1, 0, 1, 0.0])

    def shapes(n, x, e):
        if n == 4:
            return (1 + x * xi[:4]) * (1 + e * et[:4]) / 4
        c = (1 + x * xi[:4]) * (1 + e * et[:4]) * (x * xi[:4] + e * et[:4] - 1) / 4
        mid = np.where(xi[4:] == 0, (1 - x * x) * (1 + e * et[4:]), (1 + x * xi[4:]) * (1 - e * e)) / 2
        return np.concatenate([c, mid])

    rng = np.random.default_rng(27)
    x = np.concatenate([xi, rng.uniform(-1, 1, 20)])
    e = np.concatenate([et, rng.uniform(-1, 1, 20)])
    h = 1e-6
    for n in (4, 8):
        d = fuzz._derivatives(n, x, e)
        assert np.abs(d.sum(axis=1)).max() < 1e-12
        for k in range(len(x)):
            if k < n:
                assert np.allclose(shapes(n, x[k], e[k]), np.eye(n)[k], atol=1e-12)
            fx = (shapes(n, x[k] + h, e[k]) - shapes(n, x[k] - h, e[k])) / (2 * h)
            fe = (shapes(n, x[k], e[k] + h) - shapes(n, x[k], e[k] - h)) / (2 * h)
            assert np.allclose(d[k, :, 0], fx, atol=1e-8) and np.allclose(d[k, :, 1], fe, atol=1e-8)


# fuzz case 2703483249: a chamfered box 0.9 across with a hole 2.3e-3 from a side, graded
# (Refine near two edges); its quad8 deck: ccx "nonpositive jacobian" in 2 elements. Thin
# quads along the circle: the mid-edge node put on the arc bulged across the quad and
# folded it (scaled Jacobian -0.67), though validate() took the mesh (it checked the
# corners only). Reduced to the top face.
LX, LY = 0.2781116894307148, 0.8324021257298351
HOLE_R, HOLE_AT = 0.04433473644771351, (0.09239227371346498, 0.25416854360414054)


def _holed_face(r=HOLE_R, at=HOLE_AT, lx=LX, ly=LY):
    import build123d as bd

    return (bd.Rectangle(lx, ly) - bd.Pos(*at) * bd.Circle(r)).faces()[0]


def _signed_jacobians(m):
    """The Q8 / Q9 Jacobian determinant at the element's nodes, computed here apart from
    the library: 8-node serendipity derivatives (a Q9's centre node left out: its corners
    and mid-edge nodes are those of a Q8 with the same edges)."""
    cells = np.asarray(m.cells[1])[:, :8]
    d = fuzz._derivatives(8, fuzz._XI, fuzz._ET)
    t = np.einsum("kjd,ejc->ekdc", d, m.points[cells][..., :2])
    return t[..., 0, 0] * t[..., 1, 1] - t[..., 0, 1] * t[..., 1, 0]


@pytest.mark.parametrize("kind", ["quad8", "quad9"])
def test_second_order_leaves_a_folding_curve_mid_node_on_the_chord(kind):
    from cadquad.errors import InvalidMeshError

    face = _holed_face()
    m = cadquad.mesh(face, size=cadquad.Refine(near=[face.edges()[1]], size=0.9021 / 150))
    q = m.second_order(kind)
    q.validate()
    if kind == "quad8":
        assert _signed_jacobians(q).min() > 0
    notes = [f.why for f in q.info.fallbacks if "curve-chord" in f.why]
    assert len(notes) == 1 and notes[0].startswith("second order (curve-chord): 2 mid-edge node(s)")
    # Every other mid-edge node of the arc is on it; the two on their chords.
    edges = m.edges
    mid = len(m.points) + np.searchsorted(
        edges[:, 0] * len(m.points) + edges[:, 1], np.sort(m.cad.curve_edges, axis=1) @ [len(m.points), 1]
    )
    radius = np.hypot(*(q.points[mid, :2] - HOLE_AT).T)
    on_arc = np.abs(radius - HOLE_R) < 1e-12 * HOLE_R
    assert (~on_arc).sum() == 2
    ends = np.sort(m.cad.curve_edges, axis=1)[~on_arc]
    assert np.allclose(q.points[mid[~on_arc]], q.points[ends].mean(axis=1), rtol=0, atol=1e-15)
    # Put back on the arc, as before: folded, and validate() says so.
    bent = q.points.copy()
    bent[mid[~on_arc]] = m.cad.curve_points[~on_arc][:, : bent.shape[1]]
    with pytest.raises(InvalidMeshError, match=r"2 second-order element\(s\) folded by a curved edge"):
        dataclasses.replace(q, points=bent).validate()


def test_the_chord_mid_nodes_deck_solves_in_ccx(ccx, tmp_path):  # noqa: ARG001
    face = _holed_face()
    m = cadquad.mesh(face, size=cadquad.Refine(near=[face.edges()[1]], size=0.9021 / 150))
    fuzz._ccx(m.second_order("quad8"), "holed face", tmp_path)  # raises fuzz.Failure if ccx does


def test_second_order_on_random_holed_faces_never_folds():
    """Faces nobody tuned on: a hole a random gap from a side, graded near a random side.
    Each second-order mesh validates (the Jacobian at every node and Gauss point of each
    curved element positive), and each curved mid-edge node is on the circle unless the
    fallback lists it."""
    rng = np.random.default_rng(2707)
    for _ in range(6):  # a loop over cases
        lx, ly = rng.uniform(0.2, 1.0, 2)
        r = rng.uniform(0.05, 0.3) * min(lx, ly)
        gap = 10.0 ** rng.uniform(-3, -1.5) * min(lx, ly)
        at = (lx / 2 - r - gap, rng.uniform(-0.3, 0.3) * ly)
        face = _holed_face(r, at, lx, ly)
        side = face.edges()[int(rng.integers(4))]
        m = cadquad.mesh(
            face, size=cadquad.Refine(near=[side], size=float(rng.uniform(0.005, 0.03)) * max(lx, ly))
        )
        for kind in ("quad8", "quad9"):
            q = m.second_order(kind)
            q.validate()
            assert _signed_jacobians(q).min() > 0
            n = len(m.points)
            mid = n + np.searchsorted(
                m.edges[:, 0] * n + m.edges[:, 1], np.sort(m.cad.curve_edges, axis=1) @ [n, 1]
            )
            off = np.abs(np.hypot(*(q.points[mid, :2] - at).T) - r) > 1e-12 * r
            notes = [f.why for f in q.info.fallbacks if "curve-chord" in f.why]
            assert off.sum() == (int(notes[0].split(": ")[1].split()[0]) if notes else 0)


def test_the_kernel_straightens_only_the_folding_curve():
    """Two unit squares side by side; the bottom edge of the first is a curve. A curve
    point 0.1 below stays (it folds nothing); one 1.2 above, across the top edge, folds
    the quad and is put back on the chord, and returned."""
    from cadquad.kernels import higher, topology

    p = np.array([[0.0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    q = np.array([[0, 1, 4, 5], [1, 2, 3, 4]])
    edges = topology.edge_table(q, 6)[0]
    curve = np.array([[0, 1]])
    for at, folds in (([0.5, -0.1], False), ([0.5, 1.2], True)):
        pts, el, _, straight = higher.second_order(p, q, edges, "quad8", {}, curve, np.array([at]))
        assert pts[el[0, 4]].tolist() == ([0.5, 0.0] if folds else at)
        assert straight.tolist() == ([[0, 1]] if folds else [])
        assert higher.scaled_jacobians(pts, el).min() > 0.5


# fuzz case 2709140541 (a hang over 120 s on the loaded sweep): an extruded random 200-gon
# 798 across at size 16. Its two caps' triangulations never recovered their boundaries;
# each of 7 rounds doubled the caps' edges, which the 200 side faces share, and after
# the caps were given up the sides kept them: 2.55 million quads 0.11 by 15.5, 2.9 GB.


def _fake_faces(fails_below):
    """Faces 0 and 1 share edge 7; face 0 misses it at every count (given up), face 1 at
    counts under ``fails_below``. Returns what mesh_faces needs and the calls made."""
    from cadquad.schemes.pieces.values import MissingSegments

    calls = []

    def mesh_one(i, disc, plan):
        calls.append((i, disc[7]))
        if i == 0 or disc[7] < fails_below:
            exc = MissingSegments(np.zeros(1, dtype=np.int64))
            exc.edges = {7}
            raise exc
        return f"face {i} on {disc[7]}"

    holders = {7: [0, 1], 8: [0], 9: [1]}
    return mesh_one, (lambda counts, plan: dict(counts)), holders, calls


def test_edges_divided_finer_only_for_a_face_given_up_go_back():
    from cadquad.cad import recovery

    mesh_one, discretize, holders, calls = _fake_faces(fails_below=0)
    counts, why = {7: 3, 8: 3, 9: 3}, {}
    meshes, disc, _ = recovery.mesh_faces([0, 1], counts, None, holders, why, 1.0, mesh_one, discretize, None)
    assert list(why) == [0] and "128 times finer" in why[0]
    assert counts[7] == 3 and disc[7] == 3 and meshes == {1: "face 1 on 3"}
    assert [c for c in calls if c[0] == 1] == [(1, 3)]  # face 1 kept its mesh on the edge as it was


def test_edges_a_kept_face_asked_for_stay_finer():
    from cadquad.cad import recovery

    mesh_one, discretize, holders, _ = _fake_faces(fails_below=6)  # face 1 needs edge 7 at 6
    counts, why = {7: 3, 8: 3, 9: 3}, {}
    meshes, disc, _ = recovery.mesh_faces([0, 1], counts, None, holders, why, 1.0, mesh_one, discretize, None)
    assert list(why) == [0] and counts[7] == 3 * 2**7 and meshes == {1: f"face 1 on {3 * 2**7}"}


def test_a_part_whose_caps_are_given_up_keeps_its_sides_as_they_mesh_alone():
    import warnings

    part, _ = fuzz.random_part(np.random.default_rng(2709140541))
    size = float(part.bounding_box().diagonal) / 50
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = cadquad.mesh(part, size=size)
    m.validate()
    assert len(m.cad.failed) == 2 and all("128 times finer" in str(f) for f in m.cad.failed)
    assert len(m.quads) < 40_000  # 2,550,024 before
    biggest = max(m.cell_sets.values(), key=len)
    q = m.points[m.quads[biggest]]
    sides = np.linalg.norm(q - np.roll(q, -1, axis=1), axis=2)
    assert (sides.max(axis=1) / sides.min(axis=1)).max() < 4  # were 0.11 by 15.5


# fuzz case 2714262842: a random 200-gon (size 0.0388) with a 0.0323 deg spike at vertex 164.
# No division recovers its boundary there; the pairing across narrow gaps passed its cap
# (16 times the even division's 533 nodes) on its first try, yet paired on for three more
# tries, each dearer than the last: the same DomainError after 11 s of CPU instead of 4.


def test_a_hair_thin_spike_is_refused_once_pairing_passes_its_cap(monkeypatch):
    import warnings

    from cadquad.schemes.pieces import region
    from cadquad.schemes.pieces.params import DEFAULT

    rng = np.random.default_rng(2714262842)
    domain, poly, _ = fuzz.random_polygon(rng)
    opts = fuzz.random_options(rng, poly)
    assert opts["scheme"] == "pieces" and len(domain) == 200  # the case as the sweep drew it
    rounds = []  # boundary nodes going into each pairing round

    def counted(rings, loops, *args):
        rounds.append(sum(len(c) for c, _ in loops))
        return paired_loops(rings, loops, *args)

    paired_loops = region.paired_loops
    monkeypatch.setattr(region, "paired_loops", counted)
    with warnings.catch_warnings(), pytest.raises(cadquad.errors.DomainError) as err:
        warnings.simplefilter("ignore")
        cadquad.mesh(domain, **opts)
    msg = str(err.value)
    assert "sharp corner at vertex 164 of the exterior" in msg and "0.0323 deg" in msg
    cap = DEFAULT.pairing_nodes * rounds[0]
    assert f"over the {cap} allowed" in msg and "\n" not in msg
    assert len(rounds) >= 2 and all(n <= cap for n in rounds)  # no round from past the cap (were 3 of 5)


@pytest.mark.parametrize("seed", range(40))
def test_outside_circles_is_the_loop_over_circles(seed):
    """The tree's mask of interior nodes clear of missed segments' diametral circles is the
    loop's (every point against every circle) to the bit, at any scale and offset, with
    points exactly on a circle (kept: at least the radius away)."""
    from cadquad.schemes.pieces.band import _outside_circles

    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-8, 8)
    off = rng.uniform(-1, 1, 2) * 10.0 ** rng.uniform(0, 6) * scale
    p = rng.uniform(0, 1, (int(rng.integers(50, 400)), 2)) * scale + off
    c = rng.uniform(0, 1, (int(rng.integers(10, 60)), 2)) * scale + off
    r = rng.uniform(0, 0.08, len(c)) * scale
    d = np.hypot(*(p[:, None, :] - c[None, :, :]).transpose(2, 0, 1))  # (points, circles)
    half = len(c) // 2
    r[:half] = d[:, :half].min(axis=0)  # the nearest point exactly on the circle
    c, r = np.vstack([c, p[:1]]), np.r_[r, 0.01 * scale]  # and one point inside
    loop = np.ones(len(p), dtype=bool)
    for s in range(len(c)):  # the oracle: a loop over the circles
        loop &= np.hypot(*(p - c[s]).T) >= r[s]
    got = _outside_circles(p, c, r)
    assert got.tolist() == loop.tolist()
    assert not loop.all() and loop.any()  # both kinds of point, so the comparison can fail


def test_outside_circles_keeps_points_on_a_circle():
    from cadquad.schemes.pieces.band import _outside_circles

    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0], [3.0, 3.0]])
    got = _outside_circles(p, np.array([[0.5, 0.0]]), np.array([0.5]))
    assert got.tolist() == [True, True, False, True]  # the ends on the circle stay, the centre goes


SPECK = [  # fuzz 2724306885: a pentagon 4.5e-8 across, 4e6 from the origin (an ulp there is 4.7e-10)
    [3309844.8341902466, -2306521.96280839],
    [3309844.83419025, -2306521.962808381],
    [3309844.8341902606, -2306521.9628083655],
    [3309844.834190286, -2306521.962808354],
    [3309844.8341903007, -2306521.9628083548],
]


def test_a_size_of_a_few_ulps_far_out_is_refused_by_name():
    """A size 2.3 ulps long near a vertex: the triangles' quads there had corners rounding
    turned (cross products of 1e-19 of both signs), and the error said "please report it"."""
    size = cadquad.Refine(near=np.array([SPECK[0]]), size=1.0848786529778536e-09, growth=2.0)
    with pytest.raises(
        cadquad.errors.DegenerateDomainError, match="ulps of float64 this far from the origin"
    ):
        cadquad.mesh(SPECK, scheme="triangles", size=size)


def test_the_ulp_refusal_leaves_valid_meshes_far_out_alone():
    """The same pentagon at a size of some hundred ulps meshes, valid (the check runs only on
    a mesh that failed validation)."""
    m = cadquad.mesh(SPECK, scheme="pieces", size=4e-8)
    assert not m._problems()
