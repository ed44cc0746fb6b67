"""The CAD layer's per-edge and per-face shortcuts give the bits of the longer way they replace.

Each shortcut is checked against the computation it stands for, on corpus parts whose
edges exercise it: a line's or circle's ends in closed form against OpenCascade's
arc-length search at each end, the vertices by ``MapShapes`` against the explorer's
listing, the turns of a loop from one tangent table against the per-edge way (and all
the part's loops in one pass against one at a time), every
edge's cells by one sort against one ``np.unique`` per edge, and the topology without
the curved faces' areas against the full one.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("OCP")

from cadquad.cad import occ, occ_topology, turns  # noqa: E402
from cadquad.cad.assemble import _edge_cells  # noqa: E402
from cadquad.cad.faces import _chain, mesh_topology  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::cadquad.cad.topology.NonPlanarFaceWarning")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"
#: Lines and circles whose arc-length end is not their last parameter (rounding).
PARTS = ("gusset_plate.step", "perforated_square.step", "fillet_bracket.step")


@pytest.fixture(scope="module")
def shapes():
    return {name: occ.load_shape(str(CORPUS / name)) for name in PARTS}


def _reference_ends(edge):
    """Both ends by ``GCPnts_AbscissaPoint`` at arc length 0 and the length, on a fresh adaptor."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    curve = BRepAdaptor_Curve(edge)
    at = [0.0, 1.0] if occ._forward(edge) else [1.0, 0.0]
    return np.array([occ._xyz(curve.Value(occ._curve_param(curve, t))) for t in at])


def test_line_and_circle_ends_in_closed_form_are_the_search_bits(shapes) -> None:
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_AbscissaPoint
    from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Line

    rounded = 0  # edges whose search ends short of (or past) the last parameter
    for shape in shapes.values():
        for e in occ._edges(shape):  # a loop over CAD edges
            curve = BRepAdaptor_Curve(e)
            if curve.GetType() not in (GeomAbs_Line, GeomAbs_Circle):
                continue
            a, b = occ_topology._edge_ends(e, curve)
            assert np.array_equal(np.stack([a, b]), _reference_ends(e))
            u1 = GCPnts_AbscissaPoint(curve, GCPnts_AbscissaPoint.Length_s(curve), curve.FirstParameter())
            rounded += u1.Parameter() != curve.LastParameter()
    assert rounded > 10  # the closed form is not the last parameter: it is checked where they differ


def test_vertices_by_map_shapes_are_the_explorers(shapes) -> None:
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_VERTEX

    for shape in shapes.values():
        got, want = occ_topology._vertices(shape), occ._entities(shape, TopAbs_VERTEX)
        assert [hash(v) for v in got] == [hash(v) for v in want]
        assert [BRep_Tool.Pnt_s(v).Coord() for v in got] == [BRep_Tool.Pnt_s(v).Coord() for v in want]


def test_topology_without_curved_areas_differs_only_there(shapes) -> None:
    shape = shapes["fillet_bracket.step"]
    full, lean = occ_topology.topology(shape), occ_topology.topology(shape, curved_areas=False)
    assert any(not f.planar for f in full.faces)  # the part has curved faces
    for f, g in zip(full.faces, lean.faces, strict=True):
        assert (f.kind, f.loops, f.tolerance, f.flat) == (g.kind, g.loops, g.tolerance, g.flat)
        assert f.area == g.area if f.planar else math.isnan(g.area) and f.area > 0
        for u, v in ((f.origin, g.origin), (f.normal, g.normal), (f.x_dir, g.x_dir)):
            assert np.array_equal(u, v)
    m, n = mesh_topology(full, size=4.0), occ_topology.mesh_shape(shape, size=4.0)
    assert np.array_equal(m.points, n.points) and np.array_equal(m.quads, n.quads)
    assert np.array_equal(m.cad.areas, n.cad.areas)


def _reference_turns(topo, i, chain, cache):
    """A loop's turns edge by edge: each edge's points walked, their end tangents, in a list."""
    face = topo.faces[i]
    frame = turns._frame(face)
    pts = [turns.edge_points(topo, j, cache)[:: 1 if fwd else -1] for j, fwd in chain]
    ends = np.array([turns.end_tangents(p) for p in pts]) @ frame
    t_in, t_out = ends[np.arange(-1, len(ends) - 1), 1], ends[:, 0]
    if not ((np.hypot(*t_in.T) > 0) & (np.hypot(*t_out.T) > 0)).all():
        return None
    turn = np.degrees(
        np.arctan2(t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0], (t_in * t_out).sum(axis=1))
    )
    uv = (np.concatenate([p[:-1] for p in pts]) - face.origin) @ frame
    nxt = np.arange(1, len(uv) + 1) % len(uv)
    area = float((uv[:, 0] * uv[nxt, 1] - uv[nxt, 0] * uv[:, 1]).sum())
    return -turn if area < 0 else turn


def test_loop_turns_from_the_tangent_table_are_the_per_edge_bits(shapes) -> None:
    seen = {"lines only": 0, "with curves": 0}
    for shape in shapes.values():
        topo = occ_topology.topology(shape)
        cache, ref_cache = {}, {}
        for i, face in enumerate(topo.faces):  # a loop over CAD faces
            if not face.planar:
                continue
            for loop in face.loops:
                chain = _chain(loop, topo.edges, i)
                if len(chain) < 4 or len({j for j, _ in chain}) < len(chain):
                    continue
                got, want = (
                    turns.loop_turns(topo, i, chain, cache),
                    _reference_turns(topo, i, chain, ref_cache),
                )
                assert (got is None) == (want is None)
                if got is not None:
                    assert np.array_equal(got, want)
                curved = any(topo.edges[j].kind != "LINE" for j, _ in chain)
                seen["with curves" if curved else "lines only"] += 1
    assert min(seen.values()) > 5, seen


def test_edge_cells_by_one_sort_are_each_edges_unique_cells(shapes) -> None:
    m = occ_topology.mesh_shape(shapes["gusset_plate.step"], size=3.0)
    edge_sets = {k: v for k, v in m.edge_sets.items() if k.startswith("edge_")}
    got = _edge_cells(m.quads, edge_sets, len(m.points))
    side = m.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    key = np.sort(side, axis=1) @ np.array([len(m.points), 1])
    for name, pairs in edge_sets.items():  # a loop over CAD edges: each one's own lookup
        want = np.unique(
            np.flatnonzero(np.isin(key, np.sort(pairs, axis=1) @ np.array([len(m.points), 1]))) // 4
        )
        assert np.array_equal(got[name], want), name
        assert got[name].dtype == want.dtype
    assert len(got) == len(edge_sets) > 20


def test_all_loop_turns_at_once_class_every_vertex_as_one_loop_at_a_time(shapes) -> None:
    """The part's loops' turns in one pass: within rounding of each loop's own, the same
    vertex classes, ``None`` for the same loops (slits and short loops included)."""
    seen = {"none": 0, "with curves": 0, "lines only": 0}
    for shape in shapes.values():
        topo = occ_topology.topology(shape)
        walks = [
            (i, _chain(loop, topo.edges, i))
            for i, face in enumerate(topo.faces)  # a loop over CAD faces
            if face.planar
            for loop in face.loops
        ]
        batch: dict = {}
        turns.all_loop_turns(topo, walks, batch)
        for i, chain in walks:
            got, want = batch[("turns", i, tuple(chain))], turns._loop_turns(topo, i, chain, {})
            assert (got is None) == (want is None)
            if got is None:
                seen["none"] += 1
                continue
            assert np.allclose(got, want, rtol=0.0, atol=1e-9)
            for bound in (turns.CORNER_DEG, turns.STRAIGHT_DEG):
                for centre in (-90.0, 0.0, 90.0):
                    assert np.array_equal(np.abs(got - centre) <= bound, np.abs(want - centre) <= bound)
            curved = any(topo.edges[j].kind != "LINE" for j, _ in chain)
            seen["with curves" if curved else "lines only"] += 1
            # loop_turns then reads the pass's result, not its own
            assert turns.loop_turns(topo, i, chain, batch) is got
    assert min(seen.values()) > 3, seen


def test_loop_turns_once_per_face_and_loop(shapes) -> None:
    topo = occ_topology.topology(shapes["fillet_bracket.step"])
    i = next(i for i, f in enumerate(topo.faces) if f.planar and len(f.loops[0]) >= 4)
    chain = _chain(topo.faces[i].loops[0], topo.edges, i)
    cache: dict = {}
    first = turns.loop_turns(topo, i, chain, cache)
    assert first is not None and not first.flags.writeable  # shared: nobody may change it
    assert turns.loop_turns(topo, i, chain, cache) is first
    assert np.array_equal(first, turns._loop_turns(topo, i, chain, {}))


def test_shared_edge_fractions_are_linspace() -> None:
    for k in (1, 2, 7, 400):
        t = occ_topology._fractions(k)
        assert np.array_equal(t, np.linspace(0.0, 1.0, k + 1)) and not t.flags.writeable
    assert occ_topology._fractions(7) is occ_topology._fractions(7)
