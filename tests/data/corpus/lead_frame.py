"""Lead frame for a 24-lead package: a 0.2 mm copper sheet, one solid.

A 16 x 16 mm frame (the outer rail 1.5 mm wide) holds a 5 x 5 mm die paddle on four
0.4 mm tie bars along the diagonals, and 24 fingers (six per side, pitch 1.0 mm, 0.4 mm
wide) run from the rail towards the paddle, each ending 1.0 mm short of it in a half
circle (two lines joined by a tangent arc) and joined to the rail by R0.2 fillets
(concave arcs tangent to the finger and to the rail's inner edge). The rail carries four
Ø1.2 mm tooling holes. The top and bottom faces are one face each with a single complex
loop (a few hundred edges) plus the holes; the side walls are small planar strips and
cylinders.

Exercises: a sheet-metal blank with many small features, tangent arcs meeting lines,
long thin fingers.
Regenerate with ``python lead_frame.py``; it writes ``lead_frame.step`` here.
"""

import math

from _corpus import write_step
from build123d import Circle, Pos, Rectangle, Rot, extrude, fillet

OUTER, RAIL, PADDLE, TIE = 16.0, 1.5, 5.0, 0.4
PITCH, FINGER_W, PER_SIDE, GAP, ROOT_R, THICKNESS = 1.0, 0.4, 6, 1.0, 0.2, 0.2
HOLE_D = 1.2

inner = OUTER / 2 - RAIL  # the rail's inner edge
sketch = Rectangle(OUTER, OUTER) - Rectangle(2 * inner, 2 * inner)
sketch += Rectangle(PADDLE, PADDLE)
tie_len = math.sqrt(2) * (inner - PADDLE / 2) + 2 * TIE
for quarter in range(4):
    mid = (inner + PADDLE / 2) / 2
    sketch += Rot(0, 0, 45 + 90 * quarter) * Pos(math.sqrt(2) * mid, 0) * Rectangle(tie_len, TIE)
    tip = PADDLE / 2 + GAP  # where the finger's half circle ends
    straight = inner - tip - FINGER_W / 2
    for k in range(PER_SIDE):
        y = (k - (PER_SIDE - 1) / 2) * PITCH
        finger = Pos(inner - straight / 2 + 0.05, y) * Rectangle(straight + 0.1, FINGER_W)
        finger += Pos(tip + FINGER_W / 2, y) * Circle(FINGER_W / 2)
        sketch += Rot(0, 0, 90 * quarter) * finger
roots = [
    v
    for v in sketch.vertices()
    if math.isclose(max(abs(v.X), abs(v.Y)), inner, abs_tol=1e-9) and min(abs(v.X), abs(v.Y)) < 3.0
]
sketch = fillet(roots, ROOT_R)
for sx in (-1, 1):
    for sy in (-1, 1):
        sketch -= Pos(sx * (OUTER / 2 - RAIL / 2), sy * (OUTER / 2 - RAIL / 2)) * Circle(HOLE_D / 2)
part = extrude(sketch, THICKNESS)

if __name__ == "__main__":
    write_step(part, __file__, "lead_frame")
