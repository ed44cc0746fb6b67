"""Kt of the quarter plate with a hole: cadquad's graded pieces against Gmsh's Blossom full-quad.

The plate 10 x 10 minus a hole of radius 1 at the corner (a quarter of a 20 x 20 plate
with a central hole), symmetry on the two cut sides (``ux = 0`` at ``x = 0``, ``uy = 0``
at ``y = 0``), a uniform traction 1 pulling the side ``x = 10``; plane stress, solved by
the real CalculiX (``ccx``) with CPS4 and CPS8 elements written by cadquad's ``.inp``
writer (its ``N_`` and ``S_`` sets carry the supports and the load). Kt is the peak
``sigma_xx`` at the hole's top, ``(0, 1)``: ccx's nodal (extrapolated) stress there.

Both meshers get the same size field ``h * (0.25 + 0.75 * min(1, (r - 1) / 5))``:
cadquad as a callable (``cadquad.mesh(region, size=f)``), Gmsh 4.15 as a ``MathEval``
background field (Frontal-Delaunay for quads, ``RecombineAll``, Blossom full-quad,
``RecombinationAlgorithm = 3``), for a sequence of ``h``. Both meshes go through the same
steps afterwards: boundary nodes on the hole moved radially onto the circle (cadquad
meshes the hole as a polygon; Gmsh's nodes are on it already), quad8 mid-edge nodes
added by :meth:`cadquad.QuadMesh.second_order` and moved onto the circle too, the same
deck. The converged reference is the mean of the finest CPS8 runs of the two meshers
(``h = 0.07``).

The section is thin (``THICKNESS``, a thousandth of the plate's width): ccx expands plane
stress elements into bricks of the section's thickness, so a thickness of the hole's
radius is a thick plate, with ``sigma_zz`` up to 0.3 at the hole and a Kt 1.5-2 % higher
(measured at h = 0.5: CPS8 3.132 at thickness 1, 3.080 at 0.01).

Besides the shared field, cadquad's own grading: ``size=[H, cadquad.Refine(near=arc,
size=H / k, growth=g)]``, a uniform far size ``H`` refined near the hole's arc (the
polygon's sides as a shapely line), for ``H`` in ``REFINE_LEVELS`` and each ``(k, g)`` in
``REFINE_FIELDS``, each also with one row of quads along the boundary (``layers=1``),
and Gmsh on the same field (``MathEval`` ``min(H, H / k + (g - 1) (r - 1))``).
``--layers K`` adds cadquad with ``K`` rows to the shared field and to ``H/16``, in the
same run. The `Refine` sweeps start at ``H = 5`` (``COARSE``): in CPS8 both meshers are in
the 1 % band from their coarse levels on, so how coarse each can go decides the DOF.

The reference for what a quad mesh can reach: two hand-built graded O-grids
(:func:`ogrid_mesh`, numpy here, not a cadquad feature), each refined 1-8 times each way.
Every curve's DOF to stay within 1 % / 0.5 % is printed with its ratio to
Gmsh's on the shared field and on its own field.

For every mesh the run also prints how its edges compare with its field: each edge's
length over the size at its midpoint (median, 95th percentile, largest) and the quad
count over the integral of ``1 / size^2`` over the plate (the size measured from the
circle, ``r - R``, for both meshers).

Run: ``python benchmarks/kt_plate.py [--quick] [--layers 3] [--picture docs/kt_plate.png]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import shapely

import cadquad
from cadquad.quadmesh import QuadMesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _gmsh_common import blossom_quads, start_gmsh  # noqa: E402

W = 10.0
R = 1.0
E_MOD, NU = 1000.0, 0.3
THICKNESS = 0.001 * W
LEVELS = (1.6, 1.2, 0.9, 0.7, 0.5, 0.35, 0.25)
REFERENCE = (0.1, 0.07)
# The `Refine` sweeps start coarser than the shared field's: at H = 1.6 both meshers are
# within 1 % in CPS8 already, so the DOF to reach the band is decided by how coarse each
# can go. The levels from 1.6 on are the earlier runs' (their rows are unchanged).
COARSE = (5.0, 4.0, 3.0, 2.5, 2.0)
REFINE_LEVELS = (*COARSE, *LEVELS, 0.18, 0.125)
# The reference O-grids (:func:`ogrid_mesh`): rows at level 1 and the growth over them.
# "square": the quads near the hole about square (first row 0.57 deep at level 1 against
# the hole's 0.79-long sides); "thin": a thinner first row (0.23 at level 1, 0.08 at 2),
# flat quads where Kt's gradient is (the best of 30 such shapes tried).
OGRIDS = {"O-grid square": (5, 1.6), "O-grid thin": (4, 3.0)}
OGRID_LEVELS = (1, 2, 3, 4, 6, 8)
# (k, growth) of the `Refine` fields; the third grows faster, so its coarse levels are
# coarser still (measured: there cadquad's one row is in the 1 % band from H = 5 on).
REFINE_FIELDS = ((8, 1.2), (16, 1.2), (16, 1.4))
GROWTH = 1.2
CONVERGED = 3.0868  # the reference of the last full run: --quick measures against it


def size_field(h: float):
    return lambda p: h * (0.25 + 0.75 * np.minimum(1.0, (np.hypot(p[:, 0], p[:, 1]) - R) / 5.0))


def field_radial(h: float, r: np.ndarray) -> np.ndarray:
    return h * (0.25 + 0.75 * np.minimum(1.0, (r - R) / 5.0))


def refine_radial(h: float, k: float, r: np.ndarray, growth: float = GROWTH) -> np.ndarray:
    return np.minimum(h, h / k + (growth - 1.0) * (r - R))


def hole_arc(size: float) -> list[tuple[float, float]]:
    # The hole as a polygon whose sides are about twice the size there (each becomes two
    # edges): finer sides would force tiny elements, coarser ones a cruder circle.
    n = max(4, int(np.ceil((0.5 * np.pi * R) / (2.0 * size))))
    return [(R * np.cos(t), R * np.sin(t)) for t in np.linspace(0.0, 0.5 * np.pi, n + 1)]


def plate(arc: list[tuple[float, float]]) -> shapely.Polygon:
    return shapely.Polygon([*arc, (0.0, W), (W, W), (W, 0.0)][::-1])


def cadquad_mesh(h: float, layers: int = 0) -> QuadMesh:
    return cadquad.mesh(plate(hole_arc(0.25 * h)), size=size_field(h), layers=layers)


def refine_mesh(h: float, k: float, layers: int = 0, growth: float = GROWTH) -> QuadMesh:
    """Uniform ``h`` far away, ``cadquad.Refine`` to ``h / k`` at the hole's arc."""
    arc = hole_arc(h / k)
    near = cadquad.Refine(near=shapely.LineString(arc), size=h / k, growth=growth)
    return cadquad.mesh(plate(arc), size=[h, near], layers=layers)


def ogrid_mesh(m: int, rows: int, growth: float) -> QuadMesh:
    """A hand-built graded O-grid, the reference for the fewest DOF a sensible quad mesh
    needs (not a cadquad feature): ``2 m`` equal angles around the quarter hole, the rays
    from the hole to the square's sides (one through its corner), ``rows * m`` rows along
    them, each ``growth ** (1 / m)`` times as thick as the one before, so that level
    ``m`` refines level 1 ``m`` times each way."""
    n = 2 * m
    t = np.linspace(0.0, 0.5 * np.pi, n + 1)
    c, s = np.cos(t), np.sin(t)
    inner = R * np.c_[c, s]
    reach = W / np.maximum(c, s)  # on x = W below the corner, on y = W above it
    outer = np.c_[reach * c, reach * s]
    g = growth ** (1.0 / m)
    k = rows * m
    frac = (g ** np.arange(k + 1) - 1.0) / (g**k - 1.0)  # the same fractions on every ray
    pts = inner[None, :, :] + frac[:, None, None] * (outer - inner)[None, :, :]
    idx = np.arange((k + 1) * (n + 1)).reshape(k + 1, n + 1)
    # (row j, ray i) -> (j + 1, i) -> (j + 1, i + 1) -> (j, i + 1): outward, then round
    # the hole counterclockwise, so the quad is counterclockwise
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1)
    return QuadMesh(points=pts.reshape(-1, 2), quads=quads.reshape(-1, 4))


def size_integral(radial) -> float:
    """The integral of ``1 / size^2`` over the plate for a size ``radial(r)``: in polar
    coordinates, the angle inside the square at radius ``r`` is ``pi / 2`` up to ``W``,
    then ``pi / 2 - 2 arccos(W / r)``."""
    edges = np.linspace(R, W * np.sqrt(2.0), 200_001)
    r = 0.5 * (edges[1:] + edges[:-1])
    angle = 0.5 * np.pi - 2.0 * np.arccos(np.minimum(1.0, W / r))
    return float(np.sum(angle * r / radial(r) ** 2) * (edges[1] - edges[0]))


def edge_stats(m: QuadMesh, radial) -> tuple[float, float, float, float]:
    """Median, 95th percentile and largest edge length over the size at its midpoint, and
    the quad count over the integral of ``1 / size^2``."""
    e = m.quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
    e = np.unique(np.sort(e, axis=1), axis=0)
    a, b = m.points[e[:, 0]], m.points[e[:, 1]]
    mid = 0.5 * (a + b)
    ratio = np.hypot(*(b - a).T) / radial(np.hypot(*mid.T))
    med, p95 = np.percentile(ratio, [50, 95])
    return float(med), float(p95), float(ratio.max()), len(m.quads) / size_integral(radial)


def gmsh_mesh(h: float, field: str | None = None) -> QuadMesh:
    """Gmsh's Blossom full-quad on the shared field at ``h``, or on the ``MathEval``
    expression ``field``."""
    if field is None:
        field = f"{h!r}*(0.25+0.75*Min(1,(Sqrt(x*x+y*y)-{R!r})/5))"
    gmsh, _ = start_gmsh()  # quiet, one thread
    try:
        gmsh.model.add("plate")
        occ = gmsh.model.occ
        plate = occ.addRectangle(0, 0, 0, W, W)
        hole = occ.addDisk(0, 0, 0, R, R)
        occ.cut([(2, plate)], [(2, hole)])
        occ.synchronize()
        f = gmsh.model.mesh.field
        fid = f.add("MathEval")
        f.setString(fid, "F", field)
        f.setAsBackgroundMesh(fid)
        opt = gmsh.option
        opt.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        opt.setNumber("Mesh.MeshSizeFromPoints", 0)
        opt.setNumber("Mesh.MeshSizeFromCurvature", 0)
        points, q = blossom_quads(gmsh)
    finally:
        gmsh.finalize()
    return QuadMesh(points=points, quads=q)


def gmsh_refine(h: float, k: float, growth: float = GROWTH) -> QuadMesh:
    """Gmsh on the field of :func:`refine_mesh` (the distance to the hole is ``r - R``)."""
    return gmsh_mesh(h, f"Min({h!r},{h / k!r}+{growth - 1.0!r}*(Sqrt(x*x+y*y)-{R!r}))")


def on_circle(points: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """The boundary nodes near the hole moved radially onto it."""
    p = points.copy()
    r = np.hypot(*p[boundary].T)
    # Not the nodes on the symmetry sides near the hole (only the hole's two ends are on both).
    off_axes = (p[boundary] > 1e-9 * W).all(axis=1)
    near = boundary[(r < R * 1.02) & off_axes]
    p[near] *= (R / np.hypot(*p[near].T))[:, None]
    return p


def fea_mesh(m: QuadMesh, order: int) -> QuadMesh:
    """``m`` on the circle, with the sets the deck uses, linear or quad8."""
    b = m.boundary_edges
    nodes = np.unique(b)
    pts = on_circle(m.points, nodes)
    mid = 0.5 * (pts[b[:, 0]] + pts[b[:, 1]])
    tol = 1e-9 * W
    edge_sets = {
        "left": b[np.abs(mid[:, 0]) < tol],
        "bottom": b[np.abs(mid[:, 1]) < tol],
        "right": b[np.abs(mid[:, 0] - W) < tol],
    }
    point_sets = {k: np.unique(v) for k, v in edge_sets.items()}
    top = int(np.argmin(np.hypot(pts[:, 0], pts[:, 1] - R)))
    point_sets["top"] = np.array([top])
    out = QuadMesh(points=pts, quads=m.quads, point_sets=point_sets, edge_sets=edge_sets)
    if order == 2:
        out = out.second_order("quad8")
        el = out.elements  # corners 0-3, then the midpoints of edges 0-1, 1-2, 2-3, 3-0
        edges = np.sort(np.stack([el[:, [0, 1, 2, 3]], el[:, [1, 2, 3, 0]]], axis=-1).reshape(-1, 2), axis=1)
        key = edges[:, 0] * len(out.points) + edges[:, 1]
        once = np.bincount(np.unique(key, return_inverse=True)[1].ravel()) == 1
        single = once[np.unique(key, return_inverse=True)[1].ravel()]
        mids = el[:, 4:].reshape(-1)[single]
        out = replace(out, points=on_circle(out.points, np.r_[nodes, mids]))
    return out


DECK = """*INCLUDE, INPUT=mesh.inp
*MATERIAL, NAME=M
*ELASTIC
{e!r}, {nu!r}
*SOLID SECTION, ELSET=EALL, MATERIAL=M
{t!r}
*BOUNDARY
N_left, 1, 1, 0.
N_bottom, 2, 2, 0.
*STEP
*STATIC
*DLOAD
S_right, P, -1.
*NODE FILE, NSET=N_top
S
*END STEP
"""


def kt(m: QuadMesh, order: int, folder: Path) -> tuple[float, int]:
    """Kt and the degrees of freedom of ``m`` solved by ccx."""
    fm = fea_mesh(m, order)
    fm.write(folder / "mesh.inp", element="CPS4" if order == 1 else "CPS8")
    (folder / "plate.inp").write_text(DECK.format(e=E_MOD, nu=NU, t=THICKNESS))
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    r = subprocess.run(
        ["ccx", "-i", "plate"], cwd=folder, capture_output=True, text=True, env=env, timeout=3600
    )
    if r.returncode != 0 or "*ERROR" in r.stdout:
        raise RuntimeError(r.stdout[-2000:] + r.stderr)
    top = int(fm.point_sets["top"][0]) + 1
    sxx = _frd_sxx(folder / "plate.frd", top)
    used = np.unique(fm.cells[1])
    return sxx, 2 * len(used)


def _frd_sxx(path: Path, node: int) -> float:
    """``sigma_xx`` at ``node`` (1-based) from the STRESS block of a ``.frd`` file (fixed
    columns: `` -1``, the node in 10, then 12 per value)."""
    block = path.read_text().split(" -4  STRESS", 1)
    if len(block) < 2:
        raise RuntimeError(f"no STRESS block in {path}")
    for line in block[1].splitlines():
        if line.startswith(" -3"):
            break
        if line.startswith(" -1") and int(line[3:13]) == node:
            return float(line[13:25])
    raise RuntimeError(f"node {node} has no stress in {path}")


def _first_within(err: np.ndarray, dof: np.ndarray, tol: float) -> float:
    """The fewest DOF from which every finer level stays within ``tol``."""
    ok = err <= tol
    for i in range(len(ok)):
        if ok[i:].all():
            return float(dof[i])
    return float("nan")


def _label(k: int, growth: float) -> str:
    """A `Refine` field's name: ``H/k``, and its growth where it is not ``GROWTH``."""
    return f"H/{k}" if growth == GROWTH else f"H/{k},{growth:g}"


def _picture(path: str, rows: dict, ref: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.0))
    for ax, order in zip(axes, (1, 2), strict=True):
        for (name, o), r in sorted(rows.items()):
            if o != order:
                continue
            data = [x for x in r if order == 1 or x[0] not in REFERENCE]
            # One colour per size field, dashed squares for Gmsh, triangles for rows.
            field = name.split()[-1].split("+")[0] if "/" in name else "field"
            color = {"field": "C0", **{_label(*f): f"C{i + 1}" for i, f in enumerate(REFINE_FIELDS)}}[field]
            style = "--s" if name.startswith("gmsh") else ("-^" if "rows" in name else "-o")
            if "+1row" in name:
                style = "-v"
            if name.startswith("O-grid"):  # the hand-built references: grey, dotted
                color, style = ("0.2" if "thin" in name else "0.6"), ":d"
            ax.semilogx([x[2] for x in data], [x[3] for x in data], style, color=color, ms=4, label=name)
        ax.axhline(ref, color="k", lw=0.8)
        ax.axhspan(ref * 0.99, ref * 1.01, color="0.9")
        ax.axhspan(ref * 0.995, ref * 1.005, color="0.8")
        ax.set_xlabel("degrees of freedom")
        ax.set_title(f"CPS{4 * order}")
        if order == 2:  # CPS4's panel takes its own range (the h = 0.7 drop is 11 %)
            ax.set_ylim(ref * 0.97, ref * 1.03)
    axes[0].set_ylabel("Kt")
    # 16 curves: the legend beside the panels, not over them
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="center right")
    fig.suptitle(f"quarter plate with a hole: Kt vs DOF (reference {ref:.4f}; bands 1 %, 0.5 %)")
    fig.tight_layout(rect=(0.0, 0.0, 0.84, 1.0))
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="three levels, no reference runs")
    ap.add_argument("--picture", help="write the Kt-vs-DOF curves here (matplotlib)")
    ap.add_argument(
        "--layers", type=int, default=0, help="also cadquad with this many rows along the boundary"
    )
    args = ap.parse_args(argv)
    if shutil.which("ccx") is None:
        print("ccx (CalculiX) is not on PATH", file=sys.stderr)
        return 2
    levels = LEVELS[:3] if args.quick else (*LEVELS, *REFERENCE)
    fine = REFINE_LEVELS[: len(COARSE) + 3] if args.quick else REFINE_LEVELS
    L = args.layers
    # name, mesher of a level, the levels, the size as a function of the radius (for the
    # edge statistics), the Gmsh curve on the same field
    makers = [
        ("field", cadquad_mesh, levels, field_radial, "gmsh"),
        ("gmsh", gmsh_mesh, levels, field_radial, "gmsh"),
    ]
    if L:
        makers.append((f"field+{L}rows", lambda h: cadquad_mesh(h, L), levels, field_radial, "gmsh"))
    for k, g in REFINE_FIELDS:
        radial = lambda h, r, k=k, g=g: refine_radial(h, k, r, g)  # noqa: E731
        lab = _label(k, g)
        twin = f"gmsh {lab}"
        makers.append((f"Refine {lab}", lambda h, k=k, g=g: refine_mesh(h, k, 0, g), fine, radial, twin))
        # One row along the boundary: the lever measured for the coarse levels.
        makers.append((f"Refine {lab}+1row", lambda h, k=k, g=g: refine_mesh(h, k, 1, g), fine, radial, twin))
        if L and (k, g) == REFINE_FIELDS[1]:
            makers.append((f"Refine {lab}+{L}rows", lambda h, k=k: refine_mesh(h, k, L), fine, radial, twin))
        makers.append((twin, lambda h, k=k, g=g: gmsh_refine(h, k, g), fine, radial, twin))
    for name, (nr, g) in OGRIDS.items():
        ml = OGRID_LEVELS[:3] if args.quick else OGRID_LEVELS
        makers.append(
            (name, lambda m, nr=nr, g=g: ogrid_mesh(m, nr, g), ml, None, f"gmsh {_label(*REFINE_FIELDS[0])}")
        )
    rows: dict[tuple[str, int], list[tuple[float, int, int, float]]] = {}
    stats: dict[str, list[tuple[float, int, tuple[float, float, float, float]]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, make, hs, radial, _ in makers:
            for h in hs:
                m = make(h)
                for f in m.info.fallbacks:
                    print(f"  {name} h={h:g}: {f.why}", flush=True)
                if radial is not None:  # a size field to compare with (not the O-grids)
                    stats.setdefault(name, []).append(
                        (h, len(m.quads), edge_stats(m, lambda r, h=h, radial=radial: radial(h, r)))
                    )
                for order in (1, 2):
                    k, dof = kt(m, order, folder)
                    rows.setdefault((name, order), []).append((h, len(m.quads), dof, k))
                    print(
                        f"{name:16s} CPS{4 * order} h={h:<5g} quads={len(m.quads):6d} dof={dof:7d} Kt={k:.5f}",
                        flush=True,
                    )
    refs = [
        r[-1][3] for (n, o), r in rows.items() if o == 2 and r[-1][0] in REFERENCE and n in ("field", "gmsh")
    ]
    ref = float(np.mean(refs)) if refs else CONVERGED
    print(f"\nreference Kt (finest CPS8 of each mesher: {', '.join(f'{v:.5f}' for v in refs)}): {ref:.5f}\n")
    print("Edges over the size at their midpoints, and quads over the integral of 1 / size^2:\n")
    print("| h | mesher | quads | edge/size median | p95 | max | quads / integral |")
    print("|---|---|---|---|---|---|---|")
    for name, st in stats.items():
        for h, n, (med, p95, top, cnt) in st:
            print(f"| {h:g} | {name} | {n} | {med:.3f} | {p95:.3f} | {top:.3f} | {cnt:.2f} |")
    print(
        "\n| mesher | element | DOF within 1 % | DOF within 0.5 % | / Gmsh's, shared field (1 %, 0.5 %)"
        " | / Gmsh's, same field (1 %, 0.5 %) | monotonic |"
    )
    print("|---|---|---|---|---|---|---|")
    twins = {m[0]: m[4] for m in makers}
    need: dict[tuple[str, int], tuple[float, float]] = {}
    for (name, order), r in rows.items():
        data = [x for x in r if order == 1 or x[0] not in REFERENCE]  # CPS8's finest are the reference
        err = np.array([abs(x[3] / ref - 1.0) for x in data])
        dof = np.array([x[2] for x in data])
        need[(name, order)] = (_first_within(err, dof, 0.01), _first_within(err, dof, 0.005))
    for order in (1, 2):
        g = need[("gmsh", order)]
        for (name, o), (n1, n05) in need.items():
            if o != order:
                continue
            ks = np.array([x[3] for x in rows[(name, o)] if o == 1 or x[0] not in REFERENCE])
            steps = np.diff(ks)
            mono = bool((steps >= 0).all() or (steps <= 0).all())
            t = need[(twins[name], order)]
            print(
                f"| {name} | CPS{4 * order} | {n1:.0f} | {n05:.0f} | {n1 / g[0]:.2f}, {n05 / g[1]:.2f}"
                f" | {n1 / t[0]:.2f}, {n05 / t[1]:.2f} | {mono} |"
            )
    if args.picture:
        _picture(args.picture, rows, ref)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
