"""Regenerate every part of the corpus: run each ``<name>.py`` here (not ``_*.py``, not this one).

Each script writes its ``<name>.step`` (``slit_face`` its ``.brep``) next to itself with a
fixed timestamp, so regenerating gives byte-identical files. Run from anywhere::

    python tests/data/corpus/make_all.py            # all parts
    python tests/data/corpus/make_all.py qfn16 sot23  # some
"""

from __future__ import annotations

import subprocess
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
    for path in todo:
        # One process per script: OpenCascade's STEP writer numbers assembly links with a
        # counter that lives as long as the process, so a file would depend on which parts
        # were written before it.
        r = subprocess.run([sys.executable, str(path)], cwd=HERE)
        if r.returncode:
            print(f"{path.name} failed (exit status {r.returncode})", file=sys.stderr)
            return 1
        print(path.stem)
    return 0


if __name__ == "__main__":
    sys.exit(main())
