"""Where a batch runs: a Dask ``LocalCluster`` here, or any scheduler; and its progress bar."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
import warnings
from collections.abc import Iterator
from typing import Any, TextIO

from cadquad._batch._need import need
from cadquad.errors import ParameterError

__all__ = ["connect", "usable_cores", "Bar", "CONNECT_TIMEOUT", "QUIET_LOOP"]

#: Seconds to wait for a scheduler at an address before giving up.
CONNECT_TIMEOUT = 10.0

#: Dask settings of the local cluster, whose scheduler and workers share one event loop
#: thread in this process with the client. Dask's defaults wake it about 270 times a
#: second (a 10 ms statistical profiler per worker, a 20 ms tick per server, a system
#: monitor twice a second): about 0.1 of a core (measured, 2 workers), taken from the
#: helpers that mesh when they use every core. The profiler would only sample a thread
#: waiting on its helper's pipe, and the tick only warns of a blocked loop; with these
#: the loop takes about a third of that.
QUIET_LOOP = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}


def usable_cores() -> int:
    """The cores this process may run on (its affinity, where the system tells it)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def connect(scheduler: Any, workers: int | None, dashboard: bool = True) -> Iterator[tuple[Any, bool]]:
    """A ``distributed.Client`` for the batch, and whether its cluster is local and ours.

    ``scheduler`` is None (a local cluster of ``workers`` workers, with a dashboard if
    ``dashboard``: it costs about a second to start, for bokeh), an address
    (``"tcp://host:8786"``), a ``distributed.Client`` (used as it is, left open) or a
    cluster object (``LocalCluster``, ``SLURMCluster``, ...).

    The local cluster's workers are threads of this process (``processes=False``): every
    input is meshed in a helper process the worker forks (:mod:`cadquad._batch._worker`),
    which is what runs in parallel and what a crash takes down, so worker processes
    would only add their start-up (seconds) and a second copy of every import.
    """
    distributed = need("distributed", "batch", "cadquad.batch")
    with _dask_quiet():
        own_client, cluster, local = True, None, False
        if scheduler is None:
            import dask

            with dask.config.set(QUIET_LOOP):
                cluster = distributed.LocalCluster(
                    n_workers=workers or usable_cores(),
                    threads_per_worker=1,
                    processes=False,
                    # Without a dashboard its HTTP server (health checks) takes any free
                    # port, not Dask's default 8787, which another cluster often holds.
                    dashboard_address=":8787" if dashboard else ":0",
                    # No memory monitor (ten looks a second at this process's size): the
                    # meshing's memory is the helpers', which it does not see.
                    memory_limit=0,
                )
            client = distributed.Client(cluster)
            local = True
        elif isinstance(scheduler, distributed.Client):
            client, own_client = scheduler, False
        elif isinstance(scheduler, (str, os.PathLike)):
            address = os.fspath(scheduler)
            try:
                client = distributed.Client(address, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                detail = " ".join(str(exc).split()) or type(exc).__name__
                raise ParameterError(f"cannot reach the Dask scheduler at {address!r}: {detail}") from None
        elif hasattr(scheduler, "scheduler_address"):
            client = distributed.Client(scheduler)
        else:
            raise ParameterError(
                f"scheduler={scheduler!r}: give a scheduler address ('tcp://host:8786'), a "
                "distributed.Client or a Dask cluster object"
            )
        try:
            yield client, local
        finally:
            if local:
                from cadquad._batch._worker import stop_helpers

                stop_helpers()  # the workers were threads here: their helpers are ours to end
            if own_client:
                client.close()
            if cluster is not None:
                cluster.close()


@contextlib.contextmanager
def _dask_quiet() -> Iterator[None]:
    """Dask's own log lines (a slow event loop) and warnings (port 8787 held by another
    cluster, so the dashboard moved: the bar names its real address; making a worker's
    scratch directory took over a second) are not the batch's results, which are rows;
    they would break the progress bar and ``--quiet``: errors only, meanwhile."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            for message in (r"Port \d+ is already in use", "Creating scratch directories"):
                warnings.filterwarnings("ignore", message=message, category=UserWarning)
            yield
    finally:
        logger.setLevel(level)


def dashboard(client: Any) -> str | None:
    """The dashboard's address, where the scheduler serves one (it needs bokeh)."""
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:
        return None
    return str(client.dashboard_link) if "dashboard" in services else None


class Bar:
    """The batch's progress on stderr: a bar with counts redrawn in place on a terminal
    (at most ten times a second); elsewhere only the notes (failures) and the summary.
    Nothing at all when ``quiet``."""

    def __init__(self, total: int, cached: int, quiet: bool, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.tty = not quiet and bool(getattr(self.stream, "isatty", lambda: False)())
        self.total = total
        self.counts = {"ok": 0, "failed": 0, "cached": cached}
        self.start = time.perf_counter()
        self.last = 0.0
        self.drawn = False

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def note(self, text: str) -> None:
        if self.quiet:
            return
        self._clear()
        self.stream.write(f"cadquad batch: {text}\n")
        self.stream.flush()
        self.draw(force=True)

    def add(self, status: str) -> None:
        self.counts[status] += 1
        self.draw(force=self.done == self.total)

    def draw(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not self.tty or (not force and now - self.last < 0.1) or self.done == 0 and not force:
            return
        self.last = now
        width = 24
        filled = width * self.done // max(self.total, 1)
        c = self.counts
        line = (
            f"cadquad batch [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total}  "
            f"ok {c['ok']}  failed {c['failed']}  cached {c['cached']}  {now - self.start:.1f} s"
        )
        self.stream.write("\r\033[K" + line)
        self.stream.flush()
        self.drawn = True

    def _clear(self) -> None:
        if self.drawn:
            self.stream.write("\r\033[K")
            self.drawn = False

    def close(self, summary: str) -> None:
        if self.quiet:
            return
        self._clear()
        self.stream.write(f"cadquad batch: {summary}\n")
        self.stream.flush()
