"""Extruded heat sink exported as B-splines: 40 flat faces, every one a B_SPLINE_SURFACE.

A 40 x 30 mm base, 4 mm thick (z = 0 .. 4), carrying nine fins 1.6 mm thick and 16 mm
tall (z = 4 .. 20) at a 4.4 mm pitch along x, running the full 30 mm along y; the profile
(in the XZ plane) is extruded along y. Two Ø3.4 mm mounting holes go through the base
between the outer fins at y = 0. Then every surface is converted to a B-spline
(OpenCascade's BRepBuilderAPI_NurbsConvert), as the issue's exported files had them: 40
flat B-spline faces and two curved ones, no face typed PLANE.

Exercises: many flat faces stored as B-spline surfaces (issue 15: three real files had
37-72 such faces and no PLANE).
Regenerate with ``python nurbs_heatsink.py``; it writes ``nurbs_heatsink.step`` here.
"""

from _corpus import nurbs, write_step
from build123d import Box, Cylinder, Pos

LENGTH, DEPTH, BASE_T = 40.0, 30.0, 4.0
FINS, FIN_T, FIN_H, PITCH = 9, 1.6, 16.0, 4.4

sink = Pos(0, 0, BASE_T / 2) * Box(LENGTH, DEPTH, BASE_T)
for k in range(FINS):
    sink += Pos((k - (FINS - 1) / 2) * PITCH, 0, BASE_T + FIN_H / 2) * Box(FIN_T, DEPTH, FIN_H)
for x in (-(FINS - 2) / 2 * PITCH, (FINS - 2) / 2 * PITCH):
    sink -= Pos(x, 0, BASE_T / 2) * Cylinder(1.7, BASE_T)
part = nurbs(sink)

if __name__ == "__main__":
    write_step(part, __file__, "nurbs_heatsink")
