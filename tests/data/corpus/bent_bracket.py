"""Bent sheet-metal bracket: a 2 mm sheet bent 90 degrees, with holes and a slot, one solid.

The sheet (2 mm thick, 50 mm wide along y, centred) runs 40 mm along +x on z = 0 .. 2,
bends up through 90 degrees (inside radius 2 mm: the bend's faces are cylinders) and
rises 30 mm. Its centre line is lines joined by tangent arcs. The base flange has two
Ø6.5 mm holes at x = 25, y = +-15 and a 14 x 6.5 mm rounded slot at x = 12; the upright
flange has two Ø5 mm holes at z = 22, y = +-12. Two 3 x 3 mm bend-relief notches are cut at
the ends of the bend.

Exercises: a sheet-metal bracket with small cut-outs; planar faces bounded by lines that
meet cylinders tangentially.
Regenerate with ``python bent_bracket.py``; it writes ``bent_bracket.step`` here.
"""

from _corpus import strip, strip_profile, write_step
from build123d import Box, Cylinder, Pos, Rot, SlotOverall, extrude

T, WIDTH, BASE, RISE, INSIDE_R = 2.0, 50.0, 40.0, 30.0, 2.0

# Centre line: from the upright's top down... drawn from the base's free end towards the bend.
r = INSIDE_R + T / 2
prof = strip_profile([(BASE - r, 0), (r, -90), (RISE - r, 0)], T, start=(BASE, T / 2), heading=180.0)
part = strip(prof, WIDTH)
for y in (-15.0, 15.0):
    part -= Pos(25, y, T / 2) * Cylinder(3.25, 2 * T)
part -= Pos(12, 0, -T / 2) * extrude(SlotOverall(14, 6.5), 2 * T)
for y in (-12.0, 12.0):
    part -= Pos(-T / 2 - 0.0, y, 22) * Rot(0, 90, 0) * Cylinder(2.5, 4 * T)
for y in (-WIDTH / 2, WIDTH / 2):
    part -= Pos(0.5, y, 1.0) * Box(3.0 + 2 * r, 6.0, 3.0 + 2 * r)

if __name__ == "__main__":
    write_step(part, __file__, "bent_bracket")
