"""Vectorized ASCII tables: numbers to text without a Python loop per number.

What a float becomes
--------------------
Every float64 is written as the shortest of 15, 16 or 17 significant digits
that a correctly rounding reader (C ``strtod``, Python's ``float``, numpy,
Fortran's ``f20.0``) turns back into exactly the same float64, trailing zeros
stripped, laid out like Python's ``repr``: fixed notation for
``1e-4 <= |x| < 1e16`` (``0.1``, ``1000.0``, ``-0.00125``), exponent notation
otherwise (``1e-07``, ``-3.5e+150``). For every normal float the text *is*
``repr(x)``; subnormals may get up to 15 digits where ``repr`` finds fewer (still
exact). ``-0.0`` is written ``-0.0``: the sign bit is data, and it costs
nothing. NaN and infinities are refused (:class:`~cadquad.errors.FormatError`).

With ``max_width`` (the Abaqus / CalculiX deck: ``ccx`` reads a coordinate from
the first 20 characters of its field only), a value whose text is longer gets a
compact form: no ``+`` in the exponent, and for exponents of ``-100`` and below a
mantissa without a point (``-12345678901234e-163``). It keeps its exact digits
if they fit, else it is correctly rounded (from the float's exact binary value)
to as many significant digits as fit: at least 14 for ``max_width=20``.

How
---
``|x| = f 2**E`` (``frexp``) is multiplied by ``10**(16 - e10)``, ``e10`` its
decimal exponent, held as a double-double computed once from Python integers
(error below ``2**-104``; an error-free Dekker product), giving
``y = n + frac``: ``n`` the integer part (17 digits, an int64) and ``frac`` in
``[0, 1)``, within ``1e-13`` of the exact value (exact when ``10**(16 - e10)`` is
a double, ``0 <= 16 - e10 <= 22``). The 15- and 16-digit roundings come from
``n // 100``, ``n // 10`` and the remainders. A candidate ``C`` reads back
exactly when it lies inside the float's rounding interval, whose half-width in
units of ``y`` is ``y / (2 m)`` (``m`` the 53-bit integer mantissa; ``y / (4 m)``
below a power of two), so the test is ``2 m |C - y| < y`` in plain floats with
an error far below its margin; 17 digits always read back (``10**16 > 2**53``).
The rare values the bounds cannot decide (a candidate within ``1e-10`` of a
rounding tie or of the interval's end, e.g. ``1e23``, which lies exactly on the
midpoint between two floats) are handed to Python's own correctly rounded
``repr`` / ``%e``, one by one.

The digits (four at a time, from lookup tables; trailing zeros come out as NUL)
are laid into one character canvas per chunk of rows, NUL wherever a row has no
character; each value's digits are shifted into place with one row gather from
a strided window, and the non-NUL characters are pulled out in one go.
"""

from __future__ import annotations

from decimal import Decimal
from typing import BinaryIO

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from cadquad.errors import FormatError

__all__ = ["write_table", "format_floats", "MIN_WIDTH"]

#: The smallest ``max_width`` :func:`write_table` accepts: every value of
#: ``1 <= |x| < 1e16`` fits in 19 characters, so only the other forms need rounding.
MIN_WIDTH = 19

_CHUNK = 1 << 16
_TABLE32 = np.frombuffer("".join(f"{i:04d}" for i in range(10000)).encode(), dtype=np.uint32)
_EXP3 = np.frombuffer("".join(f"{i:03d}" for i in range(1000)).encode(), dtype=np.uint8).reshape(1000, 3)
_POW10_INT = 10 ** np.arange(18, dtype=np.int64)  # 1 .. 10**17
_TRAILING_ZEROS = np.array(
    [4] + [len(str(i)) - len(str(i).rstrip("0")) for i in range(1, 10000)], dtype=np.int8
)
_TABLE32_NUL = np.frombuffer(  # the same with trailing zeros as NUL: "1200" -> "12\0\0"
    b"".join(f"{i:04d}".rstrip("0").encode().ljust(4, b"\0") for i in range(10000)), dtype=np.uint32
)
_ZEROS4 = np.frombuffer(b"0000", dtype=np.uint32)[0]
# Row i keeps the first i of 40 columns, or all from column i on: masks gathered by row.
_KEEP_FIRST = np.arange(40) < np.arange(41)[:, None]
_KEEP_FROM = ~_KEEP_FIRST
_SPLIT = 134217729.0  # 2**27 + 1, Dekker's splitter
_TWO52 = 2.0**52
# Bands inside which the float arithmetic is not trusted to decide (its errors are
# below 1e-12 of them): relative for the read-back test, absolute (units of y) for
# ties. Not geometric tolerances: they never change a result, they only send a
# value to Python's exact conversion.
_REL_BAND = 1e-10
_TIE_BAND = 1e-10


def _pow10_table(lo: int, hi: int) -> tuple[NDArray[np.float64], ...]:
    """``10**k = (h + l) 2**b`` for ``k = lo .. hi``: ``h`` in ``[1, 2)``, ``l`` the
    correctly rounded rest (so ``h + l`` is within ``2**-105`` of the exact value),
    from exact Python integers; plus the Dekker halves of ``h``."""
    h, lo_part, b = [], [], []
    for k in range(lo, hi + 1):  # once, at import: 651 powers
        num, den = (10**k, 1) if k >= 0 else (1, 10**-k)
        e = num.bit_length() - den.bit_length()
        num, den = (num, den << e) if e >= 0 else (num << -e, den)
        if num < den:
            num, e = num << 1, e - 1
        hk = num / den  # int / int is correctly rounded
        hn, hd = hk.as_integer_ratio()
        h.append(hk)
        lo_part.append((num * hd - hn * den) / (den * hd))
        b.append(e)
    ha = np.array(h)
    hs = _SPLIT * ha
    hh = hs - (hs - ha)
    return ha, hh, ha - hh, np.array(lo_part), np.array(b, dtype=np.int64)


_K0 = -300
_P10_H, _P10_HH, _P10_HL, _P10_L, _P10_B = _pow10_table(_K0, 350)  # 16 - e10 spans -293 .. 341


def _scaled(f: NDArray[np.float64], e2: NDArray[np.int64], e10: NDArray[np.int64]):
    """``f 2**e2 10**(16 - e10)`` as an unevaluated sum ``hi + lo``."""
    k = 16 - e10 - _K0
    h, hh, hl = _P10_H[k], _P10_HH[k], _P10_HL[k]
    p = f * h
    fs = _SPLIT * f
    fh = fs - (fs - f)
    fl = f - fh
    err = ((fh * hh - p) + fh * hl + fl * hh) + fl * hl  # f h == p + err exactly
    err = err + f * _P10_L[k]
    shift = e2 + _P10_B[k]
    return np.ldexp(p, shift), np.ldexp(err, shift)


def _round(n17, frac, exact, digits):
    """Round ``y = n17 + frac`` to ``digits`` significant digits (per row): the
    rounded integer and whether the float bounds cannot tell which way."""
    unit = _POW10_INT[17 - digits]
    q = n17 // unit
    twice = 2 * (n17 - q * unit)
    above = (twice > unit) | ((twice == unit) & (frac > 0)) | ((twice == unit - 1) & (frac > 0.5))
    tie = ((twice == unit) & (frac == 0)) | ((twice == unit - 1) & (frac == 0.5))
    up = above | (tie & exact & (q % 2 == 1))  # exact ties: round half to even
    near = np.abs(0.5 * (twice - unit) + frac) <= _TIE_BAND
    return q + up, near & ~exact


def _rounded_15_16_17(n17, frac, exact):
    """``_round`` to 15, 16 and 17 digits at once, with divisions by scalars only."""
    q10 = n17 // 10
    r10 = n17 - 10 * q10
    q100 = q10 // 10
    r100 = 10 * (q10 - 10 * q100) + r10
    inexact = ~exact
    check = inexact.any()
    out = []
    for q, r, half in ((q100, r100, 50), (q10, r10, 5), (n17, 0, 0.5)):
        up = (r > half) | ((r == half) & (frac > 0)) if half != 0.5 else frac > 0.5
        tie = ((r == half) & (frac == 0)) if half != 0.5 else frac == 0.5
        if tie.any():  # exact ties round half to even
            up |= tie & exact & (q % 2 == 1)
        near = (np.abs((r - half) + frac) <= _TIE_BAND) & inexact if check else np.zeros_like(exact)
        out.append((q + up, up, near))
    return out


def _reads_back(c17, n17, frac, y, m2, below, band):
    """Whether the decimal ``c17`` (units of ``y``) reads back as the float, and
    whether that is too close to call. ``m2`` is twice the integer mantissa,
    ``below`` the same for the side below (doubled under a power of two, where
    the gap halves), ``band`` the width of the undecided band."""
    d = (c17 - n17).astype(np.float64) - frac  # c17 - y
    lhs = (m2 if below is None else np.where(d < 0, below, m2)) * np.abs(d)
    return lhs < y, np.abs(lhs - y) <= band


def _python_digits(a: NDArray[np.float64], digits: NDArray[np.int64] | None):
    """``(D, e10)`` (``D`` padded to 17 digits) from Python's correctly rounded
    ``repr`` (shortest) or ``%.{digits - 1}e``: the fallback for the few rows the
    float bounds cannot decide, so a loop over those rows only."""
    d17 = np.empty(len(a), dtype=np.int64)
    e10 = np.empty(len(a), dtype=np.int64)
    ds = [None] * len(a) if digits is None else digits.tolist()
    for i, (v, p) in enumerate(zip(a.tolist(), ds, strict=True)):
        t = Decimal(repr(v) if p is None else f"{v:.{p - 1}e}").as_tuple()
        d17[i] = int("".join(map(str, t.digits))) * 10 ** (17 - len(t.digits))
        e10[i] = t.exponent + len(t.digits) - 1
    return d17, e10


def _carry(d17, e10):
    """A rounding that carried into an 18th digit (``10**17``) moves the exponent up."""
    over = d17 == 10**17
    return np.where(over, 10**16, d17), e10 + over


def _shortest(a: NDArray[np.float64]):
    """For positive finite ``a``: the shortest of 15, 16, 17 digits that reads back,
    as ``(D, e10)`` (``D`` padded to 17 digits), plus ``(n17, frac, exact)`` for
    rounding to fewer digits later."""
    f, e2 = np.frexp(a)
    e10 = np.floor(np.log10(a)).astype(np.int64)
    hi, lo = _scaled(f, e2, e10)
    for _ in range(3):  # log10 may be off by one next to a power of ten
        low = (hi < 1e16) | ((hi == 1e16) & (lo < 0))
        high = (hi > 1e17) | ((hi == 1e17) & (lo >= 0))
        fix = np.flatnonzero(low | high)
        if not fix.size:
            break
        e10[fix] += np.where(high[fix], 1, -1)
        hi[fix], lo[fix] = _scaled(f[fix], e2[fix], e10[fix])
    floor_lo = np.floor(lo)
    n17 = hi.astype(np.int64) + floor_lo.astype(np.int64)
    frac = lo - floor_lo
    y = hi + lo
    s = 16 - e10
    exact = (s >= 0) & (s <= 22)  # 10**s is a double: y = n17 + frac exactly
    q2 = np.maximum(e2 - 53, -1074)
    m2 = 2.0 * np.ldexp(f, e2 - q2)  # twice the integer mantissa
    pow2 = (m2 == 2 * _TWO52) & (q2 > -1074)

    below = np.where(pow2, 2.0 * m2, m2) if pow2.any() else None
    band = _REL_BAND * y
    (d15, _, near15), (d16, up16, near16), (d17, _, near17) = _rounded_15_16_17(n17, frac, exact)
    ok15, close15 = _reads_back(d15 * 100, n17, frac, y, m2, below, band)
    ok16, close16 = _reads_back(d16 * 10, n17, frac, y, m2, below, band)
    d = np.where(ok15, d15 * 100, np.where(ok16, d16 * 10, d17))
    # Below a power of two the nearest 16 digits may fall in the narrow half of
    # the interval while the next ones up still read back.
    up_too = np.flatnonzero(pow2 & ~up16 & ~ok15 & ~ok16)
    ok16up = np.zeros(len(a), dtype=bool)
    close16up = np.zeros(len(a), dtype=bool)
    if up_too.size:
        u = up_too
        ok16up[u], close16up[u] = _reads_back(d16[u] * 10 + 10, n17[u], frac[u], y[u], m2[u], None, band[u])
        d[u] = np.where(ok16up[u], d16[u] * 10 + 10, d[u])
    hard = close15 | close16 | close16up | near15 | near16 | near17
    if hard.any():
        # A tie the bounds cannot place matters only where its candidate could read back.
        hard = (
            (close15 | (near15 & (m2 * 50.0 <= y + band)))
            | (~ok15 & (close16 | (near16 & (m2 * 5.0 <= y + band))))
            | close16up
            | (~ok15 & ~ok16 & ~ok16up & near17)
        )
    d, e10 = _carry(d, e10)
    rows = np.flatnonzero(hard)
    if rows.size:
        d[rows], e10[rows] = _python_digits(a[rows], None)
    return d, e10, (n17, frac, exact)


def _groups(
    d17: NDArray[np.int64], words: int, *, trailing_nul: bool = False
) -> tuple[NDArray[np.uint32], NDArray[np.int64]]:
    """The last ``words`` groups of four ASCII digits of non-negative ``d17`` as
    uint32 words, shape ``(words, n)`` (with ``trailing_nul``, trailing zeros are
    NUL), and how many significant digits a 17-digit ``d17`` has once its
    trailing zeros go (1 for 0)."""
    out = np.empty((words, len(d17)), dtype=np.uint32)
    zeros = np.zeros(len(d17), dtype=np.int64)
    seen = np.zeros(len(d17), dtype=bool)  # a non-zero digit below this group
    rest = d17
    for g in range(words - 1, -1, -1):  # a loop over digit groups, not numbers
        q = rest // 10000  # division by a scalar: numpy's fast path
        r = rest - q * 10000
        np.take(_TABLE32, r, out=out[g], mode="wrap")  # "wrap": no bounds pass (0 <= r < 10000)
        if trailing_nul:
            np.copyto(out[g], np.take(_TABLE32_NUL, r, mode="wrap"), where=~seen)
        zeros += np.where(seen, 0, np.take(_TRAILING_ZEROS, r, mode="wrap"))
        seen |= r != 0
        rest = q
    return out, np.where(d17 == 0, 1, 4 * words - 3 - zeros)


def _compact_fit(e10, neg, max_width):
    """How many significant digits fit ``max_width`` in the compact form."""
    ed = np.where(np.abs(e10) >= 100, 3, 2)
    fixed = (e10 >= -4) & (e10 <= 15)
    return np.where(
        fixed, max_width - neg - 1 + e10, np.where(e10 >= 0, max_width - neg - 2 - ed, max_width - neg - 5)
    )


class _Shape:
    """Where each part of a value's text goes, per row (see :func:`_float_plan`)."""

    def __init__(self, e10, k, neg, compact):
        self.fixed = (e10 >= -4) & (e10 <= 15)
        self.intm = compact & (e10 <= -100)  # compact form of tiny values: an integer mantissa
        self.expo = ~self.fixed
        self.ni = np.where(self.fixed, np.maximum(e10 + 1, 1), np.where(self.intm, k, 1))
        self.nf = np.where(self.fixed, np.maximum(1, k - e10 - 1), np.where(self.intm, 0, k - 1))
        self.dot = self.fixed | (~self.intm & (k > 1))
        self.ev = np.where(self.intm, e10 - k + 1, e10)
        self.esign = self.expo & ((self.ev < 0) | ~compact)
        self.ed = np.where(np.abs(self.ev) >= 100, 3, 2)

    def lengths(self, neg):
        return neg + self.ni + self.dot + self.nf + self.expo * (1 + self.esign + self.ed)


def _float_plan(x: NDArray[np.float64], max_width: int | None):
    """The width of the field that holds every value of ``x``, and a function that
    writes the values into an ``(n, width)`` uint8 block, NUL where a row is shorter."""
    n = len(x)
    a = np.abs(x)
    neg = np.signbit(x)
    zero = a == 0
    d, e10, (n17, frac, exact) = _shortest(np.where(zero, 1.0, a))
    d = np.where(zero, 0, d)
    e10 = np.where(zero, 0, e10)
    groups, k = _groups(d, 5, trailing_nul=True)
    compact = np.zeros(n, dtype=bool)
    if max_width is not None:
        rows = np.flatnonzero(_Shape(e10, k, neg, compact).lengths(neg) > max_width)
        if rows.size:
            compact[rows] = True
            fit = _compact_fit(e10[rows], neg[rows], max_width)
            cut = rows[fit < k[rows]]  # the rest keep their exact digits in the compact form
            if cut.size:
                p = np.minimum(fit[fit < k[rows]], 16)
                dc, near = _round(n17[cut], frac[cut], exact[cut], p)
                dc, ec = _carry(dc * _POW10_INT[17 - p], e10[cut])
                hard = np.flatnonzero(near)
                if hard.size:
                    dc[hard], ec[hard] = _python_digits(a[cut[hard]], p[hard])
                d[cut], e10[cut] = dc, ec
                groups[:, cut], k[cut] = _groups(dc, 5, trailing_nul=True)
    sh = _Shape(e10, k, neg, compact)
    wi = max(int(sh.ni.max()), 1)
    wf = int(sh.nf.max())
    any_exp = bool(sh.expo.any())
    width = 1 + wi + 1 + wf + (5 if any_exp else 0)

    def fill(out: NDArray[np.uint8]) -> None:
        # The 20 digit characters (three leading zeros, the 17 digits, their trailing
        # zeros NUL) sit between "0"s on the left and NULs on the right; each value's
        # window starts where its first significant digit lands in column o of the
        # integer-and-fraction block, so only the integer part needs a mask.
        lead = 4 * -(-(wi + 3) // 4)  # a whole number of words, >= wi + 3
        words = (lead + 20 + wf + 3) // 4
        padded = np.empty((n, words), dtype=np.uint32)
        padded[:, : lead // 4] = _ZEROS4
        padded[:, lead // 4 : lead // 4 + 5] = groups.T
        padded[:, lead // 4 + 5 :] = 0
        z = lead + 3  # column of the first significant digit
        o = np.where(sh.fixed, wi - 1 - e10, np.where(sh.intm, wi - k, wi - 1))
        flat = padded.view(np.uint8).reshape(-1)
        block = sliding_window_view(flat, wi + wf)[np.arange(n) * (4 * words) + (z - o)]
        np.multiply(neg, ord("-"), out=out[:, 0], casting="unsafe")
        np.multiply(block[:, :wi], _KEEP_FROM[wi - sh.ni, :wi], out=out[:, 1 : 1 + wi])
        np.multiply(sh.dot, ord("."), out=out[:, 1 + wi], casting="unsafe")
        out[:, 2 + wi : 2 + wi + wf] = block[:, wi:]
        # Whole numbers ("1000.0", "0.0") need their trailing zeros back, and one after the point.
        r = np.flatnonzero(sh.fixed & (k <= e10 + 1))
        if r.size:
            part = out[r, 1 : 2 + wi + 1]
            part[:, :wi][(part[:, :wi] == 0) & _KEEP_FROM[wi - sh.ni[r], :wi]] = ord("0")
            part[:, wi + 1] = ord("0")
            out[r, 1 : 2 + wi + 1] = part
        if any_exp:
            at = 2 + wi + wf
            out[:, at:] = 0
            r = np.flatnonzero(sh.expo)  # usually few rows
            ev = sh.ev[r]
            part = np.empty((len(r), 5), dtype=np.uint8)
            part[:, 0] = ord("e")
            part[:, 1] = np.where(sh.esign[r], np.where(ev < 0, ord("-"), ord("+")), 0)
            part[:, 2:] = _EXP3[np.abs(ev)] * (np.arange(3) >= (3 - sh.ed[r])[:, None])
            out[r, at:] = part

    return width, fill


def _int_plan(v: NDArray[np.int64], width: int):
    """Like :func:`_float_plan` for integers, ``width`` digits wide."""
    neg = v < 0
    a = np.abs(v)
    words = -(-width // 4)

    def fill(out: NDArray[np.uint8]) -> None:
        groups, _ = _groups(a, words)
        chars = np.ascontiguousarray(groups.T).view(np.uint8).reshape(len(a), -1)[:, 4 * words - width :]
        nd = np.searchsorted(_POW10_INT[1:], a, side="right") + 1
        out[:, 0] = np.where(neg, ord("-"), 0)
        np.multiply(chars, np.arange(width) >= (width - nd)[:, None], out=out[:, 1:])

    return 1 + width, fill


def _check_finite(c: NDArray[np.float64], i: int) -> None:
    bad = np.flatnonzero(~np.isfinite(c))
    if bad.size:
        raise FormatError(
            f"cannot write {bad.size} non-finite value(s) in column {i}; "
            f"first: {float(c[bad[0]])!r} at row {int(bad[0])}"
        )


def write_table(
    f: BinaryIO,
    prefix: bytes,
    columns: list[NDArray],
    *,
    sep: bytes = b" ",
    suffix: bytes = b"",
    max_width: int | None = None,
) -> None:
    r"""Write rows ``prefix c0 sep c1 sep ... suffix`` (newline-terminated).

    Parameters
    ----------
    f : binary file
    prefix, sep, suffix : bytes
        Put before the first column, between columns and after the last.
    columns : list of (N,) arrays
        Integer columns are written as integers; float columns as described in
        the module docstring (each value reads back exactly).
    max_width : int, optional
        At most this many characters per float (at least :data:`MIN_WIDTH`):
        longer values get the compact form, rounded if need be.

    Raises
    ------
    FormatError
        For a NaN or infinite float (before anything is written), or a
        ``max_width`` below :data:`MIN_WIDTH`.

    Examples
    --------
    >>> import io
    >>> b = io.BytesIO()
    >>> write_table(b, b"v ", [np.array([0.5, -2.0]), np.array([1, 23])], suffix=b" 0")
    >>> b.getvalue().decode()
    'v 0.5 1 0\nv -2.0 23 0\n'
    """
    if max_width is not None and max_width < MIN_WIDTH:
        raise FormatError(f"max_width must be at least {MIN_WIDTH} characters, got {max_width}")
    if not columns or not len(columns[0]):
        return
    n = len(columns[0])
    is_float = [np.issubdtype(np.asarray(c).dtype, np.floating) for c in columns]
    columns = [
        np.asarray(c, dtype=np.float64 if fl else np.int64) for c, fl in zip(columns, is_float, strict=True)
    ]
    for i, (c, fl) in enumerate(zip(columns, is_float, strict=True)):
        if fl:
            _check_finite(c, i)
    digits = [0 if fl else len(str(int(np.abs(c).max()))) for c, fl in zip(columns, is_float, strict=True)]
    head = np.frombuffer(prefix, dtype=np.uint8)
    between = np.frombuffer(sep, dtype=np.uint8)
    tail = np.frombuffer(suffix + b"\n", dtype=np.uint8)
    for start in range(0, n, _CHUNK):
        stop = min(n, start + _CHUNK)
        plans = [
            _float_plan(c[start:stop], max_width) if fl else _int_plan(c[start:stop], w)
            for c, fl, w in zip(columns, is_float, digits, strict=True)
        ]
        total = len(head) + sum(w for w, _ in plans) + len(between) * (len(plans) - 1) + len(tail)
        canvas = np.empty((stop - start, total), dtype=np.uint8)
        canvas[:, : len(head)] = head
        at = len(head)
        for i, (w, fill) in enumerate(plans):
            if i:
                canvas[:, at : at + len(between)] = between
                at += len(between)
            fill(canvas[:, at : at + w])
            at += w
        canvas[:, at:] = tail
        flat = canvas.reshape(-1)
        f.write(flat[flat != 0].tobytes())  # NUL marks the characters a row does not have


def format_floats(values: ArrayLike, *, max_width: int | None = None) -> list[str]:
    """The text :func:`write_table` writes for each float (see the module docstring).

    Examples
    --------
    >>> format_floats([0.1, 1000.0, 1e-7, -3.5e150, -0.0, 5e-324, 1.7976931348623157e308])
    ['0.1', '1000.0', '1e-07', '-3.5e+150', '-0.0', '4.94065645841247e-324', '1.7976931348623157e+308']
    >>> format_floats([-1.2345678901234567e-150, 1.7976931348623157e308], max_width=20)
    ['-12345678901235e-163', '1.79769313486232e308']
    """
    import io

    x = np.asarray(values, dtype=np.float64).ravel()
    b = io.BytesIO()
    write_table(b, b"", [x], max_width=max_width)
    return b.getvalue().decode("ascii").splitlines()
