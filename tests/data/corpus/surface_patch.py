"""A flat surface patch with a folded flange: a B-spline face and a plane sharing an edge.

The patch's outline is a 70 x 40 mm rectangle with its two right-hand corners rounded R10
and a shallow V notch (6 mm deep) in its left side; it has two holes, a Ø12 mm circle at
(-15, 0) and a 14 x 6 mm rounded slot at (15, 5). The face is made by ``Face.make_surface``
(OpenCascade's plate-surface filling, as surfacing tools and mesh-to-CAD converters make
faces): its surface is a B_SPLINE_SURFACE, flat to within the face's tolerance, trimmed by
the outline and the holes. A 15 mm flange, an ordinary planar face, is folded up 90
degrees along the patch's straight top edge (y = 20, x = -35 .. 25) and shares that edge.
The two faces are sewn into one open shell, placed in the plane z = 5 and tilted 15 degrees
about the x axis.

Exercises: a flat face stored as a B-spline surface, with holes, next to a planar face it
shares an edge with (issue 15: the patch is skipped, the flange meshed).
Regenerate with ``python surface_patch.py``; it writes ``surface_patch.step`` here.
"""

from _corpus import chained_wire, write_step
from build123d import Circle, Edge, Face, Plane, Polyline, Pos, RadiusArc, Shape, SlotOverall
from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing

W, H, R, NOTCH, FLANGE = 70.0, 40.0, 10.0, 6.0, 15.0

x0, x1, y0, y1 = -W / 2, W / 2, -H / 2, H / 2
fold = Edge.make_line((x1 - R, y1), (x0, y1))  # the patch's top edge, where the flange folds up
outline = chained_wire(
    [
        *Polyline((x0, y1), (x0, 4), (x0 + NOTCH, 0), (x0, -4), (x0, y0), (x1 - R, y0)).edges(),
        RadiusArc((x1 - R, y0), (x1, y0 + R), R),
        *Polyline((x1, y0 + R), (x1, y1 - R)).edges(),
        RadiusArc((x1, y1 - R), (x1 - R, y1), R),
        fold,
    ]
)
holes = [(Pos(-15, 0) * Circle(6)).wire(), (Pos(15, 5) * SlotOverall(14, 6)).wire()]
patch = Face.make_surface(outline, interior_wires=holes)
flange = Face(
    chained_wire(
        [
            Edge.make_line((x0, y1, 0), (x1 - R, y1, 0)),
            Edge.make_line((x1 - R, y1, 0), (x1 - R, y1, FLANGE)),
            Edge.make_line((x1 - R, y1, FLANGE), (x0, y1, FLANGE)),
            Edge.make_line((x0, y1, FLANGE), (x0, y1, 0)),
        ]
    )
)
sewing = BRepBuilderAPI_Sewing(1e-6)
for face in (patch, flange):
    sewing.Add(face.wrapped)
sewing.Perform()
part = Shape.cast(sewing.SewedShape()).moved(Plane.XY.offset(5).rotated((15, 0, 0)).location)

if __name__ == "__main__":
    write_step(part, __file__, "surface_patch")
