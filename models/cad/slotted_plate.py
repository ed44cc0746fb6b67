"""Slotted plate: a 120 x 50 x 6 mm plate with two rounded slots and a notch in one long side.

The slots are 40 mm long (overall) and 10 mm wide, centred at (x, y) = (+-30, 0). The notch is
20 mm wide and 10 mm deep, centred on the +y long side, so the plate's outline is concave. Top and
bottom are planar faces whose outer loop has a reflex corner pair and whose two inner loops mix
lines and half-circle arcs; the slot ends are half-cylinders.

Regenerate with ``python models/cad/slotted_plate.py``; it writes ``slotted_plate.step`` here.
"""

from pathlib import Path

from build123d import Pos, Rectangle, SlotOverall, export_step, extrude

LENGTH, WIDTH, THICKNESS = 120.0, 50.0, 6.0
SLOT_LENGTH, SLOT_WIDTH, SLOT_X = 40.0, 10.0, 30.0
NOTCH_WIDTH, NOTCH_DEPTH = 20.0, 10.0

outline = Rectangle(LENGTH, WIDTH)
outline -= [Pos(x, 0) * SlotOverall(SLOT_LENGTH, SLOT_WIDTH) for x in (-SLOT_X, SLOT_X)]
outline -= Pos(0, (WIDTH - NOTCH_DEPTH) / 2) * Rectangle(NOTCH_WIDTH, NOTCH_DEPTH)
part = extrude(outline, THICKNESS)
part.label = "slotted_plate"

if __name__ == "__main__":
    export_step(part, Path(__file__).with_suffix(".step"), timestamp="2025-01-01T00:00:00")
