"""Triangle formats: PLY, STL, glTF binary (``.glb``) and glTF (``.gltf``).

All four write the triangulated view of :func:`cadquad._trimesh.to_trimesh`:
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
1): the view of a second-order mesh (:func:`~cadquad._trimesh.to_trimesh`
takes one) has its corner quads only. The trimesh writers are always told
the file type: the registry writes into a temporary ``*.part`` file, whose
suffix says nothing.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from cadquad._trimesh import lift, split_quads, to_trimesh
from cadquad.errors import FormatError
from cadquad.formats import Format, register

if TYPE_CHECKING:
    import trimesh

    from cadquad._mesh import QuadMesh

__all__ = ["write_ply", "write_stl", "write_glb", "write_gltf"]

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
