"""A flat surface patch: one bare face whose surface is a B-spline fitted to a planar outline.

The outline is a 70 x 40 mm rectangle with its two right-hand corners rounded R10 and a
shallow V notch (6 mm deep) in its left side, in the plane z = 5, tilted 15 degrees about
the x axis. It has two holes: a Ø12 mm circle at (-15, 0) and a 14 x 6 mm rounded slot at
(15, 5). The face is made by ``Face.make_surface`` (OpenCascade's plate-surface filling, as
surfacing tools and mesh-to-CAD converters make faces): its surface is a B_SPLINE_SURFACE
that is flat to within the face's tolerance, trimmed by the outline and the holes.

Exercises: a flat face stored as a B-spline surface, with holes (issue 15).
Regenerate with ``python surface_patch.py``; it writes ``surface_patch.step`` here.
"""

from _corpus import chained_wire, write_step
from build123d import Circle, Face, Plane, Polyline, Pos, RadiusArc, SlotOverall

W, H, R, NOTCH = 70.0, 40.0, 10.0, 6.0

x0, x1, y0, y1 = -W / 2, W / 2, -H / 2, H / 2
outline = chained_wire(
    [
        *Polyline((x0, y1), (x0, 4), (x0 + NOTCH, 0), (x0, -4), (x0, y0), (x1 - R, y0)).edges(),
        RadiusArc((x1 - R, y0), (x1, y0 + R), R),
        *Polyline((x1, y0 + R), (x1, y1 - R)).edges(),
        RadiusArc((x1, y1 - R), (x1 - R, y1), R),
        *Polyline((x1 - R, y1), (x0, y1)).edges(),
    ]
)
holes = [(Pos(-15, 0) * Circle(6)).wire(), (Pos(15, 5) * SlotOverall(14, 6)).wire()]
plane = Plane.XY.offset(5).rotated((15, 0, 0))
face = Face.make_surface(outline, interior_wires=holes)
part = face.moved(plane.location)


if __name__ == "__main__":
    write_step(part, __file__, "surface_patch")
