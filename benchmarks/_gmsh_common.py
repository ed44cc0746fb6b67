"""What the Gmsh benchmarks share: starting a quiet single-threaded session, calibrating
Gmsh's element size to a target quad count, and timing a call (best of a few runs)."""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

R = TypeVar("R")


def calibrate_size(
    run: Callable[[float], R],
    count: Callable[[R], int],
    size_of: Callable[[R], float],
    h: float,
    target: int,
    *,
    runs: int = 6,
    stop: float = 0.05,
    tolerance: float = 0.10,
    on_run: Callable[[R], Any] | None = None,
) -> tuple[R, list[R]]:
    """Run at ``h``, then ``h *= (count / target) ** 0.5`` up to ``runs`` times, stopping
    within ``stop``; a step that leaves the count unchanged (a plateau) doubles the next
    step's exponent. If still beyond ``tolerance`` (the count jumps when a side's number
    of segments changes), up to as many bisections in ``log h`` of the bracket found.
    Returns the closest run and all runs."""
    done: list[R] = []

    def off(r: R) -> float:
        return abs(count(r) / target - 1.0)

    def go(size: float) -> R:
        r = run(size)
        done.append(r)
        if on_run is not None:
            on_run(r)
        return r

    power = 0.5
    for _ in range(runs):
        before = count(done[-1]) if done else None
        r = go(h)
        c = count(r)
        power = 2.0 * power if before is not None and c == before else 0.5
        if c and off(r) <= stop:
            break
        h = h * min(2.0, max(0.5, (c / target) ** power)) if c else h / 2.0
    for _ in range(runs):
        if min(off(r) for r in done) <= tolerance:
            break
        fine = [size_of(r) for r in done if count(r) > target]  # too many quads: h too small
        coarse = [size_of(r) for r in done if count(r) < target]
        if not fine or not coarse:
            break
        lo, hi = max(fine), min(coarse)
        if not lo < hi:
            break  # counts not monotonic in h: no bracket to bisect
        go(math.sqrt(lo * hi))
    return min(done, key=off), done


def start_gmsh() -> tuple[Any, str]:
    """Initialize Gmsh quietly, single-threaded, without config files; return the module
    and its version."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    return gmsh, gmsh.option.getString("General.Version")


def blossom_quads(gmsh: Any) -> tuple[np.ndarray, np.ndarray]:
    """Mesh the current model with Frontal-Delaunay for quads (``Mesh.Algorithm = 8``),
    recombined by Blossom full-quad (``RecombineAll``, ``RecombinationAlgorithm = 3``), the
    sizes set beforehand; return :func:`model_quads`."""
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 3)
    gmsh.model.mesh.generate(2)
    return model_quads(gmsh)


def model_quads(gmsh: Any) -> tuple[np.ndarray, np.ndarray]:
    """The current Gmsh model's 2-D mesh as ``(points (N, 2), quads (M, 4))``: only the
    nodes the quads use, every quad counter-clockwise; a ``RuntimeError`` if the mesh holds
    anything but quads (Blossom full-quad should leave none)."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    types, _, nodes = gmsh.model.mesh.getElements(2)
    if any(t != 3 for t in types):
        raise RuntimeError(f"Gmsh left non-quad elements (types {sorted(set(types))})")
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    q = np.concatenate([index[np.asarray(n, dtype=np.int64)].reshape(-1, 4) for n in nodes])
    points = xyz.reshape(-1, 3)[:, :2]
    used = np.unique(q)
    new = np.full(len(points), -1, dtype=np.int64)
    new[used] = np.arange(len(used))
    points, q = points[used].copy(), new[q]
    xy = points[q]
    area = (
        xy[:, :, 0] * np.roll(xy[:, :, 1], -1, axis=1) - np.roll(xy[:, :, 0], -1, axis=1) * xy[:, :, 1]
    ).sum(1)
    q[area < 0] = q[area < 0][:, ::-1]
    return points, q


def nice(x: float) -> float:
    """``x`` rounded to 3 significant digits."""
    return float(f"{x:.3g}")


def best_of(fn: Callable[[], Any], repeats: int) -> tuple[Any, float]:
    """``(last result, best time)`` of ``repeats`` calls, garbage collected before each."""
    out, best = None, math.inf
    for _ in range(repeats):
        out = None
        gc.collect()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best
