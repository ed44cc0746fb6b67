"""Which smoothing sweep runs: compiled (numba) or numpy. One rule, read at each call:

- ``CADQUAD_KERNELS`` unset, empty or ``auto``: numba when it imports (``pip install
  'cadquad[fast]'``) and either the smoothing has at least :data:`MIN_QUADS` quads or the
  compiled kernels are already loaded in this process; else numpy;
- ``CADQUAD_KERNELS=numpy``: numpy;
- ``CADQUAD_KERNELS=numba``: numba, or :class:`~cadquad.errors.MissingDependencyError`.

Both give the same points to the bit (``tests/test_kernels_compiled.py``): the numpy path
is the reference, the compiled one (:mod:`cadquad.kernels._sweep_nb`) does its operations
in its order. So the choice changes time, never a mesh; each smoothing's report names the
one that ran (:attr:`cadquad.kernels.smoothing.SmoothReport.kernel`), and :func:`backend`
says which one a call of a given size takes. Why the size: a process pays once to load
the kernels (numba's import and its cached machine code, about 0.7 s of CPU on the shared
2-core machine; about 6 s the first time ever, when numba compiles them), and the sweep
saves about 4 microseconds per quad per call (300k quads: 2.0 s -> 0.8 s), so one call
in a fresh process gains that back from about 100-200k quads on; small meshes (the
command line on a part, the faces of CAD parts) stay in numpy until something large has
loaded the kernels. A numba that is installed but fails to import (or cannot cache its
code) falls back to numpy with a :class:`RuntimeWarning` naming the error, once.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import warnings
from types import ModuleType

from cadquad.errors import MissingDependencyError, ParameterError

__all__ = ["backend", "sweep_kernels", "ENV", "CHOICES", "MIN_QUADS"]

ENV = "CADQUAD_KERNELS"
CHOICES = ("auto", "numpy", "numba")

#: The smallest smoothing (in quads) that loads the compiled kernels under ``auto``.
MIN_QUADS = 100_000

_loaded: dict[str, ModuleType | None] = {}  # each compiled module once imported (None: numba is not there)


def _choice() -> str:
    value = os.environ.get(ENV, "").strip().lower() or "auto"
    if value not in CHOICES:
        raise ParameterError(f"{ENV}={os.environ[ENV]!r} is not one of: {', '.join(CHOICES)}")
    return value


def _import(name: str) -> ModuleType | None:
    if name not in _loaded:
        module = None
        if importlib.util.find_spec("numba") is not None:
            try:
                module = importlib.import_module(f"cadquad.kernels.{name}")
            # Installed but broken (built for another numpy: ImportError), or no folder
            # to cache the machine code in (numba's RuntimeError at decoration).
            except (ImportError, RuntimeError, OSError) as exc:
                warnings.warn(
                    f"numba is installed but cannot be used ({type(exc).__name__}: {exc}); smoothing runs in numpy",
                    RuntimeWarning,
                    stacklevel=4,
                )
        _loaded[name] = module
    return _loaded[name]


def sweep_kernels(quads: int) -> ModuleType | None:
    """The compiled sweep's module for a smoothing of ``quads`` quads, or None for the
    numpy path (see the rule above)."""
    return _kernels("_sweep_nb", quads >= MIN_QUADS)


def worst_kernels(quads: int) -> ModuleType | None:
    """The compiled worst-quad search's module for a search over ``quads`` quads, or None
    for the numpy path (see the rule above)."""
    return _kernels("_worst_nb", quads >= MIN_QUADS)


def _kernels(name: str, large: bool) -> ModuleType | None:
    choice = _choice()
    if choice == "numpy" or (choice == "auto" and not large and not _loaded):
        return None
    module = _import(name)
    if module is None and choice == "numba":
        raise MissingDependencyError(
            f"{ENV}=numba, but numba is not installed or does not import: pip install 'cadquad[fast]'"
        )
    return module


def backend(quads: int = MIN_QUADS) -> str:
    """``"numba"`` or ``"numpy"``: which sweep a smoothing of ``quads`` quads runs now
    (imports numba if the rule picks it).

    Examples
    --------
    >>> backend() in ("numba", "numpy")
    True
    """
    return "numpy" if sweep_kernels(quads) is None else "numba"
