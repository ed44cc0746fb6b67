"""Start-up of ``cadquad mesh part.step``: where a user's 14-17 s on a small part went (issue 11).

Each figure is the best of ``--repeats`` fresh processes (wall time, this Python):

* ``import build123d``, what the CLI paid when CAD files were read through build123d
  (it pulls in scikit-learn, ezdxf, svg libraries and more);
* ``import OCP...``, OpenCascade's binding alone, which is all cadquad reads CAD with now;
* ``import cadquad``;
* ``cadquad mesh <part> --size H -o x.inp --no-picture -q`` with this tree's cadquad, and
  with the cadquad of ``--before`` (a git ref, read out with ``git archive`` into a
  temporary folder; default: the commit before the OCP reader). Without git or that ref
  the figure measured when the change was made is printed instead, marked as recorded.

Then one ``python -X importtime`` run of the command shows where its start-up goes, by
top-level package. Run: ``python benchmarks/cli_startup.py [--part l_bracket] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from collections import defaultdict
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The commit before cadquad read CAD through OCP (build123d's import_step then).
BEFORE = "c411ad5^"

#: Measured on the 2-core shared machine the change was made on (load ~3), best of 3:
#: ``cadquad mesh l_bracket --size 4 -o x.inp --no-picture -q`` through build123d.
RECORDED_BEFORE_S = 10.55


def best(runs: dict[str, tuple[list[str], dict[str, str]]], repeats: int, cwd: Path) -> dict[str, float]:
    """Best wall time of each command (name: (argv, environment)). The commands take
    turns, one run each per round, so a machine whose load drifts slows all alike."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, (cmd, env) in runs.items():
            t = time.perf_counter()
            r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
            times[name].append(time.perf_counter() - t)
            if r.returncode != 0:
                raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-500:]}")
    return {name: min(t) for name, t in times.items()}


def old_tree(ref: str, into: Path) -> Path | None:
    """``ref``'s ``cadquad`` package and bundled models, unpacked into ``into``; None if git or the ref is missing."""
    try:
        blob = subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", ref, "cadquad", "models"],
            capture_output=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into


def import_profile(cmd: list[str], env: dict[str, str], cwd: Path) -> dict[str, float]:
    """Seconds of import per top-level package (each module's own time, summed)."""
    r = subprocess.run(
        [sys.executable, "-X", "importtime", *cmd], env=env, cwd=cwd, capture_output=True, text=True
    )
    spent: dict[str, float] = defaultdict(float)
    for line in r.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        own, _cum, name = line[len("import time:") :].split("|")
        top = name.strip().split(".")[0]
        spent[top] += int(own) / 1e6
    return dict(spent)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="l_bracket", help="a bundled CAD part (cadquad models)")
    ap.add_argument("--size", type=float, default=4.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--before", default=BEFORE, help="git ref of the cadquad to compare with")
    args = ap.parse_args(argv)
    py, n = sys.executable, args.repeats
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        mesh = ["-m", "cadquad", "mesh", args.part, "--size", str(args.size), "-o", str(d / "x.inp")]
        mesh += ["--no-picture", "-q"]
        ocp = "import OCP.STEPCAFControl, OCP.BRepAdaptor, OCP.TopExp"
        runs = {
            "python -c 'import build123d'": ([py, "-c", "import build123d"], env),
            f"python -c '{ocp}'": ([py, "-c", ocp], env),
            "python -c 'import cadquad'": ([py, "-c", "import cadquad"], env),
            "python -c 'pass' (the interpreter alone)": ([py, "-c", "pass"], env),
            f"cadquad mesh {args.part} (OCP reader, this tree)": ([py, *mesh], env),
        }
        bd_key, ocp_key, after_key = "python -c 'import build123d'", f"python -c '{ocp}'", list(runs)[-1]
        old = old_tree(args.before, d / "before")
        if old is not None:
            before_key = f"cadquad mesh {args.part} (build123d reader: cadquad of {args.before})"
            runs[before_key] = ([py, *mesh], {**os.environ, "PYTHONPATH": str(old)})
        t = best(runs, n, d)
        if old is None:
            before_key = f"cadquad mesh {args.part} (build123d reader: recorded, {args.before} not available)"
            t[before_key] = RECORDED_BEFORE_S
        print(f"best of {n} fresh processes each, taking turns ({py})\n")
        for what, secs in t.items():
            print(f"  {secs:7.2f} s  {what}")
        print(f"\n  cadquad mesh, before / after: {t[before_key] / t[after_key]:.2f} x")
        print(f"  import build123d / import OCP: {t[bd_key] / t[ocp_key]:.2f} x")
        spent = sorted(import_profile(mesh, env, d).items(), key=lambda kv: -kv[1])
        total = sum(t for _, t in spent)
        print(
            f"\nwhere one run's imports go (-X importtime, own time by top-level package, {total:.2f} s in all):"
        )
        for top, t in spent[:8]:
            print(f"  {t:7.2f} s  {top}")
        print(f"  {sum(t for _, t in spent[8:]):7.2f} s  the other {len(spent) - 8} packages and modules")


if __name__ == "__main__":
    main()
