"""Independent checks of every invariant a cadquad mesh must satisfy.

These are written separately from :meth:`QuadMesh.validate` (other algorithms
where possible), so that a bug in one does not hide a bug in the other.
"""

from __future__ import annotations

import math

import numpy as np


def shoelace(poly: np.ndarray) -> float:
    d = np.asarray(poly, dtype=float) - np.asarray(poly, dtype=float)[0]
    terms = d[:, 0] * np.roll(d[:, 1], -1) - np.roll(d[:, 0], -1) * d[:, 1]
    return 0.5 * math.fsum(terms.tolist())


def quad_areas(points: np.ndarray, quads: np.ndarray, ref: np.ndarray) -> np.ndarray:
    p = points[quads] - ref
    x, y = p[..., 0], p[..., 1]
    return 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)


def seg_distance(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((x - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.hypot(*(x - a - t[:, None] * ab).T)


def check_mesh(m, polygon, *, holes: int = 0, area_rtol: float = 1e-12) -> None:
    """Assert every invariant of the core on mesh ``m`` of the convex ``polygon``."""
    poly = np.asarray(polygon, dtype=float)
    if len(poly) > 1 and np.array_equal(poly[0], poly[-1]):
        poly = poly[:-1]
    p, q = m.points, m.quads
    assert p.dtype == np.float64 and p.ndim == 2 and p.shape[1] == 2
    assert q.dtype == np.int64 and q.ndim == 2 and q.shape[1] == 4
    assert not p.flags.writeable and not q.flags.writeable
    n = len(p)
    assert q.min() >= 0 and q.max() < n
    # No unused nodes.
    assert np.all(np.bincount(q.ravel(), minlength=n) > 0)
    # No duplicate nodes: nearest neighbour in sorted x order within a strip is far.
    scale = float(np.hypot(*(poly.max(0) - poly.min(0))))
    _assert_no_coincident(p, 1e-9 * scale)
    # Every quad strictly convex and counter-clockwise.
    xy = p[q] - p[q[:, :1]]  # about each quad's first node: the accurate cross products
    e = np.roll(xy, -1, axis=1) - xy
    cross = np.roll(e, 1, axis=1)[..., 0] * e[..., 1] - np.roll(e, 1, axis=1)[..., 1] * e[..., 0]
    assert np.all(cross > 0), f"{int((cross <= 0).any(axis=1).sum())} quads not strictly convex CCW"
    # Conformity: every edge in one or two quads; each directed edge once.
    directed = q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    assert len(np.unique(directed, axis=0)) == len(directed)
    und, cnt = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert set(np.unique(cnt).tolist()) <= {1, 2}
    boundary = und[cnt == 1]
    # Euler characteristic.
    assert n - len(und) + len(q) == 1 - holes
    # Areas.
    ref = poly[0]
    areas = quad_areas(p, q, ref)
    total = math.fsum(areas.tolist())
    want = abs(shoelace(poly))
    assert abs(total - want) <= area_rtol * want, (total, want)
    # Boundary nodes on the boundary, and the edge sets are exactly the boundary.
    bnodes = np.unique(boundary)
    d = np.min(
        [seg_distance(p[bnodes], poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))], axis=0
    )
    assert d.max() <= 1e-12 * scale * 10, d.max()
    if m.edge_sets:
        listed = np.sort(np.concatenate(list(m.edge_sets.values())), axis=1)
        assert len(listed) == len(boundary)
        assert np.array_equal(np.unique(listed, axis=0), boundary)
    # Each point set lies on one side of the polygon, end to end, in order.
    for name, nodes in m.point_sets.items():
        xy = p[nodes]
        a, b = xy[0], xy[-1]
        assert seg_distance(xy, a, b).max() <= 1e-12 * scale * 10, name
        t = (xy - a) @ (b - a)
        assert np.all(np.diff(t) > 0), name


def _assert_no_coincident(p: np.ndarray, eps: float) -> None:
    # Sorted by x then y (and by y then x), coincident nodes end up adjacent.
    for major, minor in ((0, 1), (1, 0)):
        order = np.lexsort((p[:, minor], np.round(p[:, major] / eps)))
        s = p[order]
        close = np.all(np.abs(s[1:] - s[:-1]) < eps, axis=1)
        assert not close.any(), f"coincident nodes {order[np.flatnonzero(close)[:2]]}"


def quad_count(k: int, n: int, scheme: str, with_point: bool = False) -> tuple[int, int]:
    """(quads, nodes) derived in the README for a k-gon with n divisions."""
    if not with_point and k == 3:
        return 3 * n * n // 4, (n + 1) * (n + 2) // 2 + n * n // 4
    if not with_point and k == 4 and scheme == "quads":
        return 3 * n * n // 2, (n + 1) ** 2 + n * n // 2
    return 3 * k * n * n // 4, 1 + 3 * k * n * n // 4 + k * n // 2


def assert_no_worse_than_the_pieces(m, pieces) -> None:
    """A mapped mesh kept over the too-fine cap (``info.decisions``) against the pieces' mesh
    of the same polygon and size: no more quads, a worst scaled Jacobian at least theirs, a
    mean at most ``KEPT_MEAN`` lower, and the decision's figures those of ``pieces``."""
    from cadquad.api import KEPT_MEAN
    from cadquad.kernels.geometry import scaled_jacobian

    assert m.scheme == "mapped" and pieces.scheme == "pieces"
    a, b = (scaled_jacobian(x.points[x.quads], degenerate=0.0) for x in (m, pieces))
    assert len(m.quads) <= len(pieces.quads)
    assert a.min() >= b.min() - 1e-9 and a.mean() >= b.mean() - KEPT_MEAN
    assert f"against the pieces' {len(pieces.quads)}, {b.min():.4f} / {b.mean():.4f}" in m.info.decisions[0]
