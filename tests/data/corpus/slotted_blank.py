"""Slotted sheet-metal blank: a 2 mm plate with rounded slots and windows, one solid.

A 150 x 60 x 2 mm plate (z = 0 .. 2). Cut through it: eight 12 x 3 mm rounded slots
(straight sides joined by tangent half circles) along x at x = -60 .. -25, eight more
along y at x = 25 .. 60, four slots at 45 degrees around the centre, and six 8 x 5 mm
rectangular windows with R1 corners (tangent arcs meeting lines) in two rows at
y = +-18. Each long side has three 6 x 2 mm notches.

Exercises: a sheet-metal blank with many small cut-outs of mixed shapes.
Regenerate with ``python slotted_blank.py``; it writes ``slotted_blank.step`` here.
"""

from _corpus import write_step
from build123d import Pos, Rectangle, RectangleRounded, Rot, SlotOverall, extrude

LENGTH, WIDTH, THICKNESS = 150.0, 60.0, 2.0
SLOT_L, SLOT_W = 12.0, 3.0

sketch = Rectangle(LENGTH, WIDTH)
for k in range(8):
    sketch -= Pos(-60 + 5 * k, 12 * (k % 2) - 6) * SlotOverall(SLOT_L, SLOT_W)
    sketch -= Pos(25 + 5 * k, 12 * (k % 2) - 6) * Rot(0, 0, 90) * SlotOverall(SLOT_L, SLOT_W)
for k in range(4):
    sketch -= Rot(0, 0, 45 + 90 * k) * Pos(10, 0) * SlotOverall(SLOT_L, SLOT_W)
for x in (-12.0, 0.0, 12.0):
    for y in (-18.0, 18.0):
        sketch -= Pos(x, y) * RectangleRounded(8.0, 5.0, 1.0)
    for y in (-WIDTH / 2, WIDTH / 2):
        sketch -= Pos(x * 4, y) * Rectangle(6.0, 4.0)
part = extrude(sketch, THICKNESS)

if __name__ == "__main__":
    write_step(part, __file__, "slotted_blank")
