"""One input, meshed and written in a Dask worker: inside a helper process of its own.

Each worker thread keeps a helper process, forked from the worker, that meshes its
inputs one after another. An input that hangs past its timeout gets the helper killed
(SIGKILL) and one that crashes it (OpenCascade can segfault on a bad file) takes only the
helper down: the worker survives, reports a ``failed`` row and forks a new helper for
the next input. A fork costs tens of milliseconds (the helper starts with everything the
worker has imported, and a warm-up in the worker imports what meshing and writing need
first), where a fresh interpreter per input would cost a second and a worker restart
several; and a helper that lives for :data:`INPUTS_PER_HELPER` inputs pays it once for
all of them, instead of once per input in the pages it copies from the worker
(measured: a 17 ms mesh took 40-60 ms in a freshly forked child of a client running
Dask).

The helper writes the mesh into a private temporary folder inside ``out_dir`` and moves
it into place with one rename, so an output file is either whole or absent; the worker
removes the folder (and whatever a killed helper left in it) afterwards. Only the row, a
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

__all__ = ["run_one", "stop_helpers", "needs_cad", "TEMP_PREFIX", "INPUTS_PER_HELPER"]

#: Temporary folders of the helpers in ``out_dir`` start with this.
TEMP_PREFIX = ".cadquad-batch-"

#: A helper is replaced by a fresh one after this many inputs, so that whatever an input
#: leaves behind (memory the allocator keeps, state of a user's callable) stays bounded;
#: the fork then costs a few tenths of a millisecond per input.
INPUTS_PER_HELPER = 100

_CAD_SUFFIXES = (".step", ".stp", ".brep")

#: One fork at a time per process: a result pipe made by one thread must not leak into
#: the helper another thread forks (that helper would hold it open: no end of file when
#: the first helper dies).
_FORK_LOCK = threading.Lock()

#: Helpers alive in this process, by pid (for :func:`stop_helpers`).
_HELPERS: dict[int, _Helper] = {}

#: This thread's helper.
_LOCAL = threading.local()

_WARM_LOCK = threading.Lock()
_WARMED: set[tuple[Any, ...]] = set()

#: Each message on a pipe: its length (8 bytes, little-endian), then the pickle.
_HEADER = 8


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Mesh and write one input (``task``, made by :func:`cadquad.batch`); return its row's
    results: ``status`` ("ok" or "failed"), ``quads``, ``nodes``, ``min_sj``, ``mean_sj``,
    ``seconds``, ``bytes``, ``warnings``, ``error`` and ``worker``. Never raises for a bad
    input."""
    warm = _warm(task["format"], needs_cad(task), tuple(task.get("preload", ())))
    if hasattr(os, "fork"):
        result = _isolated(task, warm)
    else:  # no fork (Windows): no isolation, and no timeout either; the row says so
        result = _contained(task, None)
        result.setdefault("warnings", []).append(
            "not isolated: this platform has no fork (timeout not enforced)"
        )
    result["worker"] = _worker_name()
    return result


def needs_cad(task: dict[str, Any]) -> bool:
    """Whether the input is read with OpenCascade (a CAD file, shape or bundled part)."""
    if task["kind"] == "shape":
        return True
    if task["kind"] == "file":
        return str(task["payload"]).lower().endswith(_CAD_SUFFIXES)
    if task["kind"] == "model":
        from cadquad import models

        return task["payload"] in models.cad_names()
    return False


def stop_helpers() -> None:
    """Kill and reap this process's helpers (the end of a local cluster, whose workers
    are threads of this process, or an interrupted batch)."""
    for helper in list(_HELPERS.values()):
        helper.kill()


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        import socket

        return f"{socket.gethostname()}:{os.getpid()}"


def _warm(fmt: str, cad: bool, preload: tuple[str, ...]) -> tuple[Any, ...]:
    """Import, once per worker process, what meshing and writing this kind of input
    needs, by doing it on tiny domains: helpers forked afterwards inherit the imports
    instead of each paying for them (OpenCascade alone takes a second or two). Returns
    the warm-up's key."""
    key = (fmt, cad, preload)
    with _WARM_LOCK:
        if key in _WARMED:
            return key
        try:
            import importlib

            import shapely

            from cadquad.api import mesh as cadquad_mesh
            from cadquad.formats import known_formats
            from cadquad.quality import quality as cadquad_quality

            for module in preload:
                importlib.import_module(module)
            ext = known_formats()[fmt].extensions[0]
            square = shapely.box(0.0, 0.0, 1.0, 1.0)
            with tempfile.TemporaryDirectory() as tmp:
                for domain in (square, square.difference(shapely.box(0.4, 0.4, 0.6, 0.6))):
                    m = cadquad_mesh(domain, size=0.25)
                    m.write(os.path.join(tmp, "warm" + ext), format=fmt)
                    cadquad_quality(m)
                if cad:
                    cadquad_mesh("tilted_face", size=20.0)
        except Exception:  # only for speed: the input itself reports any real problem
            pass
        _WARMED.add(key)
        return key


def _isolated(task: dict[str, Any], warm: tuple[Any, ...]) -> dict[str, Any]:
    """Run the input in this thread's helper with ``task["timeout"]``; turn a hang or a
    crash into a failed row."""
    try:
        tmpdir = tempfile.mkdtemp(prefix=TEMP_PREFIX, dir=task["out_dir"])
    except OSError as exc:
        return _failed(f"cannot write in {task['out_dir']!r}: {exc.strerror or exc}")
    started = time.perf_counter()
    try:
        row = _supervised(dict(task, tmpdir=tmpdir), warm)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    row.setdefault("seconds", time.perf_counter() - started)  # a failure's time too (a timeout's)
    return row


def _supervised(task: dict[str, Any], warm: tuple[Any, ...]) -> dict[str, Any]:
    for attempt in range(2):
        helper = getattr(_LOCAL, "helper", None)
        if helper is not None and (
            helper.pid not in _HELPERS or helper.served >= INPUTS_PER_HELPER or warm not in helper.warm
        ):
            helper.stop()  # killed meanwhile, worn, or forked before this kind of input was warmed up
            helper = None
        if helper is None:
            try:
                helper = _LOCAL.helper = _Helper()
            except OSError as exc:
                return _failed(f"cannot start a process to mesh it: {exc.strerror or exc}")
        row, why = helper.run(task)
        if row is not None:  # finished, even if at the very deadline
            return row
        _LOCAL.helper = None
        code = helper.kill()
        if why != "unsent" or attempt:
            break
        # The helper had died idle (the kernel's OOM killer, say): the input never ran.
    if why == "timeout":
        return _failed(f"timed out after {task['timeout']:g} s: the process meshing it was killed")
    tail = helper.crash_detail()
    if code is not None and code < 0:
        return _failed(f"the process meshing it crashed: {_signal_name(-code)} (signal {-code}){tail}")
    return _failed(f"the process meshing it exited with status {code} and no result{tail}")


class _Helper:
    """A forked process that meshes the inputs its worker thread sends it, one at a time."""

    def __init__(self) -> None:
        import cloudpickle  # with Dask; tasks hold callables made after the fork

        self._dumps = cloudpickle.dumps
        self.warm = frozenset(_WARMED)
        self.served = 0
        # What the helper prints (OpenCascade's messages, faulthandler's report of a
        # crash): an unnamed file both ends hold, read back for a crash's row.
        self.log = tempfile.TemporaryFile()
        with _FORK_LOCK:
            task_r, task_w = os.pipe()
            result_r, result_w = os.pipe()
            parent = os.getpid()
            try:
                with warnings.catch_warnings():
                    # Python 3.12+ warns that a fork of a threaded process may deadlock in
                    # the child: the helper only meshes and writes, touching no lock that
                    # another thread of the worker could hold.
                    warnings.simplefilter("ignore", DeprecationWarning)
                    pid = os.fork()
            except OSError:
                for fd in (task_r, task_w, result_r, result_w):
                    os.close(fd)
                self.log.close()
                raise
            if pid == 0:
                os.close(task_w)
                os.close(result_r)
                _serve(task_r, result_w, self.log.fileno(), parent)
            os.close(task_r)
            os.close(result_w)
        self.pid, self.tasks, self.results = pid, task_w, result_r
        self.pidfd = None
        if hasattr(os, "pidfd_open"):
            with contextlib.suppress(OSError):
                self.pidfd = os.pidfd_open(pid)
        _HELPERS[pid] = self

    def run(self, task: dict[str, Any]) -> tuple[dict[str, Any] | None, str]:
        """Send ``task``; return ``(row, "ok")``, or ``(None, "timeout" | "exit" | "unsent")``."""
        timeout = task.get("timeout")
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        self.served += 1
        try:
            _send(self.tasks, self._dumps(task))
        except OSError:  # the helper is gone already
            return None, "unsent"
        data, why = self._receive(deadline)
        if data is None:
            return None, why
        try:
            row = pickle.loads(data)
        except Exception:
            return None, "exit"
        return (row, "ok") if isinstance(row, dict) else (None, "exit")

    def _receive(self, deadline: float | None) -> tuple[bytes | None, str]:
        buf = bytearray()
        sel = selectors.DefaultSelector()
        try:
            sel.register(self.results, selectors.EVENT_READ, "data")
            if self.pidfd is not None:
                # The helper's exit, even when something it started holds the pipe open.
                sel.register(self.pidfd, selectors.EVENT_READ, "exit")
            while True:
                wait = None if deadline is None else deadline - time.monotonic()
                if wait is not None and wait <= 0:
                    return None, "timeout"
                for key, _ in sel.select(wait):
                    if key.data == "data":
                        chunk = os.read(self.results, 1 << 16)
                        if not chunk:
                            return None, "exit"
                        buf += chunk
                    else:  # exited: take what it wrote, without waiting for an end of file
                        os.set_blocking(self.results, False)
                        with contextlib.suppress(BlockingIOError):
                            while chunk := os.read(self.results, 1 << 16):
                                buf += chunk
                        whole = _frame(buf)
                        return (whole, "ok") if whole is not None else (None, "exit")
                whole = _frame(buf)
                if whole is not None:
                    return whole, "ok"
        finally:
            sel.close()

    def crash_detail(self) -> str:
        """Where the helper crashed (the innermost Python frame faulthandler wrote), or the
        last line it printed meanwhile."""
        try:
            self.log.seek(0)
            text = self.log.read()[-65536:].decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""
        return _crash_detail(text)

    def stop(self) -> None:
        """End a helper that is idle."""
        self.kill()

    def kill(self) -> int | None:
        """Kill (if still running) and reap; return its exit code (negative: a signal)."""
        if _HELPERS.get(self.pid) is not self:
            return None  # reaped already: its pid may be another process's by now
        with contextlib.suppress(OSError):
            os.kill(self.pid, signal.SIGKILL)
        code = None
        with contextlib.suppress(ChildProcessError):
            code = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        for fd in (self.tasks, self.results, self.pidfd):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self.pidfd = None
        _HELPERS.pop(self.pid, None)
        return code


def _frame(buf: bytearray) -> bytes | None:
    """The message in ``buf`` once it is whole, else None."""
    if len(buf) < _HEADER:
        return None
    n = int.from_bytes(buf[:_HEADER], "little")
    return bytes(buf[_HEADER : _HEADER + n]) if len(buf) >= _HEADER + n else None


def _send(fd: int, data: bytes) -> None:
    view = memoryview(len(data).to_bytes(_HEADER, "little") + data)
    while view:
        view = view[os.write(fd, view) :]


def _read_exactly(fd: int, n: int) -> bytes | None:
    buf = bytearray()
    while len(buf) < n:
        chunk = os.read(fd, n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def _serve(tasks: int, results: int, log: int, parent: int) -> NoReturn:
    """The helper: read a task, mesh and write it, send its row; until told to stop (an
    empty message) or its worker is gone. Ends with ``os._exit``, never returning into
    the worker's code (so none of the worker's cleanup runs here)."""
    code = 0
    try:
        _die_with(parent)
        # Everything inherited from the worker (Dask, bokeh, the CAD kernel's wrappers:
        # hundreds of thousands of objects) out of the garbage collector's sight: else
        # every full collection the meshing triggers walks all of it, and writes to every
        # page it touches, copying the worker's heap page by page (measured: a 5k-quad
        # part took 2.6 x its time in the loop).
        import gc

        gc.freeze()
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C in the client ends helpers at once
        os.dup2(log, 1)  # what OpenCascade prints goes to a crash's row, not the terminal
        os.dup2(log, 2)
        _close_inherited((0, 1, 2, tasks, results, log))
        import faulthandler

        faulthandler.enable(file=log)  # a crash writes where it happened
        while True:
            header = _read_exactly(tasks, _HEADER)
            if header is None:
                break
            n = int.from_bytes(header, "little")
            if n == 0:
                break
            data = _read_exactly(tasks, n)
            if data is None:
                break
            os.ftruncate(log, 0)  # this input's output only
            os.lseek(log, 0, os.SEEK_SET)
            task = pickle.loads(data)
            _send(results, pickle.dumps(_contained(task, task["tmpdir"])))
    except BaseException:
        code = 70
    finally:
        os._exit(code)


def _close_inherited(keep: tuple[int, ...]) -> None:
    """Close every descriptor the helper inherited but ``keep``: a pipe the caller had
    open at the fork (a ``subprocess`` it was running, its own pipes) would otherwise
    stay open in the helper, and the caller's reader would wait for an end of file for
    as long as the helper lives (the whole life of a running cluster)."""
    start, end = 0, os.sysconf("SC_OPEN_MAX") if hasattr(os, "sysconf") else 65536
    for fd in [*sorted(set(keep)), end]:  # a handful of descriptors, not nodes
        if start < fd:  # never an empty range: os.closerange(0, 0) closes every descriptor
            os.closerange(start, fd)
        start = fd + 1


def _die_with(parent: int) -> None:
    """Linux: the kernel kills the helper when the worker thread that forked it ends, so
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
    from cadquad.api import mesh as cadquad_mesh
    from cadquad.quality import quality as cadquad_quality

    t0 = time.perf_counter()
    out = Path(task["out_dir"]) / task["filename"]
    owned = tmpdir is None
    if owned:
        tmpdir = tempfile.mkdtemp(prefix=TEMP_PREFIX, dir=task["out_dir"])
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            domain = _domain(task, tmpdir)
            m = cadquad_mesh(domain, size=task["size"], **task["options"])
            staged = Path(tmpdir) / task["filename"]
            m.write(staged, format=task["format"], **task["write_options"])
            sj = cadquad_quality(m).scaled_jacobian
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
    if kind == "shape":  # binary BREP from the client: the exact shape
        from OCP.BinTools import BinTools
        from OCP.TopoDS import TopoDS_Shape

        path = os.path.join(tmpdir, "shape.bbrep")
        with open(path, "wb") as f:
            f.write(payload)
        shape = TopoDS_Shape()
        BinTools.Read_s(shape, path)
        return shape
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


def _crash_detail(text: str) -> str:
    """Where a crashed helper was (the innermost Python frame faulthandler wrote), or else
    the last line it printed; empty if it printed nothing."""
    lines = [line.strip() for line in text.splitlines()]
    lines = [line for line in lines if line]
    for i, line in enumerate(lines):
        if "most recent call first" in line:
            frame = next((x for x in lines[i + 1 :] if x.startswith("File ")), None)
            if frame:
                return f" at {frame[:300]}"
    return f"; its last output: {lines[-1][:300]}" if lines else ""
