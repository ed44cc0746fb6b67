"""Perforated plate with square holes: 48 square cut-outs, every face planar.

A 100 x 70 x 3 mm plate (z = 0 .. 3) with an 8 x 6 grid of holes at an 11 mm pitch,
centred: 6 x 6 mm squares inside, and around them a ring of 4.6 x 4.6 mm squares turned
45 degrees (diamonds). Every face is planar: two large faces with 48 inner loops
each, four walls per hole, four outer walls.

Exercises: a many-face part (about 200 planar faces), a face with many polygonal holes.
Regenerate with ``python perforated_square.py``; it writes ``perforated_square.step`` here.
"""

from _corpus import write_step
from build123d import Pos, Rectangle, Rot, extrude

LENGTH, WIDTH, THICKNESS, HOLE, PITCH, NX, NY = 100.0, 70.0, 3.0, 6.0, 11.0, 8, 6

sketch = Rectangle(LENGTH, WIDTH)
for i in range(NX):
    for j in range(NY):
        outer_ring = i in (0, NX - 1) or j in (0, NY - 1)
        hole = Rot(0, 0, 45) * Rectangle(HOLE / 1.3, HOLE / 1.3) if outer_ring else Rectangle(HOLE, HOLE)
        sketch -= Pos((i - (NX - 1) / 2) * PITCH, (j - (NY - 1) / 2) * PITCH) * hole
part = extrude(sketch, THICKNESS)

if __name__ == "__main__":
    write_step(part, __file__, "perforated_square")
