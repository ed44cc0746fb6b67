"""``cadquad.batch``: mesh many parts on Dask, one output file per part, resumable.

The client expands and fingerprints the inputs (:mod:`cadquad._batch._inputs`), skips
those whose output is still valid (the manifest, :mod:`cadquad._batch._manifest`), and
sends the rest to Dask workers (:mod:`cadquad._batch._cluster`), which mesh and write each
one in a process forked for it (:mod:`cadquad._batch._worker`) and send back a small row.
Importing this module imports no Dask: that happens when :func:`batch` has work to do.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import numbers
import os
import secrets
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from cadquad.errors import FormatError, ParameterError

__all__ = ["batch", "BatchResult"]


class BatchResult(list):
    """The rows of a batch (dicts, the manifest's rows), in input order.

    A plain list, whatever is installed; :meth:`to_pandas` makes a DataFrame of it.
    ``manifest`` is the manifest's path and ``seconds`` the batch's wall time.
    """

    def __init__(self, rows: list[dict[str, Any]], manifest: Path, seconds: float) -> None:
        super().__init__(rows)
        self.manifest = manifest
        self.seconds = seconds

    @property
    def counts(self) -> dict[str, int]:
        """How many rows have each status: ``{"ok": .., "failed": .., "cached": ..}``."""
        out = {"ok": 0, "failed": 0, "cached": 0}
        for row in self:
            out[row["status"]] += 1
        return out

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The failed rows."""
        return [row for row in self if row["status"] == "failed"]

    def to_pandas(self) -> Any:
        """The rows as a ``pandas.DataFrame`` (needs pandas)."""
        from cadquad._batch._need import need

        pandas = need("pandas", "batch", "BatchResult.to_pandas")
        from cadquad._batch._manifest import FIELDS

        return pandas.DataFrame(list(self), columns=list(FIELDS))


def batch(
    inputs: Any,
    out_dir: str | os.PathLike[str],
    *,
    size: float,
    format: str = "inp",
    workers: int | None = None,
    scheduler: Any = None,
    timeout: float | None = None,
    resume: bool = True,
    quiet: bool = False,
    write_options: dict[str, Any] | None = None,
    **mesh_options: Any,
) -> BatchResult:
    """Mesh many inputs on Dask workers; write one file per input and ``OUT_DIR/manifest.jsonl``.

    Parameters
    ----------
    inputs : input, iterable of inputs, or mapping of name -> input
        Each input is a CAD file (``.step``, ``.stp``, ``.brep``) or polygon file
        (``.json``, ``.geojson``), a glob of them (expanded sorted), a bundled model name,
        a callable taking no arguments that returns a domain (anything
        :func:`cadquad.mesh` takes: a parametric sweep is a list of
        ``functools.partial(make_part, r=...)``), a build123d shape, a shapely geometry,
        or an (N, 2) array of polygon vertices. A file listed twice is meshed once.
    out_dir : path
        The folder for the outputs and the manifest (made if missing). On a cluster,
        workers must read the input files and write here at the same paths (a shared
        file system).
    size : float
        Target element size, passed to :func:`cadquad.mesh` for every input.
    format : str
        Output format name or extension (``cadquad formats``; default ``"inp"``).
    workers : int, optional
        Workers of the local cluster (default: one per usable core). Not with ``scheduler``.
    scheduler : str, distributed.Client or cluster, optional
        A Dask scheduler address (``"tcp://host:8786"``), a client or a cluster object
        to run on; default: a ``LocalCluster`` on this machine.
    timeout : float, optional
        Seconds one input may take (meshing and writing); past it, the process meshing
        it is killed and its row is ``failed``. Default: no limit.
    resume : bool
        Skip inputs whose output from an earlier run is still valid (default True);
        False meshes everything again.
    quiet : bool
        Print nothing (default: a progress bar on a terminal, failures, the dashboard
        link and a summary line, on stderr). A quiet batch's local cluster serves no
        dashboard (it takes a second to start).
    write_options : dict, optional
        Options of the format's writer (``QuadMesh.write``), e.g. ``{"element": "CPS4"}``.
    **mesh_options
        Further options of :func:`cadquad.mesh` (``scheme``, ``smooth``, ``strict``,
        ``tolerance``, ...), the same for every input.

    Returns
    -------
    BatchResult
        The manifest's rows, in input order: ``input``, ``name``, ``status`` ("ok",
        "failed" or "cached"), ``output`` (the file's name in ``out_dir``), ``quads``,
        ``nodes``, ``min_sj`` and ``mean_sj`` (scaled Jacobian), ``seconds``, ``error``
        (one line), ``warnings``, ``bytes``, ``worker`` and ``key``.

    Raises
    ------
    FormatError
        A missing input file, a glob that matches nothing, a file that cannot be meshed,
        an unknown format, an output folder that cannot be written or that another batch
        is writing to.
    ParameterError
        A bad ``size``, ``timeout``, ``workers`` or option; an unreachable scheduler.
    MissingDependencyError
        Dask is not installed (``pip install 'cadquad[batch]'``).

    Notes
    -----
    An input that raises, hangs past ``timeout`` or crashes the process meshing it is a
    ``failed`` row; every other input still completes. A row is ``cached`` when the
    earlier run's row has the same key (a hash of the input's content, cadquad's
    version, the format and every option) and its output file is still there at the
    size it had. See ``docs/batch.md`` for names, keys and costs.

    Examples
    --------
    >>> import functools, tempfile, shapely, cadquad
    >>> def plate(r):
    ...     return shapely.box(0, 0, 100, 60).difference(shapely.Point(50, 30).buffer(r))
    >>> out = tempfile.mkdtemp()
    >>> rows = cadquad.batch([functools.partial(plate, r) for r in (10, 15)], out, size=5,
    ...                      workers=2, quiet=True)
    >>> [(row["name"], row["status"], row["output"]) for row in rows]
    [('plate-10', 'ok', 'plate-10.inp'), ('plate-15', 'ok', 'plate-15.inp')]
    >>> cadquad.batch([functools.partial(plate, r) for r in (10, 15)], out, size=5,
    ...               quiet=True).counts
    {'ok': 0, 'failed': 0, 'cached': 2}
    """
    t0 = time.perf_counter()
    from cadquad._batch._inputs import expand

    fmt, ext = _check_format(format)
    write_options = _check_write_options(fmt, write_options)
    options = _check_options(size, workers, scheduler, timeout, mesh_options)
    items = expand(inputs)
    out = _out_dir(out_dir)

    from cadquad._batch._cluster import Bar
    from cadquad._batch._manifest import locked

    with locked(out) as journal:
        rows: list[dict[str, Any] | None] = [None] * len(items)
        todo = []
        for item in items:
            key = _key(item.kind, item.digest, fmt, float(size), options, write_options)
            old = journal.previous.get(item.name)
            if resume and _still_valid(old, key, out):
                rows[item.index] = {**old, "input": item.label, "name": item.name, "status": "cached"}
            else:
                todo.append((item, key, item.name + ext))
        _remove_stale_temporaries(out)
        bar = Bar(len(items), len(items) - len(todo), quiet)
        ran_on = ""
        if todo:
            tasks = [
                {
                    "name": item.name,
                    "kind": item.kind,
                    "payload": item.payload,
                    "out_dir": str(out),
                    "filename": filename,
                    "format": fmt,
                    "size": float(size),
                    "options": options,
                    "write_options": write_options,
                    "timeout": None if timeout is None else float(timeout),
                    "preload": _preload(item.kind),
                }
                for item, _key_, filename in todo
            ]
            ran_on = _run(tasks, todo, rows, journal, bar, scheduler, workers)
            _remove_stale_temporaries(out)  # of children whose worker was killed under them
        done = [row for row in rows if row is not None]
        journal.rewrite(done)
    result = BatchResult(done, journal.path, time.perf_counter() - t0)
    c = result.counts
    bar.close(
        f"{len(result)} inputs: {c['ok']} ok, {c['failed']} failed, {c['cached']} cached in "
        f"{result.seconds:.1f} s{ran_on}; manifest {journal.path}"
    )
    return result


def _run(
    tasks: list[dict[str, Any]],
    todo: list[Any],
    rows: list[dict[str, Any] | None],
    journal: Any,
    bar: Any,
    scheduler: Any,
    workers: int | None,
) -> str:
    """Send ``tasks`` to Dask and fill ``rows`` as they finish; return where they ran."""
    from cadquad._batch._cluster import connect, dashboard
    from cadquad._batch._worker import run_one

    # A local dashboard only for someone who sees its link (it takes a second to start).
    with connect(scheduler, workers, dashboard=not bar.quiet) as (client, _local):
        from distributed import as_completed

        link = dashboard(client)
        if link:
            bar.note(f"dashboard {link}")
        # One key prefix for the whole batch: its tasks are one task group, which the
        # scheduler queues (a worker gets a new input as it finishes one) once the batch
        # is larger than the cluster, instead of handing every worker a pile at once
        # (a worker that dies takes its whole pile's attempts with it).
        group = f"cadquad-batch-{secrets.token_hex(4)}"
        futures = {}
        for task, entry in zip(tasks, todo, strict=True):
            fut = client.submit(run_one, task, key=(group, entry[0].index), pure=False)
            futures[fut] = (task, entry)
        lost: list[tuple[dict[str, Any], Any]] = []
        try:
            for fut in as_completed(futures):
                task, entry = futures[fut]
                result = _result(fut)
                if result.get("lost"):
                    lost.append((task, entry))
                else:
                    _record(entry, result, rows, journal, bar)
                fut.release()
            # Inputs lost with a worker that died: the one that killed it, and any that
            # were only waiting or running beside it. Each is tried once more on its own,
            # so that only an input that kills its worker again is failed.
            for task, entry in lost:
                fut = client.submit(run_one, task, key=(group + "-alone", entry[0].index), pure=False)
                futures[fut] = (task, entry)
                result = _result(fut)
                if result.get("lost"):
                    result["error"] = (
                        "the Dask worker process meshing it died, also when it was tried on its own "
                        f"(not a crash of OpenCascade: that is caught); {result['error']}"
                    )
                _record(entry, result, rows, journal, bar)
                fut.release()
        except BaseException:
            client.cancel(list(futures))
            raise
        n = len(client.scheduler_info().get("workers", {}))
    return f" on {n} worker{'s' if n != 1 else ''}"


def _result(fut: Any) -> dict[str, Any]:
    """The worker's row, or a failed one if the task itself failed (a lost worker)."""
    try:
        return fut.result()
    except Exception as exc:  # the worker itself died, or the task was lost
        from distributed import KilledWorker

        text = " ".join(str(exc).split())
        error = f"{type(exc).__name__}: {text}".rstrip(": ")
        return {"status": "failed", "error": error, "lost": isinstance(exc, KilledWorker)}


def _record(entry: Any, result: dict[str, Any], rows: list[Any], journal: Any, bar: Any) -> None:
    item, key, filename = entry
    row = _row(item, key, filename, result)
    if row["status"] == "failed":
        _drop_stale_output(journal.previous.get(item.name), key, journal.path.parent)
        bar.note(f"failed: {item.name}: {row['error']}")
    rows[item.index] = row
    journal.append(row)
    bar.add(row["status"])


def _row(item: Any, key: str, filename: str, result: dict[str, Any]) -> dict[str, Any]:
    ok = result.get("status") == "ok"
    return {
        "input": item.label,
        "name": item.name,
        "status": "ok" if ok else "failed",
        "output": filename if ok else None,
        "quads": result.get("quads"),
        "nodes": result.get("nodes"),
        "min_sj": result.get("min_sj"),
        "mean_sj": result.get("mean_sj"),
        "seconds": result.get("seconds"),
        "error": None if ok else (result.get("error") or "failed"),
        "warnings": result.get("warnings") or [],
        "bytes": result.get("bytes"),
        "worker": result.get("worker"),
        "key": key,
    }


def _still_valid(old: dict[str, Any] | None, key: str, out: Path) -> bool:
    """An earlier row whose output is this input's, with these options, and still there
    as it was written."""
    if not old or old.get("status") not in ("ok", "cached") or old.get("key") != key:
        return False
    name = old.get("output")
    if not isinstance(name, str) or os.path.basename(name) != name:
        return False
    try:
        return (out / name).stat().st_size == old.get("bytes")
    except OSError:
        return False


def _drop_stale_output(old: dict[str, Any] | None, key: str, out: Path) -> None:
    """A failed input's file from an earlier run with other content or options is not a
    result of this run: remove it rather than leave it looking like one."""
    if old and old.get("key") != key and isinstance(old.get("output"), str):
        name = old["output"]
        if os.path.basename(name) == name:
            (out / name).unlink(missing_ok=True)


def _remove_stale_temporaries(out: Path) -> None:
    """Temporary folders of children that were killed with their worker, in an earlier
    batch or in this one once every input is done (this batch holds the folder's lock,
    so no other batch is using them)."""
    from cadquad._batch._worker import TEMP_PREFIX

    for tmp in out.glob(TEMP_PREFIX + "*"):
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)


def _preload(kind: str) -> list[str]:
    """Heavy modules a callable is likely to use, imported once per worker before the
    forks: the CAD modeller the client has loaded."""
    if kind != "callable":
        return []
    return [m for m in ("build123d",) if m in sys.modules]


def _key(
    kind: str, digest: str, fmt: str, size: float, options: dict[str, Any], write: dict[str, Any]
) -> str:
    from cadquad._base.version import __version__

    spec = {
        "cadquad": __version__,
        "kind": kind,
        "input": digest,
        "format": fmt,
        "size": size,
        "options": options,
        "write_options": write,
    }
    text = json.dumps(spec, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _check_format(format: Any) -> tuple[str, str]:
    """The format's registered name and the extension of its files."""
    from cadquad.formats import known_formats

    known = known_formats()
    text = str(format).lower().lstrip(".")
    name = text if text in known else next((n for n, f in known.items() if "." + text in f.extensions), None)
    if name is None:
        names = ", ".join(f"{n} ({' '.join(f.extensions)})" for n, f in known.items() if f.writer)
        raise FormatError(f"unknown format {format!r}; formats cadquad writes: {names}")
    if known[name].writer is None:
        raise FormatError(f"format {name} can be read but not written")
    return name, known[name].extensions[0]


def _check_write_options(fmt: str, write_options: Any) -> dict[str, Any]:
    from cadquad.formats import known_formats

    if write_options is None:
        return {}
    if not isinstance(write_options, dict):
        raise ParameterError(f"write_options must be a dict of writer options, got {write_options!r}")
    allowed = known_formats()[fmt].option_names()
    unknown = sorted(set(write_options) - set(allowed))
    if unknown:
        raise ParameterError(
            f"format {fmt} has no option {', '.join(map(repr, unknown))}; its options: {', '.join(allowed) or 'none'}"
        )
    return dict(write_options)


def _check_options(
    size: Any, workers: Any, scheduler: Any, timeout: Any, mesh_options: dict[str, Any]
) -> dict[str, Any]:
    """Check everything that would fail every input alike, before any work; return the
    mesh options that count (those not None, JSON-ready for the key)."""
    if not _positive(size):
        raise ParameterError(f"size must be a positive number, got {size!r}")
    if timeout is not None and not _positive(timeout):
        raise ParameterError(f"timeout must be a positive number of seconds, got {timeout!r}")
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1:
            raise ParameterError(f"workers must be a whole number >= 1, got {workers!r}")
        if scheduler is not None:
            raise ParameterError(
                f"workers={workers!r} sizes the local cluster; with scheduler= the cluster has its own workers"
            )
    from cadquad.api import mesh as cadquad_mesh
    from cadquad.schemes import SCHEMES

    allowed = [
        p for p in inspect.signature(cadquad_mesh).parameters if p not in ("domain", "size", "progress")
    ]
    if "divisions" in mesh_options:
        raise ParameterError("a batch meshes every input by size: give size=, not divisions=")
    unknown = sorted(set(mesh_options) - set(allowed))
    if unknown:
        raise ParameterError(
            f"cadquad.mesh has no option {', '.join(map(repr, unknown))}; its options: "
            f"{', '.join(p for p in allowed if p != 'divisions')}"
        )
    scheme = mesh_options.get("scheme")
    if scheme is not None and scheme not in SCHEMES:
        raise ParameterError(f"unknown scheme {scheme!r}; choose one of: {', '.join(SCHEMES)}")
    return {k: _plain(v) for k, v in sorted(mesh_options.items()) if v is not None}


def _positive(value: Any) -> bool:
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
        and float(value) > 0
    )


def _plain(value: Any) -> Any:
    """A tuple as a list, a numpy number as a Python one: the same option, the same key."""
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value)
    return value


def _out_dir(out_dir: Any) -> Path:
    out = Path(os.fspath(out_dir)).absolute()
    if out.exists() and not out.is_dir():
        raise FormatError(f"the output folder {str(out)!r} is a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FormatError(f"cannot make the output folder {str(out)!r}: {exc.strerror or exc}") from None
    return out
