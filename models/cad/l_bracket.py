"""L-bracket: an L profile (legs 60 and 40 mm, 8 mm thick) extruded 30 mm, with a square hole.

The profile lies in the XZ plane: a 60 mm base leg along +x (z = 0..8) and a 40 mm upright leg
along +z (x = 0..8); it is extruded 15 mm either side of y = 0. A 12 x 12 mm square hole goes
through the base leg, centred at (x, y) = (34, 0). Every face is planar (12 faces): the base
leg's top and bottom faces carry a square inner loop, and the side faces are non-convex L shapes.

Regenerate with ``python models/cad/l_bracket.py``; it writes ``l_bracket.step`` here.
"""

from pathlib import Path

from build123d import Box, Plane, Polyline, Pos, export_step, extrude, make_face

BASE, UPRIGHT, THICKNESS, DEPTH = 60.0, 40.0, 8.0, 30.0
HOLE_SIZE, HOLE_X = 12.0, 34.0

corners = [(0, 0), (BASE, 0), (BASE, THICKNESS), (THICKNESS, THICKNESS), (THICKNESS, UPRIGHT), (0, UPRIGHT)]
profile = make_face(Plane.XZ * Polyline(*corners, close=True))
bracket = extrude(profile, DEPTH / 2, both=True)
part = bracket - Pos(HOLE_X, 0, THICKNESS / 2) * Box(HOLE_SIZE, HOLE_SIZE, THICKNESS)
part.label = "l_bracket"

if __name__ == "__main__":
    export_step(part, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
