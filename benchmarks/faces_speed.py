"""Faces-only CAD benchmark: the planar faces of a STEP part already read, meshed by cadquad and by Gmsh.

Issue 14's speed goal reads: "Meshing the faces (CAD file already read) at least 3x faster
than Gmsh's Blossom at 5k quads and at least 10x at 250k". This script measures that, side
by side in one process run; ``benchmarks/cad_speed.py`` measures the same parts end to end
from the file and supplies the Gmsh session, the removal of the non-planar surfaces, the
calibration and the quad measures used here (one way of doing each).

Per part (``--step``, repeatable; default :data:`DEFAULT_STEPS`: the two bundled parts and
five corpus parts of different character) and target count (``--quads N``, repeatable;
default about 5k, 50k and 250k quads):

1. cadquad: the STEP file is read once with build123d's ``import_step`` (untimed; its time
   is printed), then ``cadquad.mesh(shape, size=h)`` on the in-memory shape is timed, plus
   ``np.asarray`` of points and quads. ``h = sqrt(A / N)`` for the planar area ``A``,
   corrected once by cadquad's own count (an untimed call; rounded to 3 digits); then an
   untimed warm-up call and the best of ``--repeats`` calls, ``gc.collect()`` before each.
2. Gmsh (``General.NumThreads = 1``): the file is imported and its volumes and non-planar
   surfaces removed as ``cad_speed.py`` does, once, untimed (``Gmsh.load``). Each run clears
   the previous mesh (``gmsh.model.mesh.clear()``, untimed), then times
   ``gmsh.model.mesh.generate(2)`` and the extraction of the quads into numpy arrays.
   Blossom full-quad (``Mesh.Algorithm = 8``, ``Mesh.RecombineAll = 1``,
   ``Mesh.RecombinationAlgorithm = 3``) and, for reference, subdivision (``--method``).
   Where plain Blossom fails on a part (it stops at a curve with an odd count of
   segments: "1D mesh cannot be divided by 2", or leaves surfaces out and misses the count),
   it is run again with every curve given an
   even count by ``setTransfiniteCurve`` inside the timed span, as ``cad_corpus.py`` runs
   it, and the notes say so.
   ``h_gmsh`` is calibrated to within 10 % of cadquad's count (the calibration runs are the
   warm-up), then the best of ``--repeats`` runs.
3. Both clocks for both meshers over the same spans: wall time (``time.perf_counter``) and
   this process's CPU time (``time.process_time``), each the best of the repeats. The
   machine may be shared: CPU time is the steadier of the two, and both are printed.

Printed per part and size: quads both sides, the covered area over the planar faces' exact
area (the same faces must be meshed), seconds both sides (wall and CPU), Gmsh / cadquad
(wall and CPU) and, at the goal's counts, whether it holds. ``--profile`` then profiles
cadquad's call by CPU time (``cProfile`` with ``time.process_time``) per part and size and
prints the top functions by cumulative and by self time, and the self time split between
OpenCascade (OCP, build123d), cadquad's Python code and numpy / shapely / scipy.
``--stages`` prints, per part and size, one call's CPU time by stage, from the reports
``cadquad.mesh(..., progress=f)`` makes (no profiler): the set-up before the first face
(reading the faces and edges from OpenCascade, the interval assignment, the edge
division), the faces' meshing, and the rest (the worst quads raised over all faces, the
per-face checks, the assembly and the final ``validate()`` check).

Run from the repository root::

    python benchmarks/faces_speed.py                       # 7 parts, about 5k, 50k and 250k quads
    python benchmarks/faces_speed.py --quads 5000 --repeats 5 --method blossom
    python benchmarks/faces_speed.py --step models/cad/l_bracket.step --quads 250000 --profile
    python benchmarks/faces_speed.py --quads 5000 --stages --method blossom
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import math
import os
import platform
import pstats
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from _gmsh_common import nice
from cad_speed import GMSH_DETAILS, GMSH_METHODS, Gmsh, GmshRun, Summary, log, quad_measures

import cadquad

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "data" / "corpus"
DEFAULT_STEPS = (
    ROOT / "models" / "cad" / "l_bracket.step",
    ROOT / "models" / "cad" / "plate_with_holes.step",
    CORPUS / "perforated_blank.step",  # one face with 60 holes
    CORPUS / "heatsink_fins.step",  # 138 faces, many thin and long
    CORPUS / "pocketed_block.step",  # 120 small faces at many depths
    CORPUS / "qfn16.step",  # 18 touching solids, tangent arcs
    CORPUS / "flange_chamfered.step",  # a machined part: circles and arcs, few faces
)
COUNTS = (5_000, 50_000, 250_000)
GOALS = {5_000: 3.0, 250_000: 10.0}  # issue 14: Gmsh Blossom / cadquad at these counts
GOAL_BAND = 0.5  # a goal applies to a count within a factor 1.5 of its own
COUNT_TOLERANCE = 0.10
AREA_TOLERANCE = 5e-3  # both meshes must cover the planar faces' area within 0.5 %
TOP = 10  # functions listed per profile


@dataclass(frozen=True)
class Timed:
    """The best wall and the best CPU time (s) of a few runs, and the last run's result."""

    wall: float
    cpu: float
    last: Any


def best_of_both(fn: Callable[[], Any], repeats: int) -> Timed:
    """``repeats`` calls of ``fn``, garbage collected before each; the best wall and the best
    CPU time (each the minimum over the calls)."""
    wall = cpu = math.inf
    out = None
    for _ in range(repeats):
        out = None
        gc.collect()
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        t1, c1 = time.perf_counter(), time.process_time()
        wall, cpu = min(wall, t1 - t0), min(cpu, c1 - c0)
    return Timed(wall, cpu, out)


def goal_for(count: int) -> float | None:
    """Issue 14's ratio for a part meshed with about ``count`` quads, if a goal names it."""
    for n, ratio in GOALS.items():
        if abs(math.log(count / n)) <= math.log(1.0 + GOAL_BAND):
            return ratio
    return None


# --------------------------------------------------------------------------- cadquad


def read_shape(path: Path) -> tuple[Any, float]:
    from build123d import import_step

    t0 = time.perf_counter()
    shape = import_step(str(path))
    return shape, time.perf_counter() - t0


def cadquad_call(shape: Any, h: float) -> tuple[np.ndarray, np.ndarray]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the non-planar faces skipped: named once per part below
        m = cadquad.mesh(shape, size=h)
    return np.asarray(m.points, dtype=np.float64), np.asarray(m.quads, dtype=np.int64)


def size_for(shape: Any, area: float, target: int) -> float:
    """``sqrt(A / N)`` corrected once by cadquad's own count (untimed), to 3 digits."""
    h = nice(math.sqrt(area / target))
    _, quads = cadquad_call(shape, h)
    return nice(h * math.sqrt(len(quads) / target)) if len(quads) else h


def profile(shape: Any, h: float) -> list[str]:
    """cadquad's call at ``h`` under cProfile, by CPU time: the top functions by cumulative and
    self time, and the self time by origin."""
    prof = cProfile.Profile(time.process_time)
    gc.collect()
    prof.enable()
    cadquad_call(shape, h)
    prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values())  # type: ignore[attr-defined]
    origin: dict[str, float] = {}
    for (file, _, func), v in stats.stats.items():  # type: ignore[attr-defined]
        origin[origin_of(file, func)] = origin.get(origin_of(file, func), 0.0) + v[2]
    out = [f"CPU {total:.3f} s under the profiler; self time by origin: "]
    out[0] += ", ".join(
        f"{k} {t:.3f} s ({t / total:.0%})" for k, t in sorted(origin.items(), key=lambda kv: -kv[1])
    )
    for key, title in (("cumulative", "cumulative"), ("tottime", "self")):
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats(key).print_stats(TOP)
        lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
        head = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
        out += ["", f"Top {TOP} by {title} time:", "```", *lines[head : head + TOP + 1], "```"]
    return out


def stages(shape: Any, h: float) -> str:
    """One call's CPU time by stage, from its progress reports (see the module docstring)."""
    marks: list[tuple[str, float]] = []

    def mark(stage: str, done: int, total: int) -> None:
        if stage != "smoothing" and (not marks or marks[-1][0] != stage):  # a stage's first report
            marks.append((stage, time.process_time()))

    gc.collect()
    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cadquad.mesh(shape, size=h, progress=mark)
    c1 = time.process_time()
    names = {
        "meshing faces": "faces meshed",
        "raising the worst quads": "worst quads, checks, assembly, validate",
    }
    cuts = (
        [("set-up (faces and edges read, intervals, edges divided)", c0)]
        + [(names.get(n, n), t) for n, t in marks]
        + [("", c1)]
    )
    parts = [f"{name} {1e3 * (b - a):.0f} ms" for (name, a), (_, b) in zip(cuts[:-1], cuts[1:], strict=True)]
    return f"CPU {1e3 * (c1 - c0):.0f} ms: " + ", ".join(parts)


def origin_of(file: str, func: str) -> str:
    """Where a profiled function's self time is spent."""
    text = f"{file} {func}"
    if "OCP" in text or "build123d" in text:
        return "OpenCascade (OCP / build123d)"
    if "/cadquad/" in file:
        return "cadquad (Python)"
    for lib in ("numpy", "shapely", "scipy"):
        if lib in text:
            return lib
    return "other (Python builtins, interpreter)"


# --------------------------------------------------------------------------- one part


@dataclass
class Result:
    part: str
    faces: int
    nominal: int
    h: float
    quads: int
    area_ratio: float
    cadquad: Timed
    gmsh: dict[str, tuple[GmshRun, float, float, str]]  # method -> (last run, wall, cpu, issue)


def gmsh_side(session: Gmsh, path: Path, method: str, target: int, area: float, repeats: int) -> tuple:
    """Gmsh calibrated to ``target`` quads, then the best of ``repeats`` runs. Blossom that
    fails (a curve with an odd count of segments) is run again, calibration and all, with
    even counts on every curve (``Gmsh.run``'s ``even_curves``), and the table says so."""
    issues = []
    even = False
    try:
        best, _ = session.calibrate(path, method, target, area, faces_only=True)
        failed = "" if matched(best, target) else f"{len(best.quads):,} quads at best, surfaces left out"
    except Exception as exc:
        if method != "blossom":
            raise
        failed = str(exc).splitlines()[0][:80]
    if failed and method == "blossom":
        even = True
        issues.append(f"even curve counts set (plain Blossom failed: {failed})")
        best, _ = session.calibrate(path, method, target, area, faces_only=True, even_curves=True)
    runs = [session.run(path, method, best.h, faces_only=True, even_curves=even) for _ in range(repeats)]
    last = runs[-1]
    if abs(len(last.quads) / target - 1.0) > COUNT_TOLERANCE:
        issues.append(f"{len(last.quads):,} quads, beyond 10 % of {target:,}")
    if last.triangles:
        issues.append(f"{last.triangles:,} triangles left")
    if last.messages:
        issues.append(f"{len(last.messages)} warning(s), first: {last.messages[0][:120]}")
    covered = Summary.of(quad_measures(last.points, last.quads)).area / area
    if abs(covered - 1.0) > AREA_TOLERANCE:
        issues.append(f"the quads cover {covered:.4f} of the planar area")
    wall = min(r.generate_s + r.extract_s for r in runs)
    cpu = min(r.cpu_s for r in runs)
    return last, wall, cpu, "; ".join(issues)


def matched(run: GmshRun, target: int) -> bool:
    """Gmsh's mesh is all quads, its count within :data:`COUNT_TOLERANCE` of ``target``."""
    return abs(len(run.quads) / target - 1.0) <= COUNT_TOLERANCE and not run.triangles


def run_part(
    session: Gmsh,
    path: Path,
    counts: Sequence[int],
    methods: Sequence[str],
    repeats: int,
    prof: bool,
    by_stage: bool = False,
):
    info = session.describe(path)
    shape, read_s = read_shape(path)
    log(f"{path.name}: {info.planar} planar faces, area {info.planar_area:.6g}; import_step {read_s:.3f} s")
    results, profiles = [], []
    for n in counts:
        h = size_for(shape, info.planar_area, n)
        cadquad_call(shape, h)  # warm-up
        c = best_of_both(lambda: cadquad_call(shape, h), repeats)  # noqa: B023 (called here, at once)
        pts, quads = c.last
        s = Summary.of(quad_measures(pts, quads))
        log(f"  h = {h:g}: cadquad {len(quads):,} quads, {c.wall:.3f} s wall, {c.cpu:.3f} s CPU")
        g = {}
        for method in methods:
            try:
                g[method] = gmsh_side(session, path, method, len(quads), info.planar_area, repeats)
                log(f"    {method}: {len(g[method][0].quads):,} quads, {g[method][1]:.3f} s wall")
            except Exception as exc:  # one Gmsh failure must not stop the run
                g[method] = (None, math.nan, math.nan, f"failed: {type(exc).__name__}: {str(exc)[:120]}")
        results.append(Result(path.stem, info.planar, n, h, len(quads), s.area / info.planar_area, c, g))
        log("  " + report(results[-1:], methods)[2])  # the row at once: a long run may be cut short
        if prof:
            profiles += [f"### {path.stem}, h = {h:g}, {len(quads):,} quads", "", *profile(shape, h), ""]
        if by_stage:
            profiles += [f"- {path.stem}, h = {h:g}, {len(quads):,} quads: {stages(shape, h)}"]
    return results, profiles, read_s


# --------------------------------------------------------------------------- report


def seconds(t: float) -> str:
    return "-" if not math.isfinite(t) else (f"{1e3 * t:.0f} ms" if t < 1 else f"{t:.2f} s")


def report(results: Sequence[Result], methods: Sequence[str]) -> list[str]:
    header = ["part (planar faces)", "h", "quads cadquad", "cadquad wall / CPU"]
    for m in methods:
        header += [f"quads {m}", f"{m} wall / CPU", f"{m} / cadquad wall / CPU"]
    header.append("goal (Blossom / cadquad, CPU)")
    rows = [header, ["---"] + ["---:"] * (len(header) - 1)]
    notes = []
    for r in results:
        cells = [
            f"{r.part} ({r.faces})",
            f"{r.h:g}",
            f"{r.quads:,}",
            f"{seconds(r.cadquad.wall)} / {seconds(r.cadquad.cpu)}",
        ]
        for m in methods:
            run, wall, cpu, issue = r.gmsh[m]
            if run is None:
                cells += ["failed", "-", "-"]
            else:
                cells += [
                    f"{len(run.quads):,}",
                    f"{seconds(wall)} / {seconds(cpu)}",
                    f"{wall / r.cadquad.wall:.1f} x / {cpu / r.cadquad.cpu:.1f} x",
                ]
            if issue:
                notes.append(f"- {r.part}, h = {r.h:g}, {GMSH_METHODS[m]}: {issue}")
        goal = goal_for(r.quads)
        b = r.gmsh.get("blossom")
        if goal is None or b is None or b[0] is None:
            cells.append("-")
        elif not matched(b[0], r.quads):
            cells.append("n/a (Blossom's count not matched)")  # a ratio of unlike meshes judges nothing
        else:
            ratio = b[2] / r.cadquad.cpu
            cells.append(f"{'yes' if ratio >= goal else '**no**'} ({ratio:.1f} x of {goal:g} x)")
        if abs(r.area_ratio - 1.0) > AREA_TOLERANCE:
            notes.append(
                f"- {r.part}, h = {r.h:g}: cadquad's quads cover {r.area_ratio:.4f} of the planar area"
            )
        rows.append(cells)
    return ["| " + " | ".join(c) + " |" for c in rows] + ([""] + notes if notes else [])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--step", type=Path, action="append", metavar="PATH", help="a STEP file (repeatable)")
    parser.add_argument(
        "--quads", type=int, action="append", metavar="N", help="about N cadquad quads (repeatable)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per mesh, best kept (default 3)")
    parser.add_argument(
        "--method",
        choices=tuple(GMSH_METHODS),
        action="append",
        help="Gmsh method (repeatable; default both)",
    )
    parser.add_argument("--profile", action="store_true", help="profile cadquad's call per part and size")
    parser.add_argument("--stages", action="store_true", help="cadquad's CPU time by stage per part and size")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    steps = list(args.step or DEFAULT_STEPS)
    missing = [p for p in steps if not p.is_file()]
    if missing:
        parser.error(f"no such STEP file: {missing[0]}")
    counts = tuple(args.quads or COUNTS)
    methods = tuple(dict.fromkeys(args.method or ("blossom", "subdivision")))
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan

    session = Gmsh()
    t_start = time.perf_counter()
    results: list[Result] = []
    profiles: list[str] = []
    reads = []
    failed: list[str] = []
    try:
        for path in steps:
            try:
                res, prof, read_s = run_part(
                    session, path, counts, methods, args.repeats, args.profile, args.stages
                )
            except Exception as exc:  # one part that fails must not stop the run
                failed.append(f"- {path.stem}: not run: {type(exc).__name__}: {str(exc)[:160]}")
                continue
            results += res
            profiles += prof
            reads.append(f"{path.stem} {1e3 * read_s:.0f} ms")
    finally:
        session.close()
    load1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan

    out = ["## cadquad against Gmsh on the planar faces, the CAD file already read", ""]
    out.append(
        f"cadquad {cadquad.__version__}, Gmsh {session.version} (General.NumThreads = 1); numpy {np.__version__}, "
        f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs; load average "
        f"{load0:.2f} at the start, {load1:.2f} at the end. Best of {args.repeats}, wall and CPU "
        "(process_time) each. cadquad: `cadquad.mesh(shape, size=h)` on the shape build123d's `import_step` "
        "read (untimed: " + ", ".join(reads) + "). Gmsh: `generate(2)` + extraction on the planar faces "
        "already imported (" + "; ".join(f"{m}: {GMSH_DETAILS[m]}" for m in methods) + ")."
    )
    from cadquad.kernels import compiled

    out[-1] += (
        f" The worst-quad search's kernel ({compiled.ENV}={os.environ.get(compiled.ENV, 'auto') or 'auto'}): "
        f"{compiled.backend(kernel='worst')} at the end of the run (auto: numpy until the process's numpy searches "
        f"have cost {compiled.LOAD_CPU:g} s of CPU, then numba; the same meshes)."
    )
    out += [
        "",
        *report(results, methods),
        *failed,
        "",
        f"Total run time {time.perf_counter() - t_start:.0f} s.",
    ]
    if profiles:
        out += ["", "## Where cadquad's time goes (CPU time)", "", *profiles]
    print("\n".join(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
