"""Boundary-aligned layers: quality at the boundary, cadquad with and without rows against Gmsh's Blossom.

One run, the same regions for every mesher. The regions are plates with holes (and a
slot and a re-entrant corner), polygons whose circles have 64 sides. Each is meshed

1. by cadquad at ``size`` (the holes as 64-gons) with ``layers=0`` (the pieces as before) and with
   ``layers=K`` for each ``K`` of ``--rows``;
2. by Gmsh 4.15 (OCC kernel, the holes true circles, Frontal-Delaunay for quads,
   ``RecombineAll``, Blossom full-quad) at a uniform size calibrated so that its quad
   count is within 10 % of cadquad's ``layers=0`` mesh (up to 6 runs, the closest kept).

Per mesh: the quads; the share of the quads touching a straight side (a polygon side
at least :data:`STRAIGHT` long: the plates' and slot's sides, not the circles' facets)
whose two interior angles at that side are both within 90 +- 20 degrees; the worst and
mean scaled Jacobian (``cadquad.quality``); the irregular interior nodes (not in
exactly four quads); and the loops whose rows were cut short (``info.fallbacks``), with
how many of them keep a last row part-way along the loop.

``--plates N`` (default 45; 0 skips it) then meshes N seeded random plates with holes
(``layers_default.random_case``'s plates: 1-5 circular, rectangular and slot holes, random
sizes; ``--seed``) with ``layers=0`` and each ``K``, and prints per ``K`` on how many the
worst quad falls below ``layers=0``'s (and by how much), the mean of the worst and of the
mean scaled Jacobian, the quads, the least straight-side share and the CPU time.

Run: ``python benchmarks/layers_quality.py [--rows 1 2 3] [--plates 45] [--picture docs/layers_plate.png]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

import cadquad
from cadquad.quadmesh import QuadMesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _gmsh_common import blossom_quads, start_gmsh  # noqa: E402

#: A polygon side at least this long is a straight side of the part (the circles'
#: facets are shorter than 0.6 here).
STRAIGHT = 1.0


#: The regions: an outer polygon, circular holes ``(x, y, r)``, rectangular cut-outs, and
#: the size. cadquad gets the holes as 64-gons, Gmsh as true circles (its full-quad
#: Blossom refuses curves of one element, which the 64-gons' facets are).
SPECS = {
    "plate, 2 holes": ([(0, 0), (10, 0), (10, 6), (0, 6)], [(3, 3, 1.0), (7, 3, 1.5)], [], 0.4),
    "plate, 4 holes": (
        [(0, 0), (12, 0), (12, 8), (0, 8)],
        [(3, 2.5, 1.0), (9, 2.5, 1.0), (3, 5.5, 0.8), (9, 5.5, 1.2)],
        [],
        0.4,
    ),
    "bracket, 2 holes + slot": (
        [(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)],
        [(2, 2, 0.9), (2, 7.5, 0.7)],
        [(6, 1.5, 9, 2.5)],
        0.35,
    ),
}


def region_of(outer, discs, boxes) -> shapely.Polygon:
    cut = [shapely.Point(x, y).buffer(r, quad_segs=16) for x, y, r in discs] + [
        shapely.box(*b) for b in boxes
    ]
    return shapely.Polygon(outer).difference(shapely.union_all(cut))


@dataclass
class Measured:
    quads: int
    square_share: float
    touching: int
    min_sj: float
    mean_sj: float
    irregular: int
    cut: int
    part_way: int


def straight_sides(region: shapely.Polygon) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for ring in [region.exterior, *region.interiors]:
        c = np.asarray(ring.coords)
        for a, b in zip(c[:-1], c[1:], strict=True):
            if np.hypot(*(b - a)) >= STRAIGHT:
                out.append((a, b))
    return out


def measure(m: QuadMesh, region: shapely.Polygon) -> Measured:
    p, q = m.points, m.quads
    # Directed quad sides; a boundary side is in one quad only.
    sides = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    key = np.sort(sides, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    on_boundary = counts[inv.ravel()] == 1
    a, b = p[sides[:, 0]], p[sides[:, 1]]
    straight = np.zeros(len(sides), dtype=bool)
    scale = float(np.ptp(np.asarray(region.bounds).reshape(2, 2), axis=0).max())
    for s0, s1 in straight_sides(region):  # a loop over the polygon's sides
        d = s1 - s0
        length = float(np.hypot(*d))
        n = np.array([-d[1], d[0]]) / length
        on = (np.abs((a - s0) @ n) < 1e-9 * scale) & (np.abs((b - s0) @ n) < 1e-9 * scale)
        t_a, t_b = (a - s0) @ d / length**2, (b - s0) @ d / length**2
        straight |= on & (t_a > -1e-9) & (t_a < 1 + 1e-9) & (t_b > -1e-9) & (t_b < 1 + 1e-9)
    hit = np.flatnonzero(on_boundary & straight)
    quad_of, corner = hit // 4, hit % 4
    xy = p[q]
    v_prev = np.roll(xy, 1, axis=1) - xy
    v_next = np.roll(xy, -1, axis=1) - xy
    cosang = (v_prev * v_next).sum(axis=2) / (
        np.hypot(*v_prev.transpose(2, 0, 1)) * np.hypot(*v_next.transpose(2, 0, 1))
    )
    ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    at_a, at_b = ang[quad_of, corner], ang[quad_of, (corner + 1) % 4]
    good = (np.abs(at_a - 90) <= 20) & (np.abs(at_b - 90) <= 20)
    touching = np.unique(quad_of)
    good_quads = np.unique(quad_of[good])
    bad_quads = np.unique(quad_of[~good])
    share = float(len(np.setdiff1d(good_quads, bad_quads)) / max(len(touching), 1))
    per_node = np.bincount(q.ravel(), minlength=len(p))
    boundary_nodes = np.unique(sides[on_boundary])
    interior = np.ones(len(p), dtype=bool)
    interior[boundary_nodes] = False
    sj = cadquad.quality(m).scaled_jacobian
    cut = sum("layers-cut" in f.why for f in m.info.fallbacks)
    # Of those, the loops whose last row ends part-way along the loop (row closure).
    part_way = sum("layers-cut" in f.why and "% of the loop" in f.why for f in m.info.fallbacks)
    return Measured(
        len(q),
        share,
        len(touching),
        float(sj.min()),
        float(sj.mean()),
        int((per_node[interior] != 4).sum()),
        cut,
        part_way,
    )


def gmsh_blossom(spec: tuple, h: float, even: bool = False) -> QuadMesh:
    """Gmsh's Blossom full-quad mesh of a region spec at the uniform size ``h`` (its circles true circles; no cut
    without holes or notches).
    ``even``: every curve gets ``2 ceil(L / 2 h)`` segments, at least 2, as
    ``cad_corpus.py`` gives them (Blossom full-quad stops at a curve with an odd count)."""
    outer, discs, boxes, _size = spec
    gmsh, _ = start_gmsh()  # quiet, one thread
    try:
        gmsh.model.add("r")
        occ = gmsh.model.occ
        pts = [occ.addPoint(float(x), float(y), 0.0) for x, y in outer]
        lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        face = occ.addPlaneSurface([occ.addCurveLoop(lines)])
        tools = [(2, occ.addDisk(x, y, 0, r, r)) for x, y, r in discs]
        tools += [(2, occ.addRectangle(x0, y0, 0, x1 - x0, y1 - y0)) for x0, y0, x1, y1 in boxes]
        if tools:
            occ.cut([(2, face)], tools)
        occ.synchronize()
        if even:
            for _, c in gmsh.model.getEntities(1):  # a loop over the curves
                n = max(2, 2 * math.ceil(occ.getMass(1, c) / (2.0 * h)))
                gmsh.model.mesh.setTransfiniteCurve(c, n + 1)
        gmsh.option.setNumber("Mesh.MeshSizeMin", h)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        points, q = blossom_quads(gmsh)
    finally:
        gmsh.finalize()
    return QuadMesh(points=points, quads=q)


def calibrated_gmsh(spec: tuple, target: int, h: float) -> tuple[QuadMesh, int]:
    """Blossom within 10 % of ``target`` quads (up to 12 runs, the closest kept); a run that
    fails (an odd curve count, triangles left) is retried a hair finer. Returns the mesh and
    the failed runs. After a "cannot be divided by 2" the curves get even counts
    (``gmsh_blossom(even=True)``)."""
    best, failed, last, even = None, 0, "", False
    for _ in range(12):
        try:
            m = gmsh_blossom(spec, h, even)
        except Exception as exc:  # Gmsh's failures are its own: retried, counted
            failed, last = failed + 1, (str(exc).splitlines() or [""])[0]
            even = even or "divided by 2" in last  # then even counts on every curve
            h *= 0.97
            continue
        if best is None or abs(len(m.quads) - target) < abs(len(best.quads) - target):
            best = m
        if abs(len(m.quads) / target - 1) <= 0.1:
            break
        h *= float(np.sqrt(len(m.quads) / target))
    if best is None:
        raise RuntimeError(f"{failed} runs failed, the last: {last}")
    return best, failed


def random_plates(n: int, seed: int, rows: list[int]) -> None:
    """The ``--plates`` section: ``n`` seeded random plates with holes, ``layers=0`` against each of ``rows``."""
    from layers_default import random_case  # (it imports this module: here, not at the top)

    rng = np.random.default_rng(seed)
    cases, i = [], 0
    while len(cases) < n:  # every third case of random_case is a plate with holes
        c = random_case(rng, i)
        if i % 3 == 0 and c is not None:
            cases.append(c)
        i += 1
    got: dict[int, list[tuple[Measured, float]]] = {k: [] for k in [0, *rows]}
    for c in cases:  # a loop over the plates
        for k in got:  # a loop over the row counts
            t0 = time.process_time()
            m = cadquad.mesh(c.region, size=c.spec[3], layers=k)
            t = time.process_time() - t0
            m.validate()
            got[k].append((measure(m, c.region), t))
    print(f"\n{n} random plates with holes (seed {seed}), against layers=0:\n")
    print(
        "| layers | worst below layers=0's | by > 0.02 | most | mean of worst | least worst | mean of mean | quads | least share at 90 +- 20 | CPU s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    w0 = np.array([r.min_sj for r, _ in got[0]])
    for k, res in got.items():  # a loop over the row counts
        w = np.array([r.min_sj for r, _ in res])
        drop = w0 - w
        print(
            f"| {k} | {int((drop > 1e-9).sum())} | {int((drop > 0.02).sum())} | {max(float(drop.max()), 0.0):.3f} | "
            f"{w.mean():.3f} | {w.min():.3f} | {np.mean([r.mean_sj for r, _ in res]):.3f} | "
            f"{sum(r.quads for r, _ in res)} | {min(r.square_share for r, _ in res):.3f} | {sum(t for _, t in res):.1f} |"
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--picture", help="write the first plate before / after here (matplotlib)")
    ap.add_argument("--plates", type=int, default=45, help="seeded random plates with holes (0: none)")
    ap.add_argument("--seed", type=int, default=2027)
    args = ap.parse_args(argv)
    print(
        "| region | mesher | quads | straight-side quads at 90 +- 20 | worst SJ | mean SJ | irregular interior | loops cut (part-way) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    shown = {}
    for name, spec in SPECS.items():  # a loop over the regions
        region, size = region_of(*spec[:3]), spec[3]
        base = cadquad.mesh(region, size=size)
        runs = [("cadquad layers=0", base)]
        runs += [(f"cadquad layers={k}", cadquad.mesh(region, size=size, layers=k)) for k in args.rows]
        runs.append(("Gmsh Blossom", calibrated_gmsh(spec, len(base.quads), size)[0]))
        for label, m in runs:  # a loop over the meshers
            if label.startswith("cadquad"):
                m.validate()
            r = measure(m, region)
            print(
                f"| {name} | {label} | {r.quads} | {100 * r.square_share:.1f} % of {r.touching} | {r.min_sj:.3f} | "
                f"{r.mean_sj:.3f} | {r.irregular} | {r.cut} ({r.part_way}) |",
                flush=True,
            )
            if not shown.get(label) and name == "plate, 2 holes":
                shown[label] = m
    if args.picture:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        after = f"cadquad layers={max(args.rows)}"
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.3))
        for ax, label in zip(axes, ("cadquad layers=0", after), strict=True):
            shown[label].plot(ax=ax)
            ax.set_title(f"{label}: {len(shown[label].quads)} quads")
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        fig.savefig(args.picture, dpi=100)
    if args.plates:
        random_plates(args.plates, args.seed, args.rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
