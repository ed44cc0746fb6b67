"""``scheme="mapped"``, assembled: the chosen layout's grid made the polygon's mesh.

The grid (:mod:`~cadquad.schemes.mapped.grid`) is built about the centre of the
polygon's bounding box (precision far from the origin), moved back, its boundary
cut into the polygon's sides by topology, and the vertices put exactly where the
user gave them.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from cadquad._base import memory
from cadquad.domains.polygon import DEFAULT_INTERIOR_POINT, Domain, resolve_interior_point
from cadquad.errors import MeshTooLargeError
from cadquad.quadmesh import MeshInfo, QuadMesh
from cadquad.schemes.mapped.grid import LayoutTooFine, mapped_mesh

__all__ = ["mesh_mapped", "MappedTooFine", "NoMappedLayout", "DEFAULT_DIVISIONS_MAPPED"]

#: The divisions of ``scheme="mapped"`` when neither ``divisions`` nor ``size`` is
#: given: its patches are larger than the paper's subregions, so eight per patch side.
DEFAULT_DIVISIONS_MAPPED = 8


class MappedTooFine(Exception):
    """The mapped layout would need more than the caller's ``max_quads`` quads (a very
    short side); the caller's fallback decides what meshes the polygon instead. ``args``:
    those quads, and (from the layout search) the fewest of a layout a larger cap could let win."""


class NoMappedLayout(Exception):
    """No mapped layout gives strictly convex quads covering the polygon once (extreme
    slivers); the caller's fallback decides what meshes the polygon instead."""


def mesh_mapped(
    dom: Domain,
    *,
    divisions: int | None = None,
    size: float | None = None,
    interior_point: Any = None,
    numbering: str = "default",
    choice: dict[str, int] | None = None,
    max_quads: float | None = None,
) -> QuadMesh:
    """The mapped mesh of a validated convex polygon, unsmoothed (:func:`cadquad.mesh`
    smooths it).

    ``divisions``: every patch side into that many parts (default
    :data:`DEFAULT_DIVISIONS_MAPPED` when no ``size`` is given either); ``size``: no
    patch side piece longer than that (the grid may stretch an edge a little; the caller
    tightens). ``interior_point``: the kites' centre (default the centroid, and the
    inscribed circle's centre is tried too). ``choice`` remembers the chosen layout
    between calls for the same polygon. ``numbering`` must be ``"default"`` (checked by
    the caller).

    Raises
    ------
    MappedTooFine
        The layout would need more than ``max_quads`` quads (checked on the layout's
        counts, before anything is built).
    NoMappedLayout
        No layout gives strictly convex quads that cover the polygon once.
    MeshTooLargeError
        The mesh would not fit in memory, or ``size`` asks for far too many elements.

    Examples
    --------
    >>> from cadquad.domains.polygon import as_domain
    >>> m = mesh_mapped(as_domain([(0, 0), (2, 0), (2, 1), (0, 1)]), divisions=4)
    >>> len(m.quads), m.scheme, sorted(m.point_sets)
    (16, 'mapped', ['side_0', 'side_1', 'side_2', 'side_3'])
    """
    v = dom.vertices
    origin = 0.5 * (v.min(axis=0) + v.max(axis=0))
    local = v - origin
    ip = resolve_interior_point(dom, DEFAULT_INTERIOR_POINT if interior_point is None else interior_point)
    side = np.hypot(*(np.roll(local, -1, axis=0) - local).T)
    n = DEFAULT_DIVISIONS_MAPPED if divisions is None and size is None else divisions
    h = float(size) if size is not None else float(side.max()) / int(n)
    per_side = math.sqrt(dom.area) / h
    if not math.isfinite(per_side) or per_side > 1e8:
        raise MeshTooLargeError(
            f"size={h!r} asks for about {per_side:.3g} elements across a domain of area {dom.area:.6g}; far too many"
        )
    what = f"h = {h:.3g}" if size is not None else f"n = {n}"

    def budget(n_nodes: int, n_quads: int) -> None:  # the chosen layout's exact counts
        if max_quads is not None and n_quads > max_quads:
            raise MappedTooFine(n_quads)
        memory.check_mesh(n_nodes, n_quads, memory.MAPPED_BYTES_PER_QUAD * n_quads + 64 * n_nodes, what)

    points = [ip - origin]
    if interior_point is None:  # also try the centre of the largest inscribed circle
        points.append(resolve_interior_point(dom, "inscribed") - origin)
    try:
        made = mapped_mesh(
            local, points, h, None if size is not None else int(n), choice, budget=budget, max_quads=max_quads
        )
    except LayoutTooFine as exc:
        raise MappedTooFine(exc.args[0] or max_quads, *exc.args[1:]) from None
    if made is None:  # no structured layout is valid: the caller's fallback decides
        raise NoMappedLayout(f"no mapped layout of the {len(v)}-gon gives strictly convex quads")
    pts, quads, layout, patches, ring = made
    pts = pts + origin
    # Sides: the boundary in order (the grid's boundary nodes from the layout, as
    # topology.boundary_ring finds them: each boundary edge, directed as its
    # counter-clockwise quad holds it, gives the next node), cut at the polygon's vertices
    # (every vertex is a node of a mapped mesh: the nearest boundary node to it).
    k = len(v)
    xb = pts[ring]
    vert_pos = np.argmin(np.hypot(*(xb[:, None, :] - v[None]).transpose(2, 0, 1)), axis=0)
    ring = np.roll(ring, -int(vert_pos[0]))  # start at vertex 0
    vert_pos = (vert_pos - vert_pos[0]) % len(ring)
    point_sets = {}
    edge_sets = {}
    for i in range(k):
        lo, hi = int(vert_pos[i]), int(vert_pos[(i + 1) % k]) or len(ring)
        nodes = np.concatenate([ring, ring[:1]])[lo : hi + 1]
        pts[nodes[0]], pts[nodes[-1]] = v[i], v[(i + 1) % k]  # the vertices exactly as given
        point_sets[dom.side_names[i]] = nodes
        edge_sets[dom.side_names[i]] = np.stack([nodes[:-1], nodes[1:]], axis=1)
    for a in (pts, quads):
        a.flags.writeable = False
    return QuadMesh(
        points=pts,
        quads=quads,
        point_sets=point_sets,
        edge_sets=edge_sets,
        polygon=dom.vertices,
        info=MeshInfo(
            scheme="mapped",
            divisions=None if size is not None else int(n),
            interior_point=ip,
            subregions=tuple(c + origin for c in patches),
            layout=_family(layout),
        ),
    )


def _family(name: str) -> str:
    """A layout's public name: its family (``"kites<125 foot"`` is ``"kites"``,
    ``"ogrid0.7"`` ``"ogrid"``), ``"+transitions"`` kept."""
    family = re.match(r"[a-z]+", name)
    return (family.group() if family else name) + ("+transitions" if name.endswith("+transitions") else "")
