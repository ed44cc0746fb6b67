"""cadquad.kernels.higher and .renumber on hand-made arrays: second order, RCM, bandwidth."""

import numpy as np
import pytest

from cadquad.kernels import higher, renumber, topology

P = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]])
Q = np.array([[0, 1, 4, 3], [1, 2, 5, 4]])


def test_quad8_puts_one_node_on_every_edge_shared_edges_once():
    edges = topology.edge_table(Q, 6)[0]
    pts, el, sets, _ = higher.second_order(P, Q, edges, "quad8", {"bottom": [0, 1, 2]})
    assert el.shape == (2, 8) and len(pts) == 6 + 7  # 7 edges, the middle one shared
    # Quad 0's side 1 (nodes 1 -> 4) and quad 1's side 3 (4 -> 1) share their mid-edge node.
    assert el[0, 5] == el[1, 7]
    assert pts[el[0, 5]].tolist() == [1.0, 0.5]
    assert (pts[el[:, 4:]] == 0.5 * (pts[el[:, :4]] + pts[el[:, [1, 2, 3, 0]]])).all()
    b = sets["bottom"]
    assert b[0::2].tolist() == [0, 1, 2] and pts[b[1::2]].tolist() == [[0.5, 0.0], [1.5, 0.0]]


def test_quad9_adds_the_centres_and_curves_move_mid_nodes():
    edges = topology.edge_table(Q, 6)[0]
    pts, el, _, _ = higher.second_order(P, Q, edges, "quad9", {})
    assert el.shape == (2, 9) and pts[el[:, 8]].tolist() == [[0.5, 0.5], [1.5, 0.5]]
    curve = np.array([[0, 1]])
    pts, el, _, _ = higher.second_order(
        P, Q, edges, "quad8", {}, curve_edges=curve, curve_points=np.array([[0.5, -0.1]])
    )
    assert pts[el[0, 4]].tolist() == [0.5, -0.1]  # on the curve, not the chord


def test_sets_that_are_not_chains_get_the_nodes_between_their_nodes():
    edges = topology.edge_table(Q, 6)[0]
    sets = {"bottom": [2, 0, 1], "left_quad": [4, 0, 3, 1], "apart": [0, 2]}
    pts, el, out, _ = higher.second_order(P, Q, edges, "quad9", sets)
    assert out["bottom"][:3].tolist() == [2, 0, 1]  # its own nodes first, as given
    assert sorted(map(tuple, pts[out["bottom"][3:]].tolist())) == [(0.5, 0.0), (1.5, 0.0)]
    # A whole quad: its four mid-edge nodes and (quad9) its centre.
    extra = pts[out["left_quad"][4:]].tolist()
    assert sorted(map(tuple, extra)) == [(0.0, 0.5), (0.5, 0.0), (0.5, 0.5), (0.5, 1.0), (1.0, 0.5)]
    assert out["apart"].tolist() == [0, 2]  # no edge joins them: nothing between


def test_midpoints_of_recovers_the_mid_edge_nodes():
    edges = topology.edge_table(Q, 6)[0]
    _, el, _, _ = higher.second_order(P, Q, edges, "quad8", {})
    key, mid = higher.midpoints_of("quad8", el, 13)
    look = higher.edge_midpoint_lookup(key, mid, 13)
    assert look(np.array([4]), np.array([1])).tolist() == [el[0, 5]]


def test_rcm_narrows_a_badly_numbered_strip():
    # A strip of 6 quads whose nodes were numbered bottom row, then top row reversed.
    n = 7
    bottom, top = np.arange(n), 2 * n - 1 - np.arange(n)
    quads = np.stack([bottom[:-1], bottom[1:], top[1:], top[:-1]], axis=1)
    assert renumber.bandwidth(quads) == 2 * n - 1
    order, new = renumber.rcm_order(quads, 2 * n)
    assert sorted(order.tolist()) == list(range(2 * n)) and (new[order] == np.arange(2 * n)).all()
    assert renumber.bandwidth(new[quads]) <= 3
    assert renumber.bandwidth(np.zeros((0, 4), dtype=np.int64)) == 0


@pytest.mark.parametrize("kind", ["quad8", "triangle6"])
def test_midpoints_of_every_kind_gives_one_key_per_edge(kind):
    conn = np.array([[0, 1, 2, 3, 4, 5, 6, 7]]) if kind == "quad8" else np.array([[0, 1, 2, 3, 4, 5]])
    key, mid = higher.midpoints_of(kind, conn, 8)
    assert len(key) == len(mid) == (4 if kind == "quad8" else 3)
    assert len(np.unique(key)) == len(key)
