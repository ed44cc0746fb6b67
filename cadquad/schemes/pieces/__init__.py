"""``scheme="pieces"`` and ``"triangles"``: any planar region, and the faces of CAD shapes.

In pipeline order:

- :mod:`~cadquad.schemes.pieces.params`: the parameters of every step;
- :mod:`~cadquad.schemes.pieces.boundary`: the boundary divided into coarse segments;
- :mod:`~cadquad.schemes.pieces.lattice`: interior nodes, a lattice refined towards the boundary;
- :mod:`~cadquad.schemes.pieces.band`: Delaunay triangles near the boundary, segments recovered;
- :mod:`~cadquad.schemes.pieces.merge`: triangles merged into quadrilaterals and pentagons;
- :mod:`~cadquad.schemes.pieces.split`: every piece split into quads (the paper's n = 2);
- :mod:`~cadquad.schemes.pieces.cusp`: the quads at zero-degree corners placed anew;
- :mod:`~cadquad.schemes.pieces.improve`: the worst quads raised after smoothing;
- :mod:`~cadquad.schemes.pieces.loops`: one face from its loops (steps 1-5);
- :mod:`~cadquad.schemes.pieces.grid`: a CAD face of four straight, matched sides: its grid at once;
- :mod:`~cadquad.schemes.pieces.region`: a region's parts, sets, checks: the scheme.
"""
