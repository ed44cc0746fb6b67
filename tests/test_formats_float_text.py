"""The vectorized float formatter (``cadquad.formats._ascii``) against Python's own
correctly rounded conversions, on random float64 bit patterns of every exponent.

Python's ``repr`` is the shortest decimal that reads back (and, among those, the
nearest); for every normal float it must be exactly what cadquad writes. With
``max_width`` the expected text comes from a slow scalar oracle built on
``repr`` and ``%.{p}e`` that tries every digit count, so it also checks that no
value gets fewer digits than would fit.
"""

from __future__ import annotations

import io
import math
from decimal import Decimal

import numpy as np
import pytest

from cadquad import errors
from cadquad.formats._ascii import _python_digits, format_floats, write_table

TINY = 2.2250738585072014e-308  # the smallest normal float64


def random_floats(n: int, seed: int) -> np.ndarray:
    """``n`` finite float64 from uniformly random bit patterns: every exponent equally likely."""
    rng = np.random.default_rng(seed)
    x = rng.integers(0, 2**64, n, dtype=np.uint64, endpoint=False).view(np.float64)
    return x[np.isfinite(x)]


def digits_of(text: str) -> tuple[str, int]:
    """Significant digits (trailing zeros stripped) and decimal exponent of a decimal text."""
    t = Decimal(text).as_tuple()
    d = "".join(map(str, t.digits))
    e10 = t.exponent + len(d) - 1
    d = d.lstrip("0")
    return (d.rstrip("0") or "0"), e10 if d else 0


def layout(neg: bool, d: str, e10: int, compact: bool) -> str:
    """The text of ``(-1)**neg 0.d * 10**(e10 + 1)`` in the documented layout."""
    k = len(d)
    if -4 <= e10 <= 15:
        body = (
            (d[: e10 + 1].ljust(e10 + 1, "0") + "." + (d[e10 + 1 :] or "0"))
            if e10 >= 0
            else "0." + "0" * (-e10 - 1) + d
        )
    elif compact and e10 <= -100:
        body = f"{d}e{e10 - k + 1}"
    else:
        sign = "-" if e10 < 0 else ("" if compact else "+")
        body = d[0] + ("." + d[1:] if k > 1 else "") + f"e{sign}{abs(e10):02d}"
    return ("-" if neg else "") + body


def oracle(v: float, max_width: int | None = None) -> str:
    """What cadquad must write for ``v``, by Python's conversions, one value at a time."""
    neg = math.copysign(1.0, v) < 0
    a = abs(v)
    if a == 0:
        return "-0.0" if neg else "0.0"
    if a >= TINY:
        d, e10 = digits_of(repr(a))
    else:  # subnormal: the shortest of 15, 16, 17 digits that reads back
        p = next(p for p in (15, 16, 17) if float(f"{a:.{p - 1}e}") == a)
        d, e10 = digits_of(f"{a:.{p - 1}e}")
    text = layout(neg, d, e10, False)
    if max_width is None or len(text) <= max_width:
        return text
    text = layout(neg, d, e10, True)
    for p in range(len(d) - 1, 0, -1):
        if len(text) <= max_width:
            return text
        text = layout(neg, *digits_of(f"{a:.{p - 1}e}"), True)
    return text


@pytest.fixture(scope="module")
def bits() -> np.ndarray:
    return random_floats(300_000, seed=11)


def test_shortest_text_is_repr_on_random_bit_patterns(bits):
    texts = format_floats(bits)
    normal = np.abs(bits) >= TINY
    mismatch = [
        (repr(v), t)
        for v, t, n in zip(bits.tolist(), texts, normal.tolist(), strict=True)
        if n and t != repr(v)
    ]
    assert not mismatch, mismatch[:5]
    back = np.array([float(t) for t in texts])
    assert np.array_equal(back.view(np.uint64), bits.view(np.uint64))  # bit for bit, signs of zero too
    assert np.array_equal(np.array(texts, dtype="S").astype(np.float64).view(np.uint64), bits.view(np.uint64))


def test_subnormals_and_extremes():
    sub = random_floats(2_000_000, seed=5)
    sub = np.concatenate([sub[np.abs(sub) < TINY], [5e-324, -5e-324, TINY, -TINY, np.nextafter(TINY, 0)]])
    assert len(sub) > 50
    texts = format_floats(sub)
    assert texts == [oracle(v) for v in sub.tolist()]
    assert np.array_equal(np.array([float(t) for t in texts]), sub)
    big = [1.7976931348623157e308, -1.7976931348623157e308, 2.0**1023, 1e308, 1e-307]
    assert format_floats(big) == [repr(v) for v in big]
    assert format_floats([5e-324, 0.0, -0.0]) == ["4.94065645841247e-324", "0.0", "-0.0"]


def test_powers_of_two_and_ten_and_their_neighbours():
    """Powers of two have a narrower gap below them (the 16-digit candidate above may
    be the one that reads back); powers of ten sit where log10 is off by one; 1e23 is
    exactly halfway between two floats; tiny powers of two are exact decimal ties."""
    p2 = np.ldexp(1.0, np.arange(-1022, 1024))
    p10 = np.array([float(f"1e{k}") for k in range(-307, 309)])
    base = np.concatenate([p2, p10, 3 * p2[:-2]])
    x = np.concatenate([base, np.nextafter(base, 0), np.nextafter(base, np.inf), -base])
    x = x[np.isfinite(x)]
    assert format_floats(x) == [repr(v) for v in x.tolist()]
    assert format_floats([1e23, 2.0**-24, 1e15 + 0.25, 1e15 + 0.75]) == [
        "1e+23",
        "5.960464477539063e-08",
        "1000000000000000.2",  # exact ties round half to even, as repr does
        "1000000000000000.8",
    ]


def test_huge_integers_on_the_midpoints_of_their_decimals():
    """Integers above 2**54 whose 16-digit decimals fall exactly on a midpoint
    between two floats: the float bounds cannot decide those, Python's repr does."""
    rng = np.random.default_rng(3)
    x = np.concatenate(
        [(2**54 + 4 * rng.integers(0, 2**50, 2000)).astype(np.float64), 2.0 ** np.arange(54, 80)]
    )
    assert format_floats(x) == [repr(v) for v in x.tolist()]


def test_fifteen_digit_values_print_at_most_fifteen_digits():
    """Values typed with at most 15 significant digits come back as those digits:
    the shortest form, not 17 digits."""
    rng = np.random.default_rng(7)
    mant = rng.integers(10**14, 10**15, 50_000)
    k = rng.integers(0, 15, 50_000)
    exps = rng.integers(-300, 290, 50_000)
    texts = [f"{m // 10**j}e{e}" for m, j, e in zip(mant.tolist(), k.tolist(), exps.tolist(), strict=True)]
    x = np.array([float(t) for t in texts])
    out = format_floats(x)
    for t, o in zip(texts, out, strict=True):
        assert digits_of(o) == digits_of(t), (t, o)
    assert format_floats([0.1, 1000.0, 123456789012345.0, 0.3, 2.5e-5]) == [
        "0.1",
        "1000.0",
        "123456789012345.0",
        "0.3",
        "2.5e-05",
    ]


def test_max_width_against_the_oracle(bits):
    x = bits[:150_000]
    texts = format_floats(x, max_width=20)
    assert max(len(t) for t in texts) <= 20
    want = [oracle(v, 20) for v in x.tolist()]
    mismatch = [(repr(v), t, w) for v, t, w in zip(x.tolist(), texts, want, strict=True) if t != w]
    assert not mismatch, mismatch[:5]


def test_max_width_keeps_at_least_14_digits_correctly_rounded(bits):
    x = np.concatenate([bits[150_000:], -np.abs(bits[150_000:])])
    texts = format_floats(x, max_width=20)
    assert max(len(t) for t in texts) == 20
    back = np.array([float(t) for t in texts])
    exact = back == x
    assert 0.02 < exact.mean() < 0.5  # both kinds are exercised
    for v, t in zip(x[~exact].tolist(), np.array(texts, dtype=object)[~exact], strict=True):
        # Correct rounding of the float's exact value to the digits that were kept, and >= 14 kept.
        assert any(Decimal(t) == Decimal(f"{v:.{p - 1}e}") for p in range(14, 18)), (repr(v), t)


def test_max_width_near_decimal_ties():
    """Values whose shortest text ends in 5 one digit past what fits: the rounding
    must follow the binary value (above or below the tie), not the decimal text."""
    texts = [f"-1.0000000000000{d}5e-{e}" for d in range(10) for e in (5, 50, 150, 300)]
    x = np.array([float(t) for t in texts])
    assert format_floats(x, max_width=20) == [oracle(v, 20) for v in x.tolist()]


def test_python_fallback_agrees_with_the_fast_path(bits):
    """The one-by-one fallback gives the same digits as the vectorized path."""
    x = np.abs(bits[:20_000])
    x = x[x >= TINY]
    d, e10 = _python_digits(x, None)
    texts = [layout(False, str(int(di)).rstrip("0"), int(ei), False) for di, ei in zip(d, e10, strict=True)]
    assert texts == format_floats(x)
    d, e10 = _python_digits(x, np.full(len(x), 14))
    assert np.all(d % 1000 == 0)  # 14 digits of 17
    assert np.array_equal(d // 1000, [int(f"{v:.13e}".split("e")[0].replace(".", "")) for v in x.tolist()])


def test_table_layout_and_refusals():
    b = io.BytesIO()
    write_table(
        b, b"v ", [np.array([0.5, -1e-300]), np.array([3, -12]), np.array([1e300, 0.0])], suffix=b" 0.0"
    )
    assert b.getvalue() == b"v 0.5 3 1e+300 0.0\nv -1e-300 -12 0.0 0.0\n"
    b = io.BytesIO()
    with pytest.raises(errors.FormatError, match=r"2 non-finite value\(s\) in column 1; first: nan at row 1"):
        write_table(b, b"", [np.zeros(3), np.array([0.0, np.nan, np.inf])])
    assert b.getvalue() == b""  # nothing half-written
    with pytest.raises(errors.FormatError, match="max_width must be at least 19 characters, got 12"):
        write_table(b, b"", [np.zeros(3)], max_width=12)
