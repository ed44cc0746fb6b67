"""A plate with tangent holes: a figure-eight cut-out and a hole touching the outline.

A 60 x 40 x 5 mm plate (z = 0 .. 5). Two Ø12 mm holes at (-14, -4) and (-2, -4) touch
at one point (-8, -4): their union is one figure-eight loop that passes that point twice,
with two zero-degree corners of material pointing at it from above and below. A Ø10 mm
hole at (18, 15) touches the plate's top edge (y = 20) at (18, 20), so the top face's
outline pinches there. A plain Ø6 mm hole at (18, -8).

Exercises: zero-degree corners where boundary loops touch themselves or each other.
Regenerate with ``python tangent_holes.py``; it writes ``tangent_holes.step`` here.
"""

from _corpus import write_step
from build123d import Box, Cylinder, Pos

T = 5.0

part = Pos(0, 0, T / 2) * Box(60, 40, T)
for x, y, r in ((-14.0, -4.0, 6.0), (-2.0, -4.0, 6.0), (18.0, 15.0, 5.0), (18.0, -8.0, 3.0)):
    part -= Pos(x, y, T / 2) * Cylinder(r, T)

if __name__ == "__main__":
    write_step(part, __file__, "tangent_holes")
