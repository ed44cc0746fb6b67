"""A clevis: a block with a slot between two rounded-end cheeks and a cross pin hole, one solid.

A 40 x 30 mm block (x, y) 60 mm long along z (z = 0 .. 60) whose upper end is a half
cylinder of radius 15 mm about the pin's axis (along x, at z = 45). Above z = 30 a 16 mm
wide slot (x = -8 .. 8) splits it into two 12 mm cheeks, and the Ø12 mm pin hole goes
through both along x. The slot's floor has R4 fillets into the cheeks'
inner faces. The lower end has a Ø16 mm threaded-rod stand-in bore, 20 mm deep, with a
1 mm chamfer, and the block's four vertical edges are chamfered 2 mm.

Exercises: an ordinary machined part; planar faces bounded by arcs tangent to lines
(the cheeks' side faces), fillet-bounded faces.
Regenerate with ``python clevis.py``; it writes ``clevis.step`` here.
"""

from _corpus import write_step
from build123d import Axis, Box, Cylinder, Pos, Rot, chamfer, fillet

W, D, L, SLOT, PIN_Z, PIN_D = 40.0, 30.0, 60.0, 16.0, 45.0, 12.0

block = Pos(0, 0, PIN_Z / 2) * Box(W, D, PIN_Z) + Pos(0, 0, PIN_Z) * Rot(0, 90, 0) * Cylinder(D / 2, W)
block = chamfer(block.edges().filter_by(Axis.Z), 2.0)
block -= Pos(0, 0, 30 + 20) * Box(SLOT, D + 2, 40)
floor = block.edges().filter_by(Axis.Y).filter_by_position(Axis.Z, 29.9, 30.1)
block = fillet(floor, 4.0)
block -= Pos(0, 0, PIN_Z) * Rot(0, 90, 0) * Cylinder(PIN_D / 2, W + 2)
block -= Pos(0, 0, 10) * Cylinder(8.0, 20)
part = chamfer(
    block.edges().filter_by_position(Axis.Z, -0.1, 0.1).filter_by(lambda e: e.geom_type.name == "CIRCLE"), 1.0
)

if __name__ == "__main__":
    write_step(part, __file__, "clevis")
