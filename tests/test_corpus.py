"""Issue 15 on the CAD corpus: every flat face of every part meshed, conforming and valid.

The parts are ``tests/data/corpus`` (build123d scripts and the STEP / BREP files they
write; see its README). For each part at a coarse size (``h = diagonal / 25``) the test
reads the file with build123d, in the order cadquad names faces and edges, and checks:

- ``cadquad.mesh(path, size=h)`` returns a mesh that ``validate()`` accepts;
- every flat face is meshed: flat within its tolerance (OpenCascade's
  ``GeomLib_IsPlanarSurface``, or control points in one plane), whatever its surface
  type, so flat B-spline faces count;
- conforming: along every CAD edge of a meshed face, each mesh edge of the edge's set is a
  side of one of that face's quads (so faces sharing an edge share its mesh edges);
- watertight per solid: within each solid, every quad side lies on exactly two of the
  solid's quads, except along edges of faces that are not flat (not meshed), where it
  lies on one.

The parts cadquad fails on today are marked ``xfail(strict=True)`` with what fails: they
turn red (XPASS) when issue 15 fixes them, and then the mark comes off.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

import cadquad

bd = pytest.importorskip("build123d")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"
DIVISIONS = 25.0  # h = diagonal / 25: coarse (the benchmark's coarse size), about a minute for all

XFAIL: dict[str, tuple[type[Exception], str]] = {}  # none left: slit_face's slit is a crack now


def parts() -> list[str]:
    return sorted(p.stem for p in CORPUS.iterdir() if p.suffix in (".step", ".brep"))


def params() -> list:
    out = []
    for name in parts():
        if name in XFAIL:
            raises, reason = XFAIL[name]
            out.append(pytest.param(name, marks=pytest.mark.xfail(strict=True, raises=raises, reason=reason)))
        else:
            out.append(name)
    return out


@dataclass(frozen=True)
class Part:
    """A part as build123d reads it: its faces and edges in cadquad's order."""

    path: Path
    kinds: tuple[str, ...]
    flat: np.ndarray  # (F,) bool
    face_edges: tuple[tuple[int, ...], ...]  # the edges of each face (each once)
    solids: tuple[tuple[int, ...], ...]  # the faces of each solid
    diagonal: float


def is_flat(face) -> bool:
    """Flat within the face's tolerance, whatever the surface type: OpenCascade's
    ``GeomLib_IsPlanarSurface``, or (it misses two oblique walls of ``loft_block``, flat to
    4e-14, at 1e-7) a B-spline or Bezier surface whose control points lie in one plane."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAbs import GeomAbs_BezierSurface, GeomAbs_BSplineSurface
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.GeomLib import GeomLib_IsPlanarSurface

    tol = max(BRep_Tool.Tolerance_s(face), 1e-7)
    surface = BRep_Tool.Surface_s(face)
    if GeomLib_IsPlanarSurface(surface, tol).IsPlanar():
        return True
    adaptor = GeomAdaptor_Surface(surface)
    if adaptor.GetType() not in (GeomAbs_BSplineSurface, GeomAbs_BezierSurface):
        return False
    grid = (adaptor.BSpline() if adaptor.GetType() == GeomAbs_BSplineSurface else adaptor.Bezier()).Poles()
    rows, cols = range(grid.LowerRow(), grid.UpperRow() + 1), range(grid.LowerCol(), grid.UpperCol() + 1)
    poles = np.array([grid.Value(i, j).Coord() for i in rows for j in cols])
    centred = poles - poles.mean(axis=0)
    return bool(np.abs(centred @ np.linalg.svd(centred)[2][-1]).max() <= tol)


def read(path: Path) -> Part:
    shape = bd.import_brep(path) if path.suffix == ".brep" else bd.import_step(path)
    faces, edges = shape.faces(), shape.edges()
    face_index = {hash(f.wrapped): i for i, f in enumerate(faces)}  # any orientation, as build123d keys
    edge_index = {hash(e.wrapped): j for j, e in enumerate(edges)}
    flat = [is_flat(f.wrapped) for f in faces]
    return Part(
        path=path,
        kinds=tuple(f.geom_type.name for f in faces),
        flat=np.array(flat, dtype=bool),
        face_edges=tuple(tuple(sorted({edge_index[hash(e.wrapped)] for e in f.edges()})) for f in faces),
        solids=tuple(tuple(face_index[hash(f.wrapped)] for f in s.faces()) for s in shape.solids()),
        diagonal=float(shape.bounding_box().diagonal),
    )


def side_keys(quads: np.ndarray, n: int) -> np.ndarray:
    """Every side of every quad as one int64 key ``min * n + max``, shape (4 M,)."""
    sides = np.sort(quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1)
    return sides[:, 0] * np.int64(n) + sides[:, 1]


def edge_keys(pairs: np.ndarray, n: int) -> np.ndarray:
    s = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    return s[:, 0] * np.int64(n) + s[:, 1]


@pytest.fixture(scope="module")
def read_parts():
    cache: dict[str, Part] = {}

    def get(name: str) -> Part:
        if name not in cache:
            path = CORPUS / f"{name}.brep" if (CORPUS / f"{name}.brep").is_file() else CORPUS / f"{name}.step"
            cache[name] = read(path)
        return cache[name]

    return get


def check_mesh(part: Part, m: cadquad.QuadMesh) -> None:
    """Every flat face of ``part`` meshed; conforming along every CAD edge; watertight per solid."""
    n = len(m.points)
    meshed = {int(f.split("_")[1]) for f in m.cad.faces}
    lost = [f"face_{i} ({part.kinds[i]})" for i in np.flatnonzero(part.flat) if i not in meshed]
    assert not lost, f"{len(lost)} of {part.flat.sum()} flat faces not meshed: {', '.join(lost[:8])}"
    keys = {}
    for i in sorted(meshed):  # a loop over CAD faces
        cells = m.cell_sets[f"face_{i}"]
        assert len(cells), f"face_{i} has no quads"
        keys[i] = np.unique(side_keys(m.quads[cells], n))

    # Conforming: the mesh edges along each CAD edge are sides of every meshed face holding it.
    for i in sorted(meshed):
        for j in part.face_edges[i]:  # a loop over CAD edges
            along = edge_keys(m.edge_sets[f"edge_{j}"], n)
            missing = int((~np.isin(along, keys[i])).sum())
            assert not missing, (
                f"{missing} of edge_{j}'s {len(along)} mesh edges are no side of face_{i}'s quads"
            )

    # Watertight per solid, open only along the edges of its faces that are not meshed:
    # a quad side along a CAD edge lies on as many of the solid's quads as the solid has
    # meshed faces holding that edge (one where a curved face is the other; two where the
    # edge is also a curved face's seam, as where a hole touches the outline), every other
    # side on two.
    empty = np.zeros(0, dtype=np.int64)
    for k, faces in enumerate(part.solids):
        cells = np.concatenate([m.cell_sets[f"face_{i}"] for i in faces if i in meshed] or [empty])
        keys_k, count = np.unique(side_keys(m.quads[cells], n), return_counts=True)
        expected = np.full(len(keys_k), 2)
        for j in {j for i in faces for j in part.face_edges[i]}:  # a loop over CAD edges
            if f"edge_{j}" not in m.edge_sets:
                continue
            held = sum(1 for i in faces if i in meshed and j in part.face_edges[i])
            expected[np.isin(keys_k, edge_keys(m.edge_sets[f"edge_{j}"], n))] = held
        assert (count <= 2).all(), (
            f"solid {k}: {int((count > 2).sum())} quad sides on more than two of its quads"
        )
        holes = int(((count == 1) & (expected == 2)).sum())
        assert not holes, (
            f"solid {k} is not closed: {holes} quad sides on one quad away from any unmeshed face"
        )
        doubled = int(((count == 2) & (expected == 1)).sum())
        assert not doubled, f"solid {k}: {doubled} quad sides along an unmeshed face lie on two quads"


def mesh(part: Part) -> cadquad.QuadMesh:
    h = float(f"{part.diagonal / DIVISIONS:.3g}")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*non-planar face")  # the curved faces, named
        return cadquad.mesh(part.path, size=h)


@pytest.mark.parametrize("name", params())
def test_every_flat_face_meshed_conforming_valid(name, read_parts):
    part = read_parts(name)
    m = mesh(part)
    m.validate()
    check_mesh(part, m)


def test_the_checks_catch_what_they_check(read_parts):
    """check_mesh fails on a mesh with a face left out, a face not sharing its edges' nodes,
    and a solid with a hole: the corpus test could fail on each of these."""
    part = read_parts("bent_bracket")
    m = mesh(part)
    check_mesh(part, m)  # the real mesh passes
    name = m.cad.faces[0]
    with pytest.raises(AssertionError, match=r"1 of \d+ flat faces not meshed: face_0 \(PLANE\)"):
        check_mesh(part, replace(m, cad=replace(m.cad, faces=m.cad.faces[1:])))

    # face_0's quads on copies of their nodes: it no longer shares its edges' mesh edges.
    cells = m.cell_sets[name]
    n = len(m.points)
    quads = m.quads.copy()
    quads[cells] += n
    split = replace(m, points=np.concatenate([m.points, m.points]), quads=quads)
    with pytest.raises(AssertionError, match=r"mesh edges are no side of face_0's quads"):
        check_mesh(part, split)

    # One quad of face_0 with no node on a CAD edge taken out: a hole in the solid.
    on_edges = np.unique(np.concatenate([np.ravel(e) for e in m.edge_sets.values()]))
    inner = cells[~np.isin(m.quads[cells], on_edges).any(axis=1)]
    keep = np.setdiff1d(np.arange(len(m.quads)), inner[:1])
    renumber = np.cumsum(np.isin(np.arange(len(m.quads)), keep)) - 1
    sets = {k: renumber[np.intersect1d(v, keep)] for k, v in m.cell_sets.items()}
    holed = replace(m, quads=m.quads[keep], cell_sets=sets)
    with pytest.raises(AssertionError, match=r"solid 0 is not closed: 4 quad sides on one quad"):
        check_mesh(part, holed)


def test_corpus_is_complete():
    """The corpus holds the parts the README lists, each with its script, and stays small."""
    names = parts()
    assert len(names) >= 32
    for name in names:
        assert (CORPUS / f"{name}.py").is_file(), f"{name} has no script"
    readme = (CORPUS / "README.md").read_text()
    unlisted = [n for n in names if f"`{n}`" not in readme]
    assert not unlisted, f"parts missing from tests/data/corpus/README.md: {unlisted}"
    total = sum(p.stat().st_size for p in CORPUS.iterdir() if p.is_file())
    assert total < 5_000_000, f"the corpus is {total / 1e6:.1f} MB"
