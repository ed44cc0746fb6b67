"""How far the sized mapped layouts are from the ``too-fine`` cap (issue 13's diagnosis).

For each polygon of ``benchmarks/mapped_vs_blossom.py``'s random set (the same seed and
sizes), every mapped layout's counts at ``h`` are assigned (no grid is built), tied and
with transition patches allowed; the fewest quads of any layout over ``area / h^2`` is
the best candidate's count ratio. The polygons whose tied ratio is over the cap (2) are
the ``too-fine`` failures; the histogram says how many a given count reduction lifts.
``transition.GRADED`` on and off compares graded template rows with one template row.

Run from the repository root::

    python benchmarks/mapped_count_diagnosis.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mapped_vs_blossom import domains, polygon_area, run_cadquad  # noqa: E402

from cadquad.domains.polygon import DEFAULT_INTERIOR_POINT, as_domain, resolve_interior_point  # noqa: E402
from cadquad.schemes.mapped import layouts as L  # noqa: E402
from cadquad.schemes.mapped import transition  # noqa: E402

BINS = (2.0, 2.2, 2.5, 3.0, np.inf)


def best_ratios(v: np.ndarray, h: float) -> tuple[float, float]:
    """The fewest quads of any layout over ``area / h^2``: tied, and with transitions."""
    dom = as_domain(v)
    origin = 0.5 * (dom.vertices.min(axis=0) + dom.vertices.max(axis=0))
    local = dom.vertices - origin
    points = [resolve_interior_point(dom, p) - origin for p in (DEFAULT_INTERIOR_POINT, "inscribed")]
    per = polygon_area(v) / h**2
    tied, relaxed = np.inf, np.inf
    for lay in L.layouts(local, points, h, sized=True, relax_over=0.0):  # a loop over layouts
        if lay is None:
            continue
        q = L._quads(lay)
        relaxed = min(relaxed, q)
        tied = min(tied, L._quads(lay.untransitioned()))
    return tied / per, relaxed / per


def histogram(r: np.ndarray) -> str:
    cells = [f"<= 2: {int(np.sum(r <= 2.0))}"]
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        cells.append(f"{lo:g}-{hi:g}: {int(np.sum((r > lo) & (r <= hi)))}")
    return ", ".join(cells)


def main() -> int:
    ds = [d for d in domains(300, 13) if "@" not in d.name]
    rows = []
    for graded in (False, True):
        transition.GRADED = graded
        rows.append(np.array([best_ratios(d.vertices, d.h) for d in ds]))
    transition.GRADED = False  # which fail today (one template row)
    fail = np.array([not (r.scheme == "mapped" and not r.rules) for r in map(run_cadquad, ds)])
    transition.GRADED = True
    tied = rows[0][:, 0]
    print(
        f"{len(ds)} random polygons, {int(fail.sum())} not mapped with one template row, of them "
        f"{int(np.sum(fail & (tied > 2.0)))} with every tied layout over 2 x area / h^2 at the given h"
    )
    print("on the failing ones, the best layout's count / (area / h^2) at the given h:")
    print(f"  tied:                {histogram(tied[fail])}")
    print(f"  one template row:    {histogram(rows[0][fail, 1])}")
    print(f"  graded template rows:{histogram(rows[1][fail, 1])}")
    for name, r in (("tied", tied), ("one row", rows[0][:, 1]), ("graded", rows[1][:, 1])):
        print(
            f"  all {len(ds)}, {name:8s}: median {np.median(r):.2f}, p90 {np.quantile(r, 0.9):.2f}, "
            f"<= 2: {int(np.sum(r <= 2.0))}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
