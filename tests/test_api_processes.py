"""Results travel between processes: meshes pickle, and a fork pool works after OpenCascade ran."""

import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import cadquad

ROOT = Path(__file__).resolve().parent.parent


def _same(a: cadquad.QuadMesh, b: cadquad.QuadMesh) -> None:
    assert np.array_equal(a.points, b.points) and np.array_equal(a.quads, b.quads)
    assert a.element_type == b.element_type and a.scheme == b.scheme and a.divisions == b.divisions
    if a.elements is not None:
        assert np.array_equal(a.elements, b.elements)
    for name in ("point_sets", "edge_sets", "cell_sets"):
        sa, sb = getattr(a, name), getattr(b, name)
        assert list(sa) == list(sb)
        assert all(np.array_equal(sa[k], sb[k]) for k in sa)
    assert not b.points.flags.writeable and not b.quads.flags.writeable
    b.validate()


@pytest.mark.parametrize(
    "make",
    [
        lambda: cadquad.mesh("six_sided", divisions=4),
        lambda: cadquad.mesh("eight_sided", divisions=4, scheme="quads"),
        lambda: cadquad.mesh([(0, 0), (4, 0), (4, 4), (2, 1), (0, 4)], size=0.5),
        lambda: cadquad.mesh("six_sided", divisions=2).second_order("quad8"),
        lambda: cadquad.mesh(ROOT / "models" / "cad" / "l_bracket.step", size=4),
    ],
    ids=["mapped", "quads", "pieces", "quad8", "cad"],
)
def test_meshes_pickle(make):
    m = make()
    assert len(m.edges)  # a cached property is not part of the pickle, and does not break it
    back = pickle.loads(pickle.dumps(m))
    _same(m, back)
    if m.cad is not None:
        assert back.cad.faces == m.cad.faces and np.array_equal(back.cad.normals, m.cad.normals)


def test_fork_pool_after_opencascade_booleans(tmp_path):
    """OpenCascade's thread pool, started by a boolean in the parent, used to hang
    every forked child's next boolean for ever (cadquad._base.fork)."""
    script = tmp_path / "pool.py"
    script.write_text(
        textwrap.dedent(
            """
            import multiprocessing as mp
            import build123d as bd
            import cadquad

            def part(i):
                return bd.Box(20, 10, 2) - bd.Cylinder(2 + 0.1 * i, 5)

            def work(i):
                return len(cadquad.mesh(part(i), size=1).quads)

            if __name__ == "__main__":
                cadquad.mesh(part(0), size=1)  # the parent meshed a part made by a boolean
                with mp.get_context("fork").Pool(2) as pool:
                    counts = pool.map(work, range(4))
                assert counts[0] == work(0), counts  # and the parent's pool still works
                print(counts)
            """
        )
    )
    # The timeout only stops a hang (the bug) from stalling the suite; it is no speed limit.
    try:
        r = subprocess.run(
            [sys.executable, "-W", "ignore", str(script)], capture_output=True, text=True, timeout=600
        )
    except subprocess.TimeoutExpired:
        pytest.fail("the fork pool hung")
    assert r.returncode == 0, r.stderr
    assert len(eval(r.stdout.strip())) == 4
