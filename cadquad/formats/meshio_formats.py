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
XDMF and MED files read back without sets. See :mod:`cadquad._meshio` for how sets
are carried. Abaqus / CalculiX ``.inp`` and Nastran ``.bdf`` have native writers
(:mod:`cadquad.formats.abaqus`, :mod:`cadquad.formats.nastran`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cadquad._base.optional import require
from cadquad.errors import FormatError
from cadquad.formats import Format, register

if TYPE_CHECKING:
    from cadquad._mesh import QuadMesh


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
        from cadquad._meshio import to_meshio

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
        from cadquad._meshio import from_meshio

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
