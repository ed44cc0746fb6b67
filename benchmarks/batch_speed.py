"""Batch meshing on Dask (issue 16): ``cadquad.batch`` against the loop a user writes.

Three measurements, in one run (print the machine's load average with them: on a shared
machine the ratios move with it):

1. **Speed-up**: ``--parts`` (40) parametric plates with two holes, each about
   ``--quads`` (5,000) quads, meshed and written to ``.inp``: the serial loop
   (``cadquad.mesh`` + ``QuadMesh.write``, in this process, imports warm) against
   ``cadquad.batch(..., workers=2)``, cold (its Dask import and local cluster counted)
   and on a cluster already running. Goal: at least 1.7 x with 2 workers on 2 cores.
2. **Overhead per input** beyond the meshing itself: ``--tiny`` (200) one-quad-ish
   squares on a running 2-worker cluster; overhead = (wall x workers - the rows' own
   seconds) / inputs, i.e. worker time not spent meshing and writing (the fork, the
   pipe, Dask's task, the manifest row). Goal: under 50 ms.
3. **1,000 tiny inputs**: where the client's time goes for a large batch (expanding
   and hashing the inputs, the scheduler's round trips, the manifest's appends and final
   rewrite), and a resume of it (everything cached), to scale up to 10,000 parts on paper
   (``docs/batch.md``). The manifest's part is also timed alone, 10,000 rows.

Run: ``python benchmarks/batch_speed.py [--parts 40] [--quads 5000] [--tiny 200] [--many 1000]``.
"""

from __future__ import annotations

import argparse
import functools
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import shapely

import cadquad


def plate(r: float) -> shapely.Polygon:
    """The parametric part: a 100 x 60 plate with two round holes of radius ``r`` and ``0.8 r``."""
    holes = shapely.union_all(
        [shapely.Point(25, 30).buffer(r, 32), shapely.Point(75, 30).buffer(0.8 * r, 32)]
    )
    return shapely.box(0.0, 0.0, 100.0, 60.0).difference(holes)


def square(i: int) -> shapely.Polygon:
    """A tiny input: a unit square shifted by ``i`` (so every input differs)."""
    return shapely.box(float(i), 0.0, float(i) + 1.0, 1.0)


def size_for(quads: int) -> float:
    """The element size that gives about ``quads`` quads on the middle plate (bisection
    on the real count, which the holes make irregular)."""
    lo, hi = 0.2, 10.0
    for _ in range(12):
        mid = (lo * hi) ** 0.5
        if len(cadquad.mesh(plate(10.0), size=mid).quads) > quads:
            lo = mid
        else:
            hi = mid
    return hi


def cpu() -> float:
    """CPU seconds of this process and of its children reaped so far (the helpers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def serial(parts: list, size: float, out: Path) -> tuple[float, float]:
    t, c = time.perf_counter(), cpu()
    for i, part in enumerate(parts):
        cadquad.mesh(part(), size=size).write(out / f"part-{i}.inp")
    return time.perf_counter() - t, cpu() - c


def timed_batch(inputs, out: Path, **kwargs) -> tuple[float, Any, float]:
    """Wall time, rows and CPU time (the helpers reaped at the end, so that it counts
    theirs: on a cluster the caller keeps they would live on)."""
    from cadquad._batch._worker import stop_helpers

    t, c = time.perf_counter(), cpu()
    rows = cadquad.batch(inputs, out, quiet=True, resume=False, **kwargs)
    wall = time.perf_counter() - t
    stop_helpers()
    return wall, rows, cpu() - c


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=40)
    ap.add_argument("--quads", type=int, default=5000)
    ap.add_argument("--tiny", type=int, default=200)
    ap.add_argument("--many", type=int, default=1000)
    args = ap.parse_args(argv)
    print(f"load average at start: {load()} ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # 1. Speed-up on parametric plates.
        size = size_for(args.quads)
        radii = [6.0 + 8.0 * i / max(args.parts - 1, 1) for i in range(args.parts)]
        parts = [functools.partial(plate, r) for r in radii]
        quads = [len(cadquad.mesh(plate(r), size=size).quads) for r in (radii[0], radii[-1])]
        print(f"\n1. {args.parts} plates, size {size:.3f}: {quads[0]:,} to {quads[1]:,} quads each")
        (tmp / "serial").mkdir()
        t_serial, c_serial = serial(parts, size, tmp / "serial")
        t_cold, rows, c_cold = timed_batch(parts, tmp / "cold", size=size, workers=2)
        assert rows.counts["ok"] == args.parts, rows.failed
        mesh_seconds = sum(r["seconds"] for r in rows)
        from distributed import Client, LocalCluster  # after the cold run, which paid for it

        with (
            LocalCluster(n_workers=2, threads_per_worker=1, processes=False) as cluster,
            Client(cluster) as client,
        ):
            cadquad.batch(
                parts[:2], tmp / "warmup", size=size, scheduler=client, quiet=True
            )  # worker warm-up
            t_warm, _, c_warm = timed_batch(parts, tmp / "warm", size=size, scheduler=client)

            # 2. Overhead per input.
            tiny = [functools.partial(square, i) for i in range(args.tiny)]
            cadquad.batch(tiny[:4], tmp / "tiny-warmup", size=0.5, scheduler=client, quiet=True)
            t_tiny, tiny_rows, c_tiny = timed_batch(tiny, tmp / "tiny", size=0.5, scheduler=client)
            own = sum(r["seconds"] for r in tiny_rows)
            overhead = (t_tiny * 2 - own) / args.tiny

            # 3. Many tiny inputs: the client's and the scheduler's share.
            many = [functools.partial(square, i) for i in range(args.many)]
            from cadquad._batch._inputs import expand

            t = time.perf_counter()
            expand(many)
            t_expand = time.perf_counter() - t
            t_many, many_rows, _ = timed_batch(many, tmp / "many", size=0.5, scheduler=client)
            t = time.perf_counter()
            cached = cadquad.batch(many, tmp / "many", size=0.5, scheduler=client, quiet=True)
            t_resume = time.perf_counter() - t
            assert cached.counts["cached"] == args.many
            t = time.perf_counter()
            client.gather(client.map(lambda x: x, range(args.many), pure=False))
            t_tasks = time.perf_counter() - t
        many_own = sum(r["seconds"] for r in many_rows)

        from cadquad._batch._manifest import Journal

        journal_dir = tmp / "journal"
        journal_dir.mkdir()
        journal = Journal(journal_dir)
        row = dict(many_rows[0])
        t = time.perf_counter()
        for i in range(10_000):
            journal.append(dict(row, name=f"part-{i}"))
        t_append = time.perf_counter() - t
        all_rows = [dict(row, name=f"part-{i}") for i in range(10_000)]
        t = time.perf_counter()
        journal.rewrite(all_rows)
        t_rewrite = time.perf_counter() - t
        t = time.perf_counter()
        Journal(journal_dir)
        t_read = time.perf_counter() - t

    print(
        f"   serial loop (mesh + write):            {t_serial:7.2f} s  ({t_serial / args.parts * 1e3:.0f} ms a part)"
    )
    print(f"   cadquad.batch, 2 workers, cold start:  {t_cold:7.2f} s  -> {t_serial / t_cold:.2f} x")
    print(f"   cadquad.batch, 2 workers, running:     {t_warm:7.2f} s  -> {t_serial / t_warm:.2f} x")
    print(f"   (the rows' own seconds, summed: {mesh_seconds:.2f} s over 2 workers)")
    print(
        f"   CPU seconds: serial {c_serial:.2f}, batch cold {c_cold:.2f}, running {c_warm:.2f}; "
        f"CPU-bound estimate for 2 idle cores: {c_serial / (c_warm / 2):.2f} x"
    )
    print(f"\n2. {args.tiny} tiny inputs on a running 2-worker cluster: {t_tiny:.2f} s, own {own:.2f} s")
    print(f"   overhead per input beyond meshing: {overhead * 1e3:.1f} ms (goal < 50 ms)")
    print(f"   CPU per input, all in (client, scheduler, helpers): {c_tiny / args.tiny * 1e3:.1f} ms")
    med = statistics.median(r["seconds"] for r in tiny_rows)
    print(f"   (median own seconds of a tiny input: {med * 1e3:.1f} ms)")
    print(
        f"\n3. {args.many} tiny inputs, 2 workers: {t_many:.2f} s ({t_many / args.many * 1e3:.1f} ms an input)"
    )
    print(
        f"   expand + hash the inputs in the client:  {t_expand:.3f} s ({t_expand / args.many * 1e6:.0f} us an input)"
    )
    print(
        f"   {args.many} empty Dask tasks, same cluster:   {t_tasks:.3f} s ({t_tasks / args.many * 1e6:.0f} us a task)"
    )
    print(f"   the rows' own seconds, summed:          {many_own:.2f} s")
    print(
        f"   resume, all {args.many} cached:             {t_resume:.3f} s ({t_resume / args.many * 1e6:.0f} us an input)"
    )
    print(
        f"   manifest, 10,000 rows: append {t_append:.3f} s ({t_append / 1e4 * 1e6:.0f} us a row), "
        f"rewrite {t_rewrite:.3f} s, read {t_read:.3f} s"
    )
    print(f"\nload average at end: {load()}")


if __name__ == "__main__":
    main()
