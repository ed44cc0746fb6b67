"""Polygon files: cadquad's JSON and GeoJSON.

cadquad polygon file (``.json``)::

    {"name": "eight_sided", "vertices": [[0.2, 0.2], [0.5, 0.05], ...],
     "interior_point": [0.5, 0.5], "source": "...", "description": "..."}

Only ``vertices`` is required; every other field is kept as metadata. A bare
JSON list of ``[x, y]`` pairs is accepted too.

GeoJSON (``.geojson`` or ``.json``): a ``Polygon`` geometry, a ``Feature``
holding one, a ``FeatureCollection`` with exactly one polygon feature, or a
``MultiPolygon`` with one polygon. The exterior ring is used; holes are refused
by the convex core. A ring's repeated closing vertex is dropped.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from cadquad.errors import DomainError, FormatError

__all__ = ["load_polygon_source"]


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
    """Extract the vertices and metadata from parsed JSON (cadquad or GeoJSON)."""
    if isinstance(data, list):
        return data, {}
    if not isinstance(data, dict):
        raise FormatError(f"{where}: expected a JSON object or list, got {type(data).__name__}")
    if "vertices" in data:
        meta = {k: v for k, v in data.items() if k != "vertices"}
        return data["vertices"], meta
    kind = data.get("type")
    if kind == "FeatureCollection":
        polys = [
            f
            for f in data.get("features", [])
            if isinstance(f, dict) and (f.get("geometry") or {}).get("type") in ("Polygon", "MultiPolygon")
        ]
        if len(polys) != 1:
            raise FormatError(
                f"{where}: a FeatureCollection must hold exactly one polygon feature, found {len(polys)}"
            )
        return parse_polygon_json(polys[0], where=where)
    if kind == "Feature":
        vertices, _ = parse_polygon_json(data.get("geometry") or {}, where=where)
        props = data.get("properties") or {}
        return vertices, dict(props) if isinstance(props, dict) else {}
    if kind == "MultiPolygon":
        coords = data.get("coordinates") or []
        if len(coords) != 1:
            raise FormatError(f"{where}: a MultiPolygon must hold exactly one polygon, found {len(coords)}")
        return parse_polygon_json({"type": "Polygon", "coordinates": coords[0]}, where=where)
    if kind == "Polygon":
        rings = data.get("coordinates") or []
        if not rings:
            raise FormatError(f"{where}: the Polygon has no coordinates")
        if len(rings) > 1:
            raise DomainError(
                f"{where}: the polygon has {len(rings) - 1} hole(s); the convex core meshes "
                "polygons without holes"
            )
        return [pt[:2] for pt in rings[0]], {}
    raise FormatError(
        f"{where}: not a polygon file: expected a 'vertices' list or a GeoJSON Polygon, "
        f"Feature or FeatureCollection (found type {kind!r})"
    )
