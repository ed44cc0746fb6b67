"""CAD faces with zero-width features and curves across narrow gaps (issue 15).

- A hole a little way from the outline: its arc's midpoints bulge into the thin wall
  between (by the segment's sagitta); beyond the middle of their pieces they made quads
  that were not strictly convex, and the face was left out. Those segments are now
  divided finer (:class:`~cadquad.schemes.pieces.values.BentSegments`).
- A cusp (two tangent arcs, the corpus' ``horn_plate``): the split of the tip's piece is
  not convex at any size; the quads there are placed anew
  (:mod:`~cadquad.schemes.pieces.cusp`), one quad with the cusp as its sharp corner.
- A wire running twice along one edge (a slit, the corpus' ``slit_face``): a crack, meshed
  with the slit's nodes doubled (``tests/test_cad_crack.py`` has the rest); before, the face
  was refused.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad.cad.topology import FaceNotMeshedWarning, NonPlanarFaceWarning
from cadquad.kernels.geometry import corner_cross

bd = pytest.importorskip("build123d")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"


def strictly_convex(m: cadquad.QuadMesh) -> bool:
    """Every quad strictly convex in the plane z = 0 it lies in (corner cross products > 0,
    either winding: the part's top and bottom faces wind opposite ways seen from +z)."""
    xy = np.asarray(m.points)[np.asarray(m.quads)][..., :2]
    c = corner_cross(xy - xy[:, :1])
    return bool(((c > 0).all(axis=1) | (c < 0).all(axis=1)).all())


@pytest.mark.parametrize("gap", [0.5, 0.3])
def test_a_hole_a_fraction_of_a_millimetre_from_the_outline_is_meshed(gap):
    # A 60 x 40 plate, a 15 mm hole whose edge comes `gap` from the long side (as the
    # counterbores of the corpus' fillet_bracket, 0.5 mm): at size 3.79 a coarse segment
    # of the hole's arc has a sagitta of about 0.25 mm, most of the wall; with the hole
    # under an outline node (x = 7.5), the old mesher left the face out (3-4 quads not
    # strictly convex).
    plate = bd.Box(60, 40, 2) - bd.Pos(7.5, -20 + gap + 7.5, 0) * bd.Cylinder(7.5, 2)
    top = plate.faces().sort_by(bd.Axis.Z)[-1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no face left out (a FaceNotMeshedWarning)
        m = cadquad.mesh(top, size=3.79)
    assert m.cad.failed == ()
    assert m.validate()
    assert strictly_convex(m)
    assert abs(m.area - top.area) < 1e-3 * top.area


def test_a_slit_is_meshed_as_a_crack():
    # 40 x 40 with a 22 mm slit from the middle of the left side: the outer wire runs out
    # along edge 4 and back. Its zero-degree "corners" (the tip, seen from the gap) are
    # meshed with every quad strictly convex; both sides of the slit are boundary.
    m = cadquad.mesh(CORPUS / "slit_face.brep", size=2.26)
    assert m.validate() and m.cad.cracks == ("edge_4",) and m.cad.failed == ()
    assert strictly_convex(m)
    slit = {tuple(sorted(e)) for e in np.asarray(m.edge_sets["edge_4"]).tolist()}
    assert slit <= {tuple(e) for e in np.asarray(m.boundary_edges).tolist()}


def test_a_slit_face_beside_another_face():
    # The slit face beside a plain one: both meshed, the slit as a crack.
    slit = bd.import_brep(CORPUS / "slit_face.brep").faces()[0]
    plain = bd.Pos(60, 0, 0) * bd.Rectangle(20, 20)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FaceNotMeshedWarning)
        m = cadquad.mesh(bd.Compound([slit, plain.faces()[0]]), size=2.26)
    assert m.cad.faces == ("face_0", "face_1") and m.cad.failed == ()
    assert m.cad.cracks == ("edge_4",) and len(m.cad.crack_pairs) == 10
    assert m.validate()


@pytest.mark.parametrize("size", [2.69, 2.0, 1.0, 0.841, 0.5])
def test_a_cusp_of_two_tangent_arcs_is_meshed(size):
    # The crescent's top and bottom faces end in a 0-degree tip; before, both faces were
    # left out (2 quads not strictly convex each) at every one of these sizes.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)  # the arcs' cylinders
        warnings.simplefilter("error", FaceNotMeshedWarning)
        m = cadquad.mesh(CORPUS / "horn_plate.step", size=size)
    assert m.cad.failed == () and len(m.cad.faces) == 3
    assert m.validate()
    xyz = np.asarray(m.points)
    tip = np.flatnonzero(np.hypot(xyz[:, 0], xyz[:, 1] - 30.0) < 1e-9)  # the cusp, (0, 30)
    assert len(tip) == 2  # one node on each face's tip, z = 0 and z = 3
    # One quad a face has its (sharp, strictly convex: validate() above) corner there.
    at_tip = np.isin(np.asarray(m.quads), tip).any(axis=1)
    assert at_tip.sum() == 2
