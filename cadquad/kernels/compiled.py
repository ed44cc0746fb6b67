"""Which kernels run, compiled (numba) or numpy: the smoothing sweep and the worst-quad search.
One rule, read at each call:

- ``CADQUAD_KERNELS`` unset, empty or ``auto``: numba when it imports (``pip install
  'cadquad[fast]'``) and the compiled kernels are already loaded in this process, or loading
  them pays: a smoothing of at least :data:`MIN_QUADS` quads, or a smoothing (a worst-quad
  search) once this process has spent :data:`LOAD_CPU` seconds of CPU in numpy sweeps (numpy
  worst-quad searches); else numpy;
- ``CADQUAD_KERNELS=numpy``: numpy;
- ``CADQUAD_KERNELS=numba``: numba, or :class:`~cadquad.errors.MissingDependencyError`.

Both give the same points to the bit (``tests/test_kernels_compiled.py``): the numpy path
is the reference, the compiled one (:mod:`cadquad.kernels._sweep_nb`,
:mod:`cadquad.kernels._worst_nb`) does its operations in its order. So the choice changes
time, never a mesh; each smoothing's report names the one that ran
(:attr:`cadquad.kernels.smoothing.SmoothReport.kernel`), and :func:`backend` says which one a
call takes. Why: a process pays once to load the kernels (numba's import, 0.3-0.45 s of CPU
on the shared 2-core machine, and the first kernel's cached machine code, 0.5-0.8 s more, each
further kernel 0.07-0.09 s; about 10 s the first time ever, when numba compiles them). The
sweep saves about 4 microseconds per quad per call (300k quads: 2.0 s -> 0.8 s), so one call
gains the load back from about 100-200k quads on; smaller smoothings (3k quads: 30-55 ms of
numpy sweeps, 8-12 ms compiled) pay it back only many at a time, so they load it once this
process's numpy sweeps have cost as much as loading would. The worst-quad search saves 50-80 ms of its
60-100 ms on a CAD part at 5k quads (300-350 ms at 200k): no one call pays the load, but a
process meshing part after part does, so it loads once the numpy searches have cost it as
much as loading would (then it has lost at most that, however many parts follow). A numba
that is installed but fails to import (or cannot cache its code) falls back to numpy with a
:class:`RuntimeWarning` naming the error, once.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import warnings
from types import ModuleType

from cadquad.errors import MissingDependencyError, ParameterError

__all__ = [
    "backend",
    "sweep_kernels",
    "worst_kernels",
    "numpy_search_time",
    "numpy_sweep_time",
    "ENV",
    "CHOICES",
    "MIN_QUADS",
    "LOAD_CPU",
]

ENV = "CADQUAD_KERNELS"
CHOICES = ("auto", "numpy", "numba")

#: The smallest smoothing (in quads) that loads the compiled kernels under ``auto``.
MIN_QUADS = 100_000

#: The CPU time (s) of numpy sweeps (numpy worst-quad searches) after which ``auto`` loads the
#: compiled kernels: about what loading them costs (numba's import and the cached machine code).
LOAD_CPU = 1.0

_loaded: dict[str, ModuleType] = {}  # each compiled module, once imported
_failed: list[bool] = []  # numba missing or broken: tried once, numpy from then on
_search_cpu = [0.0]  # the CPU time this process has spent in numpy worst-quad searches
_sweep_cpu = [0.0]  # ... and in numpy smoothing sweeps


def _choice() -> str:
    value = os.environ.get(ENV, "").strip().lower() or "auto"
    if value not in CHOICES:
        raise ParameterError(f"{ENV}={os.environ[ENV]!r} is not one of: {', '.join(CHOICES)}")
    return value


def _import(name: str) -> ModuleType | None:
    if name not in _loaded and not _failed:
        if importlib.util.find_spec("numba") is None:
            _failed.append(True)
            return None
        try:
            _loaded[name] = importlib.import_module(f"cadquad.kernels.{name}")
        # Installed but broken (built for another numpy: ImportError), or no folder
        # to cache the machine code in (numba's RuntimeError at decoration).
        except (ImportError, RuntimeError, OSError) as exc:
            _failed.append(True)
            warnings.warn(
                f"numba is installed but cannot be used ({type(exc).__name__}: {exc}); cadquad runs in numpy",
                RuntimeWarning,
                stacklevel=5,
            )
    return _loaded.get(name)


def _kernels(name: str, pays: bool) -> ModuleType | None:
    choice = _choice()
    if choice == "numpy" or (choice == "auto" and not pays and not _loaded):
        return None
    module = _import(name)
    if module is None and choice == "numba":
        raise MissingDependencyError(
            f"{ENV}=numba, but numba is not installed or does not import: pip install 'cadquad[fast]'"
        )
    return module


def sweep_kernels(quads: int) -> ModuleType | None:
    """The compiled sweep's module for a smoothing of ``quads`` quads, or None for the
    numpy path (see the rule above)."""
    return _kernels("_sweep_nb", quads >= MIN_QUADS or _sweep_cpu[0] >= LOAD_CPU)


def worst_kernels() -> ModuleType | None:
    """The compiled worst-quad search's module, or None for the numpy path (see the rule above)."""
    return _kernels("_worst_nb", _search_cpu[0] >= LOAD_CPU)


def numpy_search_time(seconds: float) -> None:
    """Count ``seconds`` of CPU that a numpy worst-quad search just took (see the rule above)."""
    _search_cpu[0] += seconds


def numpy_sweep_time(seconds: float) -> None:
    """Count ``seconds`` of CPU that a smoothing's numpy sweeps just took (see the rule above)."""
    _sweep_cpu[0] += seconds


def backend(quads: int = MIN_QUADS, *, kernel: str = "sweep") -> str:
    """``"numba"`` or ``"numpy"``: which one a smoothing of ``quads`` quads (``kernel="sweep"``)
    or the next worst-quad search (``kernel="worst"``) runs now (imports numba if the rule
    picks it).

    Examples
    --------
    >>> backend() in ("numba", "numpy")
    True
    """
    if kernel not in ("sweep", "worst"):
        raise ParameterError(f"unknown kernel {kernel!r}; choose one of: sweep, worst")
    module = sweep_kernels(quads) if kernel == "sweep" else worst_kernels()
    return "numpy" if module is None else "numba"
