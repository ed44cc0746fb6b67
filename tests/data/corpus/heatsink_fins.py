"""Extruded aluminium heat sink: a base with 20 fins and a mounting groove, all planar.

A 68 x 50 mm base, 5 mm thick (z = 0 .. 5), with twenty fins 1.2 mm thick and 22 mm tall
(z = 5 .. 27) at a 3.1 mm pitch along x, each fin's top edges chamfered 0.3 mm, running
the full 50 mm along y. A 10 mm wide, 2 mm deep groove runs along x under the base (for
a clip), and each end of the base has a 3 mm wide, 3 mm deep mounting step. Every face is planar.

Exercises: a many-face part (well over 100 planar faces), long thin faces between fins.
Regenerate with ``python heatsink_fins.py``; it writes ``heatsink_fins.step`` here.
"""

from _corpus import write_step
from build123d import Axis, Box, Pos, chamfer

LENGTH, DEPTH, BASE_T = 68.0, 50.0, 5.0
FINS, FIN_T, FIN_H, PITCH, TOP_CHAMFER = 20, 1.2, 22.0, 3.1, 0.3

part = Pos(0, 0, BASE_T / 2) * Box(LENGTH, DEPTH, BASE_T)
for k in range(FINS):
    fin = Pos((k - (FINS - 1) / 2) * PITCH, 0, BASE_T + FIN_H / 2) * Box(FIN_T, DEPTH, FIN_H)
    fin = chamfer(fin.edges().filter_by(Axis.Y).group_by(Axis.Z)[-1], TOP_CHAMFER)
    part += fin
part -= Pos(0, 0, 1.0) * Box(LENGTH, 10.0, 2.0)
for x in (-LENGTH / 2, LENGTH / 2):
    part -= Pos(x, 0, BASE_T) * Box(6.0, DEPTH, 6.0)

if __name__ == "__main__":
    write_step(part, __file__, "heatsink_fins")
