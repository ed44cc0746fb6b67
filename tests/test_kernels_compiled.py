"""The compiled smoothing sweep (:mod:`cadquad.kernels._sweep_nb`) against the numpy one,
the reference: the same points to the bit and the same report, on seeded random grids
(holes, unused and pinned nodes, collapsed quads, sliding sides, every method, with and
without a size, scalar and per quad, shortened or not), random mapped and pieces meshes,
and CAD faces; the compiled worst-quad search (:mod:`cadquad.kernels._worst_nb`) against
the numpy one on seeded grids (groups, sizes, far off, a NaN node); and the rules that pick
them (:mod:`cadquad.kernels.compiled`)."""

import dataclasses
import importlib.util
import os
import subprocess
import sys

import numpy as np
import pytest

import cadquad
from cadquad.errors import MissingDependencyError, ParameterError
from cadquad.kernels import compiled
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.rows import row_any
from cadquad.kernels.smoothing import SMOOTHING_METHODS, improve_worst, smooth

from helpers import shoelace

HAVE_NUMBA = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed (cadquad[fast])")


def _both(monkeypatch, run):
    """``run()`` with the numpy sweep, then with the compiled one."""
    out = []
    for kernel in ("numpy", "numba"):
        monkeypatch.setenv(compiled.ENV, kernel)
        out.append(run())
    return out


def _same_bits(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def _same_report(a, b):
    """Every field but the kernel's name; NaN equal to NaN."""
    fa, fb = dataclasses.asdict(a), dataclasses.asdict(b)
    assert (fa.pop("kernel"), fb.pop("kernel")) == ("numpy", "numba")
    return all(_same_bits(fa[k], fb[k]) if isinstance(fa[k], float) else fa[k] == fb[k] for k in fa)


def _random_grid(seed):
    """A jittered k x w grid, scaled and moved far off at random, with quads dropped (holes
    and notches: their nodes pinned, some unused), sometimes a collapsed edge, and the four
    sides as sliding chains."""
    rng = np.random.default_rng(seed)
    k, w = (int(x) for x in rng.integers(4, 14, 2))
    ij = np.stack(np.meshgrid(np.arange(k + 1.0), np.arange(w + 1.0), indexing="ij"), axis=-1).reshape(-1, 2)
    inside = (ij > 0).all(axis=1) & (ij < [k, w]).all(axis=1)
    p = ij + np.where(inside[:, None], rng.uniform(-0.3, 0.3, ij.shape), 0.0)
    c = (np.arange(k)[:, None] * (w + 1) + np.arange(w)).ravel()
    q = np.column_stack([c, c + w + 1, c + w + 2, c + 1])  # counter-clockwise
    q = q[rng.random(len(q)) > rng.uniform(0.0, 0.2)]
    if seed % 4 == 3:  # an edge of length zero: a degenerate quad (scaled Jacobian -1)
        i = int(rng.integers(len(q)))
        p[q[i, 1]] = p[q[i, 0]]
    scale, off = 10.0 ** rng.uniform(-4, 4), rng.uniform(-1e3, 1e3, 2)
    p = p * scale + off * scale
    grid = np.arange((k + 1) * (w + 1)).reshape(k + 1, w + 1)
    sides = [grid[:, 0], grid[-1, :], grid[::-1, -1], grid[0, ::-1]]
    return p, q, sides, rng, scale


@needs_numba
@pytest.mark.parametrize("seed", range(12))
def test_compiled_sweep_gives_the_numpy_sweeps_bits_on_random_grids(monkeypatch, seed):
    p, q, sides, rng, scale = _random_grid(seed)
    edge = scale * float(rng.uniform(0.9, 1.3))
    per_quad = edge * rng.uniform(0.8, 1.4, len(q))
    cases = [
        {},
        {"sides": sides},
        {"sides": sides, "max_edge": edge},
        {"max_edge": per_quad},
        {"sides": sides, "max_edge": per_quad, "shorten": False},
        {"sides": sides, "max_edge": edge, "sweeps": 3, "tol": 0.0},
    ]
    for opts in cases:
        for method in SMOOTHING_METHODS:
            with np.errstate(all="ignore"):  # the condition number's overflow on the collapsed quad
                (pa, ra), (pb, rb) = _both(monkeypatch, lambda: smooth(p, q, method=method, **opts))  # noqa: B023
            assert _same_bits(pa, pb), (method, opts)
            assert _same_report(ra, rb), (ra, rb)
            assert ra.min_sj_after >= ra.min_sj_before or np.isnan(ra.min_sj_before)


def _random_polygon(rng, convex):
    n = int(rng.integers(4, 9))
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = np.ones(n) if convex else rng.uniform(0.45, 1.0, n)
    v = np.column_stack([r * np.cos(t), r * np.sin(t)]) * rng.uniform(0.5, 50)
    return v


@needs_numba
@pytest.mark.parametrize("seed", range(8))
def test_compiled_sweep_gives_the_numpy_meshes_mapped_and_pieces(monkeypatch, seed):
    rng = np.random.default_rng(1000 + seed)
    for convex in (True, False):
        v = _random_polygon(rng, convex)
        size = float(np.sqrt(shoelace(v) / rng.uniform(150, 900)))
        try:
            a, b = _both(monkeypatch, lambda: cadquad.mesh(v, size=size))  # noqa: B023
        except cadquad.CadquadError:  # a polygon no scheme takes: nothing to compare
            continue
        assert a.scheme == b.scheme and np.array_equal(a.quads, b.quads)
        assert _same_bits(a.points, b.points), (seed, convex, a.scheme)
        if a.smoothing is not None:
            assert _same_report(a.smoothing, b.smoothing)


@needs_numba
@pytest.mark.filterwarnings("ignore::cadquad.cad.topology.NonPlanarFaceWarning")
def test_compiled_sweep_gives_the_numpy_meshes_of_cad_faces(monkeypatch):
    bd = pytest.importorskip("build123d")
    rng = np.random.default_rng(5)
    parts = [bd.Box(10, 8, 1) - bd.Cylinder(2, 1)]  # two O-grid faces (condition smoothing)
    for _ in range(2):  # plates with off-centre holes: the pieces
        w, d = float(rng.uniform(20, 30)), float(rng.uniform(12, 18))
        plate = bd.Box(w, d, 2)
        for x, y in rng.uniform(-0.3, 0.3, (2, 2)) * [w, d]:
            plate = plate - bd.Pos(float(x), float(y), 0) * bd.Cylinder(float(rng.uniform(1, 2)), 2)
        parts.append(plate)
    for part in parts:
        a, b = _both(monkeypatch, lambda: cadquad.mesh(part, size=1.1))  # noqa: B023
        assert np.array_equal(a.quads, b.quads)
        assert _same_bits(a.points, b.points)


@needs_numba
def test_each_compiled_kernel_is_compiled_once(monkeypatch):
    # The smoothing hands the kernels its own fresh arrays: one type signature each, so
    # no call compiles again (a read-only or strided argument would add one).
    from cadquad.kernels import _sweep_nb, _worst_nb

    monkeypatch.setenv(compiled.ENV, "numba")
    p, q, sides, rng, scale = _random_grid(1)
    smooth(p, q, sides=sides, max_edge=scale)
    smooth(np.asarray(p, dtype=np.float32), q.astype(np.int32), max_edge=scale, method="laplace")
    m = cadquad.mesh("eight_sided", size=0.2)
    smooth(m.points, m.quads, sides=list(m.point_sets.values()))  # read-only arrays of a mesh
    smooth(m.points, m.quads, max_edge=0.2, method="condition")
    smooth(m.points, m.quads[:, [1, 2, 3, 0]], method="laplace")  # strided
    # The search too: any quads' type, points read-only, any sizes and groups.
    free = np.ones(len(m.points), dtype=bool)
    improve_worst(m.points, m.quads, free, below=1.0)
    improve_worst(m.points, m.quads.astype(np.int32), free, max_edge=0.2, group=np.arange(len(m.quads)) % 3)
    improve_worst(
        np.asarray(p, dtype=np.float32), q, np.ones(len(p), dtype=bool), below=1, max_edge=np.ones(len(q))
    )
    kernels = [getattr(_sweep_nb, name) for name in _sweep_nb.__all__] + [_worst_nb.search]
    for kernel in kernels:
        assert len(kernel.signatures) == 1, kernel.signatures


def test_the_rule_that_picks_the_sweep(monkeypatch):
    p, q, _, _, _ = _random_grid(0)
    monkeypatch.setenv(compiled.ENV, "numpy")
    assert compiled.backend() == "numpy" and smooth(p, q)[1].kernel == "numpy"
    assert "(numpy)" in str(smooth(p, q)[1])
    monkeypatch.setenv(compiled.ENV, "numba")
    if HAVE_NUMBA:
        assert compiled.backend(1) == "numba" and smooth(p, q)[1].kernel == "numba"
    else:
        with pytest.raises(MissingDependencyError, match=r"cadquad\[fast\]"):
            smooth(p, q)
    monkeypatch.delenv(compiled.ENV)
    # auto: numba from MIN_QUADS on; below, once the kernels are loaded (they are by now).
    assert compiled.backend(compiled.MIN_QUADS) == ("numba" if HAVE_NUMBA else "numpy")
    assert smooth(p, q)[1].kernel == ("numba" if HAVE_NUMBA else "numpy")
    monkeypatch.setenv(compiled.ENV, "fortran")
    with pytest.raises(ParameterError, match="CADQUAD_KERNELS='fortran' is not one of: auto, numpy, numba"):
        smooth(p, q)


def test_a_small_smoothing_in_a_fresh_process_does_not_load_numba():
    # The kernels' load (numba's import, their machine code) costs more than a small
    # smoothing saves: under auto, a process that only smooths small meshes never pays it.
    code = (
        "import sys, cadquad\n"
        "m = cadquad.mesh('eight_sided', size=0.05)\n"
        "print(m.smoothing.kernel, 'numba' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k != compiled.ENV}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["numpy", "False"]


def test_small_smoothings_load_the_compiled_sweep_once_their_numpy_sweeps_cost_load_cpu():
    # auto: a process smoothing many small meshes counts its numpy sweeps' CPU; from
    # LOAD_CPU on its smoothings take the compiled sweep (the same points to the bit).
    code = (
        "import sys, cadquad\n"
        "from cadquad.kernels import compiled\n"
        "a = cadquad.mesh('eight_sided', size=0.05)\n"
        "spent = compiled._sweep_cpu[0]\n"
        "print(a.smoothing.kernel, 'numba' in sys.modules, 0 < spent < compiled.LOAD_CPU)\n"
        "compiled.numpy_sweep_time(compiled.LOAD_CPU)\n"
        "spent = compiled._sweep_cpu[0]\n"
        "b = cadquad.mesh('eight_sided', size=0.05)\n"
        "print(b.smoothing.kernel, (a.points == b.points).all(), compiled._sweep_cpu[0] == spent)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != compiled.ENV}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    kernel = "numba" if HAVE_NUMBA else "numpy"
    assert out.stdout.split() == ["numpy", "False", "True", kernel, "True", str(HAVE_NUMBA)]


# --------------------------------------------------------------------------- the worst-quad search


def _search_cases(seed):
    """A jittered grid's worst-quad searches: pinned sides, groups in any order, no size, one
    size or one per quad, a collapsed quad, ``below`` high enough that every round works."""
    p, q, _, rng, scale = _random_grid(seed)
    p = p + np.where(rng.random(p.shape) < 0.3, rng.uniform(-0.45, 0.45, p.shape) * scale, 0.0)
    free = rng.random(len(p)) > 0.15
    group = rng.integers(0, int(rng.integers(1, 5)), len(q))
    edge = scale * float(rng.uniform(1.1, 1.6))
    return (
        p,
        q,
        free,
        [
            {},
            {"group": group},
            {"max_edge": edge, "group": group},
            {"max_edge": edge * rng.uniform(0.9, 1.5, len(q))},
            {"below": 1.0, "rounds": 60, "max_edge": edge},
        ],
    )


@needs_numba
@pytest.mark.parametrize("seed", range(12))
def test_compiled_search_gives_the_numpy_searchs_bits(monkeypatch, seed):
    p, q, free, cases = _search_cases(seed)
    # Far off (1e120: the compiled rounds then judge every direction in full, as where NaN
    # could arise) and a NaN node (pinned) beside the rest: the same bits all the same.
    far = p * 1e120
    nan = p.copy()
    nan[np.flatnonzero(~free)[:1]] = np.nan
    moved = 0
    for points in (p, far, nan):
        for opts in cases:
            with np.errstate(all="ignore"):
                a, b = _both(monkeypatch, lambda: improve_worst(points, q, free, **opts))  # noqa: B023
            assert _same_bits(a, b), (seed, opts)
            moved += int(np.count_nonzero(row_any(a != points)))
    assert moved  # something to compare: the searches moved nodes


@needs_numba
def test_compiled_search_sets_up_as_the_numpy_search():
    # Its incidence, each node's floor and its own scaled Jacobian (after tied priorities
    # put two moved nodes in a quad), against the numpy path's, on random quads: unused
    # nodes, zero sides (the degenerate -1), coordinates from 1e-3 to 1e3.
    from cadquad.kernels import _worst_nb, topology
    from cadquad.kernels.worst import _side_floor

    for seed in range(4):
        rng = np.random.default_rng(seed)
        p = rng.uniform(-1, 1, (40, 2)) * 10.0 ** rng.uniform(-3, 3, (40, 1))
        q = rng.integers(0, 38, (200, 4))
        q[:10, 1] = q[:10, 0]  # a zero side
        p[7] = p[8]
        inc = topology.incidence(q, len(p))
        assert all(np.array_equal(a, b) for a, b in zip(_worst_nb._incidence(q, len(p)), inc, strict=True))
        assert _same_bits(_worst_nb._floor(p, q, len(p)), _side_floor(p, q, *inc))
        with np.errstate(all="ignore"):
            want = scaled_jacobian(p[q])
        got = np.array([_worst_nb._sj_of(p, q, i) for i in range(len(q))])  # a loop over a test's quads
        assert _same_bits(got, want)


def test_the_rule_that_picks_the_search(monkeypatch):
    # auto: numpy in a fresh process until its numpy searches have cost LOAD_CPU; then the
    # compiled search (the process's next one and every one after it).
    code = (
        "import sys, numpy as np, cadquad\n"
        "from cadquad.kernels import compiled\n"
        "v = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3.0]])\n"
        "cadquad.mesh(v, size=0.2)\n"
        "print(compiled.backend(kernel='worst'), 'numba' in sys.modules)\n"
        "compiled.numpy_search_time(compiled.LOAD_CPU)\n"
        "print(compiled.backend(kernel='worst'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != compiled.ENV}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["numpy", "False", "numba" if HAVE_NUMBA else "numpy"]
    monkeypatch.setenv(compiled.ENV, "numpy")
    assert compiled.backend(kernel="worst") == "numpy"
    with pytest.raises(ParameterError, match="unknown kernel 'search'; choose one of: sweep, worst"):
        compiled.backend(kernel="search")


@needs_numba
def test_compiled_search_gives_the_numpy_searchs_bits_on_pieces_meshes(monkeypatch):
    # Real pieces meshes, the search run on to the floor of each node's sides (a 1e-6
    # sliver the property test found, where sides would shrink without it) and seeded polygons.
    sliver = np.array(
        [[8.95617672e-07, 1.09641941e-08], [9.98463808e-07, 1.66532029e-08], [9.84461628e-07, 1.86871874e-08],
         [9.26706311e-07, 1.97003894e-08], [3.44122599e-07, 1.53115894e-08], [-5.32195945e-07, -6.90249367e-10],
         [-9.43564921e-07, -1.29270482e-08], [-9.08136275e-07, -1.98102787e-08], [-4.93521412e-07, -1.71899761e-08],
         [4.02162129e-07, -2.23698346e-09]]
    )  # fmt: skip
    rng = np.random.default_rng(77)
    for v in [sliver] + [_random_polygon(rng, False) for _ in range(4)]:
        span = float(np.hypot(*np.ptp(v, axis=0)))
        m = cadquad.mesh(v, size=span / 8, scheme="pieces")
        free = np.ones(len(m.points), dtype=bool)
        free[m.boundary_edges.ravel()] = False
        for opts in ({"below": 1.0, "rounds": 400}, {"below": 1.0, "rounds": 400, "max_edge": span / 8}):
            a, b = _both(monkeypatch, lambda: improve_worst(m.points, m.quads, free, **opts))  # noqa: B023
            assert _same_bits(a, b) and not np.array_equal(a, m.points)
