"""Fingerprints of many meshes: prove a refactoring changed no mesh, bit for bit.

    python benchmarks/fingerprints.py -o before.json   # on the old code
    python benchmarks/fingerprints.py -o after.json    # on the new code
    python benchmarks/fingerprints.py --compare before.json after.json

Each case is a sha256 of the mesh's points, quads, elements and every set (names and
members), plus its scheme and counts. The cases: every bundled model under every
scheme at several divisions and sizes, smoothed and not, second order, renumbered;
seeded random convex polygons, concave polygons and polygons with holes; the bundled
CAD parts at two sizes; and the bytes of the native text files written from a few.
An error is fingerprinted by its type and message.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def digest(m) -> str:
    h = hashlib.sha256()
    for a in (m.points, m.quads, m.elements if m.elements is not None else np.zeros(0)):
        h.update(np.ascontiguousarray(a).tobytes())
    for sets in (m.point_sets, m.edge_sets, m.cell_sets):
        for k in sorted(sets):
            h.update(k.encode())
            h.update(np.ascontiguousarray(sets[k]).tobytes())
    return f"{m.scheme}:{len(m.quads)}:{len(m.points)}:{h.hexdigest()[:24]}"


def cases():
    import shapely

    import cadquad

    names = [n for n in cadquad.models.names() if n not in cadquad.models.ALIASES]
    for name in names:
        for scheme in ("mapped", "quads", "fan", "pieces", "triangles"):
            for n in (2, 4, 8):
                yield (
                    f"{name}/{scheme}/n{n}",
                    lambda name=name, scheme=scheme, n=n: cadquad.mesh(name, divisions=n, scheme=scheme),
                )
            for frac in (0.3, 0.11, 0.05):
                yield (
                    f"{name}/{scheme}/h{frac}",
                    lambda name=name, scheme=scheme, frac=frac: cadquad.mesh(
                        name, size=frac * _diameter(name), scheme=scheme
                    ),
                )
        yield f"{name}/default/h0.07", lambda name=name: cadquad.mesh(name, size=0.07 * _diameter(name))
        yield f"{name}/default", lambda name=name: cadquad.mesh(name)
        yield (
            f"{name}/quads/n6/smooth",
            lambda name=name: cadquad.mesh(name, divisions=6, scheme="quads", smooth=True),
        )
        yield f"{name}/mapped/nosmooth", lambda name=name: cadquad.mesh(name, divisions=6, smooth=False)
        for kind in ("quad8", "quad9", "triangle6"):
            yield (
                f"{name}/{kind}",
                lambda name=name, kind=kind: cadquad.mesh(name, divisions=4, scheme="quads").second_order(
                    kind
                ),
            )
        yield f"{name}/rcm", lambda name=name: cadquad.mesh(name, divisions=6).renumbered()
    rng = np.random.default_rng(20261216)
    for i in range(150):
        k = int(rng.integers(3, 14))
        t = np.sort(rng.uniform(0, 2 * np.pi, k))
        aspect = float(rng.choice([1.0, 0.5, 0.2, 0.1]))
        v = np.c_[np.cos(t), aspect * np.sin(t)] * 10 ** rng.uniform(-2, 3) + rng.uniform(-100, 100, 2)
        hull = np.asarray(shapely.MultiPoint(v).convex_hull.exterior.coords)[:-1]
        area = shapely.Polygon(hull).area
        h = float(np.sqrt(area / rng.uniform(30, 3000)))
        yield f"convex{i}", lambda hull=hull, h=h: cadquad.mesh(hull, size=h)
        if i % 3 == 0:
            yield f"convex{i}/quads", lambda hull=hull, h=h: cadquad.mesh(hull, size=h, scheme="quads")
    for i in range(60):
        k = int(rng.integers(5, 16))
        t = np.sort(rng.uniform(0, 2 * np.pi, k))
        r = rng.uniform(0.4, 1.0, k)
        poly = shapely.Polygon(np.c_[r * np.cos(t), r * np.sin(t)] * 10)
        if i % 2:
            hole = shapely.Point(rng.uniform(-1, 1, 2)).buffer(float(rng.uniform(0.5, 2)), 6)
            if poly.contains(hole):
                poly = poly.difference(hole)
        h = float(np.sqrt(poly.area / rng.uniform(50, 2000)))
        yield f"region{i}", lambda poly=poly, h=h: cadquad.mesh(poly, size=h)
    for step in sorted((ROOT / "models" / "cad").glob("*.step")):
        for size in (8.0, 3.0):
            yield f"cad/{step.stem}/h{size}", lambda step=step, size=size: cadquad.mesh(step, size=size)
        yield f"cad/{step.stem}/quad8", lambda step=step: cadquad.mesh(step, size=8.0).second_order("quad8")


def _diameter(name: str) -> float:
    import cadquad

    v = np.asarray(cadquad.models.load(name).vertices)
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))


def files(results: dict[str, str]) -> None:
    import cadquad

    with tempfile.TemporaryDirectory() as d:
        for name, make in (
            ("six", lambda: cadquad.mesh("six_sided", divisions=6)),
            ("plate", lambda: cadquad.mesh(ROOT / "models" / "cad" / "plate_with_holes.step", size=8.0)),
        ):
            m = make()
            for ext in (".obj", ".inp", ".ply"):
                p = Path(d) / f"{name}{ext}"
                m.write(p)
                results[f"file/{name}{ext}"] = hashlib.sha256(p.read_bytes()).hexdigest()[:24]


def run(out: Path) -> None:
    import cadquad

    results: dict[str, str] = {}
    warnings.simplefilter("ignore")
    for key, make in cases():
        try:
            results[key] = digest(make())
        except cadquad.CadquadError as exc:
            results[key] = f"error:{type(exc).__name__}:{exc}"
    files(results)
    out.write_text(json.dumps(results, indent=1, sort_keys=True))
    print(f"{len(results)} fingerprints -> {out}")


def compare(a: Path, b: Path) -> int:
    x, y = json.loads(a.read_text()), json.loads(b.read_text())
    diff = sorted(k for k in x.keys() | y.keys() if x.get(k) != y.get(k))
    for k in diff[:50]:
        print(f"{k}\n  {x.get(k)}\n  {y.get(k)}")
    print(f"{len(x)} vs {len(y)} fingerprints, {len(diff)} differ")
    return 1 if diff else 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-o", "--output", type=Path, default=Path("fingerprints.json"))
    p.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    args = p.parse_args()
    sys.exit(compare(*args.compare) if args.compare else run(args.output))
