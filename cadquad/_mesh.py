"""The mesh value: :class:`QuadMesh`, a small immutable bundle of arrays."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base.tolerance import TOL, model_scale
from cadquad._quality import corner_cross, quad_areas, quad_areas_3d
from cadquad._scale import scaled, scaled_geometry, unit_exponent
from cadquad.errors import InvalidMeshError

__all__ = ["QuadMesh", "ELEMENT_NODES"]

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
    divisions : int, optional
        The paper's ``n``.
    scheme, numbering : str, optional
        How the mesh was made.
    interior_point : (2,) float64, optional
        The interior point the decomposition used, if any.
    subregions : tuple of (s, 2) float64 arrays
        Corners of the paper's subregions (quadrilaterals and triangles).
    element_type : {"quad", "quad8", "quad9", "triangle6"}
        The finite element the mesh stands for (see :attr:`cells`).
    elements : (M, 8 | 9) or (K, 6) int64, optional
        Connectivity of second-order elements; ``quads`` then still holds the
        corner quads (for ``triangle6``, the three-quad split of each triangle).
    smoothing : SmoothReport, optional
        What :meth:`smoothed` did, on a smoothed mesh.
    cad : cadquad.cad.CadInfo, optional
        For a mesh of CAD faces: the faces' names, outward normals and areas, and the
        faces skipped.

    All arrays are read-only; operations return new meshes.

    Examples
    --------
    >>> import cadquad
    >>> m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, scheme="quads")
    >>> m
    QuadMesh(6 quads, 11 points, scheme='quads', divisions=2)
    >>> m.quads.shape, m.points.dtype
    ((6, 4), dtype('float64'))
    """

    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    triangles6: NDArray[np.int64] | None = None
    point_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    edge_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    cell_sets: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)
    polygon: NDArray[np.float64] | None = None
    region: Any = None
    divisions: int | None = None
    scheme: str | None = None
    numbering: str = "default"
    interior_point: NDArray[np.float64] | None = None
    subregions: tuple[NDArray[np.float64], ...] = ()
    element_type: str = "quad"
    elements: NDArray[np.int64] | None = None
    smoothing: Any = None
    cad: Any = None

    def __post_init__(self) -> None:
        setter = object.__setattr__
        setter(self, "points", _frozen(self.points, np.float64, (2, 3), "points"))
        setter(self, "quads", _frozen(self.quads, np.int64, 4, "quads"))
        if self.triangles6 is not None:
            setter(self, "triangles6", _frozen(self.triangles6, np.int64, 7, "triangles6"))
        if self.polygon is not None:
            setter(self, "polygon", _frozen(self.polygon, np.float64, (2, 3), "polygon"))
        if self.interior_point is not None:
            ip = np.array(self.interior_point, dtype=np.float64)
            ip.flags.writeable = False
            setter(self, "interior_point", ip)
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
        subs = []
        for s in self.subregions:
            a = np.array(s, dtype=np.float64)
            a.flags.writeable = False
            subs.append(a)
        setter(self, "subregions", tuple(subs))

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
        e = self.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
        lo, hi = e.min(axis=1), e.max(axis=1)
        n = np.int64(max(len(self.points), 1))
        key, cnt = np.unique(lo * n + hi, return_counts=True)
        edges = np.stack([key // n, key % n], axis=1)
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
        return bool(len(self.edges)) and bool(np.all(self.edge_counts == 2)) and self._directed_once()

    def _directed_once(self) -> bool:
        q = self.quads
        directed = q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
        n = np.int64(max(len(self.points), 1))
        return len(np.unique(directed[:, 0] * n + directed[:, 1])) == len(directed)

    @cached_property
    def bandwidth(self) -> int:
        """Half-bandwidth of the node numbering: ``max |i - j|`` over nodes sharing an element."""
        from cadquad._renumber import bandwidth

        return bandwidth(self)

    # -- new meshes from this one --------------------------------------------------

    def second_order(self, kind: str = "quad8") -> QuadMesh:
        """This mesh with second-order elements: ``"quad8"``, ``"quad9"`` or the paper's
        six-node triangles ``"triangle6"`` (see :func:`cadquad._higher.second_order`)."""
        from cadquad._higher import second_order

        return second_order(self, kind)

    def smoothed(self, method: str | None = None, **options: Any) -> QuadMesh:
        """This mesh with nodes moved to better quads; never inverts and never lowers
        the worst scaled Jacobian (see :mod:`cadquad._smooth`). The report of what it
        did is :attr:`smoothing`."""
        from cadquad._smooth import DEFAULT_SMOOTHING, smooth

        return smooth(self, method=method or DEFAULT_SMOOTHING, **options)[0]

    def renumbered(self) -> QuadMesh:
        """This mesh with nodes in reverse Cuthill-McKee order (needs scipy)."""
        from cadquad._renumber import renumbered

        return renumbered(self)

    def to_meshio(self, *, tags: str | None = "all") -> Any:
        """A ``meshio.Mesh`` of this mesh, with boundary lines and sets (see :mod:`cadquad._meshio`)."""
        from cadquad._meshio import to_meshio

        return to_meshio(self, tags=tags)

    def to_trimesh(self) -> Any:
        """A triangulated ``trimesh.Trimesh`` *view* of the quads, with
        ``metadata["quad_of_face"]`` mapping each triangle back to its quad."""
        from cadquad._trimesh import to_trimesh

        return to_trimesh(self)

    # -- checks ----------------------------------------------------------------------

    def validate(self) -> QuadMesh:
        """Check every invariant of a valid conforming quad mesh; return ``self``.

        Checked: index ranges; finite coordinates; no unused and no coincident
        nodes; every quad strictly convex and counter-clockwise (all four corner
        cross products positive); every edge in one or two quads, and no edge twice
        in the same direction; the quads' areas sum to the polygon's; Euler
        characteristic ``V - E + F = 1`` (for a region: its parts, less its holes,
        less ``k - 1`` for each point where ``k`` parts touch); every boundary node on
        the polygon's boundary, and every point set on its side. A mesh under about
        1e-30 or over 1e30 across is checked scaled by an exact power of two, where
        its areas and cross products neither under- nor overflow.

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

    def _problems(self) -> list[str]:
        p, q = self.points, self.quads
        n = len(p)
        if q.size and (q.min() < 0 or q.max() >= n):
            return [f"quad node indices span {q.min()}..{q.max()} but there are {n} points"]
        bad = np.flatnonzero(~np.isfinite(p).all(axis=1))
        if bad.size:  # every other check would compare NaN or inf: none is meaningful
            i = int(bad[0])
            where = ", ".join(f"{a}={c}" for a, c in zip("xyz", p[i], strict=False))
            return [f"{bad.size} node(s) with non-finite coordinates, first node {i} at ({where})"]
        if p.shape[1] != 2:
            return self._problems_3d()
        e = unit_exponent(p)
        if e:
            # A very small or large mesh: its areas and cross products would under- or
            # overflow. Checked on a copy scaled by an exact power of two (the same checks
            # of the same mesh: scaling by 2**e changes only the exponents).
            return [
                f"{problem} (on the mesh scaled by 2**{e})"
                for problem in replace(
                    self,
                    points=scaled(p, e),
                    polygon=None if self.polygon is None else scaled(self.polygon, e),
                    region=None if self.region is None else scaled_geometry(self.region, e),
                )._problems()
            ]
        out: list[str] = []
        out += self._node_problems()
        scale = model_scale(p) if n else 1.0
        cross = corner_cross(p[q] - p[q[:, :1]])
        bad = np.flatnonzero((cross <= 0).any(axis=1))
        if bad.size:
            w = int(bad[np.argmin(cross[bad].min(axis=1))])
            out.append(
                f"{bad.size} quad(s) not strictly convex and counter-clockwise, worst quad {w} "
                f"(corner cross products {np.array2string(cross[w], precision=3)})"
            )
        cnt = self.edge_counts
        if (cnt > 2).any():
            out.append(f"{int((cnt > 2).sum())} edge(s) shared by more than two quads")
        directed = q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
        if len(np.unique(directed[:, 0] * np.int64(n) + directed[:, 1])) != len(directed):
            out.append("an edge is used twice in the same direction (inconsistent orientation)")
        euler = len(np.unique(q)) - len(self.edges) + len(q)  # corner nodes only
        want_euler, what = 1, "1"
        if self.region is not None:
            want_euler, what = _region_euler(self.region)
        if euler != want_euler:
            out.append(
                f"Euler characteristic V - E + F = {n} - {len(self.edges)} + {len(q)} = {euler}, expected {what}"
            )
        if self.region is not None:
            import shapely

            want, got = float(self.region.area), self.area
            if abs(got - want) > TOL.area_check * abs(want):
                out.append(f"quad areas sum to {got:.17g}, the region's area is {want:.17g}")
            bnodes = np.unique(self.boundary_edges)
            rings = shapely.get_rings(shapely.get_parts(self.region))
            d = _distance_to_boundary(p[bnodes], [shapely.get_coordinates(r) for r in rings])
            far = d > TOL.length * scale * 10
            if far.any():
                i = int(bnodes[np.argmax(d)])
                out.append(
                    f"{int(far.sum())} boundary node(s) off the boundary, worst node {i} at distance {d.max():.3g}"
                )
        if self.polygon is not None:
            from cadquad._domain import _signed_area

            want = _signed_area(np.asarray(self.polygon))
            got = self.area
            if abs(got - want) > TOL.area_check * abs(want):
                out.append(f"quad areas sum to {got:.17g}, the polygon's area is {want:.17g}")
            bnodes = np.unique(self.boundary_edges)
            d = _distance_to_boundary(p[bnodes], [np.asarray(self.polygon)])
            far = d > TOL.length * scale * 10
            if far.any():
                i = int(bnodes[np.argmax(d)])
                out.append(
                    f"{int(far.sum())} boundary node(s) off the boundary, worst node {i} at distance {d.max():.3g}"
                )
        return out

    def _node_problems(self) -> list[str]:
        """Unused nodes (second-order nodes count as used) and coincident nodes."""
        out: list[str] = []
        p = self.points
        n = len(p)
        unused = np.flatnonzero(np.bincount(self.cells[1].ravel(), minlength=n) == 0)
        if unused.size:
            out.append(f"{unused.size} unused node(s), first {int(unused[0])}")
        dup = _coincident_pair(p, TOL.length * (model_scale(p) if n else 1.0))
        if dup is not None:
            i, j = dup
            where = ", ".join(f"{a}={c:.6g}" for a, c in zip("xyz", p[i], strict=False))
            out.append(f"nodes {i} and {j} coincide at ({where})")
        return out

    def _problems_3d(self) -> list[str]:
        """The checks of a 3-D mesh of planar CAD faces: nodes used and distinct, edges in
        at most two quads with consistent orientation, every quad strictly convex and
        counter-clockwise about its face's outward normal, and every face's quads adding
        up to its area (within the chord tolerance's share for curved edges)."""
        out: list[str] = []
        p, q = self.points, self.quads
        out += self._node_problems()
        if (self.edge_counts > 2).any():
            out.append(f"{int((self.edge_counts > 2).sum())} edge(s) shared by more than two quads")
        if not self._directed_once():
            out.append("an edge is used twice in the same direction (inconsistent orientation)")
        if self.cad is not None:
            for name, normal, area, slack in zip(
                self.cad.faces, self.cad.normals, self.cad.areas, self.cad.area_slack, strict=True
            ):
                cells = self.cell_sets[name]
                xyz = p[q[cells]]
                e = np.roll(xyz, -1, axis=1) - xyz
                cross = np.cross(np.roll(e, 1, axis=1), e) @ normal
                bad = np.flatnonzero((cross <= 0).any(axis=1))
                if bad.size:
                    out.append(
                        f"{name}: {bad.size} quad(s) not strictly convex and counter-clockwise about "
                        f"the face's normal, first quad {int(cells[bad[0]])}"
                    )
                got = float(quad_areas_3d(p, q[cells]).sum())
                if abs(got - area) > slack + TOL.area_check * area:
                    out.append(f"{name}: quad areas sum to {got:.9g}, the face's area is {area:.9g}")
        return out

    # -- output ----------------------------------------------------------------------

    def write(self, path: str | os.PathLike[str], *, format: str | None = None, **options: Any) -> None:
        """Write the mesh, the format picked from the extension (or ``format``).

        Formats: ``obj`` (keeps quads; 2-D points get ``z = 0``), ``png``, ``svg``,
        ``pdf`` (pictures like the paper's figures). The write is atomic: a
        failed write leaves no partial file.
        """
        from cadquad.formats import write

        write(self, path, format=format, **options)

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw the mesh with matplotlib (see :func:`cadquad.plot.plot`); return the axes."""
        from cadquad.plot import plot

        return plot(self, ax=ax, **options)


def _unpickle(state: dict[str, Any]) -> QuadMesh:
    return QuadMesh(**state)


def repeated_set_members(mesh: QuadMesh) -> list[str]:
    """One message per point, cell or edge set that lists a member more than once.

    A solver sums over a set's list: a node listed twice doubles its load and its
    share of a total reaction. An edge is the same edge either way round."""
    out = []
    n = np.int64(max(len(mesh.points), 1))
    kinds = (
        ("point", "node", mesh.point_sets),
        ("cell", "cell", mesh.cell_sets),
        ("edge", "edge", mesh.edge_sets),
    )
    for kind, what, sets in kinds:
        for name, members in sets.items():  # a loop over set names
            m = np.asarray(members, dtype=np.int64)
            key = (m.min(axis=1) * n + m.max(axis=1)) if kind == "edge" and m.ndim == 2 else m.ravel()
            s = np.sort(key)
            twice = np.unique(s[1:][s[1:] == s[:-1]])
            if twice.size:
                first = int(twice[0])
                label = f"edge (nodes {first // n}, {first % n})" if kind == "edge" else f"{what} {first}"
                out.append(
                    f"{kind} set {name!r} lists {twice.size} {what}(s) more than once ({len(key)} members, "
                    f"{np.unique(s).size} distinct), first {label}"
                )
    return out


def _coincident_pair(p: NDArray[np.float64], eps: float) -> tuple[int, int] | None:
    """Two nodes closer than ``eps`` in both coordinates, found by hashing on
    four shifted grids of cell ``2 eps`` (any such pair shares a cell in one)."""
    if len(p) < 2:
        return None
    h = 2.0 * eps
    ref = p.min(axis=0)
    d = p.shape[1]
    shifts = np.array(np.meshgrid(*[[0.0, 0.5]] * d, indexing="ij")).reshape(d, -1).T
    for shift in shifts:  # 2^d shifted grids
        cell = np.floor((p - ref) / h + shift).astype(np.int64)
        order = np.lexsort(cell.T[::-1])
        c = cell[order]
        same = np.flatnonzero((c[1:] == c[:-1]).all(axis=1))
        for s in same[:16]:
            a, b = int(order[s]), int(order[s + 1])
            if np.all(np.abs(p[a] - p[b]) < eps):
                return min(a, b), max(a, b)
    return None


def _distance_to_boundary(x: NDArray[np.float64], rings: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Distance from each point to the nearest side of the closed ``rings`` ((k, 2) arrays,
    a repeated closing vertex allowed): a nearest-neighbour search over the sides
    (shapely's STRtree), so memory grows with points plus sides, not their product."""
    import shapely

    a = np.concatenate([np.asarray(r, dtype=np.float64)[:, :2] for r in rings])
    b = np.concatenate([np.roll(np.asarray(r, dtype=np.float64)[:, :2], -1, axis=0) for r in rings])
    side = (a != b).any(axis=1)  # a closing vertex repeated gives a side of length 0
    lines = shapely.linestrings(np.stack([a[side], b[side]], axis=1))
    d = np.full(len(x), np.inf)
    if len(x) and len(lines):
        (i, _), dist = shapely.STRtree(lines).query_nearest(
            shapely.points(x), return_distance=True, all_matches=False
        )
        d[i] = dist
    return d


def _region_euler(region: Any) -> tuple[int, str]:
    """The Euler characteristic of a region and how it is made up: one per part, less one
    per hole (a hole's open interior taken out of a closed disc lowers it by one, touching
    the boundary or not), less ``k - 1`` for each point where ``k`` parts touch."""
    import shapely

    parts = list(getattr(region, "geoms", [region]))
    holes = sum(len(g.interiors) for g in parts)
    shared = 0
    if len(parts) > 1:
        tree = shapely.STRtree(parts)
        i, j = tree.query(parts, predicate="touches")
        pairs = i < j
        i, j = i[pairs], j[pairs]
        if len(i):
            meet = shapely.intersection(
                shapely.boundary(np.array(parts)[i]), shapely.boundary(np.array(parts)[j])
            )
            xy, which = shapely.get_coordinates(meet, return_index=True)
            at = np.column_stack([np.r_[xy, xy] + 0.0, np.r_[i[which], j[which]]])
            at = np.unique(at, axis=0)  # each (point, part) once
            _, k = np.unique(at[:, :2], axis=0, return_counts=True)
            shared = int((k - 1).sum())
    what = f"{len(parts)} part(s) - {holes} hole(s)"
    if shared:
        what += f" - {shared} for the points where parts touch"
    return len(parts) - holes - shared, what
