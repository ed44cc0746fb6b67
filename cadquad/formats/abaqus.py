"""Abaqus / CalculiX input decks (``.inp``): nodes, elements, sets and side surfaces.

Written natively and vectorized (one ``%``-format per block, no Python loop over
nodes or elements), with element names chosen per cell type rather than guessed.
The file holds the mesh only (no materials, steps or loads), so an analysis deck
can ``*INCLUDE`` it or be appended to it. Abaqus and CalculiX read the same deck
except for shells (element names and edge labels), hence ``dialect=``. Checked
against real CalculiX runs in ``tests/test_calculix.py``. Reading is left to
meshio (``meshio.read("mesh.inp")``).
"""

from __future__ import annotations

import os
import re
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad._mesh import ELEMENT_NODES
from cadquad.errors import FormatError
from cadquad.formats import Format, register
from cadquad.formats._ascii import write_table

if TYPE_CHECKING:
    from cadquad._mesh import QuadMesh

__all__ = ["write_inp", "PLANE_ELEMENTS", "SHELL_ELEMENTS", "DIALECTS", "ALL_ELEMENTS_SET"]

#: In-plane elements (plane stress ``CPS``, plane strain ``CPE``, axisymmetric ``CAX``)
#: per cell type; they need the points in the x-y plane (``x = r >= 0`` for ``CAX``).
#: Abaqus and CalculiX have no nine-node plane element.
PLANE_ELEMENTS: dict[str, tuple[str, ...]] = {
    "quad": ("CPS4", "CPS4R", "CPE4", "CPE4R", "CAX4", "CAX4R"),
    "quad8": ("CPS8", "CPS8R", "CPE8", "CPE8R", "CAX8", "CAX8R"),
    "triangle6": ("CPS6", "CPE6", "CAX6"),
    "quad9": (),
}

#: Shell elements per dialect and cell type. Abaqus and CalculiX differ here:
#: Abaqus has ``S8R`` but no ``S8``, ``STRI65`` where CalculiX has ``S6``, and ``S9R5``,
#: which CalculiX lacks.
SHELL_ELEMENTS: dict[str, dict[str, tuple[str, ...]]] = {
    "abaqus": {
        "quad": ("S4", "S4R", "S4R5"),
        "quad8": ("S8R", "S8R5"),
        "triangle6": ("STRI65",),
        "quad9": ("S9R5",),
    },
    "calculix": {
        "quad": ("S4", "S4R"),
        "quad8": ("S8", "S8R"),
        "triangle6": ("S6",),
        "quad9": (),
    },
}

#: The dialects :func:`write_inp` knows.
DIALECTS = tuple(SHELL_ELEMENTS)

#: The element set holding every element.
ALL_ELEMENTS_SET = "EALL"

#: Abaqus limits: 16 entries per data line of a set, 80 characters per name.
_PER_LINE = 16
_MAX_NAME = 80
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def write_inp(
    mesh: QuadMesh,
    path: str | os.PathLike[str],
    *,
    element: str | None = None,
    dialect: str = "abaqus",
) -> None:
    """Write ``mesh`` as an Abaqus / CalculiX input deck (the mesh part of it).

    The deck holds, in this order:

    - ``*NODE``: every point with 1-based id ``i + 1`` and three coordinates
      (``z = 0`` for 2-D points);
    - ``*ELEMENT, TYPE=<element>, ELSET=EALL``: every element of ``mesh.cells``,
      1-based ids, node order unchanged (meshio's order of corner, mid-edge and
      centre nodes is Abaqus' order);
    - ``*NSET, NSET=<name>`` per point set and ``*ELSET, ELSET=<name>`` per cell
      set, at most 16 ids a line (Abaqus' limit);
    - ``*SURFACE, TYPE=ELEMENT, NAME=<name>`` per edge set: one ``element id, face``
      line for each element face holding edges of the set, so that ``*DLOAD`` /
      ``*DSLOAD`` can put a pressure on a side (negative pressure pulls). Faces
      of plane elements are ``S1`` (nodes 1-2), ``S2`` (2-3), ``S3`` (3-4) and
      ``S4`` (4-1), or ``S3`` (3-1) on triangles. Shell edges are ``E1`` ... ``E4``
      in Abaqus and ``S3`` ... ``S6`` in CalculiX (which numbers the shell's
      bottom and top faces ``S1``, ``S2``).

    No materials, sections or steps: ``*INCLUDE, INPUT=mesh.inp`` the file from
    an analysis deck, or append the analysis to it.

    Parameters
    ----------
    mesh : QuadMesh
        The mesh; ``mesh.cells`` gives the element type (``quad``, ``quad8``,
        ``quad9`` or ``triangle6``).
    path : str or path-like
        The file to write (its suffix is not looked at).
    element : str, optional
        The element name, case-insensitive. Plane stress, plane strain and
        axisymmetric elements (both dialects): ``quad``: CPS4, CPS4R, CPE4,
        CPE4R, CAX4, CAX4R; ``quad8``: CPS8, CPS8R, CPE8, CPE8R, CAX8, CAX8R;
        ``triangle6``: CPS6, CPE6, CAX6; none for ``quad9`` (neither program has
        a nine-node plane element). Shells: see :data:`SHELL_ELEMENTS` (Abaqus:
        S4, S4R, S4R5, S8R, S8R5, STRI65, S9R5; CalculiX: S4, S4R, S8, S8R, S6).
        Default: plane stress (CPS4, CPS8, CPS6) for 2-D points, the dialect's
        first shell (S4, S8R or S8, STRI65 or S6, S9R5) for 3-D points.
    dialect : {"abaqus", "calculix"}
        Which program reads the deck; it decides the shell names and the shell
        edge labels only.

    Raises
    ------
    FormatError
        For an element name that does not fit the cell type or the dialect (the
        message lists the allowed ones), plane elements on points off the x-y
        plane, axisymmetric elements at ``x < 0``, set names that are not Abaqus
        names (a letter, then letters, digits or ``_``, at most 80 characters,
        unique ignoring case), non-finite coordinates, or an edge that no element
        face holds.

    Examples
    --------
    >>> import os, tempfile
    >>> import cadquad
    >>> import cadquad.formats.abaqus
    >>> m = cadquad.mesh([(0, 0), (4, 0), (4, 1), (0, 1)], divisions=2, scheme="quads")
    >>> path = os.path.join(tempfile.mkdtemp(), "plate.inp")
    >>> m.write(path, element="CPE4")
    >>> lines = open(path).read().splitlines()
    >>> lines[lines.index("*NODE") + 2]
    '2, 4.0, 0.0, 0.0'
    >>> [ln for ln in lines if ln.startswith("*ELEMENT")]
    ['*ELEMENT, TYPE=CPE4, ELSET=EALL']
    >>> i = lines.index("*SURFACE, TYPE=ELEMENT, NAME=side_1")
    >>> lines[i + 1 : i + 3]  # the right side (x = 4): face 2-3 of element 4, face 3-4 of element 6
    ['4, S2', '6, S3']
    """
    if dialect not in SHELL_ELEMENTS:
        raise FormatError(f"unknown dialect {dialect!r}; choose one of: {', '.join(DIALECTS)}")
    cell_type, cells = mesh.cells
    cells = np.asarray(cells, dtype=np.int64)
    points = np.asarray(mesh.points, dtype=np.float64)
    name, shell = _element_name(cell_type, element, points.shape[1], dialect)
    _check_points(points, name, shell)
    _check_sets(mesh, len(points), len(cells))
    xyz = np.column_stack([points, np.zeros(len(points))]) if points.shape[1] == 2 else points
    head = (
        f"** cadquad: {len(points)} nodes, {len(cells)} {name} elements ({cell_type}), "
        f"{len(mesh.point_sets)} node sets, {len(mesh.cell_sets)} element sets, "
        f"{len(mesh.edge_sets)} side surfaces ({dialect})\n*NODE\n"
    )
    parts = [f"*ELEMENT, TYPE={name}, ELSET={ALL_ELEMENTS_SET}\n"]
    elements = np.column_stack([np.arange(1, len(cells) + 1), cells + 1])
    tail = []
    for key, nodes in mesh.point_sets.items():
        tail += [f"*NSET, NSET={key}\n", _id_lines(np.asarray(nodes, dtype=np.int64) + 1)]
    for key, elems in mesh.cell_sets.items():
        tail += [f"*ELSET, ELSET={key}\n", _id_lines(np.asarray(elems, dtype=np.int64) + 1)]
    if not shell:
        label, first = "S", 1
    elif dialect == "abaqus":
        label, first = "E", 1  # Abaqus' edge-based surfaces of shells
    else:
        label, first = "S", 3  # CalculiX: S1, S2 are the shell's bottom and top, S3... its edges
    index = _FaceIndex(cell_type, cells, len(points)) if mesh.edge_sets else None
    for key, edges in mesh.edge_sets.items():
        elem, face = index.faces(np.asarray(edges, dtype=np.int64), key)
        lines = np.column_stack([elem + 1, face + first]).ravel().tolist()
        tail += [
            f"*SURFACE, TYPE=ELEMENT, NAME={key}\n",
            (f"%d, {label}%d\n" * len(elem)) % tuple(lines),
        ]
    ids = np.arange(1, len(points) + 1)
    with open(path, "wb") as f:
        f.write(head.encode("ascii"))
        # ccx reads a coordinate from the first 20 characters of its field only (nodes.f, f20.0).
        write_table(f, b"", [ids, xyz[:, 0], xyz[:, 1], xyz[:, 2]], sep=b", ", max_width=20)
        f.write(parts[0].encode("ascii"))
        write_table(f, b"", list(elements.T), sep=b", ")
        f.write("".join(tail).encode("ascii"))


def _element_name(cell_type: str, element: str | None, dim: int, dialect: str) -> tuple[str, bool]:
    """The element name for ``cell_type`` in ``dialect``, and whether it is a shell."""
    plane, shell = PLANE_ELEMENTS[cell_type], SHELL_ELEMENTS[dialect][cell_type]
    allowed = ", ".join(plane + shell) or "none"
    if element is None:
        if dim == 2 and plane:
            return plane[0], False
        if dim == 3 and shell:
            return shell[0], True
        if dim == 2:  # only quad9 has no plane element
            flat = ", or as a flat shell with element='S9R5' (dialect='abaqus')"
            raise FormatError(
                f"Abaqus and CalculiX have no {cell_type} plane element (no nine-node plane stress, plane strain "
                f"or axisymmetric quad); write the mesh as quad8 (CPS8) or quad (CPS4){flat}"
            )
        raise FormatError(f"{dialect} has no {cell_type} shell element; write the mesh as quad8 or quad")
    name = str(element).strip().upper()
    if name in plane:
        return name, False
    if name in shell:
        return name, True
    hint = ""
    other = [d for d in DIALECTS if d != dialect and name in SHELL_ELEMENTS[d][cell_type]]
    if other:
        hint = f" ({name} is a {other[0]} element: pass dialect={other[0]!r})"
    elif cell_type == "quad9" and name[:2] in ("CP", "CA"):
        hint = " (Abaqus and CalculiX have no nine-node plane element: write the mesh as quad8 instead)"
    raise FormatError(
        f"element {element!r} does not fit {cell_type} cells ({ELEMENT_NODES[cell_type]} nodes) in "
        f"{dialect}{hint}; choose one of: {allowed}"
    )


def _check_points(points: NDArray[np.float64], name: str, shell: bool) -> None:
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise FormatError(f"{bad.size} node(s) with non-finite coordinates, first node {int(bad[0]) + 1}")
    if not len(points):
        return
    if not shell and points.shape[1] == 3:
        z = np.abs(points[:, 2])
        if z.max() > 0:
            i = int(np.argmax(z))
            raise FormatError(
                f"{name} is an in-plane element but the points leave the x-y plane: |z| = {z[i]:.6g} at "
                f"node {i + 1}; use a shell element"
            )
    if name.startswith("CAX") and points[:, 0].min() < 0:
        i = int(np.argmin(points[:, 0]))
        raise FormatError(
            f"axisymmetric element {name} needs radius x >= 0, but node {i + 1} has x = {points[i, 0]:.6g}"
        )


def _check_sets(mesh: QuadMesh, n_points: int, n_cells: int) -> None:
    """Refuse set names that are not Abaqus names and set members out of range.

    Abaqus names start with a letter and hold letters, digits and ``_``, at most
    80 characters; Abaqus ignores case, so two names of one kind that differ only
    in case would clash, as would a cell set named EALL. Names are refused rather
    than rewritten so that the user's names reach the solver unchanged."""
    kinds = (
        ("point", mesh.point_sets, n_points),
        ("cell", mesh.cell_sets, n_cells),
        ("edge", mesh.edge_sets, n_points),
    )
    for kind, sets, size in kinds:
        seen = {ALL_ELEMENTS_SET: "the set of all elements"} if kind == "cell" else {}
        for key, members in sets.items():
            if not _NAME.match(key) or len(key) > _MAX_NAME:
                raise FormatError(
                    f"{kind} set name {key!r} is not an Abaqus name: it must start with a letter, hold only "
                    f"letters, digits and '_', and have at most {_MAX_NAME} characters (it has {len(key)})"
                )
            clash = seen.get(key.upper())
            if clash is not None:
                raise FormatError(
                    f"{kind} set names {key!r} and {clash} are the same name to Abaqus (it ignores case)"
                )
            seen[key.upper()] = repr(key)
            m = np.asarray(members)
            if m.size and (m.min() < 0 or m.max() >= size):
                raise FormatError(
                    f"{kind} set {key!r} holds indices {int(m.min())}..{int(m.max())}, but there are only {size} "
                    f"{'elements' if kind == 'cell' else 'points'}"
                )


def _id_lines(ids: NDArray[np.int64]) -> str:
    """Ids as comma-separated lines of at most 16 (Abaqus' limit for set data lines)."""
    full, rest = divmod(len(ids), _PER_LINE)
    fmt = (", ".join(["%d"] * _PER_LINE) + "\n") * full
    if rest:
        fmt += ", ".join(["%d"] * rest) + "\n"
    return fmt % tuple(ids.tolist())


class _FaceIndex:
    """Every element face's node pairs as sorted integer keys, built once per write.

    An edge matches a face when its two nodes are the face's two corners, or one
    corner and the face's mid-edge node (edges of the corner quads of a
    second-order mesh)."""

    def __init__(self, cell_type: str, cells: NDArray[np.int64], n_points: int) -> None:
        k = 3 if cell_type == "triangle6" else 4
        corner = cells[:, :k]
        nxt = np.roll(corner, -1, axis=1)
        pairs = [(corner, nxt)]
        if cells.shape[1] > k:  # second order: mid-edge node of face j is node k + j
            mid = cells[:, k : 2 * k]
            pairs += [(corner, mid), (mid, nxt)]
        a = np.concatenate([p[0] for p in pairs], axis=1)  # (M, k * len(pairs))
        b = np.concatenate([p[1] for p in pairs], axis=1)
        self.n = np.int64(max(n_points, 1))
        table = (np.minimum(a, b) * self.n + np.maximum(a, b)).ravel()
        self.order = np.argsort(table, kind="stable")
        self.table = table[self.order]
        self.width, self.k = a.shape[1], k

    def faces(self, edges: NDArray[np.int64], key: str) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The (element, local face) pairs, 0-based, whose faces hold ``edges``; several
        edges on one face give that face once."""
        if edges.size == 0:
            return np.empty(0, np.int64), np.empty(0, np.int64)
        query = np.minimum(edges[:, 0], edges[:, 1]) * self.n + np.maximum(edges[:, 0], edges[:, 1])
        lo = np.searchsorted(self.table, query, side="left")
        hi = np.searchsorted(self.table, query, side="right")
        missing = np.flatnonzero(hi == lo)
        if missing.size:
            e = edges[missing[0]]
            raise FormatError(
                f"edge set {key!r}: {missing.size} of its {len(edges)} edges lie on no element face, "
                f"first edge {int(missing[0])} (nodes {int(e[0]) + 1}, {int(e[1]) + 1})"
            )
        cnt = hi - lo
        starts = np.repeat(lo - np.cumsum(cnt) + cnt, cnt)
        slot = self.order[starts + np.arange(int(cnt.sum()))]
        found = np.unique(np.column_stack([slot // self.width, slot % self.width % self.k]), axis=0)
        return found[:, 0], found[:, 1]


def read_inp(path: str | os.PathLike[str]) -> QuadMesh:
    """Read an ``.inp`` deck's quads and node sets back, through meshio's Abaqus reader."""
    from cadquad._meshio import from_meshio
    from cadquad._optional import require

    meshio = require("meshio", "reading Abaqus input")
    return from_meshio(meshio.read(path, file_format="abaqus"))


register(
    Format(
        "abaqus",
        (".inp",),
        write_inp,
        read_inp,
        "Abaqus / CalculiX input deck: nodes, elements, node sets and side surfaces",
        max_order=2,
    )
)
