"""Keyed shaft-hub joint: a hub, a shaft and a parallel key, three touching solids.

A hub: a 50 x 50 x 20 mm square block (z = 0 .. 20) with a Ø20 mm bore along z and a
6 mm wide keyway 2.8 mm deep (into the hub, on +y). A Ø20 mm shaft, 40 mm long (z = -10 ..
30), fills the bore exactly (coincident cylindrical faces), with a 6 mm wide, 3.5 mm deep
keyseat milled along its whole length. A 6 x 6.3 x 20 mm parallel key (z = 0 .. 20) fills
keyseat and keyway: its four long sides touch the shaft's and the hub's planar walls.
Four M6 tapped-hole stand-ins (Ø5 mm, 10 mm deep) go into the hub's top corners.

Exercises: an assembly of touching solids sharing no topology, coincident planar faces
inside narrow slots.
Regenerate with ``python keyed_hub.py``; it writes ``keyed_hub.step`` here.
"""

from _corpus import write_step
from build123d import Box, Compound, Cylinder, Pos

BORE_R, KEY_W, HUB_DEPTH, SEAT_DEPTH = 10.0, 6.0, 2.8, 3.5

# The key fills keyseat and keyway exactly (y = 6.5 .. 12.8): the keyway is cut by the
# key's own box, so the faces coincide.
key_y0 = BORE_R - SEAT_DEPTH
key_h = SEAT_DEPTH + HUB_DEPTH
key = Pos(0, key_y0 + key_h / 2, 10) * Box(KEY_W, key_h, 20)
hub = Pos(0, 0, 10) * Box(50, 50, 20) - Pos(0, 0, 10) * Cylinder(BORE_R, 20) - key
for sx in (-1, 1):
    for sy in (-1, 1):
        hub -= Pos(sx * 18, sy * 18, 15) * Cylinder(2.5, 10)
shaft = Pos(0, 0, 10) * Cylinder(BORE_R, 40) - Pos(0, key_y0 + 5, 10) * Box(KEY_W, 10, 40)
parts = {"hub": hub, "shaft": shaft, "key": key}
for name, solid in parts.items():
    solid.label = name
part = Compound(children=list(parts.values()))

if __name__ == "__main__":
    write_step(part, __file__, "keyed_hub")
