"""Plate with holes exported as B-splines: every face a B_SPLINE_SURFACE, none a PLANE.

An 80 x 50 x 6 mm plate (z = 0 .. 6) with four Ø8 mm holes at (+-30, +-17), a Ø20 mm
bore at (8, 0) and a 16 x 8 mm rectangular window centred at (-14, 0). Every surface and curve is then converted to a B-spline (OpenCascade's
BRepBuilderAPI_NurbsConvert), as exports from some CAD systems and translators deliver
parts: the flat faces are degree-1 B-spline surfaces, flat to rounding, and the hole walls
are rational B-spline cylinders.

Exercises: flat faces stored as B-spline surfaces (issue 15: refused as non-planar today).
Regenerate with ``python nurbs_plate_holes.py``; it writes ``nurbs_plate_holes.step`` here.
"""

from _corpus import nurbs, write_step
from build123d import Box, Cylinder, Pos

LENGTH, WIDTH, THICKNESS = 80.0, 50.0, 6.0

plate = Pos(0, 0, THICKNESS / 2) * Box(LENGTH, WIDTH, THICKNESS)
for x in (-30.0, 30.0):
    for y in (-17.0, 17.0):
        plate -= Pos(x, y, THICKNESS / 2) * Cylinder(4.0, THICKNESS)
plate -= Pos(8, 0, THICKNESS / 2) * Cylinder(10.0, THICKNESS)
plate -= Pos(-14, 0, THICKNESS / 2) * Box(16.0, 8.0, THICKNESS)
part = nurbs(plate)

if __name__ == "__main__":
    write_step(part, __file__, "nurbs_plate_holes")
