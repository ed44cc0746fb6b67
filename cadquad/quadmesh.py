"""The mesh value: :class:`QuadMesh`, a small immutable bundle of arrays, and its
provenance :class:`MeshInfo`.

A ``QuadMesh`` holds no algorithm: its methods call the kernels
(:mod:`cadquad.kernels`), imported here at the top. Only :meth:`QuadMesh.write`,
:meth:`QuadMesh.plot`, :meth:`QuadMesh.to_meshio` and :meth:`QuadMesh.to_trimesh`
reach up to the output layer, lazily (as meshio's ``Mesh.write`` does).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import DegenerateDomainError, InvalidMeshError, ParameterError
from cadquad.kernels import higher, renumber, topology, validity
from cadquad.kernels import smoothing as _smoothing
from cadquad.kernels.geometry import quad_areas, quad_areas_3d

__all__ = ["QuadMesh", "MeshInfo", "Fallback", "ELEMENT_NODES", "repeated_set_members", "CHORD_RULE"]

#: The name of the one fallback of :meth:`QuadMesh.second_order` in ``info.fallbacks``: a
#: curved edge's mid-edge node left on the chord, where on the curve it would fold a quad.
CHORD_RULE = "curve-chord"

#: Element types (meshio's names) and their node counts.
ELEMENT_NODES = {"quad": 4, "quad8": 8, "quad9": 9, "triangle6": 6}


def _frozen(a: ArrayLike, dtype: Any, ncols: int | tuple[int, ...], what: str) -> NDArray[Any]:
    """Coerce to a read-only C-contiguous array; arrays the caller could still
    write to are copied, so a mesh never changes under its owner."""
    arr = np.ascontiguousarray(a, dtype=dtype)
    cols = (ncols,) if isinstance(ncols, int) else ncols
    if arr.ndim != 2 or arr.shape[1] not in cols:
        want = " or ".join(f"(N, {c})" for c in cols)
        raise InvalidMeshError(f"{what} must have shape {want}, got {arr.shape}")
    if arr.flags.writeable:
        if isinstance(a, np.ndarray) and np.shares_memory(arr, a):
            arr = arr.copy()
        arr.flags.writeable = False
    return arr


def _frozen_map(m: Mapping[str, ArrayLike] | None, dtype: Any) -> Mapping[str, NDArray[Any]]:
    out = {}
    for k, v in (m or {}).items():
        a = np.ascontiguousarray(v, dtype=dtype)
        a.flags.writeable = False
        out[str(k)] = a
    return MappingProxyType(out)


def _frozen_copy(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=np.float64)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class Fallback:
    """One fallback :func:`cadquad.mesh` took: the scheme it tried, the one it used
    instead, and why (see :data:`cadquad.api.FALLBACKS`)."""

    from_scheme: str
    to_scheme: str
    why: str

    def __str__(self) -> str:
        return f"{self.from_scheme} -> {self.to_scheme}: {self.why}"


@dataclass(frozen=True)
class MeshInfo:
    """How a mesh was made: its provenance (``QuadMesh.info``).

    Attributes
    ----------
    scheme : str, optional
        The scheme that made the mesh.
    asked : str, optional
        The scheme the caller asked for (None: the default for the domain).
    fallbacks : tuple of Fallback
        Every fallback taken on the way, in order, with why.
    size : float, optional
        The element size asked for.
    divisions : int, optional
        The paper's ``n`` (per side of every subregion or patch).
    numbering : {"default", "paper"}
    interior_point : (2,) float64, optional
        The interior point the decomposition used, if any.
    subregions : tuple of (s, 2) float64 arrays
        Corners of the paper's subregions (quadrilaterals and triangles), or of the
        mapped scheme's patches.
    layout : str, optional
        The mapped scheme's layout: ``"kites"``, ``"caps"``, ``"block"`` or
        ``"ogrid"``, with ``"+transitions"`` when a patch's opposite sides have unequal
        counts (transition templates); None for other schemes.
    smoothing : SmoothReport, optional
        What smoothing did, on a smoothed mesh.
    timings : tuple of (str, float)
        Seconds per stage of :func:`cadquad.mesh`.
    cracks : tuple of str
        Each slit of a CAD face meshed as a crack, its nodes doubled (``cad.cracks``).
    decisions : tuple of str
        Each choice made by comparing two schemes' meshes, with the figures compared.
    """

    scheme: str | None = None
    asked: str | None = None
    fallbacks: tuple[Fallback, ...] = ()
    size: float | None = None
    divisions: int | None = None
    numbering: str = "default"
    interior_point: NDArray[np.float64] | None = None
    subregions: tuple[NDArray[np.float64], ...] = ()
    layout: str | None = None
    smoothing: Any = None
    timings: tuple[tuple[str, float], ...] = ()
    cracks: tuple[str, ...] = ()
    decisions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.interior_point is not None:
            object.__setattr__(self, "interior_point", _frozen_copy(self.interior_point))
        object.__setattr__(self, "subregions", tuple(_frozen_copy(s) for s in self.subregions))
        object.__setattr__(self, "fallbacks", tuple(self.fallbacks))
        object.__setattr__(self, "timings", tuple(self.timings))


@dataclass(frozen=True, eq=False)
class QuadMesh:
    """An all-quadrilateral mesh.

    Parameters
    ----------
    points : (N, 2) float64
        Node coordinates (``(N, 3)`` once lifted into a CAD model).
    quads : (M, 4) int64
        Node indices of each quad, 0-based, counter-clockwise.
    triangles6 : (K, 7) int64, optional
        The paper's intermediate six-node triangles with their centroid, columns
        ``(v1, v2, v3, m12, m23, m31, c)`` (eq. (6) and Program 3's ``eln``); quad
        ``3 * t + r`` is the ``r``-th quad of six-node triangle ``t`` (eqs. (7)-(8)).
    point_sets : mapping of str to (P,) int64
        Named node sets; the schemes give one per polygon side, ``"side_s"``,
        ordered counter-clockwise along the side.
    edge_sets : mapping of str to (E, 2) int64
        Named boundary edges (node pairs, counter-clockwise), one set per side.
    cell_sets : mapping of str to (C,) int64
        Named sets of elements (indices into ``quads`` / ``elements``).
    polygon : (k, 2) float64, optional
        The domain's boundary, counter-clockwise (convex domains).
    region : shapely.Polygon or shapely.MultiPolygon, optional
        The domain of a mesh of a general planar region (holes, concave corners).
    element_type : {"quad", "quad8", "quad9", "triangle6"}
        The finite element the mesh stands for (see :attr:`cells`).
    elements : (M, 8 | 9) or (K, 6) int64, optional
        Connectivity of second-order elements; ``quads`` then still holds the
        corner quads (for ``triangle6``, the three-quad split of each triangle).
    cad : cadquad.cad.CadInfo, optional
        For a mesh of CAD faces: the faces' names, outward normals and areas, and the
        faces skipped.
    info : MeshInfo
        How the mesh was made: scheme asked and used, fallbacks, size, divisions,
        numbering, interior point, subregions, smoothing, timings. Its fields read as
        attributes too (``m.scheme``, ``m.divisions``, ...).

    All arrays are read-only; operations return new meshes.

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, scheme="quads")
    >>> m
    QuadMesh(6 quads, 11 points, scheme='quads', divisions=2)
    >>> m.quads.shape, m.points.dtype, m.info.asked
    ((6, 4), dtype('float64'), 'quads')
    """

    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    triangles6: NDArray[np.int64] | None = None
    point_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    edge_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    cell_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    polygon: NDArray[np.float64] | None = None
    region: Any = None
    element_type: str = "quad"
    elements: NDArray[np.int64] | None = None
    cad: Any = None
    info: MeshInfo = field(default_factory=MeshInfo)

    def __post_init__(self) -> None:
        setter = object.__setattr__
        setter(self, "points", _frozen(self.points, np.float64, (2, 3), "points"))
        setter(self, "quads", _frozen(self.quads, np.int64, 4, "quads"))
        if self.triangles6 is not None:
            setter(self, "triangles6", _frozen(self.triangles6, np.int64, 7, "triangles6"))
        if self.polygon is not None:
            setter(self, "polygon", _frozen(self.polygon, np.float64, (2, 3), "polygon"))
        if self.element_type not in ELEMENT_NODES:
            raise InvalidMeshError(
                f"unknown element type {self.element_type!r}; choose one of: {', '.join(ELEMENT_NODES)}"
            )
        if self.elements is not None:
            setter(
                self,
                "elements",
                _frozen(self.elements, np.int64, ELEMENT_NODES[self.element_type], "elements"),
            )
        elif self.element_type != "quad":
            raise InvalidMeshError(f"element type {self.element_type!r} needs its elements array")
        setter(self, "point_sets", _frozen_map(self.point_sets, np.int64))
        setter(self, "edge_sets", _frozen_map(self.edge_sets, np.int64))
        setter(self, "cell_sets", _frozen_map(self.cell_sets, np.int64))
        if not isinstance(self.info, MeshInfo):
            raise InvalidMeshError(f"info must be a MeshInfo, got {type(self.info).__name__}")

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        # Pickle the fields only (plain dicts for the read-only set mappings, which
        # cannot be pickled; no cached topology), so results travel between processes.
        state = {f.name: getattr(self, f.name) for f in fields(self)}
        for key in ("point_sets", "edge_sets", "cell_sets"):
            state[key] = dict(state[key])
        return (_unpickle, (state,))

    def __repr__(self) -> str:
        extra = ""
        if self.scheme:
            extra += f", scheme={self.scheme!r}"
        if self.divisions:
            extra += f", divisions={self.divisions}"
        return f"QuadMesh({len(self.quads)} quads, {len(self.points)} points{extra})"

    # -- provenance, read as attributes ----------------------------------------------

    @property
    def scheme(self) -> str | None:
        """The scheme that made the mesh (``info.scheme``)."""
        return self.info.scheme

    @property
    def divisions(self) -> int | None:
        """The paper's ``n`` (``info.divisions``)."""
        return self.info.divisions

    @property
    def numbering(self) -> str:
        """``"default"`` or ``"paper"`` (``info.numbering``)."""
        return self.info.numbering

    @property
    def interior_point(self) -> NDArray[np.float64] | None:
        """The interior point the decomposition used, if any (``info.interior_point``)."""
        return self.info.interior_point

    @property
    def subregions(self) -> tuple[NDArray[np.float64], ...]:
        """Corners of the decomposition's subregions (``info.subregions``)."""
        return self.info.subregions

    @property
    def smoothing(self) -> Any:
        """What :meth:`smoothed` did, on a smoothed mesh (``info.smoothing``)."""
        return self.info.smoothing

    @property
    def cells(self) -> tuple[str, NDArray[np.int64]]:
        """The finite elements as ``(meshio cell type, connectivity)``: ``("quad", quads)``
        for a linear mesh, else ``("quad8" | "quad9" | "triangle6", elements)`` with
        meshio's / VTK's node order (corners first, then mid-edge nodes, then the centre)."""
        if self.elements is None:
            return "quad", self.quads
        return self.element_type, self.elements

    @property
    def order(self) -> int:
        """1 for linear quads, 2 for second-order elements."""
        return 1 if self.element_type == "quad" else 2

    # -- derived topology (cached) -------------------------------------------------

    @cached_property
    def edges(self) -> NDArray[np.int64]:
        """(E, 2) int64: every undirected edge once, as sorted node pairs."""
        return self._edge_table[0]

    @cached_property
    def edge_counts(self) -> NDArray[np.int64]:
        """(E,) int64: how many quads hold each edge of :attr:`edges`."""
        return self._edge_table[1]

    @cached_property
    def boundary_edges(self) -> NDArray[np.int64]:
        """(B, 2) int64: the edges held by one quad only."""
        return self.edges[self.edge_counts == 1]

    @cached_property
    def _edge_table(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        edges, cnt = topology.edge_table(self.quads, len(self.points))
        edges.flags.writeable = False
        return edges, cnt

    @property
    def area(self) -> float:
        """Sum of the quads' areas (in 3-D, of each quad's two triangles split along 0-2)."""
        if self.points.shape[1] == 2:
            return float(quad_areas(self.points, self.quads).sum())
        return float(quad_areas_3d(self.points, self.quads).sum())

    @property
    def is_watertight(self) -> bool:
        """Every edge in exactly two quads, running opposite ways (a closed, oriented surface)."""
        return (
            bool(len(self.edges))
            and bool(np.all(self.edge_counts == 2))
            and topology.directed_once(self.quads, len(self.points))
        )

    @cached_property
    def bandwidth(self) -> int:
        """Half-bandwidth of the node numbering: ``max |i - j|`` over nodes sharing an element."""
        return renumber.bandwidth(self.cells[1])

    # -- new meshes from this one --------------------------------------------------

    def second_order(self, kind: str = "quad8") -> QuadMesh:
        """This mesh with second-order elements: ``"quad8"``, ``"quad9"`` or the paper's
        six-node triangles ``"triangle6"`` (see :mod:`cadquad.kernels.higher`).

        Mid-edge nodes of edges along CAD curves go on the curve, but for one that would
        fold its quad there: it stays on the chord, counted in ``info.fallbacks``
        (rule :data:`CHORD_RULE`).

        Examples
        --------
        >>> import cadquad
        >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, scheme="quads")
        >>> q8 = m.second_order("quad8")
        >>> q8.cells[0], q8.cells[1].shape, len(q8.points) - len(m.points) == len(m.edges)
        ('quad8', (6, 8), True)
        """
        if kind not in higher.SECOND_ORDER_KINDS:
            raise ParameterError(
                f"unknown second-order element {kind!r}; choose one of: {', '.join(higher.SECOND_ORDER_KINDS)}"
            )
        if self.order != 1:
            raise ParameterError(f"the mesh is already second order ({self.element_type})")
        if kind == "triangle6":
            if self.triangles6 is None:
                raise ParameterError(
                    "this mesh has no six-node triangles (only the paper's schemes make them)"
                )
            return replace(self, element_type="triangle6", elements=self.triangles6[:, :6])
        curved = self.cad is not None and len(self.cad.curve_edges)
        points, elements, point_sets, straight = higher.second_order(
            self.points,
            self.quads,
            self.edges,
            kind,
            self.point_sets,
            self.cad.curve_edges if curved else None,
            self.cad.curve_points if curved else None,
        )
        short = higher.coinciding_midpoint(points, self.edges, len(self.points))
        if short is not None:  # never a mesh validate() rejects: the two would be one node
            a, b = (int(i) for i in self.edges[short])
            raise DegenerateDomainError(
                f"edge {a}-{b} is {float(np.linalg.norm(self.points[b] - self.points[a])):.3g} long: its mid-edge "
                f"node would coincide with its ends (nodes closer than {TOL.length:g} of the mesh's size in x and y "
                "are one): no second-order elements there; the domain has a side or a gap about that small"
            )
        cad, info, apart = self.cad, self.info, ()
        pairs = getattr(cad, "crack_pairs", None)
        if pairs is not None and len(pairs):  # each crack piece's two mid-edge nodes coincide too
            mids = _mid_pairs(self.edges, pairs, len(self.points))
            apart = mids[(points[mids[:, 0]] != points[mids[:, 1]]).any(axis=1)]
            if len(apart):  # one of the two was left on the chord (a fold): so is the other
                ends = self.edges[apart - len(self.points)]
                points[apart] = 0.5 * (points[ends[..., 0]] + points[ends[..., 1]])
            cad = replace(cad, crack_pairs=np.concatenate([pairs, mids]))
        if len(straight):  # (with each twin across a crack moved too)
            a, b = (int(i) for i in straight[0])
            info = replace(
                info,
                fallbacks=(
                    *info.fallbacks,
                    Fallback(
                        str(self.scheme),
                        str(self.scheme),
                        f"second order ({CHORD_RULE}): {len(straight) + len(apart)} mid-edge node(s) of curved edges "
                        f"left on the chord, the first between nodes {a} and {b}: on the curve they "
                        f"would fold their quad (a scaled Jacobian under {TOL.corner_sine:g})",
                    ),
                ),
            )
        return replace(
            self,
            points=points,
            point_sets=point_sets,
            element_type=kind,
            elements=elements,
            cad=cad,
            info=info,
        )

    def smoothed(self, method: str | None = None, **options: Any) -> QuadMesh:
        """This mesh with nodes moved to better quads; never inverts and never lowers
        the worst scaled Jacobian (see :mod:`cadquad.kernels.smoothing`). The report of
        what it did is :attr:`smoothing`. Boundary nodes inside a side of a convex
        polygon slide along it; other boundary nodes stay."""
        if self.order != 1:
            raise ParameterError("smooth the linear mesh, then make it second order")
        sides = list(self.point_sets.values()) if self.polygon is not None else None
        points, report = _smoothing.smooth(
            self.points, self.quads, sides=sides, method=method or _smoothing.DEFAULT_SMOOTHING, **options
        )
        return replace(self, points=points, info=replace(self.info, smoothing=report))

    def renumbered(self) -> QuadMesh:
        """This mesh with nodes in reverse Cuthill-McKee order (needs scipy): same
        elements, same sets, same geometry; see :attr:`bandwidth` before and after.

        Examples
        --------
        >>> import cadquad
        >>> m = cadquad.mesh("eight_sided", divisions=16)
        >>> r = m.renumbered()
        >>> r.bandwidth < m.bandwidth, len(r.quads) == len(m.quads)
        (True, True)
        """
        order, new = renumber.rcm_order(self.cells[1], len(self.points))

        def remap(a: NDArray[np.int64] | None) -> NDArray[np.int64] | None:
            return None if a is None else new[a]

        return replace(
            self,
            points=self.points[order],
            quads=new[self.quads],
            triangles6=remap(self.triangles6),
            elements=remap(self.elements),
            point_sets={k: new[v] for k, v in self.point_sets.items()},
            edge_sets={k: new[v] for k, v in self.edge_sets.items()},
            cad=None if self.cad is None else _renumbered_cad(self.cad, new),
        )

    def to_meshio(self, *, tags: str | None = "all") -> Any:
        """A ``meshio.Mesh`` of this mesh, with boundary lines and sets (see
        :mod:`cadquad.formats.meshio_formats`)."""
        from cadquad.formats.meshio_formats import to_meshio

        return to_meshio(self, tags=tags)

    def to_trimesh(self) -> Any:
        """A triangulated ``trimesh.Trimesh`` *view* of the quads, with
        ``metadata["quad_of_face"]`` mapping each triangle back to its quad (see
        :mod:`cadquad.formats.trimesh_formats`)."""
        from cadquad.formats.trimesh_formats import to_trimesh

        return to_trimesh(self)

    # -- checks ----------------------------------------------------------------------

    def validate(self) -> QuadMesh:
        """Check every invariant of a valid conforming quad mesh; return ``self``.

        Checked: index ranges; finite coordinates; no unused and no coincident
        nodes; every quad strictly convex and counter-clockwise (all four corner
        cross products positive) with no corner collinear (its sine, the scaled
        Jacobian there, at least ``TOL.corner_sine``, 1e-6: not a triangle convex by
        rounding only); every second-order element with a curved edge not folded (its
        scaled Jacobian at least that at its nodes and 3 x 3 Gauss points); every edge in one or two quads, and no edge twice
        in the same direction; the quads' areas sum to the polygon's; Euler
        characteristic ``V - E + F = 1`` (for a region: its parts, less its holes,
        less ``k - 1`` for each point where ``k`` parts touch); every boundary node on
        the polygon's boundary, and every point set on its side; no set lists a member
        twice. A mesh under about 1e-30 or over 1e30 across is checked scaled by an
        exact power of two, where its areas and cross products neither under- nor
        overflow (see :mod:`cadquad.kernels.validity`). An assembly of solids
        (``cad.bodies``): edges and orientation are checked solid by solid, so a mesh
        edge may lie on three quads where solids meet and a quad two solids share faces
        out of one of them; nodes of different solids may coincide only when they were
        meshed one by one (not ``cad.conformed``). A slit meshed as a crack
        (``cad.crack_pairs``): each declared pair of nodes must coincide exactly, and only
        those may.

        Raises
        ------
        InvalidMeshError
            Listing every failed check with its numbers.
        """
        problems = self._problems()
        problems += repeated_set_members(self)
        if problems:
            raise InvalidMeshError("invalid mesh:\n  - " + "\n  - ".join(problems))
        return self

    def _bodies(self) -> tuple[tuple[NDArray[np.int64], NDArray[np.int64]], ...]:
        """An assembly of solids: each solid's nodes and quads (``point_sets`` and
        ``cell_sets["solid_k"]``)."""
        names = [f"solid_{k}" for k in range(getattr(self.cad, "bodies", 0))]
        if not names or any(n not in self.point_sets or n not in self.cell_sets for n in names):
            return ()
        return tuple(
            (np.asarray(self.point_sets[n], dtype=np.int64), np.asarray(self.cell_sets[n], dtype=np.int64))
            for n in names
        )

    def _problems(self) -> list[str]:
        """The failed invariants (:func:`cadquad.kernels.validity.problems`), sets aside."""
        p, q = self.points, self.quads
        if q.size and (q.min() < 0 or q.max() >= len(p)):  # no edge table of bad indices
            return validity.problems(p, q)
        faces = ()
        if self.cad is not None:
            faces = tuple(
                (name, normal, area, slack, self.cell_sets[name])
                for name, normal, area, slack in zip(
                    self.cad.faces, self.cad.normals, self.cad.areas, self.cad.area_slack, strict=True
                )
            )
        return validity.problems(
            p,
            q,
            elements=self.elements,
            polygon=self.polygon,
            region=self.region,
            faces=faces,
            table=(self.edges, self.edge_counts),
            # An assembly: manifold and oriented solid by solid; meshed solid by solid, its
            # solids' nodes may coincide where they touch, imprinted (conformed) not.
            bodies=self._bodies(),
            conformed=bool(getattr(self.cad, "conformed", False)),
            # Slits meshed as cracks: their node pairs coincide, by design.
            cracks=getattr(self.cad, "crack_pairs", None),
        )

    # -- output ----------------------------------------------------------------------

    def write(self, path: str | os.PathLike[str], *, format: str | None = None, **options: Any) -> None:
        """Write the mesh, the format picked from the extension (or ``format``).

        Formats: ``obj`` (keeps quads; 2-D points get ``z = 0``), ``png``, ``svg``,
        ``pdf`` (pictures like the paper's figures), and the others of
        ``cadquad formats``. The write is atomic: a failed write leaves no partial file.
        """
        from cadquad.formats import write

        write(self, path, format=format, **options)

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw the mesh with matplotlib (see :func:`cadquad.plot.plot`); return the axes."""
        from cadquad.plot import plot

        return plot(self, ax=ax, **options)


def _mid_pairs(edges: NDArray[np.int64], pairs: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """The mid-edge node pairs of a crack's two sides (mid-edge node ``n + i`` on edge
    ``i``): the edges that are one edge once each copy is put back on its node, the
    edge of the nodes themselves first."""
    back = np.arange(n, dtype=np.int64)
    back[pairs[:, 1]] = pairs[:, 0]
    closed = np.sort(back[edges], axis=1)
    key = closed[:, 0] * np.int64(n) + closed[:, 1]
    copies = (back[edges] != edges).sum(axis=1)
    order = np.lexsort((copies, key))
    same = np.flatnonzero(key[order][1:] == key[order][:-1])
    return np.stack([n + order[same], n + order[same + 1]], axis=1)


def _renumbered_cad(cad: Any, new: NDArray[np.int64]) -> Any:
    """The CAD record's node pairs in a new numbering."""
    pairs = getattr(cad, "crack_pairs", None)
    extra = {} if pairs is None else {"crack_pairs": new[pairs]}
    return replace(cad, curve_edges=new[cad.curve_edges], **extra)


def _unpickle(state: dict[str, Any]) -> QuadMesh:
    return QuadMesh(**state)


def repeated_set_members(mesh: QuadMesh) -> list[str]:
    """One message per point, cell or edge set of ``mesh`` that lists a member more than
    once (:func:`cadquad.kernels.validity.repeated_members`)."""
    return validity.repeated_members(len(mesh.points), mesh.point_sets, mesh.cell_sets, mesh.edge_sets)
