"""``cadquad quality``: the element-quality table of a mesh, and optionally its picture.

``cadquad quality INPUT [--divisions N | --size H] [--scheme S] [--metric M] [--picture PATH]``

INPUT is a mesh file that cadquad reads (``.obj``, ``.msh``, ``.vtu``, ...), or a
polygon file / bundled model name, which is meshed first with the given options.
The command prints one row per metric (min, mean, 1st and 5th percentile,
median, max, and how many quads lie outside the acceptable range); with
``--picture`` it also draws the mesh coloured by ``--metric`` beside the
metric's histogram. Errors are raised as :class:`~cadquad.errors.CadquadError`
for the caller (``cadquad.cli``) to print as one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run", "PICTURE_SUFFIXES"]

#: Picture formats ``--picture`` writes (matplotlib backends without a display).
PICTURE_SUFFIXES = (".png", ".svg", ".pdf")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``quality`` subcommand to ``subparsers`` (from ``add_subparsers``); return its parser.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(prog="cadquad")
    >>> p = add_parser(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["quality", "six_sided", "-n", "4", "--metric", "skew"])
    >>> args.input, args.divisions, args.metric
    ('six_sided', 4, 'skew')
    """
    from cadquad.quality import METRICS
    from cadquad.schemes import SCHEMES

    p = subparsers.add_parser(
        "quality",
        help="element quality of a mesh file, or of a polygon meshed on the fly",
        description=(
            "Print the element quality (Verdict's quad metrics) of a mesh file, or of a polygon "
            "file / bundled model meshed with the given options, and optionally draw it."
        ),
    )
    p.add_argument(
        "input",
        metavar="INPUT",
        help="a mesh file (.obj, .msh, .vtu, ...), a .json/.geojson polygon file or a bundled model name",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--divisions", "-n", type=int, metavar="N", help="the paper's n for polygon input (default 4)"
    )
    g.add_argument("--size", type=float, metavar="H", help="target element size for polygon input")
    p.add_argument("--scheme", default=None, choices=SCHEMES, help="decomposition scheme for polygon input")
    p.add_argument(
        "--metric",
        "-m",
        default="scaled_jacobian",
        metavar="M",
        help=f"metric to draw with --picture: {', '.join(METRICS)} (default scaled_jacobian)",
    )
    p.add_argument("--picture", metavar="PATH", help="write a picture (.png, .svg or .pdf) of --metric")
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``cadquad quality`` with parsed ``args``; print the table and return 0.

    Raises
    ------
    CadquadError
        Bad input, options or output path; the message is one line's worth.
    """
    from cadquad.quality import check_metric, format_summary, quality

    metric = check_metric(getattr(args, "metric", None) or "scaled_jacobian")
    picture = Path(args.picture) if getattr(args, "picture", None) else None
    if picture is not None:
        _check_picture_path(picture)
    mesh, name = _load(args)
    q = quality(mesh)
    print(f"{name}: {len(mesh.quads)} quads, {len(mesh.points)} nodes")
    print(format_summary(q))
    out = int(q.outside_any().sum())
    share = 100 * out / len(q) if len(q) else 0.0
    print(f"outside any acceptable range: {out} of {len(q)} quads ({share:.1f}%)")
    if picture is not None:
        _write_picture(mesh, q, metric, picture)
        print(f"picture of {metric} -> {picture}")
    return 0


def _is_mesh_file(source: str) -> bool:
    from cadquad.formats import known_formats

    suffix = Path(source).suffix.lower()
    return any(suffix in f.extensions and f.reader is not None for f in known_formats().values())


def _load(args: argparse.Namespace) -> tuple[Any, str]:
    from cadquad.errors import ParameterError
    from cadquad.formats import read

    source = str(args.input)
    divisions, size, scheme = (getattr(args, k, None) for k in ("divisions", "size", "scheme"))
    if _is_mesh_file(source):
        given = [
            flag
            for flag, value in (("--divisions", divisions), ("--size", size), ("--scheme", scheme))
            if value is not None
        ]
        if given:
            raise ParameterError(
                f"{', '.join(given)}: for polygon input only; {source!r} is a mesh file, measured as it is"
            )
        return read(source), Path(source).stem

    import warnings

    from cadquad.api import mesh
    from cadquad.domains.classify import resolve_source

    domain, name, _meta = resolve_source(source)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = mesh(domain, divisions=divisions, size=size, scheme=scheme)
    for w in caught:  # e.g. the non-planar faces of a CAD part, skipped
        print(f"cadquad: warning: {w.message}", file=sys.stderr)
    return m, name


def _check_picture_path(path: Path) -> None:
    from cadquad.errors import FormatError

    if path.suffix.lower() not in PICTURE_SUFFIXES:
        raise FormatError(
            f"--picture {str(path)!r}: pictures are {', '.join(PICTURE_SUFFIXES)}, got {path.suffix or '(none)'!r}"
        )
    from cadquad.formats import check_writable

    check_writable(path)  # say so before the (slow) drawing


def _write_picture(mesh: Any, q: Any, metric: str, path: Path) -> None:
    """Draw and save atomically: a failed draw leaves no half-written file."""
    from cadquad.formats import atomic_write
    from cadquad.plot.quality import quality_figure

    big = len(mesh.quads) > 200_000
    if big:
        print(f"drawing {len(mesh.quads):,} quads into {path} ...", file=sys.stderr)
    fig = quality_figure(mesh, metric, quality_values=q)
    atomic_write(
        path, lambda tmp: fig.savefig(tmp, format=path.suffix.lower().lstrip("."), dpi=110 if big else 150)
    )
