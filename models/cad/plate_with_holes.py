"""Plate with four bolt holes: a 100 x 60 x 8 mm box with four through holes of diameter 10 mm.

The holes are centred at (x, y) = (+-35, +-20). The part has 6 planar faces (top and bottom each
carry 4 circular inner loops; 4 plain rectangular sides) and 4 cylindrical hole walls. It exercises
planar faces with several circular holes.

Regenerate with ``python models/cad/plate_with_holes.py``; it writes ``plate_with_holes.step`` here.
"""

from pathlib import Path

from build123d import Box, Cylinder, Pos, export_step

LENGTH, WIDTH, THICKNESS = 100.0, 60.0, 8.0
HOLE_DIAMETER = 10.0
HOLE_CENTRES = [(x, y) for x in (-35.0, 35.0) for y in (-20.0, 20.0)]

plate = Box(LENGTH, WIDTH, THICKNESS)
holes = [Pos(x, y) * Cylinder(HOLE_DIAMETER / 2, THICKNESS) for x, y in HOLE_CENTRES]
part = plate - holes
part.label = "plate_with_holes"

if __name__ == "__main__":
    export_step(part, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
