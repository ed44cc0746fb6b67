"""Flat pattern of a sheet-metal tray: one bare planar face (no solid) with many inner loops.

A cross-shaped blank: a 60 x 40 mm base with four 15 mm flanges (the flanges on the long
sides 60 wide, on the short sides 40 wide), so the outline has four square 15 x 15 mm
corner cut-outs, and a Ø2 mm bend-relief circle centred on each of their inner corners
turns the outline's reflex corners into small concave arcs. The base has a 4 x 3
grid of Ø3 mm holes and a 20 x 8 mm window with R2 corners; each flange has two 8 x 3 mm
rounded slots (half circles tangent to the straight sides). Corners of the flanges are
cut at 45 degrees (2 mm chamfers).

Exercises: a single face with many inner loops of mixed shapes (a blank as CAM exports it).
Regenerate with ``python flat_pattern.py``; it writes ``flat_pattern.step`` here.
"""

from _corpus import write_step
from build123d import Circle, GridLocations, Pos, Rectangle, RectangleRounded, Rot, SlotOverall, chamfer

BASE_L, BASE_W, FLANGE, RELIEF_D = 60.0, 40.0, 15.0, 2.0

sketch = Rectangle(BASE_L, BASE_W + 2 * FLANGE) + Rectangle(BASE_L + 2 * FLANGE, BASE_W)
outer_corners = [v for v in sketch.vertices() if abs(v.X) > BASE_L / 2 + 1 or abs(v.Y) > BASE_W / 2 + 1]
sketch = chamfer(outer_corners, 2.0)
for sx in (-1, 1):
    for sy in (-1, 1):
        sketch -= Pos(sx * BASE_L / 2, sy * BASE_W / 2) * Circle(RELIEF_D / 2)
for loc in GridLocations(12.0, 10.0, 4, 3):
    sketch -= Pos(-10, 0) * loc * Circle(1.5)
sketch -= Pos(19, 0) * Rot(0, 0, 90) * RectangleRounded(20, 8, 2)
for s in (-1, 1):
    for t in (-1, 1):
        sketch -= Pos(t * 15, s * (BASE_W / 2 + FLANGE / 2)) * SlotOverall(8, 3)
        sketch -= Pos(s * (BASE_L / 2 + FLANGE / 2), t * 10) * Rot(0, 0, 90) * SlotOverall(8, 3)
part = sketch.face()

if __name__ == "__main__":
    write_step(part, __file__, "flat_pattern")
