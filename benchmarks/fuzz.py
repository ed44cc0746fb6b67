"""Seeded robustness sweep: random inputs nobody tuned on, checked against the project's promises.

Each case is one of four kinds:

- ``polygon``: a random convex or concave polygon (collinear runs, tiny sides, 1e-9 .. 1e9
  scales, far from the origin, clockwise, duplicate vertices, up to 250 sides, holes), with
  a random scheme, ``size=`` (number, callable, :class:`cadquad.Refine`), ``divisions=``,
  ``layers=`` and ``smooth=``;
- ``cad``: a random build123d part (a box minus cylinders, slots and pockets, fillets,
  chamfers, extruded random polygons, a bare face), at a random scale and size, sometimes
  graded or with layers, sometimes through a STEP file;
- ``write``: a mesh from the first two kinds written to every format with a reader and
  read back (``cadquad.read``, meshio, trimesh), and ``.inp`` solved by ``ccx``;
- ``cli``: ``cadquad mesh`` on bad arguments and files;
- ``wide`` and ``cadwide`` (``_fuzz_wide.py``): what the others never make: rings that
  nearly touch or touch exactly, near-duplicate vertices off the side, 1e-200 .. 1e200
  scales, CAD faces with tiny edges, tiny fillets, holes nearly touching; ``Refine`` near
  the gap, rows, and each mesh's second-order kind validated too.

A case fails when ``mesh()`` raises anything but a :class:`cadquad.CadquadError`, returns
a mesh ``validate()`` rejects or whose area is not the domain's, a read-back differs, or
the CLI does not exit 2 with one line on stderr and no output file. ::

    python benchmarks/fuzz.py --seed 1 --count 300 [--kinds polygon,cad,write,cli,wide,cadwide] [-v]

It prints each failure with the seed that reproduces it (``--case``) and a summary:
cases per kind and failures by kind.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import os
import signal
import subprocess
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
import shapely

import cadquad
from cadquad._base.tolerance import size_met
from cadquad.domains import sizing
from cadquad.errors import CadquadError
from cadquad.kernels.scale import scaled_geometry, unit_exponent

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _fuzz_wide  # noqa: E402

SCHEMES = (None, "mapped", "quads", "fan", "pieces", "triangles")
KINDS = ("polygon", "cad", "write", "cli", "wide", "cadwide")  # new kinds last: old seeds stay
REFUSED: collections.Counter = collections.Counter()  # clear errors: fine, counted
LEFT_OUT: collections.Counter = collections.Counter()  # checks a tool cannot run, and why
VERBOSE = False
LAST = ""
CASE_SECONDS = 120  # a case running longer is reported as a hang (not a test: a sweep)


class Failure(Exception):
    """A broken promise: ``kind`` names it for the summary."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class _Hang(Exception):
    pass


def _alarm(signum, frame):  # noqa: ARG001
    raise _Hang


# -- polygons ----------------------------------------------------------------------------


def random_ring(rng: np.random.Generator) -> np.ndarray:
    """A simple ring, unit-sized, with the pathologies drawn at random."""
    k = int(rng.choice([3, 4, 5, 6, 8, 12, 30, 200, 250], p=[0.15, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.05]))
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    if rng.random() < 0.5:  # near-regular angles
        t = np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.normal(0, 0.2 / k, k)
        t = np.sort(t)
    convex = rng.random() < 0.5
    r = np.ones(k) if convex else rng.uniform(0.3, 1.0, k)
    ax = rng.uniform(0.05, 1.0) if rng.random() < 0.3 else 1.0  # thin
    ring = np.column_stack([r * np.cos(t), ax * r * np.sin(t)])
    if convex:
        ring = np.asarray(shapely.convex_hull(shapely.MultiPoint(ring)).exterior.coords)[:-1]
    if rng.random() < 0.25 and len(ring) >= 3:  # collinear runs: points on a side
        i = int(rng.integers(len(ring)))
        a, b = ring[i], ring[(i + 1) % len(ring)]
        f = np.sort(rng.uniform(0, 1, int(rng.integers(1, 6))))
        ring = np.insert(ring, i + 1, a + f[:, None] * (b - a), axis=0)
    if rng.random() < 0.2:  # a tiny side next to long ones
        i = int(rng.integers(len(ring)))
        a, b = ring[i], ring[(i + 1) % len(ring)]
        eps = 10.0 ** rng.uniform(-10, -2)
        ring = np.insert(ring, i + 1, a + eps * (b - a), axis=0)
    if rng.random() < 0.15:  # a duplicate vertex
        i = int(rng.integers(len(ring)))
        ring = np.insert(ring, i, ring[i], axis=0)
    if rng.random() < 0.5:  # clockwise
        ring = ring[::-1]
    return ring


def random_polygon(rng: np.random.Generator):
    """(domain, shapely polygon of it, note): vertices or a shapely Polygon with holes."""
    ring = random_ring(rng)
    scale = 10.0 ** rng.choice([0.0, rng.uniform(-9, 9)])
    offset = rng.choice([0.0, 1.0]) * rng.uniform(-1, 1, 2) * 10.0 ** rng.uniform(0, 8) * max(scale, 1.0)
    holes = []
    outer = shapely.Polygon(ring)
    if rng.random() < 0.3 and outer.is_valid:
        for _ in range(int(rng.integers(1, 4))):
            c = np.asarray(outer.representative_point().coords[0]) + rng.normal(0, 0.2, 2)
            h = shapely.Point(c).buffer(rng.uniform(0.02, 0.25), quad_segs=int(rng.integers(1, 8)))
            if outer.buffer(-0.02).contains(h) and all(h.distance(o) > 0.02 for o in holes):
                holes.append(h)
    ring = ring * scale + offset
    holes_xy = [np.asarray(h.exterior.coords)[:-1] * scale + offset for h in holes]
    poly = shapely.Polygon(ring, holes_xy)
    domain = poly if holes_xy or rng.random() < 0.2 else [tuple(p) for p in ring]
    return domain, poly, f"{len(ring)} vertices, {len(holes_xy)} holes, scale {scale:.3g}"


def random_options(rng: np.random.Generator, poly: shapely.Polygon) -> dict:
    opts: dict = {}
    scheme = SCHEMES[int(rng.integers(len(SCHEMES)))]
    if scheme is not None:
        opts["scheme"] = scheme
    diam = float(np.hypot(*(np.ptp(np.asarray(poly.exterior.coords), axis=0))))
    u = rng.random()
    if u < 0.25:
        opts["divisions"] = int(rng.choice([2, 4, 6, 8, 12]))
    elif u < 0.65:
        opts["size"] = diam / float(rng.choice([3, 8, 20, 50]))
    elif u < 0.8:
        lo, c = diam / 40, np.asarray(poly.centroid.coords[0])

        def field(xy, lo=lo, c=c):
            return lo + np.hypot(*(np.asarray(xy)[:, :2] - c).T) / 4

        opts["size"] = field
    elif u < 0.9:
        near = np.asarray(poly.exterior.coords)[:1]
        opts["size"] = cadquad.Refine(near=near, size=diam / 60, growth=float(rng.choice([1.1, 1.3, 2.0])))
    if rng.random() < 0.2:
        opts["layers"] = int(rng.integers(1, 4))
    if rng.random() < 0.3:
        opts["smooth"] = [True, False, "laplace", "centroid", "condition"][int(rng.integers(5))]
    return opts


def check_mesh(m: cadquad.QuadMesh, poly: shapely.Polygon | None) -> None:
    try:
        m.validate()
    except CadquadError as e:
        raise Failure("invalid mesh", " ".join(str(e).split())[:300]) from None
    if poly is not None and m.points.shape[1] == 2:
        p = m.points[m.quads]
        x, y = p[..., 0] - p[:, :1, 0], p[..., 1] - p[:, :1, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y))
        # float64 holds a node on a slanted side only to its coordinates' rounding: far from
        # the origin that is a visible fraction of a tiny polygon's area.
        reach = float(np.abs(m.points).max())
        slack = 1e-6 * poly.area + poly.length * 8 * np.finfo(float).eps * reach
        if abs(area - poly.area) > slack:
            raise Failure("wrong area", f"mesh area {area!r}, polygon {poly.area!r}")


def run_polygon(rng: np.random.Generator) -> tuple[str, cadquad.QuadMesh | None]:
    domain, poly, note = random_polygon(rng)
    opts = random_options(rng, poly)
    what = f"{note}, {_show(opts)}"
    m = _mesh(domain, what, **opts)
    if m is not None:
        _check(m, poly if poly.is_valid else None, what)
        _check_promises(m, opts, poly, what)
    return what, m


def _check_promises(m: cadquad.QuadMesh, opts: dict, poly: shapely.Polygon, what: str) -> None:
    """What ``size=`` and ``scheme=`` promise: no edge over a number size (over
    ``EDGE_SLACK`` times a graded size at its midpoint), and a scheme other than the one
    asked for only with the fallback recorded."""
    asked = opts.get("scheme")
    if asked is not None and m.scheme != asked and not m.info.fallbacks:
        raise Failure("silent fallback", f"{what}: asked {asked!r}, got {m.scheme!r}, no fallback recorded")
    size = opts.get("size")
    if size is None or m.points.shape[1] != 2:
        return
    ends = m.points[m.quads][:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2, 2)  # (4 M, end, xy)
    a, b = ends[:, 0], ends[:, 1]
    length = np.hypot(*(b - a).T)
    if isinstance(size, (int, float)):
        limit = np.full(len(length), float(size))
    else:
        limit = sizing.EDGE_SLACK * sizing.size_field(size, poly.bounds)((a + b) / 2)
    over = length / limit
    reach = float(np.abs(m.points).max())
    i = int(np.argmax(over))
    if not size_met(length[i], limit[i], reach):  # the documented rounding allowance
        raise Failure(
            "edge over size",
            f"{what}: scheme {m.scheme}: an edge {length[i]:.6g} long, {over[i]:.4f} x the size {limit[i]:.6g}",
        )


def check_second(
    m: cadquad.QuadMesh, kind: str | None, poly: shapely.Polygon | None, what: str
) -> cadquad.QuadMesh | None:
    """``m.second_order(kind)`` validates (curved Q8 / Q9 at their nodes and Gauss points)
    and covers the polygon; ``"triangle6"`` of a mesh without six-node triangles is refused
    by name, and so is an edge too short for a mid-edge node apart from its ends."""
    if kind is None:
        return None
    try:
        m2 = m.second_order(kind)
    except cadquad.errors.DegenerateDomainError as e:  # an edge too short for a mid-edge node: named
        REFUSED[f"second_order {type(e).__name__}"] += 1
        return None
    except CadquadError as e:
        if kind == "triangle6" and m.triangles6 is None:
            return None
        raise Failure(f"second_order {kind} refused", f"{what}: {str(e)[:200]}") from None
    except Exception as e:  # noqa: BLE001
        raise Failure(f"second_order {kind} crash", f"{what}: {type(e).__name__}: {e}"[:400]) from None
    _check(m2, poly if kind != "triangle6" else None, f"{what}, {kind}")
    return m2


def _at_unit(m: cadquad.QuadMesh, poly: shapely.Polygon) -> tuple[cadquad.QuadMesh, shapely.Polygon | None]:
    """The mesh and polygon scaled (exactly, by a power of two) to about one across, and the
    polygon only if valid: at 1e200 GEOS's predicates and the areas overflow. The mesh
    itself is validated as it is."""
    e = unit_exponent(shapely.get_coordinates(poly))
    if not e:
        return m, poly if poly.is_valid else None
    work = scaled_geometry(poly, e)
    unit = dataclasses.replace(m, points=np.ldexp(m.points, e), region=scaled_geometry(m.region, e))
    return unit, work if work.is_valid else None


def run_wide(rng: np.random.Generator) -> tuple[str, cadquad.QuadMesh | None]:
    domain, poly, note, opts, second = _fuzz_wide.wide_polygon(rng)
    what = f"wide: {note}, {_show(opts)}" + (f", then {second}" if second else "")
    m = _mesh(domain, what, **opts)
    if m is not None:
        _check(m, None, what)
        unit, valid = _at_unit(m, poly)
        _check(unit, valid, what)
        if unit is m:  # the size promises at the user's scale (a Refine is not scaled)
            _check_promises(m, opts, poly, what)
        m2 = check_second(m, second, None, what)
        if m2 is not None and valid is not None and second != "triangle6":
            _check(*_at_unit(m2, poly), f"{what}, {second}")
    return what, m


def run_cadwide(rng: np.random.Generator) -> tuple[str, cadquad.QuadMesh | None]:
    shape, note, opts, second = _fuzz_wide.wide_part(rng)
    what = f"cadwide: {note}, {_show(opts)}" + (f", then {second}" if second else "")
    m = _mesh(shape, what, **opts)
    if m is not None:
        _check(m, None, what)
        if m.cad is not None and getattr(m.cad, "failed", None) and not all(str(f) for f in m.cad.failed):
            raise Failure("cad failed face without reason", what)
        check_second(m, second, None, what)
    return what, m


# -- CAD ---------------------------------------------------------------------------------


def random_part(rng: np.random.Generator):
    import build123d as bd

    kind = ["box_holes", "extrusion", "fillet", "chamfer", "face", "pocket"][int(rng.integers(6))]
    s = 10.0 ** rng.uniform(-3, 3)
    lx, ly, lz = rng.uniform(0.5, 3, 3) * s
    if kind == "extrusion" or kind == "face":
        ring = random_ring(rng)
        if not shapely.Polygon(ring).is_valid:
            ring = np.asarray(shapely.convex_hull(shapely.MultiPoint(ring)).exterior.coords)[:-1]
        pts = [tuple(map(float, p * s)) for p in ring]
        pts = [p for i, p in enumerate(pts) if p != pts[i - 1]]
        face = bd.Face(bd.Wire.make_polygon([bd.Vector(*p) for p in pts], close=True))
        if kind == "face":
            return face, kind
        return bd.extrude(face, amount=lz), kind
    part = bd.Box(lx, ly, lz)
    for _ in range(int(rng.integers(0, 4))):
        r = rng.uniform(0.03, 0.2) * min(lx, ly)
        x, y = rng.uniform(-0.35, 0.35) * lx, rng.uniform(-0.35, 0.35) * ly
        tool = bd.Pos(x, y, 0) * bd.Cylinder(r, 2 * lz)
        if rng.random() < 0.3:
            tool = bd.Pos(x, y, 0) * bd.extrude(bd.SlotOverall(4 * r, 2 * r), amount=lz, both=True)
        part = part - tool
    if kind == "pocket":
        part = part - bd.Pos(0, 0, lz / 2) * bd.Box(lx / 3, ly / 3, lz / 2)
    try:
        if kind == "fillet":
            part = bd.fillet(part.edges().group_by(bd.Axis.Z)[-1], radius=0.1 * min(lx, ly, lz))
        elif kind == "chamfer":
            part = bd.chamfer(part.edges().filter_by(bd.Axis.Z), length=0.1 * min(lx, ly))
    except Exception:  # noqa: BLE001  (OpenCascade refuses some: not cadquad's)
        pass
    return part, kind


def run_cad(rng: np.random.Generator) -> tuple[str, cadquad.QuadMesh | None]:
    import build123d as bd

    part, kind = random_part(rng)
    bb = part.bounding_box()
    diam = float(bb.diagonal)
    opts: dict = {"size": diam / float(rng.choice([6, 12, 25, 50]))}
    if rng.random() < 0.15:
        opts["size"] = cadquad.Refine(near=part.edges()[:2], size=opts["size"] / 3)
    if rng.random() < 0.15:
        opts["layers"] = int(rng.integers(1, 3))
    what = f"cad {kind} diag {diam:.3g}, {_show(opts)}"
    domain = part
    if rng.random() < 0.3:
        tmp = tempfile.mkdtemp(prefix="fuzz_")
        path = os.path.join(tmp, "part.step")
        bd.export_step(part, path)
        domain = path
        what += ", via STEP"
    m = _mesh(domain, what, **opts)
    if m is not None:
        _check(m, None, what)
        if m.cad is not None and getattr(m.cad, "failed", None):
            if not all(str(f) for f in m.cad.failed):
                raise Failure("cad failed face without reason", what)
    return what, m


# -- writers -----------------------------------------------------------------------------

READ_BACK = ("inp", "msh", "vtu", "vtk", "xdmf", "med", "bdf", "obj")


def _bits_equal(a, b) -> bool:
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.all(a.view(np.uint64) == b.view(np.uint64)))


#: Significant digits the text formats promise where the shortest decimal does not fit
#: their field (docs/formats.md): .inp at least 14, Nastran at least 11 (10 beyond 1e+-100).
DIGITS = {"inp": 14, "bdf": 10}


def _close_as_documented(got, want, ext: str) -> bool:
    got, want = _lift(got), _lift(want)
    if got.shape != want.shape:
        return False
    if ext not in DIGITS:
        return _bits_equal(got, want)
    return bool(np.all(np.abs(got - want) <= 0.5 * 10.0 ** (1 - DIGITS[ext]) * np.abs(want)))


#: The node order of an element written mirrored (plane elements clockwise in x-y).
MIRROR = {"quad": [0, 3, 2, 1], "quad8": [0, 3, 2, 1, 7, 6, 5, 4]}


def _mirrored_as_documented(back, m, path: Path, ext: str) -> bool:
    """A deck's plane elements from a face whose normal is -z are written mirrored, as
    its header says (docs/formats.md): each read-back element is the mesh's or its mirror."""
    if ext != "inp" or m.element_type not in MIRROR or "clockwise in x-y" not in path.read_text()[:2000]:
        return False
    a, b = m.cells[1], back.cells[1]
    return a.shape == b.shape and bool(
        ((b == a).all(axis=1) | (b == a[:, MIRROR[m.element_type]]).all(axis=1)).all()
    )


def _lift(p):
    p = np.asarray(p, dtype=np.float64)
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def run_write(m: cadquad.QuadMesh, what: str, rng: np.random.Generator, tmp: Path) -> None:
    import meshio

    if rng.random() < 0.3:  # (an edge too short for a mid-edge node is refused by name: first order then)
        m2 = check_second(m, ["quad8", "quad9"][int(rng.integers(2))], None, what)
        m = m if m2 is None else m2
    for ext in READ_BACK:
        if m.element_type == "quad9" and ext == "med" or m.element_type != "quad" and ext == "obj":
            continue
        if m.element_type == "quad9" and ext in ("bdf", "inp"):  # refused by design, with a clear error
            continue
        path = tmp / f"m.{ext}"
        try:
            m.write(path)
        except CadquadError as e:
            raise Failure(f"write {ext} refused", f"{what}: {str(e)[:200]}") from None
        except Exception as e:  # noqa: BLE001
            raise Failure(f"write {ext} crash", f"{what}: {type(e).__name__}: {e}"[:400]) from None
        try:
            back = cadquad.read(path)
        except Exception as e:  # noqa: BLE001
            raise Failure(f"read {ext} crash", f"{what}: {type(e).__name__}: {e}"[:400]) from None
        if not _close_as_documented(back.points, m.points, ext):
            bad = (
                np.abs(_lift(back.points) - _lift(m.points)).max()
                if back.points.shape[0] == len(m.points)
                else -1
            )
            raise Failure(f"read {ext} points", f"{what}: max diff {bad!r}")
        if not np.array_equal(back.cells[1], m.cells[1]) and not _mirrored_as_documented(back, m, path, ext):
            raise Failure(f"read {ext} cells", what)
        if ext == "inp":
            for name, nodes in m.point_sets.items():
                got = back.point_sets.get(name)
                if got is None or not np.array_equal(np.sort(got), np.sort(np.unique(nodes))):
                    raise Failure("read inp point set", f"{what}: {name}")
            for name, cells in m.cell_sets.items():
                got = back.cell_sets.get(name)
                if got is None or not np.array_equal(np.sort(got), np.sort(cells)):
                    raise Failure("read inp cell set", f"{what}: {name}")
        if ext in ("msh", "vtu", "vtk", "xdmf", "med", "bdf", "obj"):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    mm = meshio.read(path)
            except Exception as e:  # noqa: BLE001
                raise Failure(f"meshio {ext} crash", f"{what}: {type(e).__name__}: {e}"[:400]) from None
            got = _lift(mm.points)
            if got.shape != _lift(m.points).shape:
                raise Failure(f"meshio {ext} points", f"{what}: {got.shape} vs {m.points.shape}")
            g = np.lexsort(got.T[::-1])
            w = np.lexsort(_lift(m.points).T[::-1])
            if ext == "bdf":  # rounded to its digits: sorted, near ties could swap; the order is kept
                g = w = slice(None)
            if not _close_as_documented(got[g], _lift(m.points)[w], ext):
                raise Failure(f"meshio {ext} points", what)
            n_el = sum(len(c.data) for c in mm.cells if c.type.startswith(("quad", "triangle")))
            if n_el != len(m.quads):
                raise Failure(f"meshio {ext} cells", f"{what}: {n_el} vs {len(m.quads)}")
    if m.element_type == "quad":
        import trimesh

        for ext in ("ply", "stl", "obj"):
            path = tmp / f"t.{ext}"
            m.write(path)
            tm = trimesh.load(path, process=False, force="mesh")
            ok = ext == "stl" or len(tm.vertices) == len(m.points)  # STL has no shared vertices
            if not ok or len(tm.faces) != 2 * len(m.quads):
                raise Failure(f"trimesh {ext}", f"{what}: {len(tm.vertices)} v, {len(tm.faces)} f")
    extent = float(np.ptp(m.points, axis=0).max())
    # ccx's own limit, not the deck's: equilibrium to 1e-5 only far from the origin (1e5
    # across, 1e11 away): such parts are left out. (Its absolute limit on an element's
    # Jacobian is checked exactly in _ccx: ccx_limit.)
    in_range = extent <= 1e6 and float(np.abs(m.points).max()) <= 1e3 * extent
    if rng.random() < 0.3 and in_range and m.element_type in ("quad", "quad8") and len(m.quads) < 20000:
        _ccx(m, what, tmp)


_XI = np.array([-1, 1, 1, -1, 0, 1, 0, -1], float)
_ET = np.array([-1, -1, 1, 1, -1, 0, 1, 0], float)


def _derivatives(n: int, x: np.ndarray, e: np.ndarray) -> np.ndarray:
    """d(shape function)/d(xi, eta) of ccx's 4- and 8-node quads at the points (x, e):
    [point, shape function, xi or eta]."""
    x, e = np.asarray(x, float)[:, None], np.asarray(e, float)[:, None]
    xi, et = _XI[:n], _ET[:n]
    if n == 4:
        return np.stack([xi * (1 + e * et) / 4, et * (1 + x * xi) / 4], axis=2)
    d = np.zeros((len(x), 8, 2))
    c = slice(0, 4)
    d[:, c, 0] = xi[c] * (1 + e * et[c]) * (2 * x * xi[c] + e * et[c]) / 4
    d[:, c, 1] = et[c] * (1 + x * xi[c]) * (x * xi[c] + 2 * e * et[c]) / 4
    ns = np.array([4, 6])  # midside nodes on eta = -+1
    d[:, ns, 0] = -x * (1 + e * et[ns])
    d[:, ns, 1] = et[ns] * (1 - x**2) / 2
    ew = np.array([5, 7])  # midside nodes on xi = +-1
    d[:, ew, 0] = xi[ew] * (1 - e**2) / 2
    d[:, ew, 1] = -e * (1 + x * xi[ew])
    return d


def _areas(m: cadquad.QuadMesh, x: np.ndarray, e: np.ndarray) -> np.ndarray:
    """|d(x)/d(xi) x d(x)/d(eta)| of every element at the points (x, e): (elements, points)."""
    cells = np.asarray(m.cells[1])
    t = np.einsum("kjd,ejc->ekdc", _derivatives(cells.shape[1], x, e), _lift(m.points)[cells])
    return np.linalg.norm(np.cross(t[:, :, 0], t[:, :, 1]), axis=2)


def _expanded_s4_jacobian(m: cadquad.QuadMesh, thickness: float) -> float:
    """The least Jacobian of ccx's C3D8 expansion of S4 shells at its 2 x 2 x 2 points: each
    node moved +- thickness / 2 along the mean of the normals of its elements within 20 deg
    of the element's own (gen3dnor averages those: cos 20 deg = 0.939693), corner normals
    taken as the element's (its diagonals' cross product)."""
    cells = np.asarray(m.cells[1])[:, :4]
    x = _lift(m.points)[cells]  # (elements, 4, 3)
    n = np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1])
    n /= np.linalg.norm(n, axis=1)[:, None]
    node, elem = cells.ravel(), np.repeat(np.arange(len(cells)), 4)
    order = np.argsort(node, kind="stable")
    node, elem = node[order], elem[order]
    start = np.searchsorted(node, node)  # each incidence's group (its node's) first
    count = np.bincount(node, minlength=len(m.points))[node]
    mean = np.zeros((len(node), 3))
    for r in range(int(count.max())):  # a loop over the elements a node has, at most 8 or so
        has = r < count
        other = elem[np.minimum(start + r, len(elem) - 1)]
        near = has & (np.einsum("ij,ij->i", n[other], n[elem]) > 0.939693)
        mean[near] += n[other[near]]
    mean /= np.linalg.norm(mean, axis=1)[:, None]
    nodal = np.empty_like(mean)
    nodal[order] = mean
    nodal = nodal.reshape(-1, 4, 3)
    brick = np.concatenate([x - 0.5 * thickness * nodal, x + 0.5 * thickness * nodal], axis=1)
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    sx = np.array([-1, 1, 1, -1, -1, 1, 1, -1], float)
    sy = np.array([-1, -1, 1, 1, -1, -1, 1, 1], float)
    sz = np.array([-1, -1, -1, -1, 1, 1, 1, 1], float)
    least = np.inf
    for a in g:  # a loop over the 8 integration points
        for b in g:
            for c in g:
                dx = sx * (1 + b * sy) * (1 + c * sz) / 8
                dy = sy * (1 + a * sx) * (1 + c * sz) / 8
                dz = sz * (1 + a * sx) * (1 + b * sy) / 8
                jac = np.stack([dx @ brick, dy @ brick, dz @ brick], axis=1)  # (elements, 3, 3)
                least = min(least, float(np.linalg.det(jac).min()))
    return least


def ccx_limit(m: cadquad.QuadMesh, element: str, thickness: float) -> str | None:
    """Which of ccx 2.20's absolute limits refuses the deck whatever its content, or None.

    - gen3dnor estimates each shell node's normal and stops ("size of estimated shell
      normal ... is smaller than 1.e-10") where an element's |d(x)/d(xi) x d(x)/d(eta)|
      at one of its nodes, an area, is under 1e-10 (norshell4/norshell8): a quad a few
      micrometres on a side in metres. Plane elements have their normal given.
    - e_c3d stops ("nonpositive jacobian") where the expanded solid's Jacobian at an
      integration point is under 1e-20: that area times half the thickness, the
      expansion being flat (plane elements; shells of planar faces), at the 2 x 2 points
      of C3D8 / C3D8I / C3D20R (CPS4, S4, S8) or the 3 x 3 of C3D20 (CPS8).
    """
    n = np.asarray(m.cells[1]).shape[1]
    if element.startswith("S") and _areas(m, _XI[:n], _ET[:n]).min() < 1e-10:
        return "gen3dnor: a shell's Jacobian at a node under 1e-10"
    g = (
        np.array([-1, 1]) / np.sqrt(3)
        if n == 4 or element.startswith("S")
        else np.sqrt(0.6) * np.array([-1, 0, 1])
    )
    x, e = np.meshgrid(g, g)
    if _areas(m, x.ravel(), e.ravel()).min() * thickness / 2 < 1e-20:
        return "e_c3d: an expanded element's Jacobian under 1e-20"
    if element == "S4" and _expanded_s4_jacobian(m, thickness) < 1e-20:
        return "e_c3d: an S4 expanded along averaged normals turns inside out"
    return None


def _ccx(m: cadquad.QuadMesh, what: str, tmp: Path) -> None:
    """A tiny static step on the deck through its own sets: held on the first point set,
    pulled by a unit *CLOAD per node of the last; ccx must run it, and the reactions must
    carry the whole load."""
    if len(m.point_sets) < 2:
        return
    names = list(m.point_sets)
    held = "face_0" if "face_0" in names else names[0]  # a shell held on a face
    size = float(np.ptp(m.points, axis=0).max())
    if float(np.ptp(m.points[m.point_sets[held]], axis=0).max()) < 1e-6 * size:
        # Held on a near-point (a side 3.3e-9 long on a part 1 across, case 2905072071) the
        # part turns about it almost freely: ccx's reaction came out -6.22 for a load of 4
        # (the same deck held on a long side: -5.000000 for 5). The solve's limit, not the
        # deck's: hold it on its widest set.
        held = max(names, key=lambda n: float(np.ptp(m.points[m.point_sets[n]], axis=0).max()))
    # Pulled: the last set on the held set's piece of mesh (a part whose curved faces were
    # skipped falls into pieces; a load on another one reaches no support).
    q = m.quads
    edges = np.concatenate([q[:, [0, 1]], q[:, [1, 2]], q[:, [2, 3]], q[:, [3, 0]]])
    graph = scipy.sparse.coo_matrix((np.ones(len(edges)), edges.T), shape=(len(m.points),) * 2)
    piece = scipy.sparse.csgraph.connected_components(graph, directed=False)[1]
    home = piece[m.point_sets[held]]
    same = [n for n in names if n != held and np.isin(piece[m.point_sets[n]], home).all()]
    if not same:
        return
    pulled = same[-1]
    deck = tmp / "job.inp"
    m.write(deck)
    text = deck.read_text()
    kind = text.split("*ELEMENT, TYPE=", 1)[1].split(",", 1)[0]
    shell = kind.startswith("S")
    t = float(np.ptp(m.points, axis=0).max()) / 50
    limit = ccx_limit(m, kind, t)
    if limit:
        LEFT_OUT[f"ccx {limit}"] += 1
        return
    # Translations only: ccx's shell knots report part of a held rotation's reaction apart.
    dofs = "1, 3" if shell else "1, 2"
    # ccx's RF leaves out a load put straight on a held node: count the others.
    loaded = len(np.setdiff1d(m.point_sets[pulled], m.point_sets[held]))
    text += (
        "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n"
        + f"*{'SHELL' if shell else 'SOLID'} SECTION, ELSET=EALL, MATERIAL=STEEL\n{t:.6g}\n"
        + f"*STEP\n*STATIC\n*BOUNDARY\nN_{held}, {dofs}\n*CLOAD\nN_{pulled}, 2, 1.0\n"
        + f"*NODE PRINT, NSET=N_{held}, TOTALS=ONLY\nRF\n*END STEP\n"
    )
    deck.write_text(text)
    r = subprocess.run(["ccx", "-i", "job"], cwd=tmp, capture_output=True, text=True, timeout=600)
    if r.returncode != 0 or "ERROR" in r.stdout:
        line = next((ln for ln in r.stdout.splitlines() if "ERROR" in ln), r.stdout[-300:])
        raise Failure("ccx", f"{what}: {kind}, exit {r.returncode}: {' '.join(line.split())[:300]}")
    dat = (tmp / "job.dat").read_text().split("total force")[-1].split()
    ry = float(dat[-2]) if len(dat) >= 3 else float("nan")
    if not abs(ry + loaded) <= 1e-5 * loaded:
        raise Failure("ccx reaction", f"{what}: {kind}, reaction {ry!r}, load {loaded}")


# -- CLI ---------------------------------------------------------------------------------

CLI_BAD = [
    ["six_sided", "--size", "-1"],
    ["six_sided", "--size", "nan"],
    ["six_sided", "--size", "0"],
    ["six_sided", "--size", "inf"],
    ["six_sided", "--size", "1e-300"],
    ["six_sided", "--divisions", "3"],
    ["six_sided", "--divisions", "0"],
    ["six_sided", "--divisions", "-2"],
    ["six_sided", "--divisions", "x"],
    ["six_sided", "--divisions", "4", "--size", "0.1"],
    ["six_sided", "--scheme", "quad"],
    ["six_sided", "--interior-point", "5,5"],
    ["six_sided", "--interior-point", "nan,0"],
    ["six_sided", "--interior-point", "1"],
    ["six_sided", "--layers", "-1"],
    ["six_sided", "--layers", "x"],
    ["six_sided", "--tolerance", "0.1"],
    ["six_sided", "--element", "C3D8"],
    ["six_sided", "--element", "CPS4", "--second-order", "quad8"],
    ["six_sided", "--dialect", "nastran"],
    ["six_sided", "--refine-size", "0.1"],
    ["six_sided", "--refine-near", "0,0", "--refine-size", "-1"],
    ["six_sided", "--refine-near", "a,b", "--refine-size", "0.1"],
    ["six_sided", "--refine-near", "0,0,0,0,0", "--refine-size", "0.1"],
    ["six_sided", "--growth", "0.5", "--refine-near", "0,0", "--refine-size", "0.1"],
    ["six_sided", "--refine-near-edges", "1", "--refine-size", "0.1"],
    ["six_sided", "--conform"],
    ["six_sided", "--strict"],
    ["nosuchmodel"],
    ["missing.step"],
    ["missing.json"],
    ["@empty.step"],
    ["@garbage.step"],
    ["@garbage.json"],
    ["@bad_coords.json"],
    ["@selfx.json"],
    ["@empty.json"],
    ["@dir"],
]
CLI_OUT = ["m.obj", "m.inp", "m.msh", "m.vtu", "m.xyz", "m.step", "m.ply"]


def run_cli(rng: np.random.Generator, tmp: Path) -> str:
    args = list(CLI_BAD[int(rng.integers(len(CLI_BAD)))])
    files = {
        "empty.step": "",
        "garbage.step": "ISO-10303-21;\nHEADER;\nnot a step\n",
        "garbage.json": "{not json",
        "bad_coords.json": '{"vertices": [[0, 0], [1, "x"], [1, 1]]}',
        "selfx.json": '{"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}',
        "empty.json": '{"vertices": []}',
    }
    if args[0].startswith("@"):
        name = args[0][1:]
        if name == "dir":
            (tmp / "d.step").mkdir(exist_ok=True)
            args[0] = str(tmp / "d.step")
        else:
            (tmp / name).write_text(files[name])
            args[0] = str(tmp / name)
    out = tmp / CLI_OUT[int(rng.integers(len(CLI_OUT)))]
    cmd = [sys.executable, "-m", "cadquad", "mesh", *args, "-o", str(out), "--no-picture"]
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, env=env, timeout=300)
    what = "cadquad mesh " + " ".join(args) + f" -o {out.name}"
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    if r.returncode != 2:
        raise Failure("cli exit", f"{what}: exit {r.returncode}, stderr {r.stderr[-300:]!r}")
    if len(lines) != 1:
        raise Failure("cli stderr", f"{what}: {len(lines)} lines: {r.stderr[-300:]!r}")
    left = [p.name for p in tmp.iterdir() if p.name.startswith(("m.", ".m.", "x.")) or ".tmp" in p.name]
    if left:
        raise Failure("cli partial output", f"{what}: left {left}")
    return what


# -- driver ------------------------------------------------------------------------------


def _show(opts: dict) -> str:
    def one(v):
        if callable(v) and not isinstance(v, cadquad.Refine):
            return "<field>"
        return f"{v:.4g}" if isinstance(v, float) else repr(v)

    return ", ".join(f"{k}={one(v)}" for k, v in opts.items())


def _mesh(domain, what: str, **opts) -> cadquad.QuadMesh | None:
    global LAST
    LAST = what  # what a hang reports
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return cadquad.mesh(domain, **opts)
    except cadquad.errors.InvalidMeshError as e:  # the mesher's own check failed: a bug, not bad input
        raise Failure("mesher invalid", f"{what}: {' '.join(str(e).split())[:300]}") from None
    except CadquadError as e:
        msg = str(e)
        if not msg or "\n" in msg.strip():
            raise Failure("error message shape", f"{what}: {type(e).__name__}: {msg[:300]!r}") from None
        REFUSED[type(e).__name__] += 1
        if VERBOSE:
            print(f"     refused: {type(e).__name__}: {msg[:160]}")
        return None
    except _Hang:
        raise
    except Exception as e:  # noqa: BLE001
        tb = traceback.extract_tb(e.__traceback__)[-1]
        where = f"{Path(tb.filename).name}:{tb.lineno}"
        raise Failure(f"crash {type(e).__name__}", f"{what}: {e} at {where}"[:500]) from None


def _check(m, poly, what) -> None:
    try:
        check_mesh(m, poly)
    except Failure as f:
        raise Failure(f.kind, f"{what}: {f}") from None


def run_case(kind: str, seed: int, tmp: Path) -> str:
    rng = np.random.default_rng(seed)
    if kind == "polygon":
        return run_polygon(rng)[0]
    if kind == "cad":
        return run_cad(rng)[0]
    if kind == "write":
        make = run_cad if rng.random() < 0.3 else run_polygon
        what, m = make(rng)
        if m is not None and len(m.quads) < 200_000:
            run_write(m, what, rng, tmp)
        return what
    if kind == "wide":
        return run_wide(rng)[0]
    if kind == "cadwide":
        return run_cadwide(rng)[0]
    return run_cli(rng, tmp)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--count", type=int, default=200, help="cases per kind")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--case", type=int, default=None, help="run only this case seed (from a failure line)")
    ap.add_argument("-v", action="store_true", help="print every case")
    a = ap.parse_args(argv)
    kinds = a.kinds.split(",")
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:  # else an unknown kind ran as the last one (cli), under the wrong name
        ap.error(f"unknown kind(s) {', '.join(unknown)}; choose from {','.join(KINDS)}")
    global VERBOSE
    VERBOSE = a.v
    tried: collections.Counter = collections.Counter()
    failed: collections.Counter = collections.Counter()
    signal.signal(signal.SIGALRM, _alarm)
    for i in range(a.count):
        for kind in kinds:
            seed = a.case if a.case is not None else a.seed * 1_000_003 + i * 7919 + kinds.index(kind)
            tried[kind] += 1
            with tempfile.TemporaryDirectory(prefix="fuzz_") as tmp:
                signal.alarm(CASE_SECONDS)
                try:
                    what = run_case(kind, seed, Path(tmp))
                    if a.v:
                        print(f"ok   {kind:8s} case {seed}: {what}", flush=True)
                except Failure as f:
                    failed[(kind, f.kind)] += 1
                    print(f"FAIL {kind:8s} case {seed} [{f.kind}]: {f}", flush=True)
                except _Hang:
                    failed[(kind, "hang")] += 1
                    print(f"FAIL {kind:8s} case {seed} [hang > {CASE_SECONDS} s]: {LAST}", flush=True)
                finally:
                    signal.alarm(0)
        if a.case is not None:
            break
    print("\nsummary")
    for kind in kinds:
        bad = {k: v for (kk, k), v in failed.items() if kk == kind}
        print(f"  {kind:8s} {tried[kind]:5d} cases, {sum(bad.values()):4d} failures  {dict(bad) or ''}")
    print(f"  refused with a CadquadError (not failures): {dict(REFUSED)}")
    if LEFT_OUT:
        print(f"  checks left out, a tool's own limit (not failures): {dict(LEFT_OUT)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
