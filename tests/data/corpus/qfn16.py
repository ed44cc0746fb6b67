"""QFN-16 package: a 3 x 3 mm moulded body and its 17 pads as separate solids, touching.

Body 3 x 3 x 0.85 mm (z = 0 .. 0.85). Sixteen terminal pads (four per side, pitch 0.5 mm,
0.25 mm wide, 0.4 mm long, 0.2 mm thick) run in from the body's edge and end in a
semicircle (two lines joined by a tangent half circle); a 1.7 x 1.7 mm exposed pad with
its pin-1 corner chamfered 0.3 mm sits in the middle. Each pad fills a pocket of its own
shape cut into the body's bottom: flush with the bottom face (and, for the terminals, with
the side face), touching the body on its walls and its ceiling but sharing no edge or
vertex with it: a compound of 18 solids.

Exercises: an assembly of touching solids that share no topology (coincident faces and
edges), tangent arcs meeting lines, a bottom face with 17 holes.
Regenerate with ``python qfn16.py``; it writes ``qfn16.step`` here.
"""

from _corpus import write_step
from build123d import Circle, Compound, Plane, Polygon, Pos, Rectangle, Rot, extrude

SIDE, HEIGHT = 3.0, 0.85
PITCH, PAD_W, PAD_L, PAD_T, PER_SIDE = 0.5, 0.25, 0.4, 0.2, 4
EPAD, EPAD_CHAMFER = 1.7, 0.3


def terminal_sketch():
    """A terminal pad on the +x edge at y = 0: square at the edge, a half circle inside."""
    straight = PAD_L - PAD_W / 2
    return Pos(SIDE / 2 - straight / 2, 0) * Rectangle(straight, PAD_W) + Pos(
        SIDE / 2 - straight, 0
    ) * Circle(PAD_W / 2)


def pads():
    sketch = terminal_sketch()
    one = extrude(sketch, PAD_T)
    out = []
    for quarter in range(4):
        for k in range(PER_SIDE):
            out.append(Rot(0, 0, 90 * quarter) * Pos(0, (k - (PER_SIDE - 1) / 2) * PITCH, 0) * one)
    e, c = EPAD / 2, EPAD_CHAMFER
    outline = Polygon((-e + c, -e), (e, -e), (e, e), (-e, e), (-e, -e + c), align=None)
    out.append(extrude(Plane.XY * outline, PAD_T))
    return out


pad_solids = pads()
body = extrude(Rectangle(SIDE, SIDE), HEIGHT)
for p in pad_solids:
    body -= p
body.label = "body"
for k, p in enumerate(pad_solids):
    p.label = f"pad_{k + 1}" if k < 4 * PER_SIDE else "exposed_pad"
part = Compound(children=[body, *pad_solids])

if __name__ == "__main__":
    write_step(part, __file__, "qfn16")
