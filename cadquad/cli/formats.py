"""``cadquad formats``: list the file formats cadquad writes and reads."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``formats`` subcommand to ``sub``; return its parser."""
    return sub.add_parser("formats", help="list the file formats cadquad writes and reads")


def run(args: argparse.Namespace | None = None) -> int:
    """Print one line per format (name, extensions, read/write, order, description); return 0."""
    from cadquad.formats import known_formats

    for f in known_formats().values():
        modes = ("write" if f.writer else "") + (" read" if f.reader else "")
        order = "linear + second order" if f.max_order >= 2 else "linear"
        print(f"{f.name:8s} {' '.join(f.extensions):14s} {modes.strip():11s} {order:22s} {f.description}")
    return 0
