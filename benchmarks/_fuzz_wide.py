"""Inputs the first four kinds of ``fuzz.py`` never make (session 28), drawn from a seed.

- :func:`wide_polygon`: rings that nearly touch or touch exactly (two holes, a hole and the
  outline, a notch's tip and its own far side: gaps 1e-10 .. 1e-2 of the size of the
  domain), near-duplicate vertices off the side (1e-16 .. 1e-6), scales 1e-200 .. 1e200
  and offsets up to 1e10 times the domain's size; with a ``Refine`` near a hole, a gap or
  a line, rows (``layers`` 1-3), a size far beyond the domain (up to 1.8e308), and a
  second-order kind to check too.
- :func:`wide_part`: build123d plates whose holes nearly touch each other or the outline,
  faces with a tiny edge (1e-7 .. 1e-2 of the part), tiny fillets and chamfers; graded by
  ``Refine`` near edges, with rows, and a second-order kind.

Each returns what ``fuzz.py`` meshes and checks: the domain, the shapely polygon it must
cover (``None`` for CAD), a note, the ``mesh()`` options and the second-order kind.
"""

from __future__ import annotations

import numpy as np
import shapely

import cadquad

SECOND = ("quad8", "quad9", "triangle6")


def _outer(rng: np.random.Generator) -> np.ndarray:
    """A rectangle (its sides on x = 0 and y = 0, so a vertex put there touches exactly) or
    a jittered convex k-gon, about 4 across."""
    if rng.random() < 0.5:
        w, h = rng.uniform(2, 6), rng.uniform(2, 6)
        return np.array([(0, 0), (w, 0), (w, h), (0, h)], float)
    k = int(rng.integers(5, 13))
    t = np.sort(np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.normal(0, 0.3 / k, k))
    ring = 2.0 * np.column_stack([np.cos(t), np.sin(t)]) + 2.0
    return np.asarray(shapely.convex_hull(shapely.MultiPoint(ring)).exterior.coords)[:-1]


def _hole(rng: np.random.Generator, at, r: float) -> np.ndarray:
    kind = int(rng.integers(3))
    if kind == 0:  # a polygonal circle
        n = int(rng.choice([8, 16, 32, 64]))
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    elif kind == 1:  # a square
        t = np.pi / 4 + np.linspace(0, 2 * np.pi, 4, endpoint=False)
    else:  # a triangle
        t = rng.uniform(0, 2 * np.pi) + np.linspace(0, 2 * np.pi, 3, endpoint=False)
    return np.asarray(at) + r * np.column_stack([np.cos(t), np.sin(t)])


def _gap(rng: np.random.Generator, diam: float) -> float:
    """0 (touching exactly) one time in six, else 1e-10 .. 1e-2 of ``diam``."""
    return 0.0 if rng.random() < 1 / 6 else diam * 10.0 ** rng.uniform(-10, -2)


def _near_touching(rng: np.random.Generator):
    """(exterior, holes, where the gap is, note): holes (or a notch) ``gap`` from the rest."""
    outer = _outer(rng)
    diam = float(np.hypot(*np.ptp(outer, axis=0)))
    poly = shapely.Polygon(outer)
    c = np.asarray(poly.centroid.coords[0])
    gap = _gap(rng, diam)
    u = rng.random()
    if u < 0.4:  # two holes, the second's leftmost vertex `gap` right of the first's rightmost
        r1, r2 = rng.uniform(0.2, 0.6, 2)
        h1 = _hole(rng, c - (r1, 0), r1)
        h2 = _hole(rng, (0, 0), r2)
        h2 = h2 + (
            h1[:, 0].max() + gap - h2[:, 0].min(),
            h1[np.argmax(h1[:, 0]), 1] - h2[np.argmin(h2[:, 0]), 1],
        )
        if not poly.buffer(-1e-3).contains(shapely.MultiPoint(np.concatenate([h1, h2]))):
            return outer, [h1], c, f"one hole (two did not fit), gap {gap:.3g}"
        return outer, [h1, h2], h1[np.argmax(h1[:, 0])], f"two holes {gap:.3g} apart"
    if u < 0.7:  # a triangle hole whose tip is `gap` from the outline's lowest side point
        i = int(np.argmin(outer[:, 1]))
        a, b = outer[i], outer[(i + 1) % len(outer)]
        f = rng.uniform(0.3, 0.7)
        p = a + f * (b - a)
        n = np.array([-(b - a)[1], (b - a)[0]]) / np.hypot(*(b - a))
        if np.dot(n, c - p) < 0:  # inward
            n = -n
        tip = p + gap * n
        w = rng.uniform(0.1, 0.5)
        t = np.array([-(n[1]), n[0]])
        hole = np.array([tip, tip + 0.8 * n + w * t, tip + 0.8 * n - w * t])
        if not poly.contains(shapely.Polygon(hole)) and gap > 0:
            return outer, [], p, "no hole (it did not fit)"
        return outer, [hole], tip, f"a hole {gap:.3g} from the outline"
    # a notch cut in from the right whose tip comes `gap` from the left side of a rectangle
    w, h = rng.uniform(2, 6), rng.uniform(2, 6)
    y, half = rng.uniform(0.3, 0.7) * h, rng.uniform(0.005, 0.2) * h
    ring = np.array([(0, 0), (w, 0), (w, y - half), (gap, y), (w, y + half), (w, h), (0, h)], float)
    return ring, [], np.array([gap, y]), f"a notch's tip {gap:.3g} from its far side"


def _near_duplicate(rng: np.random.Generator, ring: np.ndarray) -> np.ndarray:
    """A vertex inserted 1e-16 .. 1e-6 of the ring's size off another, in any direction."""
    diam = float(np.hypot(*np.ptp(ring, axis=0)))
    i = int(rng.integers(len(ring)))
    d = diam * 10.0 ** rng.uniform(-16, -6) * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)])
    return np.insert(ring, i + 1, ring[i] + d, axis=0)


def wide_polygon(rng: np.random.Generator):
    """(domain, shapely polygon, note, options, second-order kind)."""
    outer, holes, spot, note = _near_touching(rng)
    if rng.random() < 0.25:
        outer = _near_duplicate(rng, outer)
        note += ", a near-duplicate vertex"
    u = rng.random()
    if u < 0.15:
        scale = 10.0 ** rng.uniform(-200, 200)
    elif u < 0.5:
        scale = 10.0 ** rng.uniform(-12, 12)
    else:
        scale = 1.0
    offset = np.zeros(2)
    if rng.random() < 0.3:
        offset = rng.uniform(-1, 1, 2) * 10.0 ** rng.uniform(0, 10) * scale
    outer = outer * scale + offset
    holes = [h * scale + offset for h in holes]
    spot = np.asarray(spot) * scale + offset
    poly = shapely.Polygon(outer, holes)
    domain = poly if holes or rng.random() < 0.3 else [tuple(p) for p in outer]
    diam = float(np.hypot(*np.ptp(outer, axis=0)))
    opts: dict = {}
    scheme = [None, "pieces", "triangles", "mapped", "quads"][int(rng.integers(5))]
    if scheme is not None:
        opts["scheme"] = scheme
    size = diam / float(rng.choice([5, 10, 20, 40]))
    v = rng.random()
    if v < 0.5:
        opts["size"] = size
    elif v < 0.9:
        near = [spot[None, :], poly.interiors[0] if holes else poly.exterior, shapely.LineString(outer[:2])]
        pick = near[int(rng.integers(len(near)))]
        growth = float(rng.choice([1.1, 1.5, 2.0]))
        opts["size"] = cadquad.Refine(near=pick, size=size / float(rng.choice([3, 10, 30])), growth=growth)
    else:
        opts["divisions"] = int(rng.choice([2, 4, 8]))
    if rng.random() < 0.4 and scheme in (None, "pieces", "triangles"):
        opts["layers"] = int(rng.integers(1, 4))
    if rng.random() < 0.2:
        opts["smooth"] = [True, False, "laplace", "condition"][int(rng.integers(4))]
    second = SECOND[int(rng.integers(3))] if rng.random() < 0.6 else None
    if rng.random() < 0.05 and "size" in opts:  # far beyond the domain, up to float64's largest
        # (10.0 ** 320 overflows a Python float: the power in numpy, inf clipped to the largest)
        with np.errstate(over="ignore"):
            opts["size"] = float(
                min(diam * np.float64(10.0) ** rng.uniform(1, 320), np.finfo(np.float64).max)
            )
    return domain, poly, f"{note}, scale {scale:.3g}", opts, second


def wide_part(rng: np.random.Generator):
    """(build123d shape, note, options, second-order kind)."""
    import build123d as bd

    s = 10.0 ** rng.uniform(-3, 3)
    lx, ly, lz = rng.uniform(1, 4, 3) * s
    kind = int(rng.integers(4))
    diam = float(np.hypot(lx, ly))
    if kind == 0:  # two holes nearly touching
        r1, r2 = rng.uniform(0.08, 0.2, 2) * min(lx, ly)
        gap = diam * 10.0 ** rng.uniform(-8, -2)
        x1 = -r1
        sketch = bd.Rectangle(lx, ly) - bd.Pos(x1, 0) * bd.Circle(r1) - bd.Pos(r2 + gap, 0) * bd.Circle(r2)
        note = f"plate, two holes {gap:.3g} apart"
    elif kind == 1:  # a hole nearly touching the outline
        r = rng.uniform(0.08, 0.25) * min(lx, ly)
        gap = diam * 10.0 ** rng.uniform(-8, -2)
        sketch = bd.Rectangle(lx, ly) - bd.Pos(-lx / 2 + r + gap, 0) * bd.Circle(r)
        note = f"plate, a hole {gap:.3g} from its side"
    elif kind == 2:  # a face with a tiny edge
        eps = diam * 10.0 ** rng.uniform(-7, -2)
        pts = [(0, 0), (lx, 0), (lx, ly), (lx - eps, ly + eps * rng.uniform(-0.5, 0.5)), (0, ly)]
        sketch = bd.Face(bd.Wire.make_polygon([bd.Vector(*p) for p in pts], close=True))
        note = f"a face with an edge {eps:.3g} long"
    else:  # a tiny fillet or chamfer
        r = min(lx, ly, lz) * 10.0 ** rng.uniform(-5, -1.5)
        box = bd.Box(lx, ly, lz) - bd.Cylinder(0.2 * min(lx, ly), 2 * lz)
        try:
            if rng.random() < 0.5:
                shape = bd.fillet(box.edges().filter_by(bd.Axis.Z), radius=r)
                note = f"box, fillets {r:.3g}"
            else:
                shape = bd.chamfer(box.edges().filter_by(bd.Axis.Z), length=r)
                note = f"box, chamfers {r:.3g}"
        except Exception:  # noqa: BLE001  (OpenCascade refuses some: not cadquad's)
            shape, note = box, "box (OpenCascade refused the fillet)"
        sketch = None
    if sketch is not None:
        shape = bd.extrude(sketch, amount=lz) if rng.random() < 0.5 else sketch.faces()[0]
    d = float(shape.bounding_box().diagonal)
    opts: dict = {"size": d / float(rng.choice([6, 12, 25]))}
    if rng.random() < 0.4:
        edges = shape.edges()
        pick = [edges[int(i)] for i in rng.choice(len(edges), size=min(2, len(edges)), replace=False)]
        opts["size"] = cadquad.Refine(near=pick, size=opts["size"] / float(rng.choice([3, 10])))
    if rng.random() < 0.4:
        opts["layers"] = int(rng.integers(1, 3))
    second = ("quad8", "quad9")[int(rng.integers(2))] if rng.random() < 0.6 else None
    return shape, note, opts, second
