"""Reading Abaqus / CalculiX input decks (see :mod:`cadquad.formats.abaqus`)."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import FormatError
from cadquad.formats.abaqus.names import (
    _CELL_TYPE,
    _SIGNATURE,
    ALL_NODES_SET,
    PLANE_ELEMENTS,
    SET_PREFIXES,
)
from cadquad.quadmesh import ELEMENT_NODES

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["read_inp"]


def read_inp(path: str | os.PathLike[str]) -> QuadMesh:
    """Read an ``.inp`` deck into a :class:`~cadquad.QuadMesh`.

    A deck cadquad wrote (it starts with ``** cadquad:``) is read natively and
    comes back as written: the points (2-D for plane elements, 3-D for shells), the
    elements in the file's node order (mirrored elements stay mirrored, see
    :func:`write_inp`), the point, cell and edge sets under their own names (the
    ``N_`` / ``E_`` / ``S_`` prefixes taken off; ``NALL`` and ``EALL`` left out), each
    edge set as its surface's element faces (corner node pairs, in the file's order
    and the element's direction; for six-node triangles each face's two halves, the
    edges of the quads). Sets written into the deck by hand without a
    prefix keep their names. Other decks go through meshio's Abaqus reader.

    Raises
    ------
    FormatError
        Naming the file, for anything that cannot be read (meshio's reader exits
        the process on element types it does not know; that is caught here).
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            start = f.read(len(_SIGNATURE))
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    if start != _SIGNATURE.encode("ascii"):
        return _read_through_meshio(path)
    try:
        return _read_own_deck(path)
    except FormatError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc}") from None
    except (ValueError, IndexError, KeyError, UnicodeDecodeError) as exc:
        raise FormatError(f"cannot read {str(path)!r} as the cadquad deck it says it is: {exc}") from None


def _read_through_meshio(path: Path) -> QuadMesh:
    from cadquad._base.optional import require
    from cadquad.errors import CadquadError
    from cadquad.formats.meshio_formats import from_meshio

    meshio = require("meshio", "reading Abaqus input")
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            mm = meshio.read(path, file_format="abaqus")
        return from_meshio(mm)
    except (Exception, SystemExit) as exc:  # meshio's reader calls sys.exit on element types it lacks
        if isinstance(exc, CadquadError):
            detail = str(exc)
        else:
            detail = " ".join(said.getvalue().split()) or str(exc) or type(exc).__name__
        raise FormatError(f"cannot read {str(path)!r} as an Abaqus deck (through meshio): {detail}") from None


def _keyword(line: str) -> tuple[str, dict[str, str]]:
    """``*NSET, NSET=N_a, GENERATE`` as ``("NSET", {"NSET": "N_a", "GENERATE": ""})``."""
    head, *rest = (s.strip() for s in line.split(","))
    params = {}
    for item in rest:
        k, _, v = item.partition("=")
        params[k.strip().upper()] = v.strip()
    return head.lstrip("*").strip().upper(), params


def _numbers(text: str, dtype: type) -> NDArray:
    """Every comma- or blank-separated number in ``text`` (one array, in order)."""
    return np.array(text.replace(",", " ").split(), dtype=dtype)


def _unprefixed(name: str, prefix: str) -> str:
    return name[len(prefix) :] if name.startswith(prefix) else name


def _read_own_deck(path: Path) -> QuadMesh:
    """The native reader for the decks :func:`write_inp` writes (a loop over keywords)."""
    from cadquad.quadmesh import QuadMesh

    text = path.read_text(encoding="ascii")
    quad_rows = re.findall(r"^\*\*Q (.*)$", text, flags=re.M)
    body = re.sub(r"^\*\*.*(?:\n|\Z)", "", text, flags=re.M)  # comment lines out
    keys = list(re.finditer(r"^\*(.*)$", body, flags=re.M))
    nodes = conn = None
    name = ""
    point_sets: dict[str, NDArray[np.int64]] = {}
    cell_sets: dict[str, NDArray[np.int64]] = {}
    surfaces: dict[str, str] = {}
    for at, key in enumerate(keys):  # a loop over keyword lines (sets), not data lines
        end = keys[at + 1].start() if at + 1 < len(keys) else len(body)
        data = body[key.end() : end]
        word, params = _keyword(key[1])
        if word == "NODE":
            nodes = _numbers(data, np.float64).reshape(-1, 4)
        elif word == "ELEMENT":
            name = params.get("TYPE", "").upper()
            if name not in _CELL_TYPE:
                raise FormatError(f"element type {name or '(none)'} is not one cadquad writes")
            width = ELEMENT_NODES[_CELL_TYPE[name]] + 1
            conn = _numbers(data, np.int64).reshape(-1, width)
        elif word in ("NSET", "ELSET"):
            set_name = params.get(word, "")
            if set_name == ALL_NODES_SET:
                continue
            ids = _numbers(data, np.int64)
            if "GENERATE" in params:
                a, b, *step = ids.tolist()
                ids = np.arange(a, b + 1, step[0] if step else 1, dtype=np.int64)
            if word == "NSET":
                point_sets[_unprefixed(set_name, SET_PREFIXES["point"])] = ids - 1
            else:
                cell_sets[_unprefixed(set_name, SET_PREFIXES["cell"])] = ids - 1
        elif word == "SURFACE" and params.get("TYPE", "ELEMENT").upper() == "ELEMENT":
            surfaces[_unprefixed(params.get("NAME", ""), SET_PREFIXES["edge"])] = data
    if nodes is None or conn is None:
        raise FormatError("the deck has no *NODE or no *ELEMENT block")
    n, m = len(nodes), len(conn)
    if not np.array_equal(nodes[:, 0], np.arange(1, n + 1)):
        raise FormatError(f"the node ids are not 1..{n} in order")
    if not np.array_equal(conn[:, 0], np.arange(1, m + 1)):
        raise FormatError(f"the element ids are not 1..{m} in order")
    cells = conn[:, 1:] - 1
    for kind, sets, size in (("node", point_sets, n), ("element", cell_sets, m), ("node", {"": cells}, n)):
        for key, ids in sets.items():
            if ids.size and (ids.min() < 0 or ids.max() >= size):
                where = f"set {key!r}" if key else "the elements"
                raise FormatError(
                    f"{where} name {kind}s {int(ids.min()) + 1}..{int(ids.max()) + 1} of {size}"
                )
    cell_type = _CELL_TYPE[name]
    shell = name not in PLANE_ELEMENTS[cell_type]
    edge_sets = {key: _surface_edges(data, key, cells, cell_type, shell) for key, data in surfaces.items()}
    points = nodes[:, 1:]
    if not shell and np.all(points[:, 2] == 0):
        points = points[:, :2]
    kw: dict = {}
    if cell_type == "quad":
        quads = cells
    elif cell_type == "triangle6":
        if not quad_rows:
            raise FormatError("a six-node triangle deck without the '**Q' lines that hold its quads")
        quads = _numbers("\n".join(quad_rows), np.int64).reshape(-1, 4) - 1
        kw = {"element_type": cell_type, "elements": cells, "triangles6": _paper_triangles(cells, quads)}
    else:
        quads = cells[:, :4]
        kw = {"element_type": cell_type, "elements": cells}
    return QuadMesh(
        points=points, quads=quads, point_sets=point_sets, edge_sets=edge_sets, cell_sets=cell_sets, **kw
    )


def _surface_edges(
    data: str, key: str, cells: NDArray[np.int64], cell_type: str, shell: bool
) -> NDArray[np.int64]:
    """The edges of a surface's ``element, face`` lines: each face's corner pair (its two
    halves for six-node triangles)."""
    letter = "E" if "E" in data else "S"
    rows = _numbers(data.replace(letter, " "), np.int64).reshape(-1, 2)
    first = 3 if shell and letter == "S" else 1  # see _face_labels
    k = 3 if cell_type == "triangle6" else 4
    elem, face = rows[:, 0] - 1, rows[:, 1] - first
    bad = np.flatnonzero((elem < 0) | (elem >= len(cells)) | (face < 0) | (face >= k))
    if bad.size:
        i = int(bad[0])
        raise FormatError(f"surface {key!r}: no face {letter}{rows[i, 1]} on element {rows[i, 0]}")
    a, b = cells[elem, face], cells[elem, (face + 1) % k]
    if cell_type != "triangle6":
        edges = np.column_stack([a, b])
    else:
        # A six-node triangle mesh's edges are its quads' (three per triangle): each face's
        # two halves, through its mid-edge node.
        mid = cells[elem, k + face]
        edges = np.stack([np.column_stack([a, mid]), np.column_stack([mid, b])], axis=1).reshape(-1, 2)
    # An edge between two faces of a part is on the surface twice (once from each face's
    # element): the set holds it once, where it first appears.
    n = np.int64(max(int(cells.max(initial=0)) + 1, 1))
    key = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    _, first = np.unique(key, return_index=True)
    return edges[np.sort(first)]


def _paper_triangles(cells: NDArray[np.int64], quads: NDArray[np.int64]) -> NDArray[np.int64] | None:
    """The paper's seven-column triangles, when the quads are each triangle's three
    (its centroid first in each, eq. (7)); else ``None``."""
    from cadquad.schemes.paper.refine import QUAD_OF_T6

    if len(quads) != 3 * len(cells):
        return None
    t7 = np.column_stack([cells, quads[0::3, 0]])
    return t7 if np.array_equal(t7[:, QUAD_OF_T6.ravel()].reshape(-1, 4), quads) else None
