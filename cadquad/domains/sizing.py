"""Graded element sizes: ``size`` as a number, a callable, :class:`Refine` objects or a list.

:func:`size_field` turns what :func:`cadquad.mesh` was given as ``size`` into either a
plain float (a constant size: the meshers take their unchanged path) or a
:class:`Field`, the size at any point, vectorized, made smooth:

- a number is a cap: nowhere larger;
- a :class:`Refine` ``(near, size, growth)`` is ``size + (growth - 1) * distance(near)``:
  an element of size ``h`` has neighbours of size at most ``growth * h``;
- a callable ``f(points) -> sizes`` (points ``(N, 2)``, sizes ``(N,)``) is taken where it
  varies slowly enough and lowered where it does not: the field is the largest function
  below ``f`` whose slope is at most ``growth - 1`` (computed on a background grid of
  :data:`GRID_CELLS` cells across the domain, then interpolated, never above ``f``; where
  ``f`` jumps inside a grid cell the ratio over one element can reach
  ``growth + (growth - 1) * step / size``, ``step`` the grid's cell);
- a list (or a :class:`Sizing`) is the smallest of its parts.

A minimum of functions of slope at most ``growth - 1`` has slope at most ``growth - 1``:
the neighbour size ratio stays within ``growth`` wherever the parts are numbers and
:class:`Refine` objects, and where a callable was graded.

What the meshers promise for a graded size (checked by ``mesh()``): no edge longer than
:data:`EDGE_SLACK` times the size at its midpoint.

Examples
--------
>>> import numpy as np
>>> r = Refine(near=[(0.0, 0.0)], size=0.1, growth=1.2)
>>> r(np.array([[0.0, 0.0], [1.0, 0.0]])).round(6).tolist()
[0.1, 0.3]
>>> f = size_field([0.25, r], (0.0, 0.0, 2.0, 2.0))
>>> f(np.array([[0.0, 0.0], [2.0, 2.0]])).round(6).tolist()
[0.1, 0.25]
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import ParameterError

__all__ = [
    "check_graded_options",
    "graded_region",
    "Refine",
    "Sizing",
    "Field",
    "size_field",
    "cad_size_field",
    "surface_points",
    "is_graded",
    "DEFAULT_GROWTH",
    "EDGE_SLACK",
    "GRID_CELLS",
]

#: The neighbour size ratio allowed where none is given.
DEFAULT_GROWTH = 1.2

#: A graded mesh has no edge longer than this times the size at the edge's midpoint
#: (measured: ``tests/test_pieces_graded.py``; the size changes along an edge and smoothing
#: moves its midpoint, so the exact bound of a constant size cannot hold).
EDGE_SLACK = 1.25

#: Cells of the background grid across the domain's longer side, on which a callable's
#: slope is limited.
GRID_CELLS = 200


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} must be a positive number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _growth(value: Any) -> float:
    g = _positive("growth", value)
    if g < 1.0:
        raise ParameterError(f"growth must be at least 1 (the neighbour size ratio), got {value!r}")
    return g


class Refine:
    """A finer size near a feature: ``size`` there, growing by ``growth`` per element away.

    Parameters
    ----------
    near : points, shapely geometry, build123d shapes, or a list of them
        Points as an ``(N, 2)`` (or ``(N, 3)``) array or one ``(x, y)``; any shapely
        geometry (2-D: a hole's ring, a line, a point); build123d edges, wires, faces,
        solids or vertices: a shape with faces by its surfaces, else by its edges, else by
        its vertices; planes, whole cylinders, lines and circles measured exactly
        (:mod:`~cadquad.domains.surfaces`), other kinds as points at most ``size / 4``
        apart (:func:`surface_points`).
    size : float
        The element size at ``near``.
    growth : float
        The neighbour size ratio away from ``near`` (at least 1): the size at distance
        ``d`` is ``size + (growth - 1) * d``.

    Examples
    --------
    >>> import shapely
    >>> r = Refine(near=shapely.Point(0, 0).buffer(1.0).exterior, size=0.05, growth=1.5)
    >>> float(r(np.array([[3.0, 0.0]]))[0].round(3))
    1.05
    """

    def __init__(self, near: Any, size: float, growth: float = DEFAULT_GROWTH) -> None:
        self.size = _positive("Refine size", size)
        self.growth = _growth(growth)
        self._points, self._geometry, self._faces = _near(near, self.size)
        # Distances lose every digit (GEOS: NaN; a k-d tree: 0) where squares of coordinate
        # differences under- or overflow (a part 1e-193 across): both are measured at a
        # power-of-two copy (exact) whose coordinates are near 1, and scaled back.
        coords = [shapely.get_coordinates(self._geometry)] if self._geometry is not None else []
        coords += [self._points] if self._points is not None else []
        reach = max((float(np.abs(c).max(initial=0.0)) for c in coords), default=0.0)
        self._exponent = int(np.frexp(reach)[1]) if 0.0 < reach < np.inf else 0
        k = -self._exponent
        self._tree = None
        if self._points is not None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(np.ldexp(self._points, k))
        if self._geometry is not None and k:
            self._geometry = shapely.transform(self._geometry, lambda c: np.ldexp(c, k))

    def __repr__(self) -> str:
        parts = [f"{len(self._points)} points"] if self._points is not None else []
        parts += [self._geometry.geom_type] if self._geometry is not None else []
        what = ", ".join(parts + ([f"{len(self._faces)} exact"] if self._faces else []))
        return f"Refine(near=<{what}>, size={self.size:g}, growth={self.growth:g})"

    def distance(self, points: ArrayLike, upper: float = np.inf) -> NDArray[np.float64]:
        """The distance from each of ``points`` ``(N, 2)`` or ``(N, 3)`` to ``near``; ``inf``
        for points farther than ``upper`` from its samples (found faster: a point far from
        a ring of samples is about as far from many of them)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, np.shape(points)[-1])
        d = np.full(len(p), np.inf)
        k = self._exponent
        if self._tree is not None:
            dim = self._points.shape[1]
            q = (
                p[:, :dim]
                if p.shape[1] >= dim
                else np.column_stack([p, np.zeros((len(p), dim - p.shape[1]))])
            )
            near = self._tree.query(np.ldexp(q, -k), distance_upper_bound=np.ldexp(upper, -k))[0]
            d = np.minimum(d, np.ldexp(near, k))
        if self._geometry is not None:
            at = shapely.points(np.ldexp(p[:, :2], -k))
            d = np.minimum(d, np.ldexp(shapely.distance(at, self._geometry), k))
        if self._faces:
            from cadquad.domains.surfaces import nearest

            q = p if p.shape[1] == 3 else np.column_stack([p, np.zeros(len(p))])
            d = np.minimum(d, nearest(self._faces, q))
        return d

    def __call__(self, points: ArrayLike, cap: float = np.inf) -> NDArray[np.float64]:
        """The size at ``points``; where it would be over ``cap``, ``inf`` or a value over it."""
        reach = (cap - self.size) / (self.growth - 1.0) if self.growth > 1.0 else np.inf
        return self.size + (self.growth - 1.0) * self.distance(points, upper=max(reach, 0.0) * (1 + TOL.size))


def _near(near: Any, size: float) -> tuple[NDArray[np.float64] | None, Any, list[Any]]:
    """``near`` as sample points (k-d tree), one shapely geometry and CAD faces measured
    exactly (:mod:`~cadquad.domains.surfaces`)."""
    if isinstance(near, shapely.Geometry):
        if near.is_empty:
            raise ParameterError("Refine near= is an empty geometry")
        return None, near, []
    if hasattr(near, "__geo_interface__") and not hasattr(near, "wrapped"):
        return _near(shapely.geometry.shape(near), size)
    if hasattr(near, "wrapped"):  # a build123d shape: its faces, its edges sampled, or its vertices
        return _b3d_points(near, size)
    if isinstance(near, (list, tuple)) and near and not all(isinstance(v, numbers.Real) for v in near):
        try:
            arr = np.asarray(near, dtype=np.float64)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.ndim != 2:  # a list of features
            pts, geoms, faces = [], [], []
            for item in near:  # a loop over the features given
                p, g, f = _near(item, size)
                if p is not None:
                    pts.append(p)
                if g is not None:
                    geoms.append(g)
                faces.extend(f)
            dims = {p.shape[1] for p in pts}
            if len(dims) > 1:
                raise ParameterError("Refine near= mixes 2-D and 3-D points")
            return (
                (np.concatenate(pts) if pts else None),
                (shapely.union_all(geoms) if geoms else None),
                faces,
            )
    try:
        arr = np.asarray(near, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(
            f"Refine near= must be points, shapely geometry or build123d shapes, got {type(near).__name__}"
        ) from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or not len(arr):
        raise ParameterError(f"Refine near= points must have shape (N, 2) or (N, 3), got {np.shape(near)}")
    if not np.isfinite(arr).all():
        raise ParameterError("Refine near= points must be finite")
    return arr, None, []


def _b3d_points(shape: Any, size: float) -> tuple[NDArray[np.float64] | None, None, list[Any]]:
    """A build123d shape's faces, or edges when it has none, measured exactly where they
    are of the common kinds (planes, whole cylinders, lines, circles:
    :mod:`~cadquad.domains.surfaces`, a plane's region within ``size / 40``), and as points
    at most ``size / 4`` apart the rest: the other faces' surfaces (each face's
    tessellation, within ``size / 20``, filled in) and their edges, the other edges; a
    shape without faces or edges by its vertices."""
    from cadquad.domains.surfaces import exact_edge, exact_face

    spacing = 0.25 * size
    faces = list(shape.faces()) if hasattr(shape, "faces") else []
    exact = [exact_face(f, 0.1 * spacing) for f in faces]  # a loop over CAD faces
    sampled = [f for f, e in zip(faces, exact, strict=True) if e is None]
    if faces:  # the exact faces' edges are on them; the sampled faces' are sampled with them
        edges = [e for f in sampled for e in f.edges()]
    else:
        edges = list(shape.edges()) if hasattr(shape, "edges") else []
        exact = [exact_edge(e) for e in edges]  # a loop over CAD edges
        edges = [e for e, x in zip(edges, exact, strict=True) if x is None]
    pts: list[NDArray[np.float64]] = []
    for e in edges:  # a loop over CAD edges
        k = int(min(10_000, max(2, math.ceil(float(e.length) / spacing) + 1)))
        pts.append(np.asarray([tuple(v) for v in e.positions(np.linspace(0.0, 1.0, k).tolist())]))
    need = 2.0 * sum(float(f.area) for f in sampled) / spacing**2
    if need > SURFACE_POINTS:
        raise ParameterError(
            f"Refine near= {type(shape).__name__} of area {sum(float(f.area) for f in sampled):.6g} "
            f"sampled every {spacing:.3g} (a quarter of size={size:g}) takes about {need:.3g} points, "
            f"over {SURFACE_POINTS:,}: give a larger Refine size, or refine near its edges"
        )
    for f in sampled:  # a loop over CAD faces
        vs, tris = f.tessellate(0.2 * spacing)
        if tris:
            pts.append(surface_points(np.asarray([tuple(v) for v in vs]), np.asarray(tris), spacing))
    found = [e for e in exact if e is not None]
    if not pts and not found and hasattr(shape, "vertices"):
        pts = [np.asarray([(v.X, v.Y, v.Z) for v in shape.vertices()]).reshape(-1, 3)]
    if not found and (not pts or not sum(len(p) for p in pts)):
        raise ParameterError(f"Refine near= {type(shape).__name__} has no faces, edges or vertices")
    points = np.concatenate(pts).astype(np.float64) if pts and sum(len(p) for p in pts) else None
    return points, None, found


#: The most points a :class:`Refine` samples the surfaces of its build123d faces with.
SURFACE_POINTS = 4_000_000


def surface_points(
    vertices: NDArray[np.float64], triangles: NDArray[np.int64], spacing: float
) -> NDArray[np.float64]:
    """Points on the triangles ``(T, 3)`` of ``vertices`` ``(V, 3)``, at most ``spacing``
    apart: each triangle in rows parallel to its longest side, at most ``spacing`` apart,
    each row divided into pieces at most ``spacing`` long (about ``area / spacing^2`` points
    however thin the triangles). Any point of the surface is within ``sqrt(5) / 2`` times
    ``spacing`` of one of them (a row at most ``spacing`` below it, reaching under it: the
    base being the longest side, its two angles are acute)."""
    v = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles, dtype=np.int64)]  # (T, 3, 3)
    side = np.linalg.norm(np.roll(v, -1, axis=1) - v, axis=2)  # side c joins corners c and c + 1
    c = np.argmax(side, axis=1)
    t = np.arange(len(v))
    a, b, apex = v[t, c], v[t, (c + 1) % 3], v[t, (c + 2) % 3]
    base = side[t, c]
    height = np.linalg.norm(np.cross(b - a, apex - a), axis=1) / np.maximum(base, TOL.divisor)
    rows = np.maximum(1, np.ceil(height / spacing - TOL.count)).astype(np.int64)
    # Every row of every triangle: its triangle and its place s from the base (0) to the apex (1).
    tri = np.repeat(t, rows + 1)
    s_row = (np.arange(len(tri)) - np.repeat(np.cumsum(rows + 1) - (rows + 1), rows + 1)) / rows[tri]
    p0 = a[tri] + s_row[:, None] * (apex[tri] - a[tri])
    p1 = b[tri] + s_row[:, None] * (apex[tri] - b[tri])
    pieces = np.ceil((1.0 - s_row) * base[tri] / spacing - TOL.count).clip(0).astype(np.int64)
    row = np.repeat(np.arange(len(tri)), pieces + 1)
    q = (np.arange(len(row)) - np.repeat(np.cumsum(pieces + 1) - (pieces + 1), pieces + 1)) / np.maximum(
        pieces[row], 1
    )
    return p0[row] + q[:, None] * (p1[row] - p0[row])


class Sizing:
    """A size given as several parts (numbers, callables, :class:`Refine`), the smallest
    wins; ``growth`` limits the slope of the callables (default :data:`DEFAULT_GROWTH`).

    Examples
    --------
    >>> s = Sizing([1.0, lambda p: 0.1 + p[:, 0]], growth=1.5)
    >>> s.growth
    1.5
    """

    def __init__(self, parts: Any, *, growth: float = DEFAULT_GROWTH) -> None:
        if isinstance(parts, Sizing):
            parts = parts.parts
        items = list(parts) if isinstance(parts, (list, tuple)) else [parts]
        if not items:
            raise ParameterError("size= is an empty list: give a number, a callable or Refine objects")
        self.growth = _growth(growth)
        self.caps = [
            _positive("size", v) for v in items if isinstance(v, numbers.Real) and not isinstance(v, bool)
        ]
        self.refines = [v for v in items if isinstance(v, Refine)]
        self.callables = [v for v in items if callable(v) and not isinstance(v, Refine)]
        bad = [
            v
            for v in items
            if not (isinstance(v, (Refine, numbers.Real)) or callable(v)) or isinstance(v, bool)
        ]
        if bad:
            raise ParameterError(
                f"size= parts must be numbers, callables f(points) -> sizes or cadquad.Refine, got {bad[0]!r}"
            )
        self.parts = tuple(items)

    def __repr__(self) -> str:
        return f"Sizing({list(self.parts)!r}, growth={self.growth:g})"

    def raw(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """The smallest part at ``points`` (N, d), checked; callables not yet graded."""
        cap = min(self.caps) if self.caps else np.inf
        out = np.full(len(points), cap)
        for r in self.refines:  # a loop over the parts given; beyond the cap's reach no search
            out = np.minimum(out, r(points, cap))
        for f in self.callables:
            out = np.minimum(out, _call(f, points))
        return out


def _call(f: Callable[..., Any], points: NDArray[np.float64]) -> NDArray[np.float64]:
    try:
        v = np.asarray(f(points), dtype=np.float64)
    except ParameterError:
        raise
    except Exception as exc:  # the user's function failed: say where
        raise ParameterError(f"size callable {f!r} failed on points of shape {points.shape}: {exc}") from exc
    if v.ndim == 0:
        v = np.full(len(points), float(v))
    if v.shape != (len(points),):
        raise ParameterError(
            f"size callable must return one size per point: shape ({len(points)},) for points of shape "
            f"{points.shape}, got {v.shape}"
        )
    bad = ~(np.isfinite(v) & (v > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(
            f"size callable gave {v[i]!r} at point {points[i].tolist()}: sizes must be positive and finite"
        )
    return v


@dataclass(frozen=True)
class _Grid:
    """A callable's graded values on the background grid (bilinear between nodes)."""

    origin: NDArray[np.float64]
    step: float
    values: NDArray[np.float64]  # (nx + 1, ny + 1)

    def at(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        nx, ny = self.values.shape[0] - 1, self.values.shape[1] - 1
        u = np.clip((p[:, 0] - self.origin[0]) / self.step, 0.0, nx)
        v = np.clip((p[:, 1] - self.origin[1]) / self.step, 0.0, ny)
        i = np.minimum(np.floor(u).astype(np.int64), nx - 1)
        j = np.minimum(np.floor(v).astype(np.int64), ny - 1)
        fu, fv = u - i, v - j
        g = self.values
        return (
            g[i, j] * (1 - fu) * (1 - fv)
            + g[i + 1, j] * fu * (1 - fv)
            + g[i, j + 1] * (1 - fu) * fv
            + g[i + 1, j + 1] * fu * fv
        )


def _graded_grid(s: Sizing, bounds: Sequence[float]) -> _Grid | None:
    """The largest function below the callables with slope at most ``growth - 1``, on a
    grid over ``bounds`` (one cell of margin): exact 1-D passes along rows and columns and
    one relaxation over the diagonals, repeated until nothing changes."""
    if not s.callables:
        return None
    x0, y0, x1, y1 = (float(b) for b in bounds)
    step = max(x1 - x0, y1 - y0) / GRID_CELLS or 1.0
    origin = np.array([x0 - step, y0 - step])
    nx, ny = math.ceil((x1 - x0) / step) + 2, math.ceil((y1 - y0) / step) + 2
    gi, gj = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    xy = origin + step * np.column_stack([gi.ravel(), gj.ravel()])
    v = np.full(len(xy), np.inf)
    for f in s.callables:  # a loop over the parts given
        v = np.minimum(v, _call(f, xy))
    v = v.reshape(nx + 1, ny + 1)
    c = (s.growth - 1.0) * step
    for _ in range(4 * (nx + ny)):  # rounds; each propagates along whole rows and columns
        before = v.copy()
        for axis in (0, 1):
            n = v.shape[axis]
            ramp = c * np.arange(n, dtype=np.float64)
            ramp = ramp[:, None] if axis == 0 else ramp[None, :]
            v = np.minimum(v, np.minimum.accumulate(v - ramp, axis=axis) + ramp)
            flip = np.flip(v, axis=axis)
            v = np.minimum(v, np.flip(np.minimum.accumulate(flip - ramp, axis=axis) + ramp, axis=axis))
        d = c * math.sqrt(2.0)
        pad = np.pad(v, 1, constant_values=np.inf)
        for di, dj in ((0, 0), (0, 2), (2, 0), (2, 2)):  # the four diagonal neighbours
            v = np.minimum(v, pad[di : di + nx + 1, dj : dj + ny + 1] + d)
        if np.array_equal(v, before):
            break
    return _Grid(origin, step, v)


@dataclass(frozen=True)
class Field:
    """A graded size field: the size at points of the mesher's own coordinates.

    The mesher works in shifted and scaled coordinates (and CAD faces in their own
    plane): :meth:`local` gives the same field there, ``size(p * scale + shift) / scale``
    (``lift`` maps the caller's 2-D points to the coordinates the sizes were given in,
    a CAD face's plane into 3-D).
    """

    sizing: Sizing
    grid: _Grid | None = None
    scale: float = 1.0
    shift: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    lift: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None

    def __call__(self, points: ArrayLike) -> NDArray[np.float64]:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2) * self.scale + self.shift
        q = p if self.lift is None else np.asarray(self.lift(p), dtype=np.float64)
        v = self.sizing.raw(q)
        if self.grid is not None:
            v = np.minimum(v, self.grid.at(q[:, :2]))
        return v / self.scale

    def local(self, shift: ArrayLike, scale: float) -> Field:
        """The field at ``p`` for points ``p * scale + shift`` of this field's coordinates."""
        s = float(scale)
        return Field(
            self.sizing,
            self.grid,
            self.scale * s,
            np.asarray(shift, dtype=np.float64) * self.scale + self.shift,
            self.lift,
        )

    def lifted(self, lift: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> Field:
        """The field on a plane's 2-D coordinates, ``lift`` mapping them (rigidly: lengths kept)
        to the coordinates the sizes were given in (a CAD face's plane into 3-D)."""
        return Field(self.sizing, None, 1.0, np.zeros(2), lift)

    def space(self, xyz: ArrayLike) -> NDArray[np.float64]:
        """The size at points ``(N, 3)`` of space, for a field of a CAD shape
        (:func:`cad_size_field`)."""
        return self.sizing.raw(np.asarray(xyz, dtype=np.float64).reshape(-1, 3))

    @property
    def growth(self) -> float:
        return self.sizing.growth


def check_graded_options(
    size: Any,
    scheme: str | None,
    general: Sequence[str],
    divisions: Any,
    numbering: str,
    tolerance: Any,
    strict: Any,
    interior_point: Any,
) -> None:
    """The options :func:`cadquad.mesh` refuses with a graded ``size`` on a polygon or region,
    each a :class:`~cadquad.errors.ParameterError` that says why: the convex schemes divide
    whole sides evenly, and the pieces have no interior point (CAD shapes take a graded size
    through :func:`cadquad.cad.mesh_topology`, :func:`cad_size_field`)."""
    if divisions is not None:
        raise ParameterError(f"give divisions or size, not both (divisions={divisions!r}, size={size!r})")
    if scheme is not None and scheme not in general:
        raise ParameterError(
            f"scheme {scheme!r} divides whole sides evenly and cannot follow a graded size; leave scheme "
            f"unset (or use {' or '.join(repr(g) for g in general)}) for size={size!r}"
        )
    if numbering != "default":
        raise ParameterError("numbering='paper' is the paper's scheme, which cannot follow a graded size")
    if tolerance is not None or strict:
        raise ParameterError("tolerance= and strict= are for CAD shapes; this domain is a polygon")
    if interior_point is not None:
        raise ParameterError(
            f"interior_point={interior_point!r} is not used with a graded size: the pieces mesh it, and "
            "they have no interior point"
        )


def graded_region(domain: Any) -> shapely.Polygon | shapely.MultiPolygon:
    """The region a graded size meshes: any polygon (convex ones too) or region, validated."""
    from cadquad.domains.classify import classify

    found = classify(domain, "general")
    return found.region if found.region is not None else shapely.Polygon(found.domain().vertices)


def is_graded(size: Any) -> bool:
    """Whether ``size`` is a graded size (anything but None or a number)."""
    return size is not None and not (isinstance(size, numbers.Real) and not isinstance(size, bool))


def size_field(size: Any, bounds: Sequence[float]) -> float | Field:
    """``size`` as given to :func:`cadquad.mesh` over a domain with ``bounds`` (x0, y0, x1, y1):
    a float for a number (the meshers' constant path), else a :class:`Field`."""
    if isinstance(size, Field):
        return size
    if not is_graded(size):
        return _positive("size", size)
    s = size if isinstance(size, Sizing) else Sizing(size)
    if not s.refines and not s.callables:
        return min(s.caps)
    return Field(s, _graded_grid(s, bounds))


def cad_size_field(size: Any) -> float | Field:
    """``size`` as given for a CAD shape: a float for a number, else a :class:`Field` over
    points ``(N, 3)`` of space (:meth:`Field.space`; each face's own through
    :meth:`Field.lifted`). A callable is taken as given there: no background grid limits
    its slope in 3-D, so keeping it within ``growth - 1`` is the caller's part."""
    if isinstance(size, Field):
        return size
    if not is_graded(size):
        return _positive("size", size)
    s = size if isinstance(size, Sizing) else Sizing(size)
    return min(s.caps) if not s.refines and not s.callables else Field(s)


def local_sizes(size: float | Field, points: NDArray[np.float64]) -> float | NDArray[np.float64]:
    """The size at ``points``: the number itself, or the field's values."""
    return size(points) if isinstance(size, Field) else size
