"""One input, meshed and written in a Dask worker: inside a forked child process.

Each input runs in a child that the worker forks for it, so an input that hangs past its
timeout is killed (SIGKILL) and one that crashes (OpenCascade can segfault on a bad file)
takes only its child down: the worker survives, reports a ``failed`` row and goes on
with the next input. A fork costs milliseconds (the child starts with everything the
worker has imported; a warm-up in the worker imports what meshing and writing need once,
so that no child pays for it), where a fresh interpreter per input would cost a second
and a worker restart several.

The child writes the mesh into a private temporary folder inside ``out_dir`` and moves
it into place with one rename, so an output file is either whole or absent; the worker
removes the folder (and whatever a killed child left in it) afterwards. Only the row, a
small dict, comes back through a pipe: no mesh crosses the network.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import selectors
import shutil
import signal
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["run_one", "kill_children", "TEMP_PREFIX", "CAD_KINDS"]

#: Temporary folders of the children in ``out_dir`` start with this.
TEMP_PREFIX = ".cadquad-batch-"

#: Kinds of input that need OpenCascade (a CAD file is a "file" with a CAD suffix).
CAD_KINDS = ("shape",)
_CAD_SUFFIXES = (".step", ".stp", ".brep")

#: One fork at a time per process: a pipe made by one thread must not leak into the
#: child another thread forks (that child would hold it open and delay its end of file).
_FORK_LOCK = threading.Lock()

#: Children alive in this process (for :func:`kill_children`).
_CHILDREN: set[int] = set()

_WARM_LOCK = threading.Lock()
_WARMED: set[tuple[Any, ...]] = set()


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Mesh and write one input (``task``, made by :func:`cadquad.batch`); return its row's
    results: ``status`` ("ok" or "failed"), ``quads``, ``nodes``, ``min_sj``, ``mean_sj``,
    ``seconds``, ``bytes``, ``warnings``, ``error`` and ``worker``. Never raises for a bad
    input."""
    _warm(task["format"], needs_cad(task), tuple(task.get("preload", ())))
    if hasattr(os, "fork"):
        result = _isolated(task)
    else:  # no fork (Windows): no isolation, and no timeout either; the row says so
        result = _contained(task, None)
        result.setdefault("warnings", []).append(
            "not isolated: this platform has no fork (timeout not enforced)"
        )
    result["worker"] = _worker_name()
    return result


def needs_cad(task: dict[str, Any]) -> bool:
    """Whether the input is read with OpenCascade (a CAD file, shape or bundled part)."""
    if task["kind"] in CAD_KINDS:
        return True
    if task["kind"] == "file":
        return str(task["payload"]).lower().endswith(_CAD_SUFFIXES)
    if task["kind"] == "model":
        from cadquad import models

        return task["payload"] in models.cad_names()
    return False


def kill_children() -> None:
    """Kill the children this process forked that are still running (a batch interrupted
    in the client, whose local workers are threads of the same process)."""
    for pid in list(_CHILDREN):
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        import socket

        return f"{socket.gethostname()}:{os.getpid()}"


def _warm(fmt: str, cad: bool, preload: tuple[str, ...]) -> None:
    """Import, once per worker process, what meshing and writing this kind of input
    needs, by doing it on tiny domains: forked children inherit the imports instead of
    each paying for them (OpenCascade alone takes a second or two)."""
    key = (fmt, cad, preload)
    with _WARM_LOCK:
        if key in _WARMED:
            return
        try:
            import importlib

            import shapely

            import cadquad
            from cadquad.formats import known_formats

            for module in preload:
                importlib.import_module(module)
            ext = known_formats()[fmt].extensions[0]
            square = shapely.box(0.0, 0.0, 1.0, 1.0)
            with tempfile.TemporaryDirectory() as tmp:
                for domain in (square, square.difference(shapely.box(0.4, 0.4, 0.6, 0.6))):
                    m = cadquad.mesh(domain, size=0.25)
                    m.write(os.path.join(tmp, "warm" + ext), format=fmt)
                    cadquad.quality(m)
                if cad:
                    cadquad.mesh("tilted_face", size=20.0)
        except Exception:  # only for speed: the input itself reports any real problem
            pass
        _WARMED.add(key)


def _isolated(task: dict[str, Any]) -> dict[str, Any]:
    """Run the input in a forked child with ``task["timeout"]``; turn a hang or a crash
    into a failed row."""
    try:
        tmpdir = tempfile.mkdtemp(prefix=TEMP_PREFIX, dir=task["out_dir"])
    except OSError as exc:
        return _failed(f"cannot write in {task['out_dir']!r}: {exc.strerror or exc}")
    started = time.perf_counter()
    try:
        row = _supervised(task, tmpdir)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    row.setdefault("seconds", time.perf_counter() - started)  # a failure's time too (a timeout's)
    return row


def _supervised(task: dict[str, Any], tmpdir: str) -> dict[str, Any]:
    with _FORK_LOCK:
        r, w = os.pipe()
        parent = os.getpid()
        try:
            with warnings.catch_warnings():
                # Python 3.12+ warns that a fork of a threaded process may deadlock in
                # the child: the child only meshes and writes, touching no lock that
                # another thread of the worker could hold.
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
        except OSError as exc:
            os.close(r)
            os.close(w)
            return _failed(f"cannot start a process to mesh it: {exc.strerror or exc}")
        if pid == 0:
            os.close(r)
            _child(task, w, tmpdir, parent)
        os.close(w)
        _CHILDREN.add(pid)
    try:
        data, timed_out = _collect(r, pid, task.get("timeout"))
    finally:
        os.close(r)
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)  # a child still running here hung or outlived its result
        code = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
        _CHILDREN.discard(pid)
    row = _result(data)
    if row is not None:  # finished, even if at the very deadline
        return row
    if timed_out:
        return _failed(f"timed out after {task['timeout']:g} s: the process meshing it was killed")
    tail = _last_line(os.path.join(tmpdir, "output.txt"))
    tail = f"; its last output: {tail}" if tail else ""
    if code < 0:
        name = _signal_name(-code)
        return _failed(f"the process meshing it crashed: {name} (signal {-code}){tail}")
    return _failed(f"the process meshing it exited with status {code} and no result{tail}")


def _collect(r: int, pid: int, timeout: float | None) -> tuple[bytes, bool]:
    """Read the child's result until its end of file or its exit; ``(data, timed_out)``."""
    deadline = None if timeout is None else time.monotonic() + float(timeout)
    chunks: list[bytes] = []
    pidfd = None
    if hasattr(os, "pidfd_open"):
        with contextlib.suppress(OSError):
            pidfd = os.pidfd_open(pid)
    sel = selectors.DefaultSelector()
    try:
        sel.register(r, selectors.EVENT_READ, "data")
        if pidfd is not None:
            # The child's exit, even when something it started still holds the pipe open.
            sel.register(pidfd, selectors.EVENT_READ, "exit")
        while True:
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                return b"".join(chunks), True
            events = sel.select(wait)
            for key, _ in events:
                if key.data == "data":
                    chunk = os.read(r, 1 << 16)
                    if not chunk:
                        return b"".join(chunks), False
                    chunks.append(chunk)
                else:  # exited: take what it wrote, without waiting for an end of file
                    os.set_blocking(r, False)
                    with contextlib.suppress(BlockingIOError):
                        while chunk := os.read(r, 1 << 16):
                            chunks.append(chunk)
                    return b"".join(chunks), False
    finally:
        sel.close()
        if pidfd is not None:
            os.close(pidfd)


def _result(data: bytes) -> dict[str, Any] | None:
    if not data:
        return None
    try:
        row = pickle.loads(data)
    except Exception:  # cut short: the child died while writing it
        return None
    return row if isinstance(row, dict) else None


def _child(task: dict[str, Any], w: int, tmpdir: str, parent: int) -> NoReturn:
    """The forked child: mesh, write, send the row, and end without returning into the
    worker's code (``os._exit``, so no cleanup of the parent's runs here)."""
    code = 0
    try:
        _die_with(parent)
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C in the client ends children at once
        log = os.open(os.path.join(tmpdir, "output.txt"), os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.dup2(log, 1)  # what OpenCascade prints goes to the crash message, not the terminal
        os.dup2(log, 2)
        row = _contained(task, tmpdir)
        view = memoryview(pickle.dumps(row))
        while view:
            view = view[os.write(w, view) :]
    except BaseException:
        code = 70
    finally:
        os._exit(code)


def _die_with(parent: int) -> None:
    """Linux: the kernel kills the child when the worker thread that forked it dies, so
    that a killed worker leaves no orphans meshing on."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before the call
        os._exit(70)


def _contained(task: dict[str, Any], tmpdir: str | None) -> dict[str, Any]:
    try:
        return _mesh_and_write(task, tmpdir)
    except BaseException as exc:  # noqa: B036 (a SystemExit from user code is a failure too)
        return _failed(_one_line(exc))


def _mesh_and_write(task: dict[str, Any], tmpdir: str | None) -> dict[str, Any]:
    import cadquad

    t0 = time.perf_counter()
    out = Path(task["out_dir"]) / task["filename"]
    owned = tmpdir is None
    if owned:
        tmpdir = tempfile.mkdtemp(prefix=TEMP_PREFIX, dir=task["out_dir"])
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            domain = _domain(task, tmpdir)
            m = cadquad.mesh(domain, size=task["size"], **task["options"])
            staged = Path(tmpdir) / task["filename"]
            m.write(staged, format=task["format"], **task["write_options"])
            sj = cadquad.quality(m).scaled_jacobian
        size = staged.stat().st_size
        os.replace(staged, out)  # one rename: the output is whole or absent
    finally:
        if owned:
            shutil.rmtree(tmpdir, ignore_errors=True)
    messages = list(dict.fromkeys(str(w.message) for w in caught))
    return {
        "status": "ok",
        "quads": int(len(m.quads)),
        "nodes": int(len(m.points)),
        "min_sj": float(sj.min()) if len(sj) else None,
        "mean_sj": float(sj.mean()) if len(sj) else None,
        "seconds": time.perf_counter() - t0,
        "bytes": int(size),
        "warnings": messages,
        "error": None,
    }


def _domain(task: dict[str, Any], tmpdir: str) -> Any:
    kind, payload = task["kind"], task["payload"]
    if kind == "callable":
        return payload()
    if kind == "shape":  # BREP text from the client: a file cadquad reads
        path = os.path.join(tmpdir, "shape.brep")
        with open(path, "wb") as f:
            f.write(payload)
        return path
    return payload  # a path, a bundled model's name, a geometry or vertices


def _failed(message: str) -> dict[str, Any]:
    return {"status": "failed", "error": message}


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _last_line(path: str) -> str:
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 4096))
            lines = [line.strip() for line in f.read().decode("utf-8", "replace").splitlines()]
    except OSError:
        return ""
    lines = [line for line in lines if line]
    return lines[-1][:300] if lines else ""
