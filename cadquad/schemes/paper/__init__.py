"""The paper's schemes (Rathod et al.): ``"quads"`` and ``"fan"``.

- :mod:`~cadquad.schemes.paper.decompose`: the polygon cut into subregions around the
  interior point;
- :mod:`~cadquad.schemes.paper.refine`: subregion triangles refined into six-node
  triangles and split into quads (the node matrix ``rr``, eqs. (5)-(8));
- :mod:`~cadquad.schemes.paper.assemble`: the mesh of the polygon, sides named.
"""
