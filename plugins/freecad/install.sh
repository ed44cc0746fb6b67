#!/usr/bin/env bash
# Install the cadquad workbench into FreeCAD (0.20 and later; tested with Debian 12's 0.20.2).
#
#   plugins/freecad/install.sh [--venv DIR] [--editable] [--no-fast]
#
# 1. Makes cadquad and shapely importable from FreeCAD's own Python. FreeCAD runs the
#    system Python (Debian: python3.11 with Debian's numpy 1.24 and scipy 1.10, no
#    shapely), so this makes a venv over it (--system-site-packages) and installs
#    cadquad and shapely there, with numpy pinned to the system's version so that
#    nothing replaces the numpy FreeCAD was built with. Default venv:
#    ~/.local/share/cadquad/freecad-venv (or $CADQUAD_FREECAD_VENV).
#    Also the compiled smoothing (cadquad[fast]: numba), in the release built for that
#    numpy, checked by one compiled smoothing; where none fits, or with --no-fast,
#    smoothing runs in numpy (the same meshes, slower on large ones).
# 2. Writes that venv's site-packages folder to <FreeCAD user data>/cadquad-site.txt,
#    which the workbench's Init.py reads at start-up.
# 3. Links plugins/freecad/CadQuad into <FreeCAD user data>/Mod, and the macro into
#    FreeCAD's macro folder.
# 4. Checks the result by importing CadQuadFreeCAD in freecadcmd.
#
# FreeCAD's user data folder is what FreeCAD says it is (FREECAD_USER_DATA moves it).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${CADQUAD_FREECAD_VENV:-$HOME/.local/share/cadquad/freecad-venv}"
editable=()
fast=1
while [ $# -gt 0 ]; do
    case "$1" in
        --venv) venv="$2"; shift 2 ;;
        --editable) editable=(-e); shift ;;
        --no-fast) fast=0; shift ;;
        -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
        *) echo "install.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done

fc="$(command -v freecadcmd || command -v FreeCADCmd || true)"
if [ -z "$fc" ]; then
    echo "install.sh: freecadcmd not found; install FreeCAD first (Debian: apt-get install freecad)" >&2
    exit 1
fi
# FreeCAD ignores a FREECAD_USER_DATA folder that does not exist yet.
if [ -n "${FREECAD_USER_DATA:-}" ]; then mkdir -p "$FREECAD_USER_DATA"; fi
# What FreeCAD's Python is: its executable's version, numpy, and the user data folder.
info="$("$fc" -c "import sys, FreeCAD, numpy; print('CADQUAD-INFO', '.'.join(FreeCAD.Version()[:3]), '%d.%d' % sys.version_info[:2], sys.prefix, numpy.__version__, FreeCAD.getUserAppDataDir(), FreeCAD.getUserMacroDir(True))" 2>/dev/null | grep '^CADQUAD-INFO' || true)"
if [ -z "$info" ]; then
    echo "install.sh: $fc could not import numpy; FreeCAD's Python needs numpy (Debian: python3-numpy)" >&2
    exit 1
fi
read -r _ fcver pyver prefix npver userdata macrodir <<<"$info"
userdata="${userdata%/}"; macrodir="${macrodir%/}"
# The interpreter FreeCAD embeds (not whatever python3 is first on PATH, say an active venv's).
python="$prefix/bin/python$pyver"
[ -x "$python" ] || { echo "install.sh: FreeCAD runs Python $pyver from $prefix, but $python is missing" >&2; exit 1; }
echo "FreeCAD $fcver: Python $pyver, numpy $npver; user data $userdata"

# Run again, install.sh updates the venv it made; one that does not work is made afresh.
if ! "$venv/bin/python" -c "import pip, subprocess" >/dev/null 2>&1; then
    "$python" -m venv --clear --system-site-packages "$venv"
fi
constraints="$(mktemp)"
trap 'rm -f "$constraints"' EXIT
echo "numpy==$npver" >"$constraints"
# No dependencies from pip by default: numpy (and scipy, when the system has a
# version cadquad can use) stay the system's, which pip may not see (Debian's are
# not pip-visible to recent pip). shapely 2.0 and 2.1 wheels run on numpy 1.x.
"$venv/bin/python" -m pip install -q --no-deps "shapely>=2.0,<2.2" "${editable[@]}" "$repo"
if ! "$venv/bin/python" -c 'import scipy, sys; v = tuple(map(int, scipy.__version__.split(".")[:2])); sys.exit(v < (1, 9))' 2>/dev/null; then
    "$venv/bin/python" -m pip install -q -c "$constraints" --no-deps "scipy>=1.9,<1.12"
fi
"$venv/bin/python" -c 'import numpy, scipy.spatial, shapely, cadquad; cadquad.mesh([(0, 0), (2, 0), (2, 1), (1, 0.5), (0, 1)], size=0.5)' \
    || { echo "install.sh: cadquad does not run on this Python's numpy $npver" >&2; exit 1; }
# The compiled smoothing: numba and llvmlite pinned to a release for this numpy (no
# dependencies from pip, as above). Checked by one smoothing that must take the numba path
# (its first run compiles the kernels into the venv's cache, about 6 s).
nb=()
if [ "$fast" = 1 ]; then
    case "$npver" in
        1.22.*|1.23.*) nb=("numba==0.58.1" "llvmlite==0.41.1") ;;
        1.24.*|1.25.*|1.26.*|2.0.*|2.1.*|2.2.*) nb=("numba==0.61.2" "llvmlite==0.44.0") ;;
        *) echo "install.sh: no numba release pinned for numpy $npver; smoothing runs in numpy" ;;
    esac
fi
fast_msg="compiled smoothing: off (numpy)"
if [ ${#nb[@]} -gt 0 ]; then
    if "$venv/bin/python" -m pip install -q --no-deps "${nb[@]}" \
        && CADQUAD_KERNELS=numba "$venv/bin/python" -c 'import numpy as np, cadquad.kernels.smoothing as s; _, r = s.smooth(np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1.3, 1.2], [2, 1], [0, 2], [1, 2], [2, 2]], float), np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])); assert r.kernel == "numba", r'; then
        fast_msg="compiled smoothing: ${nb[0]}"
    else
        echo "install.sh: ${nb[0]} does not run here (above); removing it, smoothing runs in numpy" >&2
        "$venv/bin/python" -m pip uninstall -q -y numba llvmlite || true
    fi
fi
site_dir="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"

mkdir -p "$userdata/Mod" "$macrodir"
printf '%s\n' "$site_dir" >"$userdata/cadquad-site.txt"
ln -sfn "$here/CadQuad" "$userdata/Mod/CadQuad"
ln -sf "$here/QuadMeshSelectedFaces.FCMacro" "$macrodir/QuadMeshSelectedFaces.FCMacro"

check="$("$fc" -c "import CadQuadFreeCAD, cadquad, shapely, numpy; print('CADQUAD-OK', cadquad.__version__, shapely.__version__, numpy.__version__)" 2>&1 | grep '^CADQUAD-OK' || true)"
if [ -z "$check" ]; then
    echo "install.sh: FreeCAD still cannot import CadQuadFreeCAD; what it says:" >&2
    "$fc" -c "import CadQuadFreeCAD" >&2 || true
    exit 1
fi
read -r _ cq sh np <<<"$check"
echo "installed: cadquad $cq, shapely $sh (numpy $np) in $venv"
echo "$fast_msg"
echo "workbench: $userdata/Mod/CadQuad -> $here/CadQuad"
echo "macro:     $macrodir/QuadMeshSelectedFaces.FCMacro"
