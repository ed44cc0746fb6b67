"""Louvred sheet-metal panel: a 1 mm plate with six lanced louvres, one solid, all planar.

A 100 x 60 x 1 mm panel (z = 0 .. 1) with two columns of three louvres. Each louvre is a
30 x 4 mm opening with a lip: a 30 x 4.6 x 1 mm blade hinged at the opening's lower long
edge (y side towards -y), tilted up 25 degrees about an axis along x at mid-thickness, its
root buried 0.6 mm in the panel. The blade's slanted faces meet the panel's top and
bottom faces along the hinge; the opening's walls are small planar faces.

Exercises: a sheet-metal panel with many small cut-outs and slanted planar faces meeting
at shallow angles.
Regenerate with ``python louvre_panel.py``; it writes ``louvre_panel.step`` here.
"""

from _corpus import write_step
from build123d import Axis, Box, Pos

LENGTH, WIDTH, THICKNESS = 100.0, 60.0, 1.0
OPEN_L, OPEN_W, BLADE_W, ROOT, TILT = 30.0, 4.0, 4.6, 0.6, 25.0

part = Pos(0, 0, THICKNESS / 2) * Box(LENGTH, WIDTH, THICKNESS)
for x in (-25.0, 25.0):
    for y in (-18.0, 0.0, 18.0):
        part -= Pos(x, y, THICKNESS / 2) * Box(OPEN_L, OPEN_W, THICKNESS)
        hinge_y = y - OPEN_W / 2
        blade = Pos(0, BLADE_W / 2 - ROOT, 0) * Box(OPEN_L, BLADE_W, THICKNESS)
        blade = blade.rotate(Axis.X, TILT)
        part += Pos(x, hinge_y, THICKNESS / 2) * blade

if __name__ == "__main__":
    write_step(part, __file__, "louvre_panel")
