"""Stacked boxes: five separate solids that touch face to face but share no topology.

A 40 x 30 x 10 mm base block (z = 0 .. 10); on it a 40 x 30 x 8 mm block of exactly the
same footprint (z = 10 .. 18: the whole top face touches the whole bottom face, and their
edges coincide); on that a smaller 20 x 14 x 6 mm block centred (z = 18 .. 24); and two
12 x 30 x 10 mm blocks standing side by side against the base's +x end (x = 20 .. 32 and
32 .. 44), flush with its bottom. Written as a compound of five solids, as an assembly
exporter writes parts that are merely placed against each other: every contact has two
coincident faces, and the equal footprints coincident edges and vertices.

Exercises: an assembly of touching solids that share no topology (coincident nodes).
Regenerate with ``python stacked_boxes.py``; it writes ``stacked_boxes.step`` here.
"""

from _corpus import write_step
from build123d import Box, Compound, Pos

blocks = {
    "base": Pos(0, 0, 5) * Box(40, 30, 10),
    "middle": Pos(0, 0, 14) * Box(40, 30, 8),
    "top": Pos(0, 0, 21) * Box(20, 14, 6),
    "side_1": Pos(26, 0, 5) * Box(12, 30, 10),
    "side_2": Pos(38, 0, 5) * Box(12, 30, 10),
}
for name, solid in blocks.items():
    solid.label = name
part = Compound(children=list(blocks.values()))

if __name__ == "__main__":
    write_step(part, __file__, "stacked_boxes")
