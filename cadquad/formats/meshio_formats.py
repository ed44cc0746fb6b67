"""FEA and visualisation formats written through meshio.

====================  ===========  ====================================================
format                extensions   what travels
====================  ===========  ====================================================
Gmsh 4.1 (ASCII)      .msh         elements, boundary lines, physical groups by name;
                                   read natively (:mod:`cadquad.formats.gmsh`): the
                                   same numbering and edge sets back, no point or
                                   cell sets
VTK XML               .vtu         elements, boundary lines, ``set_id`` cell tags
legacy VTK (ASCII)    .vtk         elements, boundary lines, ``set_id`` cell tags
XDMF (inline XML)     .xdmf .xmf   elements, ``set_id`` tags (facets go in a separate
                                   file in FEniCS; meshio's XDMF has no mixed line3)
MED                   .med         elements, boundary lines (Q9 not in meshio's MED)
====================  ===========  ====================================================

Every float is written exactly (Gmsh and XDMF XML: ``%.16e``; VTK ASCII: numpy's
shortest ``repr``; VTU and MED: binary), so :func:`cadquad.read` gives the points back bit
for bit in the order written. The integer ``set_id`` tags carry no names, so VTK,
XDMF and MED files read back without sets (how sets are carried: below). Abaqus / CalculiX ``.inp`` and Nastran ``.bdf`` have native writers
(:mod:`cadquad.formats.abaqus`, :mod:`cadquad.formats.nastran`).

The bridge, ``QuadMesh`` <-> ``meshio.Mesh`` (:func:`to_meshio`, :func:`from_meshio`):
a cadquad mesh goes to meshio as cell blocks: the elements (``quad``,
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

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad._base.optional import require
from cadquad.errors import FormatError
from cadquad.formats import Format, register
from cadquad.kernels.higher import midpoints_of
from cadquad.quadmesh import QuadMesh, repeated_set_members

__all__ = ["to_meshio", "from_meshio", "boundary_lines"]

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
    key, mid = midpoints_of(*mesh.cells, len(mesh.points))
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


@dataclass(frozen=True)
class _Spec:
    meshio_format: str
    extensions: tuple[str, ...]
    description: str
    options: dict[str, Any] = field(default_factory=dict)
    boundary: bool = True  # write the edge sets as line cells
    tags: str | None = "set_id"  # "gmsh", "set_id" or None
    sets: bool = False  # pass point_sets / cell_sets on (formats that store them)
    cell_types: tuple[str, ...] = ("quad", "quad8", "quad9", "triangle6")
    xyz: bool = True  # the format (or its meshio writer) wants 3-D points
    merge_lines: bool = False  # one block for all boundary lines (MED allows one per type)


_SPECS = {
    "gmsh": _Spec(
        "gmsh",
        (".msh",),
        "Gmsh 4.1 ASCII with physical groups; read back with its numbering and edge sets (no point or cell sets)",
        {"binary": False},
        tags="gmsh",
    ),
    "vtu": _Spec("vtu", (".vtu",), "VTK XML unstructured grid, set_id tags (read back without sets)"),
    "vtk": _Spec(
        "vtk", (".vtk",), "legacy VTK ASCII, set_id tags (read back without sets)", {"binary": False}
    ),
    "xdmf": _Spec(
        "xdmf",
        (".xdmf", ".xmf"),
        "XDMF (FEniCS), data inline, set_id tags, no boundary lines (read back without sets)",
        {"data_format": "XML"},
        boundary=False,
        xyz=False,
    ),
    "med": _Spec(
        "med",
        (".med",),
        "MED (Salome, Code_Aster), boundary lines, no quad9 (read back without sets)",
        tags=None,
        cell_types=("quad", "quad8", "triangle6"),
        merge_lines=True,
        xyz=False,
    ),
}


def _dim_tags(mm: Any) -> np.ndarray:
    """Gmsh entity of every node: a boundary node belongs to one of the curves (sides) it
    lies on, every other node to surface 1.

    meshio writes only the entities that own a node, and its reader fails on elements of
    an entity it did not see; so every curve must own a node, even a side of one edge
    whose two ends are corners. The curves with the fewest nodes choose first; a curve
    left with none takes a node from a curve that has two or more."""
    dim_tags = np.tile(np.array([2, 1], dtype=np.int64), (len(mm.points), 1))
    owner = np.full(len(mm.points), -1, dtype=np.int64)
    curves = {}  # entity tag -> its nodes
    for block, geo in zip(mm.cells[1:], mm.cell_data["gmsh:geometrical"][1:], strict=True):
        tags = np.repeat(np.asarray(geo), block.data.shape[1])
        nodes = block.data.ravel()
        for t in np.unique(tags):  # a loop over sides, not nodes
            curves[int(t)] = np.unique(np.concatenate([curves.get(int(t), []), nodes[tags == t]])).astype(
                np.int64
            )
    count = dict.fromkeys(curves, 0)
    for t in sorted(curves, key=lambda t: len(curves[t])):
        free = curves[t][owner[curves[t]] < 0]
        if not len(free):
            held = [n for n in curves[t] if count[int(owner[n])] > 1]
            free = np.array(held[:1], dtype=np.int64)
            for n in free:
                count[int(owner[n])] -= 1
        owner[free] = t
        count[t] += len(free)
    on_curve = owner >= 0
    dim_tags[on_curve, 0] = 1
    dim_tags[on_curve, 1] = owner[on_curve]
    return dim_tags


def _writer(name: str, spec: _Spec):
    def write(mesh: QuadMesh, path: str | os.PathLike[str], **user: Any) -> None:
        meshio = require("meshio", f"writing {name}")
        kind = mesh.cells[0]
        if kind not in spec.cell_types:
            raise FormatError(
                f"format {name} (through meshio) cannot hold {kind} elements; it takes: {', '.join(spec.cell_types)}"
            )
        mm = to_meshio(mesh, tags=spec.tags)
        if not spec.boundary and len(mm.cells) > 1:
            mm = meshio.Mesh(
                mm.points,
                mm.cells[:1],
                cell_data={k: v[:1] for k, v in mm.cell_data.items()},
                field_data=mm.field_data,
            )
        if spec.merge_lines and len(mm.cells) > 2:
            merged = np.concatenate([c.data for c in mm.cells[1:]])
            mm = meshio.Mesh(mm.points, [mm.cells[0], (mm.cells[1].type, merged)])
        if spec.xyz and mm.points.shape[1] == 2:
            mm.points = np.column_stack([mm.points, np.zeros(len(mm.points))])
        if spec.tags == "gmsh":
            mm.point_data["gmsh:dim_tags"] = _dim_tags(mm)
        if not spec.sets:
            mm.point_sets, mm.cell_sets = {}, {}
        meshio.write(path, mm, file_format=spec.meshio_format, **{**spec.options, **user})

    return write


def _reader(name: str, spec: _Spec):
    def read(path: str | os.PathLike[str]) -> QuadMesh:
        if name == "gmsh":  # meshio's reader renumbers the nodes: read the tags natively
            from cadquad.formats.gmsh import read_msh

            return read_msh(path)
        meshio = require("meshio", f"reading {name}")
        return from_meshio(meshio.read(path, file_format=spec.meshio_format))

    return read


def _options(spec: _Spec):
    def names() -> tuple[str, ...]:
        """The keyword options of meshio's writer for the format (passed on to it)."""
        import importlib
        import inspect

        require("meshio", f"writing {spec.meshio_format}")
        writer = importlib.import_module(f"meshio.{spec.meshio_format}").write
        if spec.meshio_format == "xdmf":  # write(*args, **kwargs) hands everything to its writer class
            writer = importlib.import_module("meshio.xdmf.main").XdmfWriter.__init__
        params = list(inspect.signature(writer).parameters.values())
        named = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
        named = named[named.index("mesh") + 1 :]
        if spec.meshio_format == "vtk":  # write(..., fmt_version, **kwargs) passes binary= on
            named.append("binary")
        return tuple(named)

    return names


for _name, _spec in _SPECS.items():
    register(
        Format(
            _name,
            _spec.extensions,
            _writer(_name, _spec),
            _reader(_name, _spec),
            _spec.description,
            max_order=2,
            options=_options(_spec),
        )
    )
