"""Optional imports of the batch runner, with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from cadquad.errors import MissingDependencyError

__all__ = ["need"]


def need(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingDependencyError` naming ``cadquad[extra]``."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"{purpose} needs {module.split('.')[0]}, which is not installed: "
            f"pip install 'cadquad[{extra}]' ({exc})"
        ) from None
