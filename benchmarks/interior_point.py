"""Which interior point gives the better quads? centroid vs inscribed-circle centre vs polylabel.

The paper picks "an appropriate interior point" (its code uses points like the
centroid). This script meshes, with each choice and both schemes, every bundled
model that uses an interior point plus seeded random convex polygons (round,
thin and many-sided), and prints the worst and mean scaled Jacobian. The quality
of a cadquad mesh does not depend on n (every subregion triangle is refined
into similar copies of itself), so n = 2 measures it exactly.

Run: ``python benchmarks/interior_point.py [--random 300]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cadquad
from cadquad.kernels.geometry import scaled_jacobian

METHODS = ("centroid", "inscribed", "polylabel")


def random_polygons(count: int, seed: int = 7) -> list[tuple[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        kind = ("round", "thin", "many")[i % 3]
        k = int(rng.integers(5, 12)) if kind != "many" else int(rng.integers(16, 40))
        aspect = 1.0 if kind != "thin" else float(rng.uniform(0.05, 0.3))
        gaps = rng.uniform(0.2, 1.0, size=k)
        t = np.cumsum(gaps / gaps.sum() * 2 * np.pi)
        xy = np.column_stack([np.cos(t), aspect * np.sin(t)])
        # A random affine shear makes the centroid and the inscribed centre differ.
        a = np.array([[1.0, rng.uniform(-0.6, 0.6)], [0.0, 1.0]])
        out.append((f"random_{kind}_{i}", xy @ a.T))
    return out


def measure(domain, scheme: str, method: str) -> tuple[float, float]:
    m = cadquad.mesh(domain, divisions=2, scheme=scheme, interior_point=method)
    sj = scaled_jacobian(m.points[m.quads])
    return float(sj.min()), float(sj.mean())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=300, help="number of random polygons")
    args = ap.parse_args(argv)
    domains: list[tuple[str, object]] = []
    for name in cadquad.models.names():
        if name in cadquad.models.ALIASES:
            continue
        model = cadquad.models.load(name)
        if len(model.vertices) >= 5:
            domains.append((name, model))
    domains += random_polygons(args.random)

    t0 = time.perf_counter()
    for scheme in ("quads", "fan"):
        res = {me: np.array([measure(d, scheme, me) for _, d in domains]) for me in METHODS}
        print(
            f"\nscheme={scheme!r}: {len(domains)} domains ({len(domains) - args.random} models, {args.random} random)"
        )
        print(
            f"{'interior point':>14} | {'mean of min SJ':>14} | {'worst min SJ':>12} | {'mean of mean SJ':>15} | {'best min SJ on':>14}"
        )
        mins = np.stack([res[me][:, 0] for me in METHODS])
        best = np.argmax(mins, axis=0)
        for i, me in enumerate(METHODS):
            r = res[me]
            print(
                f"{me:>14} | {r[:, 0].mean():14.4f} | {r[:, 0].min():12.4f} | {r[:, 1].mean():15.4f} | "
                f"{int((best == i).sum()):>5d} domains"
            )
        print("models:")
        for j, (name, _) in enumerate(domains[: len(domains) - args.random]):
            print(
                f"  {name:32s} "
                + "  ".join(f"{me}: {res[me][j, 0]:.3f}/{res[me][j, 1]:.3f}" for me in METHODS)
            )
    print(f"\n(min SJ / mean SJ per model; {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
