"""``scheme="mapped"``: structured grids on a few logical quadrilaterals, beyond the paper.

- :mod:`~cadquad.schemes.mapped.layouts`: the layouts (kites, caps, block, O-grid);
- :mod:`~cadquad.schemes.mapped.grid`: their patches meshed by transfinite
  interpolation, the best layout chosen;
- :mod:`~cadquad.schemes.mapped.assemble`: the mesh of the polygon, sides named.
"""
