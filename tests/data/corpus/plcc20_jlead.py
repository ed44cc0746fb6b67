"""PLCC-20 package: a square body with twenty J leads curling under it, fused, one solid.

Body in two tiers: a 7.6 x 7.6 mm foot (z = 0.6 .. 1.6) under a 9.0 x 9.0 mm, 2.9 mm tall
top (z = 1.6 .. 4.5) whose top edges are chamfered 0.3 mm. Five leads per side, pitch
1.27 mm, 0.45 wide and 0.25 thick, leave the top tier's sides at z = 2.3: 0.35 mm into the
body, 0.45 mm out, a 90 degree bend down (radius 0.35 mm), a straight drop, then a 180
degree J curl (radius 0.5 mm) ending in a short 0.25 mm rise under the body's overhang.
The leads' side faces are J outlines: lines and tangent arcs, the curl's inner arc
meeting the rise in a line.

Exercises: J leads (tangent arcs meeting short lines), a fused many-face package.
Regenerate with ``python plcc20_jlead.py``; it writes ``plcc20_jlead.step`` here.
"""

from _corpus import strip, strip_profile, write_step
from build123d import Axis, Box, Pos, Rot, chamfer

TOP, FOOT, TOP_Z, FOOT_Z, TOP_H = 9.0, 7.6, 1.6, 0.6, 2.9
PITCH, LEAD_WIDTH, LEAD_T, PER_SIDE = 1.27, 0.45, 0.25, 5
EXIT_Z, EMBED, OUT, BEND_R, CURL_R, RISE = 2.3, 0.35, 0.45, 0.35, 0.5, 0.25


def lead():
    """A J lead on the +x side at y = 0."""
    drop = EXIT_Z - BEND_R - CURL_R - LEAD_T / 2  # the curl's bottom just touches z = 0
    segments = [(EMBED + OUT, 0), (BEND_R, -90), (drop, 0), (CURL_R, -180), (RISE, 0)]
    prof = strip_profile(segments, LEAD_T, start=(TOP / 2 - EMBED, EXIT_Z))
    return strip(prof, LEAD_WIDTH)


top = Pos(0, 0, TOP_Z + TOP_H / 2) * Box(TOP, TOP, TOP_H)
top = chamfer(top.edges().group_by(Axis.Z)[-1], 0.3)
body = top + Pos(0, 0, (FOOT_Z + TOP_Z) / 2) * Box(FOOT, FOOT, TOP_Z - FOOT_Z)
one = lead()
part = body
for quarter in range(4):
    for k in range(PER_SIDE):
        part += Rot(0, 0, 90 * quarter) * Pos(0, (k - (PER_SIDE - 1) / 2) * PITCH, 0) * one

if __name__ == "__main__":
    write_step(part, __file__, "plcc20_jlead")
