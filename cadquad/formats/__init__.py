"""File formats: a plain registry, one small module per format.

Each format module calls :func:`register` at import with its extensions and a
writer (and a reader where there is one). :func:`write` picks the format from
the file's extension, or from ``format=``, checks the path and the options
before anything is written, and writes atomically: into a hidden temporary file
in the target folder (``.<name>.cadquad-<pid>-<random>.part``), renamed over the
target only once the writer has finished. So a failed or interrupted write never
leaves a half-written target, and the old file survives:

- an error, Ctrl-C or SIGTERM removes the temporary file (SIGTERM is then
  delivered as usual, unless the program handles SIGTERM itself);
- SIGKILL, a power cut, or a folder that turns read-only during the write can
  leave the temporary file behind; the next write of the same target removes it
  (when the process that made it is gone).

Every failure is a :class:`~cadquad.errors.FormatError` naming the file. Reading
is guarded the same way: whatever a third-party reader raises (meshio even raises
``SystemExit`` on some files) becomes a ``FormatError``.
"""

from __future__ import annotations

import contextlib
import inspect
import os
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cadquad.errors import CadquadError, FormatError

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["register", "write", "read", "known_formats", "Format", "atomic_write"]


@dataclass(frozen=True)
class Format:
    name: str
    extensions: tuple[str, ...]
    writer: Callable[..., None] | None
    reader: Callable[..., Any] | None = None
    description: str = ""
    #: Highest element order the format holds (1: linear quads only).
    max_order: int = 1
    #: The writer's keyword options, for writers that pass ``**options`` on (a callable,
    #: so that the library behind it loads only when asked); default: the writer's own
    #: keyword parameters.
    options: Callable[[], tuple[str, ...]] | None = None

    def option_names(self) -> tuple[str, ...]:
        if self.options is not None:
            return self.options()
        params = list(inspect.signature(self.writer).parameters.values())[2:] if self.writer else []
        return tuple(p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD))


_FORMATS: dict[str, Format] = {}
_BY_EXTENSION: dict[str, str] = {}


def register(fmt: Format) -> None:
    """Add a format to the registry (called by each format module at import)."""
    _FORMATS[fmt.name] = fmt
    for ext in fmt.extensions:
        _BY_EXTENSION[ext.lower()] = fmt.name


def known_formats() -> dict[str, Format]:
    _load_builtin()
    return dict(_FORMATS)


def _load_builtin() -> None:
    from cadquad.formats import (  # noqa: F401  (they register themselves)
        abaqus,
        meshio_formats,
        nastran,
        obj,
        picture,
        step,
        trimesh_formats,
    )


def _describe() -> str:
    return ", ".join(f"{f.name} ({' '.join(f.extensions)})" for f in _FORMATS.values())


def _resolve(path: Path, format: str | None) -> Format:
    _load_builtin()
    if format is not None:
        key = str(format).lower().lstrip(".")
        name = key if key in _FORMATS else _BY_EXTENSION.get("." + key)
        if name is None:
            raise FormatError(f"unknown format {format!r}; known formats: {_describe()}")
        return _FORMATS[name]
    ext = path.suffix.lower()
    if ext not in _BY_EXTENSION:
        raise FormatError(
            f"cannot tell the format of {str(path)!r} from its extension {ext or '(none)'!r}; "
            f"known formats: {_describe()}"
        )
    return _FORMATS[_BY_EXTENSION[ext]]


def _as_path(path: Any, verb: str) -> Path:
    """``path`` as a :class:`Path`, refusing what no file system takes."""
    try:
        text = os.fspath(path)
    except TypeError:
        raise FormatError(f"cannot {verb} {path!r}: expected a file path (str or os.PathLike)") from None
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if "\0" in text:
        raise FormatError(f"cannot {verb} {text!r}: the path holds a NUL character")
    if not text:
        raise FormatError(f"cannot {verb} an empty path")
    return Path(text)


def write(mesh: QuadMesh, path: str | os.PathLike[str], *, format: str | None = None, **options: Any) -> None:
    """Write ``mesh`` to ``path`` atomically (see the module docstring).

    Raises
    ------
    FormatError
        An unknown format or option, a format that cannot hold the mesh, or a file that
        cannot be written (the message names it and says why).
    """
    path = _as_path(path, "write")
    fmt = _resolve(path, format)
    if fmt.writer is None:
        raise FormatError(f"format {fmt.name} can be read but not written")
    known = fmt.option_names()
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise FormatError(
            f"format {fmt.name} has no option {', '.join(map(repr, unknown))}; "
            f"its options: {', '.join(known) or 'none'}"
        )
    if mesh.order > fmt.max_order:
        holders = ", ".join(sorted(f.name for f in _FORMATS.values() if f.max_order >= mesh.order))
        raise FormatError(
            f"format {fmt.name} cannot hold second-order elements ({mesh.element_type}); "
            f"write the linear mesh, or use one of: {holders}"
        )
    atomic_write(path, lambda tmp: fmt.writer(mesh, tmp, **options))


def check_writable(path: Path) -> Path:
    """Raise a :class:`FormatError` unless ``path`` can be a file in an existing folder; return the folder."""
    path = _as_path(path, "write")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FormatError(f"cannot write {str(path)!r}: folder {str(folder)!r} does not exist")
    _check_name_length(path, folder, "write")
    if path.is_dir():
        raise FormatError(f"cannot write {str(path)!r}: it is a folder")
    return folder


def _check_name_length(path: Path, folder: Path, verb: str) -> None:
    limit = _name_max(folder)
    size = len(os.fsencode(path.name))
    if size > limit:
        raise FormatError(
            f"cannot {verb} {str(path)!r}: its name is {size} bytes long, the file system allows {limit}"
        )


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


#: Temporary files being written by this process (a stale-file sweep leaves them alone).
_IN_PROGRESS: set[str] = set()


def _temp_prefix(path: Path, limit: int) -> str:
    """The start of the temporary files' names for ``path``: the target's name, cut so
    that the whole temporary name fits the file system."""
    name = os.fsencode(path.name)[: max(1, limit - 48)].decode("utf-8", "ignore")
    return f".{name}.cadquad-"


def _remove_stale(folder: Path, prefix: str) -> None:
    """Remove temporary files of earlier writes of the same target whose process is gone
    (killed with SIGKILL, or whose folder was read-only at the time)."""
    for old in folder.glob(f"{glob_escape(prefix)}*.part"):
        pid_text = old.name[len(prefix) :].split("-", 1)[0]
        if str(old) in _IN_PROGRESS or not pid_text.isdigit():
            continue
        if int(pid_text) != os.getpid() and _alive(int(pid_text)):
            continue
        with contextlib.suppress(OSError):
            old.unlink()


def glob_escape(text: str) -> str:
    """``text`` with the characters that glob patterns interpret escaped."""
    import glob

    return glob.escape(text)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


class _Terminated(BaseException):
    """SIGTERM arrived during a write (raised so that the temporary file is removed)."""


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While writing, turn SIGTERM (if nobody else handles it) into :class:`_Terminated`,
    so that the temporary file can be removed before the process dies of it."""
    previous = None
    if threading.current_thread() is threading.main_thread():
        with contextlib.suppress(ValueError, OSError):
            previous = signal.getsignal(signal.SIGTERM)
    if previous is not signal.SIG_DFL:
        yield  # the program handles SIGTERM itself (or this is not the main thread)
        return

    def handler(signum: int, frame: Any) -> None:
        raise _Terminated

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def atomic_write(path: str | os.PathLike[str], write_to: Callable[[str], None]) -> None:
    """Call ``write_to(tmp)`` for a temporary file beside ``path``, then rename it over
    ``path``; on any failure the temporary file is removed and ``path`` is untouched
    (see the module docstring for what SIGKILL can leave)."""
    path = _as_path(path, "write")
    folder = check_writable(path)
    prefix = _temp_prefix(path, _name_max(folder))
    _remove_stale(folder, prefix)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f"{prefix}{os.getpid()}-", suffix=".part", dir=folder)
    except OSError as exc:
        raise FormatError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    os.close(fd)
    _IN_PROGRESS.add(tmp)
    try:
        with _sigterm_raises():
            write_to(tmp)
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, path)
    except OSError as exc:
        left = _discard(tmp)
        raise FormatError(f"cannot write {str(path)!r}: {exc.strerror or exc}{left}") from None
    except _Terminated:
        _discard(tmp)
        os.kill(os.getpid(), signal.SIGTERM)  # the default action, now that nothing is left: the end
        raise
    except BaseException:
        _discard(tmp)
        raise
    finally:
        _IN_PROGRESS.discard(tmp)


def _discard(tmp: str) -> str:
    """Remove a temporary file; say where it is if that fails."""
    try:
        Path(tmp).unlink(missing_ok=True)
    except OSError:
        return f" (the partial file {tmp!r} could not be removed; the next write of this file removes it)"
    return ""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read(path: str | os.PathLike[str], *, format: str | None = None) -> QuadMesh:
    """Read a mesh file into a :class:`~cadquad.QuadMesh` (formats with a reader).

    Raises
    ------
    FormatError
        An unknown format, a missing file, or a file the reader cannot make sense of
        (whatever the reader behind it raised, named in the message).
    """
    path = _as_path(path, "read")
    fmt = _resolve(path, format)
    if fmt.reader is None:
        raise FormatError(f"format {fmt.name} can be written but not read")
    _check_name_length(path, path.parent if path.parent.is_dir() else Path("."), "read")
    if not path.is_file():
        raise FormatError(f"cannot read {str(path)!r}: no such file")
    try:
        return fmt.reader(path)
    except CadquadError:
        raise
    except (Exception, SystemExit) as exc:  # meshio calls exit() on some files: never end the caller
        detail = str(exc) or type(exc).__name__
        raise FormatError(f"cannot read {str(path)!r} as {fmt.name}: {detail}") from None
