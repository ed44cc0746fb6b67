"""``cadquad batch``: mesh many parts on Dask, one output file per part (``cadquad.batch``).

``cadquad batch INPUT... -o OUT_DIR --size H [--format F] [--workers N] [--scheduler ADDRESS]
[--timeout S] [--scheme S] [--no-resume] [--quiet]``

Exit status: 0 when every input is ok or cached, 1 when any input failed (its row in
``OUT_DIR/manifest.jsonl`` says why), 2 for bad arguments (nothing is meshed then).
Errors are raised as :class:`~cadquad.errors.CadquadError` for the caller
(``cadquad.cli``) to print as one line.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``batch`` subcommand to ``subparsers`` (from ``add_subparsers``); return its parser.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(prog="cadquad")
    >>> p = add_parser(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["batch", "a.step", "b/*.step", "-o", "out", "--size", "2", "-j", "2"])
    >>> args.inputs, args.output, args.size, args.workers, args.format
    (['a.step', 'b/*.step'], 'out', 2.0, 2, 'inp')
    """
    from cadquad.schemes import SCHEMES

    p = subparsers.add_parser(
        "batch",
        help="mesh many CAD or polygon files on Dask workers; one output file each, and a manifest",
        description=(
            "Mesh every INPUT (CAD files .step/.stp/.brep, polygon files .json/.geojson, quoted globs "
            "of them, or bundled model names) on a Dask cluster: a local one by default, or the "
            "scheduler at --scheduler. Each input is written to OUT_DIR/<name>.<ext>, and "
            "OUT_DIR/manifest.jsonl gets one JSON row per input (status ok, failed or cached; quads, "
            "nodes, scaled Jacobian, seconds, error). Run again to resume: inputs whose output is "
            "still valid are not meshed again. Exit status: 0 if every input is ok or cached, 1 if "
            "any input failed, 2 for bad arguments."
        ),
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="files, quoted globs or bundled model names")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT_DIR", help="folder for the meshes and the manifest"
    )
    p.add_argument("--size", type=float, required=True, metavar="H", help="target element size")
    p.add_argument(
        "--format",
        "-f",
        default="inp",
        metavar="F",
        help="output format or extension (default inp; see 'cadquad formats')",
    )
    p.add_argument(
        "--workers", "-j", type=int, metavar="N", help="workers of the local cluster (default: one per core)"
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786)"
    )
    p.add_argument(
        "--timeout",
        type=float,
        metavar="S",
        help="seconds one input may take; past it, it is killed and fails",
    )
    p.add_argument("--scheme", default=None, choices=SCHEMES, help="meshing scheme (default: cadquad mesh's)")
    p.add_argument("--no-resume", action="store_true", help="mesh everything again, even what is still valid")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing")
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``cadquad batch`` with parsed ``args``; return 1 if any input failed, else 0.

    Raises
    ------
    CadquadError
        Bad inputs or options (nothing was meshed); the message is one line's worth.
    """
    from cadquad._batch import batch

    options = {} if args.scheme is None else {"scheme": args.scheme}
    result = batch(
        args.inputs,
        args.output,
        size=args.size,
        format=args.format,
        workers=args.workers,
        scheduler=args.scheduler,
        timeout=args.timeout,
        resume=not args.no_resume,
        quiet=args.quiet,
        **options,
    )
    return 1 if result.counts["failed"] else 0
