"""What the user gave, read: polygon files (cadquad's JSON and GeoJSON), bundled models.

cadquad polygon file (``.json``)::

    {"name": "eight_sided", "vertices": [[0.2, 0.2], [0.5, 0.05], ...],
     "interior_point": [0.5, 0.5], "source": "...", "description": "..."}

Only ``vertices`` is required; every other field is kept as metadata. A bare
JSON list of ``[x, y]`` pairs is accepted too.

GeoJSON (``.geojson`` or ``.json``): a ``Polygon`` or ``MultiPolygon`` geometry, a
``Feature`` holding one, or a ``FeatureCollection`` with exactly one polygon
feature. A polygon with holes, or several polygons, is read as a shapely
geometry (meshed by the general schemes, as shapely input is). A ring's repeated
closing vertex is dropped.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from cadquad.errors import FormatError

__all__ = ["load_polygon_source", "parse_polygon_json", "source_of"]


def source_of(domain: Any) -> tuple[Any, str | None, dict[str, Any]]:
    """What the user gave, read once: ``(raw, name, metadata)``.

    ``raw`` is the vertices as given (not yet validated) or a shapely geometry: from a
    polygon file or a bundled model's name (:func:`load_polygon_source`), a bundled
    :class:`~cadquad.models.Model`, or the object itself (a vertex sequence, a shapely
    geometry). ``name`` and ``metadata`` come from the file or model.

    Examples
    --------
    >>> raw, name, meta = source_of("eight_sided")
    >>> len(raw), name, meta["interior_point"]
    (8, 'p5_case09_eight_sided', [0.5, 0.5])
    """
    if isinstance(domain, (str, os.PathLike)):
        return load_polygon_source(domain)
    if hasattr(domain, "vertices") and hasattr(domain, "source"):  # a bundled Model
        return domain.vertices, domain.name, dict(domain.metadata)
    return domain, None, {}


def load_polygon_source(source: str | os.PathLike[str]) -> tuple[Any, str | None, dict[str, Any]]:
    """Read vertices from a polygon file, or from a bundled model given by name.

    Returns ``(vertices, name, metadata)``.
    """
    path = Path(source)
    if not path.exists():
        from cadquad import models

        if isinstance(source, str) and source in models.names():
            m = models.load(source)
            return m.vertices, m.name, dict(m.metadata)
        raise FormatError(
            f"no such polygon file or bundled model: {str(source)!r} "
            f"(bundled models: {', '.join(models.names())}; CAD parts: {', '.join(models.cad_names())})"
        )
    if path.is_dir():
        raise FormatError(f"{str(path)!r} is a folder, not a polygon file")
    if path.suffix.lower() not in (".json", ".geojson"):
        raise FormatError(
            f"cannot read polygon file {str(path)!r}: unknown extension "
            f"{path.suffix or '(none)'!r}; polygon files are .json or .geojson"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"cannot read polygon file {str(path)!r}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise FormatError(
            f"polygon file {str(path)!r} is not valid JSON: {exc.msg} at line {exc.lineno}, "
            f"column {exc.colno}"
        ) from None
    vertices, meta = parse_polygon_json(data, where=str(path))
    return vertices, meta.get("name", path.stem), meta


def parse_polygon_json(data: Any, *, where: str = "<json>") -> tuple[Any, dict[str, Any]]:
    """Extract the vertices and metadata from parsed JSON (cadquad or GeoJSON).

    The vertices are a list of ``[x, y]`` pairs, or for a GeoJSON polygon with holes or
    several polygons a shapely ``Polygon`` / ``MultiPolygon``.
    """
    if isinstance(data, list):
        return data, {}
    if not isinstance(data, dict):
        raise FormatError(f"{where}: expected a JSON object or list, got {_kind(data)}")
    if "vertices" in data:
        meta = {k: v for k, v in data.items() if k != "vertices"}
        return data["vertices"], meta
    kind = data.get("type")
    if kind == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list):
            raise FormatError(
                f"{where}: a FeatureCollection's 'features' must be a list, got {_kind(features)}"
            )
        polys = [
            f
            for f in features
            if isinstance(f, dict)
            and isinstance(f.get("geometry"), dict)
            and f["geometry"].get("type") in ("Polygon", "MultiPolygon")
        ]
        if len(polys) != 1:
            raise FormatError(
                f"{where}: a FeatureCollection must hold exactly one polygon feature, found {len(polys)}"
            )
        return parse_polygon_json(polys[0], where=where)
    if kind == "Feature":
        geometry = data.get("geometry")
        if not isinstance(geometry, dict):
            raise FormatError(
                f"{where}: the Feature's 'geometry' must be a GeoJSON object, got {_kind(geometry)}"
            )
        vertices, _ = parse_polygon_json(geometry, where=where)
        props = data.get("properties") or {}
        return vertices, dict(props) if isinstance(props, dict) else {}
    if kind == "MultiPolygon":
        coords = data.get("coordinates")
        if not isinstance(coords, list) or not coords:
            raise FormatError(
                f"{where}: a MultiPolygon's 'coordinates' must be a list of polygons, got {_kind(coords)}"
            )
        if _is_position(_first(_first(coords))):
            raise FormatError(
                f"{where}: a MultiPolygon's 'coordinates' must be a list of polygons, each a list of rings "
                "([[[[x, y], ...]]]); found a list of rings: is a level of brackets missing?"
            )
        polys = [_polygon_rings(c, f"{where}: coordinates[{i}]") for i, c in enumerate(coords)]
        if len(polys) == 1:
            return _polygon_value(polys[0], where), {}
        return _shapely(lambda shapely: shapely.MultiPolygon([(r[0], r[1:]) for r in polys]), where), {}
    if kind == "Polygon":
        coords = data.get("coordinates")
        if coords is None or coords == []:
            raise FormatError(f"{where}: the Polygon has no coordinates")
        return _polygon_value(_polygon_rings(coords, f"{where}: coordinates"), where), {}
    raise FormatError(
        f"{where}: not a polygon file: expected a 'vertices' list or a GeoJSON Polygon, "
        f"MultiPolygon, Feature or FeatureCollection (found type {kind!r})"
    )


def _kind(x: Any) -> str:
    """A JSON value's kind, for messages."""
    return "null" if x is None else type(x).__name__


def _first(x: Any) -> Any:
    return x[0] if isinstance(x, list) and x else None


def _is_position(x: Any) -> bool:
    return isinstance(x, list) and bool(x) and all(_is_number(c) for c in x)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _polygon_rings(coords: Any, where: str) -> list[list[list[float]]]:
    """A GeoJSON polygon's rings (exterior first), each a list of ``[x, y]``, checked."""
    if not isinstance(coords, list) or not coords:
        raise FormatError(
            f"{where} must be a list of rings, got {_kind(coords) if coords != [] else 'an empty list'}"
        )
    if _is_position(coords[0]):
        raise FormatError(
            f"{where} must be a list of rings, each a list of [x, y] positions ([[[x, y], ...]]); found a "
            "list of positions: is a level of brackets missing?"
        )
    rings = []
    for r, ring in enumerate(coords):  # a loop over rings, then their positions: input checking
        if not isinstance(ring, list) or not ring:
            raise FormatError(f"{where}[{r}] must be a ring (a list of [x, y] positions), got {_kind(ring)}")
        for i, pt in enumerate(ring):
            if not isinstance(pt, list) or len(pt) < 2 or not all(_is_number(c) for c in pt[:2]):
                raise FormatError(
                    f"{where}[{r}][{i}] must be an [x, y] position of numbers, got {json.dumps(pt)}"
                )
        rings.append([pt[:2] for pt in ring])
    return rings


def _polygon_value(rings: list[list[list[float]]], where: str) -> Any:
    """A polygon without holes as its vertices (what the convex core takes); with holes, a
    shapely Polygon (meshed by the general schemes)."""
    if len(rings) == 1:
        return rings[0]
    return _shapely(lambda shapely: shapely.Polygon(rings[0], rings[1:]), where)


def _shapely(make: Any, where: str) -> Any:
    """``make(shapely)``, with shapely's complaint about a ring (too few positions) as a FormatError."""
    import shapely

    try:
        return make(shapely)
    except (ValueError, TypeError, shapely.errors.GEOSException) as exc:
        raise FormatError(f"{where}: {exc}") from None
