"""The paper's schemes, assembled: a convex polygon decomposed, refined, split and numbered.

The pipeline of Rathod et al. for ``scheme="quads"`` and ``"fan"``: the subregions
around the interior point (:mod:`~cadquad.schemes.paper.decompose`), every side divided
into ``n`` parts and every six-node triangle split into three quads
(:mod:`~cadquad.schemes.paper.refine`), the side sets named after the user's sides.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cadquad._base import memory
from cadquad._base.tolerance import TOL
from cadquad.domains.polygon import DEFAULT_INTERIOR_POINT, Domain, resolve_interior_point
from cadquad.errors import DegenerateDomainError, MeshTooLargeError, ParameterError
from cadquad.kernels.geometry import corner_cross, edge_lengths
from cadquad.quadmesh import MeshInfo, QuadMesh
from cadquad.schemes.paper.decompose import decompose
from cadquad.schemes.paper.refine import plan_counts, refine, refine_paper_quad

__all__ = ["mesh_paper", "divisions_for_size", "estimate_bytes", "DEFAULT_DIVISIONS"]

#: Divisions used when neither ``divisions`` nor ``size`` is given: the paper's
#: most shown refinement (n = 4), small enough to read node numbers in a picture.
DEFAULT_DIVISIONS = 4


def mesh_paper(
    dom: Domain,
    *,
    divisions: int | None = None,
    size: float | None = None,
    interior_point: Any = None,
    numbering: str = "default",
    scheme: str = "quads",
) -> QuadMesh:
    """The paper's mesh of a validated convex polygon: ``scheme="quads"`` (Figs 7-8) or
    ``"fan"`` (Programs 4-5); decomposed (:mod:`~cadquad.schemes.paper.decompose`),
    refined and split (:mod:`~cadquad.schemes.paper.refine`), numbered.

    ``divisions`` and ``size`` are checked by :func:`cadquad.mesh` (give one, or neither
    for :data:`DEFAULT_DIVISIONS`); ``interior_point`` is a point or a method name
    (default :data:`~cadquad.domains.polygon.DEFAULT_INTERIOR_POINT` where the scheme needs one);
    ``numbering="paper"`` numbers a single quadrilateral as the paper does.

    Examples
    --------
    >>> from cadquad.domains.polygon import as_domain
    >>> m = mesh_paper(as_domain([(0, 0), (1, 0), (1, 1), (0, 1)]), divisions=2)
    >>> len(m.quads), m.scheme, m.interior_point is None
    (6, 'quads', True)
    """
    k = len(dom.vertices)

    needs_point = not (k == 3 or (k == 4 and scheme == "quads"))
    ip = None
    if interior_point is not None or needs_point:
        ip = resolve_interior_point(dom, DEFAULT_INTERIOR_POINT if interior_point is None else interior_point)
    if numbering == "paper" and (k != 4 or scheme != "quads" or ip is not None):
        raise ParameterError(
            "numbering='paper' is the paper's numbering of a single quadrilateral "
            f"(Fig. 3c, eq. (5)); this domain has {k} sides"
            + (" and an interior point" if ip is not None and k == 4 else "")
            + f" under scheme {scheme!r}"
        )

    # Work about the centre of the bounding box: keeps precision far from the origin.
    origin = 0.5 * (dom.vertices.min(axis=0) + dom.vertices.max(axis=0))
    local = dom.vertices - origin
    plan = decompose(local, scheme, None if ip is None else ip - origin)
    if numbering == "paper":
        plan = type(plan)(plan.corners, plan.triangles[:0], ((0, 1, 2, 3),), None)
        tris_for_size = np.array([[0, 1, 3], [2, 3, 1]])
    else:
        tris_for_size = plan.triangles
    n = (
        divisions
        if divisions is not None
        else (
            divisions_for_size(plan.corners, tris_for_size, size) if size is not None else DEFAULT_DIVISIONS
        )
    )
    n = int(n)
    _refuse_flat(plan.corners, tris_for_size, dom, scheme, n)
    n_nodes, n_quads, n_t6 = plan_counts(len(plan.corners), tris_for_size, n)
    if numbering == "paper":
        n_nodes, n_quads, n_t6 = (n + 1) ** 2 + n * n // 2, 3 * n * n // 2, n * n // 2
    memory.check_mesh(n_nodes, n_quads, estimate_bytes(n_nodes, n_quads, n_t6, n), f"n = {n}")

    sides = [(i, (i + 1) % k) for i in range(k)]
    if numbering == "paper":
        ref = refine_paper_quad(plan.corners, n)
    else:
        ref = refine(plan.corners, plan.triangles, n, sides)
    points = ref.points
    points += origin
    points[:k] = dom.vertices  # corners exactly as given (Program 1's nodes 1-4 too)
    if ip is not None and numbering != "paper":
        points[k] = ip
    point_sets = dict(zip(dom.side_names, ref.side_nodes, strict=True))
    edge_sets = {name: np.stack([s[:-1], s[1:]], axis=1) for name, s in point_sets.items()}
    for a in (points, ref.quads, ref.triangles6):
        a.flags.writeable = False
    return QuadMesh(
        points=points,
        quads=ref.quads,
        triangles6=ref.triangles6,
        point_sets=point_sets,
        edge_sets=edge_sets,
        polygon=dom.vertices,
        info=MeshInfo(
            scheme=scheme,
            divisions=n,
            numbering=numbering,
            interior_point=ip,
            subregions=tuple(plan.corners[list(s)] + origin for s in plan.subregions),
        ),
    )


def divisions_for_size(corners: np.ndarray, triangles: np.ndarray, size: float) -> int:
    """Smallest even n with no quad edge longer than ``size``.

    The six-node triangles of a subregion triangle are similar copies scaled by
    ``2/n``; their quads' edges are half-sides (``side / n``) and centroid-midpoint
    segments (``median / (1.5 n)``, always shorter than the longest side / n). So
    the longest quad edge is exactly ``L / n``, ``L`` the longest subregion edge.
    """
    t = corners[triangles]
    e = t - np.roll(t, -1, axis=1)
    longest = float(np.hypot(e[..., 0], e[..., 1]).max())
    ratio = longest / float(size)
    if not math.isfinite(ratio) or ratio > 1e15:
        raise MeshTooLargeError(
            f"size={size!r} asks for about {ratio:.3g} divisions of the longest subregion edge "
            f"({longest:.6g}); far too many"
        )
    n = max(2, 2 * math.ceil(ratio / 2))
    if n > 2 and longest / (n - 2) <= size * (1 + TOL.exact):
        n -= 2  # ceil overshot by rounding
    return n


def estimate_bytes(n_nodes: int, n_quads: int, n_t6: int, n: int) -> int:
    """Peak memory of a refinement: the outputs plus one subregion's index template."""
    outputs = 16 * n_nodes + 32 * n_quads + 56 * n_t6
    template = 120 * (n + 1) ** 2  # rr lookup, index templates and their temporaries
    return outputs + template


def _refuse_flat(corners: np.ndarray, triangles: np.ndarray, dom: Domain, scheme: str, n: int) -> None:
    """Refuse a decomposition whose quads would have a flat corner, before refining.

    Every six-node triangle of a subregion triangle is a similar copy of it, split the
    same way into three quads (corner, two mid-edge nodes, centroid), so the quads of the
    refined mesh have the corner angles of the three quads of each subregion triangle:
    one with a corner whose sine is under ``TOL.corner_sine`` (a sliver triangle, from a
    side far shorter than the polygon) would give a mesh that ``validate()`` refuses.
    """
    t = corners[triangles]  # (T, 3, 2): A, B, C
    mid = 0.5 * (t + np.roll(t, -1, axis=1))  # AB, BC, CA
    g = np.broadcast_to(t.mean(axis=1, keepdims=True), t.shape)
    xy = np.stack([t, mid, g, np.roll(mid, 1, axis=1)], axis=2).reshape(-1, 4, 2)
    cross = corner_cross(xy - xy[:, :1])
    lengths = edge_lengths(xy)
    sine = np.abs(cross) / np.maximum(np.roll(lengths, 1, axis=1) * lengths, TOL.divisor)
    worst = float(np.where(cross > 0, sine, -1.0).min())
    # The refined quads are these scaled by 2 / n: far from the origin, one a few ulps long
    # has corners float64's rounding flips (a polygon 15 ulps across 4e7 out).
    ulp = float(np.finfo(np.float64).eps) * float(np.abs(dom.vertices).max())
    shortest = float(lengths.min()) * 2.0 / n
    if shortest < TOL.element_ulps * ulp:
        raise DegenerateDomainError(
            f"scheme {scheme!r}: its quads would be {shortest:.3g} long at n = {n}, under {TOL.element_ulps:g} "
            f"ulps of float64 this far from the origin ({ulp:.3g} at {np.abs(dom.vertices).max():.3g}), where "
            "rounding flips their corners; move the polygon nearer the origin, or use fewer divisions"
        )
    if worst >= TOL.corner_sine:
        return
    side = np.hypot(*(np.roll(dom.vertices, -1, axis=0) - dom.vertices).T)
    i = int(np.argmin(side))
    across = float(np.hypot(*np.ptp(dom.vertices, axis=0)))
    raise DegenerateDomainError(
        f"scheme {scheme!r} cannot mesh this polygon: a subregion triangle is a sliver, its quads "
        f"would have a corner of sine {max(worst, 0.0):.3g} (under {TOL.corner_sine:g}); the shortest "
        f"side, {dom.side_names[i]}, is {side[i]:.3g} long, {side[i] / across:.3g} of the polygon's "
        f"{across:.3g} across (drop a near-duplicate vertex, or use scheme='mapped' or 'pieces')"
    )
