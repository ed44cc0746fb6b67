"""Regenerate every part of the corpus: run each ``<name>.py`` here (not ``_*.py``, not this one).

Each script writes its ``<name>.step`` (``slit_face`` its ``.brep``) next to itself with a
fixed timestamp, so regenerating gives byte-identical files. Run from anywhere::

    python tests/data/corpus/make_all.py            # all parts
    python tests/data/corpus/make_all.py qfn16 sot23  # some
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def scripts() -> list[Path]:
    """The part scripts, in name order."""
    return sorted(
        p
        for p in HERE.glob("*.py")
        if not p.name.startswith("_") and p.name not in {"make_all.py", "conftest.py"}
    )


def main(argv: list[str] | None = None) -> int:
    names = sys.argv[1:] if argv is None else argv
    todo = scripts() if not names else [HERE / f"{n.removesuffix('.py')}.py" for n in names]
    missing = [p.name for p in todo if not p.is_file()]
    if missing:
        print(f"no such part script: {', '.join(missing)}", file=sys.stderr)
        return 2
    sys.path.insert(0, str(HERE))  # the scripts import _corpus
    for path in todo:
        runpy.run_path(str(path), run_name="__main__")
        print(path.stem)
    return 0


if __name__ == "__main__":
    sys.exit(main())
