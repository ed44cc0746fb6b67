"""Element quality benchmark: cadquad's schemes against Gmsh's all-quad meshers at matched counts.

One run, the same inputs for every mesher. The domains are every bundled model
(``cadquad.models.names()`` without the aliases) and this script's own harder
convex polygons (:data:`HARD_DOMAINS`: a 10:1 rectangle, a thin hexagon, the
regular 12- and 24-gons, a pentagon with a 178 degree vertex and an octagon of
aspect 4). Each domain is meshed, to about ``--target`` quads, by

1. cadquad, every scheme of ``cadquad.SCHEMES`` (and ``"mapped"``, marked n/a
   while cadquad rejects it), raw and smoothed (``QuadMesh.smoothed()``, n/a
   while it does not exist), with the even ``n`` whose quad count is closest to
   the target for that scheme; and the default call
   ``cadquad.mesh(domain, divisions=n)`` with no other argument (so
   ``cadquad.DEFAULT_SCHEME``, and the default smoothing once ``mesh`` takes a
   ``smooth=`` argument; an extra ``smooth=True`` row appears if that default
   is off);
2. Gmsh through its Python API: a plane surface of the polygon (``geo``
   kernel, ``General.NumThreads = 1``) meshed (a) by Frontal-Delaunay for quads
   (``Mesh.Algorithm = 8``), ``Mesh.RecombineAll = 1`` and Blossom full-quad
   (``Mesh.RecombinationAlgorithm = 3``), and (b) by subdivision
   (``Mesh.SubdivisionAlgorithm = 1`` after the default 2-D algorithm,
   Frontal-Delaunay, ``Mesh.Algorithm = 6``). The uniform size ``h``
   (``Mesh.MeshSizeMin = Mesh.MeshSizeMax = h``) is calibrated so that the
   count of quads (element type 3) is within 10 % of cadquad's default
   configuration's: ``h *= sqrt(count / target)``, up to 6 runs, the closest
   kept. Triangles left over are counted and reported (there should be none).

Per mesh: the minimum and mean scaled Jacobian (Verdict: nodes
counter-clockwise, ``L_k = P_{k+1} - P_k``, ``a_k = L_{k-1} x L_k``,
``SJ = min_k a_k / (|L_{k-1}| |L_k|)``), the minimum and maximum interior
angle, the mean ``eta = 1 - max_k |90 - theta_k| / 90``, the share of elements
outside CUBIT's acceptable ranges (SJ < 0.5, an angle outside 45..135 degrees,
or an aspect ratio above 4), the inverted elements (SJ <= 0) and the time.
The measures come from ``cadquad.quality`` (for the Gmsh meshes too, as
``cadquad.QuadMesh`` objects).
Times are the best of ``--repeats`` calls: ``cadquad.mesh`` (plus
``smoothed()`` for the smoothed rows) and Gmsh's ``generate(2)`` alone.

Then a summary, one row per domain: cadquad's default against Gmsh Blossom,
and whether the goal holds (cadquad's min SJ >= Blossom's and its mean SJ >=
Blossom's - 0.03), with smoothing time over generation time (goal <= 10 x).
``--pictures DIR`` saves, for the domain where cadquad's default is worst
relative to Blossom (the smallest min-SJ margin), both meshes coloured by
scaled Jacobian.

Run from the repository root::

    python benchmarks/quality_table.py                      # about 3000 quads per domain
    python benchmarks/quality_table.py --quick              # about 600 quads, one timing call
    python benchmarks/quality_table.py --target 4000 --domains six_sided,hard_24gon --pictures /tmp/q
"""

from __future__ import annotations

import argparse
import inspect
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from _gmsh_common import calibrate_size, start_gmsh
from numpy.typing import NDArray

import cadquad
from cadquad.errors import ParameterError
from cadquad.kernels.geometry import signed_area

FULL_TARGET = 3000
QUICK_TARGET = 600
COUNT_TOLERANCE = 0.10  # Gmsh's count must be within 10 % of cadquad's default's
CALIBRATION_STOP = 0.05  # stop calibrating once this close
CALIBRATION_RUNS = 6
MEAN_SJ_SLACK = 0.03  # goal: cadquad's mean SJ >= Blossom's - 0.03
MAX_SMOOTH_RATIO = 10.0  # goal: smoothing time <= 10 x generation time

# CUBIT's acceptable ranges for quadrilaterals.
MIN_ACCEPTABLE_SJ = 0.5
ANGLE_RANGE = (45.0, 135.0)
MAX_ASPECT = 4.0


def _regular(k: int, sx: float = 1.0, sy: float = 1.0, phase: float = 0.0) -> list[tuple[float, float]]:
    t = phase + 2.0 * np.pi * np.arange(k) / k
    return [(float(sx * math.cos(a)), float(sy * math.sin(a))) for a in t]


def _pentagon_178() -> list[tuple[float, float]]:
    # A 2 x 1 rectangle with a roof vertex; each roof side rises 1 degree: the apex is 178 degrees.
    rise = math.tan(math.radians(1.0))
    return [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0 + rise), (0.0, 1.0)]


#: The benchmark's own harder convex domains (counter-clockwise vertices).
HARD_DOMAINS: dict[str, list[tuple[float, float]]] = {
    "hard_rectangle_10to1": [(0.0, 0.0), (10.0, 0.0), (10.0, 1.0), (0.0, 1.0)],
    "hard_thin_hexagon": _regular(6, 5.0, 1.0),  # 10 x 1.73
    "hard_12gon": _regular(12),
    "hard_24gon": _regular(24),
    "hard_pentagon_178deg": _pentagon_178(),
    "hard_octagon_aspect4": _regular(8, 4.0, 1.0, math.pi / 8),
}

COLUMNS = (
    "configuration",
    "n / h",
    "quads",
    "min SJ",
    "mean SJ",
    "min angle",
    "max angle",
    "mean eta",
    "% outside",
    "inverted",
    "time (ms)",
)

GMSH_METHODS = {
    "blossom": "Gmsh Blossom full-quad (Algorithm 8, RecombineAll, RecombinationAlgorithm 3)",
    "subdivision": "Gmsh subdivision (Algorithm 6, SubdivisionAlgorithm 1)",
}


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class Measures:
    """Per-element measures, each of shape (M,)."""

    scaled_jacobian: NDArray[np.float64]
    min_angle: NDArray[np.float64]  # degrees
    max_angle: NDArray[np.float64]  # degrees
    eta: NDArray[np.float64]
    aspect_ratio: NDArray[np.float64]


@dataclass
class MeasureSource:
    """The measures of every mesh, cadquad's and Gmsh's alike: :func:`cadquad.quality`."""

    notes: list[str] = field(default_factory=list)
    name: str = "cadquad.quality"

    def measures(self, mesh: cadquad.QuadMesh) -> Measures:
        r = cadquad.quality(mesh)
        return Measures(
            **{
                name: np.asarray(getattr(r, name), dtype=np.float64).reshape(-1)
                for name in ("scaled_jacobian", "min_angle", "max_angle", "eta", "aspect_ratio")
            }
        )


@dataclass(frozen=True)
class Summary:
    quads: int
    min_sj: float
    mean_sj: float
    min_angle: float
    max_angle: float
    mean_eta: float
    outside: float  # fraction
    inverted: int

    @staticmethod
    def of(q: Measures) -> Summary:
        lo, hi = ANGLE_RANGE
        outside = (
            (q.scaled_jacobian < MIN_ACCEPTABLE_SJ)
            | (q.min_angle < lo)
            | (q.max_angle > hi)
            | ~(q.aspect_ratio <= MAX_ASPECT)
        )
        m = len(q.scaled_jacobian)
        if m == 0:
            nan = float("nan")
            return Summary(0, nan, nan, nan, nan, nan, nan, 0)
        return Summary(
            quads=m,
            min_sj=float(q.scaled_jacobian.min()),
            mean_sj=float(q.scaled_jacobian.mean()),
            min_angle=float(q.min_angle.min()),
            max_angle=float(q.max_angle.max()),
            mean_eta=float(q.eta.mean()),
            outside=float(outside.mean()),
            inverted=int((q.scaled_jacobian <= 0).sum()),
        )


# --------------------------------------------------------------------------- rows


@dataclass
class Row:
    label: str
    size: str = ""  # "n = 24" or "h = 0.0123"
    summary: Summary | None = None
    time_s: float | None = None
    note: str = ""  # "n/a (...)" or the error, shown instead of the numbers
    mesh: cadquad.QuadMesh | None = None
    sj: NDArray[np.float64] | None = None

    def cells(self) -> list[str]:
        if self.summary is None:
            return [self.label, self.size, self.note or "n/a", *[""] * (len(COLUMNS) - 3)]
        s = self.summary
        return [
            self.label + (f" ({self.note})" if self.note else ""),
            self.size,
            f"{s.quads:,}",
            f"{s.min_sj:.3f}",
            f"{s.mean_sj:.3f}",
            f"{s.min_angle:.1f}",
            f"{s.max_angle:.1f}",
            f"{s.mean_eta:.3f}",
            f"{100 * s.outside:.1f}",
            f"{s.inverted}",
            "" if self.time_s is None else f"{1e3 * self.time_s:.2f}",
        ]


def best_of(fn: Callable[[], Any], repeats: int) -> tuple[Any, float]:
    out, best = None, math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def choose_n(make: Callable[[int], cadquad.QuadMesh], target: int, n_max: int = 4096) -> tuple[int, int]:
    """The even n whose quad count is closest to ``target`` (counts grow with n):
    doubling from 2, then bisection on even n. Returns ``(n, count)``."""
    counts: dict[int, int] = {}

    def count(n: int) -> int:
        if n not in counts:
            counts[n] = len(make(n).quads)
        return counts[n]

    n = 2
    while count(n) < target and n < n_max:
        n *= 2
    lo, hi = max(2, n // 2), n
    while hi - lo > 2:
        mid = (lo + hi) // 4 * 2
        if count(mid) < target:
            lo = mid
        else:
            hi = mid
    best = min(counts, key=lambda k: (abs(counts[k] - target), k))
    return best, counts[best]


def _failure(exc: BaseException) -> str:
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return f"failed: {type(exc).__name__}: {msg[:160]}"


def cadquad_rows(
    domain: Any, target: int, repeats: int, src: MeasureSource
) -> tuple[list[Row], Row, float | None, int]:
    """cadquad's rows; returns ``(rows, default row, smoothing / generation ratio, default count)``."""
    rows: list[Row] = []
    schemes = list(cadquad.SCHEMES) + [s for s in ("mapped",) if s not in cadquad.SCHEMES]
    smooth_ratio: float | None = None

    def measured(label: str, n: int, fn: Callable[[], cadquad.QuadMesh], extra_s: float = 0.0) -> Row:
        m, t = best_of(fn, repeats)
        q = src.measures(m)
        return Row(label, f"n = {n}", Summary.of(q), t + extra_s, mesh=m, sj=q.scaled_jacobian)

    for scheme in schemes:
        label = f'scheme="{scheme}"'

        def make(n: int, scheme: str = scheme) -> cadquad.QuadMesh:
            if "smooth" in inspect.signature(cadquad.mesh).parameters:  # raw: no smoothing
                return cadquad.mesh(domain, divisions=n, scheme=scheme, smooth=False)
            return cadquad.mesh(domain, divisions=n, scheme=scheme)

        try:
            n, _ = choose_n(make, target)
            raw = measured(label, n, lambda n=n, make=make: make(n))
        except ParameterError as exc:
            why = "not available yet" if scheme not in cadquad.SCHEMES else _failure(exc)
            rows += [Row(label, note=f"n/a ({why})"), Row(label + " smoothed", note=f"n/a ({why})")]
            continue
        except Exception as exc:
            rows += [Row(label, note=_failure(exc)), Row(label + " smoothed", note="n/a")]
            continue
        rows.append(raw)
        assert raw.mesh is not None and raw.time_s is not None
        if not hasattr(raw.mesh, "smoothed"):
            rows.append(Row(label + " smoothed", f"n = {n}", note="n/a (no QuadMesh.smoothed yet)"))
            continue
        try:
            smooth_best, sm = math.inf, None
            for _ in range(repeats):
                base = make(n)  # a fresh mesh: no cached topology from an earlier call
                t0 = time.perf_counter()
                sm = base.smoothed()
                smooth_best = min(smooth_best, time.perf_counter() - t0)
            assert sm is not None
            q = src.measures(sm)
            rows.append(
                Row(
                    label + " smoothed",
                    f"n = {n}",
                    Summary.of(q),
                    raw.time_s + smooth_best,
                    note="time: mesh + smoothed()",
                    mesh=sm,
                    sj=q.scaled_jacobian,
                )
            )
            if scheme == cadquad.DEFAULT_SCHEME:
                smooth_ratio = smooth_best / raw.time_s
        except (NotImplementedError, AttributeError) as exc:
            rows.append(Row(label + " smoothed", f"n = {n}", note=f"n/a ({type(exc).__name__})"))
        except Exception as exc:
            rows.append(Row(label + " smoothed", f"n = {n}", note=_failure(exc)))

    params = inspect.signature(cadquad.mesh).parameters
    smooth_param = params.get("smooth")
    label = f'default: mesh(d, divisions=n) (scheme="{cadquad.DEFAULT_SCHEME}"'
    label += f", smooth={smooth_param.default!r})" if smooth_param is not None else ")"
    try:
        n, count = choose_n(lambda n: cadquad.mesh(domain, divisions=n), target)
        default = measured(label, n, lambda: cadquad.mesh(domain, divisions=n))
    except Exception as exc:
        default, count = Row(label, note=_failure(exc)), 0
    rows.insert(0, default)
    if smooth_param is not None and not smooth_param.default:
        try:
            n, _ = choose_n(lambda n: cadquad.mesh(domain, divisions=n, smooth=True), target)
            rows.insert(
                1,
                measured(
                    "default scheme, smooth=True", n, lambda: cadquad.mesh(domain, divisions=n, smooth=True)
                ),
            )
        except Exception as exc:
            rows.insert(1, Row("default scheme, smooth=True", note=_failure(exc)))
    return rows, default, smooth_ratio, count


# --------------------------------------------------------------------------- Gmsh


@dataclass
class GmshRun:
    h: float
    points: NDArray[np.float64]
    quads: NDArray[np.int64]
    triangles: int
    other_types: tuple[int, ...]
    generate_s: float
    messages: tuple[str, ...]


@dataclass
class GmshOutcome:
    method: str
    row: Row
    calibration: str  # "h -> quads" of every calibration run
    run: GmshRun | None = None
    issues: list[str] = field(default_factory=list)


class Gmsh:
    """One Gmsh session; every run builds a fresh model."""

    def __init__(self) -> None:
        self.gmsh, self.version = start_gmsh()

    def close(self) -> None:
        self.gmsh.finalize()

    def run(self, vertices: NDArray[np.float64], method: str, h: float, extend: bool = True) -> GmshRun:
        gmsh = self.gmsh
        gmsh.clear()
        gmsh.model.add("polygon")
        g = gmsh.model.geo
        pts = [g.addPoint(float(x), float(y), 0.0) for x, y in vertices]
        k = len(pts)
        lines = [g.addLine(pts[i], pts[(i + 1) % k]) for i in range(k)]
        g.addPlaneSurface([g.addCurveLoop(lines)])
        g.synchronize()
        opt = gmsh.option
        opt.setNumber("Mesh.MeshSizeMin", h)
        opt.setNumber("Mesh.MeshSizeMax", h)
        opt.setNumber("Mesh.MeshSizeExtendFromBoundary", 1 if extend else 0)  # 1 is Gmsh's default
        if method == "blossom":
            opt.setNumber("Mesh.Algorithm", 8)  # Frontal-Delaunay for quads
            opt.setNumber("Mesh.RecombineAll", 1)
            opt.setNumber("Mesh.RecombinationAlgorithm", 3)  # Blossom full-quad
            opt.setNumber("Mesh.SubdivisionAlgorithm", 0)
        elif method == "subdivision":
            opt.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: the default 2-D algorithm
            opt.setNumber("Mesh.RecombineAll", 0)
            opt.setNumber("Mesh.SubdivisionAlgorithm", 1)  # all quadrangles
        else:
            raise ValueError(f"unknown Gmsh method {method!r}")
        gmsh.logger.start()
        try:
            t0 = time.perf_counter()
            gmsh.model.mesh.generate(2)
            dt = time.perf_counter() - t0
            messages = tuple(m for m in gmsh.logger.get() if m.startswith(("Warning", "Error")))
        finally:
            gmsh.logger.stop()
        types = tuple(int(t) for t in gmsh.model.mesh.getElementTypes(2))
        tags, coords, _ = gmsh.model.mesh.getNodes()
        tags = np.asarray(tags, dtype=np.int64)
        xyz = np.asarray(coords, dtype=np.float64).reshape(-1, 3)
        _, qnodes = gmsh.model.mesh.getElementsByType(3)
        ntri = len(gmsh.model.mesh.getElementsByType(2)[0]) if 2 in types else 0
        lookup = np.full(int(tags.max()) + 1 if tags.size else 1, -1, dtype=np.int64)
        lookup[tags] = np.arange(tags.size)
        quads = lookup[np.asarray(qnodes, dtype=np.int64)].reshape(-1, 4)
        if (quads < 0).any():
            raise RuntimeError("a quad refers to a node tag getNodes() did not return")
        return GmshRun(
            h, xyz[:, :2].copy(), quads, ntri, tuple(t for t in types if t not in (2, 3)), dt, messages
        )

    def calibrate(
        self, vertices: NDArray[np.float64], method: str, target: int, extend: bool = True
    ) -> tuple[GmshRun, list[GmshRun]]:
        """Runs with ``h *= sqrt(count / target)`` from an area estimate (up to
        :data:`CALIBRATION_RUNS`); then, if still beyond :data:`COUNT_TOLERANCE` (the count
        jumps when a side's number of segments changes), up to as many bisections in
        ``log h`` of the bracket found. A step that leaves the count unchanged (a plateau)
        doubles the next step's exponent. Returns the closest run and all runs."""
        # Frontal triangles of size h have area sqrt(3) h^2 / 4; subdivision makes 3 quads of each.
        h = math.sqrt(3.0 * abs(signed_area(vertices)) / (math.sqrt(3.0) / 4.0) / target)
        return calibrate_size(
            lambda size: self.run(vertices, method, size, extend),
            lambda r: len(r.quads),
            lambda r: r.h,
            h,
            target,
            runs=CALIBRATION_RUNS,
            stop=CALIBRATION_STOP,
            tolerance=COUNT_TOLERANCE,
        )


def oriented_mesh(run: GmshRun) -> tuple[cadquad.QuadMesh, bool]:
    """A QuadMesh of Gmsh's quads, counter-clockwise: the whole mesh is flipped when its
    total signed area is negative (a clockwise polygon), so a genuinely inverted element
    stays inverted. Returns ``(mesh, flipped)``."""
    p = run.points[run.quads] - run.points[run.quads[:, :1]]
    x, y = p[..., 0], p[..., 1]
    area2 = (x[:, 2] - x[:, 0]) * (y[:, 3] - y[:, 1]) - (y[:, 2] - y[:, 0]) * (x[:, 3] - x[:, 1])
    flipped = bool(area2.sum() < 0)
    quads = run.quads[:, ::-1] if flipped else run.quads
    return cadquad.QuadMesh(points=run.points, quads=np.ascontiguousarray(quads)), flipped


def gmsh_outcome(
    session: Gmsh, vertices: NDArray[np.float64], method: str, target: int, repeats: int, src: MeasureSource
) -> GmshOutcome:
    label = GMSH_METHODS[method]
    try:
        issues: list[str] = []
        best, runs = session.calibrate(vertices, method, target)
        cal = ", ".join(f"{r.h:.4g} -> {len(r.quads):,}" for r in runs)
        extend = True
        if abs(len(best.quads) / target - 1.0) > COUNT_TOLERANCE:
            # The count jumps whenever a side's number of segments changes: the boundary's
            # spacing, extended inwards, sets the size. Try again without extending it.
            alt, alt_runs = session.calibrate(vertices, method, target, extend=False)
            cal += "; with Mesh.MeshSizeExtendFromBoundary = 0: "
            cal += ", ".join(f"{r.h:.4g} -> {len(r.quads):,}" for r in alt_runs)
            msg = (
                f"with Gmsh's defaults the closest count was {len(best.quads):,} "
                f"({len(best.quads) / target - 1.0:+.1%}; the count jumps with each side's number of segments)"
            )
            if abs(len(alt.quads) / target - 1.0) < abs(len(best.quads) / target - 1.0):
                best, extend = alt, False
                msg += "; so this row uses Mesh.MeshSizeExtendFromBoundary = 0 (interior size h, not the boundary's)"
            issues.append(msg)
        timed = [session.run(vertices, method, best.h, extend) for _ in range(repeats)]
        last = timed[-1]
        if len(last.quads) != len(best.quads):
            issues.append(
                f"re-run at h = {best.h:.5g} gave {len(last.quads):,} quads, not {len(best.quads):,}"
            )
        if last.triangles:
            issues.append(f"{last.triangles:,} triangles left (not all-quad)")
        if last.other_types:
            issues.append(f"other 2-D element types {last.other_types}")
        dev = len(last.quads) / target - 1.0
        if abs(dev) > COUNT_TOLERANCE:
            issues.append(f"count {len(last.quads):,} is {dev:+.1%} off cadquad's {target:,} (beyond 10 %)")
        if last.messages:
            issues.append(f"{len(last.messages)} Gmsh warning(s)/error(s), first: {last.messages[0][:160]}")
        mesh, flipped = oriented_mesh(last)
        area = mesh.area
        want = abs(signed_area(vertices))
        if abs(area - want) > 1e-6 * want:
            issues.append(f"quads cover area {area:.9g}, the polygon's is {want:.9g}")
        q = src.measures(mesh)
        notes = ["quads reversed to CCW"] if flipped else []
        if not extend:
            notes.append("MeshSizeExtendFromBoundary = 0")
        note = "; ".join(notes)
        row = Row(
            label,
            f"h = {best.h:.4g}",
            Summary.of(q),
            min(r.generate_s for r in timed),
            note=note,
            mesh=mesh,
            sj=q.scaled_jacobian,
        )
        return GmshOutcome(method, row, cal, last, issues)
    except Exception as exc:  # one domain failing in Gmsh must not stop the run
        return GmshOutcome(method, Row(label, note=_failure(exc)), "", None, [_failure(exc)])


# --------------------------------------------------------------------------- report


@dataclass
class DomainResult:
    name: str
    k: int
    rows: list[Row]
    default: Row
    default_count: int
    smooth_ratio: float | None
    gmsh: dict[str, GmshOutcome]


def table(header: Sequence[str], rows: Sequence[Sequence[str]], align: Sequence[str]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "| " + " | ".join(align) + " |"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def domain_report(d: DomainResult) -> list[str]:
    out = [f"### {d.name} ({d.k} vertices)", ""]
    rows = d.rows + [g.row for g in d.gmsh.values()]
    out += table(COLUMNS, [r.cells() for r in rows], ["---", "---"] + ["---:"] * (len(COLUMNS) - 2))
    out.append("")
    for g in d.gmsh.values():
        cal = g.calibration or "none"
        got = f"{g.row.summary.quads:,} quads" if g.row.summary else "no mesh"
        ratio = (
            f" ({g.row.summary.quads / d.default_count:.3f} x cadquad default's {d.default_count:,})"
            if (g.row.summary and d.default_count)
            else ""
        )
        out.append(f"- {g.method}: {got}{ratio}; calibration h -> quads: {cal}")
        for issue in g.issues:
            out.append(f"  - **issue**: {issue}")
    out.append("")
    return out


def goal(d: DomainResult, row: Row | None = None) -> tuple[bool | None, float | None]:
    """(goal holds, min-SJ margin) for cadquad's default (or ``row``) against Blossom."""
    c, g = (d.default if row is None else row).summary, d.gmsh.get("blossom")
    if c is None or g is None or g.row.summary is None:
        return None, None
    b = g.row.summary
    ok = c.min_sj >= b.min_sj - 1e-9 and c.mean_sj >= b.mean_sj - MEAN_SJ_SLACK - 1e-9
    return ok, c.min_sj - b.min_sj


def best_cadquad(d: DomainResult) -> str:
    """The cadquad row with the best (goal, min SJ, mean SJ), and whether it meets the goal."""
    rows = [r for r in d.rows if r.summary is not None]
    if not rows:
        return "-"

    def key(r: Row) -> tuple[bool, float, float]:
        assert r.summary is not None
        return bool(goal(d, r)[0]), r.summary.min_sj, r.summary.mean_sj

    r = max(rows, key=key)
    ok = goal(d, r)[0]
    assert r.summary is not None
    verdict = "" if ok is None else (": yes" if ok else ": **no**")
    return f"{r.label} ({r.summary.min_sj:.3f} / {r.summary.mean_sj:.3f}){verdict}"


def summary_report(results: Sequence[DomainResult]) -> list[str]:
    header = (
        "domain",
        "quads cadquad / Blossom",
        "min SJ cadquad",
        "min SJ Blossom",
        "mean SJ cadquad",
        "mean SJ Blossom",
        "goal (min >=, mean >= -0.03)",
        "smooth / generate (<= 10 x)",
        "best cadquad row (min / mean SJ): goal",
    )
    rows = []
    held = judged = 0
    for d in results:
        c = d.default.summary
        g = d.gmsh.get("blossom")
        b = g.row.summary if g is not None else None
        ok, _ = goal(d)
        if ok is not None:
            judged += 1
            held += ok
        sr = (
            "n/a"
            if d.smooth_ratio is None
            else f"{d.smooth_ratio:.2f} x ({'yes' if d.smooth_ratio <= MAX_SMOOTH_RATIO else '**no**'})"
        )
        rows.append(
            [
                d.name,
                f"{c.quads:,} / {b.quads:,}" if c and b else (f"{c.quads:,} / -" if c else "-"),
                f"{c.min_sj:.3f}" if c else (d.default.note or "-"),
                f"{b.min_sj:.3f}" if b else (g.row.note if g else "-"),
                f"{c.mean_sj:.3f}" if c else "-",
                f"{b.mean_sj:.3f}" if b else "-",
                "-" if ok is None else ("yes" if ok else "**no**"),
                sr,
                best_cadquad(d),
            ]
        )
    out = ["## Summary: cadquad's default against Gmsh Blossom full-quad", ""]
    out += table(header, rows, ["---"] + ["---:"] * (len(header) - 1))
    out += [
        "",
        f"Goal holds for cadquad's default on {held} of {judged} domains with both meshes. "
        f"Smoothing ratio: `{cadquad.DEFAULT_SCHEME}` smoothed() time over mesh() time.",
    ]
    return out


def save_picture(results: Sequence[DomainResult], folder: Path) -> Path | None:
    """Both meshes of the domain with the smallest min-SJ margin, coloured by scaled Jacobian."""
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    judged = [(goal(d)[1], d) for d in results if goal(d)[1] is not None]
    if not judged:
        return None
    _, d = min(judged, key=lambda t: t[0])
    b = d.gmsh["blossom"].row
    panels = [(d.default, "cadquad default"), (b, "Gmsh Blossom full-quad")]
    low = min(float(r.sj.min()) for r, _ in panels if r.sj is not None)
    norm = Normalize(vmin=min(0.0, low), vmax=1.0)
    p = np.asarray(d.default.mesh.points) if d.default.mesh is not None else np.zeros((1, 2))
    span = np.ptp(p[:, :2], axis=0)
    wide = span[0] > 2.5 * span[1]
    aspect = float(span[0] / span[1]) if span[1] > 0 else 1.0
    fig = Figure(figsize=(10, max(3.5, 2 * 8.5 / aspect + 1.8)) if wide else (12, 5.5), layout="constrained")
    axes = fig.subplots(2, 1) if wide else fig.subplots(1, 2)
    coll = None
    for ax, (row, title) in zip(axes, panels, strict=True):
        assert row.mesh is not None and row.sj is not None and row.summary is not None
        pts = np.asarray(row.mesh.points)[:, :2]
        coll = PolyCollection(
            pts[np.asarray(row.mesh.quads)],
            array=row.sj,
            cmap="viridis",
            norm=norm,
            edgecolors="k",
            linewidths=0.15,
        )
        ax.add_collection(coll)
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_axis_off()
        s = row.summary
        ax.set_title(f"{title}\n{s.quads:,} quads, min SJ {s.min_sj:.3f}, mean SJ {s.mean_sj:.3f}")
    assert coll is not None
    fig.colorbar(coll, ax=list(axes), label="scaled Jacobian", shrink=0.8)
    fig.suptitle(f"{d.name}: where cadquad's default is worst relative to Gmsh Blossom")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"quality_{d.name}.png"
    fig.savefig(path, dpi=150)
    return path


# --------------------------------------------------------------------------- main


def all_domains() -> dict[str, tuple[Any, NDArray[np.float64]]]:
    """Every domain: name -> (what cadquad.mesh is given, the vertices Gmsh is given)."""
    out: dict[str, tuple[Any, NDArray[np.float64]]] = {}
    for name in cadquad.models.names():
        if name in cadquad.models.ALIASES:
            continue
        out[name] = (name, np.asarray(cadquad.models.load(name).vertices, dtype=np.float64))
    for name, v in HARD_DOMAINS.items():
        out[name] = (v, np.asarray(v, dtype=np.float64))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument(
        "--target", type=int, default=None, help=f"quads per domain (default {FULL_TARGET:,})"
    )
    parser.add_argument(
        "--domains", default=None, help="comma-separated domain names (model names, aliases or hard_*)"
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"about {QUICK_TARGET} quads and one timing call per mesh"
    )
    parser.add_argument(
        "--repeats", type=int, default=None, help="timing calls per mesh, best kept (default 3)"
    )
    parser.add_argument("--pictures", type=Path, default=None, metavar="DIR", help="save a PNG into DIR")
    parser.add_argument("--no-gmsh", action="store_true", help="cadquad only")
    args = parser.parse_args(argv)
    target = args.target if args.target is not None else (QUICK_TARGET if args.quick else FULL_TARGET)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if target < 10:
        parser.error("--target must be at least 10")
    if repeats < 1:
        parser.error("--repeats must be at least 1")

    domains = all_domains()
    if args.domains:
        chosen = {}
        for raw in args.domains.split(","):
            name = cadquad.models.ALIASES.get(raw.strip(), raw.strip())
            if name not in domains:
                parser.error(f"unknown domain {raw!r}; choose from: {', '.join(domains)}")
            chosen[name] = domains[name]
        domains = chosen

    src = MeasureSource()
    session: Gmsh | None = None
    gmsh_version = "not run"
    if not args.no_gmsh:
        try:
            session = Gmsh()
            gmsh_version = session.version
        except Exception as exc:
            log(f"Gmsh unavailable: {_failure(exc)}")

    results: list[DomainResult] = []
    t_start = time.perf_counter()
    try:
        for name, (given, vertices) in domains.items():
            log(f"{name}: cadquad ...")
            rows, default, ratio, count = cadquad_rows(given, target, repeats, src)
            gm: dict[str, GmshOutcome] = {}
            if session is not None:
                goal_count = count if count else target
                for method in GMSH_METHODS:
                    log(f"{name}: {method} ...")
                    gm[method] = gmsh_outcome(session, vertices, method, goal_count, repeats, src)
            results.append(DomainResult(name, len(vertices), rows, default, count, ratio, gm))
    finally:
        if session is not None:
            session.close()

    out: list[str] = [f"## cadquad element quality against Gmsh, about {target:,} quads per domain", ""]
    out.append(
        f"cadquad {cadquad.__version__} (schemes {', '.join(cadquad.SCHEMES)}; default {cadquad.DEFAULT_SCHEME!r}), "
        f"Gmsh {gmsh_version}; measures from {src.name}; times: best of {repeats}; "
        f"'% outside': SJ < {MIN_ACCEPTABLE_SJ}, an angle outside {ANGLE_RANGE[0]:g}..{ANGLE_RANGE[1]:g} "
        f"degrees or aspect ratio > {MAX_ASPECT:g} ("
        + "aspect ratio: cadquad.quality's aspect_ratio, see its docstring)."
    )
    out.append("")
    for note in src.notes:
        out += [f"- note: {note}"]
    if src.notes:
        out.append("")
    for d in results:
        out += domain_report(d)
    out += summary_report(results)
    out += ["", f"Total run time {time.perf_counter() - t_start:.1f} s."]
    print("\n".join(out), flush=True)

    if args.pictures is not None:
        path = save_picture(results, args.pictures)
        log(f"picture: {path}" if path else "picture: no domain with both meshes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
