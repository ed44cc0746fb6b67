"""The Verdict quality metrics of quads as arrays: corners in, one array per metric out.

The definitions, conventions and degenerate cases are documented in
:mod:`cadquad.quality`, the public API over this kernel.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels.geometry import scaled_jacobian_of

__all__ = ["metrics", "TINY"]

#: Verdict's threshold for a vanishing length (``VERDICT_DBL_MIN``).
TINY = np.finfo(np.float64).tiny


def _dot(a: tuple[NDArray[np.float64], ...], b: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
    out = a[0] * b[0]
    for ai, bi in zip(a[1:], b[1:], strict=True):  # over the 2 or 3 coordinates
        out += ai * bi
    return out


def _cross(
    a: tuple[NDArray[np.float64], ...], b: tuple[NDArray[np.float64], ...]
) -> tuple[NDArray[np.float64], ...]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])


def metrics(p: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """All metrics of quads with corners ``p`` (M, 4, d), vectorized over the quads.

    The coordinates are split into contiguous (M, 4) arrays, one per axis, so
    every step streams through memory once (twice as fast as (M, 4, d) rows).
    """
    # Relative to each quad's first node: far-off meshes keep their digits.
    c = tuple(np.ascontiguousarray(p[..., i] - p[:, :1, i]) for i in range(p.shape[2]))
    e = tuple(ci[:, _NEXT] - ci for ci in c)  # L_k = P_{k+1} - P_k
    prev = tuple(ei[:, _PREV] for ei in e)  # L_{k-1}
    x1 = tuple(ei[:, 0] - ei[:, 2] for ei in e)  # X_1 = (P_1 - P_0) + (P_2 - P_3)
    x2 = tuple(ei[:, 1] - ei[:, 3] for ei in e)  # X_2 = (P_2 - P_1) + (P_3 - P_0)
    x12 = tuple(-(ei[:, 0] + ei[:, 2]) for ei in e)  # X_12 = (P_0 - P_1) + (P_2 - P_3)
    if len(c) == 2:
        alpha = prev[0] * e[1] - prev[1] * e[0]  # alpha_k = z . (L_{k-1} x L_k)
        sin_area = np.abs(alpha)
    else:
        nk = _cross(prev, e)  # corner normals N_k
        nc = _cross(x1, x2)  # centre normal N_c
        nc_len = np.sqrt(_dot(nc, nc))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(nc_len > TINY, 1.0 / nc_len, 0.0)[:, None]  # N_c = 0: alpha_k = 0
        alpha = _dot(nk, tuple(n[:, None] * scale for n in nc))
        sin_area = np.sqrt(_dot(nk, nk))
    ln2 = _dot(e, e)
    ln = np.sqrt(ln2)
    edge_ok = ~(ln < TINY)  # NaN coordinates give NaN metrics, not a degenerate's fallbacks
    corner_ok = edge_ok & edge_ok[:, _PREV]
    all_ok = corner_ok.all(axis=1)

    # The scaled Jacobian: cadquad's one definition, with Verdict's 0 for a zero-length edge.
    sj = scaled_jacobian_of(alpha, ln, degenerate=0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        shape = np.where(all_ok, 2.0 * (alpha / (ln2[:, _PREV] + ln2)).min(axis=1), 0.0)
        shape = np.where(shape < TINY, 0.0, np.minimum(shape, 1.0))  # Verdict clips at 0; NaN stays

        l1, l2 = np.sqrt(_dot(x1, x1)), np.sqrt(_dot(x2, x2))
        axes_ok = ~(np.minimum(l1, l2) < TINY)
        aspect = np.where(axes_ok, np.maximum(l1 / l2, l2 / l1), np.inf)
        skew = np.where(axes_ok, np.abs(_dot(x1, x2)) / (l1 * l2), 0.0)
        taper = np.where(axes_ok, np.sqrt(_dot(x12, x12)) / np.minimum(l1, l2), np.inf)

        d0 = tuple(ci[:, 2] - ci[:, 0] for ci in c)
        d1 = tuple(ci[:, 3] - ci[:, 1] for ci in c)
        d2max = np.maximum(_dot(d0, d0), _dot(d1, d1))
        stretch = np.where(~(d2max < TINY), np.sqrt(2.0 * ln2.min(axis=1) / d2max), np.inf)

    # Corner angle between -L_{k-1} and L_k; atan2 keeps right angles exact and
    # near-flat corners accurate (acos loses half the digits there).
    theta = np.where(corner_ok, np.degrees(np.arctan2(sin_area, -_dot(prev, e))), 0.0)
    negative = (alpha < 0).any(axis=1)
    min_angle = theta.min(axis=1)
    max_angle = theta.max(axis=1)
    max_angle = np.where(negative, 360.0 - max_angle, max_angle)  # Verdict: the reflex corner
    eta = np.where(negative, -1.0, 1.0) * (1.0 - np.abs(90.0 - theta).max(axis=1) / 90.0)
    return {
        "scaled_jacobian": np.clip(sj, -1.0, 1.0),
        "shape": shape,
        "aspect_ratio": aspect,
        "skew": np.minimum(skew, 1.0),
        "taper": taper,
        "stretch": stretch,
        "min_angle": min_angle,
        "max_angle": max_angle,
        "eta": eta,
    }
