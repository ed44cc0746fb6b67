"""``conform=True``: an assembly of touching solids imprinted, then meshed as one.

Solids that touch without sharing topology (a STEP assembly) are meshed solid by solid
by default, their nodes coinciding where they touch. :func:`mesh_conformed` first makes
them share it: OpenCascade's general fuse (``BOPAlgo_Builder``) splits every face and
edge where another solid's touch it and merges the coincident pieces, so a face two
solids touch along becomes one face of both. The result is meshed once
(:func:`cadquad.cad.mesh_topology`): coincident faces and edges carry the same nodes,
and the whole assembly conforms.

The sets keep naming the original faces, edges and solids, by the fuse's history
(``Modified``): ``face_i`` holds the quads of every piece of the original face ``i`` (a
shared piece is in the sets of both faces, and of both solids), ``edge_j`` the pieces of
the original edge ``j`` chained in its own direction, ``solid_k`` the quads and nodes
of the original solid ``k``. A shared piece's quads face out of one of its solids;
:meth:`cadquad.QuadMesh.validate` checks orientation solid by solid.

The fuse runs without its glue option (which assumes the solids only touch) and with
no fuzzy value: faces coincide within the tolerances the shapes carry (a STEP file's
1e-7, say), nothing is moved further. Solids that overlap (a common volume) are refused.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cadquad.cad.faces import _check_scheme, mesh_topology
from cadquad.cad.occ import _edges, _entities, _ocp, _xyz, load_shape
from cadquad.cad.occ_topology import mesh_shape, topology
from cadquad.cad.topology import FaceNotMeshedWarning, NonPlanarFaceWarning
from cadquad.errors import CadquadError, DomainError, InvalidMeshError
from cadquad.quadmesh import QuadMesh, repeated_set_members

__all__ = ["mesh_conformed", "imprint"]


@dataclass(frozen=True)
class Imprint:
    """An assembly imprinted by the general fuse, and where each original entity went.

    Attributes
    ----------
    shape : TopoDS_Shape
        The fused compound: its solids share the faces and edges where they touch.
    faces, edges : tuple of tuple of int
        For each original face (edge), in build123d's order, the indices of its pieces
        among the fused shape's faces (edges), in that order.
    solids : tuple of int
        For each original solid, the index of its image among the fused shape's solids.
    turned : tuple of tuple of bool
        For each original face's pieces: whether the piece, as the fused shape lists it,
        faces the other way from the original face (into its solid).
    """

    shape: Any
    faces: tuple[tuple[int, ...], ...]
    edges: tuple[tuple[int, ...], ...]
    solids: tuple[int, ...]
    turned: tuple[tuple[bool, ...], ...]


def mesh_conformed(
    obj: Any,
    *,
    size: float | None = None,
    scheme: str = "pieces",
    smooth: bool | str = True,
    strict: bool = False,
    tolerance: float | None = None,
    layers: int = 0,
) -> QuadMesh:
    """Mesh a CAD shape's planar faces with touching solids made to conform.

    Parameters
    ----------
    obj : build123d or OCP shape, or path
        See :func:`cadquad.cad.load_shape`. A shape of fewer than two solids is meshed
        as :func:`cadquad.cad.mesh_shape` meshes it: the same mesh.
    size, scheme, smooth, strict, tolerance, layers
        See :func:`cadquad.cad.mesh_topology`.

    Returns
    -------
    QuadMesh
        As :func:`cadquad.cad.mesh_shape`'s, with ``cad.conformed`` true: no two nodes
        coincide, every mesh edge where solids touch is in the quads of both.

    Raises
    ------
    DomainError
        The solids overlap, or OpenCascade's general fuse fails on them.

    Examples
    --------
    >>> import build123d as bd
    >>> pair = bd.Compound([bd.Box(2, 2, 1), bd.Pos(0.5, 0, 1) * bd.Box(2, 2, 1)])
    >>> m = mesh_conformed(pair, size=0.5)
    >>> m.cad.conformed, m.cad.bodies, len(m.cad.faces)
    (True, 2, 12)
    """
    from OCP.TopAbs import TopAbs_SOLID

    _check_scheme(scheme)
    shape = load_shape(obj)
    opts = {
        "size": size,
        "scheme": scheme,
        "smooth": smooth,
        "strict": strict,
        "tolerance": tolerance,
        "layers": layers,
    }
    if len(_entities(shape, TopAbs_SOLID)) < 2:
        return mesh_shape(shape, **opts)  # nothing to imprint
    imp = imprint(shape)
    topo, rename = topology(imp.shape), _renamer(imp)
    owners: dict[int, list[int]] = {}  # the original faces each piece is part of
    for i, pieces in enumerate(imp.faces):  # a loop over CAD faces
        for p in pieces:
            owners.setdefault(p, []).append(i)
    why: dict[int, str] = {}  # the original faces left out, and why
    chosen: list[int] | None = None  # the pieces to mesh (None: all)
    others: dict[str, type[Warning]] = {}
    for _ in range(len(topo.faces)):  # a loop over meshing attempts: each one leaves out more
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                fused = mesh_topology(topo, faces=chosen, **opts)
            except CadquadError as exc:  # the pieces' names are the fused shape's: say the originals'
                raise type(exc)(rename(str(exc))) from None
        others.update({rename(str(w.message)): w.category for w in caught if not _ours(w.category)})
        lost = {int(re.match(r"face_(\d+)", f)[1]): f for f in fused.cad.failed}
        for p, reason in lost.items():  # a loop over failed pieces
            for i in owners.get(p, []):
                whole = imp.faces[i] == (p,)
                text = reason.split(": ", 1)[-1]
                why.setdefault(
                    i, f"face_{i}: " + (text if whole else f"left out whole, a part of it: {text}")
                )
        # Never half a face: a piece of only left-out faces goes too (a shared one stays
        # while a face holding it is whole), and the rest is meshed again.
        drop = {p for p, of in owners.items() if p in lost or all(i in why for i in of)}
        if not drop - set(lost):
            break
        chosen = [p for p in range(len(topo.faces)) if p not in drop]
        if not chosen:
            raise DomainError("no face of the assembly could be meshed: " + "; ".join(why.values()))
    skipped = {i: f"face_{i} ({topo.faces[imp.faces[i][0]].kind})" for i in _skipped(fused, imp)}
    planar = [i for i, pieces in enumerate(imp.faces) if pieces and i not in skipped]
    if skipped:  # as the solid-by-solid mesher says it, naming the original faces
        msg = f"{len(skipped)} non-planar face(s) not meshed: {', '.join(skipped.values())}"
        warnings.warn(msg, NonPlanarFaceWarning, stacklevel=3)
    failed = tuple(why[i] for i in sorted(why))
    if failed:
        warnings.warn(
            f"{len(failed)} of {len(planar)} planar face(s) not meshed (the others are): "
            + "; ".join(failed),
            FaceNotMeshedWarning,
            stacklevel=3,
        )
    for text, category in others.items():  # any other warning, once, naming the original faces
        warnings.warn(text, category, stacklevel=3)
    out = _original_sets(fused, imp, shape, tuple(skipped.values()), failed)
    notes = tuple(replace(f, why=rename(f.why)) for f in out.info.fallbacks)  # rows cut short, named
    out = replace(out, info=replace(out.info, fallbacks=notes))
    problems = out._problems() + repeated_set_members(out)
    if problems:  # never hand out a mesh that validate() rejects
        raise InvalidMeshError(
            "the imprinted assembly's mesh is not valid (please report the part); " + "; ".join(problems)
        )
    return out


def _ours(category: type[Warning]) -> bool:
    """The warnings :func:`mesh_conformed` says again itself, naming the original faces."""
    return issubclass(category, (NonPlanarFaceWarning, FaceNotMeshedWarning))


def _skipped(fused: QuadMesh, imp: Imprint) -> list[int]:
    """The original faces with a piece left out as not planar."""
    pieces = {int(re.match(r"face_(\d+)", f)[1]) for f in fused.cad.skipped}
    return [i for i, ps in enumerate(imp.faces) if pieces.intersection(ps)]


def imprint(shape: Any) -> Imprint:
    """The solids of ``shape`` (and its faces outside any solid) split and merged where
    they touch, by OpenCascade's general fuse (``BOPAlgo_Builder``), with the history
    of every original face, edge and solid.

    Raises
    ------
    DomainError
        The fuse fails, or two solids overlap (the fuse splits a solid: a volume common
        to two).
    """
    _ocp()
    from OCP.BOPAlgo import BOPAlgo_Builder, BOPAlgo_GlueOff
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID

    solids = _entities(shape, TopAbs_SOLID)
    in_solid = [{hash(f) for f in _entities(s, TopAbs_FACE)} for s in solids]
    faces = _entities(shape, TopAbs_FACE)
    free = [f for f in faces if not any(hash(f) in s for s in in_solid)]
    builder = BOPAlgo_Builder()
    for s in [*solids, *free]:  # a loop over CAD shapes
        builder.AddArgument(s)
    # No glue: it assumes the arguments only touch, and the full fuse costs little more
    # (0.01-0.15 s on the corpus's assemblies). No fuzzy value: the shapes' own tolerances.
    builder.SetGlue(BOPAlgo_GlueOff)
    builder.SetFuzzyValue(0.0)
    builder.SetRunParallel(False)
    builder.Perform()
    if builder.HasErrors():
        raise DomainError(f"OpenCascade's general fuse could not imprint the {len(solids)} solids")
    fused = builder.Shape()
    out_solids = _entities(fused, TopAbs_SOLID)
    solid_index = {hash(s): r for r, s in enumerate(out_solids)}
    images = []
    for k, s in enumerate(solids):  # a loop over solids
        pieces = _images(builder, s, solid_index)
        if len(pieces) != 1:
            raise DomainError(
                f"solid_{k} overlaps another solid: the fuse splits it into {len(pieces)} solids"
            )
        images.append(pieces[0])
    if len(set(images)) < len(images):
        raise DomainError("two solids occupy the same volume: the fuse makes one solid of them")
    out_faces = _entities(fused, TopAbs_FACE)
    face_index = {hash(f): i for i, f in enumerate(out_faces)}
    edge_index = {hash(e): j for j, e in enumerate(_edges(fused))}
    face_pieces = [_images(builder, f, face_index) for f in faces]
    gone = [i for i, pieces in enumerate(face_pieces) if not pieces]
    if gone:  # nothing is lost silently
        raise DomainError(f"OpenCascade's general fuse lost face_{gone[0]} ({len(gone)} face(s) in all)")
    # How each piece faces in its own solid (or as its free face's piece) against how the
    # fused shape lists it.
    listed = {i: f.Orientation() for i, f in enumerate(out_faces)}
    owner: dict[int, int] = {}
    for k, s in enumerate(solids):  # a loop over solids
        for f in _entities(s, TopAbs_FACE):
            owner[hash(f)] = k
    turned = []
    for f, pieces in zip(faces, face_pieces, strict=True):  # a loop over CAD faces
        k = owner.get(hash(f))
        if k is None:
            within = {face_index[hash(g)]: g.Orientation() for g in _modified(builder, f)}
        else:
            within = {
                face_index[hash(g)]: g.Orientation() for g in _entities(out_solids[images[k]], TopAbs_FACE)
            }
        turned.append(tuple(within.get(i, listed[i]) != listed[i] for i in pieces))
    return Imprint(
        shape=fused,
        faces=tuple(tuple(p) for p in face_pieces),
        edges=tuple(tuple(_images(builder, e, edge_index)) for e in _edges(shape)),
        solids=tuple(images),
        turned=tuple(turned),
    )


def _modified(builder: Any, shape: Any) -> list[Any]:
    """The pieces the fuse made of a shape: its ``Modified`` list, or the shape itself."""
    from OCP.collections import List_TopoDS_Shape

    mod = builder.Modified(shape)
    if not mod.Size():
        return [] if builder.IsDeleted(shape) else [shape]
    # Popped from a copy (the builder's own list is its history): iterating the list from
    # Python costs about 0.5 ms a face, First() a microsecond.
    rest, out = List_TopoDS_Shape(), []
    rest.Assign(mod)
    while not rest.IsEmpty():  # a loop over a CAD shape's pieces
        out.append(rest.First())
        rest.RemoveFirst()
    return out


def _images(builder: Any, shape: Any, index: dict[int, int]) -> list[int]:
    """The indices of a shape's pieces in the fused shape (each once, in order)."""
    return list(dict.fromkeys(index[hash(s)] for s in _modified(builder, shape) if hash(s) in index))


def _renamer(imp: Imprint) -> Any:
    """A function that rewrites ``face_p`` (a piece of the fused shape) in a message as
    the original face(s) it is part of."""
    owners: dict[int, list[int]] = {}
    for i, pieces in enumerate(imp.faces):  # a loop over CAD faces
        for p in pieces:
            owners.setdefault(p, []).append(i)

    def name(match: re.Match[str]) -> str:
        p = int(match.group(1))
        of = owners.get(p, [])
        if len(of) == 1 and imp.faces[of[0]] == (p,):
            return f"face_{of[0]}"
        if len(of) == 1:
            return f"a part of face_{of[0]}"
        return "the part " + " and ".join(f"face_{i}" for i in of) + " share"

    return lambda text: re.sub(r"\bface_(\d+)\b", name, text)


def _original_sets(
    fused: QuadMesh, imp: Imprint, shape: Any, skipped: tuple[str, ...], failed: tuple[str, ...]
) -> QuadMesh:
    """The mesh of the fused shape with its sets and :class:`CadInfo` naming the
    original faces, edges and solids."""
    cad = fused.cad
    meshed = {name: k for k, name in enumerate(cad.faces)}
    cells, points = dict(fused.cell_sets), dict(fused.point_sets)
    new_cells: dict[str, NDArray[np.int64]] = {}
    new_points: dict[str, NDArray[np.int64]] = {}
    faces, rows, turned_rows = [], [], []
    for i, pieces in enumerate(imp.faces):  # a loop over CAD faces
        names = [f"face_{p}" for p in pieces]
        if not names or not all(n in meshed for n in names):
            continue  # not planar (named in skipped) or a piece failed (named in failed)
        new_cells[f"face_{i}"] = np.concatenate([cells[n] for n in names])
        new_points[f"face_{i}"] = np.unique(np.concatenate([points[n] for n in names]))
        faces.append(f"face_{i}")
        rows.append([meshed[n] for n in names])
        turned_rows.append(imp.turned[i])
    areas = np.array([cad.areas[r].sum() for r in rows]).reshape(-1)
    # The face's normal: a piece's, turned back where the fused shape lists it turned.
    normals = np.array(
        [cad.normals[r[0]] * (-1.0 if t[0] else 1.0) for r, t in zip(rows, turned_rows, strict=True)]
    )
    origins = np.array([(cad.origins[r] * cad.areas[r, None]).sum(axis=0) / cad.areas[r].sum() for r in rows])
    schemes = tuple("+".join(sorted({cad.face_schemes[k] for k in r})) for r in rows)
    edge_sets: dict[str, NDArray[np.int64]] = {}
    for j, (edge, pieces) in enumerate(zip(_edges(shape), imp.edges, strict=True)):  # CAD edges
        chained = _chain_edge(fused, [f"edge_{p}" for p in pieces], edge)
        if chained is None:
            continue
        ids, quads = chained
        closed = len(ids) > 2 and ids[0] == ids[-1]
        new_points[f"edge_{j}"] = ids[:-1] if closed else ids
        edge_sets[f"edge_{j}"] = np.stack([ids[:-1], ids[1:]], axis=1)
        new_cells[f"edge_{j}"] = quads
    for k, r in enumerate(imp.solids):  # a loop over solids
        new_cells[f"solid_{k}"] = cells.get(f"solid_{r}", np.zeros(0, dtype=np.int64))
        new_points[f"solid_{k}"] = points.get(f"solid_{r}", np.zeros(0, dtype=np.int64))
    info = replace(
        cad,
        faces=tuple(faces),
        normals=normals.reshape(-1, 3),
        origins=origins.reshape(-1, 3),
        areas=areas,
        area_slack=np.array([cad.area_slack[r].sum() for r in rows]).reshape(-1),
        skipped=skipped,
        failed=failed,
        bodies=len(imp.solids),
        conformed=True,
        face_schemes=schemes,
    )
    return replace(fused, cell_sets=new_cells, point_sets=new_points, edge_sets=edge_sets, cad=info)


def _chain_edge(
    fused: QuadMesh, names: list[str], edge: Any
) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
    """The nodes along an original edge from its pieces' (in the edge's own direction,
    a closed edge's seam node first and last) and the quads with a side on it; None if
    a piece is not meshed."""
    if not names or any(n not in fused.edge_sets for n in names):
        return None
    p = fused.points
    paths = [np.r_[fused.edge_sets[n][:, 0], fused.edge_sets[n][-1, 1]] for n in names]
    quads = np.unique(np.concatenate([fused.cell_sets[n] for n in names]))
    start, tangent = _edge_start(edge)
    ends = np.array([[path[0], path[-1]] for path in paths])
    node = int(ends.ravel()[np.argmin(np.linalg.norm(p[ends] - start, axis=2))])  # at the first vertex
    left = list(range(len(paths)))
    chain = [np.array([node])]
    while left:  # a loop over the edge's pieces
        ways = [(k, paths[k]) for k in left if paths[k][0] == node]
        ways += [(k, paths[k][::-1]) for k in left if paths[k][-1] == node]
        if not ways:
            return None
        # At the first vertex of a closed edge two ways leave it: go the way the edge runs.
        k, path = max(ways, key=lambda w: float(np.dot(p[w[1][1]] - p[node], tangent)))
        chain.append(path[1:])
        node = int(path[-1])
        left.remove(k)
        tangent = np.zeros(3)  # past the first vertex each piece continues the last
    return np.concatenate(chain), quads


def _edge_start(edge: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The first point of an edge and its tangent there, in the edge's own direction
    (its orientation taken into account)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.TopAbs import TopAbs_REVERSED

    curve = BRepAdaptor_Curve(edge)
    backwards = edge.Orientation() == TopAbs_REVERSED
    u = curve.LastParameter() if backwards else curve.FirstParameter()
    point, tangent = gp_Pnt(), gp_Vec()
    curve.D1(u, point, tangent)
    t = np.array(_xyz(tangent), dtype=np.float64)
    return np.array(_xyz(point), dtype=np.float64), -t if backwards else t
