"""The ``cadquad`` command line: :func:`main`, one module per subcommand (as meshio's ``_cli``).

- ``cadquad mesh`` (:mod:`cadquad.cli.mesh`): mesh a polygon or a CAD part, write it;
- ``cadquad quality`` (:mod:`cadquad.cli.quality`): the element-quality table of a mesh;
- ``cadquad models`` (:mod:`cadquad.cli.models`): the bundled models;
- ``cadquad formats`` (:mod:`cadquad.cli.formats`): the file formats;
- ``cadquad batch`` (:mod:`cadquad.cli.batch`): many inputs on Dask, a manifest, resumable.

Errors print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

__all__ = ["main"]

#: The subcommands, in the order ``cadquad --help`` lists them.
COMMANDS = ("mesh", "models", "formats", "quality", "batch")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not usage + traceback
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _commands() -> dict:
    from cadquad.cli import batch, formats, mesh, models, quality

    return {"mesh": mesh, "models": models, "formats": formats, "quality": quality, "batch": batch}


def _build_parser() -> argparse.ArgumentParser:
    from cadquad._base.version import __version__

    parser = _Parser(prog="cadquad", description="Conforming all-quadrilateral meshes of planar polygons.")
    parser.add_argument("--version", action="version", version=f"cadquad {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands = _commands()
    for name in COMMANDS:  # a loop over subcommands
        commands[name].add_parser(sub)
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
        return _commands()[args.command].run(args)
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
