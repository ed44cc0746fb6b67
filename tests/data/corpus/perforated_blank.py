"""Perforated sheet-metal blank: a 1.5 mm plate with sixty round holes, one solid.

A 120 x 80 x 1.5 mm blank (z = 0 .. 1.5) with its corners rounded R5 and a 10 x 6 grid of
Ø4 mm holes at a 10 mm pitch, centred. The top and bottom faces are planar with 60 inner
loops each (one circle edge per hole); the hole walls and corner rounds are cylinders.

Exercises: a sheet-metal blank with many small cut-outs (many holes in one face).
Regenerate with ``python perforated_blank.py``; it writes ``perforated_blank.step`` here.
"""

from _corpus import write_step
from build123d import Circle, GridLocations, RectangleRounded, extrude

LENGTH, WIDTH, THICKNESS, CORNER_R = 120.0, 80.0, 1.5, 5.0
HOLE_D, PITCH, COLUMNS, ROWS = 4.0, 10.0, 10, 6

sketch = RectangleRounded(LENGTH, WIDTH, CORNER_R)
for loc in GridLocations(PITCH, PITCH, COLUMNS, ROWS):
    sketch -= loc * Circle(HOLE_D / 2)
part = extrude(sketch, THICKNESS)

if __name__ == "__main__":
    write_step(part, __file__, "perforated_blank")
