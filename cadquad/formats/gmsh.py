"""A native reader for Gmsh 4.1 ASCII ``.msh`` files that keeps the node numbering.

meshio's reader returns the nodes in file order, which Gmsh groups by entity
(cadquad's own files put the nodes of each boundary curve first), and drops the
node tags: the mesh read back is renumbered. This reader puts node ``i`` of the
mesh at the node with the ``i``-th smallest tag, so a file cadquad wrote
(tags ``1 .. N`` in its own order) reads back as exactly the mesh written, and
a file Gmsh wrote keeps Gmsh's numbering. Coordinates are parsed by numpy, which
rounds correctly: cadquad writes 17 significant digits (meshio's ``%.16e``), so
every float comes back bit for bit.

What it reads
-------------
* ``$Nodes``: every entity block, with its tags (parametric coordinates skipped);
* ``$Elements``: quads (Gmsh type 3), Q8 (16), Q9 (10) and six-node triangles
  (9) as the elements, ordered by element tag; lines (1) and three-node lines
  (8) as edges; points (15) are ignored. Faces of more than one type (a partly
  recombined mesh keeps triangles) are refused, with the counts;
* ``$Entities`` and ``$PhysicalNames``: the lines of every curve in a physical
  group of dimension 1 become the edge set of that group's name (unnamed groups
  become ``physical_<tag>``), in element tag order; a physical group of
  dimension 2 becomes a cell set, except cadquad's own ``domain`` group when it
  holds every element;
* anything else (``$NodeData``, ``$Periodic``, comments) is skipped.

Gmsh files carry no point sets, and cadquad's files none of its cell sets (one
surface entity holds every element). A six-node triangle mesh cannot be read
back as quads (the quads' centroids are not in the file). Binary files and
other versions go through meshio's reader, whose numbering is the file's order.
"""

from __future__ import annotations

import os
import re
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import FormatError

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["read_msh", "GMSH_TYPES"]

#: Gmsh element type -> (cadquad / meshio name, nodes per element), for the types read.
GMSH_TYPES: dict[int, tuple[str, int]] = {
    1: ("line", 2),
    8: ("line3", 3),
    15: ("vertex", 1),
    2: ("triangle", 3),
    3: ("quad", 4),
    9: ("triangle6", 6),
    10: ("quad9", 9),
    16: ("quad8", 8),
}
_FACES = ("quad", "quad8", "quad9", "triangle6")
_NAME = re.compile(rb'^\s*(\d+)\s+(-?\d+)\s+"(.*)"\s*$')


def _header(f: IO[bytes]) -> bytes:
    """The next section's name (``$Nodes`` -> ``b"Nodes"``), or ``b""`` at the end."""
    while True:
        line = f.readline()
        if not line:
            return b""
        if line.strip():
            break
    if not line.startswith(b"$"):
        raise FormatError(f"expected a section such as $Nodes, found {line[:40]!r}")
    return line[1:].strip()


def _line(f: IO[bytes], where: str) -> list[bytes]:
    """The words of the next non-blank line."""
    while True:
        line = f.readline()
        if not line:
            raise FormatError(f"the file ends inside {where}")
        words = line.split()
        if words:
            return words


def _ints(words: list[bytes], count: int, where: str) -> list[int]:
    try:
        values = [int(w) for w in words[:count]]  # a header line: a few numbers
    except ValueError:
        raise FormatError(f"{where}: expected {count} integers, found {b' '.join(words)[:60]!r}") from None
    if len(values) < count:
        raise FormatError(f"{where}: expected {count} integers, found {b' '.join(words)[:60]!r}")
    return values


def _numbers(f: IO[bytes], dtype: Any, count: int, where: str) -> NDArray[Any]:
    """``count`` whitespace-separated numbers, parsed by numpy (correctly rounded)."""
    if count == 0:
        return np.empty(0, dtype=dtype)
    data = np.fromfile(f, dtype=dtype, count=count, sep=" ")
    if len(data) != count:
        raise FormatError(f"{where}: expected {count} numbers, the file holds {len(data)}")
    return data


def _skip(f: IO[bytes], name: bytes) -> None:
    end = b"$End" + name
    while True:
        line = f.readline()
        if not line:
            raise FormatError(
                f"section ${name.decode(errors='replace')} has no {end.decode(errors='replace')}"
            )
        if line.strip() == end:
            return


def _physical_names(f: IO[bytes]) -> dict[tuple[int, int], str]:
    (count,) = _ints(_line(f, "$PhysicalNames"), 1, "$PhysicalNames")
    names = {}
    for _ in range(count):  # a loop over group names
        line = f.readline()
        match = _NAME.match(line)
        if not match:
            raise FormatError(f"$PhysicalNames: cannot read the line {line[:60]!r}")
        names[(int(match[1]), int(match[2]))] = match[3].decode("utf-8", "replace")
    _skip(f, b"PhysicalNames")
    return names


def _entities(f: IO[bytes]) -> dict[tuple[int, int], list[int]]:
    """The physical tags of every entity ``(dim, tag)``."""
    counts = _ints(_line(f, "$Entities"), 4, "$Entities")
    physical = {}
    for dim, count in enumerate(counts):
        for _ in range(count):  # a loop over CAD entities
            words = _line(f, "$Entities")
            at = 4 if dim == 0 else 7  # tag, then a bounding point or box
            try:
                tag, n = int(words[0]), int(words[at])
                physical[(dim, tag)] = [int(w) for w in words[at + 1 : at + 1 + n]]
            except (ValueError, IndexError):
                raise FormatError(f"$Entities: cannot read the line {b' '.join(words)[:60]!r}") from None
    _skip(f, b"Entities")
    return physical


def _nodes(f: IO[bytes]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    blocks, total, _, _ = _ints(_line(f, "$Nodes"), 4, "$Nodes")
    tags, xyz = [], []
    for _ in range(blocks):  # a loop over entity blocks
        dim, _, parametric, n = _ints(_line(f, "$Nodes"), 4, "$Nodes block")
        tags.append(_numbers(f, np.int64, n, "$Nodes"))
        cols = 3 + (dim if parametric else 0)
        xyz.append(_numbers(f, np.float64, n * cols, "$Nodes").reshape(n, cols)[:, :3])
    _skip(f, b"Nodes")
    t = np.concatenate(tags) if tags else np.empty(0, dtype=np.int64)
    if len(t) != total:
        raise FormatError(f"$Nodes announces {total} nodes but holds {len(t)}")
    return t, np.concatenate(xyz) if xyz else np.empty((0, 3))


def _elements(f: IO[bytes]) -> list[tuple[int, int, str, NDArray[np.int64]]]:
    """Each block as ``(dim, entity, type, rows)``, rows ``[tag, node tags ...]``."""
    blocks, _, _, _ = _ints(_line(f, "$Elements"), 4, "$Elements")
    out = []
    for _ in range(blocks):  # a loop over entity blocks
        dim, entity, kind, n = _ints(_line(f, "$Elements"), 4, "$Elements block")
        if kind not in GMSH_TYPES:
            raise FormatError(f"$Elements: Gmsh element type {kind} (dimension {dim}) is not a quad mesh's")
        name, nodes = GMSH_TYPES[kind]
        out.append(
            (dim, entity, name, _numbers(f, np.int64, n * (1 + nodes), "$Elements").reshape(n, 1 + nodes))
        )
    _skip(f, b"Elements")
    return out


def _is_ascii_41(path: str | os.PathLike[str]) -> bool:
    with open(path, "rb") as f:
        first = f.readline().strip()
        words = f.readline().split()
    return first == b"$MeshFormat" and len(words) >= 2 and words[0] == b"4.1" and words[1] == b"0"


def read_msh(path: str | os.PathLike[str]) -> QuadMesh:
    """Read a ``.msh`` file (see the module docstring).

    Raises
    ------
    FormatError
        A file that is not a quad mesh (triangles, no elements) or that cannot be
        parsed; the message names the section and the numbers.
    """
    try:
        return _read(path)
    except FormatError as exc:
        raise FormatError(f"cannot read {os.fspath(path)!r} as gmsh: {exc}") from None


def _read(path: str | os.PathLike[str]) -> QuadMesh:
    if not _is_ascii_41(path):
        from cadquad._base.optional import require
        from cadquad.formats.meshio_formats import from_meshio

        meshio = require("meshio", "reading gmsh")
        return from_meshio(meshio.read(path, file_format="gmsh"))
    names: dict[tuple[int, int], str] = {}
    physical: dict[tuple[int, int], list[int]] = {}
    nodes = elements = None
    with open(path, "rb") as f:
        _header(f)
        _skip(f, b"MeshFormat")
        while name := _header(f):
            if name == b"PhysicalNames":
                names = _physical_names(f)
            elif name == b"Entities":
                physical = _entities(f)
            elif name == b"Nodes":
                nodes = _nodes(f)
            elif name == b"Elements":
                elements = _elements(f)
            else:
                _skip(f, name)  # Gmsh: "any section with an unrecognized header is simply ignored"
    if nodes is None or elements is None:
        raise FormatError(f"the file has no ${'Nodes' if nodes is None else 'Elements'} section")
    return _assemble(*nodes, elements, names, physical)


def _assemble(tags, xyz, elements, names, physical) -> QuadMesh:
    from cadquad.quadmesh import QuadMesh

    order = np.argsort(tags, kind="stable")
    sorted_tags = tags[order]
    if len(tags) > 1 and np.any(sorted_tags[1:] == sorted_tags[:-1]):
        twice = int(sorted_tags[1:][sorted_tags[1:] == sorted_tags[:-1]][0])
        raise FormatError(f"$Nodes lists node tag {twice} more than once")
    points = xyz[order]

    def index(node_tags: NDArray[np.int64]) -> NDArray[np.int64]:
        i = np.minimum(np.searchsorted(sorted_tags, node_tags), max(len(sorted_tags) - 1, 0))
        missing = sorted_tags[i] != node_tags if len(sorted_tags) else np.ones(node_tags.shape, dtype=bool)
        if np.any(missing):
            raise FormatError(
                f"$Elements refers to node {int(node_tags[missing][0])}, which $Nodes does not hold"
            )
        return i

    faces = [b for b in elements if b[2] in _FACES or b[2] == "triangle"]
    counts = {}
    for _, _, kind, rows in faces:  # a loop over blocks
        counts[kind] = counts.get(kind, 0) + len(rows)
    if not counts:
        kinds = ", ".join(sorted({b[2] for b in elements})) or "none"
        raise FormatError(f"the file holds no quads (element types: {kinds})")
    if len(counts) > 1 or "triangle" in counts:
        listed = ", ".join(f"{n} {k}" for k, n in counts.items())
        raise FormatError(
            f"the file holds {listed}: a cadquad mesh has elements of one type, quads or second order"
        )
    (kind,) = counts
    rows = np.concatenate([b[3] for b in faces])
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    conn = index(rows[:, 1:])
    if kind == "triangle6":
        raise FormatError(
            "a six-node triangle mesh cannot be read back as quads (its centroids are not stored)"
        )

    def group_name(dim: int, tag: int) -> str:
        return names.get((dim, tag), f"physical_{tag}")

    edge_rows: dict[str, list[NDArray[np.int64]]] = {}
    cell_tags: dict[str, list[NDArray[np.int64]]] = {}
    for dim, entity, block_kind, block in elements:  # a loop over blocks
        for tag in physical.get((dim, entity), []):
            if block_kind in ("line", "line3"):
                edge_rows.setdefault(group_name(1, tag), []).append(block[:, :3])
            elif block_kind == kind:
                cell_tags.setdefault(group_name(2, tag), []).append(block[:, 0])
    edge_sets = {}
    for name, parts in edge_rows.items():  # a loop over set names
        e = np.concatenate(parts)
        edge_sets[name] = index(e[np.argsort(e[:, 0], kind="stable"), 1:3])
    cell_sets = {}
    for name, parts in cell_tags.items():
        members = np.searchsorted(rows[:, 0], np.sort(np.concatenate(parts)))
        if name == "domain" and len(members) == len(rows):
            continue  # cadquad's own tag for the whole mesh: no set of the mesh written
        cell_sets[name] = members
    used = np.zeros(len(points), dtype=bool)
    used[conn.ravel()] = True
    if not used.all():  # a foreign file may hold nodes no element uses
        new = np.cumsum(used) - 1
        points, conn = points[used], new[conn]
        edge_sets = {k: new[v] for k, v in edge_sets.items()}
    if len(points) and np.all(points[:, 2] == 0):
        points = points[:, :2]
    kw: dict[str, Any] = {} if kind == "quad" else {"element_type": kind, "elements": conn}
    return QuadMesh(points=points, quads=conn[:, :4], edge_sets=edge_sets, cell_sets=cell_sets, **kw)
