# Run by tests/test_freecad.py in FreeCAD (freecadcmd) with CADQUAD_KERNELS=numba: the
# compiled smoothing install.sh put in the plugin's venv imports and runs inside FreeCAD's
# own process (its LLVM beside FreeCAD's libraries), and gives the numpy path's points.
import json
import os

import CadQuadFreeCAD  # noqa: F401  (puts the plugin's venv on sys.path)
import numpy as np

import cadquad.kernels.smoothing as smoothing

rng = np.random.default_rng(7)
n = 12
x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
points = np.column_stack([x.ravel(), y.ravel()])
inner = (points[:, 0] > 0) & (points[:, 0] < 1) & (points[:, 1] > 0) & (points[:, 1] < 1)
points[inner] += rng.uniform(-0.3, 0.3, (inner.sum(), 2)) / n
ij = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
quads = np.column_stack([ij, ij + 1, ij + n + 2, ij + n + 1])
compiled, report = smoothing.smooth(points, quads)
os.environ["CADQUAD_KERNELS"] = "numpy"
reference, _ = smoothing.smooth(points, quads)
same = bool(np.array_equal(compiled, reference))
print("CADQUAD-RESULT " + json.dumps({"kernel": report.kernel, "same": same}))
