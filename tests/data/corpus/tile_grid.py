"""A 4 x 3 grid of 10 mm cubes side by side: twelve solids sharing faces, edges and vertices by position only.

Twelve 10 x 10 x 10 mm cubes fill x = 0 .. 40, y = 0 .. 30, z = 0 .. 10, each its own solid.
Neighbours touch along a whole face (17 contacts), and up to four cubes meet along one
vertical line, but no two share a topological edge or vertex: the compound holds 72
faces, 144 edges and 96 vertices where a fused block would have 6, 12 and 8.

Exercises: an assembly of touching solids that share no topology (many coincident nodes).
Regenerate with ``python tile_grid.py``; it writes ``tile_grid.step`` here.
"""

from _corpus import write_step
from build123d import Box, Compound, Pos

SIDE, NX, NY = 10.0, 4, 3

cubes = []
for i in range(NX):
    for j in range(NY):
        cube = Pos((i + 0.5) * SIDE, (j + 0.5) * SIDE, SIDE / 2) * Box(SIDE, SIDE, SIDE)
        cube.label = f"cube_{i}_{j}"
        cubes.append(cube)
part = Compound(children=cubes)

if __name__ == "__main__":
    write_step(part, __file__, "tile_grid")
