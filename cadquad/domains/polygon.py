"""Convex polygons: what the user gave, validated into a counter-clockwise :class:`Domain`.

Accepted input: a sequence of ``(x, y)`` vertices (list, tuple, NumPy array), a
shapely ``Polygon``, a path to a polygon file (see :mod:`cadquad.domains.files`), or
the name of a bundled model (see :mod:`cadquad.models`). The interior point the
paper's decompositions meet at is resolved and checked here too.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from cadquad._base.tolerance import TOL, model_scale
from cadquad.domains.files import source_of
from cadquad.errors import (
    DegenerateDomainError,
    DomainError,
    InteriorPointError,
    NonConvexError,
    ParameterError,
    SelfIntersectionError,
)
from cadquad.kernels.geometry import distance_inside, interior_angles, signed_area
from cadquad.kernels.scale import scaled, scaled_reason, unit_exponent

__all__ = [
    "Domain",
    "as_domain",
    "domain_of",
    "coordinates",
    "resolve_interior_point",
    "INTERIOR_POINT_METHODS",
]


@dataclass(frozen=True)
class Domain:
    """A validated convex polygon.

    Attributes
    ----------
    vertices : (k, 2) float64
        The vertices, counter-clockwise, without a repeated closing vertex.
    user_index : (k,) int64
        For each vertex, its index in the input as given (before re-orienting).
    side_names : tuple of str
        Name of each side ``vertices[i] -> vertices[i + 1]``: ``"side_s"`` where
        ``s`` is the index of the side in the input's own order (side ``s`` joins
        input vertices ``s`` and ``s + 1``).
    name : str or None
        The model or file name, when the domain came from one.
    metadata : dict
        Extra fields read from a polygon file (provenance, the paper's interior point).
    """

    vertices: NDArray[np.float64]
    user_index: NDArray[np.int64]
    side_names: tuple[str, ...]
    name: str | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def scale(self) -> float:
        """Diagonal of the bounding box; all tolerances are relative to it."""
        return model_scale(self.vertices)

    @property
    def area(self) -> float:
        """Area of the polygon (positive)."""
        return signed_area(self.vertices)

    @property
    def polygon(self) -> shapely.Polygon:
        """The domain as a shapely polygon."""
        return shapely.Polygon(self.vertices)


def as_domain(domain: Any) -> Domain:
    """Coerce and validate ``domain`` into a :class:`Domain`.

    Raises
    ------
    DomainError
        (or a subclass) naming the problem and the numbers.

    Examples
    --------
    >>> d = as_domain([(0, 0), (0, 1), (1, 1), (1, 0)])  # clockwise is accepted
    >>> d.vertices.tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    >>> d.side_names
    ('side_3', 'side_2', 'side_1', 'side_0')
    """
    if isinstance(domain, Domain):
        return domain
    return domain_of(*source_of(domain))


def domain_of(raw: Any, name: str | None = None, metadata: dict[str, Any] | None = None) -> Domain:
    """The :class:`Domain` of vertices (or a shapely polygon) as :func:`~cadquad.domains.files.source_of`
    reads them, with their name and metadata."""
    if isinstance(raw, shapely.geometry.base.BaseGeometry):  # GeoJSON or shapely: one polygon, no holes
        raw = _from_shapely(raw)
    return _validate(raw, name=name, metadata={} if metadata is None else metadata)


def _from_shapely(geom: Any) -> Any:
    if isinstance(geom, shapely.MultiPolygon) and len(geom.geoms) == 1:
        geom = geom.geoms[0]
    if isinstance(geom, shapely.MultiPolygon):
        raise DomainError(
            f"the region has {len(geom.geoms)} parts; the convex core meshes one polygon without holes"
        )
    if not isinstance(geom, shapely.Polygon):
        raise DomainError(f"expected a shapely Polygon, got a {geom.geom_type}")
    if geom.is_empty:
        raise DegenerateDomainError("the shapely Polygon is empty")
    if len(geom.interiors):
        raise DomainError(
            f"the polygon has {len(geom.interiors)} hole(s); the convex core meshes polygons without holes"
        )
    return np.asarray(geom.exterior.coords)[:, :2]


def coordinates(raw: Any) -> NDArray[np.float64]:
    """``raw`` as a float64 array, refusing what numpy would convert silently: strings
    (``"0"``), booleans and complex numbers are not coordinates."""
    try:
        a = np.asarray(raw)
    except (TypeError, ValueError) as exc:
        raise DomainError(f"expected a sequence of (x, y) vertices: {exc}") from None
    kind = a.dtype.kind
    if kind == "O":  # mixed objects: look at each (input checking, not a mesh kernel)
        flat = a.ravel()
        odd = [i for i, x in enumerate(flat) if isinstance(x, (str, bytes, bool, np.bool_, complex))]
        if odd:
            kind = {str: "U", bytes: "S", complex: "c"}.get(type(flat[odd[0]]), "b")
            a = np.asarray(flat[odd[0]])
    if kind in "USbc":
        what = {"U": "strings", "S": "bytes", "b": "booleans", "c": "complex numbers"}[kind]
        first = a.ravel()[0] if a.size else a
        raise DomainError(
            f"coordinates must be real numbers, got {what} (such as {first.item()!r}); convert them first"
        )
    try:
        return np.array(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DomainError(f"expected a sequence of (x, y) vertices: {exc}") from None


def _validate(raw: Any, *, name: str | None, metadata: dict[str, Any]) -> Domain:
    v = coordinates(raw)
    if v.ndim != 2 or v.shape[1] != 2:
        raise DomainError(f"expected a sequence of (x, y) vertices, got an array of shape {v.shape}")
    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise DegenerateDomainError(
            f"vertex {i} is not finite: (x={v[i, 0]}, y={v[i, 1]})"
            + (f" (and {bad.size - 1} more)" if bad.size > 1 else "")
        )
    if len(v) > 1 and np.array_equal(v[0], v[-1]):
        v = v[:-1]  # a closed ring: drop the repeated closing vertex
    n_distinct = len(np.unique(v, axis=0)) if len(v) else 0
    if n_distinct < 3:
        raise DegenerateDomainError(f"a polygon needs at least 3 distinct vertices, got {n_distinct}")
    k = len(v)
    # The checks run on a copy scaled by an exact power of two into a unit box when the
    # polygon is very small or very large (products of coordinates would under- or
    # overflow); the messages give the numbers as the user gave them.
    e = unit_exponent(v)
    w = scaled(v, e) if e else v
    scale = model_scale(w)
    step = np.roll(w, -1, axis=0) - w
    length = np.hypot(step[:, 0], step[:, 1])
    # Far from the origin float64 resolves less than the tolerance relative to the size: a
    # side of a few ulps of the coordinates is two vertices rounding could swap or merge.
    rounding = TOL.rounding_ulps * np.finfo(np.float64).eps * float(np.abs(w).max())
    short = np.flatnonzero(length <= max(TOL.length * scale, rounding))
    if short.size:
        i = int(short[0])
        raise DegenerateDomainError(
            f"vertices {i} and {(i + 1) % k} coincide at (x={v[i, 0]:.6g}, y={v[i, 1]:.6g}): "
            f"side {i} has length {np.ldexp(length[i], -e):.3g}"
            + (
                f", below float64's rounding of coordinates this far from the origin ({np.ldexp(rounding, -e):.3g})"
                if rounding > TOL.length * scale
                else ""
            )
        )
    # All vertices on one line: the smallest singular value of the centred vertices vanishes.
    spread = np.linalg.svd(w - w.mean(axis=0), compute_uv=False)
    if spread[-1] <= TOL.length * scale * np.sqrt(k):
        raise DegenerateDomainError(
            f"the polygon has zero area: its {k} vertices are collinear "
            f"(largest distance from their common line {np.ldexp(spread[-1] / np.sqrt(k), -e):.3g}, "
            f"bounding-box diagonal {np.ldexp(scale, -e):.6g})"
        )
    area = signed_area(w)
    ring = shapely.Polygon(w)
    if not ring.is_valid:
        raise SelfIntersectionError(
            f"the polygon's boundary intersects itself: {scaled_reason(shapely.is_valid_reason(ring), e)}"
        )
    user_index = np.arange(k, dtype=np.int64)
    if area < 0:  # clockwise input: keep the first vertex, reverse the rest
        order = np.r_[0, np.arange(k - 1, 0, -1)]
        v, w, user_index = v[order], w[order], user_index[order]
        names = tuple(f"side_{(int(u) - 1) % k}" for u in user_index)
    else:
        names = tuple(f"side_{int(u)}" for u in user_index)
    _check_convex(w, user_index, shown=v)
    v = np.ascontiguousarray(v)
    v.flags.writeable = False
    user_index.flags.writeable = False
    return Domain(v, user_index, names, name, metadata)


def _check_convex(
    v: NDArray[np.float64], user_index: NDArray[np.int64], shown: NDArray[np.float64] | None = None
) -> None:
    """Refuse a reflex vertex of ``v``, naming it at its coordinates in ``shown`` (the
    vertices as the user gave them, when ``v`` is a scaled copy)."""
    angle, sin_turn = interior_angles(v)
    shown = v if shown is None else shown
    reflex = np.flatnonzero(sin_turn < -TOL.sin_collinear)
    if reflex.size:
        i = int(reflex[np.argmax(angle[reflex])])
        more = f" ({reflex.size - 1} more reflex vertices)" if reflex.size > 1 else ""
        raise NonConvexError(
            f"polygon is not convex: interior angle {angle[i]:.1f} deg at vertex "
            f"{int(user_index[i])} (x={shown[i, 0]:.6g}, y={shown[i, 1]:.6g}){more}"
        )


INTERIOR_POINT_METHODS = ("centroid", "inscribed", "polylabel")

#: How the interior point is picked when none is given: the area centroid, as in
#: the paper. Chosen by measurement (``benchmarks/interior_point.py``): over the
#: paper's models and 300 random convex polygons the centroid gave the better
#: worst element more often than the inscribed-circle centre (179 vs 129 domains
#: under "quads"); polylabel finds the same point as the inscribed circle.
DEFAULT_INTERIOR_POINT = "centroid"


def resolve_interior_point(domain: Domain, interior_point: Any) -> NDArray[np.float64]:
    """Return the interior point as a (2,) float64 array, checked strictly inside.

    ``interior_point`` is an ``(x, y)`` pair or one of
    :data:`INTERIOR_POINT_METHODS`: ``"centroid"`` (the area centroid, the
    paper's choice), ``"inscribed"`` (centre of shapely's
    ``maximum_inscribed_circle``) or ``"polylabel"`` (shapely's pole of
    inaccessibility).
    """
    # Very small or large polygons: computed on a copy scaled by a power of two (exact).
    e = unit_exponent(domain.vertices)
    work = replace(domain, vertices=scaled(domain.vertices, e)) if e else domain
    if isinstance(interior_point, str):
        p = _method_point(work, interior_point)
        return scaled(p, -e) if e else p
    try:
        p = coordinates(interior_point).reshape(-1)
    except DomainError:  # not numbers (strings, booleans, ...)
        p = np.empty(0)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InteriorPointError(f"interior_point must be a finite (x, y) pair, got {interior_point!r}")
    q = scaled(p, e) if e else p
    # Distance to the nearest side's line: positive inside a convex polygon.
    d = distance_inside(work.vertices, q)
    if not d > TOL.length * work.scale:
        outside = float(shapely.Point(q).distance(work.polygon))
        if outside > TOL.length * work.scale:
            where = f"outside the polygon, at distance {np.ldexp(outside, -e):.3g} from it"
        else:
            where = f"on the boundary (distance {np.ldexp(max(d, 0.0), -e):.3g} to the nearest side)"
        raise InteriorPointError(
            f"interior point (x={p[0]:.6g}, y={p[1]:.6g}) lies {where}; it must lie strictly inside"
        )
    return p


def _method_point(domain: Domain, method: str) -> NDArray[np.float64]:
    """The interior point a method names (see :func:`resolve_interior_point`)."""
    poly = domain.polygon
    if method == "centroid":
        c = poly.centroid
        return np.array([c.x, c.y])
    if method == "inscribed":
        line = shapely.maximum_inscribed_circle(poly, tolerance=domain.scale * TOL.interior_search)
        return np.asarray(line.coords[0], dtype=np.float64)
    if method == "polylabel":
        from shapely.ops import polylabel

        c = polylabel(poly, tolerance=domain.scale * TOL.interior_search)
        return np.array([c.x, c.y])
    raise ParameterError(
        f"unknown interior point method {method!r}; choose one of: "
        + ", ".join(INTERIOR_POINT_METHODS)
        + ", or give an (x, y) pair"
    )
