"""The ``cadquad`` command line.

``cadquad mesh [INPUT] [-o OUT] [--divisions N | --size H] [--scheme S]`` meshes a
polygon file or a bundled model (the paper's eight-sided polygon when INPUT is
left out) and writes the mesh and a picture. ``cadquad models`` lists the bundled
models. Errors print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["main"]

PICTURE_SUFFIXES = (".png", ".svg", ".pdf")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not usage + traceback
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _build_parser() -> argparse.ArgumentParser:
    from cadquad import __version__
    from cadquad._decompose import SCHEMES

    parser = _Parser(prog="cadquad", description="Conforming all-quadrilateral meshes of planar polygons.")
    parser.add_argument("--version", action="version", version=f"cadquad {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    m = sub.add_parser(
        "mesh", help="mesh a polygon or a CAD part's planar faces; write the mesh and a picture"
    )
    m.add_argument(
        "input",
        nargs="?",
        metavar="INPUT",
        help="a .json/.geojson polygon file, a .step/.stp/.brep CAD file (every planar face) or a bundled "
        "model or CAD part name, see 'cadquad models' (default: the paper's eight-sided polygon)",
    )
    m.add_argument(
        "-o", "--output", metavar="OUT", help="mesh file to write (default: <model name>.obj here)"
    )
    g = m.add_mutually_exclusive_group()
    g.add_argument("--divisions", "-n", type=int, metavar="N", help="the paper's n: even, >= 2 (default 4)")
    g.add_argument("--size", type=float, metavar="H", help="target element size: no quad edge longer than H")
    m.add_argument(
        "--scheme",
        default=None,
        choices=SCHEMES,
        help="meshing scheme (default: mapped for convex polygons, pieces otherwise)",
    )
    m.add_argument("--no-smooth", action="store_true", help="do not smooth (mapped smooths by default)")
    m.add_argument(
        "--interior-point",
        metavar="P",
        help="'X,Y', or inscribed / centroid / polylabel, or 'paper' for the model file's own point",
    )
    m.add_argument("--numbering", choices=("default", "paper"), default="default")
    m.add_argument(
        "--second-order",
        choices=("quad8", "quad9", "triangle6"),
        help="write second-order elements (Q8, Q9, or the paper's six-node triangles)",
    )
    m.add_argument(
        "--element",
        metavar="NAME",
        help=".inp output: the element (CPS4, CPE4, CAX4, S4, S8, ...; default plane stress for a mesh in the "
        "x-y plane, shells otherwise)",
    )
    m.add_argument(
        "--dialect",
        choices=("calculix", "abaqus"),
        help=".inp output: the solver that reads the deck (default calculix; decides the shell names)",
    )
    m.add_argument(
        "--rcm", action="store_true", help="renumber nodes (reverse Cuthill-McKee) and report the bandwidth"
    )
    m.add_argument("--picture", metavar="PATH", help="picture file (default: OUT with .png)")
    m.add_argument("--no-picture", action="store_true", help="write the mesh only")
    m.add_argument("--quiet", "-q", action="store_true", help="print nothing on success")
    m.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show the stages of long work on stderr (default: when stderr is a terminal)",
    )
    m.add_argument(
        "--strict", action="store_true", help="CAD input: refuse non-planar faces (default: skip them)"
    )
    m.add_argument(
        "--tolerance",
        type=float,
        metavar="T",
        help="CAD input: chord tolerance on curved edges (default size/50)",
    )

    sub.add_parser("models", help="list the bundled models")
    sub.add_parser("formats", help="list the file formats cadquad writes and reads")
    from cadquad import _cli_batch, _cli_quality

    _cli_quality.add_parser(sub)
    _cli_batch.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    from cadquad.errors import CadquadError

    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        if args.command == "models":
            return _models()
        if args.command == "formats":
            return _formats()
        if args.command == "quality":
            from cadquad import _cli_quality

            return _cli_quality.run(args)
        if args.command == "batch":
            from cadquad import _cli_batch

            return _cli_batch.run(args)
        return _mesh(args)
    except CadquadError as exc:
        print(f"cadquad: error: {exc}".replace("\n", " "), file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        print(f"cadquad: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cadquad: interrupted", file=sys.stderr)
        return 130
    except MemoryError as exc:  # an allocation no estimate foresaw: still one line
        print(f"cadquad: error: out of memory: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: one line, and the traceback on request
        import os

        if os.environ.get("CADQUAD_TRACEBACK"):
            raise
        print(
            f"cadquad: internal error (please report it): {type(exc).__name__}: {exc} "
            "(set CADQUAD_TRACEBACK=1 to see where)".replace("\n", " "),
            file=sys.stderr,
        )
        return 1


def _progress_wanted(args: argparse.Namespace) -> bool:
    if args.progress is not None:
        return bool(args.progress)
    return not args.quiet and sys.stderr.isatty()


def _models() -> int:
    from cadquad import models

    for name in models.names():
        if name in models.ALIASES:
            print(f"{name:34s} alias of {models.ALIASES[name]}")
        else:
            print(f"{name:34s} {models.load(name).description}")
    for name in models.cad_names():
        print(f"{name:34s} CAD part (STEP): {models.cad_description(name)}")
    return 0


def _formats() -> int:
    from cadquad.formats import known_formats

    for f in known_formats().values():
        modes = ("write" if f.writer else "") + (" read" if f.reader else "")
        order = "linear + second order" if f.max_order >= 2 else "linear"
        print(f"{f.name:8s} {' '.join(f.extensions):14s} {modes.strip():11s} {order:22s} {f.description}")
    return 0


def _interior(text: str | None, meta: dict[str, Any]) -> Any:
    from cadquad.errors import ParameterError

    if text is None:
        return None
    if text == "paper":
        if "interior_point" not in meta:
            raise ParameterError("--interior-point paper: the input has no interior point of its own")
        return meta["interior_point"]
    if "," in text:
        try:
            x, y = (float(s) for s in text.split(","))
        except ValueError:
            raise ParameterError(f"--interior-point expects X,Y or a method name, got {text!r}") from None
        return (x, y)
    return text


def resolve_source(source: str) -> tuple[Any, str, dict[str, Any]]:
    """What ``cadquad.mesh`` gets for a command-line INPUT, its name, and its metadata: a
    CAD file as its path, a convex polygon as a validated domain, a concave one as its
    vertices (``mesh`` then takes it, or says which schemes cannot)."""
    import shapely

    from cadquad._api import _is_cad, _vertices_of
    from cadquad._domain import as_domain
    from cadquad.errors import DomainError, NonConvexError

    if _is_cad(source):  # a STEP / BREP file: every planar face
        return source, Path(str(source)).stem, {}
    try:
        dom = as_domain(source)
    except NonConvexError:
        return _vertices_of(source), Path(str(source)).stem, {}
    except DomainError:  # a GeoJSON polygon with holes or parts: the general schemes take it
        raw = _vertices_of(source)
        if isinstance(raw, shapely.geometry.base.BaseGeometry):
            return raw, Path(str(source)).stem, {}
        raise
    return dom, dom.name or Path(str(source)).stem, dom.metadata


def _mesh(args: argparse.Namespace) -> int:
    from cadquad import models
    from cadquad._api import _is_cad, mesh
    from cadquad.errors import ParameterError

    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    if args.picture and Path(args.picture).suffix.lower() not in PICTURE_SUFFIXES:
        suffix = Path(args.picture).suffix
        raise ParameterError(  # checked before meshing: nothing is written
            f"--picture {args.picture}: a picture is a {', '.join(PICTURE_SUFFIXES[:-1])} or "
            f"{PICTURE_SUFFIXES[-1]} file, not {repr(suffix) if suffix else 'one without an extension'}; "
            "write the mesh itself with -o"
        )
    source = args.input if args.input is not None else models.DEFAULT
    domain, name, metadata = resolve_source(source)
    out = Path(args.output) if args.output else Path(f"{name}.obj")
    deck = {k: v for k, v in (("element", args.element), ("dialect", args.dialect)) if v is not None}
    if deck and out.suffix.lower() != ".inp":
        from cadquad.errors import ParameterError

        given = " and ".join(f"--{k}" for k in deck)
        raise ParameterError(
            f"{given} only apply to .inp output (CalculiX / Abaqus), not to {str(out)!r}; write -o NAME.inp"
        )

    t0 = time.perf_counter()
    extra = {}
    if _is_cad(source):
        extra = {"strict": args.strict, "tolerance": args.tolerance}
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = mesh(
            domain,
            divisions=args.divisions,
            size=args.size,
            scheme=args.scheme,
            smooth=False if args.no_smooth else None,
            interior_point=_interior(args.interior_point, metadata),
            numbering=args.numbering,
            progress=_progress_wanted(args),
            **extra,
        )
    for w in caught:  # e.g. the non-planar faces of a CAD part, skipped
        print(f"cadquad: warning: {w.message}", file=sys.stderr)
    t_mesh = time.perf_counter() - t0
    notes = []
    if args.second_order:
        m = m.second_order(args.second_order)
        notes.append(f"{args.second_order} elements, {len(m.points)} nodes")
    if args.rcm:
        before = m.bandwidth
        m = m.renumbered()
        notes.append(f"bandwidth {before} -> {m.bandwidth} (reverse Cuthill-McKee)")
    big = len(m.quads) > 200_000
    if big:
        say(f"meshed {len(m.quads):,} quads in {t_mesh:.2f} s; writing {out} ...")
    written = []
    if out.suffix.lower() not in PICTURE_SUFFIXES:
        m.write(out, **deck)
        written.append(str(out))
    picture = None
    if args.picture:
        picture = Path(args.picture)
    elif out.suffix.lower() in PICTURE_SUFFIXES:
        picture = out
    elif not args.no_picture:
        picture = out.with_suffix(".png")
    if picture is not None:
        if big:
            say(f"drawing {picture} ...")
        m.write(picture)
        written.append(str(picture))
    if not args.quiet:
        ip = (
            ""
            if m.interior_point is None
            else f", interior point ({m.interior_point[0]:.6g}, {m.interior_point[1]:.6g})"
        )
        how = [f"scheme {m.scheme}"]
        if m.divisions:
            how.append(f"n = {m.divisions}")
        if args.size:
            how.append(f"size {args.size:g}")
        if m.subregions:
            how.append(f"{len(m.subregions)} subregion{'s' if len(m.subregions) != 1 else ''}")
        if m.smoothing is not None:
            how.append(f"smoothed: min scaled Jacobian {m.smoothing.min_sj_after:.3f}")
        print(
            f"{name}: {len(m.quads)} quads, {len(m.points)} nodes ({', '.join(how)}{ip}) "
            f"in {t_mesh * 1e3:.1f} ms -> {', '.join(written)}"
        )
        for note in notes:
            print(f"  {note}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
