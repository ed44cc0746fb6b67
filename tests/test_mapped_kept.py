"""The too-fine cap with sizes: a layout tightened over the cap is judged as one over it,
and a mapped mesh over the cap is kept only when no worse than the pieces' mesh."""

import numpy as np
import shapely

import cadquad
from cadquad._base.tolerance import TOL
from cadquad.api import MAPPED_BLOWUP
from cadquad.schemes.mapped import assemble

from helpers import assert_no_worse_than_the_pieces, check_mesh

# A hull of six random points (benchmarks/mapped_vs_blossom.py, seed 13, "hull-95").
HULL = [
    (0.6870396702628226, 0.33816865565058196),
    (0.5175943116342625, 0.696083856641561),
    (0.4061684843080615, 0.710263233409033),
    (0.11034354190474294, 0.43042255314649047),
    (0.2640456196101397, 0.08376728030589185),
    (0.5612892518477813, 0.019728333533002188),
]
HULL_H = 0.05675328421447235


def _edges_within(m, h):
    ends = m.points[m.edges]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= h * (1 + TOL.size)


def test_a_layout_tightened_over_the_cap_is_judged_as_one_over_it(monkeypatch):
    calls = []
    mapped_mesh = assemble.mapped_mesh

    def spy(v, points, h, n=None, choice=None, **kw):
        calls.append(dict(choice or {}))
        return mapped_mesh(v, points, h, n, choice, **kw)

    monkeypatch.setattr(assemble, "mapped_mesh", spy)
    m = cadquad.mesh(HULL, size=HULL_H)
    assert any(c.get("excluded") for c in calls)  # the first choice was tightened over the cap
    # Judged as a layout over the cap: kept, no worse than the pieces' mesh, and said so.
    assert m.scheme == "mapped" and m.info.fallbacks == () and len(m.info.decisions) == 1
    m.validate()
    check_mesh(m, HULL)
    _edges_within(m, HULL_H)
    assert_no_worse_than_the_pieces(m, cadquad.mesh(HULL, size=HULL_H, scheme="pieces"))


# benchmarks/fingerprints.py's "convex113": its first layout meets the size only over the
# cap, and the layouts under it (kites, 4,290 quads, worst 0.62) are worse than the pieces'.
THIN = [
    (12.4522092343716, 8.326102745389502), (12.321833377145595, 8.331651934550454),
    (12.02737853880976, 8.584430699114277), (12.016208627507577, 8.831231170225879),
    (12.029842152009158, 8.872241981839327), (12.060884493117701, 8.934653280417335),
    (12.802716290817965, 8.775004505472868), (12.805129733585872, 8.701520408314915),
    (12.719678371574394, 8.47647023865473), (12.633305382335914, 8.3950935102457),
    (12.536406507955727, 8.345661826678397),
]  # fmt: skip
THIN_H = 0.012319715492584973


def test_a_layout_in_place_of_one_tightened_over_the_cap_is_no_worse_than_the_pieces():
    m = cadquad.mesh(THIN, size=THIN_H)
    p = cadquad.mesh(THIN, size=THIN_H, scheme="pieces")
    assert m.scheme == "pieces" and [f.to_scheme for f in m.info.fallbacks] == ["pieces"]
    assert "too-fine" in m.info.fallbacks[0].why and m.info.decisions == ()
    assert np.array_equal(m.points, p.points) and np.array_equal(m.quads, p.quads)


def test_the_equilateral_triangle_is_kept_mapped_over_the_cap():
    v = np.asarray(cadquad.models.load("equilateral_triangle").vertices, dtype=float)
    h = 0.07 * float(np.hypot(*(v.max(axis=0) - v.min(axis=0))))
    m = cadquad.mesh(v, size=h)
    assert len(m.quads) > MAPPED_BLOWUP * shapely.Polygon(v).area / h**2  # over the cap
    assert m.info.fallbacks == () and len(m.info.decisions) == 1
    m.validate()
    check_mesh(m, v)
    _edges_within(m, h)
    assert_no_worse_than_the_pieces(m, cadquad.mesh(v, size=h, scheme="pieces"))


def _polygon(rng):
    """An ellipse's points (5 to 16), or the hull of random points, some sides cut in three."""
    if rng.random() < 0.5:
        t = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(5, 17))))
        return np.c_[np.cos(t), rng.uniform(0.3, 1.0) * np.sin(t)]
    hull = shapely.MultiPoint(rng.uniform(0, 1, (int(rng.integers(5, 20)), 2))).convex_hull
    v = np.asarray(hull.exterior.coords)[:-1]
    out = []
    for i in range(len(v)):
        out.append(v[i])
        if rng.random() < 0.3:  # collinear vertices
            out.extend(v[i] + t * (v[(i + 1) % len(v)] - v[i]) for t in (1 / 3, 2 / 3))
    return np.array(out)


def test_every_mesh_kept_over_the_cap_is_no_worse_than_the_pieces():
    rng = np.random.default_rng(0)
    kept = 0
    for _ in range(48):
        v = _polygon(rng)
        h = float(np.sqrt(shapely.Polygon(v).area / np.exp(rng.uniform(np.log(30), np.log(600)))))
        m = cadquad.mesh(v, size=h)
        m.validate()
        _edges_within(m, h)
        if m.info.decisions:
            kept += 1
            assert m.info.fallbacks == ()
            check_mesh(m, v)
            assert_no_worse_than_the_pieces(m, cadquad.mesh(v, size=h, scheme="pieces"))
        elif m.scheme == "pieces":  # the fallback's mesh is the pieces' own
            assert "too-fine" in m.info.fallbacks[0].why
            assert len(m.quads) == len(cadquad.mesh(v, size=h, scheme="pieces").quads)
    assert kept  # the rule was exercised
