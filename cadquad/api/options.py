"""The option checks of :func:`cadquad.mesh`: each refuses a bad or unused option with a
:class:`~cadquad.errors.ParameterError` that names it and its value."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
import shapely

from cadquad.domains.sizing import is_graded
from cadquad.errors import ParameterError
from cadquad.kernels.smoothing import SMOOTHING_METHODS
from cadquad.schemes import GENERAL_SCHEMES

NUMBERINGS = ("default", "paper")


def check_numbering(numbering: Any) -> None:
    if numbering not in NUMBERINGS:
        raise ParameterError(f"unknown numbering {numbering!r}; choose one of: {', '.join(NUMBERINGS)}")


def check_layers(layers: Any, scheme: Any) -> None:
    """``layers=``: a whole number of rows from 0 to 64, made by the pieces mesher only."""
    if isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or not 0 <= layers <= 64:
        raise ParameterError(f"layers must be a whole number of rows from 0 to 64, got {layers!r}")
    if layers and scheme is not None and scheme not in GENERAL_SCHEMES:
        raise ParameterError(
            f"layers={layers!r} puts rows along the boundary before the pieces mesh the rest; scheme "
            f"{scheme!r} takes no rows: leave scheme unset (a convex polygon is then meshed by pieces) "
            f"or use {' or '.join(repr(g) for g in GENERAL_SCHEMES)}"
        )


def check_cad_options(divisions: Any, interior_point: Any) -> None:
    """The options a CAD shape does not take."""
    if divisions is not None:
        raise ParameterError("CAD shapes are meshed by size: give size=, not divisions=")
    if interior_point is not None:
        raise ParameterError(
            f"interior_point={interior_point!r} is not used for a CAD shape: its faces are meshed "
            "by pieces, which have no interior point; leave interior_point unset"
        )


def check_conform(conform: Any, cad: bool) -> None:
    """``conform=``: True or False, and True only for CAD shapes (assemblies of solids)."""
    if not isinstance(conform, (bool, np.bool_)):
        raise ParameterError(f"conform must be True or False, got {conform!r} ({type(conform).__name__})")
    if conform and not cad:
        raise ParameterError(
            "conform=True imprints the touching solids of a CAD assembly; this domain is a planar "
            "polygon or region, which is meshed conforming anyway: leave conform unset"
        )


def check_polygon_options(tolerance: Any, strict: Any) -> None:
    """The CAD options a polygon does not take."""
    if tolerance is not None:
        raise ParameterError(
            f"tolerance={tolerance!r} is the chord tolerance on a CAD shape's curved edges; this domain "
            "is a polygon (straight sides only): leave tolerance unset"
        )
    if strict:
        raise ParameterError(
            f"strict={strict!r} refuses a CAD shape's non-planar faces; this domain is a planar polygon: "
            "leave strict unset"
        )


def check_smooth(smooth: Any) -> None:
    if smooth is None or isinstance(smooth, (bool, np.bool_)):
        return
    if isinstance(smooth, str) and smooth in SMOOTHING_METHODS:
        return
    raise ParameterError(
        f"smooth must be True, False, None or a method ({', '.join(SMOOTHING_METHODS)}), got {smooth!r}"
        + ("" if isinstance(smooth, str) else f" ({type(smooth).__name__})")
    )


def check_divisions_and_size(divisions: Any, size: Any) -> None:
    if divisions is not None and size is not None:
        raise ParameterError(f"give divisions or size, not both (divisions={divisions!r}, size={size!r})")
    if divisions is not None:
        if isinstance(divisions, bool) or not isinstance(divisions, numbers.Integral):
            if isinstance(divisions, numbers.Real) and float(divisions).is_integer():
                raise ParameterError(
                    f"divisions must be an integer, got {divisions!r} ({type(divisions).__name__})"
                )
            raise ParameterError(f"divisions must be an even integer >= 2, got {divisions!r}")
        if divisions < 2 or divisions % 2:
            why = "odd" if divisions % 2 else "less than 2"
            raise ParameterError(
                f"divisions must be an even integer >= 2 (the paper's n = 2m), got {divisions} ({why})"
            )
    if size is not None and not is_graded(size):  # a graded size (CAD) is checked as it is read
        if isinstance(size, bool) or not isinstance(size, numbers.Real):
            raise ParameterError(f"size must be a positive number, got {size!r}")
        if not math.isfinite(size) or size <= 0:
            raise ParameterError(f"size must be a positive finite number, got {size!r}")


def general_what(region: Any, given: str | None) -> str:
    """How the message refusing an interior point names what the pieces mesh."""
    if given in GENERAL_SCHEMES:
        return f"by scheme {given!r}"
    if isinstance(region, shapely.MultiPolygon):
        return f"for a region of {len(region.geoms)} parts, which is meshed by pieces"
    if len(region.interiors):
        return f"for a polygon with {len(region.interiors)} hole(s), which is meshed by pieces"
    return "for a concave polygon, which is meshed by pieces"
