"""A 40 x 40 mm T-slot aluminium extrusion, 50 mm long: one complex planar outline, all planar faces.

The cross-section (XY plane, centred) is a 40 x 40 mm square with a T-slot in the middle
of each side: an 8.2 mm opening through a 2.2 mm lip into a 16 mm wide, 6.5 mm deep
cavity whose inner corners are 45-degree chamfers (as the real profile's flanks are). The
centre has a core bore (a 12-sided polygon, 7 mm across flats) and each corner, between
two slots, a triangular lightening cavity with 6 mm legs.
Extruded 50 mm along z: the end faces carry the whole outline and five holes; every face
is planar, many of them long and thin.

Exercises: an ordinary extrusion; 70 planar faces, a highly concave outline
with narrow necks.
Regenerate with ``python tslot_profile.py``; it writes ``tslot_profile.step`` here.
"""

import math

from _corpus import write_step
from build123d import Polygon, Pos, Rectangle, RegularPolygon, Rot, extrude

SIDE, OPENING, LIP, CAVITY_W, CAVITY_D, LENGTH = 40.0, 8.2, 2.2, 16.0, 6.5, 50.0

h = SIDE / 2
# One T-slot on the +y side, as a polygon in (x, y): the opening, then the cavity with
# 45-degree chamfered inner corners.
c = 3.0  # the chamfer
slot = Polygon(
    (-OPENING / 2, h + 1),
    (-OPENING / 2, h - LIP),
    (-CAVITY_W / 2, h - LIP),
    (-CAVITY_W / 2, h - LIP - CAVITY_D + c),
    (-CAVITY_W / 2 + c, h - LIP - CAVITY_D),
    (CAVITY_W / 2 - c, h - LIP - CAVITY_D),
    (CAVITY_W / 2, h - LIP - CAVITY_D + c),
    (CAVITY_W / 2, h - LIP),
    (OPENING / 2, h - LIP),
    (OPENING / 2, h + 1),
    align=None,
)
sketch = Rectangle(SIDE, SIDE)
for quarter in range(4):
    sketch -= Rot(0, 0, 90 * quarter) * slot
    corner = Polygon((0, 0), (6, 0), (0, 6), align=None)
    sketch -= Rot(0, 0, 90 * quarter) * Pos(h - 11.5, h - 11.5) * corner
sketch -= RegularPolygon(3.5 / math.cos(math.pi / 12), 12)
part = extrude(sketch, LENGTH)

if __name__ == "__main__":
    write_step(part, __file__, "tslot_profile")
