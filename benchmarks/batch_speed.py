"""Batch meshing on Dask (issue 16): ``cadquad.batch`` against the loop a user writes.

Three measurements, in one run (print the machine's load average with them: on a shared
machine the ratios move with it):

1. **Speed-up**: ``--parts`` (40) parametric plates with two holes, each about
   ``--quads`` (5,000) quads, meshed and written to ``.inp``: the serial loop
   (``cadquad.mesh`` + ``QuadMesh.write``, imports warm) against
   ``cadquad.batch(..., workers=2)`` on its local cluster already running, and against
   the **ceiling** of this machine: the same parts split over two plain forked processes,
   no Dask. The loop and the plain processes run in a fresh interpreter (no Dask loaded,
   no cluster's event loop beside them). ``--repeat`` (3) rounds, each round all three
   one after another under one load; the best of each is kept. The cold start (Dask's
   import and the cluster's start counted) is timed once. Printed with it: the parts' own
   seconds in the helpers against those in the plain processes, and where the batch's
   CPU goes (helpers, and the client with the local scheduler and workers). Goal: at
   least 1.7 x with 2 workers on 2 cores.
2. **Overhead per input** beyond the meshing itself: ``--tiny`` (200) one-quad-ish
   squares on a running 2-worker cluster; overhead = (wall x workers - the rows' own
   seconds) / inputs, i.e. worker time not spent meshing and writing (the fork, the
   pipe, Dask's task, the manifest row). Goal: under 50 ms.
3. **1,000 tiny inputs**: where the client's time goes for a large batch (expanding
   and hashing the inputs, the scheduler's round trips, the manifest's appends and final
   rewrite), and a resume of it (everything cached), to scale up to 10,000 parts on paper
   (``docs/batch.md``). The manifest's part is also timed alone, 10,000 rows.

Run: ``python benchmarks/batch_speed.py [--parts 40] [--quads 5000] [--tiny 200] [--many 1000] [--repeat 3]``
(under 3 minutes on an idle 2-core machine).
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
    return own_cpu() + kids_cpu()


def own_cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    return me.ru_utime + me.ru_stime


def kids_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def mesh_all(parts: list, size: float, out: Path) -> float:
    """Mesh and write ``parts`` (pairs of index and callable) one after another, as a
    user's loop does; return the seconds spent."""
    t = time.perf_counter()
    for i, part in parts:
        cadquad.mesh(part(), size=size).write(out / f"part-{i}.inp")
    return time.perf_counter() - t


def plain(parts: list, size: float, out: Path) -> dict[str, list[float]]:
    """In a process that has imported nothing but cadquad: the serial loop, then the same
    parts split over two forked processes (every other part each, as two workers take
    them), no Dask: the ceiling of this machine for two workers. Wall and CPU seconds of
    each, and the parts' own seconds summed in the two processes."""
    indexed = list(enumerate(parts))
    mesh_all(indexed[:2], size, out)  # imports and first-call costs, as the batch's warm-up
    c = own_cpu()
    t_serial = mesh_all(indexed, size, out)
    c_serial = own_cpu() - c
    t, c = time.perf_counter(), kids_cpu()
    pipes = []
    for k in range(2):
        r, w = os.pipe()
        if os.fork() == 0:
            os.close(r)
            os.write(w, repr(mesh_all(indexed[k::2], size, out)).encode())
            os._exit(0)
        os.close(w)
        pipes.append(r)
    own = 0.0
    for r in pipes:
        with os.fdopen(r) as f:
            own += float(f.read())
    os.wait()
    os.wait()
    return {"serial": [t_serial, c_serial], "ceiling": [time.perf_counter() - t, kids_cpu() - c, own]}


def plain_in_fresh_process(size: float, parts: int, out: Path) -> dict[str, list[float]]:
    """:func:`plain` in a new interpreter: this one has Dask loaded and a cluster running,
    whose event loop and heap the user's loop does not have."""
    import json
    import subprocess
    import sys

    out.mkdir(exist_ok=True)
    cmd = [sys.executable, __file__, "--parts", str(parts), "--plain", repr(size), str(out)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def serve(parts: list, size: float, out: Path) -> None:
    """The plain side of :func:`paired`: mesh the part whose index comes on stdin, print
    its seconds; until stdin ends."""
    import sys

    indexed = list(enumerate(parts))
    mesh_all(indexed[:2], size, out)
    for line in sys.stdin:
        i = int(line)
        if i < 0:  # the end (no end of file: the helpers forked meanwhile hold the pipe)
            return
        print(mesh_all([indexed[i]], size, out), flush=True)


def paired(parts: list, size: float, out: Path, client: Any) -> list[float]:
    """Each part meshed alone, twice in a row: in a plain process (a fresh interpreter
    with cadquad only) and in a batch helper on ``client`` (a batch of that one part):
    the ratios of its own seconds, helper over plain. One part runs at a time and the
    two of a pair run back to back, so that both see the same load."""
    import subprocess
    import sys

    out.mkdir(exist_ok=True)
    cmd = [sys.executable, __file__, "--parts", str(len(parts)), "--serve", repr(size), str(out)]
    ratios = []
    with subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) as server:
        for i, part in enumerate(parts):
            server.stdin.write(f"{i}\n")
            server.stdin.flush()
            alone = float(server.stdout.readline())
            rows = cadquad.batch(
                [part], out / f"helper-{i}", size=size, scheduler=client, quiet=True, resume=False
            )
            ratios.append(rows[0]["seconds"] / alone)
        server.stdin.write("-1\n")
        server.stdin.close()
    return ratios


def timed_batch(inputs, out: Path, **kwargs) -> tuple[float, Any, float, float]:
    """Wall time, rows, the client's CPU time (this process: with a local cluster, its
    scheduler and workers too) and the helpers' (reaped at the end, so that it counts
    theirs: on a cluster the caller keeps they would live on)."""
    from cadquad._batch._worker import stop_helpers

    stop_helpers()  # helpers of an earlier batch: their CPU is not this batch's
    t, c, k = time.perf_counter(), own_cpu(), kids_cpu()
    rows = cadquad.batch(inputs, out, quiet=True, resume=False, **kwargs)
    wall = time.perf_counter() - t
    c = own_cpu() - c
    stop_helpers()
    return wall, rows, c, kids_cpu() - k


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=40)
    ap.add_argument("--quads", type=int, default=5000)
    ap.add_argument("--tiny", type=int, default=200)
    ap.add_argument("--many", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="rounds of measurement 1 (best of them is kept)")
    ap.add_argument("--plain", nargs=2, metavar=("SIZE", "OUT"), help=argparse.SUPPRESS)
    ap.add_argument("--serve", nargs=2, metavar=("SIZE", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    radii = [6.0 + 8.0 * i / max(args.parts - 1, 1) for i in range(args.parts)]
    parts = [functools.partial(plate, r) for r in radii]
    if args.plain:  # the child of plain_in_fresh_process
        import json

        print(json.dumps(plain(parts, float(args.plain[0]), Path(args.plain[1]))))
        return
    if args.serve:  # the child of paired
        serve(parts, float(args.serve[0]), Path(args.serve[1]))
        return
    print(f"load average at start: {load()} ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # 1. Speed-up on parametric plates, in rounds (each: the loop and the two plain
        # processes in a fresh interpreter, then the batch), so that each round's figures
        # share one load; the best of each is kept.
        size = size_for(args.quads)
        quads = [len(cadquad.mesh(plate(r), size=size).quads) for r in (radii[0], radii[-1])]
        print(f"\n1. {args.parts} plates, size {size:.3f}: {quads[0]:,} to {quads[1]:,} quads each")
        print(
            "   round  serial loop   2 plain processes    batch, 2 workers    own s helpers/plain"
            "  CPU s: loop plain batch   load average"
        )
        best: dict[str, tuple] = {}
        ratios: dict[str, list[float]] = {"ceiling": [], "batch": [], "own": []}
        for r in range(args.repeat):
            p = plain_in_fresh_process(size, args.parts, tmp / "plain")
            if r == 0:  # cold: Dask's import and the local cluster's start counted
                t_cold, rows, _, _ = timed_batch(parts, tmp / "cold", size=size, workers=2)
                assert rows.counts["ok"] == args.parts, rows.failed
                # The local cluster cadquad.batch makes, kept running across batches.
                from cadquad._batch._cluster import connect

                cluster = connect(None, 2, dashboard=False)
                client, _ = cluster.__enter__()
                cadquad.batch(parts[:2], tmp / "warmup", size=size, scheduler=client, quiet=True)
            t_warm, rows, c_client, c_helpers = timed_batch(parts, tmp / "warm", size=size, scheduler=client)
            own = sum(row["seconds"] for row in rows)
            (t_serial, c_serial), (t_ceiling, c_ceiling, own_ceiling) = p["serial"], p["ceiling"]
            ratios["ceiling"].append(t_serial / t_ceiling)
            ratios["batch"].append(t_serial / t_warm)
            ratios["own"].append(own / own_ceiling)
            print(
                f"   {r + 1:5d}  {t_serial:8.2f} s  {t_ceiling:8.2f} s: {t_serial / t_ceiling:4.2f} x  "
                f"{t_warm:6.2f} s: {t_serial / t_warm:4.2f} x  {own / own_ceiling:11.2f} x"
                f"       {c_serial:5.2f} {c_ceiling:5.2f} {c_client + c_helpers:5.2f}   {load()}"
            )
            for name, entry in (
                ("serial", p["serial"]),
                ("ceiling", p["ceiling"]),
                ("batch", [t_warm, c_client, c_helpers, own]),
            ):
                if name not in best or entry[0] < best[name][0]:
                    best[name] = tuple(entry)
        t_serial, c_serial = best["serial"]
        t_ceiling, c_ceiling, own_ceiling = best["ceiling"]
        t_warm, c_client, c_helpers, own = best["batch"]
        med = {k: statistics.median(v) for k, v in ratios.items()}
        print(f"   best of {args.repeat} (load average now {load()}):")
        print(
            f"   serial loop (mesh + write):              {t_serial:7.2f} s  ({t_serial / args.parts * 1e3:.0f} ms a part)"
        )
        print(
            f"   ceiling, 2 plain processes (no Dask):    {t_ceiling:7.2f} s  -> {t_serial / t_ceiling:.2f} x"
            f"  (median of the rounds' ratios {med['ceiling']:.2f} x)"
        )
        print(
            f"   cadquad.batch, 2 workers, running:       {t_warm:7.2f} s  -> {t_serial / t_warm:.2f} x"
            f"  (median of the rounds' ratios {med['batch']:.2f} x; {t_ceiling / t_warm:.0%} of the ceiling)"
        )
        print(
            f"   cadquad.batch, 2 workers, cold start:    {t_cold:7.2f} s  -> {t_serial / t_cold:.2f} x  (round 1)"
        )
        print(
            f"   a part's own seconds in the batch's helpers against the plain processes': median {med['own']:.2f} x"
        )
        print(
            f"   CPU seconds (best rounds): serial {c_serial:.2f}, plain processes {c_ceiling:.2f}, batch "
            f"{c_client + c_helpers:.2f} (helpers {c_helpers:.2f}, client with the local scheduler and workers "
            f"{c_client:.2f})"
        )
        try:
            ratios = paired(parts, size, tmp / "paired", client)
            q = statistics.quantiles(ratios, n=4)
            print(
                f"   a part alone, in a helper against a plain process, {len(ratios)} pairs back to back: "
                f"median {statistics.median(ratios):.2f} x (quartiles {q[0]:.2f}-{q[2]:.2f}; load {load()})"
            )

            # 2. Overhead per input.
            tiny = [functools.partial(square, i) for i in range(args.tiny)]
            cadquad.batch(tiny[:4], tmp / "tiny-warmup", size=0.5, scheduler=client, quiet=True)
            t_tiny, tiny_rows, c_tiny, k_tiny = timed_batch(tiny, tmp / "tiny", size=0.5, scheduler=client)
            own = sum(r["seconds"] for r in tiny_rows)
            overhead = (t_tiny * 2 - own) / args.tiny
            print(
                f"\n2. {args.tiny} tiny inputs on a running 2-worker cluster: {t_tiny:.2f} s, own {own:.2f} s"
            )
            print(
                f"   overhead per input beyond meshing: {overhead * 1e3:.1f} ms (goal < 50 ms; load {load()})"
            )
            print(
                f"   CPU per input, all in (client, scheduler, helpers): {(c_tiny + k_tiny) / args.tiny * 1e3:.1f} ms"
            )
            med = statistics.median(r["seconds"] for r in tiny_rows)
            print(f"   (median own seconds of a tiny input: {med * 1e3:.1f} ms)")

            # 3. Many tiny inputs: the client's and the scheduler's share.
            many = [functools.partial(square, i) for i in range(args.many)]
            from cadquad._batch._inputs import expand

            t = time.perf_counter()
            expand(many)
            t_expand = time.perf_counter() - t
            t_many, many_rows, _, _ = timed_batch(many, tmp / "many", size=0.5, scheduler=client)
            t = time.perf_counter()
            cached = cadquad.batch(many, tmp / "many", size=0.5, scheduler=client, quiet=True)
            t_resume = time.perf_counter() - t
            assert cached.counts["cached"] == args.many
            t = time.perf_counter()
            client.gather(client.map(lambda x: x, range(args.many), pure=False))
            t_tasks = time.perf_counter() - t
        finally:
            cluster.__exit__(None, None, None)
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
