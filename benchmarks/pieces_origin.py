"""Where the pieces lose mean quality and regularity: quads and irregular nodes by origin.

One run, ``cadquad.mesh(region, size=h)`` (``layers=0``, the default pieces) on the three
regions of ``benchmarks/layers_quality.py`` and ``--plates`` seeded random plates with holes
(``layers_default.random_case``'s plates, as ``layers_quality.py --plates`` picks them). The
face's :class:`~cadquad.schemes.pieces.values.FaceMesh` is caught on its way out of
``mesh_loops`` (one-part regions only; others are counted and left out) and each final quad
is labelled by the piece it was split from:

- ``lattice``: a lattice cell taken as it is (4 quads; never smoothed);
- ``pair``: a band quad merged from two triangles (4 quads);
- ``triangle``: a triangle left over (3 quads);
- ``pentagon``: a triangle absorbed into a merged quad (5 quads).

Per origin: the quads, their share, the worst / mean scaled Jacobian, the share of the
mesh's loss ``sum(1 - sj)`` they carry. The irregular interior nodes (in other than four
quads) by kind: a triangle's centre (3 quads), a pentagon's centre (5), a piece corner (a
node of the triangulation or lattice in other than four pieces), other. With ``--params
k=v ...`` (``PiecesParams`` fields) a second run with those, side by side.

Run: ``python benchmarks/pieces_origin.py [--plates 30] [--seed 2027] [--params cleanup=True]``.
"""

from __future__ import annotations

import argparse
import ast
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import cadquad
from cadquad.schemes.pieces import params as pieces_params
from cadquad.schemes.pieces import region as pieces_region

sys.path.insert(0, str(Path(__file__).resolve().parent))
import layers_quality as lq  # noqa: E402

ORIGINS = ("lattice", "pair", "triangle", "pentagon")
KINDS = ("triangle centre", "pentagon centre", "piece corner", "other")


def labels(fm) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Each quad's origin (index into :data:`ORIGINS`), in the split's order (triangles,
    quadrilaterals: the lattice cells first, then pentagons)."""
    pc = fm.pieces
    t, nd, nq, npent = len(pc.triangles), pc.n_direct, len(pc.quads), len(pc.pentagons)
    return np.concatenate(
        [np.full(3 * t, 2), np.full(4 * nd, 0), np.full(4 * (nq - nd), 1), np.full(5 * npent, 3)]
    )


def node_kinds(fm, n_points: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Each node's kind (index into :data:`KINDS`); the split numbers centres last."""
    pc = fm.pieces
    kind = np.full(n_points, 3)
    nc = len(pc.triangles) + len(pc.quads) + len(pc.pentagons)
    first = n_points - nc  # the centres: triangles, quadrilaterals, pentagons
    kind[first : first + len(pc.triangles)] = 0
    kind[n_points - len(pc.pentagons) :] = 1
    # The pieces' own nodes: boundary nodes first, then the interior ones (after the midpoints).
    n_in = len(pc.points) - _nb(fm)
    kind[fm.n_boundary : fm.n_boundary + n_in] = 2
    return kind


def _nb(fm) -> int:  # type: ignore[no-untyped-def]
    """The coarse boundary nodes (the rest of the boundary are their midpoints)."""
    return fm.n_boundary // 2


class Catch:
    """``mesh_loops`` wrapped: the last face mesh it returned."""

    def __init__(self) -> None:
        self.inner = pieces_region.mesh_loops
        self.last = None

    def __call__(self, *a, **k):  # type: ignore[no-untyped-def]
        self.last = self.inner(*a, **k)
        return self.last


def cases(n: int, seed: int) -> list[tuple[str, object, float]]:
    from layers_default import random_case

    out = [(name, lq.region_of(*spec[:3]), spec[3]) for name, spec in lq.SPECS.items()]
    rng = np.random.default_rng(seed)
    i = got = 0
    while got < n:
        c = random_case(rng, i)
        if i % 3 == 0 and c is not None:
            out.append((c.name, c.region, c.spec[3]))
            got += 1
        i += 1
    return out


def run(all_cases, params, smooth=True):  # type: ignore[no-untyped-def]
    catch = Catch()
    pieces_region.mesh_loops = catch
    saved = pieces_params.DEFAULT
    rows, skipped, t_cpu = [], 0, 0.0
    try:
        for name, region, h in all_cases:  # a loop over the regions
            catch.last = None
            t0 = time.process_time()
            m = _with(pieces_params.DEFAULT if params is None else params, region, h, smooth)
            t_cpu += time.process_time() - t0
            m.validate()
            fm = catch.last
            sj = cadquad.quality(m).scaled_jacobian
            r = lq.measure(m, region)
            row = {"name": name, "quads": len(m.quads), "worst": float(sj.min()), "mean": float(sj.mean())}
            row["irregular"] = r.irregular
            if (
                fm is None
                or not np.array_equal(fm.quads, m.quads)
                or len(labels(fm)) != len(m.quads)  # the clean-up changed the split's quads
            ):
                skipped += 1
                row["origin"] = None
            else:
                lab = labels(fm)
                row["origin"] = lab
                row["sj"] = sj
                val = np.bincount(m.quads.ravel(), minlength=len(m.points))
                interior = np.ones(len(m.points), dtype=bool)
                interior[: fm.n_boundary] = False
                kind = node_kinds(fm, len(m.points))
                irr = interior & (val != 4) & (val > 0)
                row["kinds"] = np.bincount(kind[irr], minlength=len(KINDS))
                row["corner_val"] = val[irr & (kind == 2)]
            rows.append(row)
    finally:
        pieces_region.mesh_loops = catch.inner
        pieces_params.DEFAULT = saved
    return rows, skipped, t_cpu


def _with(params, region, h, smooth=True):  # type: ignore[no-untyped-def]
    from cadquad.domains.region import as_region
    from cadquad.schemes.pieces.region import mesh_pieces

    return mesh_pieces(as_region(region), size=h, params=params, smooth=smooth)


def table(rows, title: str) -> None:  # type: ignore[no-untyped-def]
    ok = [r for r in rows if r["origin"] is not None]
    if not ok:
        print(f"\n{title}: no mesh labelled by origin")
        return
    lab = np.concatenate([r["origin"] for r in ok])
    sj = np.concatenate([r["sj"] for r in ok])
    loss = (1 - sj).sum()
    print(f"\n{title}: {len(ok)} meshes, {len(lab)} quads, mean {sj.mean():.4f}\n")
    print("| origin | quads | share | worst SJ | mean SJ | share of the loss sum(1 - SJ) | quads < 0.8 |")
    print("|---|---|---|---|---|---|---|")
    for k, name in enumerate(ORIGINS):  # a loop over the origins
        s = sj[lab == k]
        if not len(s):
            print(f"| {name} | 0 | | | | | |")
            continue
        print(
            f"| {name} | {len(s)} | {100 * len(s) / len(sj):.1f} % | {s.min():.3f} | {s.mean():.4f} | "
            f"{100 * (1 - s).sum() / loss:.1f} % | {int((s < 0.8).sum())} |"
        )
    kinds = sum(r["kinds"] for r in ok)
    cv = np.concatenate([r["corner_val"] for r in ok])
    print("\n| irregular interior node | count | share |")
    print("|---|---|---|")
    for k, name in enumerate(KINDS):
        print(f"| {name} | {int(kinds[k])} | {100 * kinds[k] / kinds.sum():.1f} % |")
    vals, cnt = np.unique(cv, return_counts=True)
    print("\npiece corners by valence: " + ", ".join(f"{v}: {c}" for v, c in zip(vals, cnt, strict=True)))


def summary(rows, rows2=None) -> None:  # type: ignore[no-untyped-def]
    if rows2 is None:
        return
    print("\n| case | quads | worst | mean | irregular |")
    print("|---|---|---|---|---|")
    for a, b in zip(rows, rows2, strict=True):
        print(
            f"| {a['name']} | {a['quads']} -> {b['quads']} | {a['worst']:.3f} -> {b['worst']:.3f} | "
            f"{a['mean']:.4f} -> {b['mean']:.4f} | {a['irregular']} -> {b['irregular']} |"
        )
    w = np.array([b["worst"] - a["worst"] for a, b in zip(rows, rows2, strict=True)])
    print(
        f"\nworst lower on {int((w < -1e-9).sum())} of {len(w)}, by > 0.02 on {int((w < -0.02).sum())} "
        f"(most {max(-w.min(), 0):.3f}); higher on {int((w > 1e-9).sum())}"
    )
    for label, rs in (("before", rows), ("after", rows2)):
        print(
            f"{label}: quads {sum(r['quads'] for r in rs)}, mean of worst {np.mean([r['worst'] for r in rs]):.4f}, "
            f"mean of mean {np.mean([r['mean'] for r in rs]):.4f}, irregular {sum(r['irregular'] for r in rs)}"
        )


def parse(items: list[str]) -> pieces_params.PiecesParams:
    kw = {}
    for it in items:
        k, v = it.split("=", 1)
        kw[k] = ast.literal_eval(v)
    return replace(pieces_params.DEFAULT, **kw)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plates", type=int, default=30)
    ap.add_argument("--seed", type=int, default=2027)
    ap.add_argument("--params", nargs="*", default=None, help="PiecesParams fields k=v for a second run")
    ap.add_argument("--smooth", default=None, help="a smoothing method for the second run")
    ap.add_argument("--quiet", action="store_true", help="only the side-by-side summary")
    args = ap.parse_args(argv)
    all_cases = cases(args.plates, args.seed)
    rows, skipped, t = run(all_cases, None)
    if not args.quiet:
        for lo, hi, title in ((0, 3, "the three layers_quality regions"), (3, None, f"{args.plates} plates")):
            table(rows[lo:hi], title)
    print(f"\nleft out (more than one part, or caught mesh not the final): {skipped}; CPU {t:.1f} s")
    if args.params is not None or args.smooth:
        p = parse(args.params or [])
        rows2, skipped2, t2 = run(all_cases, p, args.smooth or True)
        if not args.quiet:
            for lo, hi, title in ((0, 3, "regions, with params"), (3, None, "plates, with params")):
                table(rows2[lo:hi], title)
        print(f"\nwith {args.params}: left out {skipped2}; CPU {t2:.1f} s")
        summary(rows, rows2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
