"""Writing Abaqus / CalculiX input decks (see :mod:`cadquad.formats.abaqus`)."""

from __future__ import annotations

import os
import re
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import FormatError
from cadquad.formats._ascii import write_table
from cadquad.formats.abaqus.names import (
    _QUADS_TAG,
    _SIGNATURE,
    ALL_ELEMENTS_SET,
    ALL_NODES_SET,
    DEFAULT_DIALECT,
    DIALECTS,
    PLANE_ELEMENTS,
    SET_PREFIXES,
    SHELL_ELEMENTS,
)
from cadquad.quadmesh import ELEMENT_NODES, repeated_set_members

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["write_inp"]

#: Abaqus limits: 16 entries per data line of a set, 80 characters per name (CalculiX
#: refuses longer names too).
_PER_LINE = 16
_MAX_NAME = 80
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

#: Node order of an element mirrored in its plane: the corners reversed from the
#: first, the mid-edge nodes following their edges (the centre stays).
_MIRRORED = {
    "quad": [0, 3, 2, 1],
    "quad8": [0, 3, 2, 1, 7, 6, 5, 4],
    "quad9": [0, 3, 2, 1, 7, 6, 5, 4, 8],
    "triangle6": [0, 2, 1, 5, 4, 3],
}


def write_inp(
    mesh: QuadMesh,
    path: str | os.PathLike[str],
    *,
    element: str | None = None,
    dialect: str = DEFAULT_DIALECT,
) -> None:
    """Write ``mesh`` as a CalculiX / Abaqus input deck (the mesh part of it).

    The deck holds, in this order:

    - ``*NODE``: every point with 1-based id ``i + 1`` and three coordinates
      (``z = 0`` for 2-D points);
    - ``*ELEMENT, TYPE=<element>, ELSET=EALL``: every element of ``mesh.cells``,
      1-based ids, in meshio's node order (corners, mid-edge nodes, centre), which is
      Abaqus' order. Plane elements must run counter-clockwise in x-y, so a plane
      element that does not (the quads of a CAD face in the x-y plane whose outward
      normal is -z) is written mirrored: corners reversed from the first, mid-edge
      nodes following their edges (``quad8``: 0, 3, 2, 1, 7, 6, 5, 4); the header
      comment says how many. Shells keep the mesh's order (it gives their normal).
      A six-node triangle mesh's quads follow as ``**Q`` comment lines (solvers skip
      them), so that :func:`read_inp` gives the whole mesh back;
    - ``*NSET, NSET=NALL, GENERATE``: every node;
    - ``*NSET, NSET=N_<name>`` per point set and ``*ELSET, ELSET=E_<name>`` per cell
      set, members in the set's order, at most 16 ids a line (Abaqus' limit);
    - ``*SURFACE, TYPE=ELEMENT, NAME=S_<name>`` per edge set: one ``element id, face``
      line for each element face holding edges of the set, in the set's order, so
      that ``*DLOAD`` / ``*DSLOAD`` can put a pressure on a side (negative pressure
      pulls). Faces of plane elements are ``S1`` (nodes 1-2), ``S2`` (2-3), ``S3``
      (3-4) and ``S4`` (4-1), or ``S3`` (3-1) on triangles, counted on the element as
      written. Shell edges are ``S3`` ... ``S6`` in CalculiX (which numbers the
      shell's bottom and top faces ``S1``, ``S2``) and ``E1`` ... ``E4`` in Abaqus.

    Set names: a cadquad mesh has point, cell and edge sets of the same name
    (``edge_3``), but the solvers need names unique across node sets, element
    sets and surfaces, ignoring case (CalculiX applies a ``*DSLOAD`` on a surface
    that shares its name with an element set as nothing). So each kind gets a
    prefix: ``*CLOAD`` / ``*BOUNDARY`` on ``N_edge_3``, ``*DSLOAD`` on ``S_edge_3``,
    sections on ``E_face_0`` or ``EALL``. :func:`cadquad.read` of the deck gives the
    names without their prefixes back.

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
        a nine-node plane element). Shells: see :data:`SHELL_ELEMENTS` (CalculiX:
        S4, S4R, S8, S8R, S6; Abaqus: S4, S4R, S4R5, S8R, S8R5, STRI65, S9R5).
        Default: plane stress (CPS4, CPS8, CPS6) when every point has ``z == 0``
        (2-D meshes, and CAD meshes of faces in the x-y plane), the dialect's first
        shell (S4; S8 or S8R; S6 or STRI65; S9R5 in Abaqus) otherwise. ``"S4"``
        writes a flat mesh as shells.
    dialect : {"calculix", "abaqus"}
        Which program reads the deck; it decides the shell names and the shell
        edge labels only.

    Raises
    ------
    FormatError
        For an element name that does not fit the cell type or the dialect (the
        message lists the allowed ones), plane elements on points off the x-y
        plane, axisymmetric elements at ``x < 0``, set names that are not Abaqus
        names (a letter, then letters, digits or ``_``, at most 80 characters with
        the prefix, so 78 without; unique ignoring case), a set listing a member
        twice, non-finite coordinates, or an edge that no element face holds.
        Nothing is written then.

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
    >>> i = lines.index("*SURFACE, TYPE=ELEMENT, NAME=S_side_1")
    >>> lines[i + 1 : i + 3]  # the right side (x = 4), upwards: face 3-4 of element 6, face 2-3 of element 4
    ['6, S3', '4, S2']
    >>> sorted(cadquad.read(path).edge_sets) == sorted(m.edge_sets)
    True
    """
    if dialect not in SHELL_ELEMENTS:
        raise FormatError(f"unknown dialect {dialect!r}; choose one of: {', '.join(DIALECTS)}")
    cell_type, cells = mesh.cells
    cells = np.asarray(cells, dtype=np.int64)
    points = np.asarray(mesh.points, dtype=np.float64)
    flat = points.shape[1] == 2 or bool(np.all(points[:, 2] == 0))
    name, shell = _element_name(cell_type, element, flat, dialect)
    _check_points(points, name, shell)
    _check_sets(mesh, len(points), len(cells))
    mirrored = 0
    if not shell:
        cells, mirrored = _counter_clockwise(cell_type, cells, points)
    xyz = np.column_stack([points, np.zeros(len(points))]) if points.shape[1] == 2 else points
    head = (
        f"{_SIGNATURE} {len(points)} nodes, {len(cells)} {name} elements ({cell_type}), "
        f"{len(mesh.point_sets)} node sets, {len(mesh.cell_sets)} element sets, "
        f"{len(mesh.edge_sets)} side surfaces ({dialect})\n"
        f"** sets: node sets N_<name>, element sets E_<name>, surfaces S_<name>; "
        f"{ALL_NODES_SET}: every node, {ALL_ELEMENTS_SET}: every element\n"
    )
    if mirrored:
        head += (
            f"** {mirrored} elements clockwise in x-y (a face whose normal is -z) are written mirrored, "
            "counter-clockwise\n"
        )
    head += "*NODE\n"
    parts = [f"*ELEMENT, TYPE={name}, ELSET={ALL_ELEMENTS_SET}\n"]
    elements = np.column_stack([np.arange(1, len(cells) + 1), cells + 1])
    tail = [f"*NSET, NSET={ALL_NODES_SET}, GENERATE\n1, {len(points)}, 1\n"] if len(points) else []
    pre = SET_PREFIXES
    for key, nodes in mesh.point_sets.items():
        tail += [f"*NSET, NSET={pre['point']}{key}\n", _id_lines(np.asarray(nodes, dtype=np.int64) + 1)]
    for key, elems in mesh.cell_sets.items():
        tail += [f"*ELSET, ELSET={pre['cell']}{key}\n", _id_lines(np.asarray(elems, dtype=np.int64) + 1)]
    label, first = _face_labels(shell, dialect)
    index = _FaceIndex(cell_type, cells, len(points)) if mesh.edge_sets else None
    for key, edges in mesh.edge_sets.items():
        elem, face = index.faces(np.asarray(edges, dtype=np.int64).reshape(-1, 2), key)
        lines = np.column_stack([elem + 1, face + first]).ravel().tolist()
        tail += [
            f"*SURFACE, TYPE=ELEMENT, NAME={pre['edge']}{key}\n",
            (f"%d, {label}%d\n" * len(elem)) % tuple(lines),
        ]
    ids = np.arange(1, len(points) + 1)
    with open(path, "wb") as f:
        f.write(head.encode("ascii"))
        # ccx reads a coordinate from the first 20 characters of its field only (nodes.f, f20.0).
        write_table(f, b"", [ids, xyz[:, 0], xyz[:, 1], xyz[:, 2]], sep=b", ", max_width=20)
        f.write(parts[0].encode("ascii"))
        write_table(f, b"", list(elements.T), sep=b", ")
        if cell_type == "triangle6":  # the quads are not elements: keep them for read_inp
            f.write(b"** the quads of the six-node triangle mesh (for cadquad.read)\n")
            write_table(f, _QUADS_TAG.encode("ascii"), list((mesh.quads + 1).T), sep=b", ")
        f.write("".join(tail).encode("ascii"))


def _face_labels(shell: bool, dialect: str) -> tuple[str, int]:
    """The letter and first number of the element faces a side surface names."""
    if not shell:
        return "S", 1
    if dialect == "abaqus":
        return "E", 1  # Abaqus' edge-based surfaces of shells
    return "S", 3  # CalculiX: S1, S2 are the shell's bottom and top, S3... its edges


def _counter_clockwise(
    cell_type: str, cells: NDArray[np.int64], points: NDArray[np.float64]
) -> tuple[NDArray[np.int64], int]:
    """``cells`` with every element that is clockwise in x-y mirrored (see
    :data:`_MIRRORED`), and how many were."""
    k = 3 if cell_type == "triangle6" else 4
    xy = points[:, :2][cells[:, :k]]  # (M, k, 2)
    xy = xy - xy[:, :1]  # about the first corner: no cancellation on far-off parts
    nxt = np.roll(xy, -1, axis=1)
    twice_area = (xy[..., 0] * nxt[..., 1] - nxt[..., 0] * xy[..., 1]).sum(axis=1)
    cw = twice_area < 0
    if not cw.any():
        return cells, 0
    out = cells.copy()
    out[cw] = cells[cw][:, _MIRRORED[cell_type]]
    return out, int(cw.sum())


def _element_name(cell_type: str, element: str | None, flat: bool, dialect: str) -> tuple[str, bool]:
    """The element name for ``cell_type`` in ``dialect``, and whether it is a shell."""
    plane, shell = PLANE_ELEMENTS[cell_type], SHELL_ELEMENTS[dialect][cell_type]
    allowed = ", ".join(plane + shell) or "none"
    if element is None:
        if flat and plane:
            return plane[0], False
        if not flat and shell:
            return shell[0], True
        if flat:  # only quad9 has no plane element
            raise FormatError(
                f"Abaqus and CalculiX have no {cell_type} plane element (no nine-node plane stress, plane strain "
                f"or axisymmetric quad); write the mesh as quad8 (CPS8) or quad (CPS4), or as a flat shell with "
                f"element='S9R5' (dialect='abaqus')"
            )
        other = [d for d in DIALECTS if d != dialect and SHELL_ELEMENTS[d][cell_type]]
        hint = f", or pass dialect={other[0]!r} ({SHELL_ELEMENTS[other[0]][cell_type][0]})" if other else ""
        raise FormatError(
            f"{dialect} has no {cell_type} shell element; write the mesh as quad8 or quad{hint}"
        )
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
    """Refuse set names that are not Abaqus names, members out of range and members
    listed twice.

    Abaqus names start with a letter and hold letters, digits and ``_``, at most
    80 characters (with the prefix); Abaqus and CalculiX ignore case, so two names of
    one kind that differ only in case would clash. Names are refused rather than
    rewritten so that the user's names reach the solver unchanged (behind their
    prefix); a repeated member would count twice in a solver's sums."""
    kinds = (
        ("point", mesh.point_sets, n_points),
        ("cell", mesh.cell_sets, n_cells),
        ("edge", mesh.edge_sets, n_points),
    )
    for kind, sets, size in kinds:
        prefix = SET_PREFIXES[kind]
        seen: dict[str, str] = {}
        for key, members in sets.items():  # a loop over set names
            full = prefix + key
            if not _NAME.match(key) or len(full) > _MAX_NAME:
                raise FormatError(
                    f"{kind} set name {key!r} is not an Abaqus name: it must start with a letter, hold only "
                    f"letters, digits and '_', and have at most {_MAX_NAME - len(prefix)} characters (it has "
                    f"{len(key)}; the deck names it {prefix}<name>, at most {_MAX_NAME})"
                )
            clash = seen.get(full.upper())
            if clash is not None:
                raise FormatError(
                    f"{kind} set names {key!r} and {clash} are the same name to Abaqus and CalculiX (they ignore case)"
                )
            seen[full.upper()] = repr(key)
            m = np.asarray(members)
            if m.size and (m.min() < 0 or m.max() >= size):
                raise FormatError(
                    f"{kind} set {key!r} holds indices {int(m.min())}..{int(m.max())}, but there are only {size} "
                    f"{'elements' if kind == 'cell' else 'points'}"
                )
    repeated = repeated_set_members(mesh)
    if repeated:
        raise FormatError(f"{repeated[0]}; a solver would count it twice in loads and reactions")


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
        """The (element, local face) pairs, 0-based, whose faces hold ``edges``, in the
        order of the edges; several edges on one face give that face once."""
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
        pairs = np.column_stack([slot // self.width, slot % self.width % self.k])
        _, first = np.unique(pairs, axis=0, return_index=True)
        found = pairs[np.sort(first)]  # each face once, where the set first reaches it
        return found[:, 0], found[:, 1]
