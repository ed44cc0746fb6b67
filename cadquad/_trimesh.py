"""A triangulated view of a :class:`~cadquad.QuadMesh` as a :class:`trimesh.Trimesh`.

Each quad ``i`` becomes the two triangles ``2 i`` and ``2 i + 1``, cut along
its shorter diagonal (see :func:`split_quads`). The split itself needs numpy
only, so the CAD export (:mod:`cadquad.formats.step`) shares it without
importing trimesh.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base.optional import require

if TYPE_CHECKING:
    import trimesh

    from cadquad._mesh import QuadMesh

__all__ = ["to_trimesh", "split_quads", "lift"]

# Corner triples of the two triangles of a quad (0, 1, 2, 3), cut along 0-2 or
# along 1-3; both keep the quad's counter-clockwise winding.
_CUT_02 = np.array([0, 1, 2, 0, 2, 3])
_CUT_13 = np.array([1, 2, 3, 1, 3, 0])


def lift(points: ArrayLike) -> NDArray[np.float64]:
    """Return ``points`` as (N, 3) float64, 2-D points lifted to ``z = 0``.

    Examples
    --------
    >>> lift([[1.0, 2.0]]).tolist()
    [[1.0, 2.0, 0.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 2 and p.shape[1] == 2:
        return np.column_stack([p, np.zeros(len(p))])
    return np.ascontiguousarray(p)


def split_quads(points: ArrayLike, quads: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Split every quad into two triangles along its shorter diagonal.

    Quad ``(a, b, c, d)`` becomes ``(a, b, c), (a, c, d)`` when its diagonal
    ``a-c`` is no longer than ``b-d`` (ties cut along ``a-c``), else
    ``(b, c, d), (b, d, a)``. Either way the triangles keep the quad's winding,
    and for a planar convex quad their areas sum to the quad's. The shorter
    diagonal gives the better-shaped pair and, for a non-planar quad of a 3-D
    mesh, the flatter fold.

    Parameters
    ----------
    points : (N, 2) or (N, 3) float64
        Node coordinates.
    quads : (M, 4) int64
        Node indices of each quad.

    Returns
    -------
    triangles : (2 M, 3) int64
        Triangle ``2 i`` and ``2 i + 1`` come from quad ``i``.
    quad_of_face : (2 M,) int64
        The quad each triangle comes from, ``[0, 0, 1, 1, ...]``.

    Examples
    --------
    >>> tri, qof = split_quads([[0, 0], [2, 0], [3, 1], [0, 1]], [[0, 1, 2, 3]])
    >>> tri.tolist(), qof.tolist()
    ([[1, 2, 3], [1, 3, 0]], [0, 0])
    """
    p = np.asarray(points, dtype=np.float64)
    q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    c = p[q]
    d02 = ((c[:, 2] - c[:, 0]) ** 2).sum(axis=1)
    d13 = ((c[:, 3] - c[:, 1]) ** 2).sum(axis=1)
    local = np.where((d13 < d02)[:, None], _CUT_13, _CUT_02)
    triangles = np.take_along_axis(q, local, axis=1).reshape(-1, 3)
    return triangles, np.repeat(np.arange(len(q), dtype=np.int64), 2)


def to_trimesh(mesh: QuadMesh) -> trimesh.Trimesh:
    """A triangulated *view* of ``mesh`` as a :class:`trimesh.Trimesh`.

    This is a derived picture of the quad mesh for trimesh's tools (display,
    ray casts, exports to triangle formats), not a second mesh to edit:
    changing it does not change ``mesh``, and there is no way back to quads
    other than through the map below.

    - Vertices are ``mesh.points`` in cadquad's numbering (built with
      ``process=False``: nothing merged, reordered or dropped), 2-D points
      lifted to ``z = 0``. For a second-order mesh the corner quads
      (``mesh.quads``) are triangulated; the mid-edge and centre nodes stay
      in the vertex list, unused by any face.
    - Quad ``i`` becomes faces ``2 i`` and ``2 i + 1``, cut along its shorter
      diagonal (:func:`split_quads`), wound like the quad: a 2-D
      counter-clockwise mesh has all face normals ``+z``.
    - ``tm.metadata["quad_of_face"]`` is the (2 M,) int64 map from faces back to
      quads: face ``f`` comes from quad ``quad_of_face[f]``.

    Parameters
    ----------
    mesh : QuadMesh

    Returns
    -------
    trimesh.Trimesh
        With ``len(mesh.points)`` vertices and ``2 * len(mesh.quads)`` faces.

    Raises
    ------
    MissingDependencyError
        If trimesh is not installed (extra ``export``).

    Examples
    --------
    >>> import cadquad
    >>> from cadquad._trimesh import to_trimesh
    >>> m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
    >>> tm = to_trimesh(m)
    >>> tm.faces.shape, tm.metadata["quad_of_face"][:4].tolist()
    ((192, 3), [0, 0, 1, 1])
    >>> bool(abs(tm.area - m.area) < 1e-12 * m.area), bool((tm.face_normals[:, 2] > 0).all())
    (True, True)
    """
    tmod = require("trimesh", "a triangulated view of a quad mesh")
    triangles, quad_of_face = split_quads(mesh.points, mesh.quads)
    return tmod.Trimesh(
        vertices=lift(mesh.points),
        faces=triangles,
        process=False,
        validate=False,
        metadata={"quad_of_face": quad_of_face},
    )
