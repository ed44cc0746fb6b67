"""The paper's closed-form counts, and their generalisation to k-gons (README)."""

import numpy as np
import pytest

import cadquad

from helpers import check_mesh, quad_count


def regular(k, r=1.0, phase=0.3):
    t = phase + 2 * np.pi * np.arange(k) / k
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


@pytest.mark.parametrize("n", [2, 4, 6, 8, 10, 16])
def test_quadrilateral_counts(n):
    # The paper: 3n^2/2 quads and (n+1)^2 + n^2/2 nodes.
    m = cadquad.mesh([(1, 1), (5, 2), (4, 4), (2, 5)], divisions=n, scheme="quads")
    assert len(m.quads) == 3 * n * n // 2
    assert len(m.points) == (n + 1) ** 2 + n * n // 2
    assert len(m.triangles6) == n * n // 2
    check_mesh(m, [(1, 1), (5, 2), (4, 4), (2, 5)])


@pytest.mark.parametrize("n", [2, 4, 6, 8, 12])
@pytest.mark.parametrize("scheme", ["quads", "fan"])
def test_triangle_counts(n, scheme):
    # The paper: n = 2m gives 3m^2 quads and (n+1)(n+2)/2 + m^2 nodes.
    mm = n // 2
    tri = [(0, 0), (1, 0), (0.5, np.sqrt(3) / 2)]
    m = cadquad.mesh(tri, divisions=n, scheme=scheme)
    assert len(m.quads) == 3 * mm * mm
    assert len(m.points) == (n + 1) * (n + 2) // 2 + mm * mm
    check_mesh(m, tri)


@pytest.mark.parametrize("k", [3, 4, 5, 6, 7, 8, 11, 24])
@pytest.mark.parametrize("n", [2, 4, 6])
@pytest.mark.parametrize("scheme", ["quads", "fan"])
def test_k_gon_counts(k, n, scheme):
    poly = regular(k)
    m = cadquad.mesh(poly, divisions=n, scheme=scheme)
    quads, nodes = quad_count(k, n, scheme)
    assert (len(m.quads), len(m.points)) == (quads, nodes)
    assert len(m.triangles6) * 3 == len(m.quads)
    # One point set and one edge set per side, each with n edges.
    assert len(m.point_sets) == k and len(m.edge_sets) == k
    assert all(len(s) == n + 1 for s in m.point_sets.values())
    check_mesh(m, poly)


@pytest.mark.parametrize("k", [3, 4, 5])
@pytest.mark.parametrize("scheme", ["quads", "fan"])
def test_given_interior_point_decomposes_around_it(k, scheme):
    poly = regular(k)
    m = cadquad.mesh(poly, divisions=4, scheme=scheme, interior_point=(0.05, -0.02))
    assert (len(m.quads), len(m.points)) == quad_count(k, 4, scheme, with_point=True)
    assert m.interior_point.tolist() == [0.05, -0.02]
    assert 0.05 in m.points[:, 0] and np.any(np.all(m.points == [0.05, -0.02], axis=1))
    check_mesh(m, poly)


def test_subregions_follow_the_paper():
    # An eight-sided polygon gives four quadrilateral subregions (Figs 7-8);
    # a seven-sided one three quadrilaterals and a triangle; the fan one triangle per side.
    assert [len(s) for s in cadquad.mesh("eight_sided", scheme="quads").subregions] == [4, 4, 4, 4]
    assert sorted(len(s) for s in cadquad.mesh("seven_sided", scheme="quads").subregions) == [3, 4, 4, 4]
    assert [len(s) for s in cadquad.mesh("eight_sided", scheme="fan").subregions] == [3] * 8
    assert [len(s) for s in cadquad.mesh("quadrilateral", scheme="quads").subregions] == [4]
