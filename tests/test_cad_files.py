"""Issue 15 on real CAD files: flat faces of any surface type, failure isolation, assemblies.

The parts are the corpus's (``tests/data/corpus``, see its README); ``tests/test_corpus.py``
checks every part end to end, these check each fix's own property.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad.cad import load_shape, topology

bd = pytest.importorskip("build123d")

CORPUS = Path(__file__).resolve().parent / "data" / "corpus"


def corpus(name: str) -> Path:
    brep = CORPUS / f"{name}.brep"
    return brep if brep.is_file() else CORPUS / f"{name}.step"


def coarse(path: Path, divisions: float = 25.0) -> float:
    return float(f"{topology(load_shape(path)).diagonal / divisions:.3g}")


def quiet_mesh(path: Path, **kw) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*non-planar face")
        return cadquad.mesh(path, size=coarse(path), **kw)


# -- flat faces whatever their surface type --------------------------------------------


@pytest.mark.parametrize("name", ["nurbs_plate_holes", "nurbs_heatsink", "loft_block"])
def test_flat_bspline_faces_are_meshed_in_their_plane(name):
    """A face stored as a B-spline but flat within its tolerance is meshed (none of
    nurbs_*'s faces is typed PLANE), its nodes in the face's plane and its normal the
    face's outward normal as build123d reports it."""
    path = corpus(name)
    shape = bd.import_step(path)
    faces = shape.faces()
    m = quiet_mesh(path)
    m.validate()
    flat_bspline = [
        i
        for i, f in enumerate(faces)
        if f.geom_type.name == "BSPLINE" and topology(shape.wrapped).faces[i].flat
    ]
    assert flat_bspline, "the part has flat B-spline faces"
    meshed = set(m.cad.faces)
    for i in flat_bspline:  # a loop over CAD faces
        name_i = f"face_{i}"
        assert name_i in meshed
        k = m.cad.faces.index(name_i)
        normal, origin = m.cad.normals[k], m.cad.origins[k]
        nodes = m.points[m.point_sets[name_i]]
        assert np.abs((nodes - origin) @ normal).max() <= 1e-6 * shape.bounding_box().diagonal
        centre = faces[i].center()
        outward = np.array(tuple(faces[i].normal_at(centre)))
        assert normal @ outward > 1 - 1e-9


def test_curved_bspline_faces_stay_skipped():
    """Flatness is tested, not assumed: nurbs_bracket's curved B-spline faces (its fillets)
    are still skipped and named."""
    path = corpus("nurbs_bracket")
    with pytest.warns(cadquad.cad.NonPlanarFaceWarning, match=r"5 non-planar face\(s\).*\(BSPLINE\)"):
        m = cadquad.mesh(path, size=coarse(path))
    assert len(m.cad.faces) == 12 and len(m.cad.skipped) == 5


def test_straight_bspline_edge_is_divided():
    """loft_block's straight edges stored as B-splines: their chord count used to divide by zero."""
    topo = topology(load_shape(corpus("loft_block")))
    from cadquad.cad.faces import _initial_count

    straight = [e for e in topo.edges if e.kind == "BSPLINE"]
    assert straight
    for e in straight:  # a loop over CAD edges
        assert _initial_count(e, 1.0, 0.02) >= 1
