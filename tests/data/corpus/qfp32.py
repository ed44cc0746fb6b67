"""LQFP-32 package: a 7 x 7 mm body with 32 gull-wing leads fused to it, one solid.

Body 7 x 7 x 1.4 mm on a 0.1 mm standoff (z = 0.1 .. 1.5), its four vertical corner
edges chamfered 0.5 mm and its top edges chamfered 0.15 mm (all planar faces), with a
Ø0.8 mm, 0.05 mm deep pin-1 dot. Eight leads per side, pitch 0.8 mm, 0.37 wide and
0.15 thick, leave the sides at z = 0.8: 0.2 mm into the body, 0.3 mm out, a 80 degree
bend of radius 0.2 mm (centre line), a slanted run, a bend back, a 0.6 mm foot on z = 0.

Exercises: tangent-arc leads, a many-face part (over 300 planar faces, most of them small),
body side faces with eight lead cross-sections each.
Regenerate with ``python qfp32.py``; it writes ``qfp32.step`` here.
"""

import math

from _corpus import strip, strip_profile, write_step
from build123d import Axis, Box, Cylinder, Pos, Rot, chamfer

SIDE, HEIGHT, STANDOFF = 7.0, 1.4, 0.1
PITCH, LEAD_WIDTH, LEAD_T, PINS_PER_SIDE = 0.8, 0.37, 0.15, 8
BEND_R, BEND_DEG, EXIT_Z, FOOT, EMBED = 0.2, 80.0, 0.8, 0.6, 0.2


def lead():
    """One lead on the +x side at y = 0."""
    drop = EXIT_Z - LEAD_T / 2 - 2 * BEND_R * (1 - math.cos(math.radians(BEND_DEG)))
    run = drop / math.sin(math.radians(BEND_DEG))
    segments = [(EMBED + 0.3, 0), (BEND_R, -BEND_DEG), (run, 0), (BEND_R, BEND_DEG), (FOOT, 0)]
    prof = strip_profile(segments, LEAD_T, start=(SIDE / 2 - EMBED, EXIT_Z))
    return strip(prof, LEAD_WIDTH)


body = Pos(0, 0, STANDOFF + HEIGHT / 2) * Box(SIDE, SIDE, HEIGHT)
body = chamfer(body.edges().filter_by(Axis.Z), 0.5)
body = chamfer(body.edges().group_by(Axis.Z)[-1], 0.15)
body -= Pos(-SIDE / 2 + 1.2, -SIDE / 2 + 1.2, STANDOFF + HEIGHT - 0.025) * Cylinder(0.4, 0.05)
one = lead()
part = body
for quarter in range(4):
    for k in range(PINS_PER_SIDE):
        part += Rot(0, 0, 90 * quarter) * Pos(0, (k - (PINS_PER_SIDE - 1) / 2) * PITCH, 0) * one

if __name__ == "__main__":
    write_step(part, __file__, "qfp32")
