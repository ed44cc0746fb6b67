"""Should ``layers=1`` be the default? cadquad with ``layers=0`` and ``layers=1`` (and 2) side by side, one run.

Issue 14 asks for rows of quads along every boundary loop "with a sensible default" and, as
goals, at least 95 % of the quads touching a straight boundary with both angles there
within 90 +- 20 degrees, a worst and a mean scaled Jacobian at least Blossom's at matched
counts, and fewer irregular interior nodes than Blossom's. This script measures what
making ``layers=1`` the default would do; it changes nothing.

1. **CAD** (``--no-cad`` skips it): every part of ``tests/data/corpus`` (as
   ``benchmarks/cad_corpus.py`` reads them: ``cadquad.mesh(path, size=h)`` end to end, ``h =
   diagonal / D`` rounded to 3 digits, ``D`` of ``--divisions``, default 25 and 80) and of
   ``models/cad``, each meshed with ``layers=0`` and ``layers=1``, the two alternating per
   part, best CPU time (``time.process_time``) of ``--repeats`` calls each. Per mesh: flat faces
   lost (flat by ``cad_corpus.is_flat``, not among ``m.cad.faces``), quads, worst / mean
   scaled Jacobian (``cad_corpus.scaled_jacobian``), the share of the quads of the faces the
   pieces meshed (``m.cad.face_schemes == "pieces"``) touching a straight CAD edge (``LINE``)
   whose two angles there are both within 90 +- 20 degrees (the metric of
   ``benchmarks/layers_quality.py``, in 3-D), irregular interior nodes (on no CAD edge, not in
   four quads), rows cut (``layers-cut`` fallbacks), and whether ``validate()`` passes, the
   warnings, ``m.cad.unmapped`` and ``m.cad.face_schemes`` change.
2. **Random regions** (``--regions N``, default 120, ``--seed``): plates with random circular,
   rectangular and slot holes, notched plates (rectangular notches, maybe holes) and concave
   random star polygons (maybe a hole), at random sizes; circles as polygons whose facets
   are under 1 and near the size, straight sides (at least 1 long) as in
   ``layers_quality.py``. Each meshed with ``layers`` 0, 1, 2: the same metrics (the
   straight-side share by ``layers_quality.measure``), any exception, ``validate()``.
3. **Gmsh Blossom** (``--gmsh K``, default 30: the first K regions): Gmsh 4.15's
   Frontal-Delaunay for quads with Blossom full-quad (``layers_quality.calibrated_gmsh``: its
   circles true circles, a uniform size calibrated to within 10 % of cadquad's ``layers=1``
   count).

Run: ``python benchmarks/layers_default.py [--quick] [--regions 120] [--gmsh 30] [--repeats 2]``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

import cadquad
from cadquad.errors import CadquadError
from cadquad.quadmesh import QuadMesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
import layers_quality as lq  # noqa: E402
from cad_corpus import corpus_files, describe, first_line, nice, scaled_jacobian  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models" / "cad"
QUICK_PARTS = ("perforated_blank", "horn_plate", "tangent_holes", "fillet_bracket", "plate_with_holes")
GOAL_SHARE = 0.95  # issue 14: straight-side quads at 90 +- 20
ANGLE_OK = 20.0  # degrees off 90
WORSE = 0.02  # a worst / mean scaled Jacobian lower by more than this counts as worse
NEAR_DEGENERATE = 0.1  # a quad this bad is nearly a triangle (a corner near 180 degrees)


# --------------------------------------------------------------------------- CAD metrics


def line_edge_sets(path: Path) -> list[str]:
    """The names (``edge_j``) of the part's straight CAD edges, as cadquad numbers them."""
    from build123d import import_brep, import_step

    from cadquad.cad.occ_topology import topology

    shape = import_brep(path) if path.suffix == ".brep" else import_step(path)
    return [f"edge_{j}" for j, e in enumerate(topology(shape, curved_areas=False).edges) if e.kind == "LINE"]


@dataclass
class CadMeasured:
    quads: int = 0
    min_sj: float = math.nan
    mean_sj: float = math.nan
    share: float = math.nan
    touching: int = 0
    irregular: int = 0
    cut: int = 0
    worst_face: str = ""
    worst_depth: float = math.nan  # the worst quad's centre's distance to the nearest CAD-edge node, in sizes


def angles_3d(xy: np.ndarray) -> np.ndarray:
    """Interior angle (degrees) at each corner of each quad, (M, 4), from (M, 4, 3) corners."""
    v_prev = np.roll(xy, 1, axis=1) - xy
    v_next = np.roll(xy, -1, axis=1) - xy
    cos = (v_prev * v_next).sum(axis=2) / (np.linalg.norm(v_prev, axis=2) * np.linalg.norm(v_next, axis=2))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def measure_cad(m: QuadMesh, lines: list[str], h: float) -> CadMeasured:
    p, q = np.asarray(m.points), np.asarray(m.quads)
    names = list(m.cad.faces)
    face_of = np.full(len(q), -1, dtype=np.int64)
    for i, name in enumerate(names):  # a loop over CAD faces
        face_of[m.cell_sets[name]] = i
    sj = scaled_jacobian(p, q)
    out = CadMeasured(quads=len(q), min_sj=float(sj.min()), mean_sj=float(sj.mean()))
    out.worst_face = (
        f"{names[face_of[int(np.argmin(sj))]]} ({m.cad.face_schemes[face_of[int(np.argmin(sj))]]})"
    )
    # A face's boundary sides: in one quad of that face.
    sides = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    face_side = np.repeat(face_of, 4)
    key = np.column_stack([face_side, np.sort(sides, axis=1)])
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = np.flatnonzero(counts[inv.ravel()] == 1)
    pieces = np.array([s == "pieces" for s in m.cad.face_schemes], dtype=bool)
    boundary = boundary[pieces[face_side[boundary]]]
    straight = np.zeros(len(boundary), dtype=bool)
    a, b = sides[boundary, 0], sides[boundary, 1]
    for name in lines:  # a loop over straight CAD edges
        if name in m.point_sets:
            on = m.point_sets[name]
            straight |= np.isin(a, on) & np.isin(b, on)
    hit = boundary[straight]
    quad_of, corner = hit // 4, hit % 4
    ang = angles_3d(p[q])
    good = (np.abs(ang[quad_of, corner] - 90) <= ANGLE_OK) & (
        np.abs(ang[quad_of, (corner + 1) % 4] - 90) <= ANGLE_OK
    )
    touching = np.unique(quad_of)
    ok = np.setdiff1d(np.unique(quad_of[good]), np.unique(quad_of[~good]))
    out.touching = len(touching)
    out.share = len(ok) / len(touching) if len(touching) else math.nan
    on_edge = np.zeros(len(p), dtype=bool)
    for name in m.point_sets:  # a loop over set names
        if name.startswith("edge_"):
            on_edge[m.point_sets[name]] = True
    valence = np.bincount(q.ravel(), minlength=len(p))
    out.irregular = int(((valence != 4) & ~on_edge & (valence > 0)).sum())
    centre = p[q[int(np.argmin(sj))]].mean(axis=0)
    out.worst_depth = float(np.linalg.norm(p[on_edge] - centre, axis=1).min() / h)
    out.cut = sum("layers-cut" in f.why for f in m.info.fallbacks)
    return out


@dataclass
class CadRun:
    time_s: float = math.inf
    error: str = ""
    lost: int = 0
    valid: str = "yes"
    warnings: frozenset[str] = frozenset()
    unmapped: tuple[str, ...] = ()
    schemes: tuple[str, ...] = ()
    faces: tuple[str, ...] = ()
    r: CadMeasured = field(default_factory=CadMeasured)
    cuts: list[str] = field(default_factory=list)


def cad_once(path: Path, h: float, layers: int) -> tuple[Any, float, list[str]]:
    seen: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.process_time()
        try:
            out: Any = cadquad.mesh(str(path), size=h, layers=layers)
        except Exception as exc:  # recorded: one part must not stop the run
            out = exc
        t = time.process_time() - t0
    seen = [str(w.message).split(":")[0] for w in caught if "non-planar face" not in str(w.message)]
    return out, t, seen


def cad_part(path: Path, h: float, repeats: int, info: Any, lines: list[str]) -> dict[int, CadRun]:
    runs = {0: CadRun(), 1: CadRun()}
    last: dict[int, Any] = {}
    for _ in range(repeats):  # alternating: the same load for both
        for k in (0, 1):
            out, t, seen = cad_once(path, h, k)
            runs[k].time_s = min(runs[k].time_s, t)
            last[k] = (out, seen)
    for k, run in runs.items():
        out, seen = last[k]
        run.warnings = frozenset(seen)
        if isinstance(out, BaseException):
            tag = type(out).__name__ if isinstance(out, CadquadError) else f"{type(out).__name__} (a bug)"
            run.error = f"{tag}: {first_line(out)}"
            run.lost = info.n_flat
            continue
        m = out
        meshed = [int(n.split("_")[1]) for n in m.cad.faces]
        run.lost = info.n_flat - int(info.flat[meshed].sum())
        run.unmapped, run.schemes, run.faces = m.cad.unmapped, m.cad.face_schemes, m.cad.faces
        try:
            m.validate()
        except CadquadError as exc:
            run.valid = f"no: {first_line(exc)}"
        run.r = measure_cad(m, lines, h)
        run.cuts = [f.why for f in m.info.fallbacks if "layers-cut" in f.why]
    return runs


def fmt(x: float, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:.1f}"


def cad_section(parts: list[Path], divisions: list[float], repeats: int) -> None:
    print("\n## CAD parts: layers=0 -> layers=1\n")
    print(
        f"cpu {os.cpu_count()}, load {os.getloadavg()[0]:.2f}; CPU time best of {repeats}, alternating per part\n"
    )
    print(
        "| part | D | h | quads | worst SJ | mean SJ | pieces' straight quads at 90+-20 % (of) | "
        "irregular interior | cut | CPU s | lost | valid | changes |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    infos = {p: describe(p) for p in parts}
    lines = {p: line_edge_sets(p) for p in parts}
    for d in divisions:
        rows: list[tuple[str, dict[int, CadRun]]] = []
        for path in parts:  # a loop over parts
            info = infos[path]
            h = nice(info.diagonal / d)
            runs = cad_part(path, h, repeats, info, lines[path])
            rows.append((path.stem, runs))
            a, b = runs[0], runs[1]
            change = []
            if a.warnings != b.warnings:
                change.append(f"warnings {sorted(a.warnings ^ b.warnings)}")
            if a.unmapped != b.unmapped:
                change.append(f"unmapped {len(a.unmapped)} -> {len(b.unmapped)}")
            if a.schemes != b.schemes:
                change.append("face schemes")
            if a.error or b.error:
                change.append(f"errors: {a.error or '-'} / {b.error or '-'}")
            print(
                f"| {path.stem} | {d:g} | {h:g} | {a.r.quads} -> {b.r.quads} | {fmt(a.r.min_sj)} -> {fmt(b.r.min_sj)} | "
                f"{fmt(a.r.mean_sj)} -> {fmt(b.r.mean_sj)} | {pct(a.r.share)} -> {pct(b.r.share)} ({b.r.touching}) | "
                f"{a.r.irregular} -> {b.r.irregular} | {b.r.cut} | {a.time_s:.2f} -> {b.time_s:.2f} | "
                f"{a.lost} -> {b.lost} | {a.valid[:3]} / {b.valid[:3]} | {'; '.join(change) or '-'} |",
                flush=True,
            )
        cad_summary(d, rows)


def cad_summary(d: float, rows: list[tuple[str, dict[int, CadRun]]]) -> None:
    ok = [(n, r) for n, r in rows if not r[0].error and not r[1].error]
    t0 = sum(r[0].time_s for _, r in rows)
    t1 = sum(r[1].time_s for _, r in rows)
    q0 = sum(r[0].r.quads for _, r in ok)
    q1 = sum(r[1].r.quads for _, r in ok)
    irr0 = sum(r[0].r.irregular for _, r in ok)
    irr1 = sum(r[1].r.irregular for _, r in ok)
    touch = [(r[0].r, r[1].r) for _, r in ok if r[1].r.touching]
    good0 = sum(a.share * a.touching for a, _ in touch if a.touching)
    good1 = sum(b.share * b.touching for _, b in touch)
    n0 = sum(a.touching for a, _ in touch)
    n1 = sum(b.touching for _, b in touch)
    goal0 = sum(1 for a, _ in touch if a.touching and a.share >= GOAL_SHARE)
    goal1 = sum(1 for _, b in touch if b.share >= GOAL_SHARE)
    worse_min = [(n, r) for n, r in ok if r[1].r.min_sj < r[0].r.min_sj - WORSE]
    better_min = [(n, r) for n, r in ok if r[1].r.min_sj > r[0].r.min_sj + WORSE]
    worse_mean = [(n, r) for n, r in ok if r[1].r.mean_sj < r[0].r.mean_sj]
    print(f"\n**D = {d:g}, {len(rows)} parts** (both meshed: {len(ok)}):\n")
    print("| | layers=0 | layers=1 | ratio |")
    print("|---|---|---|---|")
    print(f"| CPU s (sum) | {t0:.2f} | {t1:.2f} | {t1 / t0:.2f} |")
    print(f"| quads (sum) | {q0} | {q1} | {q1 / max(q0, 1):.3f} |")
    print(f"| irregular interior nodes (sum) | {irr0} | {irr1} | {irr1 / max(irr0, 1):.3f} |")
    print(
        f"| pieces' straight quads at 90+-20 (all parts) | {pct(good0 / max(n0, 1))} % of {n0} | {pct(good1 / max(n1, 1))} % of {n1} | |"
    )
    print(f"| parts at the 95 % goal (of {len(touch)} with such quads) | {goal0} | {goal1} | |")
    print(
        f"| mean of worst SJ | {np.mean([r[0].r.min_sj for _, r in ok]):.3f} | {np.mean([r[1].r.min_sj for _, r in ok]):.3f} | |"
    )
    print(
        f"| mean of mean SJ | {np.mean([r[0].r.mean_sj for _, r in ok]):.4f} | {np.mean([r[1].r.mean_sj for _, r in ok]):.4f} | |"
    )
    print(
        f"| parts with a quad under SJ {NEAR_DEGENERATE} | {sum(r[0].r.min_sj < NEAR_DEGENERATE for _, r in ok)} | "
        f"{sum(r[1].r.min_sj < NEAR_DEGENERATE for _, r in ok)} | |"
    )
    print(
        f"| flat faces lost (sum) | {sum(r[0].lost for _, r in rows)} | {sum(r[1].lost for _, r in rows)} | |"
    )
    print(
        f"| validate() fails | {sum(r[0].valid != 'yes' for _, r in rows)} | {sum(r[1].valid != 'yes' for _, r in rows)} | |"
    )
    print(
        f"| errors | {sum(bool(r[0].error) for _, r in rows)} | {sum(bool(r[1].error) for _, r in rows)} | |"
    )
    print(
        f"| parts with rows cut | | {sum(r[1].r.cut > 0 for _, r in ok)} ({sum(r[1].r.cut for _, r in ok)} loops) | |"
    )
    print(
        f"\nworst SJ lower by > {WORSE} with layers=1: {len(worse_min)} parts, higher: {len(better_min)}; "
        f"mean SJ lower: {len(worse_mean)}"
    )
    for n, r in worse_min:  # a loop over the parts that got worse
        a, b = r[0].r, r[1].r
        print(
            f"- {n}: worst {a.min_sj:.3f} -> {b.min_sj:.3f} at {b.worst_face}, {b.worst_depth:.2f} h from the boundary (was at {a.worst_face}, {a.worst_depth:.2f} h); "
            f"loops cut: {r[1].r.cut}"
        )
    for n, r in rows:
        for k in (0, 1):
            if r[k].valid != "yes" or r[k].error:
                print(f"- {n} layers={k}: {r[k].error or r[k].valid}")


# --------------------------------------------------------------------------- random regions


def circle_segs(r: float, h: float) -> int:
    """quad_segs for a circle of radius r: facets near the size and under 1 (not straight)."""
    return max(3, math.ceil(2 * math.pi * r / (4 * min(0.9 * h, 0.9))))


@dataclass
class Case:
    name: str
    spec: tuple  # (outer, discs, boxes, size): layers_quality's region spec
    region: shapely.Polygon
    segs: list[int]
    gap: float = math.inf  # the least distance between two of its loops, in sizes


def region_of_segs(outer, discs, boxes, segs) -> shapely.Polygon:
    cut = [shapely.Point(x, y).buffer(r, quad_segs=s) for (x, y, r), s in zip(discs, segs, strict=True)]
    cut += [shapely.box(*b) for b in boxes]
    poly = shapely.Polygon(outer)
    return poly.difference(shapely.union_all(cut)) if cut else poly


def random_case(rng: np.random.Generator, i: int) -> Case | None:
    kind = ("plate", "notched", "concave")[i % 3]
    discs: list[tuple[float, float, float]] = []
    boxes: list[tuple[float, float, float, float]] = []
    if kind == "concave":
        n = int(rng.integers(6, 13))
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        rad = rng.uniform(3.0, 7.0, n)
        outer = [(float(x), float(y)) for x, y in zip(rad * np.cos(t), rad * np.sin(t), strict=True)]
        poly = shapely.Polygon(outer)
        if not poly.is_valid or poly.convex_hull.area - poly.area < 1e-3 * poly.area:
            return None
        if rng.random() < 0.5:
            c = poly.centroid
            r = 0.5 * rng.uniform(0.3, 0.8) * poly.exterior.distance(c)
            if poly.contains(c) and r > 0.3:
                discs.append((c.x, c.y, r))
    else:
        w, hgt = float(rng.uniform(6, 14)), float(rng.uniform(4, 10))
        outer = [(0.0, 0.0), (w, 0.0), (w, hgt), (0.0, hgt)]
        poly = shapely.Polygon(outer)
        if kind == "notched":
            for _ in range(int(rng.integers(1, 4))):
                side = int(rng.integers(4))
                depth, width = rng.uniform(0.15, 0.4), rng.uniform(0.15, 0.35)
                if side in (0, 2):  # bottom / top
                    x0 = rng.uniform(1.0, w - 1.0 - width * w)
                    y0, y1 = (-1.0, depth * hgt) if side == 0 else (hgt * (1 - depth), hgt + 1)
                    boxes.append((x0, y0, x0 + width * w, y1))
                else:
                    y0 = rng.uniform(1.0, hgt - 1.0 - width * hgt)
                    x0, x1 = (-1.0, depth * w) if side == 3 else (w * (1 - depth), w + 1)
                    boxes.append((x0, y0, x1, y0 + width * hgt))
        holes = int(rng.integers(1, 6)) if kind == "plate" else int(rng.integers(0, 3))
        placed: list[shapely.Geometry] = [shapely.box(*b) for b in boxes]
        for _ in range(holes * 20):  # rejection sampling of the holes
            if holes == 0:
                break
            style = rng.choice(["circle", "rect", "slot"])
            x, y = rng.uniform(0, w), rng.uniform(0, hgt)
            if style == "circle":
                r = rng.uniform(0.4, 2.0)
                g, d_new, b_new = shapely.Point(x, y).buffer(r), [(x, y, r)], []
            elif style == "rect":
                a, b = rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0)
                b_new = [(x - a / 2, y - b / 2, x + a / 2, y + b / 2)]
                g, d_new = shapely.box(*b_new[0]), []
            else:
                length, width = rng.uniform(1.5, 4.0), rng.uniform(0.5, 1.5)
                if rng.random() < 0.5:
                    b_new = [(x - length / 2, y - width / 2, x + length / 2, y + width / 2)]
                    d_new = [(x - length / 2, y, width / 2), (x + length / 2, y, width / 2)]
                else:
                    b_new = [(x - width / 2, y - length / 2, x + width / 2, y + length / 2)]
                    d_new = [(x, y - length / 2, width / 2), (x, y + length / 2, width / 2)]
                g = shapely.union_all(
                    [shapely.box(*b_new[0])] + [shapely.Point(px, py).buffer(pr) for px, py, pr in d_new]
                )
            margin = rng.uniform(0.2, 1.5)
            if not poly.buffer(-margin).contains(g) or any(g.distance(o) < margin for o in placed):
                continue
            placed.append(g)
            discs += d_new
            boxes += b_new
            holes -= 1
    area = poly.area
    h = float(nice(math.sqrt(area) / rng.uniform(8.0, 30.0)))
    segs = [circle_segs(r, h) for _, _, r in discs]
    region = region_of_segs(outer, discs, boxes, segs)
    if not isinstance(region, shapely.Polygon) or not region.is_valid:
        return None
    rings = [region.exterior, *region.interiors]
    gaps = [
        rings[a].distance(rings[b]) for a in range(len(rings)) for b in range(a)
    ]  # a loop over loop pairs
    return Case(f"{kind} {i}", (outer, discs, boxes, h), region, segs, min(gaps, default=math.inf) / h)


@dataclass
class RegionRun:
    time_s: float = math.nan
    error: str = ""
    valid: bool = True
    r: Any = None
    worst_depth: float = math.nan  # the worst quad's centre's distance to the boundary, in sizes
    attainable: float = math.nan  # the straight-side share without the quads at corners none can meet
    attainable_of: int = 0
    notes: list[str] = field(default_factory=list)


def unattainable_corners(region: shapely.Polygon) -> np.ndarray:
    """The region's vertices no quad (nor 2 or 3 quads) can meet at 90 +- 20 degrees: interior
    angles below 70 or between 110 and 140 degrees, (C, 2)."""
    region = shapely.orient_polygons(region)  # the region on each ring's left
    out = []
    for ring in [region.exterior, *region.interiors]:  # a loop over the loops
        c = np.asarray(ring.coords)[:-1]
        e_next, e_prev = np.roll(c, -1, axis=0) - c, np.roll(c, 1, axis=0) - c
        cross = e_next[:, 0] * e_prev[:, 1] - e_next[:, 1] * e_prev[:, 0]
        ang = np.degrees(np.arctan2(cross, (e_next * e_prev).sum(axis=1))) % 360.0
        out.append(c[(ang < 90 - ANGLE_OK) | ((ang > 90 + ANGLE_OK) & (ang < 2 * (90 - ANGLE_OK)))])
    return np.concatenate(out)


def attainable_share(m: QuadMesh, region: shapely.Polygon) -> tuple[float, int]:
    """``layers_quality.measure``'s share, without the quads at an :func:`unattainable_corners`
    corner: ``(share, quads counted)``."""
    p, q = m.points, m.quads
    sides = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    _, inv, counts = np.unique(np.sort(sides, axis=1), axis=0, return_inverse=True, return_counts=True)
    on_boundary = counts[inv.ravel()] == 1
    scale = float(np.ptp(np.asarray(region.bounds).reshape(2, 2), axis=0).max())
    a, b = p[sides[:, 0]], p[sides[:, 1]]
    straight = np.zeros(len(sides), dtype=bool)
    for s0, s1 in lq.straight_sides(region):  # a loop over the polygon's sides
        d = s1 - s0
        length2 = float(d @ d)
        n = np.array([-d[1], d[0]]) / math.sqrt(length2)
        t_a, t_b = (a - s0) @ d / length2, (b - s0) @ d / length2
        on = (np.abs((a - s0) @ n) < 1e-9 * scale) & (np.abs((b - s0) @ n) < 1e-9 * scale)
        straight |= on & (t_a > -1e-9) & (t_a < 1 + 1e-9) & (t_b > -1e-9) & (t_b < 1 + 1e-9)
    hit = np.flatnonzero(on_boundary & straight)
    quad_of, corner = hit // 4, hit % 4
    ang = angles_3d(p[q])
    good = (np.abs(ang[quad_of, corner] - 90) <= ANGLE_OK) & (
        np.abs(ang[quad_of, (corner + 1) % 4] - 90) <= ANGLE_OK
    )
    corners = unattainable_corners(region)
    at_corner = np.zeros(len(p), dtype=bool)
    if len(corners):
        near = np.linalg.norm(p[:, None, :] - corners[None, :, :], axis=2).min(axis=1)
        at_corner = near < 1e-9 * scale
    excluded = np.flatnonzero(at_corner[q].any(axis=1))
    touching = np.setdiff1d(np.unique(quad_of), excluded)
    ok = np.setdiff1d(np.setdiff1d(np.unique(quad_of[good]), np.unique(quad_of[~good])), excluded)
    return (len(ok) / len(touching) if len(touching) else math.nan), len(touching)


def region_run(case: Case, layers: int) -> RegionRun:
    run = RegionRun()
    h = case.spec[3]
    t0 = time.process_time()
    try:
        m = cadquad.mesh(case.region, size=h, layers=layers)
    except Exception as exc:  # recorded: a bug if not a CadquadError
        run.time_s = time.process_time() - t0
        tag = type(exc).__name__ if isinstance(exc, CadquadError) else f"{type(exc).__name__} (a bug)"
        run.error = f"{tag}: {first_line(exc)}"
        return run
    run.time_s = time.process_time() - t0
    try:
        m.validate()
    except CadquadError as exc:
        run.valid = False
        run.notes.append(first_line(exc))
    run.r = lq.measure(m, case.region)
    run.attainable, run.attainable_of = attainable_share(m, case.region)
    sj = cadquad.quality(m).scaled_jacobian
    centre = m.points[m.quads[int(np.argmin(sj))]].mean(axis=0)
    run.worst_depth = float(case.region.exterior.distance(shapely.Point(*centre)))
    run.worst_depth = (
        min([run.worst_depth] + [ring.distance(shapely.Point(*centre)) for ring in case.region.interiors]) / h
    )
    run.notes += [f.why for f in m.info.fallbacks if "layers-cut" in f.why]
    return run


def regions_section(n: int, seed: int, rows: list[int], gmsh_k: int) -> None:
    rng = np.random.default_rng(seed)
    cases: list[Case] = []
    i = 0
    while len(cases) < n:
        c = random_case(rng, i)
        i += 1
        if c is not None:
            cases.append(c)
    layers = [0, *rows]
    print(f"\n## {n} random regions (seed {seed}): layers {', '.join(map(str, layers))}\n")
    print(f"load {os.getloadavg()[0]:.2f}; one CPU time per mesh\n")
    results: list[dict[int, RegionRun]] = []
    for c in cases:  # a loop over regions
        results.append({k: region_run(c, k) for k in layers})
    by_kind = {"all": list(range(len(cases)))}
    for kind in ("plate", "notched", "concave"):
        by_kind[kind] = [j for j, c in enumerate(cases) if c.name.startswith(kind)]
    # Rows need about three sizes between two loops (a row each and one size between).
    by_kind["loops >= 3 h apart"] = [j for j, c in enumerate(cases) if c.gap >= 3.0]
    by_kind["loops < 3 h apart"] = [j for j, c in enumerate(cases) if c.gap < 3.0]
    print(
        "| regions | layers | quads (sum) | straight quads at 90+-20 % | regions at 95 % | the same, corners none can meet left out | mean worst SJ | mean mean SJ | irregular interior (sum) | CPU s (sum) | errors | invalid | worst SJ < 0.1 | loops cut |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for kind, idx in by_kind.items():
        both = [j for j in idx if all(results[j][k].r is not None for k in layers)]
        for k in layers:
            rs = [results[j][k] for j in both]
            touch = sum(r.r.touching for r in rs)
            good = sum(r.r.square_share * r.r.touching for r in rs)
            at_goal = sum(r.r.square_share >= GOAL_SHARE for r in rs if r.r.touching)
            with_t = sum(1 for r in rs if r.r.touching)
            t_att = sum(r.attainable_of for r in rs)
            g_att = sum(r.attainable * r.attainable_of for r in rs if r.attainable_of)
            n_att = sum(r.attainable >= GOAL_SHARE for r in rs if r.attainable_of)
            w_att = sum(1 for r in rs if r.attainable_of)
            print(
                f"| {kind} ({len(idx)}) | {k} | {sum(r.r.quads for r in rs)} | {pct(good / max(touch, 1))} of {touch} | "
                f"{at_goal} / {with_t} | {pct(g_att / max(t_att, 1))} % of {t_att}, {n_att} / {w_att} at 95 % | {np.mean([r.r.min_sj for r in rs]):.3f} | {np.mean([r.r.mean_sj for r in rs]):.4f} | "
                f"{sum(r.r.irregular for r in rs)} | {sum(results[j][k].time_s for j in idx):.2f} | "
                f"{sum(bool(results[j][k].error) for j in idx)} | {sum(not results[j][k].valid for j in idx)} | "
                f"{sum(r.r.min_sj < NEAR_DEGENERATE for r in rs)} | "
                f"{sum(r.r.cut for r in rs)} ({sum(r.r.part_way for r in rs)} part-way) |"
            )
    for k in rows:
        ok = [j for j in range(len(cases)) if results[j][0].r is not None and results[j][k].r is not None]
        d_min = np.array([results[j][k].r.min_sj - results[j][0].r.min_sj for j in ok])
        d_mean = np.array([results[j][k].r.mean_sj - results[j][0].r.mean_sj for j in ok])
        d_irr = np.array([results[j][k].r.irregular - results[j][0].r.irregular for j in ok])
        t0 = sum(results[j][0].time_s for j in ok)
        tk = sum(results[j][k].time_s for j in ok)
        q0 = sum(results[j][0].r.quads for j in ok)
        qk = sum(results[j][k].r.quads for j in ok)
        print(
            f"\nlayers={k} against 0 ({len(ok)} regions): worst SJ lower by > {WORSE} on {int((d_min < -WORSE).sum())}, "
            f"higher by > {WORSE} on {int((d_min > WORSE).sum())} (median change {np.median(d_min):+.3f}, "
            f"min {d_min.min():+.3f}); mean SJ lower on {int((d_mean < 0).sum())} (median {np.median(d_mean):+.4f}); "
            f"irregular interior nodes more on {int((d_irr > 0).sum())}; quads x{qk / q0:.3f}; CPU x{tk / t0:.2f}"
        )
        bad = [j for j in ok if results[j][k].r.min_sj < results[j][0].r.min_sj - WORSE]
        deep = sum(1 for j in bad if results[j][k].worst_depth < 1.0)
        print(
            f"  of the {len(bad)} worse: the worst quad within one size of the boundary on {deep}; rows cut on "
            f"{sum(1 for j in bad if results[j][k].r.cut)}; two loops under 3 h apart on "
            f"{sum(1 for j in bad if cases[j].gap < 3.0)}"
        )
        for j in sorted(bad, key=lambda j: results[j][k].r.min_sj - results[j][0].r.min_sj)[:12]:
            a, b = results[j][0], results[j][k]
            print(
                f"  - {cases[j].name} (h {cases[j].spec[3]:g}, {len(cases[j].spec[1])} arcs, {len(cases[j].spec[2])} boxes, "
                f"loops {cases[j].gap:.2f} h apart): "
                f"worst {a.r.min_sj:.3f} -> {b.r.min_sj:.3f}, at {b.worst_depth:.2f} h from the boundary "
                f"(was {a.worst_depth:.2f} h); {'; '.join(b.notes)[:160] or 'no rows cut'}"
            )
    for j, c in enumerate(cases):
        for k in layers:
            if results[j][k].error or not results[j][k].valid:
                print(f"- {c.name} layers={k}: {results[j][k].error or results[j][k].notes[0]}")
    if gmsh_k:
        gmsh_section(cases[:gmsh_k], results[:gmsh_k], layers)


def gmsh_section(cases: list[Case], results: list[dict[int, RegionRun]], layers: list[int]) -> None:
    print(f"\n## Gmsh Blossom at layers=1's count: the first {len(cases)} regions\n")
    print(
        "| region | quads 0 / 1 / Blossom | worst SJ 0 / 1 / Blossom | mean SJ 0 / 1 / Blossom | irregular 0 / 1 / Blossom | at 90+-20 % 0 / 1 / Blossom |"
    )
    print("|---|---|---|---|---|---|")
    tally = {"worst": 0, "mean": 0, "irregular": 0, "n": 0}
    tally0 = {"worst": 0, "mean": 0, "irregular": 0}
    agg: dict[str, list[Any]] = {"0": [], "1": [], "g": []}
    for c, res in zip(cases, results, strict=True):  # a loop over regions
        a, b = res[0].r, res[1].r
        if a is None or b is None:
            continue
        try:
            gm, _failed = lq.calibrated_gmsh(c.spec, b.quads, c.spec[3])
            g = lq.measure(gm, c.region)
        except Exception as exc:  # Gmsh's failure costs this region's row, not the run
            print(f"| {c.name} | Gmsh: {first_line(exc)} | | | | |")
            continue
        tally["n"] += 1
        tally["worst"] += b.min_sj >= g.min_sj
        tally["mean"] += b.mean_sj >= g.mean_sj
        tally["irregular"] += b.irregular < g.irregular
        tally0["worst"] += a.min_sj >= g.min_sj
        tally0["mean"] += a.mean_sj >= g.mean_sj
        tally0["irregular"] += a.irregular < g.irregular
        for key, r in (("0", a), ("1", b), ("g", g)):
            agg[key].append(r)
        print(
            f"| {c.name} | {a.quads} / {b.quads} / {g.quads} | {a.min_sj:.3f} / {b.min_sj:.3f} / {g.min_sj:.3f} | "
            f"{a.mean_sj:.3f} / {b.mean_sj:.3f} / {g.mean_sj:.3f} | {a.irregular} / {b.irregular} / {g.irregular} | "
            f"{pct(a.square_share)} / {pct(b.square_share)} / {pct(g.square_share)} |",
            flush=True,
        )
    n = tally["n"]
    if not n:
        return
    print(
        f"\nOf {n}: layers=1 worst >= Blossom's on {tally['worst']} (layers=0: {tally0['worst']}), mean >= on "
        f"{tally['mean']} ({tally0['mean']}), fewer irregular interior nodes on {tally['irregular']} ({tally0['irregular']})."
    )
    for key, label in (("0", "layers=0"), ("1", "layers=1"), ("g", "Blossom")):
        rs = agg[key]
        print(
            f"- {label}: quads {sum(r.quads for r in rs)}, mean worst {np.mean([r.min_sj for r in rs]):.3f}, "
            f"mean mean {np.mean([r.mean_sj for r in rs]):.4f}, irregular {sum(r.irregular for r in rs)}"
        )


# --------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 CAD parts at D = 25, 15 regions, 6 with Gmsh")
    ap.add_argument("--no-cad", action="store_true")
    ap.add_argument("--part", action="append", help="a corpus or models/cad part's name (repeatable)")
    ap.add_argument("--divisions", type=float, action="append", help="h = diagonal / D (default 25 and 80)")
    ap.add_argument("--regions", type=int, default=120)
    ap.add_argument(
        "--rows", type=int, nargs="+", default=[1, 2], help="layers compared with 0 on the regions"
    )
    ap.add_argument("--gmsh", type=int, default=30, help="regions also meshed by Gmsh's Blossom")
    ap.add_argument("--repeats", type=int, default=2, help="CAD calls per layers setting (best CPU time)")
    ap.add_argument("--seed", type=int, default=2025)
    args = ap.parse_args(argv)
    if 1 not in args.rows:
        ap.error("--rows must include 1")
    divisions = args.divisions or [25.0, 80.0]
    regions, gmsh_k = args.regions, args.gmsh
    parts = corpus_files(None) + sorted(MODELS.glob("*.step"))
    names = args.part or (QUICK_PARTS if args.quick else None)
    if args.quick:
        divisions, regions, gmsh_k = args.divisions or [25.0], 15, min(gmsh_k, 6)
    if names:
        parts = [p for p in parts if p.stem in names]
    print(
        f"# layers=0 against layers=1 (cadquad {cadquad.__version__}, numpy {np.__version__}, shapely {shapely.__version__})"
    )
    if not args.no_cad:
        cad_section(parts, divisions, args.repeats)
    if regions:
        regions_section(regions, args.seed, args.rows, gmsh_k)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
