"""Transition patches of the sized mapped scheme: 3-to-1 template rows and columns
(``cadquad/schemes/mapped/transition.py``), the relaxed interval assignment that allows
them (``intervals.relaxed``) and the meshes made with them."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

import cadquad
from cadquad._base.tolerance import TOL
from cadquad.api import MAPPED_BLOWUP
from cadquad.kernels.geometry import scaled_jacobian
from cadquad.kernels.validity import strictly_convex
from cadquad.schemes.mapped import graded, grid, layouts, transition
from cadquad.schemes.mapped.intervals import needed, relaxed
from cadquad.schemes.mapped.transition import patch_counts, patch_grid, templates

from helpers import check_mesh


def _rule(p: int, q: int) -> bool:
    """Opposite counts a transition patch joins (equal, or of one parity, the larger at most 3 x the smaller - 2)."""
    return p == q or ((p - q) % 2 == 0 and max(p, q) <= 3 * min(p, q) - 2)


# Every patch of up to 8 pieces a side with unequal opposite counts the rule allows.
COUNTS = [
    n
    for n in itertools.product(range(1, 9), repeat=4)
    if (n[0] != n[2] or n[1] != n[3]) and _rule(n[0], n[2]) and _rule(n[1], n[3])
]


def _patch(n, corners):
    """The patch with side counts ``n`` (bottom, right, top, left) on a quadrilateral:
    its sides' ids (shared corners), their points, and the boundary's directed edges."""
    c = np.asarray(corners, dtype=float)
    ends = [(0, 1), (1, 2), (3, 2), (0, 3)]
    pts = [c[i] for i in range(4)]
    ids = []
    for (i, j), k in zip(ends, n, strict=True):
        inner = list(range(len(pts), len(pts) + k - 1))
        pts += [c[i] + (c[j] - c[i]) * t / k for t in range(1, k)]
        ids.append(np.array([i, *inner, j]))
    xy = tuple(np.array(pts)[i] for i in ids)
    ring = np.concatenate([ids[0][:-1], ids[1][:-1], ids[2][::-1][:-1], ids[3][::-1][:-1]])
    return tuple(ids), xy, np.array(pts), np.stack([ring, np.roll(ring, -1)], axis=1)


@pytest.mark.parametrize("graded", [False, True])
@pytest.mark.parametrize("thresholds", [(1, 1), (99, 99)])
def test_every_transition_patch_is_conforming_convex_and_counted(thresholds, graded, monkeypatch):
    monkeypatch.setattr(transition, "GRADED", graded)  # graded: stacked sub-patches where they save quads
    monkeypatch.setattr(transition, "PLACE_TEMPLATES", graded)  # (and the templates' nodes placed)
    corners = [(0.0, 0.0), (3.0, 0.2), (2.6, 2.1), (0.3, 2.4)]
    area = shapely.Polygon(corners).area
    for n in COUNTS:
        ids, xy, pts, boundary = _patch(n, corners)
        new, quads = patch_grid(ids, xy, len(pts), thresholds)
        inner, count = patch_counts(n, thresholds)
        assert (len(new), len(quads)) == (inner, count), n
        p = np.vstack([pts, new])
        assert set(np.unique(quads)) == set(range(len(p))), n  # every node used, no other
        q = p[quads] - p[quads[:, :1]]
        e = np.roll(q, -1, axis=1) - q
        cross = np.roll(e, 1, axis=1)[..., 0] * e[..., 1] - np.roll(e, 1, axis=1)[..., 1] * e[..., 0]
        assert np.all(cross > 0), n  # strictly convex, counter-clockwise
        directed = quads[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2)
        assert len(np.unique(directed, axis=0)) == len(directed), n
        und, cnt = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
        assert set(cnt.tolist()) <= {1, 2}, n
        # Its boundary is exactly the sides' pieces, directed as the patch runs (CCW).
        outer = {tuple(d) for d in directed.tolist()} - {tuple(d[::-1]) for d in directed.tolist()}
        assert outer == {tuple(d) for d in boundary.tolist()}, n
        d1, d2 = q[:, 2] - q[:, 0], q[:, 3] - q[:, 1]
        assert 0.5 * float(np.sum(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])) == pytest.approx(
            area, rel=1e-12
        )


def test_the_templates_are_spread_evenly():
    for c in range(1, 40):
        for t in range(c + 1):
            mark = templates(c + 2 * t, c)
            assert mark.sum() == t
            if 2 * t <= c:  # never two side by side
                assert not np.any(mark[1:] & mark[:-1]), (c, t)


def test_a_template_row_joins_three_pieces_to_one_with_two_nodes_half_way():
    # A 5 x 1 strip, bottom 5 pieces, top 3, sides 1: the middle top piece is a template
    # (over bottom pieces 1..4), the others plain quads: 2 + 4 quads, two new nodes.
    ids, xy, pts, _ = _patch((5, 1, 3, 1), [(0, 0), (5, 0), (5, 1), (0, 1)])
    new, quads = patch_grid(ids, xy, len(pts), (1, 1))
    assert len(quads) == 6
    t1, t2 = 5 / 3, 10 / 3  # the template's top corners' x
    # Half-way up, between the 2nd and 3rd fine nodes (x = 2, 3) and the top's thirds.
    np.testing.assert_allclose(
        new, [[0.5 * (2 + (2 * t1 + t2) / 3), 0.5], [0.5 * (3 + (t1 + 2 * t2) / 3), 0.5]]
    )


def _polygon(family: str, rng: np.random.Generator) -> np.ndarray:
    """Random convex polygons of the six families of ``benchmarks/mapped_vs_blossom.py``."""

    def ellipse(k: int, aspect: float) -> np.ndarray:
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        return np.c_[np.cos(ang), aspect * np.sin(ang)]

    def hull(xy: np.ndarray) -> np.ndarray:
        return np.asarray(shapely.MultiPoint(xy).convex_hull.exterior.coords)[:-1][::-1]

    if family == "round":
        return hull(ellipse(int(rng.integers(5, 17)), 1.0))
    if family == "thin":
        return hull(ellipse(int(rng.integers(4, 13)), float(np.exp(rng.uniform(np.log(0.1), np.log(0.5))))))
    if family == "many":
        return hull(ellipse(int(rng.integers(20, 65)), float(rng.uniform(0.33, 1.0))))
    if family == "near-triangle":
        tri = ellipse(3, 1.0)
        cut = [tri[i] + t * (tri[(i + 1) % 3] - tri[i]) for i in range(3) for t in (0.1, 0.9)]
        return hull(np.vstack([tri[[0]], np.array(cut)[rng.random(6) < 0.3], tri[1:]]))
    if family == "collinear":
        base = hull(ellipse(int(rng.integers(3, 9)), float(rng.uniform(0.3, 1.0))))
        out = []
        for i in range(len(base)):  # a loop over polygon sides
            out.append(base[i])
            if rng.random() < 0.6:
                out.append(base[i] + 0.5 * (base[(i + 1) % len(base)] - base[i]))
        return np.array(out)
    xy = rng.uniform(0, 1, (int(rng.integers(6, 41)), 2)) * [1.0, float(rng.uniform(0.25, 1.0))]
    return hull(xy)


FAMILIES = ("round", "thin", "many", "near-triangle", "collinear", "hull")


def sized_checked(v: np.ndarray, rng: np.random.Generator) -> tuple[cadquad.QuadMesh, float]:
    """``cadquad.mesh(v, size=h)`` at a random ``area / h^2`` in 30..1500, and ``h``: the mesh
    valid, conforming, strictly convex, covering ``v`` once, no edge over ``h``, and a
    mapped mesh without fallback within the count cap."""
    area = shapely.Polygon(v).area
    h = math.sqrt(area / float(np.exp(rng.uniform(np.log(30), np.log(1500)))))
    m = cadquad.mesh(v, size=h)
    m.validate()
    check_mesh(m, v)
    ends = m.points[m.edges]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= h * (1 + TOL.size)
    if m.scheme == "mapped" and not m.info.fallbacks:
        assert len(m.quads) <= MAPPED_BLOWUP * area / h**2 + 1e-9
    return m, h


@pytest.mark.parametrize("family", FAMILIES)
def test_sized_meshes_with_transitions_keep_every_invariant(family, monkeypatch):
    # Transitions wherever they need fewer quads (not only where the tied counts are over
    # the cap), so most of these meshes have template rows.
    monkeypatch.setattr(grid, "RESCUE_ONLY", False)
    rng = np.random.default_rng(13 + FAMILIES.index(family))
    changed = 0
    for _ in range(8):
        v = _polygon(family, rng)
        m, h = sized_checked(v, rng)
        if m.scheme == "mapped" and not m.info.fallbacks:
            monkeypatch.setattr(layouts, "TRANSITIONS", False)
            tied = cadquad.mesh(v, size=h)
            monkeypatch.setattr(layouts, "TRANSITIONS", True)
            changed += len(tied.quads) != len(m.quads)
    # The round, thin and near-triangle draws' template layouts fall under TRANSITION_MIN_SJ
    # once refined (0.34-0.35, or a collinear corner) and give way; these families keep some.
    if family in ("collinear", "hull"):
        assert changed, "no mesh of the family used a transition patch"


def test_relaxed_counts_meet_the_rules_and_the_size():
    rng = np.random.default_rng(5)
    for _ in range(20):
        v = _polygon(str(rng.choice(FAMILIES)), rng)
        area = shapely.Polygon(v).area
        h = math.sqrt(area / 300)
        for lay in layouts.layouts(v, [v.mean(axis=0)], h, sized=True):
            if lay is None:
                continue
            lay.relax(h, dense=False)
            for left, right in lay.constraints():
                assert _rule(sum(lay.count[k] for k in left), sum(lay.count[k] for k in right)), lay.name
            for key, poly in lay.sides.items():
                assert lay.count[key] >= needed(poly, h), (lay.name, key)


def test_relaxed_keeps_a_short_side_coarse():
    # A trapezoid, bottom 3 and top 1 long: tied, the top takes the bottom's six pieces;
    # relaxed, four (one template), never fewer than its own need.
    c = {
        (0, 1): [[0, 0], [3, 0]],
        (1, 2): [[3, 0], [2, 1]],
        (3, 2): [[1, 1], [2, 1]],
        (0, 3): [[0, 0], [1, 1]],
    }
    c = {k: np.array(p, dtype=float) for k, p in c.items()}
    n = relaxed(c, [([(0, 1)], [(3, 2)]), ([(1, 2)], [(0, 3)])], 0.5)
    assert (n[(0, 1)], n[(3, 2)]) == (6, 4)


# A thin polygon (an ellipse's 9 vertices, about 2:1) that ended "pieces" (too-fine:
# every tied layout over 2 x area / h^2) before transition patches.
THIN = [
    [0.556159, 0.475682],
    [-0.359583, 0.296242],
    [-0.727753, 0.093298],
    [-0.748699, 0.077465],
    [-0.880164, -0.046308],
    [-0.946387, -0.151124],
    [-0.750614, -0.445361],
    [0.031001, -0.406711],
    [0.659316, -0.140574],
]


def test_a_polygon_too_fine_for_tied_counts_is_mapped_with_transitions(monkeypatch):
    h = 0.15929870958291226
    area = shapely.Polygon(THIN).area
    monkeypatch.setattr(layouts, "TRANSITIONS", False)
    before = cadquad.mesh(THIN, size=h)  # tied, over the cap: kept over it, or the pieces
    assert before.info.decisions or "too-fine" in before.info.fallbacks[0].why
    monkeypatch.setattr(layouts, "TRANSITIONS", True)
    m = cadquad.mesh(THIN, size=h)
    assert m.scheme == "mapped" and m.info.fallbacks == () and m.info.decisions == ()
    m.validate()
    check_mesh(m, THIN)
    assert len(m.quads) <= MAPPED_BLOWUP * area / h**2
    ends = m.points[m.edges]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= h * (1 + TOL.size)


def test_a_sized_mesh_mapped_with_tied_counts_keeps_them(monkeypatch):
    # moin at area / h^2 = 3000: the size loop's second grid (h 3 % tighter) found its
    # tied layout over the cap; a layout with templates (0.50 worst) must not replace the
    # tied layout chosen afresh (0.71 worst), as it did before the rescue-only rule.
    v = np.asarray(cadquad.models.load("moin").vertices, dtype=float)
    h = math.sqrt(shapely.Polygon(v).area / 3000)
    m = cadquad.mesh("moin", size=h)
    monkeypatch.setattr(layouts, "TRANSITIONS", False)
    tied = cadquad.mesh("moin", size=h)
    assert np.array_equal(m.points, tied.points) and np.array_equal(m.quads, tied.quads)


def test_a_rescue_below_the_quality_floor_falls_back(monkeypatch):
    # An ellipse's 8 vertices: with templates a layout fits under the cap, but its worst
    # quad (0.36 coarse) is below TRANSITION_MIN_SJ: the pieces, as before.
    v = [
        [-0.999843, 0.01772],
        [-0.979294, -0.202444],
        [-0.943585, -0.33113],
        [-0.475466, -0.879734],
        [-0.429576, -0.903031],
        [-0.200694, -0.979654],
        [0.91538, -0.402591],
        [0.985398, 0.170268],
    ]
    h = 0.03968455627235439
    m = cadquad.mesh(v, size=h)
    assert m.scheme == "pieces" and "too-fine" in m.info.fallbacks[0].why
    monkeypatch.setattr(grid, "TRANSITION_MIN_SJ", 0.0)
    assert cadquad.mesh(v, size=h).scheme == "mapped"  # the floor, not the cap, refused it


@pytest.mark.parametrize("name", ["six_sided", "eight_sided", "moin", "triangle", "equilateral_triangle"])
def test_divisions_meshes_do_not_change(name, monkeypatch):
    m = cadquad.mesh(name, scheme="mapped", divisions=6)
    monkeypatch.setattr(layouts, "TRANSITIONS", False)
    tied = cadquad.mesh(name, scheme="mapped", divisions=6)
    assert np.array_equal(m.points, tied.points) and np.array_equal(m.quads, tied.quads)


@pytest.mark.parametrize("family", FAMILIES)
def test_sized_meshes_with_graded_transitions_keep_every_invariant(family, monkeypatch):
    # Graded transition patches (stacked sub-patches), wherever they need fewer quads.
    monkeypatch.setattr(grid, "RESCUE_ONLY", False)
    monkeypatch.setattr(transition, "GRADED", True)
    rng = np.random.default_rng(29 + FAMILIES.index(family))
    split = 0
    for _ in range(6):
        v = _polygon(family, rng)
        m, h = sized_checked(v, rng)
        # Every layout with graded patches at h, built (not only the chosen one): conforming
        # and counted as its counts said, whether or not its quads are good enough to be taken.
        for lay in layouts.layouts(v - v.mean(axis=0), [np.zeros(2)], h, sized=True, relax_over=0.0):
            if lay is None or not lay.thresholds:
                continue
            nodes, quads = grid.layout_counts(lay)
            pts, q = grid.refine_layout(lay)
            assert (len(pts), len(q)) == (nodes, quads)
            assert set(np.unique(q)) == set(range(len(pts)))
            und, cnt = np.unique(
                np.sort(q[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 2), axis=1), axis=0, return_counts=True
            )
            assert set(cnt.tolist()) <= {1, 2}
            split += any(
                graded.plan(*transition._framed(n, *transition._plan(n, t)), None) is not None
                for n, t in (
                    ((lay.divisions(a, b), lay.divisions(b, c), lay.divisions(d, c), lay.divisions(a, d)), th)
                    for (a, b, c, d), th in zip(lay.patches, lay.thresholds, strict=True)
                )
                if n[0] != n[2] or n[1] != n[3]
            )
    assert split, "no layout of the family had a graded patch"


def test_graded_patches_give_an_equilateral_triangle_fewer_quads(monkeypatch):
    # The kites of an equilateral triangle: half-sides 0.5 L against spokes 0.29 L. One
    # template row per patch carries the half-side's count across (no fewer quads than
    # tied); stacked sub-patches step the counts down through the depth.
    v = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]])
    v -= v.mean(axis=0)
    h = 0.02
    counts = {}
    for on in (False, True):
        monkeypatch.setattr(transition, "GRADED", on)
        lay = layouts.layouts(v, [np.zeros(2)], h, sized=True, relax_over=0.0)[0]
        # (one row saves nothing here: the layout keeps its tied counts)
        assert lay.name.startswith("kites") and bool(lay.thresholds) == on
        pts, quads = grid.refine_layout(lay)
        xy = pts[quads]
        assert strictly_convex(xy)
        ends = xy - np.roll(xy, 1, axis=1)
        assert np.hypot(ends[..., 0], ends[..., 1]).max() <= 1.1 * h  # (the size loop takes the rest)
        counts[on] = len(quads)
    assert counts[True] < 0.9 * counts[False]


def test_placed_template_nodes_never_lower_a_patch_worst_quad(monkeypatch):
    # Each template's inner nodes are the best of candidates that include the half-way
    # points, and the other quads do not move: a patch's worst quad is never lower, and
    # on skewed patches it is higher somewhere.
    rng = np.random.default_rng(3)
    raised = 0
    for n in COUNTS[::7]:
        corners = np.array([(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)]) + rng.uniform(-0.5, 0.5, (4, 2))
        ids, xy, pts, _ = _patch(n, corners)
        worst = []
        for place in (False, True):
            monkeypatch.setattr(transition, "PLACE_TEMPLATES", place)
            new, quads = patch_grid(ids, xy, len(pts), (1, 1))
            worst.append(float(scaled_jacobian(np.vstack([pts, new])[quads]).min()))
        assert worst[1] >= worst[0] - 1e-12, n
        raised += worst[1] > worst[0] + 1e-6
    assert raised
