"""SOIC-8 package: a moulded body with eight gull-wing leads fused to it, one solid.

Body 4.9 x 3.9 x 1.45 mm standing 0.1 mm off the board (z = 0.1 .. 1.55), its pin-1 long
top edge chamfered 0.3 mm (a planar face) and a pin-1 dot (Ø0.6 mm, 0.05 mm deep) in the
top. Leads 0.41 wide, 0.2 thick, pitch 1.27 mm, leaving the body's long sides at z = 0.7;
each is a strip of lines joined by tangent arcs (bend radius 0.25 mm at the centre line,
70 degrees down, a 0.29 mm slanted run, 70 degrees back, a 0.6 mm foot on z = 0). The
lead side faces are planar faces whose loops are two tangent arcs meeting short lines,
and the body's long side faces carry the leads' cross-sections as holes.

Exercises: tangent-arc leads (issue 15), a fused package with many small planar faces.
Regenerate with ``python soic8_gullwing.py``; it writes ``soic8_gullwing.step`` here.
"""

import math

from _corpus import strip, strip_profile, write_step
from build123d import Axis, Box, Cylinder, Pos, chamfer

LENGTH, WIDTH, HEIGHT, STANDOFF = 4.9, 3.9, 1.45, 0.1
PITCH, LEAD_WIDTH, LEAD_T, PINS_PER_SIDE = 1.27, 0.41, 0.2, 4
BEND_R, BEND_DEG, EXIT_Z, FOOT = 0.25, 70.0, 0.7, 0.6
EMBED = 0.3  # how far each lead reaches into the body (so the union is one solid)


def lead(side: int):
    """One gull-wing lead on the +x (side = 1) or -x (side = -1) long side, at y = 0."""
    drop = EXIT_Z - LEAD_T / 2 - 2 * BEND_R * (1 - math.cos(math.radians(BEND_DEG)))
    run = drop / math.sin(math.radians(BEND_DEG))
    turn = -side * BEND_DEG  # heading +x a downward bend is a right turn, heading -x a left one
    segments = [(EMBED + 0.3, 0), (BEND_R, turn), (run, 0), (BEND_R, -turn), (FOOT, 0)]
    x0 = side * (WIDTH / 2 - EMBED)
    prof = strip_profile(segments, LEAD_T, start=(x0, EXIT_Z), heading=0.0 if side > 0 else 180.0)
    return strip(prof, LEAD_WIDTH)


body = Pos(0, 0, STANDOFF + HEIGHT / 2) * Box(WIDTH, LENGTH, HEIGHT)
body = chamfer(body.edges().filter_by(Axis.Y).sort_by(Axis.Z)[-1:].sort_by(Axis.X)[:1], 0.3)
body -= Pos(-WIDTH / 2 + 0.8, -LENGTH / 2 + 0.8, STANDOFF + HEIGHT - 0.025) * Cylinder(0.3, 0.05)
ys = [(k - (PINS_PER_SIDE - 1) / 2) * PITCH for k in range(PINS_PER_SIDE)]
part = body
for side in (1, -1):
    for y in ys:
        part += Pos(0, y, 0) * lead(side)

if __name__ == "__main__":
    write_step(part, __file__, "soic8_gullwing")
