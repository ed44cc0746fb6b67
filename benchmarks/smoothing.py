"""Which smoothing measures best, and how long it takes on a million quads.

For every bundled model and the quality table's harder domains, meshed raw
(``smooth=False``) with the default scheme and with the paper's split, each
smoothing method (``cadquad.kernels.smoothing.SMOOTHING_METHODS``) is run and the worst and
mean scaled Jacobian after it, and its time, are printed; then the default
smoothing is timed on about a million quads of the six-sided polygon.

Run: ``python benchmarks/smoothing.py [--big 1000000]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cadquad
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.smoothing import SMOOTHING_METHODS


def domains() -> dict[str, object]:
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("qt", Path(__file__).with_name("quality_table.py"))
    qt = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    import sys

    sys.modules["qt"] = qt  # dataclasses look their module up
    spec.loader.exec_module(qt)
    out: dict[str, object] = {n: n for n in cadquad.models.names() if n not in cadquad.models.ALIASES}
    out.update(qt.HARD_DOMAINS)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", type=int, default=1_000_000, help="quads for the timing run")
    args = ap.parse_args(argv)
    for scheme in ("mapped", "quads"):
        print(f"\n## scheme={scheme!r}, about 3000 quads, raw -> smoothed (min / mean scaled Jacobian, ms)\n")
        print("| domain | raw | " + " | ".join(SMOOTHING_METHODS) + " |")
        print("|---|---|" + "---|" * len(SMOOTHING_METHODS))
        gains = {meth: [] for meth in SMOOTHING_METHODS}
        for name, d in domains().items():
            area = cadquad.mesh(d, divisions=2, scheme="quads", smooth=False).area
            m = cadquad.mesh(d, size=float(np.sqrt(area / 3000)), scheme=scheme, smooth=False)
            sj = scaled_jacobian(m.points[m.quads])
            cells = [f"{sj.min():.3f} / {sj.mean():.3f}"]
            for meth in SMOOTHING_METHODS:
                t = time.perf_counter()
                s = m.smoothed(meth)
                dt = time.perf_counter() - t
                sj2 = scaled_jacobian(s.points[s.quads])
                gains[meth].append(sj2.mean() - sj.mean())
                cells.append(f"{sj2.min():.3f} / {sj2.mean():.3f} ({dt * 1e3:.0f})")
            print(f"| {name} | " + " | ".join(cells) + " |")
        print(
            "\nmean gain in mean scaled Jacobian: "
            + ", ".join(f"{k} {np.mean(v):+.4f}" for k, v in gains.items())
        )
    for scheme in ("mapped", "quads"):
        if scheme == "mapped":  # calibrate the size on a small run: counts scale as 1 / h^2
            h0 = float(np.sqrt(0.535 / 20000))
            c0 = len(cadquad.mesh("six_sided", size=h0, smooth=False).quads)
            kw = {"size": h0 * float(np.sqrt(c0 / args.big))}
        else:
            kw = {"divisions": 2 * round(np.sqrt(args.big / 4.5) / 2)}
        t = time.perf_counter()
        m = cadquad.mesh("six_sided", scheme=scheme, smooth=False, **kw)
        gen = time.perf_counter() - t
        t = time.perf_counter()
        s = m.smoothed()
        dt = time.perf_counter() - t
        print(
            f"\n{scheme}: {len(m.quads):,} quads generated in {gen:.2f} s, smoothed in {dt:.2f} s "
            f"({dt / gen:.1f} x): {s.smoothing}"
        )


if __name__ == "__main__":
    main()
