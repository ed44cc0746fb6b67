"""Make ``fork`` safe after OpenCascade has started its thread pool.

OpenCascade (build123d's kernel) runs booleans, fillets and sections on a global
thread pool (``OSD_ThreadPool::DefaultPool``) that it starts on first use. A
process forked after that (``multiprocessing``'s default start method on Linux)
inherits the pool's bookkeeping but not its threads, so the child's next parallel
operation waits for threads that do not exist: it hangs for ever.

cadquad registers fork hooks when it is imported: just before a fork it shrinks
the pool to the calling thread (joining the real threads, which exist in the
parent), and just after it restores the pool's size in the parent. The child starts
with an empty pool and runs OpenCascade's parallel loops in its own thread. Nothing
happens in processes that have not loaded OpenCascade.
"""

from __future__ import annotations

import os
import sys

__all__ = ["install"]

_saved: list[int] = []


def _pool():  # the pool, or None where OpenCascade is not loaded
    if "OCP" not in sys.modules:
        return None
    from OCP.OSD import OSD_ThreadPool  # loaded with OCP: no import cost

    return OSD_ThreadPool.DefaultPool_s()


def _before_fork() -> None:
    pool = _pool()
    if pool is None or not pool.HasThreads() or pool.IsInUse():
        return  # nothing started, or a job running in another thread (cannot be stopped)
    _saved.append(pool.NbThreads())
    pool.Init(1)


def _after_fork_in_parent() -> None:
    if _saved:
        pool = _pool()
        if pool is not None:
            pool.Init(_saved.pop())


def _after_fork_in_child() -> None:
    _saved.clear()


_installed = False


def install() -> None:
    """Register the fork hooks once (``import cadquad`` does it)."""
    global _installed
    if not _installed and hasattr(os, "register_at_fork"):
        os.register_at_fork(
            before=_before_fork, after_in_parent=_after_fork_in_parent, after_in_child=_after_fork_in_child
        )
        _installed = True
