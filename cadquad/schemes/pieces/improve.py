"""Step 5 of the pieces mesher, after smoothing: the worst quads raised, many faces at once.

:func:`improve_faces` runs :func:`cadquad.kernels.smoothing.improve_worst` on the
triangulated band of every face in one call, so its rounds are paid once, not once per
face; the lattice cells taken as they are, and the faces' boundaries, stay.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels import topology
from cadquad.kernels.smoothing import improve_worst
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["improve_faces"]


def improve_faces(faces: list[FaceMesh], size: float | NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Each face's points after :func:`~cadquad.kernels.smoothing.improve_worst` on its band, all
    faces in one call (so its rounds are paid once, not once per face). The band's
    own boundary (the face's boundary, and where the band meets the lattice cells)
    stays put. A face meshed as another's turned (:attr:`FaceMesh.turned`), that face among
    ``faces``, gets that face's points as raised, turned onto it. ``size``: the longest edge allowed, one number, or one per band quad of
    the faces in turn (a graded size,
    :func:`~cadquad.schemes.pieces.loops.band_edge_caps`). A face without a band gets its
    own ``points`` back, not a copy (nothing of it moves)."""
    out = [f.points for f in faces]  # a face without a band: its own points, unchanged
    # A face meshed as another's turned (cadquad.schemes.pieces.reuse) whose source is
    # here takes the source's nodes as raised, turned: the same worst quads, not another
    # search's, which may end lower.
    index = {id(f): k for k, f in enumerate(faces)}
    like = {
        k: index[id(f.turned.source)]
        for k, f in enumerate(faces)
        if f.turned is not None and id(f.turned.source) in index and len(f.band) and np.ndim(size) == 0
    }  # (a graded size's caps run face by face: such faces are never turned copies)
    work = [k for k, f in enumerate(faces) if len(f.band) and k not in like]
    if not work:
        return out
    for k in work:
        out[k] = out[k].copy()
    pts, quads, group, nodes_of = [], [], [], []
    offset = 0
    for k in work:
        f = faces[k]
        nodes, local = np.unique(f.quads[f.band], return_inverse=True)
        pts.append(f.points[nodes])
        quads.append(local.reshape(-1, 4) + offset)
        group.append(np.full(len(f.band), k))
        nodes_of.append(nodes)
        offset += len(nodes)
    band_points, band_quads = np.concatenate(pts), np.concatenate(quads).astype(np.int64)
    free = np.ones(offset, dtype=bool)
    free[topology.boundary_edges(band_quads, offset).ravel()] = False
    moved = improve_worst(band_points, band_quads, free, max_edge=size, group=np.concatenate(group))
    for k, nodes, lo in zip(work, nodes_of, np.cumsum([0] + [len(n) for n in nodes_of])[:-1], strict=True):
        out[k][nodes] = moved[lo : lo + len(nodes)]
    for k, j in like.items():  # a loop over faces
        out[k] = faces[k].turned.points(out[j])
    return out
