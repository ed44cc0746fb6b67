"""End-to-end CAD benchmark: a STEP part's planar faces meshed by cadquad and by Gmsh at matched sizes.

One run, the same STEP files for every mesher (``--step``, repeatable; default
``models/cad/l_bracket.step`` and ``models/cad/plate_with_holes.step``). Only the
planar faces are compared: cadquad meshes only the planar faces of a part and
skips cylinders, cones, B-splines and the like, so Gmsh is given exactly the same
faces. Per part and element size ``h`` (``--size``, repeatable), in order:

1. cadquad: ``cadquad.mesh(step_path, size=h)``, which reads the STEP file
   itself (build123d / OpenCascade) and meshes every planar face so that no quad
   edge is longer than ``h``. Timed: the whole call plus ``np.asarray`` of
   ``points`` (N, 3) and ``quads`` (M, 4). The first call per part and size is
   an untimed warm-up (it pays the one-off import of build123d), then the best
   of ``--repeats`` calls is kept. While ``cadquad.mesh`` does not take STEP
   files yet it raises; that is printed as ``cadquad: n/a (<error>)`` and the
   Gmsh side runs anyway.
2. Gmsh through its Python API (``General.NumThreads = 1``; cadquad is
   single-threaded too), end to end, timed from ``gmsh.clear()`` to the quads in
   numpy arrays:
   ``gmsh.clear()``; ``gmsh.model.occ.importShapes(path)``; ``occ.synchronize()``;
   ``occ.remove(volumes)`` (the volume only: its faces stay);
   ``occ.remove(non_planar_surfaces, recursive=True)`` (every surface whose
   ``gmsh.model.getType(2, tag)`` is not ``"Plane"``; ``recursive`` also removes
   their curves and points, except those that still bound a planar face, such
   as a hole's circles, while a cylinder's seam line goes); ``occ.synchronize()``;
   ``gmsh.model.mesh.generate(2)`` with ``Mesh.MeshSizeMin = Mesh.MeshSizeMax = h_gmsh``
   and either
   (a) subdivision: ``Mesh.Algorithm = 6`` (Frontal-Delaunay) and
   ``Mesh.SubdivisionAlgorithm = 1`` (every triangle split into three quads), or
   (b) Blossom full-quad: ``Mesh.Algorithm = 8`` (Frontal-Delaunay for quads),
   ``Mesh.RecombineAll = 1`` and ``Mesh.RecombinationAlgorithm = 3``;
   then ``getNodes()`` and ``getElementsByType(3)``, turned into (N, 3) points
   and (M, 4) quads by a node-tag lookup array (numpy, no Python loop over nodes
   or elements). Only element type 3 is kept; triangles left over are counted
   and reported (there should be none). The time is also split into import
   (clear, import, synchronize, removal), ``generate(2)`` and extraction.
   The previous run's model is cleared before the clock starts (freeing a
   300k-quad mesh takes about 75 ms; cadquad's previous mesh is likewise freed
   by ``gc.collect()`` before its clock starts).
   ``h_gmsh`` is calibrated so that Gmsh's quad count is within 10 % of
   cadquad's at ``h`` (``h_gmsh *= sqrt(count / target)``, up to 6 runs, then
   bisection of a bracket, the closest kept; the calibration runs are Gmsh's
   warm-up), then the best of ``--repeats`` runs at that size is kept. Blossom
   is skipped above :data:`BLOSSOM_LIMIT` quads (it is slow) unless
   ``--blossom-all``.
3. Per mesh: the quad count (both counts and their ratio are printed), the
   area the quads cover (against the planar faces' exact area, OpenCascade's
   ``occ.getMass``: the two meshers must mesh the same faces), the longest quad
   edge over ``h``, the minimum and mean scaled Jacobian, the count with
   SJ <= 0, and the time; for Gmsh, Gmsh time / cadquad time.

Scaled Jacobian of a 3-D planar quad ``P_0..P_3`` (cadquad's kernel
``cadquad.kernels.quality.metrics``, the reference for both meshers; 0 for a quad with a
zero-length edge): the unit normal ``n`` is the cross product of the diagonals
``(P_2 - P_0) x (P_3 - P_1)``, normalized, and

    SJ_k = ((P_k - P_{k-1}) x (P_{k+1} - P_k)) . n / (|P_k - P_{k-1}| |P_{k+1} - P_k|),
    SJ = min_k SJ_k.

Taking ``n`` from the quad itself makes SJ independent of the winding (a convex
quad has SJ > 0 either way) and of each face's orientation in space. The area
of a planar quad is ``|(P_2 - P_0) x (P_3 - P_1)| / 2``. ``cadquad.quality``'s
scaled Jacobian is compared with it where it accepts 3-D quads; any difference
is printed as a note.

Matched sizes: without ``--size``, the sizes are chosen per part to give about
5k, 50k and 300k cadquad quads (:data:`NOMINAL_COUNTS`): ``h = sqrt(A / count)``
for the planar area ``A``, then corrected once by cadquad's own count (rounded
to 3 digits). Without a cadquad mesh, Gmsh is calibrated to the nominal count
(or to ``A / h^2`` for a ``--size`` given), and the tables say so.

Goal: cadquad at least :data:`GOAL_RATIO` x faster than Gmsh end to end, judged
per part and size against the fastest Gmsh method that ran.

Run from the repository root::

    python benchmarks/cad_speed.py                    # about 5k, 50k and 300k quads per part
    python benchmarks/cad_speed.py --quick            # about 5k and 50k quads, one timed call each
    python benchmarks/cad_speed.py --step part.step --size 2 --size 0.5 --repeats 5 --blossom-all
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from _gmsh_common import best_of, calibrate_size, nice, start_gmsh
from numpy.typing import NDArray

import cadquad
from cadquad.kernels.geometry import edge_lengths, quad_areas_3d
from cadquad.kernels.quality import metrics

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_STEPS = (
    ROOT / "models" / "cad" / "l_bracket.step",
    ROOT / "models" / "cad" / "plate_with_holes.step",
)
NOMINAL_COUNTS = (5_000, 50_000, 300_000)  # cadquad quads per part, without --size
QUICK_COUNTS = (5_000, 50_000)
BLOSSOM_LIMIT = 100_000  # Blossom is skipped above this many quads unless --blossom-all
GOAL_RATIO = 20.0  # goal: Gmsh time / cadquad time >= 20
COUNT_TOLERANCE = 0.10  # Gmsh's count must be within 10 % of cadquad's
CALIBRATION_STOP = 0.05  # stop calibrating once this close
CALIBRATION_RUNS = 6
AREA_TOLERANCE = 5e-3  # the two meshes' areas must agree within 0.5 % of the planar area

GMSH_METHODS = {
    "subdivision": "Gmsh subdivision",
    "blossom": "Gmsh Blossom full-quad",
}
GMSH_DETAILS = {
    "subdivision": "Mesh.Algorithm 6, Mesh.SubdivisionAlgorithm 1",
    "blossom": "Mesh.Algorithm 8, Mesh.RecombineAll 1, Mesh.RecombinationAlgorithm 3",
}


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _failure(exc: BaseException) -> str:
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {msg[:160]}"


# --------------------------------------------------------------------------- measures


@dataclass(frozen=True)
class Measures:
    """Per-quad measures, each of shape (M,)."""

    scaled_jacobian: NDArray[np.float64]
    area: NDArray[np.float64]
    max_edge: NDArray[np.float64]


def quad_measures(points: NDArray[np.float64], quads: NDArray[np.int64]) -> Measures:
    """Scaled Jacobian, area and longest edge of every planar quad in 3-D: cadquad's own
    kernels (:func:`cadquad.kernels.quality.metrics`, Verdict's scaled Jacobian, 0 for a
    degenerate quad, as :func:`cadquad.quality` gives it), the same for every mesher."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 2 and pts.shape[1] == 2:
        pts = np.column_stack((pts, np.zeros(len(pts))))
    p = pts[np.asarray(quads, dtype=np.int64)]  # (M, 4, 3)
    p = p - p[:, :1]  # relative to each quad's first node: keeps precision far from the origin
    sj = metrics(p)["scaled_jacobian"]
    return Measures(sj, quad_areas_3d(pts, np.asarray(quads, dtype=np.int64)), edge_lengths(p).max(axis=1))


@dataclass(frozen=True)
class Summary:
    quads: int
    triangles: int
    area: float
    max_edge: float
    min_sj: float
    mean_sj: float
    inverted: int

    @staticmethod
    def of(q: Measures, triangles: int = 0) -> Summary:
        m = len(q.scaled_jacobian)
        if m == 0:
            nan = float("nan")
            return Summary(0, triangles, 0.0, nan, nan, nan, 0)
        return Summary(
            quads=m,
            triangles=triangles,
            area=float(q.area.sum()),
            max_edge=float(q.max_edge.max()),
            min_sj=float(q.scaled_jacobian.min()),
            mean_sj=float(q.scaled_jacobian.mean()),
            inverted=int((q.scaled_jacobian <= 0).sum()),
        )


@dataclass
class Notes:
    """Notes printed once under the tables."""

    items: list[str] = field(default_factory=list)

    def add(self, msg: str) -> None:
        if msg not in self.items:
            self.items.append(msg)


# --------------------------------------------------------------------------- timing


# --------------------------------------------------------------------------- cadquad


@dataclass
class CadquadRun:
    points: NDArray[np.float64]
    quads: NDArray[np.int64]


def cadquad_once(path: Path, h: float) -> CadquadRun:
    m = cadquad.mesh(str(path), size=h)
    return CadquadRun(np.asarray(m.points, dtype=np.float64), np.asarray(m.quads, dtype=np.int64))


# --------------------------------------------------------------------------- Gmsh


@dataclass
class GmshRun:
    h: float
    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    triangles: int
    other_types: tuple[int, ...]
    import_s: float  # clear + importShapes + synchronize + removal + synchronize
    generate_s: float
    extract_s: float
    messages: tuple[str, ...]
    cpu_s: float = math.nan  # this process's CPU time over the timed span

    @property
    def total_s(self) -> float:
        return self.import_s + self.generate_s + self.extract_s


@dataclass
class PartInfo:
    """What Gmsh sees in a STEP file, before and after removing all but the planar faces."""

    path: Path
    planar: int
    non_planar: dict[str, int]  # surface type -> count
    volumes: int
    planar_area: float  # exact, OpenCascade's occ.getMass over the planar faces
    bbox: tuple[float, ...]
    before: tuple[int, int, int, int]  # entities of dimension 0..3 after import
    after: tuple[int, int, int, int]  # and after the removal
    free_curves: int  # curves left that bound no surface (should be 0)
    missing_curves: int  # curves of planar faces' boundaries that went missing (must be 0)
    cold_import_s: float  # the first import of this file in this process


class Gmsh:
    """One Gmsh session; every run imports the STEP file afresh."""

    def __init__(self) -> None:
        self.gmsh, self.version = start_gmsh()
        self.loaded: Path | None = None  # the file whose planar faces are loaded, if known
        gmsh = self.gmsh
        unit = gmsh.option.getString("Geometry.OCCTargetUnit")
        scaling = gmsh.option.getNumber("Geometry.OCCScaling")
        self.units = (
            f"Geometry.OCCTargetUnit = {unit!r} (empty: OpenCascade's default, coordinates in mm), "
            f"Geometry.OCCScaling = {scaling:g}"
        )

    def close(self) -> None:
        self.gmsh.finalize()

    def _load_planar(self, path: Path) -> None:
        """Import ``path`` and keep only its planar faces (and their curves and points)."""
        gmsh = self.gmsh
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        volumes = gmsh.model.getEntities(3)
        non_planar = [(2, s) for _, s in gmsh.model.getEntities(2) if gmsh.model.getType(2, s) != "Plane"]
        if volumes:
            gmsh.model.occ.remove(volumes)  # the volume only: its faces stay
        if non_planar:
            # recursive: their curves and points go too, except those still bounding a planar face
            gmsh.model.occ.remove(non_planar, recursive=True)
        gmsh.model.occ.synchronize()

    def describe(self, path: Path) -> PartInfo:
        """The part's faces and the removal's outcome (untimed but for the cold import)."""
        gmsh = self.gmsh
        m = gmsh.model
        gmsh.clear()
        self.loaded = None
        t0 = time.perf_counter()
        m.occ.importShapes(str(path))
        m.occ.synchronize()
        cold = time.perf_counter() - t0
        before = tuple(len(m.getEntities(d)) for d in range(4))
        types = {s: m.getType(2, s) for _, s in m.getEntities(2)}
        planar = [s for s, t in types.items() if t == "Plane"]
        non_planar: dict[str, int] = {}
        for t in types.values():
            if t != "Plane":
                non_planar[t] = non_planar.get(t, 0) + 1
        area = float(sum(m.occ.getMass(2, s) for s in planar))
        bbox = tuple(float(x) for x in m.getBoundingBox(-1, -1))
        bounding = {c for s in planar for _, c in m.getBoundary([(2, s)], oriented=False)}
        volumes = before[3]
        gmsh.clear()
        self._load_planar(path)
        after = tuple(len(m.getEntities(d)) for d in range(4))
        kept = {s for _, s in m.getEntities(2)}
        if kept != set(planar) or any(m.getType(2, s) != "Plane" for s in kept):
            raise RuntimeError(f"after the removal the surfaces are {sorted(kept)}, not the planar {planar}")
        curves = {c for _, c in m.getEntities(1)}
        bounded = {c for s in kept for _, c in m.getBoundary([(2, s)], oriented=False)}
        gmsh.clear()
        return PartInfo(
            path,
            len(planar),
            non_planar,
            volumes,
            area,
            bbox,
            before,  # type: ignore[arg-type]
            after,  # type: ignore[arg-type]
            len(curves - bounded),
            len(bounding - curves),
            cold,
        )

    def load(self, path: Path) -> None:
        """Load ``path``'s planar faces for :meth:`run` with ``faces_only`` (untimed)."""
        self.gmsh.clear()
        self._load_planar(path)
        self.loaded = path

    def run(
        self, path: Path, method: str, h: float, *, faces_only: bool = False, even_curves: bool = False
    ) -> GmshRun:
        """One run. End to end (the default): from ``gmsh.clear()`` to the quads in numpy
        arrays. ``faces_only``: the planar faces already loaded (:meth:`load`, done here
        untimed if another file is loaded) and the previous mesh cleared by
        ``gmsh.model.mesh.clear()`` (untimed), then only ``generate(2)`` and the extraction
        are timed (``import_s`` is 0). Wall time (``perf_counter``) and this process's CPU
        time (``process_time``, ``cpu_s``) are taken over the same span. ``even_curves``:
        every curve gets an even count of segments, ``2 ceil(L / 2 h)`` and at least 2, by
        ``setTransfiniteCurve`` (timed), as ``cad_corpus.py`` gives Blossom full-quad, which
        stops ("1D mesh cannot be divided by 2") at a curve with an odd count."""
        gmsh = self.gmsh
        if faces_only:
            if self.loaded != path:
                self.load(path)
            gmsh.model.mesh.clear()  # untimed: freeing the previous run's mesh is not this run's work
        else:
            gmsh.clear()  # untimed, as above
            self.loaded = None
        gmsh.logger.start()
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            if not faces_only:
                gmsh.clear()
                self._load_planar(path)
            t1 = time.perf_counter()
            self._set_method(method, h)
            if even_curves:
                for _, c in gmsh.model.getEntities(1):  # a loop over CAD edges
                    length = gmsh.model.occ.getMass(1, c)
                    gmsh.model.mesh.setTransfiniteCurve(c, max(2, 2 * math.ceil(length / (2.0 * h))) + 1)
            gmsh.model.mesh.generate(2)
            t2 = time.perf_counter()
            points, quads, ntri, types = self._extract()
            t3, c3 = time.perf_counter(), time.process_time()
            messages = tuple(
                m
                for m in gmsh.logger.get()
                if m.startswith(("Warning", "Error")) and "compatible with transfinite" not in m
            )  # that warning, on every curve, is the even counts set above: they are meshed first
        finally:
            gmsh.logger.stop()
        if not faces_only:
            self.loaded = path
        if even_curves:  # the curves' counts stay set (mesh.clear() keeps them): load afresh next time
            self.loaded = None
        if quads.size and quads.min() < 0:
            raise RuntimeError("a quad refers to a node tag getNodes() did not return")
        other = tuple(t for t in types if t not in (2, 3))
        return GmshRun(h, points, quads, ntri, other, t1 - t0, t2 - t1, t3 - t2, messages, cpu_s=c3 - c0)

    def _set_method(self, method: str, h: float) -> None:
        opt = self.gmsh.option
        opt.setNumber("Mesh.MeshSizeMin", h)
        opt.setNumber("Mesh.MeshSizeMax", h)
        if method == "blossom":
            opt.setNumber("Mesh.Algorithm", 8)  # Frontal-Delaunay for quads
            opt.setNumber("Mesh.RecombineAll", 1)
            opt.setNumber("Mesh.RecombinationAlgorithm", 3)  # Blossom full-quad
            opt.setNumber("Mesh.SubdivisionAlgorithm", 0)
        elif method == "subdivision":
            opt.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
            opt.setNumber("Mesh.RecombineAll", 0)
            opt.setNumber("Mesh.SubdivisionAlgorithm", 1)  # all quadrangles
        else:
            raise ValueError(f"unknown Gmsh method {method!r}")

    def _extract(self) -> tuple[NDArray[np.float64], NDArray[np.int64], int, tuple[int, ...]]:
        """The mesh as (N, 3) points and (M, 4) quads (a node-tag lookup array), the count of
        triangles left and the 2-D element types."""
        mesh = self.gmsh.model.mesh
        tags, coords, _ = mesh.getNodes()
        types = tuple(int(t) for t in mesh.getElementTypes(2))
        _, qnodes = mesh.getElementsByType(3)
        ntri = len(mesh.getElementsByType(2)[0]) if 2 in types else 0
        tags = np.asarray(tags, dtype=np.int64)
        points = np.asarray(coords, dtype=np.float64).reshape(-1, 3)
        lookup = np.full(int(tags.max()) + 1 if tags.size else 1, -1, dtype=np.int64)
        lookup[tags] = np.arange(tags.size, dtype=np.int64)
        quads = lookup[np.asarray(qnodes, dtype=np.int64)].reshape(-1, 4)
        return points, quads, ntri, types

    def calibrate(
        self,
        path: Path,
        method: str,
        target: int,
        area: float,
        *,
        faces_only: bool = False,
        even_curves: bool = False,
    ) -> tuple[GmshRun, list[GmshRun]]:
        """Runs with ``h *= sqrt(count / target)`` (up to :data:`CALIBRATION_RUNS`), from an
        area estimate; then, if still beyond :data:`COUNT_TOLERANCE`, up to as many
        bisections in ``log h`` of the bracket found. A step that leaves the count
        unchanged (a plateau) doubles the next step's exponent. Returns the closest run
        and all runs."""
        # Frontal triangles of size h have area sqrt(3) h^2 / 4: subdivision makes 3 quads
        # of each, Blossom about 1 of 2.
        per_triangle = 3.0 if method == "subdivision" else 0.5
        h = math.sqrt(per_triangle * area / (math.sqrt(3.0) / 4.0) / target)
        return calibrate_size(
            lambda size: self.run(path, method, size, faces_only=faces_only, even_curves=even_curves),
            lambda r: len(r.quads),
            lambda r: r.h,
            h,
            target,
            runs=CALIBRATION_RUNS,
            stop=CALIBRATION_STOP,
            tolerance=COUNT_TOLERANCE,
            on_run=lambda r: log(
                f"    {method}: h = {r.h:.4g} -> {len(r.quads):,} quads ({r.total_s:.2f} s)"
            ),
        )


# --------------------------------------------------------------------------- rows


@dataclass
class Row:
    mesher: str
    h: float | None = None
    summary: Summary | None = None
    time_s: float | None = None
    stages: tuple[float, float, float] | None = None  # Gmsh: import, generate, extract (s)
    note: str = ""  # "n/a (...)", "skipped (...)" or "failed: ..." instead of numbers
    issues: list[str] = field(default_factory=list)
    calibration: str = ""


@dataclass
class SizeResult:
    h: float
    target: int  # the quad count Gmsh is calibrated to
    target_source: str  # "cadquad's count", "nominal" or "A / h^2"
    cadquad: Row
    gmsh: dict[str, Row]

    def ratio(self, method: str) -> float | None:
        g = self.gmsh.get(method)
        c = self.cadquad
        if g is None or g.time_s is None or c.time_s is None or c.time_s <= 0:
            return None
        return g.time_s / c.time_s


@dataclass
class PartResult:
    info: PartInfo | None
    path: Path
    sizes: list[SizeResult]
    error: str = ""


def cadquad_row(path: Path, h: float, repeats: int, notes: Notes, warm: CadquadRun | None) -> Row:
    """cadquad at size ``h``: a warm-up call (or ``warm``, the probe's run), then the best of ``repeats``."""
    try:
        if warm is None:
            warm = cadquad_once(path, h)
        run, t = best_of(lambda: cadquad_once(path, h), repeats)
    except Exception as exc:
        return Row("cadquad", h, note=f"n/a ({_failure(exc)})")
    q = quad_measures(run.points, run.quads)
    return Row("cadquad", h, Summary.of(q), t)


def gmsh_row(session: Gmsh, info: PartInfo, method: str, target: int, repeats: int, notes: Notes) -> Row:
    label = GMSH_METHODS[method]
    try:
        best, runs = session.calibrate(info.path, method, target, info.planar_area)
        cal = ", ".join(f"{r.h:.4g} -> {len(r.quads):,}" for r in runs)
        timed: list[GmshRun] = []

        def once() -> GmshRun:
            r = session.run(info.path, method, best.h)
            timed.append(r)
            return r

        best_of(once, repeats)
        fastest = min(timed, key=lambda r: r.total_s)
        last = timed[-1]
        issues: list[str] = []
        if len(last.quads) != len(best.quads):
            issues.append(
                f"re-run at h = {best.h:.5g} gave {len(last.quads):,} quads, not {len(best.quads):,}"
            )
        dev = len(last.quads) / target - 1.0
        if abs(dev) > COUNT_TOLERANCE:
            issues.append(f"count {len(last.quads):,} is {dev:+.1%} off the target {target:,} (beyond 10 %)")
        if last.triangles:
            issues.append(f"{last.triangles:,} triangles left (not all-quad)")
        if last.other_types:
            issues.append(f"other 2-D element types {last.other_types}")
        if last.messages:
            issues.append(f"{len(last.messages)} Gmsh warning(s)/error(s), first: {last.messages[0][:160]}")
        q = quad_measures(last.points, last.quads)
        return Row(
            label,
            best.h,
            Summary.of(q, last.triangles),
            fastest.total_s,
            (fastest.import_s, fastest.generate_s, fastest.extract_s),
            issues=issues,
            calibration=cal,
        )
    except Exception as exc:  # one Gmsh failure must not stop the run
        return Row(label, note=f"failed: {_failure(exc)}", issues=[f"failed: {_failure(exc)}"])


def run_part(
    session: Gmsh | None,
    path: Path,
    sizes: Sequence[float] | None,
    counts: Sequence[int],
    repeats: int,
    blossom_all: bool,
    notes: Notes,
) -> PartResult:
    if session is None:
        return PartResult(None, path, [], "Gmsh unavailable")
    try:
        info = session.describe(path)
    except Exception as exc:
        return PartResult(None, path, [], f"Gmsh could not read it: {_failure(exc)}")
    area = info.planar_area
    plan: list[tuple[float, int | None, CadquadRun | None]] = []  # (h, nominal count, warm run)
    if sizes:
        plan = [(h, None, None) for h in sizes]
    else:
        for n in counts:
            h = nice(math.sqrt(area / n))
            warm = None
            try:  # one probe call: corrects h by cadquad's own count, and warms cadquad up
                probe = cadquad_once(path, h)
                if len(probe.quads):
                    h2 = nice(h * math.sqrt(len(probe.quads) / n))
                    if h2 != h:
                        h = h2
                    else:
                        warm = probe
            except Exception:
                pass
            plan.append((h, n, warm))

    results: list[SizeResult] = []
    for h, nominal, warm in plan:
        log(f"{path.name}: h = {h:g}: cadquad ...")
        crow = cadquad_row(path, h, repeats, notes, warm)
        if crow.summary is None:
            log(f"cadquad: {crow.note}")
        if crow.summary is not None and crow.summary.quads:
            target, source = crow.summary.quads, "cadquad's count"
        elif nominal is not None:
            target, source = nominal, "nominal (no cadquad mesh)"
        else:
            target, source = max(1, round(area / h**2)), "A / h^2 (no cadquad mesh)"
        grows: dict[str, Row] = {}
        for method in GMSH_METHODS:
            if method == "blossom" and target > BLOSSOM_LIMIT and not blossom_all:
                grows[method] = Row(
                    GMSH_METHODS[method],
                    note=f"skipped ({target:,} > {BLOSSOM_LIMIT:,} quads; --blossom-all runs it)",
                )
                continue
            log(f"{path.name}: h = {h:g}: {method}, target {target:,} quads ...")
            grows[method] = gmsh_row(session, info, method, target, repeats, notes)
        results.append(SizeResult(h, target, source, crow, grows))
    return PartResult(info, path, results)


# --------------------------------------------------------------------------- report

COLUMNS = (
    "mesher",
    "h",
    "quads",
    "/ cadquad",
    "tris left",
    "area",
    "area / planar",
    "max edge / h",
    "min SJ",
    "mean SJ",
    "SJ <= 0",
    "time (ms)",
    "import / generate / extract (ms)",
    "Gmsh / cadquad",
)


def table(header: Sequence[str], rows: Sequence[Sequence[str]], align: Sequence[str]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "| " + " | ".join(align) + " |"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def row_cells(row: Row, sr: SizeResult, planar_area: float) -> list[str]:
    h = "" if row.h is None else f"{row.h:.4g}"
    if row.summary is None:
        note = "n/a (below)" if row.note.startswith("n/a (") and row is sr.cadquad else (row.note or "n/a")
        return [row.mesher, h, note, *[""] * (len(COLUMNS) - 3)]
    s = row.summary
    c = sr.cadquad.summary
    vs = f"{s.quads / c.quads:.3f}" if (c is not None and c.quads and row is not sr.cadquad) else ""
    ratio = ""
    for method, g in sr.gmsh.items():
        if g is row:
            r = sr.ratio(method)
            ratio = "" if r is None else f"{r:.1f} x"
    stages = "" if row.stages is None else " / ".join(f"{1e3 * t:.1f}" for t in row.stages)
    return [
        row.mesher,
        h,
        f"{s.quads:,}",
        vs,
        f"{s.triangles:,}",
        f"{s.area:.6g}",
        f"{s.area / planar_area:.5f}" if planar_area > 0 else "",
        f"{s.max_edge / sr.h:.3f}",
        f"{s.min_sj:.3f}",
        f"{s.mean_sj:.3f}",
        f"{s.inverted:,}",
        "" if row.time_s is None else f"{1e3 * row.time_s:.1f}",
        stages,
        ratio,
    ]


def part_report(p: PartResult) -> list[str]:
    out = [f"### {p.path.name}", ""]
    if p.info is None:
        return out + [f"Not run: {p.error}.", ""]
    i = p.info
    np_desc = ", ".join(f"{n} {t}" for t, n in sorted(i.non_planar.items())) or "none"
    b = i.bbox
    out += [
        f"- `{p.path}`: {i.planar + sum(i.non_planar.values())} faces in {i.volumes} volume(s); "
        f"{i.planar} planar (meshed), non-planar skipped: {np_desc}",
        f"- planar area (OpenCascade `occ.getMass`): {i.planar_area:.6g}; bounding box "
        f"{b[3] - b[0]:.4g} x {b[4] - b[1]:.4g} x {b[5] - b[2]:.4g} (Gmsh's units, mm)",
        f"- Gmsh entities (points, curves, surfaces, volumes): {i.before} after import, {i.after} after "
        f"removing the volume and the non-planar surfaces; {i.missing_curves} planar-face boundary curves "
        f"lost, {i.free_curves} free curves left; cold import + synchronize {1e3 * i.cold_import_s:.1f} ms",
        "",
    ]
    for sr in p.sizes:
        out += [f"#### h = {sr.h:g} (Gmsh calibrated to {sr.target:,} quads: {sr.target_source})", ""]
        rows = [sr.cadquad, *sr.gmsh.values()]
        out += table(
            COLUMNS,
            [row_cells(r, sr, i.planar_area) for r in rows],
            ["---", "---:"] + ["---:"] * (len(COLUMNS) - 2),
        )
        out.append("")
        c = sr.cadquad.summary
        if c is None:
            out.append(f"- cadquad: {sr.cadquad.note or 'n/a'}")
        for method, g in sr.gmsh.items():
            if g.calibration:
                out.append(
                    f"- {GMSH_METHODS[method]} ({GMSH_DETAILS[method]}): calibration h -> quads: {g.calibration}"
                )
            for issue in g.issues:
                out.append(f"  - **issue**: {issue}")
            if c is not None and g.summary is not None and i.planar_area > 0:
                gap = abs(c.area - g.summary.area) / i.planar_area
                if gap > AREA_TOLERANCE:
                    out.append(
                        f"  - **issue**: cadquad's quads cover {c.area:.6g}, {GMSH_METHODS[method]}'s "
                        f"{g.summary.area:.6g} ({gap:.2%} of the planar area apart): not the same faces?"
                    )
        if c is not None and i.planar_area > 0 and abs(c.area / i.planar_area - 1.0) > AREA_TOLERANCE:
            out.append(
                f"- **issue**: cadquad's quads cover {c.area:.6g}, the planar faces {i.planar_area:.6g} "
                f"({c.area / i.planar_area - 1.0:+.2%})"
            )
        if c is not None and c.max_edge > sr.h * (1 + 1e-9):
            out.append(f"- **issue**: a cadquad quad edge of {c.max_edge:.5g} > h = {sr.h:g}")
        out.append("")
    return out


def summary_report(parts: Sequence[PartResult]) -> list[str]:
    header = (
        "part",
        "h",
        "quads cadquad",
        "cadquad (ms)",
        "subdivision (ms)",
        "subdivision / cadquad",
        "Blossom (ms)",
        "Blossom / cadquad",
        f"goal >= {GOAL_RATIO:g} x",
    )
    rows = []
    held = judged = 0
    for p in parts:
        for sr in p.sizes:
            c = sr.cadquad
            cells = [p.path.name, f"{sr.h:g}"]
            cells.append(f"{c.summary.quads:,}" if c.summary else (c.note.split(" (")[0] or "n/a"))
            cells.append("" if c.time_s is None else f"{1e3 * c.time_s:.1f}")
            ratios = []
            for method in GMSH_METHODS:
                g = sr.gmsh.get(method)
                if g is None or g.time_s is None:
                    cells += ["-" if g is None else (g.note.split(" (")[0] or "-"), "-"]
                    continue
                r = sr.ratio(method)
                cells += [f"{1e3 * g.time_s:.1f}", "-" if r is None else f"{r:.1f} x"]
                if r is not None:
                    ratios.append(r)
            if ratios:
                ok = min(ratios) >= GOAL_RATIO
                judged += 1
                held += ok
                cells.append(f"{'yes' if ok else '**no**'} ({min(ratios):.1f} x)")
            else:
                cells.append("-")
            rows.append(cells)
    out = [
        f"## Summary: end-to-end time, Gmsh / cadquad (goal: cadquad at least {GOAL_RATIO:g} x faster)",
        "",
    ]
    out += table(header, rows, ["---"] + ["---:"] * (len(header) - 1))
    out += [
        "",
        f"Goal holds on {held} of {judged} part/size pairs with both meshers timed "
        "(judged against the fastest Gmsh method that ran).",
    ]
    return out


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument(
        "--step",
        type=Path,
        action="append",
        default=None,
        metavar="PATH",
        help="a STEP file (repeatable; default models/cad/l_bracket.step and plate_with_holes.step)",
    )
    parser.add_argument(
        "--size",
        type=float,
        action="append",
        default=None,
        metavar="H",
        help="element size h (repeatable; default per part: about "
        + ", ".join(f"{n:,}" for n in NOMINAL_COUNTS)
        + " cadquad quads)",
    )
    parser.add_argument(
        "--repeats", type=int, default=None, help="timed calls per mesh, best kept (default 3)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="default sizes for about "
        + " and ".join(f"{n:,}" for n in QUICK_COUNTS)
        + " quads; one timed call",
    )
    parser.add_argument(
        "--blossom-all",
        action="store_true",
        help=f"run Gmsh Blossom above {BLOSSOM_LIMIT:,} quads too (slow)",
    )
    args = parser.parse_args(argv)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if repeats < 1:
        parser.error("--repeats must be at least 1")
    if args.size and min(args.size) <= 0:
        parser.error("--size must be positive")
    counts = QUICK_COUNTS if args.quick else NOMINAL_COUNTS

    steps: list[Path] = list(args.step) if args.step else list(DEFAULT_STEPS)
    missing = [p for p in steps if not p.is_file()]
    for p in missing:
        log(f"missing STEP file: {p}")
    steps = [p for p in steps if p.is_file()]
    if not steps:
        parser.error("no STEP file found; give one with --step PATH")

    session: Gmsh | None = None
    gmsh_version, units = "not available", ""
    try:
        session = Gmsh()
        gmsh_version, units = session.version, session.units
    except Exception as exc:
        log(f"Gmsh unavailable: {_failure(exc)}")

    notes = Notes()
    parts: list[PartResult] = []
    t_start = time.perf_counter()
    try:
        for path in steps:
            parts.append(run_part(session, path, args.size, counts, repeats, args.blossom_all, notes))
    finally:
        if session is not None:
            session.close()

    out = ["## cadquad against Gmsh end to end on STEP parts (planar faces only)", ""]
    out.append(
        f"cadquad {cadquad.__version__}, Gmsh {gmsh_version} (General.NumThreads = 1; {units}); "
        f"numpy {np.__version__}, Python {platform.python_version()}, {platform.machine()}, "
        f"{os.cpu_count()} CPUs; times: best of {repeats}, end to end (cadquad: `cadquad.mesh(path, size=h)`; "
        "Gmsh: clear + importShapes + synchronize + removal + generate(2) + getNodes / getElementsByType); "
        "SJ: cadquad's 3-D scaled Jacobian (normal from the diagonals), the same for both meshers; "
        "'/ cadquad': quad count over cadquad's; 'max edge / h': the longest quad edge over cadquad's size h."
    )
    if hasattr(os, "getloadavg"):
        out[-1] += f" Load average {os.getloadavg()[0]:.2f}."
    out.append("")
    if missing:
        out += [f"- missing (skipped): `{p}`" for p in missing] + [""]
    skipped = [
        sr
        for p in parts
        for sr in p.sizes
        if "blossom" in sr.gmsh and sr.gmsh["blossom"].note.startswith("skipped")
    ]
    if skipped:
        out += [
            f"- Gmsh Blossom skipped at {len(skipped)} size(s) above {BLOSSOM_LIMIT:,} quads "
            "(it is slow; `--blossom-all` runs it).",
            "",
        ]
    for p in parts:
        out += part_report(p)
    out += summary_report(parts)
    if notes.items:
        out += [""] + [f"- note: {n}" for n in notes.items]
    out += ["", f"Total run time {time.perf_counter() - t_start:.1f} s."]
    print("\n".join(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
