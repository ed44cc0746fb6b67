"""Convex boundary corners of 60-120 degrees: in one quad, or split between several?

The pieces mesher splits every piece at its centre and edge midpoints, so a boundary
corner ends in as many quads as there are pieces at it. A right-angled corner in two
pieces gets two quads of about 45 degrees there; in one piece, one quad with the corner's
whole angle (and the corner is where a solver's peak stress is often read).

The cases, seeded: random rectilinear polygons (unions of random axis-aligned rectangles,
some turned by a random angle), rectangles with a round or square hole, L shapes, and the
quarter plate with a hole (``benchmarks/kt_plate.py``) at many ``h``, each with a constant
size and a graded one. For every case: the share of the polygon's convex corners of
60-120 degrees whose node is in exactly one quad, the worst and mean scaled Jacobian, the
quad count.

Run: ``python benchmarks/corner_quads.py [--quick] [--json out.json]``, and
``--against /path/to/old/checkout`` to run the same cases on another checkout of cadquad
in a subprocess, side by side (the before/after table, with ratios).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity

HERE = Path(__file__).resolve().parent


def _rectilinear(rng: np.random.Generator) -> shapely.Polygon:
    while True:
        boxes = []
        for _ in range(rng.integers(2, 5)):
            x0, y0 = rng.uniform(0, 6, 2)
            w, h = rng.uniform(1.5, 5, 2)
            boxes.append(shapely.box(x0, y0, x0 + w, y0 + h))
        p = shapely.union_all(boxes)
        if isinstance(p, shapely.Polygon) and not p.interiors:
            p = shapely.Polygon(shapely.simplify(p, 1e-9).exterior)
            return affinity.rotate(p, float(rng.choice([0.0, rng.uniform(0, 90)])), origin="centroid")


def _holed(rng: np.random.Generator) -> shapely.Polygon:
    w, h = rng.uniform(3, 8, 2)
    r = rng.uniform(0.15, 0.35) * min(w, h)
    cx, cy = w / 2 + rng.uniform(-0.1, 0.1) * w, h / 2 + rng.uniform(-0.1, 0.1) * h
    hole = (
        shapely.Point(cx, cy).buffer(r, 16)
        if rng.random() < 0.5
        else shapely.box(cx - r, cy - r, cx + r, cy + r)
    )
    return shapely.box(0, 0, w, h).difference(hole)


def _ell(rng: np.random.Generator) -> shapely.Polygon:
    w, h = rng.uniform(3, 8, 2)
    a, b = rng.uniform(0.25, 0.7) * w, rng.uniform(0.25, 0.7) * h
    return shapely.Polygon([(0, 0), (w, 0), (w, b), (a, b), (a, h), (0, h)])


def cases(quick: bool):
    """(name, polygon, size) for every case: the size a number or a list for cadquad.mesh."""
    import cadquad

    sys.path.insert(0, str(HERE))
    import kt_plate as K

    rng = np.random.default_rng(14)
    n = 6 if quick else 20
    for kind, make in (("rect", _rectilinear), ("holed", _holed), ("ell", _ell)):
        for i in range(n):
            p = make(rng)
            d = float(np.sqrt(p.area))
            h = d * float(rng.uniform(0.06, 0.2))
            yield f"{kind}{i}/const", p, h
            # Graded: finer near one random corner of the outline.
            corner = shapely.Point(np.asarray(p.exterior.coords)[rng.integers(len(p.exterior.coords) - 1)])
            yield f"{kind}{i}/graded", p, [h, cadquad.Refine(near=corner, size=h / 3, growth=1.2)]
    hs = (0.5, 0.7, 1.0) if quick else (0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2)
    for h in hs:
        yield f"plate/h{h}/const", K.plate(K.hole_arc(h)), h
        arc = K.hole_arc(h / 8)
        near = cadquad.Refine(near=shapely.LineString(arc), size=h / 8, growth=K.GROWTH)
        yield f"plate/h{h}/refine8", K.plate(arc), [h, near]


def convex_corners(p: shapely.Polygon, lo: float = 60.0, hi: float = 120.0) -> np.ndarray:
    """The polygon's vertices (every ring) whose interior angle is convex and in [lo, hi] degrees."""
    p = shapely.orient_polygons(p)  # exterior counter-clockwise, holes clockwise: interior on the left
    out = []
    for ring in [p.exterior, *p.interiors]:
        xy = np.asarray(ring.coords)[:-1]
        e_in = xy - np.roll(xy, 1, axis=0)
        e_out = np.roll(xy, -1, axis=0) - xy
        turn = np.degrees(
            np.arctan2(e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0], (e_in * e_out).sum(axis=1))
        )
        interior = 180.0 - turn
        out.append(xy[(interior >= lo) & (interior <= hi)])
    return np.concatenate(out)


def measure(quick: bool) -> dict[str, dict[str, float]]:
    import cadquad

    out = {}
    for name, p, size in cases(quick):
        try:
            m = cadquad.mesh(p, size=size)
        except cadquad.errors.CadquadError as exc:
            out[name] = {"error": f"{type(exc).__name__}: {exc}"}
            continue
        corners = convex_corners(p)
        node = np.argmin(((m.points[None, :, :] - corners[:, None, :]) ** 2).sum(axis=-1), axis=1)
        count = np.bincount(m.quads.ravel(), minlength=len(m.points))[node]
        sj = cadquad.quality(m).scaled_jacobian
        out[name] = {
            "corners": len(corners),
            "one": int((count == 1).sum()),
            "min_sj": float(sj.min()),
            "mean_sj": float(sj.mean()),
            "quads": len(m.quads),
        }
    return out


def _totals(r: dict[str, dict[str, float]], names: list[str]) -> tuple[float, float, float, float, int]:
    rows = [r[k] for k in names]
    corners = sum(x["corners"] for x in rows)
    return (
        sum(x["one"] for x in rows) / max(corners, 1),
        min(x["min_sj"] for x in rows),
        float(np.mean([x["mean_sj"] for x in rows])),
        float(np.mean([x["min_sj"] for x in rows])),
        sum(x["quads"] for x in rows),
    )


def report(new: dict, old: dict | None) -> None:
    groups: dict[str, list[str]] = {}
    for k in new:
        if "error" in new[k] or (old is not None and "error" in old.get(k, {"error": 1})):
            print(f"{k}: error {new[k].get('error')} / {None if old is None else old[k].get('error')}")
            continue
        kind = "".join(c for c in k.split("/")[0] if c.isalpha()) + "/" + k.split("/")[-1]
        groups.setdefault(kind, []).append(k)
        groups.setdefault("all", []).append(k)
    head = (
        "group             cases   one-quad corners   worst sj        mean sj         mean worst sj   quads"
    )
    print(head)
    for g, names in groups.items():
        a = _totals(new, names)
        if old is None:
            print(
                f"{g:17s} {len(names):5d}   {a[0]:8.1%}   {a[1]:8.3f}   {a[2]:8.3f}   {a[3]:8.3f}   {a[4]:8d}"
            )
            continue
        b = _totals(old, names)
        print(
            f"{g:17s} {len(names):5d}   {b[0]:6.1%} -> {a[0]:6.1%}   {b[1]:.3f} -> {a[1]:.3f}   "
            f"{b[2]:.3f} -> {a[2]:.3f}   {b[3]:.3f} -> {a[3]:.3f}   {b[4]} -> {a[4]} ({a[4] / b[4]:.3f}x)"
        )
    if old is not None:
        worse = [k for k in groups["all"] if new[k]["min_sj"] < old[k]["min_sj"] - 1e-9]
        better = [k for k in groups["all"] if new[k]["min_sj"] > old[k]["min_sj"] + 1e-9]
        print(
            f"worst sj per case: {len(better)} up, {len(worse)} down, {len(groups['all']) - len(better) - len(worse)} same"
        )
        for k in worse:
            print(f"  down: {k} {old[k]['min_sj']:.3f} -> {new[k]['min_sj']:.3f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", help="write the measurements here")
    ap.add_argument("--against", help="another cadquad checkout: the same cases there, side by side")
    ap.add_argument("--raw", action="store_true", help=argparse.SUPPRESS)  # the subprocess: JSON on stdout
    args = ap.parse_args(argv)
    new = measure(args.quick)
    if args.raw:
        print(json.dumps(new))
        return
    old = None
    if args.against:
        cmd = [sys.executable, __file__, "--raw"] + (["--quick"] if args.quick else [])
        env = dict(os.environ, PYTHONPATH=str(Path(args.against).resolve()))
        old = json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)
    if args.json:
        Path(args.json).write_text(json.dumps({"new": new, "old": old}, indent=1))
    report(new, old)


if __name__ == "__main__":
    main()
