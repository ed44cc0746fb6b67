"""Session 27's sweep (``benchmarks/fuzz.py``, seeds 2701-2720): what it found, each tested."""

import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cadquad

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402


@pytest.fixture(scope="module")
def ccx() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        pytest.fail("CalculiX's solver 'ccx' is not on PATH; these tests must run, not skip.")
    return exe


# fuzz case 2623308792: a pocketed part 0.028 across meshed with rows and a Refine; its S4
# deck read back exactly (nodes, elements, sets; normals outward) but ccx stopped in
# gen3dnor. The deck of the same mesh scaled by 30 runs, by 29.6 does not: ccx refuses a
# shell whose Jacobian at a node (an area) is under an absolute 1e-10. The sweep now checks
# that limit exactly instead of leaving out every part under 1e-2 across.
def _solve(m: cadquad.QuadMesh, tmp: Path, exe: str) -> subprocess.CompletedProcess:
    """A cantilever: side_0 held in every degree of freedom, side_2 pulled along y."""
    deck = tmp / "job.inp"
    m.write(deck)
    shell = "*ELEMENT, TYPE=S" in deck.read_text()
    t = float(np.ptp(m.points, axis=0).max()) / 50
    deck.write_text(
        deck.read_text()
        + "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n"
        + f"*{'SHELL' if shell else 'SOLID'} SECTION, ELSET=EALL, MATERIAL=STEEL\n{t:.6g}\n"
        + f"*STEP\n*STATIC\n*BOUNDARY\nN_side_0, 1, {6 if shell else 2}\n*CLOAD\nN_side_2, 2, 1.0\n*END STEP\n"
    )
    return subprocess.run([exe, "-i", "job"], cwd=tmp, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("element", ["quad", "quad8"])
@pytest.mark.parametrize("side", [1.9e-5, 2.1e-5])
@pytest.mark.parametrize("z", [0.0, 1.0])
def test_the_sweep_names_ccx_absolute_shell_jacobian_limit_exactly(ccx, tmp_path, element, side, z):
    """A square meshed 2 x 2, each quad ``side`` long: its Jacobian at a corner is
    side**2 / 4 (the quad8's at a midside node too), 1e-10 at side 2e-5. Lifted to z = 1
    it is written as shells, which ccx refuses exactly where the sweep says; in the x-y
    plane it is written as plane stress, whose normal ccx does not estimate: solved at
    both sizes."""
    m = cadquad.mesh([(0, 0), (2 * side, 0), (2 * side, 2 * side), (0, 2 * side)], divisions=2)
    if element == "quad8":
        m = m.second_order("quad8")
    if z:
        m = dataclasses.replace(m, points=np.column_stack([m.points, np.full(len(m.points), z)]))
    too_small = fuzz.ccx_jacobian_too_small(m)
    assert too_small == (side < 2e-5)
    r = _solve(m, tmp_path, ccx)
    refused = r.returncode == 201 and "gen3dnor: size of estimated" in r.stdout
    assert refused == (too_small and z != 0), r.stdout[-500:]
    if not refused:
        assert r.returncode == 0 and "ERROR" not in r.stdout, r.stdout[-500:]


def test_node_derivatives_are_the_shape_functions():
    """The table the check uses: each row sums to zero (the shape functions sum to one) and
    matches central differences of the 4- and 8-node shape functions at the nodes."""
    xi = np.array([-1, 1, 1, -1, 0, 1, 0, -1.0])
    et = np.array([-1, -1, 1, 1, -1, 0, 1, 0.0])

    def shapes(n, x, e):
        if n == 4:
            return (1 + x * xi[:4]) * (1 + e * et[:4]) / 4
        c = (1 + x * xi[:4]) * (1 + e * et[:4]) * (x * xi[:4] + e * et[:4] - 1) / 4
        mid = np.where(xi[4:] == 0, (1 - x * x) * (1 + e * et[4:]), (1 + x * xi[4:]) * (1 - e * e)) / 2
        return np.concatenate([c, mid])

    h = 1e-6
    for n in (4, 8):
        d = fuzz._node_derivatives(n)
        assert np.abs(d.sum(axis=1)).max() < 1e-12
        for k in range(n):
            x, e = xi[k], et[k]
            assert np.allclose(shapes(n, x, e), np.eye(n)[k], atol=1e-12)
            fx = (shapes(n, x + h, e) - shapes(n, x - h, e)) / (2 * h)
            fe = (shapes(n, x, e + h) - shapes(n, x, e - h)) / (2 * h)
            assert np.allclose(d[k, :, 0], fx, atol=1e-8) and np.allclose(d[k, :, 1], fe, atol=1e-8)
