"""The rows' closeness check: asking only about the new row's segments, against asking about all.

Before a row is kept, :func:`cadquad.schemes.pieces.closeness.too_close` finds where the
new ring comes too close to another ring or a far part of its own. It used to find every
close pair of segments of all rings, also when no row was proposed (then nothing can be
cut): on a fine ring in little room that is the square of its segments. The sweep's
203-gon (``benchmarks/fuzz.py --seed 6 --case 6451401 --kinds polygon``: ``scheme="pieces"``,
``divisions=2``, ``layers=2``) is meshed here with the check as it is and with the old
one (the anchor: every pair asked about, then filtered, as before), in one run, best of
``--repeats``; both must end alike (here the same clear DomainError).

Run: ``python benchmarks/rows_closeness.py [--repeats 2]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import cadquad
from cadquad.schemes.pieces import closeness

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fuzz  # noqa: E402

NEW_HITS, NEW_TOO_CLOSE = closeness.close_hits, closeness.too_close


def _old_hits(rings, sizes, gap, among=None):
    """Every close pair asked about, then those with a flagged segment kept (the old cost)."""
    a, b, which = NEW_HITS(rings, sizes, gap)
    if among is not None:
        keep = among[a] | among[b]
        a, b = a[keep], b[keep]
    return a, b, which


def _old_too_close(trial, fresh, sizes, gap, proposed):
    if not proposed:  # the old check ran with no row proposed too
        _old_hits(trial, sizes, gap)
    return NEW_TOO_CLOSE(trial, fresh, sizes, gap, proposed)


def run(ring, old: bool) -> tuple[float, str]:
    closeness.close_hits = _old_hits if old else NEW_HITS
    closeness.too_close = _old_too_close if old else NEW_TOO_CLOSE
    from cadquad.schemes.pieces import layers

    layers.too_close = closeness.too_close
    t = time.perf_counter()
    try:
        m = cadquad.mesh(ring, scheme="pieces", divisions=2, layers=2, smooth=True)
        end = f"{len(m.quads)} quads"
    except cadquad.errors.CadquadError as e:
        end = f"{type(e).__name__}: {str(e)[:90]}"
    return time.perf_counter() - t, end


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args(argv)
    rng = np.random.default_rng(6451401)
    domain, _, note = fuzz.random_polygon(rng)
    print(f"polygon case 6451401: {note}; scheme='pieces', divisions=2, layers=2")
    best = {}
    for name, old in (("new", False), ("old", True)):
        times, ends = zip(*(run(domain, old) for _ in range(a.repeats)), strict=True)
        best[name] = min(times)
        print(f"  {name}: best of {a.repeats} {best[name]:7.2f} s  ({ends[0]})")
        if len(set(ends)) != 1:
            print("  the repeats ended differently", file=sys.stderr)
            return 1
    print(f"  old / new: {best['old'] / best['new']:.1f} x")
    run(domain, False)  # put the check back as it is
    return 0


if __name__ == "__main__":
    sys.exit(main())
