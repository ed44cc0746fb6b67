"""The corpus's assemblies meshed solid by solid and with ``conform=True``, side by side.

For each part of ``tests/data/corpus`` with several solids, at ``size = diagonal / D``
(``--divisions``, default 25, rounded to 3 digits as ``benchmarks/cad_corpus.py`` does):
``cadquad.mesh(path, size=h)`` and ``cadquad.mesh(path, size=h, conform=True)``, each the
best of ``--repeats`` after a warm-up (the machine is shared and noisy). Printed per part:
the solids, the faces meshed (and the fused shape's faces: the pieces the imprint made),
the nodes and quads both ways, whether each mesh is valid, whether any nodes coincide,
and the times with their ratio. One Markdown row per part with ``--markdown``.

Run: ``python benchmarks/conform_assemblies.py [--divisions 25] [--repeats 3] [--markdown]``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import cadquad
from cadquad.cad import load_shape, topology
from cadquad.cad.imprint import imprint
from cadquad.kernels.validity import coincident_pair

CORPUS = Path(__file__).resolve().parent.parent / "tests" / "data" / "corpus"
PARTS = [
    "stacked_boxes",
    "bolt_plate_stack",
    "pcb_components",
    "tile_grid",
    "keyed_hub",
    "qfn16",
    "soic16_assembly",
]


def best(call, repeats: int) -> tuple[float, cadquad.QuadMesh]:
    call()  # warm-up
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = call()
        times.append(time.perf_counter() - t0)
    return min(times), out


def valid(m: cadquad.QuadMesh) -> str:
    try:
        m.validate()
    except cadquad.errors.InvalidMeshError as exc:
        return f"INVALID ({str(exc).splitlines()[1].strip()})"
    return "valid"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--divisions", type=float, default=25.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the non-planar faces skipped, alike both ways
    total = [0.0, 0.0]
    for part in PARTS:  # a loop over files
        path = CORPUS / f"{part}.step"
        shape = load_shape(path)
        topo = topology(shape)
        size = float(f"{topo.diagonal / args.divisions:.3g}")
        fused = len(topology(imprint(shape).shape).faces)
        t_apart, apart = best(lambda p=path, s=size: cadquad.mesh(p, size=s), args.repeats)
        t_conf, conf = best(lambda p=path, s=size: cadquad.mesh(p, size=s, conform=True), args.repeats)
        total[0] += t_apart
        total[1] += t_conf
        dup = [coincident_pair(m.points, 1e-9 * np.ptp(m.points)) is not None for m in (apart, conf)]
        if args.markdown:
            print(
                f"| {part} | {len(topo.solids)} | {len(conf.cad.faces)} ({len(topo.faces)} -> {fused}) | "
                f"{len(apart.points):,} / {len(conf.points):,} | {'yes' if dup[0] else 'no'} / "
                f"{'yes' if dup[1] else 'no'} | {t_apart:.2f} / {t_conf:.2f} s ({t_conf / t_apart:.2f}) |"
            )
        else:
            print(
                f"{part:18s} solids {len(topo.solids):2d}  faces {len(conf.cad.faces)} meshed "
                f"({len(topo.faces)} -> {fused} fused)  nodes {len(apart.points)} / {len(conf.points)}  "
                f"quads {len(apart.quads)} / {len(conf.quads)}  {valid(apart)} / {valid(conf)}  "
                f"coincident {dup[0]} / {dup[1]}  time {t_apart:.3f} / {t_conf:.3f} s "
                f"({t_conf / t_apart:.2f} x)"
            )
    print(f"total: solid by solid {total[0]:.2f} s, conformed {total[1]:.2f} s ({total[1] / total[0]:.2f} x)")


if __name__ == "__main__":
    main()
