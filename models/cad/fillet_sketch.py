"""Filleted sketch: one planar face, an 80 x 50 mm rectangle with its four corners filleted (radius 8 mm).

The face, in the XY plane and centred on the origin, has a circular hole of diameter 16 mm centred
at (-18, 6) and a concave semicircular bite of radius 10 mm centred on the middle of the right
(x = +40) side. Its outer loop has 5 lines, 4 convex fillet arcs and 1 concave arc; the hole is a
single full-circle edge. Exported as a bare face (no solid).

Regenerate with ``python models/cad/fillet_sketch.py``; it writes ``fillet_sketch.step`` here.
"""

from pathlib import Path

from build123d import Circle, Pos, Rectangle, export_step, fillet

WIDTH, HEIGHT, FILLET_RADIUS = 80.0, 50.0, 8.0
HOLE_DIAMETER, HOLE_CENTRE = 16.0, (-18.0, 6.0)
BITE_RADIUS = 10.0

rectangle = Rectangle(WIDTH, HEIGHT)
sketch = fillet(rectangle.vertices(), FILLET_RADIUS)
sketch -= Pos(*HOLE_CENTRE) * Circle(HOLE_DIAMETER / 2)
sketch -= Pos(WIDTH / 2, 0) * Circle(BITE_RADIUS)
face = sketch.face()
face.label = "fillet_sketch"

if __name__ == "__main__":
    export_step(face, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
