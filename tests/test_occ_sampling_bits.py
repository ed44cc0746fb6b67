"""Edge and wire sampling computes each curve's arc length once: the same bits as finding it
at every point (cadquad.cad.occ._curve_param), on a B-spline (an integration) and a circle."""

from __future__ import annotations

import numpy as np
import pytest

bd = pytest.importorskip("build123d")

from cadquad.cad import occ, occ_topology  # noqa: E402


def _per_point(edge, fractions):
    """The reference: each point's parameter with the curve's length found afresh."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    curve = BRepAdaptor_Curve(edge)
    return np.array([occ._xyz(curve.Value(occ._curve_param(curve, float(f)))) for f in fractions])


@pytest.fixture(scope="module")
def edges():
    spline = bd.Edge.make_spline([(0, 0, 0), (1, 2, 0), (3, 1, 0), (4, 3, 0)])
    arc = bd.Edge.make_circle(2.0, start_angle=10, end_angle=200)
    return [spline.wrapped, arc.wrapped, spline.reversed().wrapped]


def test_edge_ends_same_bits(edges) -> None:
    for e in edges:
        want = _per_point(e, [0.0, 1.0] if occ._forward(e) else [1.0, 0.0])
        a, b = occ_topology._edge_ends(e)
        assert np.array_equal(np.stack([a, b]), want)


def test_length_points_same_bits(edges) -> None:
    for e in edges:
        length = occ._length(e)
        k = 9
        d = np.linspace(0.0, 1.0, k + 1) * length
        if not occ._forward(e):
            d = length - d
        want = _per_point(e, d / length)
        assert np.array_equal(occ_topology._length_points(e, length, k), want)


def test_wire_points_same_bits() -> None:
    wire = bd.Wire(
        [
            bd.Edge.make_spline([(0, 0, 0), (1, 1, 0), (2, 0, 0)]),
            bd.Edge.make_line((2, 0, 0), (2, -1, 0)),
            bd.Edge.make_line((2, -1, 0), (0, 0, 0)),
        ]
    ).wrapped
    fractions = np.linspace(0.0, 1.0, 23).tolist()
    got = occ._wire_points(wire, fractions)
    # The reference: each point's edge and fraction as _wire_points finds them, the
    # curve's length found afresh at every point.
    pos = np.asarray(fractions) if occ._forward(wire) else 1.0 - np.asarray(fractions)
    edges = occ._wire_edges(wire)
    lengths = np.array([occ._length(e) for e in edges])
    cum = np.cumsum(lengths)
    dist = pos * occ._length(wire)
    idx = np.minimum(np.searchsorted(cum, dist, side="right"), len(edges) - 1)
    local = dist - np.where(idx > 0, cum[idx - 1], 0.0)
    idx[dist <= 0], local[dist <= 0] = 0, 0.0
    idx[dist >= cum[-1]] = len(edges) - 1
    local[dist >= cum[-1]] = lengths[-1]
    frac = local / lengths[idx]
    frac = np.where([occ._forward(edges[i]) for i in idx], frac, 1.0 - frac)
    want = np.array([_per_point(edges[i], [f])[0] for i, f in zip(idx, frac, strict=True)])
    assert np.array_equal(got, want)
