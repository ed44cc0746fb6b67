"""SOT-23 package: a small moulded body with three gull-wing leads fused to it, one solid.

Body 2.9 x 1.3 x 1.0 mm on a 0.05 mm standoff (z = 0.05 .. 1.05), all four vertical edges
chamfered 0.1 mm. Leads 0.4 wide and 0.12 thick: two on the -x side at y = -0.95 and
+0.95, one on the +x side at y = 0, leaving the body at z = 0.45. Each lead reaches 0.15
mm into the body, runs 0.15 mm out, bends 90 degrees down (radius 0.1 mm at the centre
line: the inner arc has radius 0.04 mm), drops a short 0.06 mm, bends back and ends in a
0.4 mm foot on z = 0: two tangent arcs meeting a short line on each lead's side faces.

Exercises: tangent-arc leads with tight bends, very short lines between arcs.
Regenerate with ``python sot23.py``; it writes ``sot23.step`` here.
"""

from _corpus import strip, strip_profile, write_step
from build123d import Axis, Box, Pos, chamfer

LENGTH, WIDTH, HEIGHT, STANDOFF = 2.9, 1.3, 1.0, 0.05
LEAD_WIDTH, LEAD_T, EXIT_Z, BEND_R, EMBED, FOOT = 0.4, 0.12, 0.45, 0.1, 0.15, 0.4


def lead(side: int):
    run = EXIT_Z - LEAD_T / 2 - 2 * BEND_R
    turn = -side * 90.0
    segments = [(EMBED + 0.15, 0), (BEND_R, turn), (run, 0), (BEND_R, -turn), (FOOT, 0)]
    start = (side * (WIDTH / 2 - EMBED), EXIT_Z)
    prof = strip_profile(segments, LEAD_T, start=start, heading=0.0 if side > 0 else 180.0)
    return strip(prof, LEAD_WIDTH)


body = Pos(0, 0, STANDOFF + HEIGHT / 2) * Box(WIDTH, LENGTH, HEIGHT)
body = chamfer(body.edges().filter_by(Axis.Z), 0.1)
part = body + Pos(0, -0.95, 0) * lead(-1) + Pos(0, 0.95, 0) * lead(-1) + lead(1)

if __name__ == "__main__":
    write_step(part, __file__, "sot23")
