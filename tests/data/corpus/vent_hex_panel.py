"""Ventilation panel: a 1.5 mm sheet with a honeycomb of 26 hexagonal holes, one solid, all planar.

A 90 x 60 x 1.5 mm panel (z = 0 .. 1.5), corners chamfered 4 mm, with hexagonal holes 7 mm
across flats on a honeycomb: rows at y = 0, +-8.4, +-16.8 holding 6, 5, 6, 5, ... holes at
a 9.7 mm pitch, odd rows offset half a pitch. Every face is planar: two large faces with
26 hexagonal inner loops each, six walls per hole, the outline's eight walls.

Exercises: a many-face part (over 160 planar faces), a sheet-metal blank with many cut-outs.
Regenerate with ``python vent_hex_panel.py``; it writes ``vent_hex_panel.step`` here.
"""

import math

from _corpus import write_step
from build123d import Polygon, Pos, RegularPolygon, extrude

LENGTH, WIDTH, THICKNESS, CORNER = 90.0, 60.0, 1.5, 4.0
ACROSS_FLATS, PITCH, ROW_STEP = 7.0, 9.7, 8.4

h, w, c = LENGTH / 2, WIDTH / 2, CORNER
sketch = Polygon(
    (-h + c, -w),
    (h - c, -w),
    (h, -w + c),
    (h, w - c),
    (h - c, w),
    (-h + c, w),
    (-h, w - c),
    (-h, -w + c),
    align=None,
)
radius = ACROSS_FLATS / 2 / math.cos(math.pi / 6)  # the hexagon's corner radius
for row in range(-2, 3):
    count = 6 if row % 2 == 0 else 5
    for k in range(count):
        x = (k - (count - 1) / 2) * PITCH
        sketch -= Pos(x, row * ROW_STEP) * RegularPolygon(radius, 6, major_radius=True, rotation=30)
part = extrude(sketch, THICKNESS)

if __name__ == "__main__":
    write_step(part, __file__, "vent_hex_panel")
