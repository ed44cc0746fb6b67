"""A weld-neck style flange: a Ø100 mm disc with a hub, eight bolt holes and chamfers, one solid.

A Ø100 mm disc, 12 mm thick (z = 0 .. 12), with a Ø50 mm hub rising 18 mm above it
(z = 12 .. 30) and a Ø30 mm bore through both. Eight Ø11 mm bolt holes on a Ø78 mm
circle; two opposite flats milled on the disc's rim (at x = +-46: planar faces cutting
the cylinder); the disc's top outer edge and the bore's top edge chamfered 1.5 mm
(cones), the hub's top outer edge chamfered 2 mm. The planar faces are annuli with
many holes, the flats and the hub's ring-shaped top.

Exercises: an ordinary machined part; planar faces whose loops are circles and arcs.
Regenerate with ``python flange_chamfered.py``; it writes ``flange_chamfered.step`` here.
"""

import math

from _corpus import write_step
from build123d import Axis, Box, Cylinder, Pos, chamfer

part = Pos(0, 0, 6) * Cylinder(50, 12) + Pos(0, 0, 21) * Cylinder(25, 18)
for x in (-46.0 - 10, 46.0 + 10):
    part -= Pos(x, 0, 6) * Box(20, 100, 12)
top = part.edges().filter_by(lambda e: e.geom_type.name == "CIRCLE")
disc_rim = top.filter_by_position(Axis.Z, 11.9, 12.1).sort_by(lambda e: -e.radius)[:2]
part = chamfer(disc_rim, 1.5)
hub_top = part.edges().filter_by_position(Axis.Z, 29.9, 30.1)
part = chamfer(hub_top, 2.0)
part -= Pos(0, 0, 15) * Cylinder(15, 30)
part = chamfer(part.edges().filter_by_position(Axis.Z, 29.9, 30.1).sort_by(lambda e: e.radius)[:1], 1.5)
for k in range(8):
    a = math.radians(22.5 + 45 * k)
    part -= Pos(39 * math.cos(a), 39 * math.sin(a), 6) * Cylinder(5.5, 12)

if __name__ == "__main__":
    write_step(part, __file__, "flange_chamfered")
