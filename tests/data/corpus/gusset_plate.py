"""A steel gusset plate: a triangular 8 mm plate with rounded corners, bolt holes and chamfers.

A right triangle with legs 120 mm (along x) and 90 mm (along y), its corners rounded (R10
at the right angle, R6 at the two acute corners), the middle of its hypotenuse relieved
by a shallow concave R150 arc (6 mm deep). Five Ø13 mm bolt holes: three along the x leg
at y = 15 (x = 30, 55, 80), two along the y leg at x = 15 (y = 30, 55); a 30 x 12 mm
rounded slot at (35, 35) turned -37 degrees. Extruded 8 mm (z = 0 .. 8), the top edges of
the three straight sides and the relief chamfered 1 mm.

Exercises: an ordinary machined part; planar faces with holes, concave and convex arcs.
Regenerate with ``python gusset_plate.py``; it writes ``gusset_plate.step`` here.
"""

from _corpus import write_step
from build123d import Axis, Circle, Polygon, Pos, Rot, SlotOverall, chamfer, extrude, fillet

LEG_X, LEG_Y, T = 120.0, 90.0, 8.0
RELIEF_R, RELIEF_DEPTH = 150.0, 6.0

outline = Polygon((0, 0), (LEG_X, 0), (0, LEG_Y), align=None)
right_angle = [v for v in outline.vertices() if abs(v.X) < 1e-9 and abs(v.Y) < 1e-9]
outline = fillet(right_angle, 10.0)
acute = [v for v in outline.vertices() if abs(v.X - LEG_X) < 1e-9 or abs(v.Y - LEG_Y) < 1e-9]
outline = fillet(acute, 6.0)
# The relief's centre lies on the hypotenuse's outward normal through its midpoint.
hyp = (LEG_X**2 + LEG_Y**2) ** 0.5
nx, ny = LEG_Y / hyp, LEG_X / hyp
d = RELIEF_R - RELIEF_DEPTH
outline -= Pos(LEG_X / 2 + d * nx, LEG_Y / 2 + d * ny) * Circle(RELIEF_R)
for x in (30.0, 55.0, 80.0):
    outline -= Pos(x, 15) * Circle(6.5)
for y in (30.0, 55.0):
    outline -= Pos(15, y) * Circle(6.5)
outline -= Pos(35, 35) * Rot(0, 0, -37) * SlotOverall(30, 12)
part = extrude(outline, T)
top_outline = part.faces().sort_by(Axis.Z)[-1].outer_wire().edges()
part = chamfer([e for e in top_outline if e.length > 20], 1.0)

if __name__ == "__main__":
    write_step(part, __file__, "gusset_plate")
