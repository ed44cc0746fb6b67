"""Session 26's sweep (``benchmarks/fuzz.py``): what it found, each fixed, each tested."""

import numpy as np
import pytest

import cadquad
from cadquad.errors import CadquadError, DegenerateDomainError

# fuzz.py --seed 2612 case 2612490895: a pentagon 1.6 across, far from the origin, two
# vertices 2.7e-7 apart. The paper's subregion triangle on that side is a sliver: the
# quads of `scheme="quads"` had corners of sine 4e-7 and validate() refused the mesh
# mesh() had returned.
NEAR_DUPLICATE = [
    (-15038.99879678002, 16762.3449148259),
    (-15039.504349020892, 16763.16920610734),
    (-15040.048863525448, 16762.359385931406),
    (-15040.0488633254, 16762.359385752312),
    (-15039.563464775534, 16761.924831253247),
]


@pytest.mark.parametrize("scheme", ["quads", "fan"])
@pytest.mark.parametrize("opts", [{"divisions": 2}, {"divisions": 12}, {"size": 0.1}])
def test_paper_schemes_refuse_a_sliver_subregion(scheme, opts):
    with pytest.raises(DegenerateDomainError, match=r"sine 4\.\d+e-07.*side_2, is 2\.69e-07 long"):
        cadquad.mesh(NEAR_DUPLICATE, scheme=scheme, **opts)


@pytest.mark.parametrize(
    "opts", [{"scheme": "mapped", "divisions": 4}, {"size": 0.1}, {"scheme": "pieces", "size": 0.1}]
)
def test_other_schemes_mesh_the_near_duplicate_soundly(opts):
    cadquad.mesh(NEAR_DUPLICATE, **opts).validate()


def _near_duplicate_polygon(rng):
    k = int(rng.integers(4, 12))
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    v = np.c_[np.cos(t), rng.uniform(0.3, 1) * np.sin(t)]
    i = int(rng.integers(k))
    gap = 10.0 ** rng.uniform(-9, -3)
    d = v[(i + 1) % k] - v[i]
    w = np.insert(v, i + 1, v[i] + gap * d / np.hypot(*d), axis=0)
    return w * 10.0 ** rng.uniform(-3, 3) + rng.uniform(-1, 1, 2) * 10.0 ** rng.uniform(0, 5)


@pytest.mark.parametrize("seed", range(40))
def test_near_duplicate_vertices_never_give_an_invalid_mesh(seed):
    """Every scheme either refuses such a polygon with a clear error or meshes it soundly."""
    rng = np.random.default_rng(seed)
    v = _near_duplicate_polygon(rng)
    for scheme in ("quads", "fan", "mapped", None):
        try:
            m = cadquad.mesh(v, scheme=scheme, divisions=int(rng.choice([2, 4, 8])))
        except CadquadError as e:
            assert str(e) and "\n" not in str(e)
            continue
        m.validate()


def test_default_scheme_takes_the_pieces_for_a_sliver_subregion():
    """No scheme asked: where no mapped layout is valid and the paper's scheme refuses a
    sliver, the pieces mesh the polygon, and both fallbacks are recorded."""
    v = _near_duplicate_polygon(np.random.default_rng(5))
    m = cadquad.mesh(v, divisions=4)
    m.validate()
    assert m.scheme == "pieces"
    assert [(f.from_scheme, f.to_scheme) for f in m.info.fallbacks] == [
        ("mapped", "quads"),
        ("quads", "pieces"),
    ]
    assert "sliver" in m.info.fallbacks[-1].why
    with pytest.raises(DegenerateDomainError, match="sliver"):  # asked for, the refusal stands
        cadquad.mesh(v, scheme="quads", divisions=4)


def test_size_met_far_from_the_origin():
    """A pieces mesh 1.3e4 from the origin with edges 4.4e-4 long: its longest edge was 3.4e-9
    of the size over it by the coordinates' own rounding, and mesh() raised
    MeshTooLargeError ("could not meet size") though the user asked only divisions=4."""
    v = _near_duplicate_polygon(np.random.default_rng(0))
    assert np.abs(v).max() > 1e4
    m = cadquad.mesh(v, divisions=4)
    m.validate()
    assert m.scheme == "pieces"


@pytest.mark.parametrize(
    "opts", [{"divisions": 4}, {"size": cadquad.Refine(near=[(0.0, 0.0)], size=0.05, growth=1.3)}]
)
def test_pieces_name_a_tiny_side_they_cannot_mesh(opts):
    """Two vertices 1.2e-8 of the polygon apart on a thin pentagon: the pieces' quads there
    had corners of sine 2.5e-8 and the error said "please report it"; now it names the side."""
    v = _near_duplicate_polygon(np.random.default_rng(23))
    v = (v - v.mean(axis=0)) / np.ptp(v[:, 0])  # about the origin, 1 across
    with pytest.raises(
        DegenerateDomainError, match=r"side \d+ from .* long, [\d.e-]+ of the size.*remove one"
    ):
        cadquad.mesh(v, scheme="pieces", **opts)


@pytest.mark.parametrize("scheme", ["pieces", "triangles"])
def test_a_side_of_a_few_ulps_far_out_is_refused(scheme):
    """A square 1e-9 across 9e4 from the origin (ulp 1.5e-11) with a vertex 3 ulps from a
    corner: the pieces made quads with coinciding nodes ("please report it")."""
    base = np.array([69164.7, -59325.3])
    ulp = np.spacing(np.abs(base).max())
    v = base + np.array([[0, 0], [3 * ulp, 0], [1e-9, 0], [1e-9, 1e-9], [0, 1e-9]])
    with pytest.raises(DegenerateDomainError, match="too short to halve.*float64's rounding"):
        cadquad.mesh(v, scheme=scheme, size=2e-10)


def test_rows_are_not_tried_in_a_part_thinner_than_a_row():
    """A sliver 6e-5 wide with sizes up to 1e-3 has room for no row anywhere, and the rows'
    closeness tests paired every segment with thousands (fuzz case 2616755735: minutes).
    Now the part is meshed without rows at once, and the note says why."""
    t = np.linspace(0, np.pi, 120)
    outer = np.c_[np.cos(t), np.sin(t)] * 0.02
    inner = np.c_[np.cos(t[::-1]), np.sin(t[::-1])] * 0.01994
    v = np.vstack([outer, inner])
    size = cadquad.Refine(near=[(0.02, 0.0)], size=1.5e-4, growth=2.0)
    m = cadquad.mesh(v, size=size, layers=2)
    m.validate()
    notes = [f.why for f in m.info.fallbacks]
    assert any("no rows: the part is" in n and "wide on average" in n for n in notes), notes
    plain = cadquad.mesh(v, size=size)
    assert np.array_equal(m.points, plain.points) and np.array_equal(m.quads, plain.quads)


def test_a_cad_face_with_an_edge_too_short_is_left_out_not_the_part():
    """fuzz case 2618324614: a pentagon 2,350 across with an edge 3.7e-7 long, extruded.
    The faces at that edge had nodes closer than validate()'s 1e-10 of the part, each face
    alone passed its checks, and the whole part raised "please report the part". Now those
    faces are left out with why (warned, in m.cad.failed) and the rest is meshed."""
    import build123d as bd

    from cadquad.cad.topology import FaceNotMeshedWarning

    v = [
        (730.1244, -17.7106),
        (730.1244 - 2.6e-7, -17.7106 + 2.6e-7),
        (-400.0, 800.0),
        (-900.0, -300.0),
        (0.0, -700.0),
    ]
    part = bd.extrude(bd.Polygon(*v, align=None), 1121.96)
    with pytest.warns(FaceNotMeshedWarning, match="closer than"):
        m = cadquad.mesh(part, size=94.0)
    m.validate()
    assert m.cad.failed and all("closer than" in f for f in m.cad.failed)
    assert len(m.cad.failed) < len(part.faces())


def test_a_cad_face_whose_mesh_has_a_collinear_corner_is_named_not_reported():
    """fuzz case 2621007863: a triangle-like face 132 across with an edge 5.9e-7 long. Its
    pieces had quads with a corner of sine 1.5e-7, which the face's own checks (folds only)
    let through, and the part raised "please report the part". The face's checks now take
    corners as validate() does: the face is named with why."""
    import build123d as bd

    v = [(25.167261327, -2.071068849), (-30.913395595, 65.492016044), (-20.169494144, -54.03794045)]
    v.append((-20.169493758, -54.037940008))
    face = bd.Face(bd.Wire.make_polygon([bd.Vector(x, y, 0) for x, y in v], close=True))
    try:
        m = cadquad.mesh(face, size=5.28128)
    except cadquad.errors.DomainError as e:
        assert "face_0" in str(e) and "not strictly convex" in str(e)
    else:
        m.validate()


def test_paper_schemes_refuse_quads_a_few_ulps_long():
    """fuzz case 2628545459: a quadrilateral 1.1e-7 across 4e7 from the origin (an ulp is
    7.5e-9 there) at size 2.3e-8: scheme="quads" returned 54 quads, 8 of them flipped by
    the rounding of their nodes, a mesh validate() rejects."""
    v = [
        (28906403.537588056, 40553296.72786572),
        (28906403.537587963, 40553296.72786581),
        (28906403.53758805, 40553296.72786586),
        (28906403.537588086, 40553296.7278658),
    ]
    with pytest.raises(DegenerateDomainError, match="ulps of float64"):
        cadquad.mesh(v, scheme="quads", size=2.3436228804591335e-08)
    # The same polygon about the origin meshes soundly.
    c = np.asarray(v) - np.mean(v, axis=0)
    cadquad.mesh(c, scheme="quads", size=2.3436228804591335e-08).validate()
