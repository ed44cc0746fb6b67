"""Filleted angle bracket exported as B-splines: flat and curved faces all B_SPLINE_SURFACE.

An L profile (base 50 x 8 mm, upright 8 x 40 mm, in the XZ plane) extruded 36 mm along y
(centred); the inside corner filleted R6 and the outside corner R14, both free ends of the
legs chamfered 2 mm. A Ø9 mm hole goes through the base at x = 32 and a 12 x 6 mm slot
through the upright at z = 26. Then every surface is converted to a B-spline (OpenCascade's
BRepBuilderAPI_NurbsConvert): the flat faces become flat B-spline surfaces, the fillets
and hole walls curved ones, so only the flatness test tells them apart.

Exercises: flat faces stored as B-spline surfaces next to curved B-spline faces.
Regenerate with ``python nurbs_bracket.py``; it writes ``nurbs_bracket.step`` here.
"""

from _corpus import nurbs, strip, write_step
from build123d import (
    Axis,
    Cylinder,
    Plane,
    Polyline,
    Pos,
    Rot,
    SlotOverall,
    chamfer,
    extrude,
    fillet,
    make_face,
)

BASE, UPRIGHT, T, DEPTH = 50.0, 40.0, 8.0, 36.0

corners = [(0, 0), (BASE, 0), (BASE, T), (T, T), (T, UPRIGHT), (0, UPRIGHT)]
bracket = strip(make_face(Plane.XZ * Polyline(*corners, close=True)), DEPTH)
ys = bracket.edges().filter_by(Axis.Y)
bracket = fillet(
    ys.filter_by_position(Axis.X, T - 0.1, T + 0.1).filter_by_position(Axis.Z, T - 0.1, T + 0.1), 6.0
)
bracket = fillet(
    bracket.edges()
    .filter_by(Axis.Y)
    .filter_by_position(Axis.X, -0.1, 0.1)
    .filter_by_position(Axis.Z, -0.1, 0.1),
    14.0,
)
ends = bracket.edges().filter_by(Axis.Y)
bracket = chamfer(
    ends.filter_by_position(Axis.X, BASE - 0.1, BASE + 0.1).filter_by_position(Axis.Z, T - 0.1, T + 0.1), 2.0
)
ends = bracket.edges().filter_by(Axis.Y)
bracket = chamfer(
    ends.filter_by_position(Axis.X, T - 0.1, T + 0.1).filter_by_position(
        Axis.Z, UPRIGHT - 0.1, UPRIGHT + 0.1
    ),
    2.0,
)
bracket -= Pos(32, 0, T / 2) * Cylinder(4.5, 2 * T)
bracket -= Pos(-T / 2, 0, 26) * Rot(0, 90, 0) * extrude(SlotOverall(12, 6), 2 * T)
part = nurbs(bracket)

if __name__ == "__main__":
    write_step(part, __file__, "nurbs_bracket")
