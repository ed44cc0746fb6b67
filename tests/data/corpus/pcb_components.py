"""A printed circuit board with components sitting on it: twelve separate touching solids.

A 60 x 40 x 1.6 mm board (z = 0 .. 1.6) with R3 corners and four Ø3.2 mm mounting holes
4 mm in from the corners. On its top face sit, each a solid of its own whose bottom face
lies on the board's top face: a 10 x 10 x 1.4 mm QFP-like body with chamfered top edges,
an 8-pin SOIC-like body (5 x 4 x 1.5 mm), three 0805 capacitors (2 x 1.25 x 1.2 mm), a
pin-header housing (10.16 x 2.5 x 2.5 mm) with four 0.64 mm square pins 8.5 mm tall
passing through the board (each pin touches the housing and the board's hole walls
exactly: square holes of the pins' size), and a 7 x 7 x 4 mm electrolytic capacitor base.

Exercises: an assembly of touching solids (a PCB with components), a board face with
the components' footprints touching it from outside.
Regenerate with ``python pcb_components.py``; it writes ``pcb_components.step`` here.
"""

from _corpus import write_step
from build123d import Axis, Box, Circle, Compound, Pos, Rectangle, RectangleRounded, chamfer, extrude

T = 1.6
PIN = 0.64
PITCH = 2.54
pins_x = [(k - 1.5) * PITCH for k in range(4)]  # relative to the header at (15, -12)

board_sketch = RectangleRounded(60, 40, 3)
for sx in (-1, 1):
    for sy in (-1, 1):
        board_sketch -= Pos(sx * 26, sy * 16) * Circle(1.6)
for x in pins_x:
    board_sketch -= Pos(x + 15, -12) * Rectangle(PIN, PIN)
board = extrude(board_sketch, T)


def on_board(x, y, lx, ly, h):
    return Pos(x, y, T + h / 2) * Box(lx, ly, h)


qfp = chamfer(on_board(-12, 4, 10, 10, 1.4).edges().group_by(Axis.Z)[-1], 0.3)
parts = {
    "board": board,
    "qfp": qfp,
    "soic": on_board(8, 8, 5, 4, 1.5),
    "c1": on_board(4, -2, 2, 1.25, 1.2),
    "c2": on_board(8, -2, 2, 1.25, 1.2),
    "c3": on_board(12, -2, 2, 1.25, 1.2),
    "cap_base": on_board(20, 10, 7, 7, 4),
}
# The header's pins pass through the housing and the board (z = -3 .. 5.5), filling
# square holes of their own size in both.
housing = on_board(15, -12, 4 * PITCH, 2.5, 2.5)
pins = []
for k, x in enumerate(pins_x):
    pin = Pos(x + 15, -12, 8.5 / 2 - 3.0) * Box(PIN, PIN, 8.5)
    housing -= pin
    pin.label = f"pin_{k + 1}"
    pins.append(pin)
parts["header"] = housing
for name, solid in parts.items():
    solid.label = name
part = Compound(children=[*parts.values(), *pins])

if __name__ == "__main__":
    write_step(part, __file__, "pcb_components")
