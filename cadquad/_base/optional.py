"""Lazy imports of optional dependencies, with an error that names the extra."""

from __future__ import annotations

import importlib
from types import ModuleType

from cadquad.errors import MissingDependencyError

_EXTRA = {
    "matplotlib": "plot",
    "build123d": "cad",
    "OCP": "cad",  # OpenCascade's binding, installed with build123d
    "trimesh": "export",
    "meshio": "export",
    "scipy": "all",  # a core dependency: only missing from a broken install
    "gmsh": "bench",
}


def require(module: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingDependencyError` naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        extra = _EXTRA.get(top, "all")
        raise MissingDependencyError(
            f"{purpose} needs {top}, which is not installed: pip install 'cadquad[{extra}]' ({exc})"
        ) from None
