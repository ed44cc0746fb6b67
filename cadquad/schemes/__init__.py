"""The schemes layer: a registry of the meshing schemes, one package or module each.

:data:`REGISTRY` is a plain dict, name to :class:`Scheme`: what kind of domain the
scheme takes (``"convex"``: a validated :class:`~cadquad.domains.polygon.Domain`;
``"general"``: a validated shapely region), whether :func:`cadquad.mesh` smooths its
mesh by default, and the function that meshes. :func:`cadquad.mesh` dispatches over it
(:mod:`cadquad.api`).

- :mod:`~cadquad.schemes.paper`: the paper's ``"quads"`` and ``"fan"`` (decompose,
  refine, assemble);
- :mod:`~cadquad.schemes.mapped`: structured grids on a few logical quadrilaterals;
- :mod:`~cadquad.schemes.pieces`: any planar region (holes, concave corners, CAD faces),
  Delaunay pieces merged and split by the paper's rule (``"pieces"``, ``"triangles"``).

Examples
--------
>>> SCHEMES
('quads', 'fan', 'mapped', 'pieces', 'triangles')
>>> REGISTRY["mapped"].kind, REGISTRY["mapped"].smooth
('convex', True)
>>> scheme("quad")
Traceback (most recent call last):
...
cadquad.errors.ParameterError: unknown scheme 'quad'; choose one of: quads, fan, mapped, pieces, triangles
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

from cadquad.errors import ParameterError
from cadquad.schemes.mapped.assemble import mesh_mapped
from cadquad.schemes.paper.assemble import mesh_paper
from cadquad.schemes.pieces.region import mesh_pieces

__all__ = ["Scheme", "REGISTRY", "SCHEMES", "CONVEX_SCHEMES", "GENERAL_SCHEMES", "DEFAULT_SMOOTH", "scheme"]


@dataclass(frozen=True)
class Scheme:
    """One meshing scheme.

    Attributes
    ----------
    name : str
    kind : {"convex", "general"}
        ``"convex"``: ``mesh(domain, *, divisions, size, interior_point, numbering)`` of a
        validated convex polygon; ``"general"``: ``mesh(region, *, divisions, size,
        numbering, smooth)`` of a validated shapely region.
    smooth : bool
        Whether :func:`cadquad.mesh` smooths by default.
    mesh : callable
        The scheme itself.
    description : str
    """

    name: str
    kind: str
    smooth: bool
    mesh: Callable[..., Any]
    description: str


REGISTRY: dict[str, Scheme] = {
    s.name: s
    for s in (
        Scheme(
            "quads",
            "convex",
            False,
            partial(mesh_paper, scheme="quads"),
            "the paper's quadrilateral subregions around the interior point (Figs 7-8)",
        ),
        Scheme(
            "fan",
            "convex",
            False,
            partial(mesh_paper, scheme="fan"),
            "the earlier paper's triangles joining the interior point to every side (Programs 4-5)",
        ),
        Scheme(
            "mapped",
            "convex",
            True,
            mesh_mapped,
            "structured grids on a few logical quadrilaterals, smoothed",
        ),
        Scheme(
            "pieces",
            "general",
            True,
            partial(mesh_pieces, scheme="pieces"),
            "Delaunay triangles merged into convex quadrilaterals, each piece split as in the paper",
        ),
        Scheme(
            "triangles",
            "general",
            True,
            partial(mesh_pieces, scheme="triangles"),
            "the pieces without merging: every piece a six-node triangle, split into three quads",
        ),
    )
}

#: Every scheme: the convex ones (the paper's ``"quads"`` and ``"fan"``, and
#: ``"mapped"``), then the general ones.
SCHEMES: tuple[str, ...] = tuple(REGISTRY)

#: The schemes of convex polygons only.
CONVEX_SCHEMES: tuple[str, ...] = tuple(n for n, s in REGISTRY.items() if s.kind == "convex")

#: The schemes of any planar region: ``"pieces"`` merges Delaunay triangles into
#: quadrilaterals where that gives good pieces; ``"triangles"`` keeps every
#: triangle (the earlier paper's fan, generalised to a triangulation).
GENERAL_SCHEMES: tuple[str, ...] = tuple(n for n, s in REGISTRY.items() if s.kind == "general")

#: Whether each scheme smooths by default.
DEFAULT_SMOOTH: dict[str, bool] = {n: s.smooth for n, s in REGISTRY.items()}


def scheme(name: str) -> Scheme:
    """The registered scheme ``name``, or a :class:`~cadquad.errors.ParameterError` listing them."""
    if name not in REGISTRY:
        raise ParameterError(f"unknown scheme {name!r}; choose one of: {', '.join(SCHEMES)}")
    return REGISTRY[name]
