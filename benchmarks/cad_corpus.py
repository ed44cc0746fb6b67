"""The CAD corpus against Gmsh: every flat face of 36 real-world-like parts, per part and in total.

The baseline issue 15 ("Real CAD files: every planar face meshed, one bad face never
sinks a part, and faster than Gmsh") is measured against. The parts are
``tests/data/corpus/*.step`` (and ``slit_face.brep``), each a build123d script there:
IC packages with tangent-arc leads, sheet-metal blanks with many cut-outs, parts whose
flat faces are B-spline surfaces, assemblies of touching solids, zero-degree corners,
many-face parts and ordinary machined parts (see ``tests/data/corpus/README.md``).

**Flat faces.** A face counts as a planar face that should be meshed when its surface is
flat within the face's tolerance, whatever its type: OpenCascade's
``GeomLib_IsPlanarSurface(surface, max(BRep_Tool.Tolerance(face), 1e-7))``, or, for a
B-spline or Bezier surface it misses, control points in one plane within that tolerance
(:func:`is_flat`). So a ``B_SPLINE_SURFACE`` that is flat counts (cadquad skips those
today: they are "faces lost"), a cylinder does not. The faces are read with build123d's ``import_step`` /
``import_brep``, in the order cadquad names them (``face_i``).

Per part and element size ``h`` (``--divisions D``, repeatable: ``h = diagonal / D``
rounded to 3 digits, default 25 and 80; the diagonal of the part's bounding box; or
``--quads N``, repeatable: the size giving cadquad about ``N`` quads, from
``sqrt(1.5 A / N)`` for the flat faces' area ``A``, adjusted by a few untimed calls
(:func:`size_for`), rounded to 3 digits):

1. cadquad: ``cadquad.mesh(path, size=h)`` end to end from the file, plus
   ``np.asarray`` of points and quads; a warm-up call, then the best of ``--repeats``
   (gc before each). A ``CadquadError`` (or any other exception: that is a bug, bad input
   must give a ``CadquadError``) is caught and recorded, and so are warnings (the
   non-planar faces skipped). The faces meshed are the mesh's ``cad.faces``; a flat face
   not among them is "skipped" (the mesh came back without it) or "failed" (no mesh came
   back). The time of a failing call is counted too: it is what a user waits for.
2. Gmsh (``gmsh.model.occ.importShapes``; ``General.NumThreads = 1``, cadquad is
   single-threaded too): the volumes are removed (their faces stay), then every surface
   that is not flat (the same test as above, each Gmsh surface matched to its face by
   centre of area and area; that choice is made once per file, untimed) with
   ``recursive=True``, as ``benchmarks/cad_speed.py`` removes the non-planar ones; then
   Frontal-Delaunay for quads with Blossom full-quad recombination (``Mesh.Algorithm = 8``,
   ``Mesh.RecombineAll = 1``, ``Mesh.RecombinationAlgorithm = 3``) and
   ``Mesh.MeshSizeMin = Mesh.MeshSizeMax = h_gmsh``. Blossom full-quad halves each curve's
   mesh and stops with "1D mesh cannot be divided by 2" at any curve with an odd number of
   segments, which every curve shorter than ``h`` has (16 of the 36 parts at the coarse
   size): so every curve gets an even count, ``2 ceil(L / 2 h_gmsh)`` and at least 2, by
   ``setTransfiniteCurve`` (the lengths measured once, untimed; the calls timed). Timed from
   ``gmsh.clear()`` to the quads in numpy arrays. Each part's Gmsh runs are made in a child
   process: Gmsh can crash on a bad face, and that costs one part's numbers, not the run. ``h_gmsh`` is calibrated (``_gmsh_common.calibrate_size``) to
   within 10 % of a target count: cadquad's quad count when cadquad meshed every flat face;
   cadquad's quads per unit area times the flat faces' area when it skipped some; and
   ``A / h^2`` (the flat area over ``h`` squared) when it gave no mesh. The calibration
   runs are Gmsh's warm-up; then the best of ``--repeats``. A surface is meshed by Gmsh
   when it holds at least one quad.
3. Quality: the scaled Jacobian of every quad, computed here the same way for both
   (:func:`scaled_jacobian`): minimum and mean.

Printed: per size, one row per part (flat faces, of which B-spline; faces meshed by
cadquad and by Gmsh; quads; min / mean scaled Jacobian; times; Gmsh / cadquad; cadquad's
seconds per 10,000 quads), what went wrong per part, and totals: the time of all parts for
each mesher, the ratio, flat faces lost and parts lost (no mesh at all), and the parts over
issue 15's 3 s per 10,000 quads. The load average is printed at the start and the end.

Run from the repository root::

    python benchmarks/cad_corpus.py                  # all 36 parts, h = diagonal / 25 and / 80
    python benchmarks/cad_corpus.py --quick          # 8 parts, one timed call each
    python benchmarks/cad_corpus.py --part qfn16 --part horn_plate --divisions 40 --repeats 5
    python benchmarks/cad_corpus.py --quads 10000 --no-gmsh   # every part at about 10k quads
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from _gmsh_common import best_of, calibrate_size, nice, start_gmsh
from numpy.typing import NDArray

import cadquad
from cadquad.errors import CadquadError

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "data" / "corpus"
DIVISIONS = (25.0, 80.0)  # h = diagonal / D: a coarse and a fine size per part
QUICK_PARTS = (
    "soic8_gullwing",
    "perforated_blank",
    "nurbs_heatsink",
    "stacked_boxes",
    "horn_plate",
    "tangent_holes",
    "heatsink_fins",
    "fillet_bracket",
)
COUNT_TOLERANCE = 0.10  # Gmsh's count must be within 10 % of the target
PER_10K_GOAL = 3.0  # issue 15: no part over 3 s per 10,000 quads
QUADS_PER_AREA = 1.5  # quads per h^2 of flat area (the pieces mesher's count, cadquad.cad.faces)
SLOWEST = 5  # the slowest parts named per size
QUADS_CALLS = 5  # untimed cadquad calls to size a part for --quads N
CALIBRATION_STOP = 0.05
CALIBRATION_RUNS = 6
MATCH_TOLERANCE = 1e-6  # a Gmsh surface matches a face within this (relative to the diagonal / area)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def first_line(exc: BaseException) -> str:
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return msg if len(msg) <= 150 else msg[:147] + "..."


# --------------------------------------------------------------------------- quality


def scaled_jacobian(points: NDArray[np.float64], quads: NDArray[np.int64]) -> NDArray[np.float64]:
    """Scaled Jacobian of every planar quad in 3-D, shape (M,), vectorized.

    ``n = unit((P_2 - P_0) x (P_3 - P_1))`` (so the winding and the face's orientation do not
    matter) and ``SJ = min_k ((P_k - P_{k-1}) x (P_{k+1} - P_k)) . n / (|P_k - P_{k-1}| |P_{k+1} - P_k|)``;
    a degenerate quad gets -1.
    """
    p = np.asarray(points, dtype=np.float64)[np.asarray(quads, dtype=np.int64)]  # (M, 4, 3)
    p = p - p[:, :1]  # relative to each quad's first node: precision far from the origin
    normal = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    twice_area = np.linalg.norm(normal, axis=1)
    e = np.roll(p, -1, axis=1) - p  # L_k = P_{k+1} - P_k
    prev = np.roll(e, 1, axis=1)
    length = np.linalg.norm(e, axis=2)
    denom = np.roll(length, 1, axis=1) * length * twice_area[:, None]
    num = np.einsum("mkc,mc->mk", np.cross(prev, e), normal)
    ok = denom > 0
    return np.where(ok, num / np.where(ok, denom, 1.0), -1.0).min(axis=1)


# --------------------------------------------------------------------------- the parts


@dataclass(frozen=True)
class PartInfo:
    """One corpus file's faces, as cadquad numbers them (build123d's order)."""

    path: Path
    kinds: tuple[str, ...]  # each face's surface type (build123d's geom_type name)
    flat: NDArray[np.bool_]  # (F,) flat within the face's tolerance, whatever its type
    centres: NDArray[np.float64]  # (F, 3) centres of area
    areas: NDArray[np.float64]  # (F,)
    edges: int
    solids: int
    diagonal: float

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def n_flat(self) -> int:
        return int(self.flat.sum())

    @property
    def n_bspline_flat(self) -> int:
        return sum(1 for k, f in zip(self.kinds, self.flat, strict=True) if f and k != "PLANE")

    @property
    def flat_area(self) -> float:
        return float(self.areas[self.flat].sum())


def corpus_files(names: Sequence[str] | None) -> list[Path]:
    files = sorted(p for p in CORPUS.iterdir() if p.suffix in (".step", ".brep"))
    if not names:
        return files
    by_name = {p.stem: p for p in files}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SystemExit(f"no corpus part {', '.join(unknown)}; the parts: {', '.join(by_name)}")
    return [by_name[n] for n in names]


def is_flat(face: Any) -> bool:
    """Whether an OCP face's surface is flat within the face's tolerance, whatever its type.

    OpenCascade's ``GeomLib_IsPlanarSurface`` first; it misses some oblique flat B-splines
    (its inertia's eigenvalues are only about 1e-7 accurate: two walls of ``loft_block``, flat
    to 4e-14, fail it at 1e-7), so a B-spline or Bezier surface whose control points lie in
    one plane within the tolerance counts too: that is exact, the surface being a weighted
    mean of its control points.
    """
    from OCP.BRep import BRep_Tool
    from OCP.GeomAbs import GeomAbs_BezierSurface, GeomAbs_BSplineSurface
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.GeomLib import GeomLib_IsPlanarSurface

    tol = max(BRep_Tool.Tolerance_s(face), 1e-7)
    surface = BRep_Tool.Surface_s(face)
    if GeomLib_IsPlanarSurface(surface, tol).IsPlanar():
        return True
    adaptor = GeomAdaptor_Surface(surface)
    kind = adaptor.GetType()
    if kind not in (GeomAbs_BSplineSurface, GeomAbs_BezierSurface):
        return False
    grid = (adaptor.BSpline() if kind == GeomAbs_BSplineSurface else adaptor.Bezier()).Poles()
    rows, cols = range(grid.LowerRow(), grid.UpperRow() + 1), range(grid.LowerCol(), grid.UpperCol() + 1)
    poles = np.array([grid.Value(i, j).Coord() for i in rows for j in cols])  # a surface's few control points
    centred = poles - poles.mean(axis=0)
    normal = np.linalg.svd(centred)[2][-1]
    return bool(np.abs(centred @ normal).max() <= tol)


def describe(path: Path) -> PartInfo:
    """Read ``path`` with build123d (cadquad replicates its order of faces) and test each
    face for flatness (:func:`is_flat`)."""
    from build123d import CenterOf, import_brep, import_step

    shape = import_brep(path) if path.suffix == ".brep" else import_step(path)
    faces = shape.faces()
    return PartInfo(
        path=path,
        kinds=tuple(f.geom_type.name for f in faces),
        flat=np.array([is_flat(f.wrapped) for f in faces], dtype=bool),
        centres=np.array([tuple(f.center(CenterOf.MASS)) for f in faces], dtype=np.float64).reshape(-1, 3),
        areas=np.array([f.area for f in faces], dtype=np.float64),
        edges=len(shape.edges()),
        solids=len(shape.solids()),
        diagonal=float(shape.bounding_box().diagonal),
    )


# --------------------------------------------------------------------------- cadquad


@dataclass
class Run:
    """One mesher at one size on one part."""

    h: float | None = None
    time_s: float | None = None
    quads: int = 0
    meshed_flat: int = 0  # flat faces with quads
    sj_min: float = math.nan
    sj_mean: float = math.nan
    error: str = ""  # why there is no mesh
    notes: list[str] = field(default_factory=list)
    area: float = 0.0  # the quads' total area

    @property
    def ok(self) -> bool:
        return not self.error


def quality_of(run: Run, points: NDArray[np.float64], quads: NDArray[np.int64]) -> None:
    run.quads = len(quads)
    if len(quads):
        sj = scaled_jacobian(points, quads)
        run.sj_min, run.sj_mean = float(sj.min()), float(sj.mean())
        p = points[quads]
        run.area = float(0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1).sum())


def cadquad_run(info: PartInfo, h: float, repeats: int) -> Run:
    """``cadquad.mesh(path, size=h)``: a warm-up call, then the best of ``repeats``."""
    caught: list[warnings.WarningMessage] = []

    def once() -> Any:
        caught.clear()
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            try:
                m = cadquad.mesh(str(info.path), size=h)
                out: Any = (m, np.asarray(m.points, dtype=np.float64), np.asarray(m.quads, dtype=np.int64))
            except Exception as exc:  # recorded, not raised: one part must not stop the run
                out = exc
        caught.extend(seen)
        return out

    once()  # warm-up
    out, t = best_of(once, repeats)
    run = Run(h=h, time_s=t)
    if isinstance(out, BaseException):
        kind = type(out).__name__
        if not isinstance(out, CadquadError):
            kind = f"{kind} (not a CadquadError: a bug)"
        run.error = f"{kind}: {first_line(out)}"
        return run
    m, points, quads = out
    meshed = [int(name.split("_")[1]) for name in m.cad.faces]
    run.meshed_flat = int(info.flat[meshed].sum())
    curved = len(meshed) - run.meshed_flat
    if curved:
        run.notes.append(f"{curved} face(s) meshed that are not flat")
    skipped_flat = info.n_flat - run.meshed_flat
    if skipped_flat:
        done = set(meshed)
        kinds = sorted({info.kinds[i] for i in np.flatnonzero(info.flat) if i not in done})
        run.notes.append(f"{skipped_flat} flat face(s) skipped ({', '.join(kinds)})")
    try:
        m.validate()
    except CadquadError as exc:
        run.notes.append(f"validate() rejects the mesh: {first_line(exc)}")
    others = {str(w.message).split(":")[0] for w in caught if "non-planar face" not in str(w.message)}
    run.notes += [f"warning: {w}" for w in sorted(others)]
    quality_of(run, points, quads)
    return run


# --------------------------------------------------------------------------- Gmsh


@dataclass
class GmshMesh:
    h: float
    time_s: float
    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    triangles: int
    meshed_surfaces: int  # surfaces holding at least one quad
    messages: tuple[str, ...]


class Gmsh:
    """One Gmsh session; every run imports the file afresh."""

    def __init__(self) -> None:
        self.gmsh, self.version = start_gmsh()
        self._removal: dict[Path, list[tuple[int, int]]] = {}
        self._curves: dict[Path, dict[int, float]] = {}  # curve tag -> length, after the removal
        self.notes: dict[Path, list[str]] = {}

    def close(self) -> None:
        self.gmsh.finalize()

    def prepare(self, info: PartInfo) -> None:
        """Decide once, untimed, which Gmsh surfaces are not flat (each is matched to the face
        with the nearest centre of area and area), and measure the curves that stay."""
        gmsh, occ = self.gmsh, self.gmsh.model.occ
        gmsh.clear()
        occ.importShapes(str(info.path))
        occ.synchronize()
        surfaces = [s for _, s in gmsh.model.getEntities(2)]
        remove, notes, unmatched = [], [], 0
        for s in surfaces:  # a loop over CAD faces
            centre = np.array(occ.getCenterOfMass(2, s))
            area = occ.getMass(2, s)
            miss = np.linalg.norm(info.centres - centre, axis=1) / info.diagonal
            miss = miss + np.abs(info.areas - area) / max(area, 1e-300)
            j = int(np.argmin(miss))
            if miss[j] > MATCH_TOLERANCE:
                unmatched += 1
                flat = gmsh.model.getType(2, s) == "Plane"
            else:
                flat = bool(info.flat[j])
            if not flat:
                remove.append((2, s))
        if len(surfaces) != len(info.kinds):
            notes.append(f"Gmsh reads {len(surfaces)} surfaces, build123d {len(info.kinds)} faces")
        if unmatched:
            notes.append(f"{unmatched} Gmsh surface(s) matched no face (their Gmsh type decided)")
        self._removal[info.path] = remove
        gmsh.clear()
        self._load(info)  # the same import and removal as every timed run: the same curve tags
        self._curves[info.path] = {c: occ.getMass(1, c) for _, c in gmsh.model.getEntities(1)}  # CAD edges
        self.notes[info.path] = notes
        gmsh.clear()

    def _load(self, info: PartInfo) -> None:
        """Import the file and keep only its flat faces (and their curves and points)."""
        occ = self.gmsh.model.occ
        occ.importShapes(str(info.path))
        occ.synchronize()
        volumes = self.gmsh.model.getEntities(3)
        if volumes:
            occ.remove(volumes)  # the volumes only: their faces stay
        if self._removal[info.path]:
            occ.remove(self._removal[info.path], recursive=True)
        occ.synchronize()

    def run(self, info: PartInfo, h: float) -> GmshMesh:
        gmsh = self.gmsh
        opt, mesh = gmsh.option, gmsh.model.mesh
        gmsh.clear()  # untimed: freeing the previous run's mesh is not this run's work
        gmsh.logger.start()
        try:
            t0 = time.perf_counter()
            gmsh.clear()
            self._load(info)
            # Blossom full-quad halves every curve's mesh and stops ("1D mesh cannot be divided
            # by 2") at a curve with an odd count, which any curve shorter than h has: every
            # curve gets an even count, 2 ceil(L / 2h), at least 2.
            known = self._curves[info.path]
            for _, c in gmsh.model.getEntities(1):  # a loop over CAD edges
                length = known[c] if c in known else gmsh.model.occ.getMass(1, c)
                mesh.setTransfiniteCurve(c, max(2, 2 * math.ceil(length / (2.0 * h))) + 1)
            opt.setNumber("Mesh.MeshSizeMin", h)
            opt.setNumber("Mesh.MeshSizeMax", h)
            opt.setNumber("Mesh.Algorithm", 8)  # Frontal-Delaunay for quads
            opt.setNumber("Mesh.RecombineAll", 1)
            opt.setNumber("Mesh.RecombinationAlgorithm", 3)  # Blossom full-quad
            mesh.generate(2)
            tags, coords, _ = mesh.getNodes()
            _, qnodes = mesh.getElementsByType(3)
            tags = np.asarray(tags, dtype=np.int64)
            points = np.asarray(coords, dtype=np.float64).reshape(-1, 3)
            lookup = np.full(int(tags.max()) + 1 if tags.size else 1, -1, dtype=np.int64)
            lookup[tags] = np.arange(tags.size, dtype=np.int64)
            quads = lookup[np.asarray(qnodes, dtype=np.int64)].reshape(-1, 4)
            t1 = time.perf_counter()
            messages = tuple(
                m
                for m in gmsh.logger.get()
                if m.startswith(("Warning", "Error")) and "compatible with transfinite" not in m
            )  # that warning, on every curve, is the even counts set above: they are meshed first
        finally:
            gmsh.logger.stop()
        triangles = len(mesh.getElementsByType(2)[0])
        meshed = sum(
            1 for _, s in gmsh.model.getEntities(2) if len(mesh.getElementsByType(3, s)[0])
        )  # a loop over CAD faces
        return GmshMesh(h, t1 - t0, points, quads, triangles, meshed, messages)

    def calibrated(self, info: PartInfo, target: int, repeats: int) -> Run:
        """Blossom full-quad at the size giving ``target`` quads (within 10 %), best of ``repeats``."""
        out = Run()
        try:
            # Blossom makes about one quad per two Frontal triangles of area sqrt(3) h^2 / 4.
            h0 = math.sqrt(0.5 * info.flat_area / (math.sqrt(3.0) / 4.0) / max(target, 1))
            best, runs = calibrate_size(
                lambda size: self.run(info, size),
                lambda r: len(r.quads),
                lambda r: r.h,
                h0,
                target,
                runs=CALIBRATION_RUNS,
                stop=CALIBRATION_STOP,
                tolerance=COUNT_TOLERANCE,
                on_run=lambda r: log(f"    Gmsh h = {r.h:.4g} -> {len(r.quads):,} quads ({r.time_s:.2f} s)"),
            )
            last, t = best_of(lambda: self.run(info, best.h), repeats)
        except Exception as exc:  # one Gmsh failure must not stop the run
            out.error = f"Gmsh failed: {type(exc).__name__}: {first_line(exc)}"
            return out
        out.h, out.time_s, out.meshed_flat = best.h, t, last.meshed_surfaces
        dev = len(last.quads) / target - 1.0
        if abs(dev) > COUNT_TOLERANCE:
            out.notes.append(f"Gmsh count {len(last.quads):,} is {dev:+.0%} off the target {target:,}")
        if last.triangles:
            out.notes.append(f"Gmsh left {last.triangles:,} triangles")
        if last.messages:
            out.notes.append(
                f"Gmsh: {len(last.messages)} warning(s)/error(s), first: {last.messages[0][:120]}"
            )
        quality_of(out, last.points, last.quads)
        if not out.quads:
            out.error = "Gmsh made no quads"
        return out


# --------------------------------------------------------------------------- one part


@dataclass(frozen=True)
class Size:
    """How each part's ``h`` is chosen: ``diagonal / D`` (``kind == "divisions"``) or for
    about ``N`` quads (``kind == "quads"``)."""

    kind: str
    value: float

    @property
    def label(self) -> str:
        return f"diagonal / {self.value:g}" if self.kind == "divisions" else f"about {self.value:,.0f} quads"


def size_for(info: PartInfo, size: Size) -> float:
    """The part's ``h``: ``diagonal / D``; or for about ``N`` quads, from ``sqrt(1.5 A / N)`` by
    untimed cadquad calls (at most :data:`QUADS_CALLS`) until the count is within
    :data:`COUNT_TOLERANCE` of ``N``: count taken as ``h^-p``, ``p = 2`` at first, then fitted to
    the last two calls (between 1 and 3: the boundary's share makes it less than 2)."""
    if size.kind == "divisions":
        return nice(info.diagonal / size.value)
    target = size.value
    h, power, last = nice(math.sqrt(QUADS_PER_AREA * info.flat_area / target)), 2.0, None
    for _ in range(QUADS_CALLS):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                count = len(cadquad.mesh(str(info.path), size=h).quads)
            except Exception:  # no mesh here: this h stands (the timed run records why)
                return h
        if not count or abs(count / target - 1.0) <= COUNT_TOLERANCE:
            return h
        if last is not None and last[1] != count and last[0] != h:
            power = min(3.0, max(1.0, -math.log(count / last[1]) / math.log(h / last[0])))
        last = (h, count)
        h = nice(h * (count / target) ** (1.0 / power))
    return h


@dataclass
class SizeResult:
    size: Size
    h: float
    target: int
    target_source: str
    cadquad: Run
    gmsh: Run


def gmsh_part(info: PartInfo, targets: Sequence[int], repeats: int) -> tuple[str, list[str], list[Run]]:
    """Gmsh on one part at each target count, in a child process (see :func:`run_part`):
    Gmsh's version, its notes on the file, one run per target."""
    session = Gmsh()
    try:
        session.prepare(info)
        runs = []
        for target in targets:
            log(f"{info.name}: Gmsh, target {target:,} quads ...")
            runs.append(session.calibrated(info, target, repeats))
        return session.version, session.notes[info.path], runs
    finally:
        session.close()


def run_part(
    info: PartInfo, divisions: Sequence[Size], repeats: int, gmsh: bool
) -> tuple[list[SizeResult], list[str]]:
    """cadquad at every size, then Gmsh at the matching counts. Gmsh runs in a child process:
    it can crash on a bad face (a segmentation fault on ``slit_face`` was seen), and that
    must cost one part's Gmsh numbers, not the run."""
    sizes = []
    for d in divisions:
        h = size_for(info, d)
        log(f"{info.name}: h = {h:g} ({d.label}): cadquad ...")
        c = cadquad_run(info, h, repeats)
        if c.error:
            log(f"  cadquad: {c.error}")
        if c.ok and c.meshed_flat == info.n_flat and c.quads:
            target, source = c.quads, "cadquad's count"
        elif c.ok and c.quads and c.area > 0:
            target, source = round(c.quads * info.flat_area / c.area), "cadquad's density x flat area"
        else:
            target, source = max(1, round(info.flat_area / h**2)), "A / h^2 (no cadquad mesh)"
        sizes.append((d, h, target, source, c))
    notes: list[str] = []
    gruns = [Run(error=NOT_RUN)] * len(sizes)
    if gmsh:
        import concurrent.futures
        import multiprocessing

        with concurrent.futures.ProcessPoolExecutor(
            1, mp_context=multiprocessing.get_context("spawn")
        ) as pool:
            try:
                version, notes, gruns = pool.submit(
                    gmsh_part, info, [t for _, _, t, _, _ in sizes], repeats
                ).result()
                GMSH_VERSION[0] = version
            except concurrent.futures.process.BrokenProcessPool:
                gruns = [Run(error="Gmsh crashed (its process died)")] * len(sizes)
            except Exception as exc:
                gruns = [Run(error=f"Gmsh failed: {type(exc).__name__}: {first_line(exc)}")] * len(sizes)
    results = [SizeResult(d, h, t, src, c, g) for (d, h, t, src, c), g in zip(sizes, gruns, strict=True)]
    return results, notes


GMSH_VERSION = ["n/a"]  # set by the first Gmsh child
NOT_RUN = "Gmsh not run"


# --------------------------------------------------------------------------- report


def fmt_ms(t: float | None) -> str:
    return "-" if t is None else f"{1e3 * t:,.0f}"


def per_10k(r: Run) -> float | None:
    """Seconds per 10,000 quads (issue 15's second goal), or None without a mesh."""
    return 1e4 * r.time_s / r.quads if r.quads and r.time_s else None


def fmt_per_10k(r: Run) -> str:
    v = per_10k(r)
    return "-" if v is None else f"{v:.2f}"


def fmt_sj(r: Run) -> str:
    return "-" if not r.quads else f"{r.sj_min:.2f} / {r.sj_mean:.2f}"


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    return out + ["| " + " | ".join(r) + " |" for r in rows]


def size_report(parts: Sequence[tuple[PartInfo, list[SizeResult]]], k: int) -> list[str]:
    d = parts[0][1][k].size
    header = (
        "part",
        "h",
        "flat faces (B-spline)",
        "meshed cadquad / Gmsh",
        "quads cadquad / Gmsh",
        "SJ min / mean cadquad",
        "SJ min / mean Gmsh",
        "cadquad ms",
        "Gmsh ms",
        "Gmsh / cadquad",
        "cadquad s / 10k quads",
    )
    rows, problems = [], []
    for info, results in parts:
        sr = results[k]
        c, g = sr.cadquad, sr.gmsh
        ratio = f"{g.time_s / c.time_s:.2f}" if c.ok and g.ok and c.time_s and g.time_s else "-"
        rows.append(
            [
                info.name,
                f"{sr.h:g}",
                f"{info.n_flat} ({info.n_bspline_flat})",
                f"{c.meshed_flat if c.ok else '**0**'} / {g.meshed_flat if g.ok else '-'}",
                f"{c.quads:,} / {g.quads:,}",
                fmt_sj(c),
                fmt_sj(g),
                fmt_ms(c.time_s),
                fmt_ms(g.time_s),
                ratio,
                fmt_per_10k(c),
            ]
        )
        said = [f"cadquad: {c.error}"] if c.error else []
        said += [f"cadquad: {n}" for n in c.notes]
        ran = g.error != NOT_RUN  # --no-gmsh: nothing to say about Gmsh
        said += [g.error] if g.error and ran else []
        said += g.notes
        if sr.target_source != "cadquad's count" and ran:
            said.append(f"Gmsh calibrated to {sr.target:,} quads ({sr.target_source})")
        if said:
            problems.append(f"- `{info.name}`: " + "; ".join(said))
    out = [f"### h = {d.label}", ""]
    out += table(header, rows)
    if problems:
        out += ["", *problems]
    return out + [""]


def totals_report(parts: Sequence[tuple[PartInfo, list[SizeResult]]], divisions: Sequence[Size]) -> list[str]:
    header = (
        "size",
        "cadquad total s",
        "Gmsh total s",
        "Gmsh / cadquad",
        "both meshed: cadquad s / Gmsh s",
        "flat faces",
        "lost by cadquad (parts lost)",
        "lost by Gmsh (parts lost)",
    )
    rows = []
    for k, d in enumerate(divisions):
        results = [(info, res[k]) for info, res in parts]
        ct = sum(r.cadquad.time_s or 0.0 for _, r in results)
        gt = sum(r.gmsh.time_s or 0.0 for _, r in results)
        both = [r for _, r in results if r.cadquad.ok and r.gmsh.ok]
        bc = sum(r.cadquad.time_s or 0.0 for r in both)
        bg = sum(r.gmsh.time_s or 0.0 for r in both)
        flat = sum(info.n_flat for info, _ in results)
        c_lost = sum(info.n_flat - (r.cadquad.meshed_flat if r.cadquad.ok else 0) for info, r in results)
        g_lost = sum(info.n_flat - (r.gmsh.meshed_flat if r.gmsh.ok else 0) for info, r in results)
        c_parts = sum(1 for _, r in results if not r.cadquad.ok)
        g_parts = sum(1 for _, r in results if not r.gmsh.ok)
        ran = any(r.gmsh.error != NOT_RUN for _, r in results)
        rows.append(
            [
                d.label,
                f"{ct:.2f}",
                f"{gt:.2f}" if ran else "-",
                f"{gt / ct:.2f}" if ct and ran else "-",
                f"{bc:.2f} / {bg:.2f} ({len(both)} parts, ratio {bg / bc:.2f})" if bc else "-",
                f"{flat:,}",
                f"{c_lost:,} = {c_lost / max(flat, 1):.0%} ({c_parts} of {len(results)})",
                f"{g_lost:,} = {g_lost / max(flat, 1):.0%} ({g_parts} of {len(results)})" if ran else "-",
            ]
        )
    out = ["## Totals", "", *table(header, rows), ""]
    for k, d in enumerate(divisions):
        slow = [
            f"`{info.name}` {per_10k(res[k].cadquad):.2f}"
            for info, res in parts
            if (per_10k(res[k].cadquad) or 0.0) > PER_10K_GOAL
        ]
        out.append(
            f"- {d.label}: parts over {PER_10K_GOAL:g} s per 10k quads (cadquad): "
            + (", ".join(slow) if slow else "none")
        )
        timed = sorted(
            ((res[k].cadquad.time_s or 0.0, info.name, res[k].cadquad.quads) for info, res in parts),
            reverse=True,
        )
        out.append(
            f"- {d.label}: slowest parts (cadquad): "
            + ", ".join(f"`{name}` {t:.2f} s ({q:,} quads)" for t, name, q in timed[:SLOWEST])
        )
    return out + [""]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument(
        "--part", action="append", default=None, metavar="NAME", help="a corpus part (repeatable)"
    )
    parser.add_argument(
        "--divisions",
        type=float,
        action="append",
        default=None,
        metavar="D",
        help="element size h = diagonal / D (repeatable; default 25 and 80)",
    )
    parser.add_argument(
        "--quads",
        type=int,
        action="append",
        default=None,
        metavar="N",
        help="every part sized for about N quads (repeatable; after any --divisions)",
    )
    parser.add_argument("--no-gmsh", action="store_true", help="cadquad only")
    parser.add_argument(
        "--repeats", type=int, default=None, help="timed calls per mesh, best kept (default 3)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"{len(QUICK_PARTS)} parts, one timed call each: {', '.join(QUICK_PARTS)}",
    )
    args = parser.parse_args(argv)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if repeats < 1:
        parser.error("--repeats must be at least 1")
    if args.divisions and min(args.divisions) <= 1:
        parser.error("--divisions must exceed 1 (h = diagonal / D)")
    if args.quads and min(args.quads) < 1:
        parser.error("--quads must be at least 1")
    divisions = tuple(Size("divisions", d) for d in args.divisions or ())
    divisions += tuple(Size("quads", float(n)) for n in args.quads or ())
    divisions = divisions or tuple(Size("divisions", d) for d in DIVISIONS)
    files = corpus_files(args.part or (QUICK_PARTS if args.quick else None))

    have_gmsh = not args.no_gmsh
    try:
        import gmsh  # noqa: F401  (only to say so early: the children run it)
    except ImportError as exc:
        log(f"Gmsh unavailable: {first_line(exc)}")
        have_gmsh = False
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    parts, file_notes = [], []
    for path in files:
        info = describe(path)
        results, notes = run_part(info, divisions, repeats, have_gmsh)
        parts.append((info, results))
        file_notes += [f"- `{info.name}`: {n}" for n in notes]

    out = [
        "## cadquad against Gmsh on the CAD corpus (every flat face, end to end from the file)",
        "",
        f"cadquad {cadquad.__version__}, Gmsh {GMSH_VERSION[0]} (Blossom full-quad, every curve an even "
        f"number of segments, General.NumThreads = 1), numpy {np.__version__}, Python "
        f"{platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs; times: best of {repeats} "
        "after a warm-up, end to end (cadquad: `cadquad.mesh(path, size=h)`, failing calls included; Gmsh: "
        "clear + importShapes + removal + even curve counts + generate(2) + getNodes / getElementsByType), "
        "Gmsh calibrated to cadquad's quad count within 10 %. Flat faces: flat within the face's tolerance "
        "whatever the surface type (`GeomLib_IsPlanarSurface`, or control points in one plane); '(B-spline)': "
        "flat faces not typed PLANE. SJ: scaled Jacobian, computed here the same way for both.",
    ]
    if hasattr(os, "getloadavg"):
        out[-1] += f" Load average {load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end."
    out.append("")
    if file_notes:
        out += [*file_notes, ""]
    for k in range(len(divisions)):
        out += size_report(parts, k)
    out += totals_report(parts, divisions)
    out.append(f"Total run time {time.perf_counter() - t_start:.0f} s.")
    print("\n".join(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
