"""A hollow-ground scraper blade: its cross-section ends in a zero-degree cutting edge.

The cross-section (XY plane) is 3 mm thick and 40 mm wide: the flat back along y = 0 from
(0, 0) to (40, 0), the heel up to (40, 3), the top back to (15.20, 3), then the hollow
grind: an arc of radius 40 mm about (0, 40) down to the edge at (0, 0), where it meets the
flat back tangentially (interior angle zero). Extruded 50 mm along z, with two Ø4 mm
holes through the blade at x = 30, z = 12 and 38 (holes in the flat faces near a
tangent edge). The side faces carry the cusp; the ground cylinder meets the back face
along a tangent edge.

Exercises: a zero-degree corner (an arc meeting a line tangentially) in thin faces.
Regenerate with ``python blade_hollow_grind.py``; it writes ``blade_hollow_grind.step`` here.
"""

import math

from _corpus import chained_wire, write_step
from build123d import Cylinder, Edge, Face, Pos, Rot, extrude

WIDTH, T, R, LENGTH = 40.0, 3.0, 40.0, 50.0

x1 = math.sqrt(2 * R * T - T * T)  # where the grind's arc reaches the top face
mid = math.radians(-90 + math.degrees(math.asin(x1 / R)) / 2)  # halfway along the arc
edges = [
    Edge.make_line((0, 0), (WIDTH, 0)),
    Edge.make_line((WIDTH, 0), (WIDTH, T)),
    Edge.make_line((WIDTH, T), (x1, T)),
    Edge.make_three_point_arc((x1, T), (R * math.cos(mid), R + R * math.sin(mid)), (0, 0)),
]
part = extrude(Face(chained_wire(edges)), LENGTH)
for z in (12.0, 38.0):
    part -= Pos(30, T / 2, z) * Rot(90, 0, 0) * Cylinder(2.0, 2 * T)

if __name__ == "__main__":
    write_step(part, __file__, "blade_hollow_grind")
