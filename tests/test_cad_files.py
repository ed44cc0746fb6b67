"""Issue 15 on real CAD files: flat faces of any surface type, failure isolation, assemblies.

The parts are the corpus's (``tests/data/corpus``, see its README); ``tests/test_corpus.py``
checks every part end to end, these check each fix's own property.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad.cad import load_shape, topology

bd = pytest.importorskip("build123d")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"


def corpus(name: str) -> Path:
    brep = CORPUS / f"{name}.brep"
    return brep if brep.is_file() else CORPUS / f"{name}.step"


def coarse(path: Path, divisions: float = 25.0) -> float:
    return float(f"{topology(load_shape(path)).diagonal / divisions:.3g}")


def quiet_mesh(path: Path, **kw) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*non-planar face")
        return cadquad.mesh(path, size=coarse(path), **kw)


# -- flat faces whatever their surface type --------------------------------------------


@pytest.mark.parametrize("name", ["nurbs_plate_holes", "nurbs_heatsink", "loft_block"])
def test_flat_bspline_faces_are_meshed_in_their_plane(name):
    """A face stored as a B-spline but flat within its tolerance is meshed (none of
    nurbs_*'s faces is typed PLANE), its nodes in the face's plane and its normal the
    face's outward normal as build123d reports it."""
    path = corpus(name)
    shape = bd.import_step(path)
    faces = shape.faces()
    m = quiet_mesh(path)
    m.validate()
    flat_bspline = [
        i
        for i, f in enumerate(faces)
        if f.geom_type.name == "BSPLINE" and topology(shape.wrapped).faces[i].flat
    ]
    assert flat_bspline, "the part has flat B-spline faces"
    meshed = set(m.cad.faces)
    for i in flat_bspline:  # a loop over CAD faces
        name_i = f"face_{i}"
        assert name_i in meshed
        k = m.cad.faces.index(name_i)
        normal, origin = m.cad.normals[k], m.cad.origins[k]
        nodes = m.points[m.point_sets[name_i]]
        assert np.abs((nodes - origin) @ normal).max() <= 1e-6 * shape.bounding_box().diagonal
        centre = faces[i].center()
        outward = np.array(tuple(faces[i].normal_at(centre)))
        assert normal @ outward > 1 - 1e-9


def test_curved_bspline_faces_stay_skipped():
    """Flatness is tested, not assumed: nurbs_bracket's curved B-spline faces (its fillets)
    are still skipped and named."""
    path = corpus("nurbs_bracket")
    with pytest.warns(cadquad.cad.NonPlanarFaceWarning, match=r"5 non-planar face\(s\).*\(BSPLINE\)"):
        m = cadquad.mesh(path, size=coarse(path))
    assert len(m.cad.faces) == 12 and len(m.cad.skipped) == 5


def test_straight_bspline_edge_is_divided():
    """loft_block's straight edges stored as B-splines: their chord count used to divide by zero."""
    topo = topology(load_shape(corpus("loft_block")))
    from cadquad.cad.faces import _initial_count

    straight = [e for e in topo.edges if e.kind == "BSPLINE"]
    assert straight
    for e in straight:  # a loop over CAD edges
        assert _initial_count(e, 1.0, 0.02) >= 1


# -- one bad face never sinks a part ---------------------------------------------------


def test_touching_loops_share_their_vertex():
    """tangent_holes: two holes tangent to each other and one touching the outline meet at
    CAD vertices; those are one node each, and every face is meshed (the boundary recovery
    used to double edge counts until it gave up on the whole part)."""
    path = corpus("tangent_holes")
    m = quiet_mesh(path)
    m.validate()
    assert len(m.cad.faces) == 7 and not m.cad.failed


def forked_slit_face() -> bd.Face:
    """A 40 x 40 square whose wire runs out along a slit from (0, 20) to (12, 20) that
    forks there to (22, 26) and (22, 14), and back: a branching crack, which cadquad
    refuses (slit_face's straight slit is meshed as a crack)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.TopAbs import TopAbs_REVERSED
    from OCP.TopoDS import TopoDS_Wire

    at = {k: (x, y) for k, x, y in [("a", 0, 0), ("b", 40, 0), ("c", 40, 40), ("d", 0, 40), ("r", 0, 20)]}
    at.update(f=(12, 20), u=(22, 26), w=(22, 14))
    v = {k: BRepBuilderAPI_MakeVertex(gp_Pnt(x, y, 0)).Vertex() for k, (x, y) in at.items()}
    edge = {
        k: BRepBuilderAPI_MakeEdge(v[k[0]], v[k[1]]).Edge()
        for k in ("ab", "bc", "cd", "dr", "rf", "fu", "fw", "ra")
    }
    builder, wire = BRep_Builder(), TopoDS_Wire()
    builder.MakeWire(wire)
    walk = ["ab", "bc", "cd", "dr", "rf", "fu", "-fu", "fw", "-fw", "-rf", "ra"]
    for k in walk:  # out along the stem, up one branch and back, the other, back home
        e = edge[k.lstrip("-")]
        builder.Add(wire, e.Oriented(TopAbs_REVERSED) if k.startswith("-") else e)
    return bd.Face(BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), wire).Face())


def test_a_face_that_cannot_be_meshed_is_named_and_left_out():
    """A face with a forked slit (a branching crack, refused) beside a plain square: the
    square is meshed, the forked face named in a warning and in ``m.cad.failed``, the mesh
    is valid, and ``strict=True`` raises naming it. (This was slit_face, a crack since,
    and before it horn_plate's cusp faces.)"""
    shape = bd.Compound([forked_slit_face(), (bd.Pos(60, 0, 0) * bd.Rectangle(20, 20)).faces()[0]])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        m = cadquad.mesh(shape, size=2.26)
    lost = [w for w in seen if issubclass(w.category, cadquad.cad.FaceNotMeshedWarning)]
    assert len(lost) == 1 and "face_0:" in str(lost[0].message) and "slits meet" in str(lost[0].message)
    assert [f.split(":")[0] for f in m.cad.failed] == ["face_0"]
    assert "face_0" not in m.cell_sets
    assert m.cad.faces == ("face_1",)
    m.validate()
    with pytest.raises(cadquad.errors.DomainError, match=r"1 of 2 .*\(strict=True\): face_0: .*slits meet"):
        cadquad.cad.mesh_topology(topology(shape), size=2.26, strict=True)


def test_no_face_meshable_is_an_error():
    """The forked slit face alone cannot be meshed: with nothing to return, the error
    names the face and why."""
    with pytest.raises(
        cadquad.errors.DomainError, match=r"1 of 1 planar face\(s\) could not be meshed: face_0: slits meet"
    ):
        cadquad.mesh(forked_slit_face(), size=2.26)


# -- assemblies of touching solids -----------------------------------------------------


def test_assembly_is_meshed_solid_by_solid():
    """stacked_boxes: 5 boxes touching without shared topology. Each solid is meshed on its
    own nodes, with sets per solid; their nodes coincide where they touch, which validate()
    accepts between solids (it rejected the whole mesh before) but not within one."""
    path = corpus("stacked_boxes")
    m = quiet_mesh(path)
    m.validate()
    assert m.cad.bodies == 5
    solids = [m.point_sets[f"solid_{k}"] for k in range(5)]
    assert sum(len(s) for s in solids) == len(m.points)  # every node in exactly one solid
    assert len(np.unique(np.concatenate(solids))) == len(m.points)
    assert sum(len(m.cell_sets[f"solid_{k}"]) for k in range(5)) == len(m.quads)
    for k in range(5):  # each solid is a closed box: watertight on its own
        q = m.quads[m.cell_sets[f"solid_{k}"]]
        sides = np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
        assert (np.unique(sides, axis=0, return_counts=True)[1] == 2).all()
    # The boxes touch: some nodes of different solids coincide (what validate() now allows).
    key = np.round(m.points / (1e-9 * np.ptp(m.points)), 0)
    assert len(np.unique(key, axis=0)) < len(m.points)
    # Within one solid coincident nodes are still refused: one quad of solid 0 moved onto a
    # copy of its first node.
    q0 = m.cell_sets["solid_0"][0]
    quads = m.quads.copy()
    quads[q0, 0] = len(m.points)
    copy = m.points[m.quads[q0, 0]][None]
    sets = dict(m.point_sets, solid_0=np.append(m.point_sets["solid_0"], len(m.points)))
    bad = replace(m, points=np.concatenate([m.points, copy]), quads=quads, point_sets=sets)
    with pytest.raises(cadquad.errors.InvalidMeshError, match=r"coincide"):
        bad.validate()


def test_a_face_whose_pieces_stay_too_long_is_divided_finer_not_the_part_lost():
    """lead_frame at size 0.327: its die-pad face (168 edges, 8 holes) kept interior edges
    of 0.3449 at the holes' corners (the nodes that would have split them hid boundary
    segments), and the part-wide size check then raised for the whole part. The face's
    edges near them are now divided finer, as for a missed segment: every planar face is
    meshed, valid, within the size."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cadquad.cad.NonPlanarFaceWarning)
        warnings.simplefilter("error", cadquad.cad.FaceNotMeshedWarning)
        m = cadquad.mesh(corpus("lead_frame"), size=0.327)
    m.validate()
    assert len(m.cad.faces) == 94 and not m.cad.failed
    xyz = m.points[m.quads]
    assert np.linalg.norm(np.roll(xyz, -1, axis=1) - xyz, axis=-1).max() <= 0.327 * (1 + 1e-9)
