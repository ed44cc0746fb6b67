"""``OUT_DIR/manifest.jsonl``: one JSON object per input, kept as a journal while a batch runs.

A row is appended (and flushed) as each input finishes, so a batch that is interrupted or
killed keeps what it did: the next run reads the journal (the last row of each name
counts; a torn last line is skipped) and meshes only what is missing. At the end of a
run the file is rewritten atomically with exactly one row per input of that run, in
input order. One batch at a time writes a folder: it holds an exclusive lock on
``OUT_DIR/.cadquad-batch.lock`` while it runs.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from cadquad.errors import FormatError

__all__ = ["MANIFEST", "LOCK", "FIELDS", "Journal", "locked"]

MANIFEST = "manifest.jsonl"

#: The fields of every row, in this order.
FIELDS = (
    "input",
    "name",
    "status",
    "output",
    "quads",
    "nodes",
    "min_sj",
    "mean_sj",
    "seconds",
    "error",
    "warnings",
    "bytes",
    "worker",
    "key",
)


#: The lock file a running batch holds in ``OUT_DIR`` (empty; kept, since removing a lock
#: file races with a second batch opening it).
LOCK = ".cadquad-batch.lock"

#: Folders locked by batches of this process (POSIX locks do not exclude a second lock
#: taken by the same process, e.g. a batch started in another thread).
_LOCKED: set[str] = set()
_LOCKED_GUARD = threading.Lock()


@contextlib.contextmanager
def locked(out_dir: Path) -> Iterator[Journal]:
    """The journal of ``out_dir``, with the folder locked against a second batch."""
    key = os.path.realpath(out_dir)
    with _LOCKED_GUARD:
        if key in _LOCKED:
            raise FormatError(_busy(out_dir))
        _LOCKED.add(key)
    try:
        fd = _lock(out_dir)
        try:
            journal = Journal(out_dir)
            try:
                yield journal
            finally:
                journal.close()
        finally:
            os.close(fd)  # releases the lock
    finally:
        with _LOCKED_GUARD:
            _LOCKED.discard(key)


def _busy(out_dir: Path) -> str:
    return f"another cadquad batch is writing to {str(out_dir)!r}: wait for it, or use another folder"


def _lock(out_dir: Path) -> int:
    """A POSIX record lock on ``OUT_DIR/.cadquad-batch.lock``: owned by this process alone,
    so the helper processes the workers fork do not inherit it (a ``flock`` would stay
    held by them after the batch)."""
    path = out_dir / LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise FormatError(
            f"cannot write in the output folder {str(out_dir)!r}: {exc.strerror or exc}"
        ) from None
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        return fd
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        os.close(fd)
        raise FormatError(_busy(out_dir)) from None
    except OSError:  # a file system without locks (some network mounts): go on unlocked
        pass
    return fd


class Journal:
    """Reads the rows of earlier runs; appends this run's rows; rewrites the file at the end."""

    def __init__(self, out_dir: Path) -> None:
        self.path = out_dir / MANIFEST
        self.previous = read_rows(self.path)
        self._file: Any = None

    def append(self, row: dict[str, Any]) -> None:
        if self._file is None:
            try:
                self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 (kept open for the run)
            except OSError as exc:
                raise FormatError(f"cannot write {str(self.path)!r}: {exc.strerror or exc}") from None
        self._file.write(to_line(row))
        self._file.flush()

    def rewrite(self, rows: list[dict[str, Any]]) -> None:
        """Replace the file by ``rows`` (one per input of this run), atomically: written
        beside it and renamed over it, so a reader sees the old file or the new one."""
        import tempfile

        self.close()
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{MANIFEST}.", suffix=".part", dir=self.path.parent)
        except OSError as exc:
            raise FormatError(f"cannot write {str(self.path)!r}: {exc.strerror or exc}") from None
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.writelines(to_line(row) for row in rows)
            os.chmod(tmp, _mode(self.path))
            os.replace(tmp, self.path)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if isinstance(exc, OSError):
                raise FormatError(f"cannot write {str(self.path)!r}: {exc.strerror or exc}") from None
            raise

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_rows(path: Path) -> dict[str, dict[str, Any]]:
    """The last row of each name in the manifest at ``path`` (none if there is no file)."""
    rows: dict[str, dict[str, Any]] = {}
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                try:
                    row = json.loads(line)
                except ValueError:  # a line torn by a crash, or not ours: not a row
                    continue
                if isinstance(row, dict) and isinstance(row.get("name"), str):
                    rows[row["name"]] = row
    except FileNotFoundError:
        pass
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    return rows


def to_line(row: dict[str, Any]) -> str:
    """``row`` as one JSON line, its fields in :data:`FIELDS` order; a non-finite number
    (JSON has none) is written as null."""
    clean = {k: _finite(row.get(k)) for k in FIELDS}
    return json.dumps(clean, allow_nan=False) + "\n"


def _mode(path: Path) -> int:
    """The old file's permissions, or rw-r--r-- (not the umask: reading it means setting it,
    which races with other threads)."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        return 0o644


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
