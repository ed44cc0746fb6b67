"""SOIC-16 package as an exporter writes it: a body and sixteen separate gull-wing lead solids.

Body 3.9 x 9.9 x 1.45 mm on a 0.1 mm standoff (z = 0.1 .. 1.55), its vertical corner
edges chamfered 0.2 mm. Sixteen leads, pitch 1.27 mm, 0.41 wide and 0.2 thick, leave the
long sides at z = 0.7; each lead's end face lies flat against the body's side face (they
touch but share no edge or vertex: a compound of 17 solids, as packaged-part libraries
export them). Each lead is lines joined by tangent arcs: 0.3 mm out, a 75 degree bend of
radius 0.2 mm, a 0.12 mm slanted run, a 75 degree bend back, a 0.55 mm foot on z = 0.

Exercises: tangent-arc leads, an assembly of touching solids that share no topology.
Regenerate with ``python soic16_assembly.py``; it writes ``soic16_assembly.step`` here.
"""

import math

from _corpus import strip, strip_profile, write_step
from build123d import Axis, Box, Compound, Pos, chamfer

LENGTH, WIDTH, HEIGHT, STANDOFF = 9.9, 3.9, 1.45, 0.1
PITCH, LEAD_WIDTH, LEAD_T, PINS_PER_SIDE = 1.27, 0.41, 0.2, 8
BEND_R, BEND_DEG, EXIT_Z, FOOT = 0.2, 75.0, 0.7, 0.55


def lead(side: int):
    """One lead on the +x (side = 1) or -x (side = -1) side, at y = 0, touching the body."""
    drop = EXIT_Z - LEAD_T / 2 - 2 * BEND_R * (1 - math.cos(math.radians(BEND_DEG)))
    run = drop / math.sin(math.radians(BEND_DEG))
    turn = -side * BEND_DEG
    segments = [(0.3, 0), (BEND_R, turn), (run, 0), (BEND_R, -turn), (FOOT, 0)]
    prof = strip_profile(
        segments, LEAD_T, start=(side * WIDTH / 2, EXIT_Z), heading=0.0 if side > 0 else 180.0
    )
    return strip(prof, LEAD_WIDTH)


body = Pos(0, 0, STANDOFF + HEIGHT / 2) * Box(WIDTH, LENGTH, HEIGHT)
body = chamfer(body.edges().filter_by(Axis.Z), 0.2)
leads = [
    Pos(0, (k - (PINS_PER_SIDE - 1) / 2) * PITCH, 0) * lead(side)
    for side in (1, -1)
    for k in range(PINS_PER_SIDE)
]
for k, s in enumerate(leads):
    s.label = f"lead_{k + 1}"
body.label = "body"
part = Compound(children=[body, *leads])

if __name__ == "__main__":
    write_step(part, __file__, "soic16_assembly")
