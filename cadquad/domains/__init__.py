"""The domains layer: what the user gave, classified and validated once.

- :mod:`~cadquad.domains.classify`: CAD shape, general region or convex polygon;
- :mod:`~cadquad.domains.polygon`: the convex :class:`~cadquad.domains.polygon.Domain`
  and its interior point;
- :mod:`~cadquad.domains.region`: shapely regions (holes, parts, concave corners);
- :mod:`~cadquad.domains.files`: polygon files (JSON, GeoJSON) and bundled models.
"""
