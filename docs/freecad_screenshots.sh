#!/usr/bin/env bash
# The README's FreeCAD pictures: the workbench's command run in FreeCAD's GUI under
# Xvfb on a plate with holes (the script tests/test_freecad.py runs too).
# Needs FreeCAD, xvfb and the plugin installed (plugins/freecad/install.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
QTWEBENGINE_DISABLE_SANDBOX=1 CADQUAD_SIZE=2.5 CADQUAD_SHOT="$tmp/view.png" \
    CADQUAD_PANEL="$here/freecad_panel.png" CADQUAD_WINDOW="$here/freecad_quadmesh.png" \
    xvfb-run -a -s "-screen 0 1600x1000x24" freecad "$here/../tests/freecad/gui_command.py" >"$tmp/log" 2>&1
cat "$tmp/view.png.json"; echo
