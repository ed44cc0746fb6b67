"""Speed and memory benchmark: cadquad against Gmsh at about a million quads.

One run, one input: the paper's six-sided polygon (the bundled model
``"six_sided"``), meshed to about the same number of quadrilaterals by

1. ``cadquad.mesh("six_sided", divisions=n)``, schemes ``"quads"`` and ``"fan"``
   (one warm-up call, then the median and the best of ``--repeats`` calls), and
   cold: cadquad's per-n index template cache cleared before each call, as a
   program meshing once at this n pays;
2. Gmsh through its Python API, a plane surface of the same polygon with
   (a) ``Mesh.SubdivisionAlgorithm = 1``: the default 2-D algorithm
   (Frontal-Delaunay, ``Mesh.Algorithm = 6``) then every triangle split into three
   quads, the same split cadquad makes; and
   (b) ``Mesh.Algorithm = 8`` (Frontal-Delaunay for quads), ``Mesh.RecombineAll = 1``
   and ``Mesh.RecombinationAlgorithm = 3`` (Blossom full-quad).
   The uniform element size ``h`` (``Mesh.MeshSizeMin = Mesh.MeshSizeMax = h``) is
   calibrated so the quad count (element type 3 only) is within 10 % of
   cadquad's: a coarse run, then ``h`` scaled by the square root of the count
   ratio. Timed: ``gmsh.model.mesh.generate(2)`` alone, and the total with the
   geometry set-up. ``General.NumThreads = 1`` (cadquad is single-threaded too);
   the calibration run at the final size is Gmsh's warm-up;
3. quads per second for each, and cadquad's rate over Gmsh's (goal: at least
   200 x Gmsh's subdivision);
4. the memory-bound floor: the time to allocate (fresh each repeat, as cadquad
   does) and fill arrays of cadquad's output shapes and dtypes, and cadquad's
   time over it (goal: at most 10 x);
5. the peak traced memory (``tracemalloc``; numpy reports its buffers to it) of
   one ``cadquad.mesh`` call over the nbytes of its output arrays (points, quads
   and triangles6; goal: at most 3 x), warm (cached index template, the steady
   state) and cold (template cache cleared first);
6. a markdown table with every number, the goals and the machine.

Rates and ratios use the best time of each (the least disturbed by other load);
medians are shown beside them. Wall-clock timings on a shared machine are noisy:
the load average is printed before and after.

Run from the repository root::

    python benchmarks/speed.py            # about 1M quads (about 7 minutes, mostly Blossom)
    python benchmarks/speed.py --quick    # about 100k quads
    python benchmarks/speed.py --quads 250000 --repeats 9 --no-blossom
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import platform
import statistics
import sys
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:
    import cadquad
except ImportError:  # run as ``python benchmarks/speed.py`` from a checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import cadquad

from cadquad import models
from cadquad.kernels.geometry import signed_area

DOMAIN = "six_sided"
FULL_QUADS = 1_000_000
QUICK_QUADS = 100_000
COUNT_TOLERANCE = 0.10  # Gmsh's quad count must be within 10 % of cadquad's

# Goals.
MIN_SPEEDUP_VS_SUBDIVISION = 200.0
MAX_FLOOR_RATIO = 10.0
MAX_MEMORY_RATIO = 3.0

GMSH_METHODS = {
    "subdivision": "Gmsh subdivision (alg. 6 + SubdivisionAlgorithm=1)",
    "blossom": "Gmsh Frontal-Delaunay quads + Blossom full-quad (alg. 8, RecombinationAlgorithm=3)",
}


# --------------------------------------------------------------------------- timing


@dataclass(frozen=True)
class Timing:
    """Wall-clock times of repeated runs, seconds."""

    times: tuple[float, ...]

    @property
    def best(self) -> float:
        return min(self.times)

    @property
    def median(self) -> float:
        return statistics.median(self.times)


def time_call(fn: Callable[[], Any], setup: Callable[[], None] | None = None) -> float:
    """Seconds of one ``fn()``, garbage collector off (as ``timeit``); ``setup``
    runs before the clock starts, and the result is freed after it stops, so the
    next call allocates afresh."""
    if setup is not None:
        setup()
    gc.collect()
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn()
        elapsed = time.perf_counter() - t0
    finally:
        if enabled:
            gc.enable()
    del out
    return elapsed


def time_repeats(
    fn: Callable[[], Any], repeats: int, warmup: int = 1, setup: Callable[[], None] | None = None
) -> Timing:
    for _ in range(warmup):
        time_call(fn, setup)
    return Timing(tuple(time_call(fn, setup) for _ in range(repeats)))


# -------------------------------------------------------------------------- cadquad


def divisions_for(target_quads: int) -> int:
    """The even ``n`` whose quad count is nearest ``target_quads`` (counts grow as n^2)."""
    per_unit = (
        len(cadquad.mesh(DOMAIN, divisions=2, scheme="quads").quads) / 4.0
    )  # quads / n^2, the paper's scheme
    return max(2, 2 * round(math.sqrt(target_quads / per_unit) / 2))


def output_nbytes(m: cadquad.QuadMesh) -> int:
    t6 = 0 if m.triangles6 is None else m.triangles6.nbytes
    return m.points.nbytes + m.quads.nbytes + t6


def peak_memory(fn: Callable[[], cadquad.QuadMesh], cold: bool) -> tuple[int, int]:
    """Peak bytes traced during one call (above what was live before it) and the
    nbytes of its output arrays. ``cold`` clears cadquad's per-n template cache."""
    if cold:
        _clear_template_cache()
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        m = fn()
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    return peak, output_nbytes(m)


def _clear_template_cache() -> None:
    # A private detail of cadquad (an lru_cache of index arrays per n): clearing it
    # makes the next call pay for, and hold, the template as a first call does.
    from cadquad.schemes.paper import refine as _refine

    clear = getattr(getattr(_refine, "_template", None), "cache_clear", None)
    if clear is not None:
        clear()


# ---------------------------------------------------------------------------- floor


def floor_fill(shapes: Sequence[tuple[tuple[int, ...], type]]) -> Callable[[], list[np.ndarray]]:
    """Allocate fresh arrays of the given shapes and dtypes and write every element."""

    def run() -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for shape, dtype in shapes:
            a: np.ndarray = np.empty(shape, dtype=dtype)
            a.fill(1)
            out.append(a)
        return out

    return run


# ----------------------------------------------------------------------------- gmsh


@dataclass(frozen=True)
class GmshRun:
    size: float
    quads: int
    triangles: int
    generate_s: float
    total_s: float  # geometry set-up + options + generate(2)


@dataclass(frozen=True)
class GmshResult:
    method: str
    size: float
    quads: int
    triangles: int
    generate: Timing
    total: Timing
    calibration: tuple[tuple[float, int], ...]  # (h, quads) of every calibration run


class GmshBench:
    """Meshes the polygon with Gmsh, one fresh model per run."""

    def __init__(self, vertices: np.ndarray, kernel: str = "geo", threads: int = 1) -> None:
        import gmsh

        self.gmsh = gmsh
        self.vertices = np.asarray(vertices, dtype=float)
        self.kernel = kernel
        self.threads = threads
        gmsh.initialize(readConfigFiles=False)
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", threads)

    def close(self) -> None:
        self.gmsh.finalize()

    @property
    def version(self) -> str:
        return self.gmsh.option.getString("General.Version")

    def _geometry(self) -> None:
        g = self.gmsh.model.geo if self.kernel == "geo" else self.gmsh.model.occ
        pts = [g.addPoint(float(x), float(y), 0.0) for x, y in self.vertices]
        k = len(pts)
        lines = [g.addLine(pts[i], pts[(i + 1) % k]) for i in range(k)]
        g.addPlaneSurface([g.addCurveLoop(lines)])
        g.synchronize()

    def _options(self, method: str, h: float) -> None:
        opt = self.gmsh.option
        opt.setNumber("Mesh.MeshSizeMin", h)
        opt.setNumber("Mesh.MeshSizeMax", h)
        if method == "subdivision":
            opt.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: Gmsh's default 2-D algorithm
            opt.setNumber("Mesh.RecombineAll", 0)
            opt.setNumber("Mesh.SubdivisionAlgorithm", 1)  # 1: all quadrangles
        elif method == "blossom":
            opt.setNumber("Mesh.Algorithm", 8)  # 8: Frontal-Delaunay for quads
            opt.setNumber("Mesh.RecombineAll", 1)
            opt.setNumber("Mesh.RecombinationAlgorithm", 3)  # 3: blossom full-quad
            opt.setNumber("Mesh.SubdivisionAlgorithm", 0)
        else:
            raise ValueError(f"unknown Gmsh method {method!r}")

    def run(self, method: str, h: float) -> GmshRun:
        gmsh = self.gmsh
        gmsh.clear()  # frees the previous mesh: outside the clock
        gc.collect()
        t0 = time.perf_counter()
        gmsh.model.add("polygon")
        self._geometry()
        self._options(method, h)
        t1 = time.perf_counter()
        gmsh.model.mesh.generate(2)
        t2 = time.perf_counter()
        quads = len(gmsh.model.mesh.getElementsByType(3)[0])
        triangles = len(gmsh.model.mesh.getElementsByType(2)[0])
        return GmshRun(h, quads, triangles, t2 - t1, t2 - t0)

    def calibrate(self, method: str, target: int, h_guess: float, attempts: int = 4) -> list[GmshRun]:
        """Runs from a coarse size (about target / 25 quads) towards ``target``;
        the last run is at the size used for timing (and is its warm-up)."""
        runs = [self.run(method, h_guess * 5.0)]
        for _ in range(attempts):
            last = runs[-1]
            h = last.size * math.sqrt(max(last.quads, 1) / target)
            runs.append(self.run(method, h))
            if abs(runs[-1].quads / target - 1.0) <= COUNT_TOLERANCE / 2:
                break
        return runs

    def bench(
        self, method: str, target: int, h_guess: float, repeats: int, log: Callable[[str], None]
    ) -> GmshResult:
        cal = self.calibrate(method, target, h_guess)
        for r in cal:
            log(f"  calibrate {method}: h={r.size:.6g} -> {r.quads:,} quads ({r.generate_s:.3f} s)")
        h = cal[-1].size
        runs = [self.run(method, h) for _ in range(repeats)]
        for r in runs:
            log(f"  {method}: generate {r.generate_s:.3f} s, total {r.total_s:.3f} s, {r.quads:,} quads")
        last = runs[-1]
        return GmshResult(
            method=method,
            size=h,
            quads=last.quads,
            triangles=last.triangles,
            generate=Timing(tuple(r.generate_s for r in runs)),
            total=Timing(tuple(r.total_s for r in runs)),
            calibration=tuple((r.size, r.quads) for r in cal),
        )


# -------------------------------------------------------------------------- reports


def machine_info() -> dict[str, str]:
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = str(len(os.sched_getaffinity(0)))
    except AttributeError:
        usable = "?"
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cadquad": cadquad.__version__,
        "platform": platform.platform(),
        "cpu": cpu,
        "cpu count": f"{os.cpu_count()} (usable: {usable})",
    }


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def fmt_rate(r: float) -> str:
    return f"{r / 1e6:.3f} M" if r >= 1e6 else f"{r / 1e3:.1f} k"


def verdict(ok: bool) -> str:
    return "yes" if ok else "**no**"


# ----------------------------------------------------------------------------- main


SCHEMES = ("quads", "fan")


def _cad_fn(n: int, scheme: str) -> Callable[[], cadquad.QuadMesh]:
    return lambda: cadquad.mesh(DOMAIN, divisions=n, scheme=scheme)


def report(
    *,
    n: int,
    n_quads: int,
    n_points: int,
    cad: dict[str, Timing],
    cad_cold: dict[str, Timing],
    floor: Timing,
    mem: dict[tuple[str, str], tuple[int, int]],
    gm: dict[str, GmshResult],
    info: dict[str, str],
    kernel: str,
) -> str:
    """The markdown summary."""
    cad_rate = {s: n_quads / t.best for s, t in cad.items()}
    out: list[str] = []
    w = out.append
    w(f"## cadquad speed: {DOMAIN!r}, n = {n}, {n_quads:,} quads, {n_points:,} points")
    w("")
    w("Rates and ratios from the best time of each; medians beside them.")
    w("")
    w('| run | quads | median (s) | best (s) | quads/s | cadquad "quads" speed-up | cadquad "fan" speed-up |')
    w("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")

    def row(name: str, quads: int, t: Timing) -> None:
        r = quads / t.best
        w(
            f"| {name} | {quads:,} | {t.median:.4f} | {t.best:.4f} | {fmt_rate(r)} | "
            f"{cad_rate['quads'] / r:.1f} | {cad_rate['fan'] / r:.1f} |"
        )

    for s in SCHEMES:
        row(f'cadquad scheme="{s}"', n_quads, cad[s])
    for s in SCHEMES:
        row(f'cadquad scheme="{s}", cold (first call for this n)', n_quads, cad_cold[s])
    row("floor: np.empty + fill of the outputs", n_quads, floor)
    for method, label in (("subdivision", "Gmsh subdivision"), ("blossom", "Gmsh Blossom full-quad")):
        if method in gm:
            g = gm[method]
            row(f"{label}: generate(2)", g.quads, g.generate)
            row(f"{label}: geometry + generate(2)", g.quads, g.total)
    w("")
    w("| goal | target | " + " | ".join(f'scheme="{s}"' for s in SCHEMES) + " |")
    w("| --- | --- | " + " | ".join("---:" for _ in SCHEMES) + " |")
    if "subdivision" in gm:
        g = gm["subdivision"]
        sub_rate = g.quads / g.generate.best
        cells = [
            f"{cad_rate[s] / sub_rate:.0f} x ({verdict(cad_rate[s] / sub_rate >= MIN_SPEEDUP_VS_SUBDIVISION)})"
            for s in SCHEMES
        ]
        w(
            f"| quads/s over Gmsh subdivision's (generate) | >= {MIN_SPEEDUP_VS_SUBDIVISION:.0f} x | "
            + " | ".join(cells)
            + " |"
        )
    if "blossom" in gm:
        g = gm["blossom"]
        bl_rate = g.quads / g.generate.best
        cells = [f"{cad_rate[s] / bl_rate:.0f} x" for s in SCHEMES]
        w("| quads/s over Gmsh Blossom full-quad's (generate) | (none) | " + " | ".join(cells) + " |")
    cells = [
        f"{cad[s].best / floor.best:.1f} x ({verdict(cad[s].best / floor.best <= MAX_FLOOR_RATIO)})"
        for s in SCHEMES
    ]
    w(f"| time over the memory-bound floor's | <= {MAX_FLOOR_RATIO:.0f} x | " + " | ".join(cells) + " |")
    for state, what in (("warm", "warm: template cached"), ("cold", "cold: first call for this n")):
        cells = []
        for s in SCHEMES:
            peak, nbytes = mem[(s, state)]
            ratio = peak / nbytes
            cells.append(
                f"{ratio:.2f} x ({verdict(ratio <= MAX_MEMORY_RATIO)}; {peak / 2**20:.1f} / {nbytes / 2**20:.1f} MiB)"
            )
        w(
            f"| peak traced memory over output nbytes ({what}) | <= {MAX_MEMORY_RATIO:.0f} x | "
            + " | ".join(cells)
            + " |"
        )
    w("")
    if gm:
        w("| Gmsh run | h | quads | triangles left | count / cadquad's | calibration (h -> quads) |")
        w("| --- | ---: | ---: | ---: | ---: | --- |")
        for method, g in gm.items():
            dev = g.quads / n_quads
            ok = abs(dev - 1.0) <= COUNT_TOLERANCE
            cal = ", ".join(f"{h:.4g} -> {q:,}" for h, q in g.calibration)
            w(
                f"| {method} | {g.size:.5g} | {g.quads:,} | {g.triangles:,} | "
                f"{dev:.3f} ({'within' if ok else '**outside**'} {COUNT_TOLERANCE:.0%}) | {cal} |"
            )
        w("")
        w(
            f"Gmsh: {kernel!r} kernel, General.NumThreads = 1, Mesh.MeshSizeMin = Mesh.MeshSizeMax = h, "
            "other options default; the last calibration run is the warm-up."
        )
        w("")
    w("| machine | |")
    w("| --- | --- |")
    for k, v in info.items():
        w(f"| {k} | {v} |")
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick", action="store_true", help=f"about {QUICK_QUADS:,} quads instead of {FULL_QUADS:,}"
    )
    parser.add_argument("--quads", type=int, default=None, help="target quad count (overrides --quick)")
    parser.add_argument("--repeats", type=int, default=7, help="timed cadquad and floor calls (default 7)")
    parser.add_argument("--gmsh-repeats", type=int, default=3, help="timed Gmsh subdivision runs (default 3)")
    parser.add_argument(
        "--blossom-repeats",
        type=int,
        default=1,
        help="timed Gmsh Blossom runs (default 1: about 2.5 min each at 1M quads)",
    )
    parser.add_argument("--no-gmsh", action="store_true", help="skip Gmsh altogether")
    parser.add_argument(
        "--no-blossom", action="store_true", help="skip Gmsh's Blossom full-quad (the slowest)"
    )
    parser.add_argument(
        "--kernel", choices=("geo", "occ"), default="geo", help="Gmsh geometry kernel (default geo)"
    )
    args = parser.parse_args(argv)
    if min(args.repeats, args.gmsh_repeats, args.blossom_repeats) < 1:
        parser.error("repeats must be at least 1")
    target = args.quads if args.quads is not None else (QUICK_QUADS if args.quick else FULL_QUADS)
    if target < 100:
        parser.error("--quads must be at least 100")

    def log(msg: str) -> None:
        print(msg, flush=True)

    info = machine_info()
    load_before = load_average()
    log(f"target ~{target:,} quads on {DOMAIN!r}; load average {load_before}")

    # ---- cadquad: warm-up, then timed calls
    n = divisions_for(target)
    cad: dict[str, Timing] = {}
    cad_cold: dict[str, Timing] = {}
    for scheme in SCHEMES:
        cad[scheme] = t = time_repeats(_cad_fn(n, scheme), args.repeats)
        log(
            f"cadquad {scheme}: best {t.best * 1e3:.1f} ms, median {t.median * 1e3:.1f} ms "
            f"({', '.join(f'{x * 1e3:.1f}' for x in t.times)} ms)"
        )
    for scheme in SCHEMES:
        cad_cold[scheme] = t = time_repeats(_cad_fn(n, scheme), args.repeats, setup=_clear_template_cache)
        log(f"cadquad {scheme}, cold (template cache cleared before each call): best {t.best * 1e3:.1f} ms")
    ref = _cad_fn(n, "quads")()
    other = _cad_fn(n, "fan")()
    assert ref.triangles6 is not None and other.triangles6 is not None
    assert ref.points.shape == other.points.shape and ref.quads.shape == other.quads.shape
    n_quads, n_points = len(ref.quads), len(ref.points)
    shapes = [(ref.points.shape, np.float64), (ref.quads.shape, np.int64), (ref.triangles6.shape, np.int64)]
    log(f"n = {n}: {n_quads:,} quads, {n_points:,} points, {len(ref.triangles6):,} six-node triangles")
    del ref, other

    # ---- memory-bound floor
    floor = time_repeats(floor_fill(shapes), args.repeats)
    log(f"floor: best {floor.best * 1e3:.1f} ms, median {floor.median * 1e3:.1f} ms")

    # ---- peak memory of one call
    mem: dict[tuple[str, str], tuple[int, int]] = {}
    for scheme in SCHEMES:
        for state in ("warm", "cold"):
            mem[(scheme, state)] = peak, nbytes = peak_memory(_cad_fn(n, scheme), cold=state == "cold")
            log(
                f"peak memory {scheme} ({state}): {peak / 2**20:.1f} MiB for {nbytes / 2**20:.1f} MiB of output"
            )

    # ---- Gmsh
    gm: dict[str, GmshResult] = {}
    gmsh_version = "not run"
    if not args.no_gmsh:
        vertices = np.asarray(models.load(DOMAIN).vertices, dtype=float)
        # Subdivision gives about 3 A / (sqrt(3) h^2 / 4) quads: a starting guess only.
        h_guess = math.sqrt(3.0 * abs(signed_area(vertices)) / (math.sqrt(3.0) / 4.0) / n_quads)
        bench = GmshBench(vertices, kernel=args.kernel, threads=1)
        gmsh_version = bench.version
        try:
            for method in ["subdivision"] + ([] if args.no_blossom else ["blossom"]):
                log(f"{GMSH_METHODS[method]} ...")
                repeats = args.gmsh_repeats if method == "subdivision" else args.blossom_repeats
                gm[method] = g = bench.bench(method, n_quads, h_guess, repeats, log)
                dev = g.quads / n_quads - 1.0
                if abs(dev) > COUNT_TOLERANCE:
                    log(
                        f"WARNING: Gmsh {method} gave {g.quads:,} quads, {dev:+.1%} off cadquad's {n_quads:,}"
                    )
                else:
                    log(f"  quad count within {COUNT_TOLERANCE:.0%} of cadquad's ({dev:+.2%})")
        finally:
            bench.close()

    info = {
        **info,
        "gmsh": gmsh_version,
        "load average (before / after)": f"{load_before} / {load_average()}",
    }
    log("")
    log(
        report(
            n=n,
            n_quads=n_quads,
            n_points=n_points,
            cad=cad,
            cad_cold=cad_cold,
            floor=floor,
            mem=mem,
            gm=gm,
            info=info,
            kernel=args.kernel,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
