"""Triangle formats: PLY, STL, glTF binary (``.glb``) and glTF (``.gltf``).

The triangulated view of a quad mesh (:func:`to_trimesh`, a ``trimesh.Trimesh``;
:func:`split_quads` needs numpy only, so the CAD export :mod:`cadquad.formats.step`
shares it without importing trimesh), and four formats that write it.
All four write the triangulated view of :func:`to_trimesh`:
the vertices in cadquad's numbering (2-D points at ``z = 0``) and quad ``i``
as triangles ``2 i`` and ``2 i + 1``, cut along its shorter diagonal. None
has a reader: a triangle file says nothing about which triangles made a quad
(read them with ``trimesh.load(path, process=False)``).

- **PLY** is written here, not by trimesh, because trimesh's PLY writer
  stores coordinates as float32; this one writes ``double`` coordinates, so
  they survive exactly, and adds an ``int quad`` face property carrying the
  triangle-to-quad map. ``encoding="binary"`` (little endian, the default) or
  ``"ascii"``. Needs numpy only.
- **STL** (binary) keeps no shared vertices and, by the format, float32
  coordinates; written by trimesh.
- **GLB** and **glTF** store float32 positions (the glTF 2.0 spec allows no
  other type for ``POSITION``) and 32-bit indices; written by trimesh. A
  ``.gltf`` normally points to separate ``.bin`` buffers; here the buffers are
  embedded as base64 ``data:`` URIs, so the ``.gltf`` is one self-contained
  file (about a third larger than the ``.glb``).

Like OBJ, the formats are registered for linear meshes only (``max_order``
1): the view of a second-order mesh (:func:`to_trimesh`
takes one) has its corner quads only. The trimesh writers are always told
the file type: the registry writes into a temporary ``*.part`` file, whose
suffix says nothing.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base.optional import require
from cadquad.errors import FormatError
from cadquad.formats import Format, register

if TYPE_CHECKING:
    import trimesh

    from cadquad.quadmesh import QuadMesh

__all__ = ["to_trimesh", "split_quads", "lift", "write_ply", "write_stl", "write_glb", "write_gltf"]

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


_PLY_HEADER = (
    "ply\n"
    "format {encoding} 1.0\n"
    "comment cadquad: {quads} quads as {faces} triangles; face property quad = source quad\n"
    "element vertex {vertices}\n"
    "property double x\n"
    "property double y\n"
    "property double z\n"
    "element face {faces}\n"
    "property list uchar int vertex_indices\n"
    "property int quad\n"
    "end_header\n"
)
_PLY_FACE = np.dtype([("n", "u1"), ("vertex_indices", "<i4", (3,)), ("quad", "<i4")])


def write_ply(mesh: QuadMesh, path: str | os.PathLike[str], *, encoding: str = "binary") -> None:
    """Write the triangulated view of ``mesh`` as PLY with double coordinates.

    Parameters
    ----------
    mesh : QuadMesh
    path : path
        The file to write.
    encoding : {"binary", "ascii"}
        ``binary_little_endian`` or ``ascii`` PLY. ASCII coordinates are the
        shortest decimals that read back as the same floats, so they round-trip
        exactly too.

    Raises
    ------
    FormatError
        For an unknown encoding, or more nodes or quads than a PLY ``int`` holds.
    """
    if encoding not in ("binary", "ascii"):
        raise FormatError(f"unknown PLY encoding {encoding!r}; choose one of: ascii, binary")
    p = lift(mesh.points)
    triangles, quad_of_face = split_quads(mesh.points, mesh.quads)
    if max(len(p), len(quad_of_face)) > np.iinfo(np.int32).max:
        raise FormatError(f"{len(p)} nodes and {len(quad_of_face)} triangles do not fit PLY int indices")
    header = _PLY_HEADER.format(
        encoding="binary_little_endian" if encoding == "binary" else "ascii",
        quads=len(mesh.quads),
        vertices=len(p),
        faces=len(triangles),
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        if encoding == "binary":
            faces = np.empty(len(triangles), dtype=_PLY_FACE)
            faces["n"] = 3
            faces["vertex_indices"] = triangles
            faces["quad"] = quad_of_face
            f.write(p.astype("<f8").tobytes())
            f.write(faces.tobytes())
        else:
            from cadquad.formats._ascii import write_table  # shortest decimals that read back exactly

            write_table(f, b"", [p[:, 0], p[:, 1], p[:, 2]])
            write_table(f, b"3 ", [triangles[:, 0], triangles[:, 1], triangles[:, 2], quad_of_face])


def _view(mesh: QuadMesh) -> trimesh.Trimesh:
    tm = to_trimesh(mesh)
    # The map is implicit in the face order (faces 2 i and 2 i + 1 come from quad
    # i); left in, trimesh would copy it into glTF's JSON "extras" as a long list.
    tm.metadata.pop("quad_of_face", None)
    return tm


def write_stl(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    """Write the triangulated view of ``mesh`` as binary STL (float32, no shared vertices)."""
    tm = _view(mesh)
    with open(path, "wb") as f:
        tm.export(f, file_type="stl")


def write_glb(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    """Write the triangulated view of ``mesh`` as binary glTF 2.0 (float32 positions)."""
    tm = _view(mesh)
    with open(path, "wb") as f:
        tm.export(f, file_type="glb")


def write_gltf(mesh: QuadMesh, path: str | os.PathLike[str]) -> None:
    """Write the triangulated view of ``mesh`` as one self-contained glTF 2.0 JSON file.

    The buffers are embedded as base64 ``data:`` URIs (trimesh's
    ``embed_buffers=True``). trimesh returns the files of a glTF as a dict of
    name to bytes and, given a path, writes them next to it by its own name
    rather than through an open file, so the one file is written here.
    """
    files = _view(mesh).export(file_type="gltf", embed_buffers=True)
    if not isinstance(files, dict) or len(files) != 1:
        names = sorted(files) if isinstance(files, dict) else type(files).__name__
        raise FormatError(f"expected trimesh to embed the glTF buffers in one file, got {names}")
    (data,) = files.values()
    with open(path, "wb") as f:
        f.write(data)


register(
    Format(
        "ply", (".ply",), write_ply, None, "PLY triangles, double coordinates, face property quad (no reader)"
    )
)
register(Format("stl", (".stl",), write_stl, None, "binary STL triangles, float32 (no reader)"))
register(Format("glb", (".glb",), write_glb, None, "binary glTF 2.0 triangles, float32 (no reader)"))
register(
    Format("gltf", (".gltf",), write_gltf, None, "glTF 2.0 triangles, embedded buffers, float32 (no reader)")
)
