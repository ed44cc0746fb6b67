"""Graded meshes' count and edge lengths against the size: seeded random regions, before/after.

``python benchmarks/graded_count.py [--anchor COMMIT] [--cases 24]``. The anchor commit's
package (``git archive`` into a temporary folder) and this worktree's mesh the same seeded
regions in one run, each in its own subprocess: rectangles with one to three round or
polygonal holes, sized by ``[h, Refine(near=a hole, size=h / k, growth=1.2)]`` or by a
callable rising linearly across the region. Printed per case and side by side: quads over
the integral of ``1 / size^2`` (``graded_count``), the median, 95th percentile and largest
edge over the size at its midpoint, and the worst and mean scaled Jacobian. Counts and
shapes do not depend on the machine's load (no times are measured).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def regions(n: int):
    """``n`` seeded (region, size description) pairs. A round hole is a polygon whose sides
    are about twice the size asked for there (each becomes two edges), as in
    ``benchmarks/kt_plate.py``: finer sides would force finer quads whatever the size."""
    import numpy as np
    import shapely

    rng = np.random.default_rng(14)
    out = []
    for i in range(n):
        w, hgt = rng.uniform(4.0, 12.0), rng.uniform(3.0, 8.0)
        h = float(rng.uniform(0.15, 0.6) * min(w, hgt) / 4.0)
        spec = {"kind": "refine" if i % 3 else "callable", "h": h, "k": float(rng.choice([4, 8, 16])), "w": w}
        holes = []
        for _ in range(int(rng.integers(1, 4))):
            r = rng.uniform(0.2, 0.12 * min(w, hgt))
            c = (rng.uniform(r + 0.5, w - r - 0.5), rng.uniform(r + 0.5, hgt - r - 0.5))
            if spec["kind"] == "callable":
                local = h * (0.3 + 0.7 * min(1.0, max(0.0, (c[0] - r) / w)))
            else:
                local = h / spec["k"] if not holes else h
            sides = max(6, int(np.ceil(2.0 * np.pi * r / (2.0 * local))))
            t = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
            hole = shapely.Polygon(np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)]))
            if all(hole.distance(o) > 0.3 for o in holes):
                holes.append(hole)
        region = shapely.box(0.0, 0.0, w, hgt).difference(shapely.union_all(holes))
        spec["ring"] = list(holes[0].exterior.coords)
        out.append((region, spec))
    return out


def sizes(region, spec):
    import numpy as np
    import shapely

    import cadquad

    if spec["kind"] == "refine":
        ring = shapely.LineString(spec["ring"])
        return [spec["h"], cadquad.Refine(near=ring, size=spec["h"] / spec["k"], growth=1.2)]
    h, w = spec["h"], spec["w"]
    return lambda p: h * (0.3 + 0.7 * np.clip(p[:, 0] / w, 0.0, 1.0))


def measure(n: int) -> list[dict]:
    """Mesh every case with the package on ``sys.path``; the figures, or the error."""
    import numpy as np

    import cadquad
    from cadquad.domains.sizing import size_field
    from cadquad.kernels.geometry import scaled_jacobian
    from cadquad.schemes.pieces.region import edge_size_ratio, graded_count

    rows = []
    for region, spec in regions(n):
        size = sizes(region, spec)
        try:
            m = cadquad.mesh(region, size=size)
        except Exception as e:  # a failure is a result too: shown, not hidden
            rows.append({"error": f"{type(e).__name__}: {e}"[:60]})
            continue
        field = size_field(size, region.bounds)
        ratio = edge_size_ratio(m.points, m.edges, field)
        sj = scaled_jacobian(m.points[m.quads])
        med, p95 = np.percentile(ratio, [50, 95])
        rows.append(
            {
                "quads": len(m.quads),
                "count": len(m.quads) / graded_count(region, field),
                "med": float(med),
                "p95": float(p95),
                "max": float(ratio.max()),
                "worst": float(sj.min()),
                "mean": float(sj.mean()),
            }
        )
    return rows


def run(path: Path, n: int) -> list[dict]:
    env = {**os.environ, "PYTHONPATH": str(path)}
    code = f"import sys, json, cadquad; assert cadquad.__file__.startswith({str(path)!r}); sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import graded_count as g; print(json.dumps(g.measure({n})))"
    # Run from ``path``: ``python -c`` puts the working folder first on sys.path.
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=path, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--anchor", default="f3f2766", help="the commit to compare against")
    p.add_argument("--cases", type=int, default=24)
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", args.anchor, "cadquad"], capture_output=True, check=True
        )
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        before = run(Path(tmp), args.cases)
    after = run(ROOT, args.cases)
    specs = [s for _, s in regions(args.cases)]
    head = "case kind      quads/integral  edge/size med    p95      max     worst SJ      mean SJ"
    print(f"anchor {args.anchor} -> this worktree (each figure: before -> after)\n{head}")
    sums = {"before": [], "after": []}
    for i, (b, a, s) in enumerate(zip(before, after, specs, strict=True)):
        if "error" in b or "error" in a:
            print(
                f"{i:4d} {s['kind']:8s}  {b.get('error', b.get('quads'))} -> {a.get('error', a.get('quads'))}"
            )
            continue
        sums["before"].append(b)
        sums["after"].append(a)
        print(
            f"{i:4d} {s['kind']:8s}  {b['count']:5.2f}->{a['count']:5.2f}  {b['med']:.2f}->{a['med']:.2f}"
            f"  {b['p95']:.2f}->{a['p95']:.2f}  {b['max']:.2f}->{a['max']:.2f}"
            f"  {b['worst']:.3f}->{a['worst']:.3f}  {b['mean']:.3f}->{a['mean']:.3f}"
        )
    for key in ("count", "med", "p95", "max", "worst", "mean"):
        vb = [r[key] for r in sums["before"]]
        va = [r[key] for r in sums["after"]]
        agg = min if key == "worst" else max if key == "max" else (lambda v: sum(v) / len(v))
        print(
            f"{key:6s} ({'min' if key == 'worst' else 'max' if key == 'max' else 'mean'}): {agg(vb):.3f} -> {agg(va):.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
