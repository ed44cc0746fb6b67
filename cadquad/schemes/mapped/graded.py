"""``scheme="mapped"``, graded transition patches: template rows spread through the depth.

A transition patch (:mod:`~cadquad.schemes.mapped.transition`) with one template row
along its coarse side carries the long side's count across the whole patch: a kite of
an equilateral triangle (half-sides 0.5 L against spokes 0.29 L) is ``n x n`` quads
where counts falling with the patch's width need fewer. Here, in the transition's
normal frame (bottom ``a`` > top ``c``, left ``d`` >= right ``b``), the patch is cut by
``K - 1`` *split lines* into ``K`` stacked sub-patches:

- split line ``k`` runs from left node ``round(k d / K)`` to right node ``round(k b / K)``
  (the right ones moved by one where a sub-patch's left and right would differ by an
  odd number), its nodes on the patch's Coons map along a straight logical line;
- its count is its chord over the size, rounded up to the pair's parity, at most the
  one below and at least a third of it (a template row joins ``p <= 3 q - 2``);
- each sub-patch is a transition patch of its own (one template row, and a column where
  its left and right differ), or a plain grid: the row counts step down from ``a`` to
  ``c`` through the depth, each sub-patch carrying only its own bottom's count.

``K`` is the one of ``2 .. MAX_SPLITS + 1`` that needs the fewest quads, when that is
fewer than the single row's (else None: the single row as before).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["plan", "plan_quads", "graded_grid", "at_index", "MAX_SPLITS"]

#: The most split lines tried (each sub-patch is a transition patch of its own).
MAX_SPLITS = 5

_PLANS: dict = {}  # plans by counts and geometry, so the counts' and the grid's calls agree


def _arc(x: NDArray[np.float64]) -> NDArray[np.float64]:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(x, axis=0).T))])
    return s / s[-1]


def _along(x: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points of the polyline ``x`` at arc-length fractions ``t``."""
    a = _arc(x)
    return np.stack([np.interp(t, a, x[:, 0]), np.interp(t, a, x[:, 1])], axis=1)


def at_index(t: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points of the polyline ``x`` at index fractions ``t`` (node ``i`` at ``i / (len - 1)``)."""
    f = np.linspace(0.0, 1.0, len(x))
    return np.stack([np.interp(t, f, x[:, 0]), np.interp(t, f, x[:, 1])], axis=1)


def _rule(p: int, q: int) -> bool:
    """Opposite counts one transition patch joins (equal, or one parity and ``max <= 3 min - 2``)."""
    return p == q or ((p - q) % 2 == 0 and max(p, q) <= 3 * min(p, q) - 2)


def _sub_quads(n: tuple[int, int, int, int]) -> int:
    from cadquad.schemes.mapped.transition import patch_counts  # (it imports this module)

    if n[0] == n[2] and n[1] == n[3]:
        return n[0] * n[1]
    return patch_counts(n, (1, 1), graded=False)[1]


def _try(
    a: int, b: int, c: int, d: int, k: int, sides: tuple[NDArray[np.float64], ...] | None, h: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], int] | None:
    """The split into ``k`` sub-patches: the left and right split nodes, the lines'
    counts and the quads (None: no such split joins the counts)."""
    left = np.round(np.arange(k + 1) * d / k).astype(np.int64)
    right = np.round(np.arange(k + 1) * b / k).astype(np.int64)
    for i in range(1, k):  # a loop over the split lines: each sub-patch's sides of one parity
        if (left[i] - left[i - 1] - (right[i] - right[i - 1])) % 2:
            right[i] += 1 if right[i] + 1 < right[i + 1] or i == k - 1 and right[i] + 1 < b else -1
    dl, dr = np.diff(left), np.diff(right)
    if (
        np.any(dl < 1)
        or np.any(dr < 1)
        or not all(_rule(int(p), int(q)) for p, q in zip(dl, dr, strict=True))
    ):
        return None
    if sides is None:  # the counts' blend
        need = a + (c - a) * np.arange(1, k) / k
    else:
        xb, xr, xt, xl = sides
        need = np.hypot(*(_along(xr, right[1:-1] / b) - _along(xl, left[1:-1] / d)).T) / h
    n = [a]
    for i in range(k - 1):  # a loop over the split lines, bottom up
        m = max(c, int(np.ceil(need[i] - 1e-9)), -(-(n[-1] + 2) // 3))
        m += (m - c) % 2
        if m > n[-1]:
            return None
        n.append(m)
    n.append(c)
    if not _rule(n[-2], c):
        return None
    quads = sum(_sub_quads((n[i], int(dr[i]), n[i + 1], int(dl[i]))) for i in range(k))
    return left, right, np.array(n, dtype=np.int64), quads


def plan(
    a: int, b: int, c: int, d: int, sides: tuple[NDArray[np.float64], ...] | None = None, h: float = 1.0
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], int] | None:
    """The best split of a patch in the normal frame (``a > c``, ``d >= b``; ``sides``
    its polylines bottom, right, top, left, whose chords over ``h`` the split lines'
    counts cover; None: the counts' blend): the left and right split nodes, the lines'
    counts and the quads; None when no split needs fewer quads than the single row."""
    if not (a > c and d >= b):
        return None
    key = (a, b, c, d, h) + (() if sides is None else tuple(x.tobytes() for x in sides))
    if key in _PLANS:
        return _PLANS[key]
    if len(_PLANS) > 4096:
        _PLANS.clear()
    best = None
    single = _sub_quads((a, b, c, d)) if _rule(a, c) and _rule(b, d) else np.inf
    for k in range(2, min(MAX_SPLITS + 1, b) + 1):  # a loop over the number of sub-patches
        got = _try(a, b, c, d, k, sides, h)
        if got is not None and got[3] < (single if best is None else best[3]):
            best = got
    _PLANS[key] = best
    return best


def plan_quads(a: int, b: int, c: int, d: int, sides: tuple | None = None, h: float = 1.0) -> int | None:
    """The quads of the graded plan (None: no plan)."""
    p = plan(a, b, c, d, sides, h)
    return None if p is None else p[3]


def coons(
    uv: NDArray[np.float64],
    xb: NDArray[np.float64],
    xr: NDArray[np.float64],
    xt: NDArray[np.float64],
    xl: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The patch's Coons map at logical points ``uv``, each side by node index fraction."""
    u, v = uv[:, :1], uv[:, 1:]
    return (
        (1 - v) * at_index(uv[:, 0], xb)
        + v * at_index(uv[:, 0], xt)
        + (1 - u) * at_index(uv[:, 1], xl)
        + u * at_index(uv[:, 1], xr)
        - ((1 - u) * (1 - v) * xb[0] + u * (1 - v) * xb[-1] + u * v * xt[-1] + (1 - u) * v * xt[0])
    )


def graded_grid(
    ids: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]],
    xy: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    first: int,
    geometry: tuple | None = None,
    h: float = 1.0,
) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """The graded grid of a patch in the normal frame (sides bottom, right, top, left as
    :func:`~cadquad.schemes.mapped.transition.patch_grid` holds them after turning):
    its new nodes' points (numbered from ``first``) and quads; None without a plan
    (``geometry``, ``h``: as :func:`plan_quads` was given them)."""
    from cadquad.schemes.mapped.transition import grid_quads, patch_grid, tfi  # (it imports this module)

    ib, ir, it, il = ids
    xb, xr, xt, xl = xy
    a, b, c, d = len(ib) - 1, len(ir) - 1, len(it) - 1, len(il) - 1
    p = plan(a, b, c, d, geometry, h)
    if p is None:
        return None
    left, right, n, _ = p
    k = len(n) - 1
    new: list[NDArray[np.float64]] = []
    nxt = first
    lines: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = [(ib, xb)]
    for i in range(1, k):  # a loop over the split lines
        u = np.arange(1, n[i]) / n[i]
        x = coons(np.stack([u, (1 - u) * left[i] / d + u * right[i] / b], axis=1), xb, xr, xt, xl)
        line = np.concatenate([[il[left[i]]], np.arange(nxt, nxt + len(x)), [ir[right[i]]]])
        lines.append((line, np.vstack([xl[left[i]], x, xr[right[i]]])))
        new.append(x)
        nxt += len(x)
    lines.append((it, xt))
    quads: list[NDArray[np.int64]] = []
    for i in range(k):  # a loop over the sub-patches
        (sb, sxb), (st, sxt) = lines[i], lines[i + 1]
        sl, sxl = il[left[i] : left[i + 1] + 1], xl[left[i] : left[i + 1] + 1]
        sr, sxr = ir[right[i] : right[i + 1] + 1], xr[right[i] : right[i + 1] + 1]
        if len(sb) == len(st) and len(sl) == len(sr):
            x, q = tfi(sxb, sxt, sxl, sxr), grid_quads(sb, st, sl, sr, nxt)
        else:
            x, q = patch_grid((sb, sr, st, sl), (sxb, sxr, sxt, sxl), nxt, (1, 1), graded=False)
        new.append(x)
        quads.append(q)
        nxt += len(x)
    return np.vstack(new), np.vstack(quads)
