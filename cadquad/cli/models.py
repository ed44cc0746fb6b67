"""``cadquad models``: list the bundled models and CAD parts."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``models`` subcommand to ``sub``; return its parser."""
    return sub.add_parser("models", help="list the bundled models")


def run(args: argparse.Namespace | None = None) -> int:
    """Print one line per bundled model and CAD part; return 0."""
    from cadquad import models

    for name in models.names():
        if name in models.ALIASES:
            print(f"{name:34s} alias of {models.ALIASES[name]}")
        else:
            print(f"{name:34s} {models.load(name).description}")
    for name in models.cad_names():
        print(f"{name:34s} CAD part (STEP): {models.cad_description(name)}")
    return 0
