"""Why the many-sided random polygons are not mapped (issue 13's diagnosis, ``many`` family).

For each polygon of ``benchmarks/mapped_vs_blossom.py``'s random set of one family (the
same seed and sizes), every sized mapped layout at ``h``: its tied quads and with transition
patches over ``area / h^2``, against the cap (``2 x area / h^2``) and the pieces' count;
its fine grid's validity and worst / mean scaled Jacobian unsmoothed and smoothed (as
``cadquad.mesh`` smooths, edges within ``h``; the layout as the search would build it: with
its transition patches where its tied counts are over the cap); and the first reason it is
not taken: ``over-cap`` (over the cap and over the pieces' count), ``fold`` (not strictly
convex), ``floor`` (a rescue under its floor: templates 0.5, the block at vertices 0.65 /
0.9, unsmoothed), ``worse`` (over the cap, no worse than the pieces' needed: its smoothed
worst under the pieces' or its mean more than ``KEPT_MEAN`` under theirs), else ``ok``.
The pieces' mesh as ``cadquad.mesh`` makes it; with ``--blossom``, Gmsh's Blossom full-quad at
the pieces' count (``mapped_vs_blossom.Blossom.matched``), the issue's anchor.

Run from the repository root::

    python benchmarks/mapped_many_diagnosis.py                 # many, seed 13, ogrid@bands on
    python benchmarks/mapped_many_diagnosis.py --family round --seed 7
    python benchmarks/mapped_many_diagnosis.py --blossom --limit 20   # with Blossom's worst / mean
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mapped_vs_blossom import Blossom, domains, polygon_area  # noqa: E402

import cadquad  # noqa: E402
from cadquad.domains.polygon import DEFAULT_INTERIOR_POINT, as_domain, resolve_interior_point  # noqa: E402
from cadquad.kernels.geometry import scaled_jacobian  # noqa: E402
from cadquad.quadmesh import QuadMesh  # noqa: E402
from cadquad.schemes.mapped import grid as G  # noqa: E402
from cadquad.schemes.mapped import layouts as L  # noqa: E402
from cadquad.schemes.mapped import ring  # noqa: E402


def rows(v: np.ndarray, h: float, pieces: QuadMesh) -> list[tuple]:
    """Per layout: name, tied / built quads over area / h^2, worst / mean raw and smoothed, reason."""
    dom = as_domain(v)
    origin = 0.5 * (dom.vertices.min(axis=0) + dom.vertices.max(axis=0))
    local = dom.vertices - origin
    points = [resolve_interior_point(dom, p) - origin for p in (DEFAULT_INTERIOR_POINT, "inscribed")]
    per = polygon_area(v) / h**2
    cap = cadquad.api.MAPPED_BLOWUP * per
    ps = scaled_jacobian(pieces.points[pieces.quads])
    out = []
    for lay in L.layouts(local, points, h, sized=True, relax_over=cap):  # a loop over layouts
        if lay is None:
            continue
        tied = G.layout_counts(lay.untransitioned())[1]
        built = G.layout_counts(lay)[1]
        if built > 8 * max(cap, len(pieces.quads)):  # (not worth building)
            out.append((lay.name, tied / per, built / per, False, np.nan, np.nan, np.nan, np.nan, "over-cap"))
            continue
        pts, quads = G.refine_layout(lay)
        valid = G._valid(pts, quads, dom.area)
        raw = scaled_jacobian(pts[quads])
        sm = QuadMesh(points=pts, quads=quads, polygon=local).smoothed(max_edge=h)
        sj = scaled_jacobian(sm.points[sm.quads])
        least, least_mean = G._floor(lay)
        if built > max(cap, len(pieces.quads)):
            why = "over-cap"
        elif not valid:
            why = "fold"
        elif raw.min() < least or raw.mean() < least_mean:
            why = "floor"
        elif built > cap and (sj.min() < ps.min() - 1e-9 or sj.mean() < ps.mean() - cadquad.api.KEPT_MEAN):
            why = "worse"
        else:
            why = "ok"
        out.append(
            (lay.name, tied / per, built / per, valid, raw.min(), raw.mean(), sj.min(), sj.mean(), why)
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="many")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--random", type=int, default=300)
    ap.add_argument("--blossom", action="store_true", help="also Blossom at the pieces' count")
    ap.add_argument("--limit", type=int, default=0, help="the first N polygons of the family only")
    ap.add_argument("--no-bands", action="store_true", help="without the ogrid@bands layout (off by default)")
    args = ap.parse_args(argv)
    ring.BANDS = not args.no_bands  # the layouts listed; cadquad.mesh's own choice too
    ds = [d for d in domains(args.random, args.seed) if d.name.startswith(args.family + "-")]
    ds = ds[: args.limit or None]
    blossom = Blossom() if args.blossom else None
    anchors: list[tuple[float, ...]] = []
    reasons: Counter = Counter()
    best: dict[str, list] = {}
    for d in ds:  # a loop over polygons
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = cadquad.mesh(d.vertices, size=d.h)
        per = polygon_area(d.vertices) / d.h**2
        sj = scaled_jacobian(m.points[m.quads])
        seg = np.hypot(*(np.roll(d.vertices, -1, axis=0) - d.vertices).T)
        nb = int(np.ceil(seg / d.h - 1e-9).sum())
        print(
            f"{d.name}: k={len(d.vertices)} area/h^2={per:.0f} boundary={nb} (perimeter/h="
            f"{seg.sum() / d.h:.0f}) {m.scheme} {len(m.quads)} quads ({len(m.quads) / per:.2f}) "
            f"sj {sj.min():.3f}/{sj.mean():.3f}"
        )
        if blossom is not None:
            b = blossom.matched(d.vertices, len(m.quads))
            if b:
                anchors.append((sj.min(), sj.mean(), b["sj_min"], b["sj_mean"]))
                print(
                    f"    Blossom {b['quads']} quads ({b['quads'] / per:.2f}) sj {b['sj_min']:.3f}/{b['sj_mean']:.3f}"
                )
        for name, tied, built, valid, worst, mean, sworst, smean, why in rows(d.vertices, d.h, m):
            family = name.split("+")[0].split(" ")[0].rstrip("0123456789.<")
            reasons[(family, why)] += 1
            best.setdefault(family, []).append((built, sworst, smean, why))
            print(
                f"    {name:30s} tied {tied:5.2f} built {built:5.2f} {'valid' if valid else 'FOLD '} "
                f"raw {worst:.3f}/{mean:.3f} smoothed {sworst:.3f}/{smean:.3f} {why}"
            )
    print("layout family, reason: layouts (a polygon may have several of a family)")
    for (name, why), n in sorted(reasons.items()):
        print(f"  {name:28s} {why:10s} {n}")
    print("per family, its layouts: built count / (area / h^2) and smoothed worst / mean, medians")
    for name, got in sorted(best.items()):
        a = np.array([g[:3] for g in got], dtype=float)
        print(
            f"  {name:28s} {len(got):4d}: count {np.nanmedian(a[:, 0]):.2f}, "
            f"worst {np.nanmedian(a[:, 1]):.3f}, mean {np.nanmedian(a[:, 2]):.3f}"
        )
    if anchors:
        a = np.array(anchors)
        print(
            f"pieces / Blossom at the pieces' count, {len(a)} polygons (medians): worst "
            f"{np.median(a[:, 0]):.3f} / {np.median(a[:, 2]):.3f}, mean {np.median(a[:, 1]):.3f} / "
            f"{np.median(a[:, 3]):.3f}; Blossom's worst min / max {a[:, 2].min():.3f} / {a[:, 2].max():.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
