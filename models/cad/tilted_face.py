"""Tilted face: one planar L-shaped face with a round hole, placed in a tilted plane.

In its own plane the outline is an L: a 60 x 40 mm box with the 40 x 20 mm corner at
x = 20..60, y = 20..40 removed (legs 20 mm wide), with a hole of diameter 10 mm centred at
(10, 10). The face is then rotated 30 deg about the global X axis, then 20 deg about the global
Z axis, and moved so its local origin lands at (10, -5, 20); its normal is not parallel to any
axis. Exported as a bare face (no solid).

Regenerate with ``python models/cad/tilted_face.py``; it writes ``tilted_face.step`` here.
"""

from pathlib import Path

from build123d import Circle, Polyline, Pos, Rot, export_step, make_face

corners = [(0, 0), (60, 0), (60, 20), (20, 20), (20, 40), (0, 40)]
HOLE_DIAMETER, HOLE_CENTRE = 10.0, (10.0, 10.0)
ORIGIN, TILT_X, TURN_Z = (10.0, -5.0, 20.0), 30.0, 20.0

flat = make_face(Polyline(*corners, close=True)) - Pos(*HOLE_CENTRE) * Circle(HOLE_DIAMETER / 2)
face = (Pos(*ORIGIN) * Rot(Z=TURN_Z) * Rot(X=TILT_X) * flat).face()
face.label = "tilted_face"

if __name__ == "__main__":
    export_step(face, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
