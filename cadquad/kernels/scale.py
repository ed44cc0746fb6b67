"""Exact power-of-two scaling, so that every scale float64 can hold can be meshed.

Multiplying by a power of two changes only a float's exponent: it is exact while the
value stays a normal number. A domain scaled by ``2**k`` therefore meshes, bit for bit,
into the same mesh scaled by ``2**k``, and the mesh scaled back by ``2**-k`` is the
mesh of the domain. cadquad uses that for domains so small or so large that the
products it forms (areas, centroids, cross products of edges) would under- or
overflow: it meshes and validates them in a copy scaled to about one unit across.

Nothing here is a tolerance: no geometric decision depends on :data:`ORDINARY`,
since meshing a domain as given or scaled gives the same mesh.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad.kernels.rows import column_max, column_min

__all__ = ["ORDINARY", "unit_exponent", "scaled", "scaled_geometry", "scaled_reason", "TINY"]

#: Domains whose bounding box is from ``2**-ORDINARY`` to ``2**ORDINARY`` across (about
#: 8e-31 to 1.3e30) are meshed as given: every product of up to eight lengths the
#: pipeline forms stays a normal number. Others are meshed scaled to a unit box.
ORDINARY = 100

#: The smallest normal float64 (2.2e-308): below it a number loses precision.
TINY = float(np.finfo(np.float64).tiny)


def unit_exponent(coords: ArrayLike) -> int:
    """The ``k`` for which ``coords * 2**k`` is about one unit across (its bounding box's
    longer side in ``[0.5, 1)``), or ``0`` when ``coords`` are of ordinary size (see
    :data:`ORDINARY`), not finite, all equal, or so far from the origin for their size
    that no scaling helps (float64 cannot resolve them either way).

    Examples
    --------
    >>> unit_exponent([[0.0, 0.0], [1.0, 1.0]])
    0
    >>> unit_exponent([[0.0, 0.0], [1e-160, 1e-160]])
    531
    >>> round(float(np.ldexp(1e-160, 531)), 4)  # about one across
    0.703
    """
    c = np.asarray(coords, dtype=np.float64)
    if c.size == 0 or not np.isfinite(c).all():
        return 0
    c = c.reshape(len(c), -1) if c.ndim > 1 else c.reshape(-1, 1)
    big = float(np.abs(c).max())
    if big == 0.0:
        return 0
    e = math.frexp(big)[1]  # big in [2**(e - 1), 2**e)
    u = np.ldexp(c, -e)  # |u| < 1: the span below cannot overflow
    span = float((column_max(u) - column_min(u)).max())
    if span == 0.0:
        return 0
    extent = e + math.frexp(span)[1]  # the span in [2**(extent - 1), 2**extent)
    if -ORDINARY <= extent <= ORDINARY or e - extent > ORDINARY:
        return 0
    return -extent


def scaled(x: ArrayLike, k: int) -> NDArray[np.float64]:
    """``x * 2**k``, exactly (for normal results)."""
    return np.ldexp(np.asarray(x, dtype=np.float64), k)


def scaled_geometry(geom: Any, k: int) -> Any:
    """A shapely geometry scaled by ``2**k`` (exact for normal coordinates)."""
    import shapely

    return shapely.transform(geom, lambda c: np.ldexp(c, k))


def scaled_reason(reason: str, k: int) -> str:
    """A shapely ``is_valid_reason`` of a geometry scaled by ``2**k``, with the location
    it names (``"Self-intersection[0.5 0.5]"``) given for the geometry as it was."""
    if not k:
        return reason

    def back(match: re.Match[str]) -> str:
        try:
            values = [float(s) for s in match.group(1).split()]
        except ValueError:
            return match.group(0)
        return "[" + " ".join(f"{float(np.ldexp(v, -k)):.6g}" for v in values) + "]"

    return re.sub(r"\[([^\]]*)\]", back, reason)
