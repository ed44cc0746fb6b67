"""Wavefront OBJ, keeping quads: ``v x y z`` lines (2-D points get ``z = 0``),
then ``f a b c d`` lines with 1-based indices.

Writing is vectorized (:mod:`cadquad.formats._ascii`): every coordinate is the
shortest decimal that reads back as exactly the same float64, so a round trip
through any correctly rounding reader (meshio, trimesh, :func:`cadquad.read`)
is bit for bit.

Reading takes ``v`` and ``f`` lines (``a/b/c`` index triples and negative,
relative indices allowed), skips the statements that carry no geometry
(``vt``, ``vn``, ``g``, ``o``, ``s``, ``usemtl``, ...), and refuses, naming the
line, what it cannot hold: faces that are not quads, polylines and points,
free-form curves and surfaces, unknown statements, numbers that are not
numbers, indices that point at no vertex, and files that are not text.
"""

from __future__ import annotations

import os
import re
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import FormatError
from cadquad.formats import Format, register

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh


def write_obj(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    from cadquad.formats._ascii import write_table

    p = np.asarray(mesh.points, dtype=np.float64)
    q = np.asarray(mesh.quads, dtype=np.int64) + 1
    with open(path, "wb") as f:
        f.write(f"# cadquad: {len(p)} vertices, {len(q)} quads\n".encode())
        if p.shape[1] == 2:
            write_table(f, b"v ", [p[:, 0], p[:, 1]], suffix=b" 0.0")
        else:
            write_table(f, b"v ", [p[:, 0], p[:, 1], p[:, 2]])
        write_table(f, b"f ", [q[:, 0], q[:, 1], q[:, 2], q[:, 3]])


#: Statements that carry nothing a quad mesh holds: skipped.
_SKIPPED = "vt vn vp g o s mg usemtl mtllib bevel c_interp d_interp lod shadow_obj trace_obj ctech stech maplib usemap"
#: Statements with geometry cadquad cannot hold: refused.
_REFUSED = {
    "l": "polylines",
    "p": "points",
    **{
        k: "free-form geometry"
        for k in "cstype deg bmat step curv curv2 surf parm trim hole scrv sp end con".split()
    },
    "call": "an included file",
    "csh": "a shell command",
}
_KNOWN = {"v", "f", *_SKIPPED.split()}
_WORD = re.compile(rb"[ \t]*([^ \t\r\n]*)")
_VERTEX = re.compile(rb"^[ \t]*v(?=[ \t\r\n]|$)([^\r\n]*)", flags=re.M)
_FACE = re.compile(rb"^[ \t]*f(?=[ \t\r\n]|$)([^\r\n]*)", flags=re.M)
# Bytes a text file holds: tab, newline, carriage return, printable ASCII, and any
# byte from 128 up (comments and names may be in any 8-bit encoding).
_TEXT = bytes([9, 10, 13, *range(32, 127), *range(128, 256)])
# A sign that is not the first character of an index token followed by a digit.
_MISPLACED_SIGN = re.compile(rb"[-+](?![0-9])|[0-9][-+]")


def _tokens_per_line(text: bytes) -> NDArray[np.int64]:
    """How many whitespace-separated tokens each newline-separated line holds, with numpy."""
    b = np.frombuffer(text + b"\n", dtype=np.uint8)
    blank = b <= 32  # space, tab, CR, LF: the only bytes below 32 a text file has
    start = ~blank & np.concatenate([[True], blank[:-1]])  # a token starts after a blank
    ends = np.flatnonzero(b == 10)
    counts = np.searchsorted(np.flatnonzero(start), ends)  # tokens before each line end
    return np.diff(np.concatenate([[0], counts]))


class _Lines:
    """Line numbers of the matches of a pattern, found only when an error needs one."""

    def __init__(self, data: bytes, path: str | os.PathLike[str]) -> None:
        self.data, self.path = data, path

    def at(self, pos: int) -> int:
        return self.data.count(b"\n", 0, pos) + 1

    def of(self, pattern: re.Pattern[bytes], i: int) -> int:
        """The line number of the ``i``-th match of ``pattern``."""
        for j, mo in enumerate(pattern.finditer(self.data)):  # error path only
            if j == i:
                return self.at(mo.start())
        raise AssertionError(i)

    def error(self, line: int, message: str) -> FormatError:
        return FormatError(f"{self.path}, line {line}: {message}")


def _check_statements(data: bytes, lines: _Lines) -> None:
    """Refuse the first line whose statement is unknown or holds what cadquad cannot.

    The lines of ``v``, ``f``, ``vt``, ``vn``, comments and blank lines, nearly all of
    a file, are recognised from their first bytes with numpy; only the others
    (``g``, ``usemtl``, ...; usually a handful) are looked at one by one.
    """
    raw = np.frombuffer(data + b"\n\n\n", dtype=np.uint8)
    starts = np.concatenate([[0], np.flatnonzero(raw[: len(data)] == 10) + 1])
    starts = starts[starts < len(data)]
    c0, c1, c2 = raw[starts], raw[starts + 1], raw[starts + 2]
    ends = (c1 == 32) | (c1 == 9) | (c1 == 10) | (c1 == 13)
    ends2 = (c2 == 32) | (c2 == 9) | (c2 == 10) | (c2 == 13)
    plain = (
        (c0 == 10)
        | (c0 == 13)
        | (c0 == ord("#"))
        | (((c0 == ord("v")) | (c0 == ord("f"))) & ends)
        | ((c0 == ord("v")) & ((c1 == ord("t")) | (c1 == ord("n"))) & ends2)
    )
    for i in np.flatnonzero(~plain).tolist():  # the few other lines
        start = int(starts[i])
        stop = data.find(b"\n", start)
        word = _WORD.match(data, start, len(data) if stop < 0 else stop)[1].decode("latin-1")
        if word in _KNOWN or word == "" or word.startswith("#"):
            continue
        if word in _REFUSED:
            raise lines.error(
                i + 1, f"'{word}' statements ({_REFUSED[word]}) cannot be read; cadquad reads quad faces"
            )
        raise lines.error(i + 1, f"unknown OBJ statement {word[:40]!r}")


def _first_bad_token(rows: list[bytes], parse) -> tuple[int, bytes]:
    """The first row holding a token ``parse`` refuses, and the token (error path only)."""
    for i, row in enumerate(rows):
        for tok in row.split():
            try:
                parse(tok)
            except (ValueError, OverflowError):
                return i, tok
    raise AssertionError("no bad token")


def read_obj(path: str | os.PathLike[str]) -> QuadMesh:
    """Read a quad mesh from an OBJ file (see the module docstring).

    Raises
    ------
    FormatError
        Naming the file and line, for anything the file holds that a quad mesh
        cannot, or that is not OBJ.
    """
    from cadquad.quadmesh import QuadMesh

    with open(path, "rb") as f:
        data = f.read()
    data = data.removeprefix(b"\xef\xbb\xbf")  # a UTF-8 byte order mark
    lines = _Lines(data, path)
    if data.translate(None, _TEXT):  # bytes that are not text are left over (C speed)
        raw = np.frombuffer(data, dtype=np.uint8)
        i = int(np.flatnonzero(~np.isin(raw, np.frombuffer(_TEXT, dtype=np.uint8)))[0])
        line = lines.at(i)
        column = i - (data.rfind(b"\n", 0, i) + 1) + 1
        raise lines.error(line, f"byte 0x{raw[i]:02x} at column {column} is not text: not an OBJ file")
    _check_statements(data, lines)

    verts = _VERTEX.findall(data)
    if not verts:
        raise FormatError(f"{path}: no vertices ('v x y z' lines): not an OBJ mesh")
    per_vertex = _tokens_per_line(b"\n".join(verts))
    few = np.flatnonzero(per_vertex < 3)
    if few.size:
        i = int(few[0])
        raise lines.error(
            lines.of(_VERTEX, i), f"vertex {i + 1} has {int(per_vertex[i])} coordinate(s); it needs 3 (x y z)"
        )
    try:
        values = np.array(b" ".join(verts).split(), dtype=np.float64)
    except ValueError:
        i, tok = _first_bad_token(verts, lambda t: np.array([t], dtype=np.float64))
        raise lines.error(
            lines.of(_VERTEX, i),
            f"malformed OBJ: vertex coordinate {tok.decode('latin-1')[:40]!r} is not a number",
        ) from None
    first = np.cumsum(per_vertex) - per_vertex
    v = values[first[:, None] + np.arange(3)]  # x y z of each vertex (a w or colours may follow)
    nonfinite = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if nonfinite.size:
        i = int(nonfinite[0])
        raise lines.error(lines.of(_VERTEX, i), f"vertex {i + 1} is not finite: {v[i].tolist()}")

    faces = _FACE.findall(data)
    if not faces:
        raise FormatError(f"{path}: {len(v)} vertices but no faces ('f' lines)")
    tokens = re.sub(rb"/[^ \t\n]*", b"", b"\n".join(faces))  # keep the vertex index of a/b/c
    per_face = _tokens_per_line(tokens)
    bad = np.flatnonzero(per_face != 4)
    if bad.size:
        i = int(bad[0])
        raise lines.error(
            lines.of(_FACE, i), f"face {i} has {int(per_face[i])} vertices; cadquad reads quads only"
        )
    q = None
    signs = b"-" in tokens or b"+" in tokens
    if not tokens.translate(None, b"0123456789+- \t\n\r") and not (signs and _MISPLACED_SIGN.search(tokens)):
        # Only well-formed integers: numpy's C parser takes them without a Python call each
        # (it saturates past int64, which the strict parse below reports).
        q = np.fromstring(tokens, dtype=np.int64, sep=" ")
    if q is None or q.size != 4 * len(faces) or (q.size and np.abs(q).max() >= 10**18):
        try:  # the strict parse, one token at a time
            q = np.array(tokens.split(), dtype=np.int64)
        except (ValueError, OverflowError):
            i, tok = _first_bad_token(tokens.split(b"\n"), lambda t: np.array([t], dtype=np.int64))
            raise lines.error(
                lines.of(_FACE, i),
                f"malformed OBJ: face index {tok.decode('latin-1')[:40]!r} is not an integer index",
            ) from None
    q = q.reshape(-1, 4)
    # Negative indices count back from the vertices defined so far (the OBJ spec).
    if (q < 0).any():
        order = np.array(re.findall(rb"^[ \t]*([vf])(?=[ \t\r\n]|$)", data, flags=re.M))
        before = np.cumsum(order == b"v")[order == b"f"]
        base = before[:, None]
    else:
        base = len(v)
    index = np.where(q < 0, q + base, q - 1)
    wrong = (q == 0) | (index < 0) | (index >= len(v))
    if wrong.any():
        i, j = (int(k[0]) for k in np.nonzero(wrong))
        k = int(q[i, j])
        if k == 0:
            why = "OBJ indices start at 1"
        elif k > 0:
            why = f"there are {len(v)} vertices"
        else:
            why = f"only {int(np.broadcast_to(base, q.shape)[i, j])} vertices come before it"
        raise lines.error(lines.of(_FACE, i), f"face {i} points at vertex {k}, but {why}")
    pts = v[:, :2] if np.all(v[:, 2] == 0) else v
    return QuadMesh(points=pts, quads=index)


register(Format("obj", (".obj",), write_obj, read_obj, "Wavefront OBJ with quad faces"))
