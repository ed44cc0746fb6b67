"""One hash per CAD corpus mesh, to show a speed change leaves the corpus' meshes as they were.

For every part of ``tests/data/corpus`` at ``h = diagonal / 25`` and ``/ 80`` (as
``benchmarks/cad_corpus.py`` sizes them): a SHA-256 of the points, the quads, every point,
edge and cell set (name and members) and the faces meshed and failed; a failing call's
error instead. ``benchmarks/fingerprints.py`` covers the bundled models, not the corpus.

Run from the repository root::

    python benchmarks/corpus_hashes.py -o before.json   # on the old code
    python benchmarks/corpus_hashes.py -o after.json    # on the new code
    python benchmarks/corpus_hashes.py --compare before.json after.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import warnings
from collections.abc import Sequence

import numpy as np
from cad_corpus import corpus_files, describe, nice

import cadquad

DIVISIONS = (25.0, 80.0)


def mesh_hash(m: cadquad.QuadMesh) -> str:
    """SHA-256 of the mesh's points, quads, sets and the faces meshed and failed."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(m.points, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(m.quads, dtype=np.int64).tobytes())
    for kind in ("point_sets", "edge_sets", "cell_sets"):
        for name, members in getattr(m, kind).items():  # a loop over set names
            h.update(f"{kind}:{name}".encode())
            h.update(np.ascontiguousarray(members, dtype=np.int64).tobytes())
    h.update(repr(getattr(m.cad, "faces", None)).encode())
    h.update(repr(getattr(m.cad, "failed", None)).encode())
    return h.hexdigest()


def hashes() -> dict[str, str]:
    out = {}
    warnings.simplefilter("ignore")
    for path in corpus_files(None):
        info = describe(path)
        for d in DIVISIONS:
            key = f"{path.stem}@{d:g}"
            try:
                out[key] = mesh_hash(cadquad.mesh(str(path), size=nice(info.diagonal / d)))
            except Exception as exc:  # recorded: the same error before and after is the same result
                out[key] = f"error {type(exc).__name__}: {exc}"
            print(key, out[key][:16], file=sys.stderr, flush=True)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("-o", "--output", help="write the hashes here (JSON)")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two hash files")
    args = parser.parse_args(argv)
    if args.compare:
        a, b = (json.load(open(p)) for p in args.compare)
        differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
        print(
            f"{len(a)} vs {len(b)} corpus meshes, {len(differ)} differ"
            + (": " + ", ".join(differ) if differ else "")
        )
        return 1 if differ else 0
    out = hashes()
    text = json.dumps(out, indent=1, sort_keys=True)
    if args.output:
        with open(args.output, "w") as fh:
            fh.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
