"""Very small or large domains: meshed scaled by an exact power of two into about one unit
across, and the mesh scaled back (only the exponents change, so the mesh is exact)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from cadquad.errors import CadquadError, DomainError, MeshTooLargeError
from cadquad.kernels.scale import ORDINARY, TINY, scaled, scaled_geometry
from cadquad.quadmesh import QuadMesh


def scaled_size(size: Any, e: int, work: Any) -> float | None:
    """``size`` for the domain scaled by ``2**e`` (``work``, about one across)."""
    if size is None:
        return None
    with np.errstate(over="ignore", under="ignore"):
        h = float(np.ldexp(float(size), e))
    if h >= 2.0**ORDINARY:  # overflowing, and far larger than the domain either way: its coarsest mesh
        return 2.0**ORDINARY
    if h < 2.0**-50:  # over 1e15 elements across, which every scheme refuses: say so in the user's numbers
        x0, y0, x1, y1 = work.bounds
        across = float(np.ldexp(max(x1 - x0, y1 - y0), -e))
        raise MeshTooLargeError(
            f"size={size!r} asks for about 1e{math.log10(across) - math.log10(float(size)):.0f} elements "
            f"across a domain {across:.3g} wide; far too many"
        )
    return h


def unscaled(e: int, make: Callable[[], QuadMesh]) -> QuadMesh:
    """The mesh ``make`` gives of a domain scaled by ``2**e``, scaled back (exactly: only
    the exponents change), refused where its coordinates would leave float64's normal range."""
    try:
        out = make()
    except CadquadError as exc:
        note = f" (lengths here are those of the domain scaled by 2**{e} to about one unit across)"
        try:
            again = type(exc)(f"{exc}{note}")
        except TypeError:  # an error type with other arguments: as it is
            raise exc from None
        raise again from None
    points = scaled(out.points, -e)
    if not np.isfinite(points).all():
        raise DomainError(
            f"the mesh's coordinates would overflow float64 (beyond {np.finfo(np.float64).max:.3g}): "
            "mesh the domain in smaller units"
        )
    ends = out.points[out.edges]
    shortest = float(np.ldexp(np.hypot(*(ends[:, 1] - ends[:, 0]).T).min(), -e)) if len(ends) else 1.0
    if shortest < TINY:
        raise DomainError(
            f"the mesh's shortest edge would be {shortest:.3g} long, below {TINY:.3g}, the smallest normal "
            "float64: its coordinates would lose their precision; mesh the domain in larger units"
        )
    return replace(
        out,
        points=points,
        polygon=None if out.polygon is None else scaled(out.polygon, -e),
        region=None if out.region is None else scaled_geometry(out.region, -e),
        info=replace(
            out.info,
            interior_point=None if out.interior_point is None else scaled(out.interior_point, -e),
            subregions=tuple(scaled(c, -e) for c in out.subregions),
        ),
    )
