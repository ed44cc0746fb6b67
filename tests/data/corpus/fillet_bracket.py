"""A machined angle bracket with fillets, chamfers, holes and a triangular rib, one solid.

An L profile in the XZ plane (base 70 x 10 mm along +x, upright 10 x 50 mm along +z)
extruded 40 mm along y (centred); the inside corner filleted R5, the outside corner R15.
A triangular stiffening rib, 8 mm thick, at y = 0 joins base and upright, its slanted
edge running from (x, z) = (10, 38) down to (48, 10). The
base has two Ø9 mm counterbored holes (Ø15, 4 mm deep) at x = 55, y = +-12; the upright
two Ø8 mm holes at z = 35, y = +-12. The free edges of both legs are chamfered 1.5 mm.

Exercises: an ordinary machined part; planar faces bounded by lines, arcs and tangent
fillet edges, a rib face with a concave corner.
Regenerate with ``python fillet_bracket.py``; it writes ``fillet_bracket.step`` here.
"""

from _corpus import strip, write_step
from build123d import Axis, Cylinder, Plane, Polyline, Pos, Rot, chamfer, fillet, make_face

BASE, UPRIGHT, T, DEPTH, RIB_T = 70.0, 50.0, 10.0, 40.0, 8.0

profile = [(0, 0), (BASE, 0), (BASE, T), (T, T), (T, UPRIGHT), (0, UPRIGHT)]
part = strip(make_face(Plane.XZ * Polyline(*profile, close=True)), DEPTH)
along_y = part.edges().filter_by(Axis.Y)
part = chamfer(
    along_y.filter_by_position(Axis.X, BASE - 0.1, BASE + 0.1).filter_by_position(Axis.Z, T - 0.1, T + 0.1),
    1.5,
)
along_y = part.edges().filter_by(Axis.Y)
part = chamfer(
    along_y.filter_by_position(Axis.X, T - 0.1, T + 0.1).filter_by_position(
        Axis.Z, UPRIGHT - 0.1, UPRIGHT + 0.1
    ),
    1.5,
)
along_y = part.edges().filter_by(Axis.Y)
part = fillet(along_y.filter_by_position(Axis.X, -0.1, 0.1).filter_by_position(Axis.Z, -0.1, 0.1), 15.0)
rib = strip(make_face(Plane.XZ * Polyline((T - 1, T - 1), (48, T - 1), (T - 1, 38), close=True)), RIB_T)
part += rib
along_y = part.edges().filter_by(Axis.Y)
inside = along_y.filter_by_position(Axis.X, T - 0.1, T + 0.1).filter_by_position(Axis.Z, T - 0.1, T + 0.1)
part = fillet(inside, 5.0)
for y in (-12.0, 12.0):
    part -= Pos(55, y, T / 2) * Cylinder(4.5, T)
    part -= Pos(55, y, T - 2) * Cylinder(7.5, 4)
    part -= Pos(T / 2, y, 35) * Rot(0, 90, 0) * Cylinder(4.0, T)

if __name__ == "__main__":
    write_step(part, __file__, "fillet_bracket")
