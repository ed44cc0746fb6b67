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
