"""A horn-shaped plate: a crescent whose two arcs meet tangentially in a zero-degree tip.

The outline (in the XY plane) is the part of the disc of radius 30 mm about the origin
outside the disc of radius 26 mm about (0, 4) with x >= 0: an outer arc from (0, -30)
through (30, 0) to (0, 30), an inner arc, tangent to it at (0, 30), back down through
(26, 4) to (0, -22), and a short 8 mm line closing it at x = 0. At (0, 30) the two arcs
meet with zero interior angle (a cusp); the horn is 8 mm wide at its root. A Ø4 mm hole
at (24, -14). Extruded 3 mm (z = 0 .. 3).

Exercises: a zero-degree corner (two tangent arcs meeting, closed by a short line).
Regenerate with ``python horn_plate.py``; it writes ``horn_plate.step`` here.
"""

from _corpus import chained_wire, write_step
from build123d import Circle, Edge, Face, Pos, extrude

R_OUT, R_IN, OFFSET, T = 30.0, 26.0, 4.0, 3.0

outer = Edge.make_three_point_arc((0, -R_OUT), (R_OUT, 0), (0, R_OUT))
inner = Edge.make_three_point_arc((0, R_OUT), (R_IN, OFFSET), (0, OFFSET - R_IN))
root = Edge.make_line((0, OFFSET - R_IN), (0, -R_OUT))
face = Face(chained_wire([outer, inner, root])) - Pos(24, -14) * Circle(2.0)
part = extrude(face, T)

if __name__ == "__main__":
    write_step(part, __file__, "horn_plate")
