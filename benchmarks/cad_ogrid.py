"""O-grid faces against the pieces on the same faces: the CAD corpus, a plate with a hole, a slotted plate.

For every part, the mesh with O-grid faces (``cadquad.cad.ogrid``) and, in the same run, the
mesh without them (``detect`` answering "not one in shape" for every face: the code before,
the faces meshed by the pieces, their holes' edges uniformly divided). Per part and size:
the faces recorded ``"ogrid"``, the worst and mean scaled Jacobian of their quads in both
meshes, the irregular interior nodes of those faces (not on the face's boundary, not in
four quads) in both, the first ring's aspect at the hole (each quad on the hole: its depth
over its side on the hole; mean and range over the faces) in both, the faces meshed with
and without (none may be lost) and any O-grid refusal recorded in ``m.cad.unmapped``.
Quality only; no times.

Run from the repository root::

    python benchmarks/cad_ogrid.py                   # corpus at diagonal / 25 and / 80, plates
    python benchmarks/cad_ogrid.py --no-corpus       # the plates only
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquad  # noqa: E402
from cadquad.cad import ogrid  # noqa: E402
from cadquad.quality import quality  # noqa: E402


def plate(
    w: float = 10.0,
    h: float = 10.0,
    r: float = 2.0,
    at: tuple[float, float] = (0.0, 0.0),
    slot: tuple[float, float] | None = None,
):
    """A plate ``w`` by ``h``, 1 thick, with a hole of radius ``r`` or a slot, centred at ``at``."""
    import build123d as bd

    with bd.BuildPart() as p:
        with bd.BuildSketch():
            bd.Rectangle(w, h)
            with bd.Locations(at):
                if slot:
                    bd.SlotOverall(*slot, mode=bd.Mode.SUBTRACT)
                else:
                    bd.Circle(r, mode=bd.Mode.SUBTRACT)
        bd.extrude(amount=1)
    return p.part


def _irregular(m: cadquad.QuadMesh, cells: np.ndarray) -> int:
    """Interior nodes of these quads (off their boundary) not in exactly four of them."""
    q = m.quads[cells]
    e = np.sort(np.stack([q, np.roll(q, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    edges, n = np.unique(e, axis=0, return_counts=True)
    boundary = np.unique(edges[n == 1])
    nodes, val = np.unique(q, return_counts=True)
    inner = ~np.isin(nodes, boundary)
    return int((val[inner] != 4).sum())


def first_ring(points: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """One face's quads on its hole: each one's depth (the mean of its two sides off the hole)
    over its side on the hole. The hole is the boundary loop of the smaller extent."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    key = np.sort(np.stack([quads, np.roll(quads, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    edges, inv, n = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = edges[n == 1]
    nodes = np.unique(boundary)
    ends = np.searchsorted(nodes, boundary)
    graph = coo_matrix((np.ones(len(ends)), (ends[:, 0], ends[:, 1])), shape=(len(nodes),) * 2)
    k, label = connected_components(graph, directed=False)
    extent = [np.ptp(points[nodes[label == c]], axis=0).max() for c in range(k)]
    hole = nodes[label == int(np.argmin(extent))]
    on = np.isin(quads, hole)
    side = on & np.roll(on, -1, axis=1) & (n == 1)[inv.ravel()].reshape(-1, 4)  # side k: k -> k + 1
    qi, k = np.nonzero(side)
    p = points[quads[qi]]
    at = lambda s: p[np.arange(len(qi)), (k + s) % 4]  # noqa: E731
    depth = (np.linalg.norm(at(2) - at(1), axis=1) + np.linalg.norm(at(3) - at(0), axis=1)) / 2
    return depth / np.linalg.norm(at(1) - at(0), axis=1)


def _mesh(shape, size: float, on: bool) -> cadquad.QuadMesh:
    keep = ogrid.detect
    if not on:
        ogrid.detect = lambda *a, **k: None  # type: ignore[assignment]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return cadquad.mesh(shape, size=size)
    finally:
        ogrid.detect = keep  # type: ignore[assignment]


def compare(name: str, shape, size: float, totals: dict) -> None:
    try:
        new, old = _mesh(shape, size, True), _mesh(shape, size, False)
    except cadquad.CadquadError as exc:
        print(f"{name:<28} {size:>7.3g}  error {exc}")
        return
    new.validate()
    faces = [f for f, s in zip(new.cad.faces, new.cad.face_schemes, strict=True) if s == "ogrid"]
    refused = [u for u in new.cad.unmapped if "O-grid" in u]
    lost = len(old.cad.faces) - len(new.cad.faces)
    totals["faces"] += len(faces)
    totals["lost"] += lost
    totals["refused"] += len(refused)
    if not faces:
        if refused or lost:
            print(f"{name:<28} {size:>7.3g}  0 O-grid; lost {lost}; refused: {'; '.join(refused)}")
        return
    row = []
    for m in (new, old):
        cells = np.concatenate([m.cell_sets[f] for f in faces])
        sj = quality(m)["scaled_jacobian"][cells]
        ring = np.concatenate([first_ring(m.points, m.quads[m.cell_sets[f]]) for f in faces])
        row.append((float(sj.min()), float(sj.mean()), _irregular(m, cells), len(cells), ring))
        totals.setdefault("sj", []).append(float(sj.min()))
    (a, b, c, d, r), (e, f, g, h, t) = row
    print(
        f"{name:<28} {size:>7.3g} {len(faces):>3}   {a:.3f} / {e:.3f}   {b:.3f} / {f:.3f}   "
        f"{c:>4} / {g:<5} {d:>6} / {h:<6} {r.mean():.2f} [{r.min():.2f}, {r.max():.2f}] / "
        f"{t.mean():.2f} [{t.min():.2f}, {t.max():.2f}] {lost:>3}  {'; '.join(refused)}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--no-corpus", action="store_true")
    p.add_argument("--divisions", type=float, action="append")
    args = p.parse_args(argv)
    print(
        f"{'part':<28} {'size':>7} {'og':>3}   worst SJ o/p   mean SJ o/p   irregular o/p  quads o/p"
        "         first ring o/p                      lost"
    )
    totals = {"faces": 0, "lost": 0, "refused": 0}
    for size in (1.0, 0.5, 0.25, 0.1):
        compare("plate 10x10 hole r=2", plate(), size, totals)
    for size in (0.5, 0.25, 0.1):
        compare("plate 10x10 slot 5x2", plate(slot=(5.0, 2.0)), size, totals)
        compare("plate 20x8 slot 10x3", plate(20.0, 8.0, slot=(10.0, 3.0)), size, totals)
    if not args.no_corpus:
        from cad_corpus import corpus_files, describe, nice

        for d in args.divisions or (25.0, 80.0):
            for path in corpus_files(None):  # a loop over the corpus parts
                info = describe(path)
                compare(f"{path.stem}@{d:g}", str(path), nice(info.diagonal / d), totals)
    print(
        f"O-grid faces: {totals['faces']}, refused with a reason: {totals['refused']}, faces lost: {totals['lost']}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
