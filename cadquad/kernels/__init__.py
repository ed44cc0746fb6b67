"""The kernels: arrays in, arrays out; none takes or builds a :class:`cadquad.QuadMesh`.

- :mod:`~cadquad.kernels.geometry`: signed areas, corner cross products, the scaled Jacobian;
- :mod:`~cadquad.kernels.topology`: edge keys, edge tables, boundaries, rings, incidence;
- :mod:`~cadquad.kernels.smoothing`: smoothing and the worst-quad search;
- :mod:`~cadquad.kernels.compiled`: which smoothing sweep runs, numpy or compiled (numba,
  :mod:`~cadquad.kernels._sweep_nb`); :func:`backend` names it;
- :mod:`~cadquad.kernels.higher`: second-order connectivity and mid-edge nodes;
- :mod:`~cadquad.kernels.renumber`: reverse Cuthill-McKee, bandwidth;
- :mod:`~cadquad.kernels.quality`: Verdict's metric arrays;
- :mod:`~cadquad.kernels.validity`: the invariants of a valid mesh;
- :mod:`~cadquad.kernels.scale`: exact power-of-two scaling of extreme sizes;
- :mod:`~cadquad.kernels.rows`: row minima, maxima, any and all, column by column.
"""

from cadquad.kernels.compiled import backend

__all__ = ["backend"]
