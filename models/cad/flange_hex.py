"""Hex flange: a disc of diameter 80 mm and thickness 10 mm with a hexagonal bore and six bolt holes.

The central through cut-out is a regular hexagon 30 mm across flats (two flats parallel to x);
six through holes of diameter 8 mm sit on a 60 mm pitch circle, one on the +x axis. Top and
bottom are planar faces bounded by the outer circle with 7 inner loops (the hexagon and 6
circles); the 6 hexagon walls are planar, the outer wall and the 6 hole walls are cylinders.

Regenerate with ``python models/cad/flange_hex.py``; it writes ``flange_hex.step`` here.
"""

from pathlib import Path

from build123d import Circle, PolarLocations, RegularPolygon, export_step, extrude

DIAMETER, THICKNESS = 80.0, 10.0
HEX_ACROSS_FLATS = 30.0
BOLT_DIAMETER, PITCH_DIAMETER = 8.0, 60.0

outline = Circle(DIAMETER / 2)
outline -= RegularPolygon(HEX_ACROSS_FLATS / 2, 6, major_radius=False)
outline -= [loc * Circle(BOLT_DIAMETER / 2) for loc in PolarLocations(PITCH_DIAMETER / 2, 6)]
part = extrude(outline, THICKNESS)
part.label = "flange_hex"

if __name__ == "__main__":
    export_step(part, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
