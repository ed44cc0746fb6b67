"""A stepped block with a grid of stepped pockets, all planar (a machined fixture plate).

An 80 x 60 mm block in three steps: the full footprint to z = 10, a 60 x 60 mm tier
(x = -30 .. 30) to z = 16 and a 40 x 40 mm tier to z = 20. The lowest step's two 10 mm ledges (x = +-30 .. 40) carry four 6 x
6 mm pockets each, 4 mm deep, at a 13 mm pitch along y; the middle tier's two ledges
(x = +-20 .. 30) three 8 x 8 mm pockets each, 3 mm deep, at y = 0 and +-20, each with a
4 x 4 mm pocket 2 mm deeper in its floor (pockets in pockets); the top tier one 16 x 10 mm
pocket, 5 mm deep. Every face is planar.

Exercises: a many-face part (over 100 planar faces), faces with many inner loops and
pocket floors at several depths.
Regenerate with ``python pocketed_block.py``; it writes ``pocketed_block.step`` here.
"""

from _corpus import write_step
from build123d import Box, Pos

part = Pos(0, 0, 5) * Box(80, 60, 10) + Pos(0, 0, 13) * Box(60, 60, 6) + Pos(0, 0, 18) * Box(40, 40, 4)
for x in (-35.0, 35.0):
    for k in range(4):
        part -= Pos(x, (k - 1.5) * 13, 8) * Box(6, 6, 4)
for x in (-25.0, 25.0):
    for y in (-20.0, 0.0, 20.0):
        part -= Pos(x, y, 14.5) * Box(8, 8, 3)
        part -= Pos(x, y, 12) * Box(4, 4, 2)
part -= Pos(0, 0, 17.5) * Box(16, 10, 5)

if __name__ == "__main__":
    write_step(part, __file__, "pocketed_block")
