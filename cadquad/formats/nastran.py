"""Nastran bulk data (``.bdf``, ``.nas``): ``GRID*`` nodes and CQUAD4 / CQUAD8 / CTRIA6 elements.

Written natively and vectorized (one character canvas per block, no Python loop
over nodes or elements). The file is ``BEGIN BULK``, the nodes, the elements,
``ENDDATA``: the mesh only, no properties or materials, for an analysis deck to
``INCLUDE`` (every element has property id 1, so one ``PSHELL 1`` serves them
all). Ids are 1-based in point and element order, at most 99,999,999 (the 8
digits of a small field).

Nodes are large-field ``GRID*`` cards: the coordinates sit in 16-character
fields (``x``, ``y`` on the first line, ``z`` on the ``*`` continuation; 2-D
points get ``z = 0.0``). Elements are small-field cards (8 characters), CQUAD8
with a ``+`` continuation for its last two nodes. Node order is Nastran's and
meshio's alike: corners, then the mid-edge nodes of edges 1-2, 2-3, 3-4 (3-1).

What a coordinate becomes
-------------------------
A 16-character field cannot hold the 17 significant digits some float64 values
need, so each coordinate is written as the shortest decimal that reads back as
the same float64 (Python's ``repr`` digits; for subnormals an exact decimal of up
to 15 digits) wherever that fits the field, and otherwise correctly rounded (from
the float's exact binary value) to as many significant digits as fit. Two layouts
compete, and the one holding more digits wins: plain ``-1234.5678901234`` (15
digits for ``1 <= x < 1e15``, 14 when negative, one fewer per leading zero below
1: 12 at ``-0.00123``) or Nastran's exponent form without ``E``
(``-1.23456789012-5``: 13 digits with a one-digit exponent, 12 with two, 11 with
three; one fewer when negative). So a coordinate keeps at least 11 significant
digits for ``1e-99 <= |x| < 1e100`` and at least 10 beyond, and every value of
at most 10 significant digits (``0.1``, ``-2.5``, ``1000.0``, most typed or
rounded coordinates) reads back exactly. meshio's reader (and so
:func:`cadquad.read`) takes both layouts; so does pyNastran.

What does not travel: edge, point and cell sets (bulk data names none), and
nine-node quads (Nastran's CQUAD is MSC's alone, and meshio reads no CQUAD).
A six-node triangle mesh is written as CTRIA6 but cannot be read back as quads.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cadquad.errors import FormatError
from cadquad.formats import Format, register
from cadquad.formats._ascii import _carry, _python_digits, _round, _shortest

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["write_nastran", "nastran_reals", "MAX_ID", "CARDS"]

#: The largest id an 8-character field holds (Nastran's own limit too).
MAX_ID = 99_999_999

#: The element card for each cell type.
CARDS = {"quad": "CQUAD4", "quad8": "CQUAD8", "triangle6": "CTRIA6"}

_POW10 = 10 ** np.arange(19, dtype=np.int64)
_WIDTH = 16


def _digit_count(v: NDArray[np.int64]) -> NDArray[np.int64]:
    """How many decimal digits each non-negative ``v`` has (1 for 0)."""
    return np.maximum(np.searchsorted(_POW10, v, side="right"), 1)


def _significant(d17: NDArray[np.int64]) -> NDArray[np.int64]:
    """How many significant digits ``d17`` (17 digits, trailing zeros included) has."""
    k = np.full(len(d17), 17, dtype=np.int64)
    for j in range(1, 17):  # a loop over digit positions (scalar divisors): trailing zeros
        k = np.where((k == 18 - j) & (d17 % _POW10[j] == 0), 17 - j, k)
    return k


def _capacities(e10: NDArray[np.int64], neg: NDArray[np.bool_]) -> tuple[NDArray[np.int64], ...]:
    """Significant digits that fit 16 characters, plain and in exponent form."""
    plain = np.where(e10 >= 0, np.where(e10 + 2 + neg <= _WIDTH, 15 - neg, 0), 15 - neg + e10)
    expo = 14 - neg - _digit_count(np.abs(e10))
    return plain, expo


def nastran_reals(values: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Each float as a right-justified 16-character Nastran real, shape ``(n, 16)``.

    See the module docstring for the layouts and the precision.

    Raises
    ------
    FormatError
        For a NaN or infinite value (the message gives the first and its row).

    Examples
    --------
    >>> rows = nastran_reals(np.array([0.1, -1234.567890123456789, 1e-300, -2.0**-60, 0.0]))
    >>> [r.tobytes().decode().strip() for r in rows]
    ['0.1', '-1234.5678901235', '1.-300', '-8.6736173799-19', '0.0']
    """
    x = np.ascontiguousarray(values, dtype=np.float64).ravel()
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise FormatError(
            f"cannot write {bad.size} non-finite coordinate(s); first: {float(x[bad[0]])!r} at value {int(bad[0])}"
        )
    n = len(x)
    a = np.abs(x)
    neg = np.signbit(x).astype(np.int64)
    zero = a == 0
    d17, e10, (n17, frac, exact) = _shortest(np.where(zero, 1.0, a))
    d17 = np.where(zero, 0, d17)
    e10 = np.where(zero, 0, e10)
    k = _significant(d17)
    plain_cap, expo_cap = _capacities(e10, neg)
    cut = np.flatnonzero(k > np.maximum(plain_cap, expo_cap))
    if cut.size:  # correctly rounded to the digits that fit (never 17: at most 15 fit)
        p = np.maximum(plain_cap[cut], expo_cap[cut])
        q, near = _round(n17[cut], frac[cut], exact[cut], p)
        dc, ec = _carry(q * _POW10[17 - p], e10[cut])
        hard = np.flatnonzero(near)
        if hard.size:  # too close to a tie for the float bounds: Python's exact rounding
            dc[hard], ec[hard] = _python_digits(a[cut[hard]], p[hard])
        d17[cut], e10[cut] = dc, ec
        k[cut] = _significant(dc)
        plain_cap[cut], expo_cap[cut] = _capacities(ec, neg[cut])
    plain = k <= plain_cap  # readable where it holds the digits, else the exponent form
    return _layout(d17, k, e10, neg, plain, n)


def _layout(d17, k, e10, neg, plain, n) -> NDArray[np.uint8]:
    """Lay the digits out as text, right-justified in 16 columns."""
    # The 17 digits of d17, most significant first (divisions by scalars: numpy's fast path).
    digits17 = np.empty((n, 17), dtype=np.uint8)
    for i in range(17):  # a loop over digit positions
        digits17[:, i] = (d17 // _POW10[16 - i]) % 10
    small = np.int16  # every index below lies in -400 .. 400: small arrays, fast passes
    j = np.arange(_WIDTH + 1, dtype=small)[None, :] - neg.astype(small)[:, None]  # column after the sign
    top = np.where(plain, np.maximum(e10, 0), 0).astype(small)[:, None]
    kk = k.astype(small)[:, None]
    # Plain: places top .. bottom with the point after place 0; at least one digit after
    # the point where it fits ("1000.0"), else none ("100000000000000.").
    bottom = np.minimum(e10 - k + 1, -1)
    bottom = np.where(plain & (neg + np.maximum(e10, 0) + 2 - bottom > _WIDTH), 0, bottom)
    pl = plain[:, None]
    place = np.where(j <= top, top - j, top - j + 1)
    point_at = np.where(pl, top + 1, 1)
    # The index of the digit shown; exponent form: digit 0, the point, digits 1, 2, ...
    t = np.where(pl, e10.astype(small)[:, None] - place, np.maximum(j - 1, 0))
    is_digit = (j >= 0) & (j != point_at) & np.where(pl, place >= bottom.astype(small)[:, None], j <= kk)
    shown = (t >= 0) & (t < kk)
    digit = np.take_along_axis(digits17, np.clip(t, 0, 16).astype(np.intp), axis=1)
    body = np.where(is_digit, np.where(shown, digit + ord("0"), ord("0")), 0).astype(np.uint8)
    body = np.where(j == point_at, np.uint8(ord(".")), body)
    body[:, 0] = np.where(neg == 1, ord("-"), body[:, 0])
    out = np.zeros((n, 2 * _WIDTH), dtype=np.uint8)
    out[:, : _WIDTH + 1] = body
    length = np.where(plain, neg + np.maximum(e10, 0) + 2 - np.minimum(bottom, 0), neg + k + 1)
    ex = np.flatnonzero(~plain)
    if ex.size:  # the exponent: its sign, then its digits, no "E"
        ev = e10[ex]
        nd = _digit_count(np.abs(ev))
        at = length[ex]
        out[ex, at] = np.where(ev < 0, ord("-"), ord("+"))
        for i in range(3):  # a loop over exponent digits
            has = i < nd
            rows = ex[has]
            out[rows, at[has] + 1 + i] = ord("0") + (np.abs(ev[has]) // _POW10[nd[has] - 1 - i]) % 10
        length[ex] = at + 1 + nd
    if np.any(length > _WIDTH):  # the capacities above make this impossible: never write a wider field
        raise FormatError(f"internal error: a Nastran real of {int(length.max())} characters")
    # Right-justify: column c of the field shows character c - (16 - length) of the text.
    src = np.arange(_WIDTH)[None, :] - (_WIDTH - length)[:, None]
    field = np.take_along_axis(out, np.clip(src, 0, None), axis=1)
    return np.where(src >= 0, field, ord(" ")).astype(np.uint8)


def _int_fields(v: NDArray[np.int64], width: int) -> NDArray[np.uint8]:
    """Non-negative integers right-justified in ``width`` columns, shape ``(n, width)``."""
    out = np.full((len(v), width), ord(" "), dtype=np.uint8)
    for c in range(width):  # a loop over digit positions (scalar divisors)
        power = _POW10[width - 1 - c]
        out[:, c] = np.where((v >= power) | (c == width - 1), ord("0") + (v // power) % 10, ord(" "))
    return out


def _text(s: str, n: int) -> NDArray[np.uint8]:
    return np.broadcast_to(np.frombuffer(s.encode("ascii"), dtype=np.uint8), (n, len(s)))


def _check_ids(count: int, what: str) -> None:
    if count > MAX_ID:
        raise FormatError(f"a Nastran small field holds ids up to {MAX_ID:,}; this mesh has {count:,} {what}")


def _grid_block(points: NDArray[np.float64]) -> bytes:
    n = len(points)
    xyz = points if points.shape[1] == 3 else np.column_stack([points, np.zeros(n)])
    reals = nastran_reals(xyz).reshape(n, 3, _WIDTH)
    rows = np.concatenate(
        [
            _text("GRID*   ", n),
            _int_fields(np.arange(1, n + 1, dtype=np.int64), _WIDTH),
            _text(" " * _WIDTH, n),  # CP: the basic coordinate system
            reals[:, 0],
            reals[:, 1],
            _text("\n*       ", n),
            reals[:, 2],
            _text("\n", n),
        ],
        axis=1,
    )
    return rows.tobytes()


def _element_block(kind: str, conn: NDArray[np.int64]) -> bytes:
    m = len(conn)
    ids = [_int_fields(np.arange(1, m + 1, dtype=np.int64), 8), _text("       1", m)]
    nodes = [_int_fields(conn[:, i] + 1, 8) for i in range(conn.shape[1])]
    head = [_text(f"{CARDS[kind]:8s}", m), *ids]
    if len(nodes) <= 6:
        parts = [*head, *nodes, _text("\n", m)]
    else:  # six nodes fill the first line; the rest go on a "+" continuation
        parts = [*head, *nodes[:6], _text("+\n+       ", m), *nodes[6:], _text("\n", m)]
    return np.concatenate(parts, axis=1).tobytes()


def write_nastran(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    """Write ``mesh`` as Nastran bulk data (see the module docstring).

    Raises
    ------
    FormatError
        For nine-node quads, non-finite coordinates or more than 99,999,999 nodes or
        elements (before anything is written).
    """
    kind, conn = mesh.cells
    if kind not in CARDS:
        raise FormatError(
            f"format nastran cannot hold {kind} elements (Nastran has no standard nine-node quad); "
            f"it takes: {', '.join(CARDS)}"
        )
    points = np.asarray(mesh.points, dtype=np.float64)
    conn = np.asarray(conn, dtype=np.int64)
    if kind == "triangle6":  # six-node triangles leave the quads' centroids out: drop them
        used = np.zeros(len(points), dtype=bool)
        used[conn.ravel()] = True
        points, conn = points[used], (np.cumsum(used) - 1)[conn]
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise FormatError(
            f"cannot write {bad.size} node(s) with non-finite coordinates; first: node {int(bad[0]) + 1} "
            f"at {tuple(float(v) for v in points[bad[0]])}"
        )
    _check_ids(len(points), "nodes")
    _check_ids(len(conn), "elements")
    grids = _grid_block(points)  # everything is formatted before the file is opened
    elements = _element_block(kind, conn)
    with open(path, "wb") as f:
        f.write(
            f"$ cadquad: {len(points)} nodes, {len(conn)} {CARDS[kind]} elements (property 1)\nBEGIN BULK\n".encode()
        )
        f.write(grids)
        f.write(elements)
        f.write(b"ENDDATA\n")


def read_nastran(path: str | os.PathLike[str]) -> QuadMesh:
    """Read bulk data through meshio's reader (nodes in file order, ids dropped)."""
    from cadquad._base.optional import require
    from cadquad.formats.meshio_formats import from_meshio

    meshio = require("meshio", "reading nastran")
    return from_meshio(meshio.read(path, file_format="nastran"))


register(
    Format(
        "nastran",
        (".bdf", ".nas"),
        write_nastran,
        read_nastran,
        "Nastran bulk data: GRID* (16-character fields: the shortest exact decimal where it fits, "
        "else 11-15 correctly rounded digits), CQUAD4 / CQUAD8 / CTRIA6; no sets",
        max_order=2,
    )
)
