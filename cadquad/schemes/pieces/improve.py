"""Step 5 of the pieces mesher, after smoothing: the worst quads raised, many faces at once.

:func:`improve_faces` runs :func:`cadquad.kernels.smoothing.improve_worst` on the
triangulated band of every face in one call, so its rounds are paid once, not once per
face; the lattice cells taken as they are, and the faces' boundaries, stay.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cadquad.kernels import topology
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.smoothing import improve_worst
from cadquad.schemes.pieces.values import FaceMesh

__all__ = ["improve_faces"]


def improve_faces(faces: list[FaceMesh], size: float | NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Each face's points after :func:`~cadquad.kernels.smoothing.improve_worst` on its band, all
    faces in one call (so its rounds are paid once, not once per face). The band's
    own boundary (the face's boundary, and where the band meets the lattice cells)
    stays put. Faces meshed as one face's turned (:attr:`FaceMesh.turned`) end with the best
    of their searches, turned onto each (:func:`_best_of_turned`). ``size``: the longest edge allowed, one number, or one per band quad of
    the faces in turn (a graded size,
    :func:`~cadquad.schemes.pieces.loops.band_edge_caps`). A face without a band gets its
    own ``points`` back, not a copy (nothing of it moves)."""
    out = [f.points for f in faces]  # a face without a band: its own points, unchanged
    work = [k for k, f in enumerate(faces) if len(f.band)]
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
    _best_of_turned(faces, out)
    return out


def _best_of_turned(faces: list[FaceMesh], out: list[NDArray[np.float64]]) -> None:
    """Faces meshed as one face's turned (:attr:`FaceMesh.turned`, cadquad.schemes.pieces.reuse)
    all take, turned onto each, the raised nodes of the one among them (the source too, if
    in ``faces``) whose worst quad ended highest: their searches started alike, so each
    gets the best of them, not its own, which may end lower. (Each searched still: the
    searches' rounds stop when none of the faces moves, so fewer faces would stop sooner.)"""
    index = {id(f): k for k, f in enumerate(faces)}
    like: dict[int, list[int]] = {}  # a source mesh (by id) -> the faces turned from it
    for k, f in enumerate(faces):  # a loop over faces
        if f.turned is not None and len(f.band):
            like.setdefault(id(f.turned.source), []).append(k)
    for source, copies in like.items():  # a loop over the faces repeated
        j = index.get(source)
        members = copies if j is None else [j, *copies]
        worst = [float(scaled_jacobian(out[k][faces[k].quads[faces[k].band]]).min()) for k in members]
        b = members[int(np.argmax(worst))]  # the first of equals: the source, if it is one
        best = out[b] if b == j else faces[b].turned.back(out[b])  # the source's nodes, so raised
        for k in members:
            if k != b and k != j:
                out[k] = faces[k].turned.points(best)
            elif k == j and b != j:
                out[k] = best
