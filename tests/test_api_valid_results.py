"""mesh() never returns a mesh that validate() rejects: it is valid, or a clear error names the face."""

import pytest

import cadquad
from cadquad.errors import CadquadError

bd = pytest.importorskip("build123d")


def _horn():
    """Between two internally tangent circles: two zero-degree corners where they meet,
    (10, 0), and where the small one meets the diameter, (0, 0)."""
    big = bd.CenterArc((0, 0), 10, 0, 180).edge()
    line = bd.Edge.make_line((-10, 0), (0, 0))
    small = bd.CenterArc((5, 0), 5, 180, -180).edge()
    return bd.Face(bd.Wire([big, line, small]))


def _cusp():
    """A quarter disc cut from a square: the arc meets the bottom side tangentially."""
    return bd.Face(
        bd.Wire(
            [
                bd.Edge.make_line((0, 0), (10, 0)),
                bd.Edge.make_line((10, 0), (10, 10)),
                bd.RadiusArc((10, 10), (0, 0), 10),
            ]
        )
    )


@pytest.mark.parametrize("make", [_horn, _cusp], ids=["horn", "cusp"])
@pytest.mark.parametrize("size", [2.0, 1.0, 0.5, 0.25])
def test_zero_degree_corners_give_a_valid_mesh_or_name_the_face(make, size):
    """The horn at size 2 came back with two quads inverted about the face's normal."""
    try:
        m = cadquad.mesh(make(), size=size)
    except CadquadError as exc:
        assert "face_0" in str(exc)
        return
    m.validate()


def _face_with_a_vertex_off_its_edges(dx: float, tol: float):
    """A 100 x 60 rectangle whose corner (100, 60) sits (dx, dx) off its two lines, with
    that vertex's tolerance ``tol``: what real STEP files hold (vertex tolerance 1e-7)."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    face = bd.Face(bd.Polyline((0, 0), (100, 0), (100, 60), (0, 60), close=True))
    builder, explorer, moved = BRep_Builder(), TopExp_Explorer(face.wrapped, TopAbs_VERTEX), set()
    while explorer.More():
        v = TopoDS.Vertex(explorer.Current())
        p = BRep_Tool.Pnt_s(v)
        if abs(p.X() - 100) < 1e-9 and abs(p.Y() - 60) < 1e-9 and v.TShape() not in moved:
            builder.UpdateVertex(v, gp_Pnt(p.X() + dx, p.Y() + dx, p.Z()), tol)
            moved.add(v.TShape())
        explorer.Next()
    return face


@pytest.mark.parametrize("size", [10.0, 7.0])
def test_checks_allow_the_shapes_own_tolerance(size):
    """The kernel's area (over its curves) and the mesh's (over the vertices) differ by
    about tolerance x perimeter: 8e-10 of the area here, which failed the area check; and
    an edge ending at the vertex is up to its tolerance longer than size, which failed
    the size check when size divides the sides exactly."""
    face = _face_with_a_vertex_off_its_edges(5e-7, 1e-6)
    m = cadquad.mesh(face, size=size)
    assert abs(m.area - face.area) > 1e-10 * face.area  # the discrepancy is really there
    m.validate()
    assert m.cad.area_slack[0] >= 1e-6 * 320  # tolerance x perimeter
