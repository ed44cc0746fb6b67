"""``cadquad.mesh``: the pipeline domain -> polygon -> subregions -> six-node triangles -> quads."""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import shapely

from cadquad import _memory, _progress
from cadquad._decompose import SCHEMES, decompose
from cadquad._domain import Domain, as_domain, resolve_interior_point
from cadquad._mesh import QuadMesh
from cadquad._refine import plan_counts, refine, refine_paper_quad
from cadquad._region import GENERAL_SCHEMES
from cadquad._scale import ORDINARY, TINY, scaled, scaled_geometry, unit_exponent
from cadquad._smooth import SMOOTHING_METHODS
from cadquad.errors import (
    CadquadError,
    DomainError,
    InvalidMeshError,
    MeshTooLargeError,
    NonConvexError,
    ParameterError,
)

__all__ = [
    "mesh",
    "DEFAULT_DIVISIONS",
    "DEFAULT_SCHEME",
    "DEFAULT_SMOOTH",
    "DEFAULT_INTERIOR_POINT",
    "NUMBERINGS",
]

#: Divisions used when neither ``divisions`` nor ``size`` is given: the paper's
#: most shown refinement (n = 4), small enough to read node numbers in a picture.
DEFAULT_DIVISIONS = 4

#: The same for ``scheme="mapped"``, whose patches are larger than the paper's
#: subregions: eight divisions per patch side.
DEFAULT_DIVISIONS_MAPPED = 8

#: The default scheme, chosen by measurement (``benchmarks/quality_table.py``, in
#: the README): structured patches, smoothed, beat the paper's split on every
#: domain measured and Gmsh's Blossom full-quad on all but one.
DEFAULT_SCHEME = "mapped"

#: Whether each scheme smooths by default.
DEFAULT_SMOOTH = {"mapped": True, "quads": False, "fan": False, "pieces": True, "triangles": True}

#: The scheme for domains the convex schemes cannot take (concave corners, holes,
#: curved edges, CAD faces), chosen by measurement: on the plate with four holes
#: (README), merged pieces beat the plain three-quad split ("triangles") on the
#: worst quad, the mean and the count.
DEFAULT_GENERAL_SCHEME = "pieces"

#: When the default mapped scheme gives more than this many times ``area / size^2``
#: quads (a very short side), the general scheme takes over.
_MAPPED_BLOWUP = 2.0


class MappedTooFine(Exception):
    """The default mapped layout would need more than ``_MAPPED_BLOWUP`` times the quads
    of a square grid of the same area (a very short side): the pieces take over."""


#: Extensions of CAD files, read with OpenCascade (OCP).
CAD_SUFFIXES = (".step", ".stp", ".brep")

#: How the interior point is picked when none is given: the area centroid, as in
#: the paper. Chosen by measurement (``benchmarks/interior_point.py``): over the
#: paper's models and 300 random convex polygons the centroid gave the better
#: worst element more often than the inscribed-circle centre (179 vs 129 domains
#: under "quads"); polylabel finds the same point as the inscribed circle.
DEFAULT_INTERIOR_POINT = "centroid"

NUMBERINGS = ("default", "paper")


def mesh(
    domain: Any,
    *,
    divisions: int | None = None,
    size: float | None = None,
    scheme: str | None = None,
    interior_point: Any = None,
    numbering: str = "default",
    smooth: bool | str | None = None,
    strict: bool = False,
    tolerance: float | None = None,
    progress: Any = None,
) -> QuadMesh:
    """Mesh a planar domain or the planar faces of a CAD shape with all-quadrilateral elements.

    A convex polygon is meshed by the schemes of Rathod et al.; a concave one, one with
    holes, and CAD faces (with curved edges) by conforming pieces that the paper's split
    meshes (``scheme="pieces"``, :mod:`cadquad._general`); CAD input goes through
    :func:`cadquad.cad.mesh_shape` (build123d), see there for ``strict`` and ``tolerance``.

    Parameters
    ----------
    domain : sequence of (x, y), shapely geometry, build123d shape, path or model name
        The polygon's vertices (either orientation; a repeated closing vertex is
        dropped), a shapely ``Polygon`` (holes allowed) or ``MultiPolygon`` (parts and
        holes may touch at points: they share the node there), a build123d ``Face`` / ``Sketch`` / ``Part`` / ``Solid`` / ``Compound``, a path to
        a ``.step`` / ``.stp`` / ``.brep`` file, a ``.json`` / ``.geojson`` polygon
        file, or a bundled model name (``cadquad.models.names()``).
    divisions : int, optional
        The paper's ``n``: even, at least 2. Every side of every subregion is
        divided into ``n`` equal parts (for ``"mapped"``: every side of every
        patch into ``n`` parts, as even as the polygon vertices on it allow).
    size : float, optional
        Target element size: no quad edge is longer than ``size``, with the
        smallest even ``n`` that achieves it. Give ``divisions`` or ``size``, not
        both; with neither, ``n = 4`` (:data:`DEFAULT_DIVISIONS`) for the paper's
        schemes and ``n = 8`` for ``"mapped"`` (:data:`DEFAULT_DIVISIONS_MAPPED`).
    scheme : {"mapped", "quads", "fan", "pieces", "triangles"}, optional
        ``"pieces"`` (the default for concave polygons, holes and CAD faces): Delaunay
        triangles merged greedily into convex quadrilaterals, each piece split as in
        the paper; ``"triangles"``: the same without merging (every piece a six-node
        triangle, split into three quads). Convex polygons only:
        ``"mapped"`` (the default for them, :data:`DEFAULT_SCHEME`): structured grids on
        a few logical quadrilaterals, smoothed; the best quads, see
        :mod:`cadquad._mapped`. ``"quads"``: the paper's quadrilateral subregions
        around the interior point (Figs 7-8); a quadrilateral is its own
        subregion and a triangle is refined directly. ``"fan"``: the earlier
        paper's triangles joining the interior point to every side (Programs
        4-5). With ``numbering="paper"`` the default is ``"quads"``.
    interior_point : (x, y) or {"centroid", "inscribed", "polylabel"}, optional
        The point the subregions meet at; it must lie strictly inside. ``None``
        uses :data:`DEFAULT_INTERIOR_POINT` where the scheme needs a point (not
        for triangles, nor for quadrilaterals under ``"quads"``). A point given
        for those is used: they are then decomposed around it.
    numbering : {"default", "paper"}
        ``"paper"`` numbers a single quadrilateral exactly as the paper does
        (Fig. 3c, eq. (5), Programs 1-3), with its diagonal 2-4 as given.
    smooth : bool or {"centroid", "laplace", "condition"}, optional
        Smooth the mesh afterwards (:meth:`QuadMesh.smoothed`); never inverts.
        Default (None): on for ``"mapped"``, off for the paper's schemes, which
        stay exactly the paper's (:data:`DEFAULT_SMOOTH`).
    strict : bool
        CAD input: refuse a shape with a non-planar face (default: skip it, with a
        warning naming it).
    tolerance : float, optional
        CAD input: the chord tolerance, the largest distance allowed between a
        curved edge and the mesh's straight boundary edges (default ``size / 50``).
    progress : bool or callable, optional
        Report the stages of long work (each CAD face, each smoothing sweep): ``True``
        shows a status line on stderr once the call has run for a second; a callable
        ``f(stage, done, total)`` is called instead. Default: nothing is shown.

    Returns
    -------
    QuadMesh
        With ``3 k n^2 / 4`` quads for a ``k``-gon around an interior point,
        ``3 n^2 / 2`` for a single quadrilateral and ``3 n^2 / 4`` for a triangle.

    Raises
    ------
    DomainError
        A self-intersecting, degenerate or non-finite polygon (or one with coordinates
        that are not numbers); a non-convex one under a convex-only scheme; rings closer
        than the tolerance without touching; a feature the pieces cannot mesh at this
        size (a sharp corner, a tiny hole, a narrow gap: named, with where it is); a
        domain whose mesh float64 cannot hold (elements below 2.2e-308); a CAD shape
        with no planar face, an open wire, a face below the tolerance, or
        (``strict=True``) a non-planar face.
    FormatError
        A file that does not exist or does not load.
    ParameterError
        Bad ``divisions``, ``size`` (for CAD input also: larger than the shape),
        ``scheme``, ``numbering``, ``smooth``, ``tolerance`` or interior point; an
        option that does not apply (``interior_point`` where the pieces mesh, for CAD
        input too; ``tolerance`` or ``strict=True`` for a polygon).
    MeshTooLargeError
        The mesh would not fit in memory (checked before allocating), or ``size``
        cannot be met.
    MissingDependencyError
        CAD input without build123d (``pip install 'cadquad[cad]'``).

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=4, scheme="quads")
    >>> len(m.quads), len(m.points)  # 3 n^2 / 2 and (n + 1)^2 + n^2 / 2
    (24, 33)
    >>> m = cadquad.mesh("six_sided", size=0.05, scheme="fan")
    >>> bool(m.validate().quads.shape[0] == 3 * 6 * m.divisions**2 // 4)
    True
    """
    with _progress.reporting(progress):
        return _dispatch(
            domain, divisions, size, scheme, interior_point, numbering, smooth, strict, tolerance
        )


def _dispatch(
    domain: Any,
    divisions: Any,
    size: Any,
    scheme: Any,
    interior_point: Any,
    numbering: Any,
    smooth: Any,
    strict: Any,
    tolerance: Any,
) -> QuadMesh:
    """:func:`mesh` without the progress reporting."""
    given = scheme
    if scheme is not None and scheme not in SCHEMES:
        raise ParameterError(f"unknown scheme {scheme!r}; choose one of: {', '.join(SCHEMES)}")
    if numbering not in NUMBERINGS:
        raise ParameterError(f"unknown numbering {numbering!r}; choose one of: {', '.join(NUMBERINGS)}")
    _check_divisions_and_size(divisions, size)
    _check_smooth(smooth)
    if _is_cad(domain):
        from cadquad.cad import mesh_shape

        if divisions is not None:
            raise ParameterError("CAD shapes are meshed by size: give size=, not divisions=")
        if interior_point is not None:
            raise ParameterError(
                f"interior_point={interior_point!r} is not used for a CAD shape: its faces are meshed "
                "by pieces, which have no interior point; leave interior_point unset"
            )
        return mesh_shape(
            _cad_model(domain) or domain,
            size=size,
            scheme=scheme or DEFAULT_GENERAL_SCHEME,
            smooth=True if smooth is None else smooth,
            strict=strict,
            tolerance=tolerance,
        )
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
    region = _general_region(domain, scheme)
    if region is not None:
        if interior_point is not None:
            raise ParameterError(
                f"interior_point={interior_point!r} is not used {_general_what(region, given)}: the "
                "pieces have no interior point; leave interior_point unset (the convex schemes use it)"
            )
        e = unit_exponent(shapely.get_coordinates(region))
        if not e:
            return _mesh_general(region, divisions, size, scheme or DEFAULT_GENERAL_SCHEME, numbering, smooth)
        # A very small or large region: meshed scaled by an exact power of two, then scaled back.
        work = scaled_geometry(region, e)
        return _unscaled(
            e,
            lambda: _mesh_general(
                work,
                divisions,
                _scaled_size(size, e, work),
                scheme or DEFAULT_GENERAL_SCHEME,
                numbering,
                smooth,
            ),
        )
    if scheme is None:  # the paper's numbering is the paper's scheme
        scheme = "quads" if numbering == "paper" else DEFAULT_SCHEME
    if scheme == "mapped" and numbering != "default":
        raise ParameterError("numbering='paper' is the paper's scheme; scheme='mapped' has its own numbering")
    if smooth is None:
        smooth = DEFAULT_SMOOTH[scheme]
    try:
        dom = as_domain(domain)
    except NonConvexError as exc:
        raise NonConvexError(
            f"{exc}; scheme {given!r} needs a convex polygon: leave scheme unset (or use "
            f"{' or '.join(repr(g) for g in GENERAL_SCHEMES)}) for concave domains"
        ) from None
    e = unit_exponent(dom.vertices)
    if not e:
        return _mesh_convex(dom, divisions, size, scheme, given, interior_point, numbering, smooth)
    # A very small or large polygon: its areas, centroid and cross products would under- or
    # overflow. Meshed scaled by an exact power of two (2**e) into a unit box, the same mesh
    # scaled: scaled back, it is the polygon's mesh.
    ip = interior_point
    if ip is not None and not isinstance(ip, str):
        ip = scaled(resolve_interior_point(dom, ip), e)  # checked (and named) as given
    work_dom = replace(dom, vertices=scaled(dom.vertices, e))
    work_size = _scaled_size(size, e, work_dom.polygon)
    return _unscaled(
        e, lambda: _mesh_convex(work_dom, divisions, work_size, scheme, given, ip, numbering, smooth)
    )


def _mesh_convex(
    dom: Domain,
    divisions: int | None,
    size: float | None,
    scheme: str,
    given: str | None,
    interior_point: Any,
    numbering: str,
    smooth: Any,
) -> QuadMesh:
    """The convex schemes on a validated polygon (``given``: the scheme the user asked for)."""
    choice: dict[str, int] = {}  # the mapped layout, chosen once
    # With the default scheme and a size, a mapped layout dividing whole patches finely
    # (a very short side) is not even built: the pieces grade locally instead.
    # (Not when an interior point was asked for: the pieces have none; the mapped mesh keeps it.)
    blowup = given is None and interior_point is None and size is not None and scheme == "mapped"
    cap = _MAPPED_BLOWUP * (dom.area / float(size)) / float(size) if blowup else None  # inf, not 0-division

    def generate(shrink: float) -> QuadMesh:
        h = None if size is None else float(size) * shrink
        if scheme == "mapped":
            return _mapped(dom, divisions, h, interior_point, choice, max_quads=cap)
        return _paper(dom, divisions, h, scheme, interior_point, numbering)

    try:
        out = generate(1.0)
        if size is not None:
            # The paper's schemes meet the size exactly by construction; a mapped grid may
            # stretch an edge a little: tighten its target until it does. Only the grid is
            # made again (milliseconds), never the smoothing, which keeps every edge within
            # the size itself (max_edge).
            shrink = 1.0
            for _ in range(12):
                longest = _longest_edge(out)
                if longest <= size * (1 + 1e-9):
                    break
                shrink *= min(0.97, 0.99 * size / longest)  # at least 3% tighter each time
                out = generate(shrink)
            else:
                if scheme != "mapped":
                    raise MeshTooLargeError(
                        f"could not meet size={size!r}: the longest edge stays {longest:.6g}"
                    )
                # A layout whose chains hold many short sides can keep one edge long: the
                # paper's scheme meets any size exactly, so it takes over.
                out = _paper(dom, None, size, "quads", interior_point, "default")
    except MappedTooFine:
        import shapely

        from cadquad.errors import CadquadError

        try:  # the pieces' count stays within 3x of a square's
            return _mesh_general(
                shapely.Polygon(dom.vertices), None, size, DEFAULT_GENERAL_SCHEME, numbering, None
            )
        except CadquadError:  # a sliver the pieces cannot take either: the mapped mesh after all
            cap = None
            out = generate(1.0)
    if smooth:
        method = smooth if isinstance(smooth, str) else None
        out = out.smoothed(method=method, max_edge=None if size is None else float(size))
    if scheme == "mapped" and not _strictly_convex(out):
        # Last safety net for extreme slivers (angles of a tenth of a degree), where
        # rounding can flip a corner of a nearly flat quad: the paper's scheme, unsmoothed.
        out = _paper(dom, divisions if size is None else None, size, "quads", interior_point, "default")
    return out


def _check_smooth(smooth: Any) -> None:
    if smooth is None or isinstance(smooth, (bool, np.bool_)):
        return
    if isinstance(smooth, str) and smooth in SMOOTHING_METHODS:
        return
    raise ParameterError(
        f"smooth must be True, False, None or a method ({', '.join(SMOOTHING_METHODS)}), got {smooth!r}"
        + ("" if isinstance(smooth, str) else f" ({type(smooth).__name__})")
    )


def _general_what(region: Any, given: str | None) -> str:
    """How the message refusing an interior point names what the pieces mesh."""
    if given in GENERAL_SCHEMES:
        return f"by scheme {given!r}"
    if isinstance(region, shapely.MultiPolygon):
        return f"for a region of {len(region.geoms)} parts, which is meshed by pieces"
    if len(region.interiors):
        return f"for a polygon with {len(region.interiors)} hole(s), which is meshed by pieces"
    return "for a concave polygon, which is meshed by pieces"


def _scaled_size(size: Any, e: int, work: Any) -> float | None:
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


def _unscaled(e: int, make: Callable[[], QuadMesh]) -> QuadMesh:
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
        interior_point=None if out.interior_point is None else scaled(out.interior_point, -e),
        subregions=tuple(scaled(c, -e) for c in out.subregions),
    )


def _is_cad(domain: Any) -> bool:
    """A build123d / OCP shape, a path to a CAD file, or a bundled CAD part's name."""
    if isinstance(domain, (str, os.PathLike)):
        return os.fspath(domain).lower().endswith(CAD_SUFFIXES) or _cad_model(domain) is not None
    mod = type(domain).__module__ or ""
    return mod.startswith(("build123d", "OCP")) or hasattr(domain, "wrapped") and hasattr(domain, "faces")


def _cad_model(domain: Any) -> Any:
    """The STEP file of a bundled CAD part named ``domain`` (not shadowing a file of that name)."""
    from cadquad import models

    if isinstance(domain, str) and not os.path.exists(domain):
        return models.cad_path(domain)
    return None


def _general_region(domain: Any, scheme: str | None) -> Any:
    """The shapely region to mesh with a general scheme, or None for the convex path:
    a general scheme asked for, or (no scheme given) holes, several parts or a
    concave outline."""
    from cadquad._region import as_region

    if isinstance(domain, shapely.geometry.base.BaseGeometry):
        raw: Any = domain
    elif isinstance(domain, (str, os.PathLike, Domain)) or (
        hasattr(domain, "vertices") and hasattr(domain, "source")
    ):
        # A polygon file, bundled model or checked polygon: its vertices as given (a
        # GeoJSON file with holes or several polygons gives a shapely geometry).
        raw = _vertices_of(domain)
    else:
        raw = domain
    if scheme in GENERAL_SCHEMES:
        return as_region(raw)
    if scheme is not None:
        return None
    if isinstance(raw, shapely.MultiPolygon) or (isinstance(raw, shapely.Polygon) and len(raw.interiors)):
        return as_region(raw)
    try:
        as_domain(domain)
    except NonConvexError:
        return as_region(raw)
    return None


def _vertices_of(domain: Any) -> Any:
    """The raw vertices of a polygon file, bundled model or :class:`Domain` (in the order
    the user gave them; not yet validated)."""
    if isinstance(domain, (str, os.PathLike)):
        from cadquad._polyfile import load_polygon_source

        return load_polygon_source(domain)[0]
    if isinstance(domain, Domain):
        v = np.empty_like(domain.vertices)
        v[domain.user_index] = domain.vertices
        return v
    return domain.vertices


def _mesh_general(
    region: Any, divisions: Any, size: Any, scheme: str, numbering: str, smooth: Any
) -> QuadMesh:
    from cadquad._region import default_size, mesh_region, size_for_divisions

    if numbering != "default":
        raise ParameterError(
            f"numbering='paper' is the paper's numbering of a quadrilateral; not for {scheme!r}"
        )
    if size is None:
        size = size_for_divisions(region, divisions) if divisions is not None else default_size(region)
    smooth = DEFAULT_SMOOTH[scheme] if smooth is None else smooth
    _check_memory(
        *_general_estimate(region, float(size)),
        what=f"size = {float(size):.3g}",
        per_quad=_memory.GENERAL_BYTES_PER_QUAD,
    )
    out = mesh_region(region, float(size), scheme, smooth)
    longest = _longest_edge(out)
    if longest > float(size) * (1 + 1e-9):
        raise MeshTooLargeError(f"could not meet size={size!r}: the longest edge is {longest:.6g}")
    problems = out._problems()
    if problems:  # never hand out a mesh that validate() rejects
        raise InvalidMeshError(
            f"cadquad could not mesh this region validly at size={float(size):g} (please report it); "
            + "; ".join(problems)
        )
    return out


def _general_estimate(region: Any, size: float) -> tuple[int, int, int, int]:
    """Nodes and quads of a general mesh, about (area / size^2 and the boundary's share)."""
    per_area = region.area / size**2
    per_length = region.length / size
    if not math.isfinite(per_area) or per_area > 1e12:
        raise MeshTooLargeError(
            f"size={size!r} asks for about {per_area:.3g} quads on a region of area {region.area:.6g}; far too many"
        )
    quads = int(1.5 * per_area + 2 * per_length) + 16
    return quads + int(per_length), quads, 0, 0


def _strictly_convex(m: QuadMesh) -> bool:
    from cadquad._quality import corner_cross

    xy = m.points[m.quads]
    return bool(np.all(corner_cross(xy - xy[:, :1]) > 0))


def _boundary_ring(quads: np.ndarray, n: int) -> np.ndarray:
    """The boundary nodes of a disc-like quad mesh in counter-clockwise order, found by
    list ranking on the successor map (pointer doubling: no loop over nodes)."""
    e = quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    key = np.minimum(e[:, 0], e[:, 1]) * np.int64(n) + np.maximum(e[:, 0], e[:, 1])
    _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    directed = e[cnt[inv.ravel()] == 1]
    nodes = np.unique(directed[:, 0])
    succ = np.searchsorted(nodes, directed[np.argsort(directed[:, 0]), 1])  # index of the next node
    m = len(nodes)
    last = int(np.flatnonzero(succ == 0)[0])  # the node before node 0: cut the cycle there
    dist = np.ones(m, dtype=np.int64)
    dist[last] = 0
    nxt = succ.copy()
    nxt[last] = last
    for _ in range(int(np.ceil(np.log2(max(m, 2)))) + 1):  # a loop over doublings, not nodes
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
    return nodes[np.argsort(-dist, kind="stable")]


def _longest_edge(m: QuadMesh) -> float:
    e = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    return float(np.sqrt((e * e).sum(axis=1).max())) if len(e) else 0.0


def _mapped(
    dom: Any,
    divisions: Any,
    size: Any,
    interior_point: Any,
    choice: dict[str, int] | None = None,
    max_quads: float | None = None,
) -> QuadMesh:
    """The mapped mesh; raises :class:`MappedTooFine` when its layout needs more than
    ``max_quads`` quads (checked on the layout's counts, before anything is built)."""
    from cadquad._mapped import LayoutTooFine, mapped_mesh

    v = dom.vertices
    origin = 0.5 * (v.min(axis=0) + v.max(axis=0))
    local = v - origin
    ip = resolve_interior_point(dom, DEFAULT_INTERIOR_POINT if interior_point is None else interior_point)
    side = np.hypot(*(np.roll(local, -1, axis=0) - local).T)
    n = DEFAULT_DIVISIONS_MAPPED if divisions is None and size is None else divisions
    h = float(size) if size is not None else float(side.max()) / int(n)
    per_side = math.sqrt(dom.area) / h
    if not math.isfinite(per_side) or per_side > 1e8:
        raise MeshTooLargeError(
            f"size={h!r} asks for about {per_side:.3g} elements across a domain of area {dom.area:.6g}; far too many"
        )
    what = f"h = {h:.3g}" if size is not None else f"n = {n}"

    def budget(n_nodes: int, n_quads: int) -> None:  # the chosen layout's exact counts
        if max_quads is not None and n_quads > max_quads:
            raise MappedTooFine(n_quads)
        _check_memory(n_nodes, n_quads, 0, 0, what=what, per_quad=_memory.MAPPED_BYTES_PER_QUAD)

    points = [ip - origin]
    if interior_point is None:  # also try the centre of the largest inscribed circle
        points.append(resolve_interior_point(dom, "inscribed") - origin)
    try:
        made = mapped_mesh(
            local, points, h, None if size is not None else int(n), choice, budget=budget, max_quads=max_quads
        )
    except LayoutTooFine:
        raise MappedTooFine(max_quads) from None
    if made is None:  # no structured layout is valid: the paper's quads instead
        return _paper(dom, divisions, size, "quads", interior_point, "default")
    pts, quads, _layout, patches = made
    pts = pts + origin
    # Sides: the boundary in order, by topology (each boundary edge, directed as its
    # counter-clockwise quad holds it, gives the next node), cut at the polygon's vertices
    # (every vertex is a node of a mapped mesh: the nearest boundary node to it).
    k = len(v)
    ring = _boundary_ring(quads, len(pts))
    xb = pts[ring]
    vert_pos = np.argmin(np.hypot(*(xb[:, None, :] - v[None]).transpose(2, 0, 1)), axis=0)
    ring = np.roll(ring, -int(vert_pos[0]))  # start at vertex 0
    vert_pos = (vert_pos - vert_pos[0]) % len(ring)
    point_sets = {}
    edge_sets = {}
    for i in range(k):
        lo, hi = int(vert_pos[i]), int(vert_pos[(i + 1) % k]) or len(ring)
        nodes = np.concatenate([ring, ring[:1]])[lo : hi + 1]
        pts[nodes[0]], pts[nodes[-1]] = v[i], v[(i + 1) % k]  # the vertices exactly as given
        point_sets[dom.side_names[i]] = nodes
        edge_sets[dom.side_names[i]] = np.stack([nodes[:-1], nodes[1:]], axis=1)
    for a in (pts, quads):
        a.flags.writeable = False
    return QuadMesh(
        points=pts,
        quads=quads,
        point_sets=point_sets,
        edge_sets=edge_sets,
        polygon=dom.vertices,
        divisions=None if size is not None else int(n),
        scheme="mapped",
        interior_point=ip,
        subregions=tuple(c + origin for c in patches),
    )


def _paper(
    domain: Any, divisions: Any, size: Any, scheme: str, interior_point: Any, numbering: str
) -> QuadMesh:
    dom = as_domain(domain)  # already a Domain from mesh(), which checked divisions and size
    k = len(dom.vertices)

    needs_point = not (k == 3 or (k == 4 and scheme == "quads"))
    ip = None
    if interior_point is not None or needs_point:
        ip = resolve_interior_point(dom, DEFAULT_INTERIOR_POINT if interior_point is None else interior_point)
    if numbering == "paper" and (k != 4 or scheme != "quads" or ip is not None):
        raise ParameterError(
            "numbering='paper' is the paper's numbering of a single quadrilateral "
            f"(Fig. 3c, eq. (5)); this domain has {k} sides"
            + (" and an interior point" if ip is not None and k == 4 else "")
            + f" under scheme {scheme!r}"
        )

    # Work about the centre of the bounding box: keeps precision far from the origin.
    origin = 0.5 * (dom.vertices.min(axis=0) + dom.vertices.max(axis=0))
    local = dom.vertices - origin
    plan = decompose(local, scheme, None if ip is None else ip - origin)
    if numbering == "paper":
        plan = type(plan)(plan.corners, plan.triangles[:0], ((0, 1, 2, 3),), None)
        tris_for_size = np.array([[0, 1, 3], [2, 3, 1]])
    else:
        tris_for_size = plan.triangles
    n = (
        divisions
        if divisions is not None
        else (
            _divisions_for_size(plan.corners, tris_for_size, size) if size is not None else DEFAULT_DIVISIONS
        )
    )
    n = int(n)
    n_nodes, n_quads, n_t6 = plan_counts(len(plan.corners), tris_for_size, n)
    if numbering == "paper":
        n_nodes, n_quads, n_t6 = (n + 1) ** 2 + n * n // 2, 3 * n * n // 2, n * n // 2
    _check_memory(n_nodes, n_quads, n_t6, n)

    sides = [(i, (i + 1) % k) for i in range(k)]
    if numbering == "paper":
        ref = refine_paper_quad(plan.corners, n)
    else:
        ref = refine(plan.corners, plan.triangles, n, sides)
    points = ref.points
    points += origin
    points[:k] = dom.vertices  # corners exactly as given (Program 1's nodes 1-4 too)
    if ip is not None and numbering != "paper":
        points[k] = ip
    point_sets = dict(zip(dom.side_names, ref.side_nodes, strict=True))
    edge_sets = {name: np.stack([s[:-1], s[1:]], axis=1) for name, s in point_sets.items()}
    for a in (points, ref.quads, ref.triangles6):
        a.flags.writeable = False
    return QuadMesh(
        points=points,
        quads=ref.quads,
        triangles6=ref.triangles6,
        point_sets=point_sets,
        edge_sets=edge_sets,
        polygon=dom.vertices,
        divisions=n,
        scheme=scheme,
        numbering=numbering,
        interior_point=ip,
        subregions=tuple(plan.corners[list(s)] + origin for s in plan.subregions),
    )


def _check_divisions_and_size(divisions: Any, size: Any) -> None:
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
    if size is not None:
        if isinstance(size, bool) or not isinstance(size, numbers.Real):
            raise ParameterError(f"size must be a positive number, got {size!r}")
        if not math.isfinite(size) or size <= 0:
            raise ParameterError(f"size must be a positive finite number, got {size!r}")


def _divisions_for_size(corners: np.ndarray, triangles: np.ndarray, size: float) -> int:
    """Smallest even n with no quad edge longer than ``size``.

    The six-node triangles of a subregion triangle are similar copies scaled by
    ``2/n``; their quads' edges are half-sides (``side / n``) and centroid-midpoint
    segments (``median / (1.5 n)``, always shorter than the longest side / n). So
    the longest quad edge is exactly ``L / n``, ``L`` the longest subregion edge.
    """
    t = corners[triangles]
    e = t - np.roll(t, -1, axis=1)
    longest = float(np.hypot(e[..., 0], e[..., 1]).max())
    ratio = longest / float(size)
    if not math.isfinite(ratio) or ratio > 1e15:
        raise MeshTooLargeError(
            f"size={size!r} asks for about {ratio:.3g} divisions of the longest subregion edge "
            f"({longest:.6g}); far too many"
        )
    n = max(2, 2 * math.ceil(ratio / 2))
    if n > 2 and longest / (n - 2) <= size * (1 + 1e-12):
        n -= 2  # ceil overshot by rounding
    return n


def estimate_bytes(n_nodes: int, n_quads: int, n_t6: int, n: int) -> int:
    """Peak memory of a refinement: the outputs plus one subregion's index template."""
    outputs = 16 * n_nodes + 32 * n_quads + 56 * n_t6
    template = 120 * (n + 1) ** 2  # rr lookup, index templates and their temporaries
    return outputs + template


def _check_memory(
    n_nodes: int, n_quads: int, n_t6: int, n: int, what: str | None = None, per_quad: int | None = None
) -> None:
    need = (
        estimate_bytes(n_nodes, n_quads, n_t6, n) if per_quad is None else per_quad * n_quads + 64 * n_nodes
    )
    _memory.check(
        need, f"the mesh would have {n_quads:,} quads and {n_nodes:,} nodes ({what or f'n = {n}'}) and"
    )
