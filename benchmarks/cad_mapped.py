"""Mappable CAD faces: the part-wide interval assignment against the code before it, side by side.

Issue 13's "Mappable CAD faces": a planar face of four logical sides (chains of edges,
straight or curved) gets a structured grid when the part's edge counts are chosen at
once (:mod:`cadquad.cad.intervals`). This script meshes every corpus part
(``tests/data/corpus``) and every bundled model (``models/cad``) with ``size = h``,
``h = diagonal / D`` rounded to 3 digits (``--divisions``, default 25 and 80, as
``benchmarks/cad_corpus.py``), twice: with the source tree given by ``--anchor`` first
on the path (the code before the assignment, say ``git archive <commit> | tar -x -C
/tmp/anchor``) and with this checkout's. Each tree runs in its own child process, the
two alternating part by part; each call is timed best of ``--repeats`` (after a
warm-up), end to end from the file.

Printed per part and size: the faces meshed structured (``"grid"``, ``"mapped"`` or
``"submapped"`` in ``m.cad.face_schemes``) of the faces meshed, for both; quads; worst
and mean scaled Jacobian (``!`` where the worst fell); times and their ratio; the faces
found mappable but left to pieces (``m.cad.unmapped``). Then the totals per size, and
the parts whose worst quad fell. The machine may be shared: times are
best-of, and only totals' ratios mean much.

Run from the repository root::

    python benchmarks/cad_mapped.py --anchor /tmp/anchor
    python benchmarks/cad_mapped.py --anchor /tmp/anchor --part clevis --divisions 40 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(
    p
    for d in (ROOT / "tests" / "data" / "corpus", ROOT / "models" / "cad")
    for p in d.iterdir()
    if p.suffix in (".step", ".brep")
)


def measure(path: str, divisions: float, repeats: int) -> dict:
    """One part at one size, in this process (the child's side)."""
    import gc

    import numpy as np

    import cadquad
    from cadquad.cad.occ import load_shape
    from cadquad.cad.occ_topology import topology
    from cadquad.kernels.geometry import scaled_jacobian

    h = float(f"{topology(load_shape(path)).diagonal / divisions:.3g}")
    best, m, err = float("inf"), None, ""
    for _ in range(repeats + 1):  # the first call warms up
        gc.collect()
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m = cadquad.mesh(path, size=h)
        except Exception as exc:  # noqa: BLE001 (a failing part is recorded, not fatal)
            err = f"{type(exc).__name__}: {str(exc).splitlines()[0][:120]}"
        best = min(best, time.perf_counter() - t0)
    if m is None:
        return {"h": h, "error": err, "time": best}
    # The scaled Jacobian in each quad's own plane (every face is planar).
    xyz = m.points[m.quads]
    e1, e2 = xyz[:, 1] - xyz[:, 0], xyz[:, 3] - xyz[:, 0]
    ex = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    nrm = np.cross(e1, e2)
    ey = np.cross(nrm / np.linalg.norm(nrm, axis=1, keepdims=True), ex)
    rel = xyz - xyz[:, :1]
    xy = np.stack([(rel * ex[:, None]).sum(-1), (rel * ey[:, None]).sum(-1)], axis=-1)
    sj = scaled_jacobian(xy)
    schemes = list(m.cad.face_schemes)
    return {
        "h": h,
        "error": "",
        "time": best,
        "faces": len(schemes),
        "structured": sum(s in ("grid", "mapped", "submapped") for s in schemes),
        "mapped": schemes.count("mapped"),
        "submapped": schemes.count("submapped"),
        "unmapped": list(getattr(m.cad, "unmapped", ())),
        "quads": len(m.quads),
        "sj_min": float(sj.min()),
        "sj_mean": float(sj.mean()),
    }


def child(tree: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=tree)
    return subprocess.Popen(
        [sys.executable, __file__, "--child"],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=tree,
    )


def ask(proc: subprocess.Popen, job: dict) -> dict:
    proc.stdin.write(json.dumps(job) + "\n")
    proc.stdin.flush()
    return json.loads(proc.stdout.readline())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--anchor", help="source tree of the code before the assignment")
    ap.add_argument("--part", action="append", help="a part's file stem (repeatable; default all)")
    ap.add_argument("--divisions", type=float, action="append", help="h = diagonal / D (default 25, 80)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        for line in sys.stdin:
            job = json.loads(line)
            print(json.dumps(measure(job["path"], job["d"], job["repeats"])), flush=True)
        return
    if not args.anchor:
        raise SystemExit("--anchor is required: the source tree to compare with")
    files = [p for p in FILES if not args.part or p.stem in args.part]
    trees = {"before": str(Path(args.anchor).resolve()), "after": str(ROOT)}
    procs = {k: child(t) for k, t in trees.items()}
    print(f"load average at start: {os.getloadavg()}")
    for d in args.divisions or [25.0, 80.0]:
        print(f"\nh = diagonal / {d:g}")
        print(
            f"{'part':24s} {'structured':>15s} {'quads':>13s} {'worst SJ':>11s} {'mean SJ':>11s}"
            f" {'time s':>13s} {'ratio':>5s}  unmapped"
        )
        tot = {
            k: {"faces": 0, "structured": 0, "mapped": 0, "submapped": 0, "quads": 0, "time": 0.0}
            for k in trees
        }
        fell = []
        for p in files:  # one part at a time, both trees
            r = {k: ask(procs[k], {"path": str(p), "d": d, "repeats": args.repeats}) for k in trees}
            a, b = r["before"], r["after"]
            for k in trees:
                tot[k]["time"] += r[k]["time"]
            if a["error"] or b["error"]:
                print(f"{p.stem:24s} before: {a['error'] or 'ok'}; after: {b['error'] or 'ok'}")
                continue
            for k in trees:
                for f in ("faces", "structured", "mapped", "submapped", "quads"):
                    tot[k][f] += r[k].get(f, 0)
            if b["sj_min"] < a["sj_min"]:
                fell.append(f"{p.stem} {a['sj_min']:.3f} -> {b['sj_min']:.3f}")
            print(
                f"{p.stem:24s} {a['structured']:3d}/{a['faces']:<3d}{b['structured']:4d}/{b['faces']:<3d}"
                f" {a['quads']:6d} {b['quads']:6d} {a['sj_min']:5.2f} {b['sj_min']:5.2f}"
                + ("!" if b["sj_min"] < a["sj_min"] else " ")
                + f"{a['sj_mean']:5.2f} {b['sj_mean']:5.2f} {a['time']:6.3f} {b['time']:6.3f}"
                f" {a['time'] / b['time']:5.2f}  {len(b['unmapped'])}"
                + (f": {b['unmapped'][0][:90]}" if b["unmapped"] else "")
            )
        a, b = tot["before"], tot["after"]
        print(
            f"total: structured faces {a['structured']}/{a['faces']} ({100 * a['structured'] / a['faces']:.1f} %)"
            f" -> {b['structured']}/{b['faces']} ({100 * b['structured'] / b['faces']:.1f} %, of them"
            f" {b['mapped']} mapped, {b['submapped']} submapped); quads {a['quads']} -> {b['quads']}"
            f" ({100 * (b['quads'] / a['quads'] - 1):+.1f} %); time {a['time']:.2f} s -> {b['time']:.2f} s"
            f" (before / after {a['time'] / b['time']:.2f})"
        )
        print(f"worst quad fell on {len(fell)} part(s)" + "".join(f"\n  {x}" for x in fell))
    print(f"load average at end: {os.getloadavg()}")
    for p in procs.values():
        p.stdin.close()
        p.wait()


if __name__ == "__main__":
    main()
