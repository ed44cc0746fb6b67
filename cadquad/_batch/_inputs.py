"""The inputs of a batch: expanded, named and fingerprinted in the client, before any work.

Every input becomes an :class:`Item`: a unique file-safe ``name`` (the output file's stem
and the manifest's handle for resuming), a ``label`` for people (the manifest's
``input``), what the worker gets (``payload``) and a ``digest`` of its content (part of
the cache key). A bad input raises here, so a batch with a typo does no work at all.
"""

from __future__ import annotations

import functools
import glob
import hashlib
import inspect
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cadquad.errors import FormatError, ParameterError

__all__ = ["Item", "expand", "MESHABLE_SUFFIXES"]

#: File suffixes ``cadquad.mesh`` takes: CAD files (every planar face) and polygon files.
MESHABLE_SUFFIXES = (".step", ".stp", ".brep", ".json", ".geojson")

#: Longest name kept as it is (a longer one is cut and gets a hash of the whole).
_NAME_MAX = 100

_GLOB_CHARS = re.compile(r"[*?\[]")
_UNSAFE = re.compile(r"[^A-Za-z0-9._=+-]+")


@dataclass(frozen=True)
class Item:
    """One input of a batch.

    ``kind`` is ``"file"`` (payload: the absolute path), ``"model"`` (a bundled model's
    name), ``"callable"`` (the callable, called in the worker for the domain),
    ``"shape"`` (a CAD shape as binary BREP, bytes) or ``"domain"`` (a shapely geometry or
    an (N, 2) float64 vertex array, as it is).
    """

    index: int
    name: str
    label: str
    kind: str
    payload: Any
    digest: str


def expand(inputs: Any) -> list[Item]:
    """Expand ``inputs`` (one input, an iterable of them, or a mapping name -> input) into
    named, fingerprinted items, in order; globs are expanded sorted and a file listed more
    than once is kept once (its first place).

    Raises
    ------
    FormatError
        A file that does not exist, a glob that matches nothing, a file cadquad cannot
        mesh (by its suffix), a folder.
    ParameterError
        No inputs, an object that is not an input, a callable that cannot be pickled.
    """
    if isinstance(inputs, Mapping):
        entries = [(str(key), value) for key, value in inputs.items()]
    elif _is_single(inputs):
        entries = [(None, inputs)]
    else:
        try:
            entries = [(None, value) for value in inputs]
        except TypeError:
            raise ParameterError(_not_an_input(0, inputs)) from None
    raw: list[tuple[str, str, str, Any, str]] = []  # base name, label, kind, payload, digest
    seen_files: set[str] = set()
    for position, (given, value) in enumerate(entries):
        for base, label, kind, payload, digest in _resolve(position, given, value):
            if kind == "file":
                real = os.path.realpath(payload)
                if real in seen_files:
                    continue  # the same file through two globs: meshed once
                seen_files.add(real)
            raw.append((base, label, kind, payload, digest))
    if not raw:
        raise ParameterError("no inputs given: pass files, globs, callables or shapes")
    names = _unique([r[0] for r in raw])
    return [Item(i, name, *r[1:]) for i, (name, r) in enumerate(zip(names, raw, strict=True))]


def _is_single(value: Any) -> bool:
    import shapely

    return (
        isinstance(value, (str, os.PathLike, shapely.geometry.base.BaseGeometry))
        or callable(value)
        or _is_shape(value)
    )


def _is_shape(value: Any) -> bool:
    mod = type(value).__module__ or ""
    return mod.startswith(("build123d", "OCP"))


def _resolve(position: int, given: str | None, value: Any) -> list[tuple[str, str, str, Any, str]]:
    import shapely

    if isinstance(value, (str, os.PathLike)):
        return _paths(position, given, os.fspath(value))
    if _is_shape(value):
        brep = _brep_bytes(position, value)
        label = getattr(value, "label", "") or ""
        base = given or label or f"{type(value).__name__}-{position}"
        return [(base, f"{type(value).__name__} {label}".strip(), "shape", brep, _sha(brep))]
    if isinstance(value, shapely.geometry.base.BaseGeometry):
        base = given or f"{value.geom_type}-{position}"
        return [(base, f"shapely {value.geom_type}", "domain", value, _sha(shapely.to_wkb(value)))]
    if callable(value):
        base = given or _callable_name(value) or f"input-{position}"
        return [(base, _callable_label(value), "callable", value, _callable_digest(position, value))]
    vertices = _vertices(value)
    if vertices is not None:
        base = given or f"polygon-{position}"
        digest = _sha(repr(vertices.shape).encode() + vertices.tobytes())
        return [(base, f"polygon of {len(vertices)} vertices", "domain", vertices, digest)]
    raise ParameterError(_not_an_input(position, value))


def _not_an_input(position: int, value: Any) -> str:
    text = repr(value)
    text = text if len(text) <= 60 else text[:57] + "..."
    return (
        f"input {position} ({type(value).__name__} {text}) is not an input: give a file path or glob, "
        "a bundled model name, a callable returning a domain, a build123d shape, a shapely geometry "
        "or an (N, 2) array of polygon vertices"
    )


def _paths(position: int, given: str | None, text: str) -> list[tuple[str, str, str, Any, str]]:
    from cadquad import models

    if os.path.isdir(text):
        raise FormatError(
            f"input {text!r} is a folder: give the files, or a glob such as {text + '/*.step'!r}"
        )
    if os.path.isfile(text):
        return [_file(given, text)]
    if _GLOB_CHARS.search(text):
        matches = sorted(m for m in glob.glob(text, recursive=True) if os.path.isfile(m))
        if not matches:
            raise FormatError(f"no file matches {text!r}")
        if given is not None and len(matches) > 1:
            raise ParameterError(
                f"input {given!r} is the glob {text!r}, which matches {len(matches)} files; one name "
                "cannot name them all: list the glob without a name"
            )
        return [_file(given, m) for m in matches]
    if text in models.names() or text in models.cad_names():
        # Bundled with this version of cadquad, which is part of every key.
        return [(given or text, text, "model", text, _sha(text.encode()))]
    raise FormatError(
        f"no such file or bundled model: {text!r} (bundled: see 'cadquad models'; files: "
        f"{', '.join(MESHABLE_SUFFIXES)})"
    )


def _file(given: str | None, path: str) -> tuple[str, str, str, Any, str]:
    suffix = Path(path).suffix.lower()
    if suffix not in MESHABLE_SUFFIXES:
        raise FormatError(
            f"cannot mesh {path!r}: inputs are CAD files (.step, .stp, .brep) or polygon files "
            f"(.json, .geojson), not {suffix or 'files without a suffix'}"
        )
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                digest.update(chunk)
    except OSError as exc:
        raise FormatError(f"cannot read {path!r}: {exc.strerror or exc}") from None
    # The suffix is part of the content: it decides how the bytes are read.
    digest.update(suffix.encode())
    return (given or Path(path).stem, path, "file", os.path.abspath(path), digest.hexdigest())


def _vertices(value: Any) -> Any:
    import numpy as np

    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < 3:
        return None
    return np.ascontiguousarray(a)


def _brep_bytes(position: int, shape: Any) -> bytes:
    """A CAD shape as OpenCascade's binary BREP: shapes do not pickle after booleans (their
    history objects), and the text BREP rounds coordinates enough to change a mesh; the
    binary form keeps every double, so the worker meshes exactly this shape."""
    import tempfile

    from cadquad._batch._need import need

    BinTools = need("OCP.BinTools", "cad", "a CAD shape input").BinTools
    wrapped = getattr(shape, "wrapped", shape)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "shape.bbrep")
        if wrapped is None or not BinTools.Write_s(wrapped, path):
            raise ParameterError(
                f"input {position} ({type(shape).__name__}): the shape cannot be written as BREP"
            )
        with open(path, "rb") as f:
            return f.read()


def _callable_name(value: Any) -> str | None:
    """A callable's stable name: its ``name`` attribute, or for a ``functools.partial``
    the function's name and its arguments, or the function's own name (not a lambda's)."""
    name = getattr(value, "name", None)
    if isinstance(name, str) and name:
        return name
    if isinstance(value, functools.partial):
        base = _callable_name(value.func) or "input"
        args = [_arg(a) for a in value.args] + [f"{k}={_arg(v)}" for k, v in value.keywords.items()]
        return "-".join([base, *args])
    own = getattr(value, "__name__", None)
    if isinstance(own, str) and own.isidentifier():  # not "<lambda>"
        return own
    return None


def _arg(value: Any) -> str:
    if isinstance(value, float):
        return format(value, "g")
    if isinstance(value, (int, str)):
        return str(value)
    return repr(value)


def _callable_label(value: Any) -> str:
    func = value.func if isinstance(value, functools.partial) else value
    where = getattr(func, "__module__", None) or ""
    what = getattr(func, "__qualname__", None) or type(func).__name__
    text = f"{where}.{what}" if where else what
    if isinstance(value, functools.partial):
        args = [repr(a) for a in value.args] + [f"{k}={v!r}" for k, v in value.keywords.items()]
        text += f"({', '.join(args)})"
    return text


def _callable_digest(position: int, value: Any) -> str:
    """Its pickled form (what the workers get: code, closure values, partial arguments)
    plus its source text, since a function importable from a module pickles as its name
    only."""
    from cadquad._batch._need import need

    cloudpickle = need("cloudpickle", "batch", "a callable input")
    try:
        data = cloudpickle.dumps(value)
    except Exception as exc:
        raise ParameterError(
            f"input {position} ({_callable_label(value)}): the callable cannot be pickled for the "
            f"workers: {type(exc).__name__}: {exc}"
        ) from None
    func = value.func if isinstance(value, functools.partial) else value
    try:
        source = inspect.getsource(func if inspect.isroutine(func) else type(func))
    except (OSError, TypeError):
        source = ""
    return _sha(data + source.encode())


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _unique(bases: list[str]) -> list[str]:
    """File-safe names, unique also where the file system ignores case: a repeated name
    gets ``-2``, ``-3``, ... in input order."""
    out: list[str] = []
    taken: set[str] = set()
    for position, base in enumerate(bases):
        name = _safe(base) or f"input-{position}"
        candidate, k = name, 1
        while candidate.casefold() in taken:
            k += 1
            candidate = f"{name}-{k}"
        taken.add(candidate.casefold())
        out.append(candidate)
    return out


def _safe(text: str) -> str:
    name = _UNSAFE.sub("_", text).strip("._")
    if len(name) > _NAME_MAX:
        name = f"{name[: _NAME_MAX - 9]}-{_sha(text.encode())[:8]}"
    return name
