"""``cadquad.mesh``: the input classified once, a scheme from the registry, one fallback policy.

:func:`mesh` checks the options, classifies the domain once (:mod:`cadquad.domains.classify`:
a CAD shape, a general region or a convex polygon), meshes it with the scheme asked for
or the default for its kind (:data:`cadquad.schemes.REGISTRY`), and records in the
mesh's ``info`` how it was made (:class:`~cadquad.quadmesh.MeshInfo`). The option checks
are in :mod:`cadquad.api.options`, the meshing of very small or large domains scaled by a
power of two in :mod:`cadquad.api.scaling`.

The fallback policy
-------------------
:data:`FALLBACKS` lists every case in which :func:`mesh` meshes with another scheme
than the one asked for (or the default). Each one taken is recorded in
``mesh.info.fallbacks`` as ``(from_scheme, to_scheme, why)``; when the scheme was asked
for explicitly, a :class:`~cadquad.errors.FallbackWarning` names it too.

=============  ======  ======  ===============================================================
rule           from    to      when
=============  ======  ======  ===============================================================
too-fine       mapped  pieces  no scheme asked, a size given, no interior point: the mapped
                               layout would need more than 2 x area / size^2 quads (a very
                               short side) and its mesh is worse than the pieces' (below);
                               the pieces grade locally instead
pieces-failed  pieces  mapped  after too-fine: the pieces cannot mesh the polygon either (a
                               sliver): the mapped mesh after all
no-layout      mapped  quads   no mapped layout gives strictly convex quads covering the
                               polygon once (extreme slivers)
size-unmet     mapped  quads   a size given: the mapped grid's longest edge stays above it
                               after 12 ever tighter grids; the paper's scheme meets any size
flipped        mapped  quads   after smoothing, rounding flipped a corner of the mapped mesh
                               (angles of a tenth of a degree): the paper's quads, unsmoothed
sliver         quads   pieces  no scheme asked, after no-layout, size-unmet or flipped: a
                               subregion of the paper's scheme is a sliver (a side far
                               shorter than the polygon); asked for, it is an error
=============  ======  ======  ===============================================================

The cap is judged on the counts that meet the size: a layout the size loop must tighten
over it gives way to the other layouts, judged again at the size asked, and the mesh is
then kept as one over the cap is (no worse than the pieces'). Over the cap, the
mapped mesh is kept when it is no worse than the pieces' mesh (:data:`KEPT_MEAN`): the
pieces' mesh is made (the fallback's), and where a mapped layout needs no more quads than
it (counts known before any grid) and could win (no corner flat by construction, above a
rescue's floor: bounds from the layout alone), the mapped mesh is made with the pieces'
count as its cap; kept when it meets the size with no other fallback, its worst scaled
Jacobian is at least the pieces' (within 1e-9) and its mean at most :data:`KEPT_MEAN`
lower, recorded with both meshes' figures in ``mesh.info.decisions``.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

import shapely

from cadquad._base import progress as _progress
from cadquad._base.tolerance import size_met
from cadquad.api.options import (
    NUMBERINGS,
    check_cad_options,
    check_conform,
    check_divisions_and_size,
    check_layers,
    check_numbering,
    check_polygon_options,
    check_smooth,
    general_what,
)
from cadquad.api.scaling import scaled_size, unscaled
from cadquad.domains.classify import cad_model, classify, is_cad
from cadquad.domains.polygon import DEFAULT_INTERIOR_POINT, Domain, resolve_interior_point
from cadquad.domains.sizing import Field, check_graded_options, graded_region, is_graded, size_field
from cadquad.errors import (
    CadquadError,
    DegenerateDomainError,
    FallbackWarning,
    MeshTooLargeError,
    NonConvexError,
    ParameterError,
)
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.scale import scaled, scaled_geometry, unit_exponent
from cadquad.kernels.validity import strictly_convex
from cadquad.quadmesh import Fallback, QuadMesh
from cadquad.schemes import DEFAULT_SMOOTH, GENERAL_SCHEMES, REGISTRY, SCHEMES
from cadquad.schemes import scheme as get_scheme
from cadquad.schemes.mapped.assemble import DEFAULT_DIVISIONS_MAPPED, MappedTooFine, NoMappedLayout
from cadquad.schemes.paper.assemble import DEFAULT_DIVISIONS
from cadquad.schemes.pieces.params import DEFAULT as PIECES_DEFAULT
from cadquad.schemes.pieces.params import PiecesParams
from cadquad.schemes.pieces.region import longest_edge

__all__ = [
    "mesh",
    "FALLBACKS",
    "FallbackRule",
    "DEFAULT_DIVISIONS",
    "DEFAULT_DIVISIONS_MAPPED",
    "DEFAULT_SCHEME",
    "DEFAULT_GENERAL_SCHEME",
    "DEFAULT_SMOOTH",
    "DEFAULT_INTERIOR_POINT",
    "MAPPED_BLOWUP",
    "KEPT_MEAN",
    "NUMBERINGS",
    "SCHEMES",
]

#: The default scheme, chosen by measurement (``benchmarks/quality_table.py``, in
#: the README): structured patches, smoothed, beat the paper's split on every
#: domain measured and Gmsh's Blossom full-quad on all but one.
DEFAULT_SCHEME = "mapped"

#: The scheme for domains the convex schemes cannot take (concave corners, holes,
#: curved edges, CAD faces), chosen by measurement: on the plate with four holes
#: (README), merged pieces beat the plain three-quad split ("triangles") on the
#: worst quad, the mean and the count.
DEFAULT_GENERAL_SCHEME = "pieces"

#: When the default mapped scheme gives more than this many times ``area / size^2``
#: quads (a very short side), the general scheme takes over (rule ``too-fine``).
MAPPED_BLOWUP = 2.0

#: Over the cap, a mapped mesh with no more quads than the pieces', a worst scaled
#: Jacobian at least theirs and a mean at most this much lower is kept (``info.decisions``).
KEPT_MEAN = 0.01


@dataclass(frozen=True)
class FallbackRule:
    """One rule of the fallback policy (see the module docstring)."""

    name: str
    from_scheme: str
    to_scheme: str
    when: str


#: The fallback policy of :func:`mesh`, by rule name (see the module docstring).
FALLBACKS: dict[str, FallbackRule] = {
    r.name: r
    for r in (
        FallbackRule(
            "too-fine", "mapped", "pieces", "the mapped layout would need over 2 x area / size^2 quads"
        ),
        FallbackRule("pieces-failed", "pieces", "mapped", "the pieces cannot mesh the polygon either"),
        FallbackRule("no-layout", "mapped", "quads", "no mapped layout gives strictly convex quads"),
        FallbackRule("size-unmet", "mapped", "quads", "the mapped grid cannot meet the size"),
        FallbackRule("flipped", "mapped", "quads", "smoothing flipped a corner of the mapped mesh"),
        FallbackRule("sliver", "quads", "pieces", "a subregion of the paper's scheme is a sliver"),
    )
}


class _Record:
    """What one :func:`mesh` call did: the fallbacks taken (a warning for each that leaves
    a scheme asked for explicitly) and the seconds per stage."""

    def __init__(self, asked: str | None) -> None:
        self.asked = asked
        self.fallbacks: list[Fallback] = []
        self.decisions: list[str] = []
        self.timings: list[tuple[str, float]] = []

    def fallback(self, rule: str, detail: str) -> None:
        r = FALLBACKS[rule]
        why = f"{r.when} ({rule}: {detail})"
        self.fallbacks.append(Fallback(r.from_scheme, r.to_scheme, why))
        if self.asked == r.from_scheme:
            warnings.warn(
                f"scheme={self.asked!r} could not mesh this domain: {why}; meshed by {r.to_scheme!r} instead",
                FallbackWarning,
                stacklevel=5,
            )

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings.append((name, time.perf_counter() - t0))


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
    layers: int = 0,
    conform: bool = False,
) -> QuadMesh:
    """Mesh a planar domain or the planar faces of a CAD shape with all-quadrilateral elements.

    A convex polygon is meshed by the schemes of Rathod et al.; a concave one, one with
    holes, and CAD faces (with curved edges) by conforming pieces that the paper's split
    meshes (``scheme="pieces"``, :mod:`cadquad.schemes.pieces`); CAD input goes through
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
        The paper's ``n``: even, at least 2: every side of every subregion into ``n``
        equal parts (``"mapped"``: every patch side, as even as its vertices allow).
    size : float, optional
        Target element size: no quad edge longer than ``size``, with the smallest even
        ``n`` that achieves it (``"mapped"``: each patch side its own count, by interval
        assignment, :mod:`cadquad.schemes.mapped.intervals`). Give ``divisions`` or
        ``size``, not both; with neither, ``n = 4`` (:data:`DEFAULT_DIVISIONS`) for the
        paper's schemes, ``n = 8`` for ``"mapped"`` (:data:`DEFAULT_DIVISIONS_MAPPED`).
    scheme : {"mapped", "quads", "fan", "pieces", "triangles"}, optional
        ``"pieces"`` (the default for concave polygons, holes and CAD faces): Delaunay
        triangles merged greedily into convex quadrilaterals, each piece split as in
        the paper; ``"triangles"``: the same without merging (every piece a six-node
        triangle, split into three quads). Convex polygons only:
        ``"mapped"`` (the default for them, :data:`DEFAULT_SCHEME`): structured grids on
        a few logical quadrilaterals, smoothed; the best quads, see
        :mod:`cadquad.schemes.mapped`. ``"quads"``: the paper's quadrilateral subregions
        around the interior point (Figs 7-8); a quadrilateral is its own subregion and a triangle is refined
        directly. ``"fan"``: the earlier paper's triangles joining the interior point to every side (Programs
        4-5). With ``numbering="paper"`` the default is ``"quads"``.
    interior_point : (x, y) or {"centroid", "inscribed", "polylabel"}, optional
        The point the subregions meet at; it must lie strictly inside. ``None`` uses :data:`DEFAULT_INTERIOR_POINT`
        where the scheme needs a point (not for triangles, nor for quadrilaterals under ``"quads"``). A point
        given for those is used: they are then decomposed around it.
    numbering : {"default", "paper"}
        ``"paper"`` numbers a single quadrilateral exactly as the paper does
        (Fig. 3c, eq. (5), Programs 1-3), with its diagonal 2-4 as given.
    smooth : bool or {"centroid", "laplace", "condition"}, optional
        Smooth the mesh afterwards (:meth:`QuadMesh.smoothed`); never inverts. Default (None): on for
        ``"mapped"``, off for the paper's schemes, which stay exactly the paper's (:data:`DEFAULT_SMOOTH`).
    strict : bool
        CAD input: refuse a shape with a non-planar face (default: skip it, with a warning naming it).
    tolerance : float, optional
        CAD input: the chord tolerance, the largest distance allowed between a
        curved edge and the mesh's straight boundary edges (default ``size / 50``).
    progress : bool or callable, optional
        Report the stages of long work (each CAD face, each smoothing sweep): ``True``
        shows a status line on stderr once the call has run for a second; a callable
        ``f(stage, done, total)`` is called instead. Default: nothing is shown.
    layers : int
        Rows of quads along every boundary loop where the pieces mesh (rings around holes), the pieces inside
        (``docs/graded.md``); rows cut short (thin walls, slots) are in ``info.fallbacks``. Default 0: none.
    conform : bool
        CAD input: imprint touching solids so the faces and edges where they touch are meshed once and shared
        (:mod:`cadquad.cad.imprint`). Default: each solid meshed on its own nodes (sets ``solid_k`` either way).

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
    check_layers(layers, scheme)
    check_conform(conform, is_cad(domain))
    pieces = replace(PIECES_DEFAULT, rows=int(layers))  # what the pieces mesh with, rows included
    with _progress.reporting(progress):
        rec = _Record(scheme)
        run = "pieces" if layers and scheme is None else scheme  # rows: a convex polygon by pieces too
        opts = (interior_point, numbering, smooth, strict, tolerance, rec, pieces, conform)
        out = _dispatch(domain, divisions, size, run, *opts)
    return replace(
        out,
        info=replace(
            out.info,
            asked=scheme,
            size=None if size is None or is_graded(size) else float(size),
            fallbacks=(*out.info.fallbacks, *rec.fallbacks),  # the layers' notes first
            decisions=(*out.info.decisions, *rec.decisions),
            timings=tuple(rec.timings),
        ),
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
    rec: _Record,
    pieces: PiecesParams,
    conform: bool = False,
) -> QuadMesh:
    """:func:`mesh` without the progress reporting and the provenance; ``pieces``: the
    parameters of the pieces mesher (``layers=`` is their ``rows``)."""
    if is_graded(size) and not is_cad(domain):  # a CAD shape's graded size: cadquad.cad.graded
        return _dispatch_graded(
            domain, size, scheme, smooth, rec, pieces, divisions, numbering, tolerance, strict, interior_point
        )
    given = scheme
    if scheme is not None:
        get_scheme(scheme)  # a known scheme, or a ParameterError listing them
    check_numbering(numbering)
    check_divisions_and_size(divisions, size)
    check_smooth(smooth)
    if is_cad(domain):
        from cadquad.cad import mesh_conformed, mesh_shape

        check_cad_options(divisions, interior_point)
        with rec.stage("mesh"):
            return (mesh_conformed if conform else mesh_shape)(
                cad_model(domain) or domain,
                size=size,
                scheme=scheme or DEFAULT_GENERAL_SCHEME,
                smooth=True if smooth is None else smooth,
                strict=strict,
                tolerance=tolerance,
                layers=pieces.rows,
            )
    check_polygon_options(tolerance, strict)
    with rec.stage("classify"):
        found = classify(domain, None if scheme is None else get_scheme(scheme).kind)
    region = found.region
    if region is not None:
        if interior_point is not None:
            raise ParameterError(
                f"interior_point={interior_point!r} is not used {general_what(region, given)}: the "
                "pieces have no interior point; leave interior_point unset (the convex schemes use it)"
            )
        general = get_scheme(scheme or DEFAULT_GENERAL_SCHEME)
        smooth = general.smooth if smooth is None else smooth
        e = unit_exponent(shapely.get_coordinates(region))
        with rec.stage("mesh"):
            if not e:
                return general.mesh(
                    region, divisions=divisions, size=size, numbering=numbering, smooth=smooth, params=pieces
                )
            # A very small or large region: meshed scaled by an exact power of two, then scaled back.
            work = scaled_geometry(region, e)
            return unscaled(
                e,
                lambda: general.mesh(
                    work,
                    divisions=divisions,
                    size=scaled_size(size, e, work),
                    numbering=numbering,
                    smooth=smooth,
                    params=pieces,
                ),
            )
    if scheme is None:  # the paper's numbering is the paper's scheme
        scheme = "quads" if numbering == "paper" else DEFAULT_SCHEME
    if scheme == "mapped" and numbering != "default":
        raise ParameterError("numbering='paper' is the paper's scheme; scheme='mapped' has its own numbering")
    if smooth is None:
        smooth = get_scheme(scheme).smooth
    try:
        dom = found.domain()
    except NonConvexError as exc:
        raise NonConvexError(
            f"{exc}; scheme {given!r} needs a convex polygon: leave scheme unset (or use "
            f"{' or '.join(repr(g) for g in GENERAL_SCHEMES)}) for concave domains"
        ) from None
    e = unit_exponent(dom.vertices)
    if not e:
        return _mesh_convex(dom, divisions, size, scheme, given, interior_point, numbering, smooth, rec)
    # A very small or large polygon: its areas, centroid and cross products would under- or
    # overflow. Meshed scaled by an exact power of two (2**e) into a unit box, the same mesh
    # scaled: scaled back, it is the polygon's mesh.
    ip = interior_point
    if ip is not None and not isinstance(ip, str):
        ip = scaled(resolve_interior_point(dom, ip), e)  # checked (and named) as given
    work_dom = replace(dom, vertices=scaled(dom.vertices, e))
    work_size = scaled_size(size, e, work_dom.polygon)
    return unscaled(
        e, lambda: _mesh_convex(work_dom, divisions, work_size, scheme, given, ip, numbering, smooth, rec)
    )


def _dispatch_graded(
    domain: Any, size: Any, scheme: Any, smooth: Any, rec: _Record, pieces: PiecesParams, *opts: Any
) -> QuadMesh:
    """:func:`mesh` with a graded size (:mod:`cadquad.domains.sizing`): by the pieces, convex or not."""
    general = get_scheme(scheme or DEFAULT_GENERAL_SCHEME)  # known, or a ParameterError listing them
    check_smooth(smooth)
    check_graded_options(size, scheme, GENERAL_SCHEMES, *opts)
    region = graded_region(domain)
    field, e = size_field(size, region.bounds), unit_exponent(shapely.get_coordinates(region))
    smooth = general.smooth if smooth is None else smooth
    with rec.stage("mesh"):
        if not e:
            return general.mesh(region, size=field, smooth=smooth, params=pieces)
        work = scaled_geometry(region, e)  # a very small or large region: scaled by 2**e, then back
        local = field.local((0, 0), 2.0**-e) if isinstance(field, Field) else scaled_size(field, e, work)
        return unscaled(e, lambda: general.mesh(work, size=local, smooth=smooth, params=pieces))


def _mesh_convex(
    dom: Domain,
    divisions: int | None,
    size: float | None,
    scheme: str,
    given: str | None,
    interior_point: Any,
    numbering: str,
    smooth: Any,
    rec: _Record,
) -> QuadMesh:
    """The convex schemes on a validated polygon (``given``: the scheme the user asked for),
    with the rules of :data:`FALLBACKS`, each recorded in ``rec``."""
    choice: dict[str, int] = {}  # the mapped layout, chosen once
    # With the default scheme and a size, a mapped layout dividing whole patches finely
    # (a very short side) is not even built: the pieces grade locally instead.
    # (Not when an interior point was asked for: the pieces have none; the mapped mesh keeps it.)
    blowup = given is None and interior_point is None and size is not None and scheme == "mapped"
    cap = MAPPED_BLOWUP * (dom.area / float(size)) / float(size) if blowup else None  # inf, not 0-division

    def paper(dom: Any, **kw: Any) -> QuadMesh:
        try:
            return REGISTRY["quads"].mesh(dom, **kw)
        except DegenerateDomainError as exc:
            if given is not None:  # a scheme asked for: its refusal stands
                raise
            # The default scheme: the pieces take a sliver subregion's polygon (a side
            # far shorter than the rest), as they take any polygon.
            rec.fallback("sliver", str(exc))
            general = REGISTRY[DEFAULT_GENERAL_SCHEME]
            return general.mesh(
                shapely.Polygon(dom.vertices),
                divisions=kw.get("divisions"),
                size=kw.get("size"),
                smooth=False,
            )

    def generate(shrink: float) -> QuadMesh:
        h = None if size is None else float(size) * shrink
        if scheme != "mapped":
            return REGISTRY[scheme].mesh(
                dom, divisions=divisions, size=h, interior_point=interior_point, numbering=numbering
            )
        try:
            return REGISTRY["mapped"].mesh(
                dom, divisions=divisions, size=h, interior_point=interior_point, choice=choice, max_quads=cap
            )
        except NoMappedLayout as exc:
            rec.fallback("no-layout", str(exc))
            return paper(dom, divisions=divisions, size=h, interior_point=interior_point)

    def fitted() -> QuadMesh:
        out = generate(1.0)
        if size is not None:
            # The paper's schemes meet the size exactly by construction; a mapped grid may
            # stretch an edge a little: tighten its target until it does. Only the grid is
            # made again (milliseconds), never the smoothing, which keeps every edge within
            # the size itself (max_edge).
            shrink = 1.0
            for _ in range(12):
                longest = longest_edge(out)
                if size_met(longest, size, float(abs(out.points).max())):
                    break
                shrink *= min(0.97, 0.99 * size / longest)  # at least 3% tighter each time
                try:
                    out = generate(shrink)
                except MappedTooFine as over:
                    if "layout" not in choice:
                        raise
                    # The chosen layout meets the size only over the cap: the others are
                    # judged again at the size asked (one may meet it untightened).
                    choice["excluded"] = choice.get("excluded", 0) | 1 << choice.pop("layout")
                    choice["over"] = int(over.args[0])
                    return fitted()
            else:
                if scheme != "mapped":
                    raise MeshTooLargeError(
                        f"could not meet size={size!r}: the longest edge stays {longest:.6g}"
                    )
                # A layout whose chains hold many short sides can keep one edge long: the
                # paper's scheme meets any size exactly, so it takes over.
                rec.fallback("size-unmet", f"the longest edge stays {longest:.6g} after 12 tighter grids")
                out = paper(dom, size=size, interior_point=interior_point)
        return out

    def finish(out: QuadMesh) -> QuadMesh:
        if smooth:
            method = smooth if isinstance(smooth, str) else None
            with rec.stage("smooth"):
                out = out.smoothed(method=method, max_edge=None if size is None else float(size))
        if scheme == "mapped" and not _strictly_convex(out):
            # Last safety net for extreme slivers (angles of a tenth of a degree), where
            # rounding can flip a corner of a nearly flat quad: the paper's scheme, unsmoothed.
            rec.fallback("flipped", f"a corner of the smoothed {out.scheme} mesh turned or went flat")
            out = paper(
                dom, divisions=divisions if size is None else None, size=size, interior_point=interior_point
            )
        return out

    def no_worse(p: QuadMesh, least: float) -> QuadMesh | None:
        """Over the cap: the mapped mesh at most the pieces' ``p`` count, when its quality is no
        worse (the module docstring); None when not (``least``: the fewest quads of a layout
        that a larger cap could let win)."""
        nonlocal cap
        if not least <= len(p.quads):
            return None  # every mapped layout needs more quads than the pieces' mesh
        mark, cap = len(rec.fallbacks), float(len(p.quads))
        choice.clear()
        try:
            with rec.stage("mesh"):
                m = fitted()
            m = finish(m)
        except MappedTooFine:
            return None
        if len(rec.fallbacks) > mark or m.scheme != "mapped":  # a fallback on the way: not kept
            del rec.fallbacks[mark:]
            return None
        a, b = (scaled_jacobian(x.points[x.quads], degenerate=0.0) for x in (m, p))
        if len(m.quads) > len(p.quads) or a.min() < b.min() - 1e-9 or a.mean() < b.mean() - KEPT_MEAN:
            return None
        rec.decisions.append(
            f"mapped kept over the too-fine cap ({too_fine}): {len(m.quads)} quads, worst / mean scaled "
            f"Jacobian {a.min():.4f} / {a.mean():.4f}, against the pieces' {len(p.quads)}, "
            f"{b.min():.4f} / {b.mean():.4f}"
        )
        return m

    t0 = time.perf_counter()
    try:
        out = fitted()
        if "over" in choice:  # the first layout was over the cap at the size: judged as over it
            raise MappedTooFine(choice["over"], 0.0)
    except MappedTooFine as exc:
        pieces = REGISTRY[DEFAULT_GENERAL_SCHEME]
        too_fine = f"it needs {float(exc.args[0]):.0f} quads, over {cap:.0f}"
        try:  # the pieces' count stays within 3x of a square's
            out = pieces.mesh(
                shapely.Polygon(dom.vertices), size=size, numbering=numbering, smooth=pieces.smooth
            )
        except CadquadError as failed:  # a sliver the pieces cannot take either: the mapped mesh after all
            rec.fallback("too-fine", too_fine)
            rec.fallback("pieces-failed", str(failed).splitlines()[0])
            cap = None
            out = generate(1.0)
        else:
            rec.timings.append(("mesh", time.perf_counter() - t0))
            kept = no_worse(out, float(exc.args[-1]))  # the fewest quads a larger cap could let win
            if kept is None:
                rec.fallback("too-fine", too_fine)
            return out if kept is None else kept
    rec.timings.append(("mesh", time.perf_counter() - t0))
    return finish(out)


def _strictly_convex(m: QuadMesh) -> bool:
    return strictly_convex(m.points[m.quads])  # (as validate() takes it: no collinear corner either)
