"""``cadquad mesh``: mesh a polygon or a CAD part's planar faces; write the mesh and a picture.

``cadquad mesh [INPUT] [-o OUT] [--divisions N | --size H] [--scheme S]`` meshes a
polygon file, a CAD file or a bundled model (the paper's eight-sided polygon when INPUT
is left out) and writes the mesh and a picture. Errors are raised as
:class:`~cadquad.errors.CadquadError` for :func:`cadquad.cli.main` to print as one line.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run", "PICTURE_SUFFIXES"]

PICTURE_SUFFIXES = (".png", ".svg", ".pdf")


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``mesh`` subcommand to ``sub`` (from ``add_subparsers``); return its parser."""
    from cadquad.schemes import SCHEMES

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
    g.add_argument(
        "--divisions",
        "-n",
        type=int,
        metavar="N",
        help="the paper's n: even, >= 2 (default 8 for the mapped scheme, 4 for the paper's)",
    )
    g.add_argument("--size", type=float, metavar="H", help="target element size: no quad edge longer than H")
    m.add_argument(
        "--refine-near",
        metavar="X,Y[,X,Y...]",
        help="refine near these points (graded sizes, meshed by pieces; X,Y,Z for a CAD part); with --refine-size",
    )
    m.add_argument(
        "--refine-near-edges",
        metavar="J[,K...]",
        help="CAD input: refine near these edges (edge_J, as the mesh's sets name them); with --refine-size",
    )
    m.add_argument(
        "--refine-near-faces",
        metavar="I[,J...]",
        help="CAD input: refine near these faces (face_I, curved ones too: a hole's wall); with --refine-size",
    )
    m.add_argument("--refine-size", type=float, metavar="S", help="the element size at --refine-near")
    m.add_argument(
        "--growth", type=float, metavar="G", help="neighbour size ratio away from --refine-near (default 1.2)"
    )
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
    m.add_argument(
        "--conform",
        action="store_true",
        help="CAD input: imprint touching solids so they share nodes (default: each solid on its own)",
    )
    m.add_argument(
        "--layers",
        type=int,
        default=0,
        metavar="K",
        help="rows of quads along every boundary loop where the pieces mesh (default 0)",
    )

    return m


def _progress_wanted(args: argparse.Namespace) -> bool:
    if args.progress is not None:
        return bool(args.progress)
    return not args.quiet and sys.stderr.isatty()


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


_NEAR = ("--refine-near", "--refine-near-edges", "--refine-near-faces")


def _graded_size(args: argparse.Namespace, domain: Any, cad: bool) -> Any:
    """``--size``, or with ``--refine-near`` (points) or, for a CAD part, ``--refine-near-edges``
    / ``--refine-near-faces`` (its edges and faces by index): ``[size, Refine(...)]``."""
    from cadquad.domains.sizing import DEFAULT_GROWTH, Refine
    from cadquad.errors import ParameterError

    given = [args.refine_near, args.refine_near_edges, args.refine_near_faces]
    if all(v is None for v in given) and args.refine_size is None:
        if args.growth is not None:
            raise ParameterError(
                "--growth grades sizes away from --refine-near: give --refine-near and --refine-size"
            )
        return args.size
    if all(v is None for v in given) or args.refine_size is None:
        raise ParameterError(
            "--refine-near (or --refine-near-edges / --refine-near-faces) and --refine-size go together: give both"
        )
    if args.divisions is not None:
        raise ParameterError("--refine-near grades sizes: give --size (the size elsewhere), not --divisions")
    near: list[Any] = []
    if args.refine_near is not None:
        dim, what = (3, "triples X,Y,Z for a CAD part") if cad else (2, "pairs X,Y")
        try:
            xy = [float(v) for v in args.refine_near.split(",")]
        except ValueError:
            raise ParameterError(f"--refine-near {args.refine_near!r}: give numbers X,Y[,X,Y...]") from None
        if len(xy) < dim or len(xy) % dim:
            raise ParameterError(f"--refine-near {args.refine_near!r}: give {what} (got {len(xy)} numbers)")
        near.append([xy[i : i + dim] for i in range(0, len(xy), dim)])
    picks = [(f, t) for f, t in zip(_NEAR[1:], given[1:], strict=True) if t is not None]
    if picks and not cad:
        raise ParameterError(
            f"{picks[0][0]} names a CAD part's {picks[0][0].rsplit('-', 1)[1]}; this input is a polygon: "
            "give points with --refine-near X,Y"
        )
    if picks:
        near += _cad_features(domain, picks)
    growth = DEFAULT_GROWTH if args.growth is None else args.growth
    refine = Refine(near=near[0] if len(near) == 1 else near, size=args.refine_size, growth=growth)
    return [refine] if args.size is None else [args.size, refine]


def _cad_features(domain: Any, picks: list[tuple[str, str]]) -> list[Any]:
    """The CAD part's edges and faces named by index (``edge_J``, ``face_I``: build123d's
    order, as the mesh's sets), as build123d shapes for :class:`~cadquad.domains.sizing.Refine`."""
    from cadquad._base.optional import require
    from cadquad.cad import load_shape
    from cadquad.domains.classify import cad_model
    from cadquad.errors import ParameterError

    bd = require("build123d", "refining near a CAD part's edges or faces")
    shape = bd.Shape.cast(load_shape(cad_model(domain) or domain))
    out = []
    for flag, text in picks:  # a loop over the two options
        kind = flag.rsplit("-", 1)[1]
        items = list(shape.edges() if kind == "edges" else shape.faces())
        try:
            wanted = [int(v) for v in text.split(",")]
        except ValueError:
            raise ParameterError(
                f"{flag} {text!r}: give {kind[:-1]} indices J[,K...] (whole numbers)"
            ) from None
        bad = [j for j in wanted if not 0 <= j < len(items)]
        if bad:
            raise ParameterError(
                f"{flag} {bad[0]}: the part has {len(items)} {kind} ({kind[:-1]}_0 to {kind[:-1]}_{len(items) - 1})"
            )
        out += [items[j] for j in wanted]
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``cadquad mesh`` with parsed ``args``; return the exit status (0)."""
    from cadquad import models
    from cadquad.api import mesh
    from cadquad.domains.classify import is_cad, resolve_source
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

    size = _graded_size(args, domain, is_cad(source))
    t0 = time.perf_counter()
    # Given for a polygon too, so that the API refuses them rather than the CLI dropping them.
    extra = {"strict": args.strict, "tolerance": args.tolerance}
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = mesh(
            domain,
            divisions=args.divisions,
            size=size,
            scheme=args.scheme,
            smooth=False if args.no_smooth else None,
            interior_point=_interior(args.interior_point, metadata),
            numbering=args.numbering,
            progress=_progress_wanted(args),
            conform=args.conform,  # refused for a polygon, not ignored
            layers=args.layers,
            **extra,
        )
    for w in caught:  # e.g. the non-planar faces of a CAD part, skipped
        print(f"cadquad: warning: {w.message}", file=sys.stderr)
    t_mesh = time.perf_counter() - t0
    # What the mesh's provenance records, shown: a scheme given way, rows cut short, a slit
    # meshed as a crack (its nodes doubled: a user writing a deck must know).
    notes = [f"fallback: {f}" for f in m.info.fallbacks] + [f"crack: {c}" for c in m.info.cracks]
    notes += [f"decision: {d}" for d in m.info.decisions]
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
        k = len(m.subregions)
        if m.info.layout:  # the mapped scheme's patches, and which layout
            how.append(f"layout {m.info.layout}, {k} patch{'es' if k != 1 else ''}")
        elif k:
            how.append(f"{k} subregion{'s' if k != 1 else ''}")
        if m.smoothing is not None:
            how.append(f"smoothed: min scaled Jacobian {m.smoothing.min_sj_after:.3f}")
        print(
            f"{name}: {len(m.quads)} quads, {len(m.points)} nodes ({', '.join(how)}{ip}) "
            f"in {t_mesh * 1e3:.1f} ms -> {', '.join(written)}"
        )
        for note in notes:
            print(f"  {note}")
    return 0
