"""A plate whose corner is cut by an arc tangent to its bottom edge: a zero-degree tip.

The outline (XY plane): (0, 0) -> (60, 0) -> (60, 30) -> (10, 30) -> (10, 10), then a
quarter arc of radius 10 mm about (0, 10) back down to (0, 0), where it meets the bottom
edge tangentially: the interior angle there is zero (a fillet that meets a line the wrong
way round, as a tangent relief cut leaves it). A Ø8 mm hole at (38, 15) and a 12 x 5 mm
rounded slot along x at (24, 20). Extruded 6 mm (z = 0 .. 6): the top and
bottom faces carry the cusp, and the cylinder of the arc meets the bottom wall along a
tangent edge.

Exercises: a zero-degree corner where a fillet arc meets a line tangentially.
Regenerate with ``python fillet_cusp_plate.py``; it writes ``fillet_cusp_plate.step`` here.
"""

from _corpus import chained_wire, write_step
from build123d import Circle, Edge, Face, Pos, SlotOverall, extrude

R, T = 10.0, 6.0

edges = [
    Edge.make_line((0, 0), (60, 0)),
    Edge.make_line((60, 0), (60, 30)),
    Edge.make_line((60, 30), (10, 30)),
    Edge.make_line((10, 30), (10, R)),
    Edge.make_three_point_arc((10, R), (R * 0.5**0.5, R - R * 0.5**0.5), (0, 0)),
]
face = Face(chained_wire(edges)) - Pos(38, 15) * Circle(4.0) - Pos(24, 20) * SlotOverall(12, 5)
part = extrude(face, T)

if __name__ == "__main__":
    write_step(part, __file__, "fillet_cusp_plate")
