"""cadquad.kernels.topology on small hand-made meshes: edge keys, tables, boundaries, rings."""

import numpy as np

from cadquad.kernels import topology as t

# Two by two quads on a 3 x 3 grid of nodes (node = 3 row + column), counter-clockwise.
GRID = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])


def test_edge_table_counts_every_edge_once():
    edges, counts = t.edge_table(GRID, 9)
    assert len(edges) == 12  # Euler: V - E + F = 9 - 12 + 4 = 1, a disc
    assert (edges[:, 0] < edges[:, 1]).all()
    assert sorted(counts.tolist()) == [1] * 8 + [2] * 4  # the 4 inner edges are shared
    inner = {tuple(e) for e in edges[counts == 2].tolist()}
    assert inner == {(1, 4), (3, 4), (4, 5), (4, 7)}


def test_boundary_edges_and_ring():
    b = t.boundary_edges(GRID, 9)
    assert len(b) == 8 and 4 not in b  # the centre node is on no boundary edge
    assert t.boundary_ring(GRID, 9).tolist() == [0, 1, 2, 5, 8, 7, 6, 3]


def test_directed_once_sees_a_flipped_quad():
    assert t.directed_once(GRID, 9)
    flipped = GRID.copy()
    flipped[1] = flipped[1][[0, 3, 2, 1]]  # quad 1 clockwise: it runs 1 -> 4, as quad 0 does
    assert not t.directed_once(flipped, 9)


def test_edge_keys_and_find():
    keys = t.edge_keys(np.array([[5, 2], [2, 5], [0, 8]]), 9)
    assert keys.tolist() == [2 * 9 + 5, 2 * 9 + 5, 8]
    table = np.sort(t.edge_keys(t.edge_table(GRID, 9)[0], 9))
    pos, found = t.find(table, t.edge_keys(np.array([[4, 1], [0, 8]]), 9))
    assert found.tolist() == [True, False] and table[pos[0]] == 1 * 9 + 4


def test_incidence_lists_each_nodes_quads():
    order, counts, starts = t.incidence(GRID, 9)
    assert counts.tolist() == [1, 2, 1, 2, 4, 2, 1, 2, 1]
    around_centre = sorted((order[starts[4] : starts[4] + counts[4]] // 4).tolist())
    assert around_centre == [0, 1, 2, 3]


def test_sides_of_triangles_and_quads():
    assert t.sides(np.array([[0, 1, 2]])).tolist() == [[0, 1], [1, 2], [2, 0]]
    assert t.sides(GRID).shape == (16, 2)
