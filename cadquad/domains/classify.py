"""What the user gave, classified once: a CAD shape, a general region, or a convex polygon.

:func:`classify` reads the input once (a file, a bundled model, a shapely geometry, a
vertex list, a validated :class:`~cadquad.domains.polygon.Domain`) and says which path
meshes it, given the kind of scheme asked for (``"convex"``, ``"general"`` or none):

- a build123d / OCP shape, a ``.step`` / ``.stp`` / ``.brep`` path or a bundled CAD
  part's name: ``"cad"``;
- a general scheme asked for, or (none asked) a shapely geometry with holes or several
  parts, or a concave polygon: ``"region"``, validated by
  :func:`~cadquad.domains.region.as_region`;
- otherwise ``"polygon"``: the convex path (validated here when no scheme was asked,
  since that decided the path; else by :meth:`Input.domain`, after the caller's checks of
  its options).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from cadquad.domains.files import source_of
from cadquad.domains.polygon import Domain, domain_of
from cadquad.domains.region import as_region
from cadquad.errors import DomainError, NonConvexError

__all__ = ["CAD_SUFFIXES", "Input", "classify", "is_cad", "cad_model", "raw_of", "resolve_source"]

#: Extensions of CAD files, read with OpenCascade (OCP).
CAD_SUFFIXES = (".step", ".stp", ".brep")


@dataclass(frozen=True)
class Input:
    """The classified input (see the module docstring).

    Attributes
    ----------
    kind : {"cad", "region", "polygon"}
    cad : object
        For ``"cad"``: the shape, or the path of the CAD file.
    region : shapely.Polygon or shapely.MultiPolygon
        For ``"region"``: the validated region.
    polygon : Domain, optional
        For ``"polygon"``: the validated polygon, when classifying needed it.
    """

    kind: str
    cad: Any = None
    region: Any = None
    polygon: Domain | None = None
    given: Any = None
    source: tuple[Any, str | None, dict[str, Any]] = field(default=(None, None, {}), repr=False)

    def domain(self) -> Domain:
        """The convex polygon, validated (:func:`~cadquad.domains.polygon.as_domain`).

        Raises
        ------
        DomainError
            Including :class:`NonConvexError` for a polygon with a reflex vertex.
        """
        if self.polygon is not None:
            return self.polygon
        if isinstance(self.given, Domain):
            return self.given
        return domain_of(*self.source)


def is_cad(domain: Any) -> bool:
    """A build123d / OCP shape, a path to a CAD file, or a bundled CAD part's name.

    Examples
    --------
    >>> is_cad("part.STEP"), is_cad("l_bracket"), is_cad("eight_sided"), is_cad([(0, 0), (1, 0), (0, 1)])
    (True, True, False, False)
    """
    if isinstance(domain, (str, os.PathLike)):
        return os.fspath(domain).lower().endswith(CAD_SUFFIXES) or cad_model(domain) is not None
    mod = type(domain).__module__ or ""
    return mod.startswith(("build123d", "OCP")) or hasattr(domain, "wrapped") and hasattr(domain, "faces")


def cad_model(domain: Any) -> Any:
    """The STEP file of a bundled CAD part named ``domain`` (not shadowing a file of that name)."""
    from cadquad import models

    if isinstance(domain, str) and not os.path.exists(domain):
        return models.cad_path(domain)
    return None


def raw_of(domain: Any) -> tuple[Any, str | None, dict[str, Any]]:
    """The input as given, read once: ``(raw, name, metadata)`` (see
    :func:`~cadquad.domains.files.source_of`); for a :class:`Domain` its vertices in the
    order the user gave them."""
    if isinstance(domain, Domain):
        v = np.empty_like(domain.vertices)
        v[domain.user_index] = domain.vertices
        return v, domain.name, domain.metadata
    return source_of(domain)


def classify(domain: Any, kind: str | None = None) -> Input:
    """Which path meshes ``domain`` (see the module docstring).

    Parameters
    ----------
    domain : object
        What the user gave :func:`cadquad.mesh`.
    kind : {"convex", "general"}, optional
        The kind of scheme asked for (None: none asked).

    Examples
    --------
    >>> classify([(0, 0), (2, 0), (2, 2), (1, 0.5), (0, 2)]).kind  # concave
    'region'
    >>> found = classify("six_sided")
    >>> found.kind, found.polygon.name
    ('polygon', 'p5_case05_six_sided')
    """
    if is_cad(domain):
        return Input("cad", cad=cad_model(domain) or domain, given=domain)
    source = raw_of(domain)
    raw = source[0]
    if kind == "general":
        return Input("region", region=as_region(raw), given=domain, source=source)
    if kind is not None:
        return Input("polygon", given=domain, source=source)
    if isinstance(raw, shapely.MultiPolygon) or (isinstance(raw, shapely.Polygon) and len(raw.interiors)):
        return Input("region", region=as_region(raw), given=domain, source=source)
    try:
        polygon = domain if isinstance(domain, Domain) else domain_of(*source)
    except NonConvexError:
        return Input("region", region=as_region(raw), given=domain, source=source)
    return Input("polygon", polygon=polygon, given=domain, source=source)


def resolve_source(source: str) -> tuple[Any, str, dict[str, Any]]:
    """What :func:`cadquad.mesh` gets for a command-line INPUT, its name, and its metadata:
    a CAD file as its path, a convex polygon as a validated domain, a concave one as its
    vertices (``mesh`` then takes it, or says which schemes cannot), a GeoJSON polygon with
    holes or parts as its shapely geometry."""
    stem = Path(str(source)).stem
    if is_cad(source):  # a STEP / BREP file: every planar face
        return source, stem, {}
    raw, name, metadata = source_of(source)
    try:
        dom = domain_of(raw, name, metadata)
    except NonConvexError:
        return raw, stem, {}
    except DomainError:  # a GeoJSON polygon with holes or parts: the general schemes take it
        if isinstance(raw, shapely.geometry.base.BaseGeometry):
            return raw, stem, {}
        raise
    return dom, dom.name or stem, dom.metadata
