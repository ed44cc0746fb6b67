"""Bolted joint: two plates, a hex bolt, a washer and a hex nut, five touching solids.

Two 60 x 40 mm plates, 8 and 6 mm thick, stacked (z = 0 .. 8 and 8 .. 14), each with a
Ø11 mm clearance hole at the centre and two Ø6 mm dowel holes at x = +-22. An M10 bolt: a
hexagonal head 16 mm across flats, 6.4 mm tall, sitting on the upper plate's top face
(z = 14 .. 20.4), with a Ø10 mm shank running down to z = -12 (it passes the clearance
holes without touching). Under the lower plate a washer (Ø20 / Ø10.5 mm, 2 mm thick,
z = -2 .. 0) and a hex nut (16 mm across flats, 8 mm tall, z = -10 .. -2) with a Ø10 mm
bore that the shank fills exactly (coincident cylinders). Each part its own solid: the
contacts are coincident planar faces with no shared topology.

Exercises: an assembly of touching solids (a bolt-and-plate stack).
Regenerate with ``python bolt_plate_stack.py``; it writes ``bolt_plate_stack.step`` here.
"""

from _corpus import write_step
from build123d import Box, Compound, Cylinder, Pos, RegularPolygon, extrude

ACROSS_FLATS = 16.0
hex_radius = ACROSS_FLATS / 3**0.5  # corner radius of the hexagon


def plate(z0, thickness):
    p = Pos(0, 0, z0 + thickness / 2) * Box(60, 40, thickness)
    p -= Pos(0, 0, z0 + thickness / 2) * Cylinder(5.5, thickness)
    for x in (-22.0, 22.0):
        p -= Pos(x, 0, z0 + thickness / 2) * Cylinder(3.0, thickness)
    return p


head = Pos(0, 0, 14) * extrude(RegularPolygon(hex_radius, 6), 6.4)
bolt = head + Pos(0, 0, 1) * Cylinder(5.0, 26)  # z = -12 .. 14
washer = Pos(0, 0, -1) * (Cylinder(10.0, 2) - Cylinder(5.25, 2))
nut = Pos(0, 0, -10) * extrude(RegularPolygon(hex_radius, 6), 8) - Pos(0, 0, -6) * Cylinder(5.0, 8)
parts = {"upper_plate": plate(8, 6), "lower_plate": plate(0, 8), "bolt": bolt, "washer": washer, "nut": nut}
for name, solid in parts.items():
    solid.label = name
part = Compound(children=list(parts.values()))

if __name__ == "__main__":
    write_step(part, __file__, "bolt_plate_stack")
