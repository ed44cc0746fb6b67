"""Sized mapped meshes against Gmsh's Blossom full-quad: the benchmark of issue 13.

Per domain, ``cadquad.mesh(polygon, size=h)`` (the default scheme, smoothing on) and,
with ``--gmsh``, Gmsh 4.15 through its Python API (``geo`` kernel, one thread,
Frontal-Delaunay for quads ``Mesh.Algorithm = 8``, ``Mesh.RecombineAll = 1``, Blossom
full-quad ``Mesh.RecombinationAlgorithm = 3``, uniform size calibrated so its quad
count is within 10 % of cadquad's where it can be). Full-quad meshes at twice the size
and splits each quad into four, so it refuses a boundary curve with an odd number of
segments ("1D mesh cannot be divided by 2"); Gmsh's own 1-D mesh gives every curve an
even count but one segment to a curve shorter than about 0.7 h, whatever h is. So the
harness meshes the curves first, prescribes ``c + 1`` segments
(``setTransfiniteCurve``) on each curve Gmsh gave an odd count ``c`` (in practice
1 -> 2), keeps Gmsh's counts on the others, and meshes; many short sides floor
Blossom's count (2 segments each) above cadquad's. The domains: every bundled convex model and
``--random`` seeded random convex polygons of six families (round, thin down to 10:1,
many-sided, near-triangles, collinear vertices, hulls of random points); ``h`` gives
between 30 and 3000 times ``area / h^2`` (log-uniform, seeded).

Per domain: the scheme that made the mesh and the fallback rules taken
(``m.info.fallbacks``), the quad count over ``area / h^2``, the longest edge over ``h``,
the worst and mean scaled Jacobian (:func:`cadquad.quality.quality`), and the times
(cadquad: ``mesh`` + ``smooth`` stages of ``m.info.timings``; Gmsh: ``generate(2)``).
A domain is *corner-capped* when its sharpest corner ``a`` caps the worst quad of any
mesher at ``sin(a)``: ``sin(a) < 0.9`` (``a`` below about 64 degrees).

The summary: % mapped without fallback, the fallbacks by rule, the count ratio's
distribution, the worst/mean scaled Jacobian deltas against Blossom (capped and not),
and (``--speed``) the time ratios at about 3k and 300k quads on a few domains.

Run from the repository root (the machine may be shared: times are noisy, read ratios)::

    python benchmarks/mapped_vs_blossom.py                    # cadquad only, 300 random
    python benchmarks/mapped_vs_blossom.py --gmsh --speed     # the issue's table
    python benchmarks/mapped_vs_blossom.py --speed --speed-only --targets 3000   # in a fresh process
    python benchmarks/mapped_vs_blossom.py --random 40 --gmsh --list
    python benchmarks/mapped_vs_blossom.py --smoothing        # what smoothing buys, its cost
    python benchmarks/mapped_vs_blossom.py --random 0 --layouts   # the layout search's CPU time
    python benchmarks/mapped_vs_blossom.py --random 40 --generation --times-save a.json  # one tree,
    python benchmarks/mapped_vs_blossom.py --random 40 --generation --times-against a.json  # the other
    python benchmarks/mapped_vs_blossom.py --no-transitions   # before transition patches
    python benchmarks/mapped_vs_blossom.py --bands --list     # with the ogrid@bands layout on
    python benchmarks/mapped_vs_blossom.py --gmsh --limit-gmsh 60   # Blossom on 60 random polygons
    python benchmarks/mapped_vs_blossom.py --save before.json     # on the old code, then on the new:
    python benchmarks/mapped_vs_blossom.py --against before.json  # per-domain quality deltas
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from _gmsh_common import calibrate_size, start_gmsh  # noqa: E402

import cadquad  # noqa: E402
from cadquad.quality import quality  # noqa: E402

CAPPED_SIN = 0.9


def polygon_area(v: np.ndarray) -> float:
    d = v - v[0]
    return 0.5 * abs(float(np.dot(d[:, 0], np.roll(d[:, 1], -1)) - np.dot(np.roll(d[:, 0], -1), d[:, 1])))


def min_angle(v: np.ndarray) -> float:
    a, b = np.roll(v, 1, axis=0) - v, np.roll(v, -1, axis=0) - v
    c = (a * b).sum(axis=1) / (np.hypot(*a.T) * np.hypot(*b.T))
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))).min())


def _ellipse(rng: np.random.Generator, k: int, aspect: float) -> np.ndarray:
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    t = np.unique(np.round(t, 6))
    v = np.c_[np.cos(t), aspect * np.sin(t)]
    r = rng.uniform(0, np.pi)
    rot = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
    return v @ rot.T


def _hull(xy: np.ndarray) -> np.ndarray:
    import shapely

    h = shapely.MultiPoint(xy).convex_hull
    return np.asarray(h.exterior.coords)[:-1][::-1]  # shapely's hull is CW: make it CCW


def _ccw(v: np.ndarray) -> np.ndarray:
    d = v - v[0]
    s = float(np.dot(d[:, 0], np.roll(d[:, 1], -1)) - np.dot(np.roll(d[:, 0], -1), d[:, 1]))
    return v if s > 0 else v[::-1]


def random_polygon(rng: np.random.Generator, family: str) -> np.ndarray:
    if family == "round":
        return _ellipse(rng, int(rng.integers(5, 17)), 1.0)
    if family == "thin":
        return _ellipse(rng, int(rng.integers(4, 13)), float(np.exp(rng.uniform(np.log(0.1), np.log(0.5)))))
    if family == "many":
        return _ellipse(rng, int(rng.integers(20, 65)), float(rng.uniform(0.33, 1.0)))
    if family == "near-triangle":
        ang = np.sort(rng.uniform(0, 2 * np.pi, 3))
        tri = np.c_[np.cos(ang), np.sin(ang)]
        while min_angle(tri) < 12.0:
            ang = np.sort(rng.uniform(0, 2 * np.pi, 3))
            tri = np.c_[np.cos(ang), np.sin(ang)]
        out = []
        for i in range(3):  # a point or two just outside each side, or a corner cut off
            a, b = tri[i], tri[(i + 1) % 3]
            out.append(a)
            for t in np.sort(rng.uniform(0.1, 0.9, int(rng.integers(0, 3)))):
                n = np.array([b[1] - a[1], a[0] - b[0]])
                out.append(a + t * (b - a) + rng.uniform(0.002, 0.03) * n * 4 * t * (1 - t))
        v = _hull(np.array(out))
        return v
    if family == "collinear":
        base = _ellipse(rng, int(rng.integers(3, 9)), float(rng.uniform(0.3, 1.0)))
        out = []
        for i in range(len(base)):
            a, b = base[i], base[(i + 1) % len(base)]
            out.append(a)
            for t in np.sort(
                rng.choice([0.25, 1 / 3, 0.5, 0.6, 0.75], int(rng.integers(0, 3)), replace=False)
            ):
                out.append(a + t * (b - a))
        return np.array(out)
    if family == "hull":
        xy = rng.uniform(0, 1, (int(rng.integers(6, 41)), 2)) * [1.0, float(rng.uniform(0.25, 1.0))]
        return _hull(xy)
    raise ValueError(family)


FAMILIES = ("round", "thin", "many", "near-triangle", "collinear", "hull")


@dataclass
class Domain:
    name: str
    vertices: np.ndarray
    h: float


def domains(n_random: int, seed: int) -> list[Domain]:
    rng = np.random.default_rng(seed)
    out = []
    for name in cadquad.models.names():
        if name in cadquad.models.ALIASES:
            continue
        v = _ccw(np.asarray(cadquad.models.load(name).vertices, dtype=float))
        for per in (60.0, 600.0, 3000.0):  # area / h^2
            out.append(Domain(f"{name}@{per:g}", v, math.sqrt(polygon_area(v) / per)))
    for i in range(n_random):
        fam = FAMILIES[i % len(FAMILIES)]
        v = _ccw(random_polygon(rng, fam))
        per = float(np.exp(rng.uniform(np.log(30), np.log(3000))))
        out.append(Domain(f"{fam}-{i}", v, math.sqrt(polygon_area(v) / per)))
    return out


@dataclass
class Result:
    domain: Domain
    scheme: str = ""
    rules: tuple[str, ...] = ()
    error: str = ""
    quads: int = 0
    count_ratio: float = math.nan  # quads / (area / h^2)
    edge_ratio: float = math.nan  # longest edge / h
    sj_min: float = math.nan
    sj_mean: float = math.nan
    seconds: float = math.nan
    capped: bool = False
    blossom: dict | None = None  # None: not run; {}: Blossom failed at every size tried


def longest(points: np.ndarray, quads: np.ndarray) -> float:
    e = points[np.roll(quads, -1, axis=1)] - points[quads]
    return float(np.hypot(e[..., 0], e[..., 1]).max())


def run_cadquad(d: Domain) -> Result:
    r = Result(d, capped=math.sin(math.radians(min(min_angle(d.vertices), 90.0))) < CAPPED_SIN)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = cadquad.mesh(d.vertices, size=d.h)
    except cadquad.errors.CadquadError as exc:
        r.error = f"{type(exc).__name__}: {exc}"[:120]
        return r
    r.scheme = m.scheme
    r.rules = tuple(f.why.split("(")[-1].split(":")[0] for f in m.info.fallbacks)
    r.quads = len(m.quads)
    r.count_ratio = r.quads / (polygon_area(d.vertices) / d.h**2)
    r.edge_ratio = longest(m.points, m.quads) / d.h
    sj = quality(m)["scaled_jacobian"]
    r.sj_min, r.sj_mean = float(sj.min()), float(sj.mean())
    r.seconds = sum(t for s, t in m.info.timings if s in ("mesh", "smooth"))
    return r


class Blossom:
    def __init__(self) -> None:
        self.gmsh, self.version = start_gmsh()

    def run(self, v: np.ndarray, h: float) -> dict:
        gmsh = self.gmsh
        gmsh.clear()
        gmsh.model.add("p")
        g = gmsh.model.geo
        pts = [g.addPoint(float(x), float(y), 0.0) for x, y in v]
        lines = [g.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        g.addPlaneSurface([g.addCurveLoop(lines)])
        g.synchronize()
        o = gmsh.option
        o.setNumber("Mesh.MeshSizeMin", h)
        o.setNumber("Mesh.MeshSizeMax", h)
        o.setNumber("Mesh.Algorithm", 8)
        o.setNumber("Mesh.RecombineAll", 1)
        o.setNumber("Mesh.RecombinationAlgorithm", 3)
        # Full-quad meshes at twice the size and splits each quad into four, so every
        # curve needs an even number of segments ("1D mesh cannot be divided by 2"
        # otherwise). Gmsh gives each curve an even count except a curve shorter than
        # about 0.7 h, which gets one; those (the odd ones) get one segment more.
        gmsh.model.mesh.generate(1)
        counts = [len(gmsh.model.mesh.getElements(1, line)[1][0]) for line in lines]
        odd = [(line, c) for line, c in zip(lines, counts, strict=True) if c % 2]
        gmsh.model.mesh.clear()
        for line, c in odd:
            gmsh.model.mesh.setTransfiniteCurve(line, c + 2)  # c + 1 segments
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            gmsh.model.mesh.generate(2)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
        except Exception as exc:  # noqa: BLE001 - Gmsh raises a bare Exception
            return {"h": h, "quads": 0, "failed": str(exc)[:120], "bumped": len(odd)}
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        tags = np.asarray(tags, dtype=np.int64)
        xy = np.asarray(xyz).reshape(-1, 3)[:, :2]
        lookup = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        lookup[tags] = np.arange(len(tags))
        types = gmsh.model.mesh.getElementTypes(2)
        q = lookup[np.asarray(gmsh.model.mesh.getElementsByType(3)[1], dtype=np.int64)].reshape(-1, 4)
        ntri = len(gmsh.model.mesh.getElementsByType(2)[0]) if 2 in types else 0
        p = xy[q] - xy[q[:, :1]]
        a2 = (p[:, 2, 0] * p[:, 3, 1] - p[:, 2, 1] * p[:, 3, 0]) + (
            p[:, 1, 0] * p[:, 2, 1] - p[:, 1, 1] * p[:, 2, 0]
        )
        if a2.sum() < 0:
            q = q[:, ::-1]
        sj = quality(cadquad.QuadMesh(points=xy.copy(), quads=np.ascontiguousarray(q)))["scaled_jacobian"]
        return {
            "h": h,
            "quads": len(q),
            "tri": ntri,
            "sj_min": float(sj.min()),
            "sj_mean": float(sj.mean()),
            "seconds": dt,
            "cpu": cpu,
            "edge": longest(xy, q),
            "bumped": len(odd),
        }

    def matched(self, v: np.ndarray, target: int) -> dict:
        h0 = math.sqrt(polygon_area(v) / target)
        best, _ = calibrate_size(lambda h: self.run(v, h), lambda r: r["quads"], lambda r: r["h"], h0, target)
        return {} if best.get("failed") else best  # Blossom refused every size tried: no comparison


def pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def quantiles(a: list[float]) -> str:
    if not a:
        return "-"
    q = np.quantile(a, [0.0, 0.5, 0.9, 0.99, 1.0])
    return " / ".join(f"{x:.2f}" for x in q) + " (min / median / p90 / p99 / max)"


def low_quantiles(a: list[float]) -> str:
    """The low tail (for worst-element qualities): min / p1 / p10 / median."""
    if not a:
        return "-"
    q = np.quantile(a, [0.0, 0.01, 0.1, 0.5])
    return " / ".join(f"{x:.3f}" for x in q) + " (min / p1 / p10 / median)"


def goal(sub: list[Result]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Issue 13's criterion on domains Blossom meshed: the worst and mean scaled Jacobian
    deltas (cadquad - Blossom) and where worst >= Blossom's, mean >= Blossom's - 0.01."""
    dmin = np.array([r.sj_min - r.blossom["sj_min"] for r in sub])
    dmean = np.array([r.sj_mean - r.blossom["sj_mean"] for r in sub])
    return dmin, dmean, dmin >= -1e-9, dmean >= -0.01


def goal_counts(sub: list[Result]) -> str:
    if not sub:
        return "0"
    _, _, w, m = goal(sub)
    return f"{len(sub)}: worst >= {w.sum()}, mean >= -0.01 {m.sum()}, both {(w & m).sum()}"


def summary(results: list[Result], label: str) -> list[str]:
    n = len(results)
    if not n:
        return []
    mapped = [r for r in results if r.scheme == "mapped" and not r.rules]
    lines = [f"== {label}: {n} domains"]
    lines.append(f"mapped without fallback: {len(mapped)} ({pct(len(mapped) / n)})")
    rules = Counter(rule for r in results for rule in r.rules)
    schemes = Counter(r.scheme or "error" for r in results)
    lines.append("final schemes: " + ", ".join(f"{k} {v}" for k, v in schemes.most_common()))
    lines.append("fallback rules: " + (", ".join(f"{k} {v}" for k, v in rules.most_common()) or "none"))
    errors = [r for r in results if r.error]
    for r in errors[:5]:
        lines.append(f"  error {r.domain.name}: {r.error}")
    cr = [r.count_ratio for r in mapped]
    lines.append(f"mapped count / (area/h^2): {quantiles(cr)}")
    if mapped:
        lines.append(
            f"mapped worst / mean SJ (averages): {np.mean([r.sj_min for r in mapped]):.4f} / "
            f"{np.mean([r.sj_mean for r in mapped]):.4f}"
        )
    lines.append(f"mapped longest edge / h:   {quantiles([r.edge_ratio for r in mapped])}")
    allcr = [r.count_ratio for r in results if r.quads]
    lines.append(f"all count / (area/h^2):    {quantiles(allcr)}")
    allw = [r.sj_min for r in results if r.quads]  # every final mesh: the fallbacks' quality too
    lines.append(
        f"all worst SJ:              {low_quantiles(allw)}; under 0.3: {sum(w < 0.3 for w in allw)}, "
        f"under 0.5: {sum(w < 0.5 for w in allw)}"
    )
    tried = [r for r in results if r.blossom is not None and r.quads]
    with_b = [r for r in tried if r.blossom]
    if tried:
        bumped = sum(r.blossom.get("bumped", 0) > 0 for r in with_b)
        off = sum(abs(r.quads / r.blossom["quads"] - 1) > 0.1 for r in with_b)
        lines.append(
            f"Blossom meshed {len(with_b)} of {len(tried)} (short curves given 2 segments on {bumped}; "
            f"triangles left {sum(r.blossom['tri'] for r in with_b)}; count off cadquad's by over 10 % on {off})"
        )
    for group, keep in (("mapped", lambda r: r.scheme == "mapped" and not r.rules), ("all", lambda r: True)):
        for capped in (False, True):
            sub = [r for r in with_b if r.capped == capped and keep(r)]
            if not sub:
                continue
            dmin, dmean, worst_ok, mean_ok = goal(sub)
            what = "corner-capped" if capped else "not capped"
            lines.append(
                f"vs Blossom, {group}, {what} ({len(sub)}): worst SJ delta {quantiles(list(dmin))}; "
                f"mean SJ delta {quantiles(list(dmean))}; worst >= on {worst_ok.sum()}, mean >= -0.01 on "
                f"{mean_ok.sum()}, both on {(worst_ok & mean_ok).sum()}"
            )
            cnt = np.array([r.quads / max(r.blossom["quads"], 1) for r in sub])
            lines.append(f"  count cadquad / Blossom: {quantiles(list(cnt))}")
            sp = np.array([r.blossom["seconds"] / r.seconds for r in sub])
            lines.append(f"  speed Blossom time / cadquad time: {quantiles(list(sp))}")
    return lines


def speed(names: list[str], targets: tuple[int, ...], b: Blossom, repeats: int = 3) -> list[str]:
    lines = [
        f"== speed: generation + smoothing (cadquad) vs generate(2) (Blossom), best of {repeats} each, "
        "interleaved in one run"
    ]
    for name in names:
        v = _ccw(np.asarray(cadquad.models.load(name).vertices, dtype=float))
        for target in targets:
            h = math.sqrt(polygon_area(v) / (target / 1.3))
            m = cadquad.mesh(v, size=h)
            # Blossom's size is corrected once by the square root of the count ratio (a
            # 300k calibration would take many minutes); times are compared per quad.
            g = b.run(v, h)
            gh = h
            if g["quads"] and abs(g["quads"] / len(m.quads) - 1) > 0.1:
                gh = h * math.sqrt(g["quads"] / len(m.quads))
                g = b.run(v, gh)
            times, b_times, cpus, b_cpus = [], [g["seconds"]], [], [g["cpu"]]
            for k in range(repeats):  # alternate the two, so a busy spell hits both alike
                c0 = time.process_time()  # CPU time: less at the mercy of other jobs than wall time
                m = cadquad.mesh(v, size=h)
                cpus.append(time.process_time() - c0)
                times.append(sum(t for s, t in m.info.timings if s in ("mesh", "smooth")))
                if k < repeats - 1:
                    r = b.run(v, gh)
                    b_times.append(r["seconds"])
                    b_cpus.append(r["cpu"])
            t_cq, t_b, c_cq, c_b = min(times), min(b_times), min(cpus), min(b_cpus)
            ratio = (t_b / max(g["quads"], 1)) / (t_cq / len(m.quads))
            c_ratio = (c_b / max(g["quads"], 1)) / (c_cq / len(m.quads))
            stages = ", ".join(f"{s} {t:.3f}s" for s, t in m.info.timings if s in ("mesh", "smooth"))
            lines.append(
                f"{name} ~{target}: cadquad {len(m.quads)} quads {t_cq:.3f}s ({m.scheme}, "
                f"{getattr(m.smoothing, 'kernel', 'numpy')} sweep; last run {stages}); "
                f"Blossom {g['quads']} quads {t_b:.3f}s; per-quad time ratio Blossom / cadquad {ratio:.1f}x; "
                f"CPU (cadquad: the whole mesh() call) {c_cq:.3f}s / {c_b:.3f}s, ratio {c_ratio:.1f}x"
            )
    return lines


def per_domain(r: Result) -> dict | None:
    if not r.quads:
        return None
    return dict(scheme=r.scheme, quads=r.quads, sj_min=r.sj_min, sj_mean=r.sj_mean, edge=r.edge_ratio)


def against(before: dict, results: list[Result]) -> list[str]:
    """Per-domain worst / mean scaled Jacobian deltas of ``results`` against a ``--save``
    file of another run (the code before a change), mapped and the rest apart."""
    lines = [f"== against {len(before)} domains of a saved run (deltas: now - then)"]
    pairs = [(before.get(r.domain.name), per_domain(r)) for r in results]
    pairs = [(a, b) for a, b in pairs if a and b]
    changed = sum(a["scheme"] != b["scheme"] or a["quads"] != b["quads"] for a, b in pairs)
    lines.append(f"{len(pairs)} meshed in both; {changed} with another scheme or count")
    for label, keep in (
        ("mapped", lambda a: a["scheme"] == "mapped"),
        ("others", lambda a: a["scheme"] != "mapped"),
    ):
        sel = [(a, b) for a, b in pairs if keep(a)]
        if not sel:
            continue
        for key, name in (("sj_min", "worst"), ("sj_mean", "mean")):
            d = np.array([b[key] - a[key] for a, b in sel])
            then, now = np.mean([a[key] for a, _ in sel]), np.mean([b[key] for _, b in sel])
            lines.append(
                f"{label} ({len(sel)}) {name} SJ average {then:.4f} -> {now:.4f}; per domain up on "
                f"{(d > 0).sum()}, down on {(d < 0).sum()} ({(d < -0.01).sum()} by over 0.01), "
                f"min {d.min():+.4f}, max {d.max():+.4f}"
            )
    return lines


def smoothing(ds: list[Domain], sweeps: tuple[int, ...] = (1, 2, 3, 5, 10, 30)) -> list[str]:
    """What smoothing buys the mapped meshes (those made without fallback): the worst and
    mean scaled Jacobian unsmoothed and after a fixed number of sweeps (30: the default,
    which stops earlier when the mean gains too little), and the CPU time (best of 2)."""
    rows = []
    for d in ds:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                m0 = cadquad.mesh(d.vertices, size=d.h, smooth=False)
            except cadquad.errors.CadquadError:
                continue
        if m0.scheme != "mapped" or m0.info.fallbacks:
            continue
        sj = quality(m0)["scaled_jacobian"]
        row = {"models": "@" in d.name, "quads": len(m0.quads), 0: (float(sj.min()), float(sj.mean()), 0.0)}
        for n in sweeps:
            cpu = math.inf
            for _ in range(2):
                c0 = time.process_time()
                m = m0.smoothed(max_edge=d.h, sweeps=n)  # as cadquad.mesh smooths it (sweeps aside)
                cpu = min(cpu, time.process_time() - c0)
            sj = quality(m)["scaled_jacobian"]
            row[n] = (float(sj.min()), float(sj.mean()), cpu)
        rows.append(row)
    lines = [f"== smoothing of the mapped meshes: fixed sweeps against the default ({sweeps[-1]})"]
    for models in (True, False):
        sub = [r for r in rows if r["models"] == models]
        if not sub:
            continue
        lines.append(
            f"{'models' if models else 'random'}: {len(sub)} meshes, {sum(r['quads'] for r in sub)} quads"
        )
        for n in (0, *sweeps):
            low_min = sum(r[n][0] < r[sweeps[-1]][0] for r in sub)
            low_mean = sum(r[n][1] < r[sweeps[-1]][1] for r in sub)
            lines.append(
                f"  sweeps {n:2d}: worst SJ {np.mean([r[n][0] for r in sub]):.4f}, mean SJ "
                f"{np.mean([r[n][1] for r in sub]):.4f} (averages), CPU {sum(r[n][2] for r in sub):.2f}s; "
                f"worst below the default's on {low_min}, mean on {low_mean}"
            )
    return lines


def layout_times(names: list[str], target: int = 3000, repeats: int = 10) -> list[str]:
    """CPU time of the layout search (every ``layouts`` call of one ``cadquad.mesh``) and of
    the whole call, best of ``repeats``: run it on two trees to compare them."""
    from cadquad.schemes.mapped import grid

    spent = [0.0]
    search = grid.layouts

    def timed(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        c0 = time.process_time()
        out = search(*args, **kwargs)
        spent[0] += time.process_time() - c0
        return out

    grid.layouts = timed
    lines = [f"== layout search, CPU, best of {repeats} (cadquad at {Path(cadquad.__file__).parent})"]
    try:
        for name in names:
            v = _ccw(np.asarray(cadquad.models.load(name).vertices, dtype=float))
            h = math.sqrt(polygon_area(v) / (target / 1.3))
            best = (math.inf, math.inf)
            for _ in range(repeats):
                spent[0] = 0.0
                c0 = time.process_time()
                m = cadquad.mesh(v, size=h)
                best = (min(best[0], time.process_time() - c0), min(best[1], spent[0]))
            lines.append(
                f"{name}: {len(m.quads)} quads, whole call {best[0]:.4f}s, layout search {best[1]:.4f}s"
            )
    finally:
        grid.layouts = search
    return lines


def generation_times(ds: list[Domain], target: int = 3000, repeats: int = 5) -> dict[str, list]:
    """CPU time (best of ``repeats``) of ``cadquad.mesh(v, size=h)`` unsmoothed (generation) and
    smoothed, at about ``target`` quads, per domain (each model once): name -> [gen, whole, quads, scheme]."""
    out: dict[str, list] = {}
    for d in ds:
        name = d.name.split("@")[0]
        if name in out:
            continue
        h = math.sqrt(polygon_area(d.vertices) / (target / 1.3))
        row: list = []
        for smooth in (False, True):
            best = math.inf
            for _ in range(repeats):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    c0 = time.process_time()
                    m = cadquad.mesh(d.vertices, size=h, smooth=smooth)
                    best = min(best, time.process_time() - c0)
            row.append(best)
        out[name] = [*row, len(m.quads), m.scheme]
    return out


def generation_lines(now: dict[str, list], then: dict[str, list] | None) -> list[str]:
    lines = [f"== generation at ~3k quads, CPU best of 5 (cadquad at {Path(cadquad.__file__).parent})"]
    for label, keep in (("models", lambda k: "-" not in k), ("random", lambda k: "-" in k)):
        for scheme in ("mapped", "pieces"):
            keys = [k for k, r in now.items() if keep(k) and r[3] == scheme]
            if not keys:
                continue
            gen, whole = (sum(now[k][j] for k in keys) for j in (0, 1))
            line = f"{label} meshed {scheme} ({len(keys)}): generation {gen:.3f}s, whole call {whole:.3f}s"
            both = [k for k in keys if then and k in then and then[k][2:] == now[k][2:]]
            if both:
                g0, w0 = (sum(then[k][j] for k in both) for j in (0, 1))
                g1, w1 = (sum(now[k][j] for k in both) for j in (0, 1))
                r = sorted(then[k][0] / now[k][0] for k in both)
                line += (
                    f"; against the saved run on {len(both)} alike: generation {g0:.3f}s -> {g1:.3f}s "
                    f"({g0 / g1:.2f}x, per domain {r[0]:.2f}-{r[-1]:.2f}x, median {r[len(r) // 2]:.2f}x), "
                    f"whole {w0:.3f}s -> {w1:.3f}s ({w0 / w1:.2f}x)"
                )
            lines.append(line)
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=300, help="random convex polygons (default 300)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--gmsh", action="store_true", help="also mesh every domain by Blossom at matched count")
    ap.add_argument("--speed", action="store_true", help="time ratios at ~3k and ~300k quads")
    ap.add_argument("--list", action="store_true", help="one line per domain")
    ap.add_argument(
        "--smoothing", action="store_true", help="what smoothing buys the mapped meshes, and its cost"
    )
    ap.add_argument("--layouts", action="store_true", help="CPU time of the layout search at 3k quads")
    ap.add_argument("--generation", action="store_true", help="CPU time of every domain's call at 3k quads")
    ap.add_argument("--times-save", type=Path, help="write --generation's times to this JSON file")
    ap.add_argument("--times-against", type=Path, help="--generation's times against a --times-save file")
    ap.add_argument(
        "--no-transitions",
        action="store_true",
        help="no transition patches (opposite counts tied, as before)",
    )
    ap.add_argument(
        "--bands", action="store_true", help="the ogrid@bands layout on (ring.BANDS, off by default)"
    )
    ap.add_argument(
        "--limit-gmsh", type=int, default=None, help="only the first N random polygons (with --gmsh)"
    )
    ap.add_argument("--targets", type=int, nargs="+", default=[3000, 300000], help="--speed's quad counts")
    ap.add_argument(
        "--speed-only",
        action="store_true",
        help="--speed in a fresh process: no summary domains meshed first (else the models' 39 meshes are)",
    )
    ap.add_argument(
        "--speed-names",
        nargs="+",
        default=["p5_case09_eight_sided", "p5_case05_six_sided"],
        help="--speed's models, in order",
    )
    ap.add_argument(
        "--save", type=Path, help="write each domain's scheme, count and quality to this JSON file"
    )
    ap.add_argument("--against", type=Path, help="per-domain quality deltas against a --save file (the A/B)")
    args = ap.parse_args(argv)
    if args.no_transitions:  # the counts as before transition patches: every patch's opposite counts tied
        from cadquad.schemes.mapped import layouts as mapped_layouts

        mapped_layouts.TRANSITIONS = False
    if args.bands:  # the O-grid whose ring steps its counts down (a rescue, off by default)
        from cadquad.schemes.mapped import ring

        ring.BANDS = True
    ds = [] if args.speed_only else domains(args.random, args.seed)
    if args.limit_gmsh is not None:  # Blossom on the models and the first N random polygons only
        keep = [d for d in ds if "@" in d.name]
        ds = keep + [d for d in ds if "@" not in d.name][: args.limit_gmsh]
    b = Blossom() if args.gmsh or args.speed else None
    results = []
    for d in ds:
        r = run_cadquad(d)
        if b is not None and args.gmsh and r.quads:
            r.blossom = b.matched(d.vertices, r.quads)
        results.append(r)
        if args.list:
            bl = r.blossom
            print(
                f"{d.name:34s} k={len(d.vertices):3d} amin={min_angle(d.vertices):6.1f} {r.scheme or r.error:8s} "
                f"{','.join(r.rules):18s} q={r.quads:6d} cnt={r.count_ratio:5.2f} edge={r.edge_ratio:5.3f} "
                f"sj={r.sj_min:.3f}/{r.sj_mean:.3f}"
                + (
                    f" | B q={bl['quads']} sj={bl['sj_min']:.3f}/{bl['sj_mean']:.3f} bumped={bl['bumped']}"
                    if bl
                    else " | B failed"
                ),
                flush=True,
            )
    if b is not None:
        print(f"Gmsh {b.version}, Blossom full-quad (Mesh.Algorithm 8, RecombinationAlgorithm 3), 1 thread")
    print(f"cadquad {cadquad.__version__}, seed {args.seed}")
    models = [r for r in results if "-" not in r.domain.name or "@" in r.domain.name]
    models = [r for r in results if "@" in r.domain.name]
    rand = [r for r in results if "@" not in r.domain.name]
    for lines in (summary(models, "bundled models x 3 sizes"), summary(rand, f"{len(rand)} random convex")):
        print("\n".join(lines))
    for fam in FAMILIES:
        sub = [r for r in rand if r.domain.name.startswith(fam + "-")]
        if sub:
            ok = sum(r.scheme == "mapped" and not r.rules for r in sub)
            tried = [r for r in sub if r.blossom is not None]
            blossom = f", Blossom meshed {sum(bool(r.blossom) for r in tried)}/{len(tried)}" if tried else ""
            print(f"  {fam:14s} mapped {ok}/{len(sub)}{blossom}")
            with_b = [r for r in tried if r.blossom]
            if with_b:
                mapped = [r for r in with_b if r.scheme == "mapped" and not r.rules]
                for what, part in (("mapped", mapped), ("all", with_b)):
                    print(
                        f"    vs Blossom, {what}: not capped {goal_counts([r for r in part if not r.capped])}; "
                        f"capped {goal_counts([r for r in part if r.capped])}"
                    )
    if args.save:
        args.save.write_text(json.dumps({r.domain.name: per_domain(r) for r in results}))
    if args.against:
        print("\n".join(against(json.loads(args.against.read_text()), results)))
    if args.smoothing:
        print("\n".join(smoothing(ds)))
    if args.layouts:
        print("\n".join(layout_times(["p5_case09_eight_sided", "p5_case05_six_sided"])))
    if args.generation:
        now = generation_times(ds)
        then = json.loads(args.times_against.read_text()) if args.times_against else None
        print("\n".join(generation_lines(now, then)))
        if args.times_save:
            args.times_save.write_text(json.dumps(now))
    if args.speed:
        print("\n".join(speed(args.speed_names, tuple(args.targets), b)))
    if b is not None:
        b.gmsh.finalize()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
