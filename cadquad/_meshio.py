"""The bridge to meshio: ``QuadMesh`` <-> ``meshio.Mesh`` with boundary lines and sets.

A cadquad mesh goes to meshio as cell blocks: the elements (``quad``,
``quad8``, ``quad9`` or ``triangle6``), then one block of boundary lines per
edge set (``line``, or ``line3`` with the mid-edge node for second-order meshes). Sets
travel three ways, so each format keeps what it can:

* ``point_sets`` and ``cell_sets`` (Abaqus-like formats keep these);
* ``cell_data["gmsh:physical"]`` / ``["gmsh:geometrical"]`` with ``field_data``
  names: Gmsh physical groups (edge set ``i`` is curve entity and physical line
  ``i + 1``, one cell block each; the domain is surface entity 1 and physical
  surface ``len(edge_sets) + 1``, named ``"domain"``);
* ``cell_data["set_id"]``: the same integer tags for VTK / XDMF readers (FEniCS
  ``MeshTags``, ParaView).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.optional import require
from cadquad.errors import FormatError

if TYPE_CHECKING:
    from cadquad._mesh import QuadMesh

__all__ = ["to_meshio", "from_meshio"]

_FACE_TYPES = ("quad", "quad8", "quad9", "triangle6")


def boundary_lines(mesh: QuadMesh) -> list[tuple[str, str, NDArray[np.int64]]]:
    """Each edge set as a block of line cells: ``(name, "line" | "line3", connectivity)``.

    Second-order meshes give ``line3`` cells ``(a, b, mid)``: for Q8 / Q9 the mid-edge
    node of each boundary edge; for six-node triangles two consecutive quad edges
    along a side are one triangle edge, its middle node the shared one.
    """
    out = []
    if mesh.order == 1:
        for name, e in mesh.edge_sets.items():
            out.append((name, "line", np.asarray(e, dtype=np.int64).reshape(-1, 2)))
        return out
    if mesh.element_type == "triangle6":
        for name, e in mesh.edge_sets.items():
            e = np.asarray(e, dtype=np.int64).reshape(-1, 2)
            if len(e) % 2 or np.any(e[0::2, 1] != e[1::2, 0]):
                raise FormatError(f"edge set {name!r} does not pair up into six-node triangle edges")
            out.append((name, "line3", np.column_stack([e[0::2, 0], e[1::2, 1], e[0::2, 1]])))
        return out
    from cadquad._higher import midpoints_of

    key, mid = midpoints_of(mesh)
    n = np.int64(len(mesh.points))
    for name, e in mesh.edge_sets.items():
        lines = np.asarray(e, dtype=np.int64).reshape(-1, 2)
        k = np.minimum(lines[:, 0], lines[:, 1]) * n + np.maximum(lines[:, 0], lines[:, 1])
        i = np.minimum(np.searchsorted(key, k), max(len(key) - 1, 0))
        if len(k) and np.any(key[i] != k):
            raise FormatError(f"edge set {name!r} holds an edge that is not an element edge")
        out.append((name, "line3", np.column_stack([lines, mid[i]])))
    return out


def to_meshio(mesh: QuadMesh, *, tags: str | None = "all") -> Any:
    """Convert to a ``meshio.Mesh`` (see the module docstring).

    A set that lists a member twice (an edge either way round) is refused with a
    :class:`~cadquad.errors.FormatError`: it would become a repeated boundary line.

    ``tags`` picks the integer cell tags to add: ``"all"``, ``"gmsh"``
    (``gmsh:physical`` / ``gmsh:geometrical``), ``"set_id"`` or ``None``.

    Examples
    --------
    >>> import cadquad
    >>> mm = cadquad.mesh("six_sided", divisions=2).to_meshio()
    >>> [c.type for c in mm.cells][:3], sorted(mm.field_data)[:2]
    (['quad', 'line', 'line'], ['domain', 'side_0'])
    """
    from cadquad._mesh import repeated_set_members

    meshio = require("meshio", "converting to meshio")
    repeated = repeated_set_members(mesh)
    if repeated:  # a repeated edge would become a second boundary line, a node a second entry
        raise FormatError(f"{repeated[0]}; a solver would count it twice in loads and reactions")
    kind, conn = mesh.cells
    lines = boundary_lines(mesh)
    cells = [(kind, conn)] + [(t, c) for _, t, c in lines]
    nb = len(cells)
    domain_tag = len(lines) + 1
    field_data = {"domain": np.array([domain_tag, 2])}
    cell_sets: dict[str, list[NDArray[np.int64]]] = {}
    faces = len(conn) if tags else 0  # no per-cell tags: skip the arrays
    physical = [np.full(faces, domain_tag, dtype=np.int64)]
    geometrical = [np.ones(faces, dtype=np.int64)]  # the one surface entity
    for i, (name, _, c) in enumerate(lines):
        physical.append(np.full(len(c), i + 1, dtype=np.int64))
        geometrical.append(np.full(len(c), i + 1, dtype=np.int64))  # one curve entity per side
        field_data[name] = np.array([i + 1, 1])
        per_block = [np.empty(0, dtype=np.int64)] * nb
        per_block[i + 1] = np.arange(len(c), dtype=np.int64)
        cell_sets[name] = per_block
    for name, idx in mesh.cell_sets.items():
        cell_sets[name] = [np.asarray(idx, dtype=np.int64)] + [np.empty(0, dtype=np.int64)] * (nb - 1)
    cell_data: dict[str, list[NDArray[np.int64]]] = {}
    if tags in ("all", "gmsh"):
        cell_data["gmsh:physical"], cell_data["gmsh:geometrical"] = physical, geometrical
    if tags in ("all", "set_id"):
        cell_data["set_id"] = physical
    points = mesh.points
    point_sets = {k: np.asarray(v) for k, v in mesh.point_sets.items()}
    used = np.ones(len(points), dtype=bool)
    if kind == "triangle6":  # six-node triangles leave the quads' centroids out: drop them
        used[:] = False
        used[conn.ravel()] = True
    if not used.all():
        new = np.cumsum(used) - 1
        points = points[used]
        cells = [(t, new[c]) for t, c in cells]
        point_sets = {k: new[v] for k, v in point_sets.items()}
    return meshio.Mesh(
        points,
        cells,
        point_sets=point_sets,
        cell_sets=cell_sets,
        cell_data=cell_data,
        field_data=field_data if tags else {},
    )


def from_meshio(mm: Any) -> QuadMesh:
    """Convert a ``meshio.Mesh`` holding quads (or second-order faces) to a ``QuadMesh``.

    The first face block is taken; line blocks become edge sets through Gmsh
    physical names (``field_data``) or ``cell_sets``; point sets are kept.
    """
    from cadquad._mesh import QuadMesh

    blocks = [c for c in mm.cells if c.type in _FACE_TYPES]
    if not blocks:
        types = ", ".join(sorted({c.type for c in mm.cells})) or "none"
        raise FormatError(f"the file holds no quads (cell types: {types})")
    face = blocks[0]
    pts = np.asarray(mm.points, dtype=np.float64)
    if pts.shape[1] == 3 and np.all(pts[:, 2] == 0):
        pts = pts[:, :2]
    conn = np.asarray(face.data, dtype=np.int64)
    if face.type == "triangle6":
        raise FormatError(
            "a six-node triangle mesh cannot be read back as quads (its centroids are not stored)"
        )
    quads = conn[:, :4]
    edge_sets: dict[str, NDArray[np.int64]] = {}
    line_idx = [i for i, c in enumerate(mm.cells) if c.type in ("line", "line3")]
    phys = mm.cell_data.get("gmsh:physical")
    if line_idx and phys is not None and mm.field_data:
        names = {int(v[0]): k for k, v in mm.field_data.items() if int(v[1]) == 1}
        for i in line_idx:
            data = np.asarray(mm.cells[i].data, dtype=np.int64)[:, :2]
            tag = np.asarray(phys[i])
            for t in np.unique(tag):
                if int(t) in names:
                    edge_sets[names[int(t)]] = data[tag == t]
    elif line_idx:
        for name, per_block in mm.cell_sets.items():
            for i in line_idx:
                if i < len(per_block) and len(per_block[i]):
                    edge_sets[name] = np.asarray(mm.cells[i].data, dtype=np.int64)[
                        np.asarray(per_block[i]), :2
                    ]
    used = np.zeros(len(pts), dtype=bool)
    used[conn.ravel()] = True
    if not used.all():  # some writers add nothing, but a foreign file may carry stray nodes
        new = np.cumsum(used) - 1
        pts, conn, quads = pts[used], new[conn], new[quads]
        edge_sets = {k: new[v] for k, v in edge_sets.items()}
        point_sets = {k: new[np.asarray(v)] for k, v in mm.point_sets.items()}
    else:
        point_sets = {k: np.asarray(v) for k, v in mm.point_sets.items()}
    kw: dict[str, Any] = {}
    if face.type != "quad":
        kw = {"element_type": face.type, "elements": conn}
    return QuadMesh(points=pts, quads=quads, point_sets=point_sets, edge_sets=edge_sets, **kw)
