"""A block made by lofting through three identical parallel sections: flat B-spline walls.

The section is a 36 x 24 mm pentagon-topped outline, (0, 0), (36, 0), (36, 16), (18, 24),
(0, 16), with a 10 x 6 mm rectangular hole centred at (18, 9). The same section at z = 0,
6 and 12 is lofted (smooth, not ruled), as a loft feature of a CAD system makes it: the
ten side walls come out as B-spline surfaces that are flat (every section is the same),
the two end caps as planes.

Exercises: flat side faces stored as B-spline surfaces by a loft (issue 15).
Regenerate with ``python loft_block.py``; it writes ``loft_block.step`` here.
"""

from _corpus import write_step
from build123d import Location, Solid, Wire

OUTLINE = [(0, 0), (36, 0), (36, 16), (18, 24), (0, 16)]
HOLE = [(13, 6), (13, 12), (23, 12), (23, 6)]  # clockwise: a hole in the section
LEVELS = (0.0, 6.0, 12.0)


def solid(points):
    wire = Wire.make_polygon([(x, y, 0) for x, y in points], close=True)
    return Solid.make_loft([wire.moved(Location((0, 0, z))) for z in LEVELS], ruled=False)


part = solid(OUTLINE) - solid(HOLE)

if __name__ == "__main__":
    write_step(part, __file__, "loft_block")
