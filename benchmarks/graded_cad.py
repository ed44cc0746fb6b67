"""Graded CAD sizes: ``Refine`` near a large face measured exactly against the k-d tree of its samples.

``python benchmarks/graded_cad.py [--repeats 3]``. Per case, in one run, side by side:

- **exact**: ``cadquad.Refine(near=<face or edge>, size=s, growth=1.2)`` as the package
  builds it now: a plane, a whole cylinder, a line or a circle measured exactly in numpy
  (:mod:`cadquad.domains.surfaces`), other kinds sampled;
- **anchor (samples)**: the same ``Refine`` given the points the package sampled the
  feature with before (its edges every ``s / 4``; a face's tessellation within ``s / 20``
  filled with rows of points at most ``s / 4`` apart,
  :func:`cadquad.domains.sizing.surface_points`): distances by a k-d tree, each within
  ``0.61 s`` above the exact one.

Each is meshed ``cadquad.mesh(part, size=[h, refine])`` (the whole part), best of
``--repeats`` (the machine is shared and noisy); printed: quads, the worst edge over the
size at its midpoint measured with the *exact* distance (the promise: at most 1.25), the
time and the ratio anchor / exact.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import build123d as bd
import numpy as np

import cadquad
from cadquad.domains.sizing import Refine, surface_points

ROOT = Path(__file__).resolve().parent.parent


def samples(feature, size: float) -> np.ndarray:
    """The points a face or an edge was sampled with before (edges, then the surface)."""
    spacing = 0.25 * size
    pts = []
    for e in feature.edges():
        k = int(min(10_000, max(2, math.ceil(float(e.length) / spacing) + 1)))
        pts.append(np.asarray([tuple(v) for v in e.positions(np.linspace(0.0, 1.0, k).tolist())]))
    if isinstance(feature, bd.Face):
        vs, tris = feature.tessellate(0.2 * spacing)
        pts.append(surface_points(np.asarray([tuple(v) for v in vs]), np.asarray(tris), spacing))
    return np.concatenate(pts)


def worst(m: cadquad.QuadMesh, h: float, exact: Refine) -> float:
    """The longest edge over the size at its midpoint, the size from the exact distance."""
    q = m.quads
    e = np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2)
    a, b = m.points[e[:, 0]], m.points[e[:, 1]]
    size = np.minimum(h, exact(0.5 * (a + b)))
    return float((np.linalg.norm(b - a, axis=1) / size).max())


def best(part, size, repeats: int) -> tuple[cadquad.QuadMesh, float]:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        m = cadquad.mesh(part, size=size)
        times.append(time.perf_counter() - t)
    return m, min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the curved walls are not meshed
    flange = bd.import_step(str(ROOT / "models/cad/flange_hex.step"))
    plate = bd.import_step(str(ROOT / "models/cad/plate_with_holes.step"))
    outer = max(flange.faces().filter_by(bd.GeomType.CYLINDER), key=lambda f: f.area)
    top = max(flange.faces().filter_by(bd.GeomType.PLANE), key=lambda f: f.area)
    edge = max(flange.edges(), key=lambda e: e.length)
    hole = plate.faces().filter_by(bd.GeomType.CYLINDER)[0]
    cases = [
        ("flange_hex, outer wall", flange, outer, 5.7),
        ("flange_hex, longest edge", flange, edge, 5.7),
        ("flange_hex, top face", flange, top, 5.7),
        ("plate_with_holes, a hole's wall", plate, hole, 4.0),
        ("plate_with_holes, a hole's wall", plate, hole, 2.0),
    ]
    print(
        "| case | h | refined to | quads exact / samples | worst edge / size | exact s | samples s | ratio |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, part, face, h in cases:
        s = h / 5
        exact = Refine(near=face, size=s, growth=1.2)
        anchor = Refine(near=samples(face, s), size=s, growth=1.2)
        cadquad.mesh(part, size=[h, exact])  # warm-up
        m_e, t_e = best(part, [h, exact], args.repeats)
        m_a, t_a = best(part, [h, anchor], args.repeats)
        w_e, w_a = worst(m_e, h, exact), worst(m_a, h, exact)
        print(
            f"| {name} | {h:g} | {s:.3g} | {len(m_e.quads)} / {len(m_a.quads)} | {w_e:.2f} / {w_a:.2f} "
            f"| {t_e:.2f} | {t_a:.2f} | {t_a / t_e:.1f}x |"
        )


if __name__ == "__main__":
    main()
