"""validate()'s per-face checks of a CAD mesh: each bad face named, in face order, with its numbers.

The checks run on every face's quads at once (kernels/validity.py); these pin what they
report: the count and first bad quad of a face whose quads turn against its normal, and
a face whose quads' areas do not add up to its own, each face's messages together.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import cadquad

bd = pytest.importorskip("build123d")


@pytest.fixture(scope="module")
def box() -> cadquad.QuadMesh:
    return cadquad.mesh(bd.Box(4, 2, 1), size=0.5)


def _face_messages(m: cadquad.QuadMesh) -> list[str]:
    return [p for p in m._problems() if p.startswith("face_")]


def test_valid_box_has_no_face_problems(box: cadquad.QuadMesh) -> None:
    assert _face_messages(box) == []
    box.validate()


def test_each_bad_face_named_in_order_with_first_quad_and_area(box: cadquad.QuadMesh) -> None:
    q = np.array(box.quads)
    c1, c3 = np.asarray(box.cell_sets["face_1"]), np.asarray(box.cell_sets["face_3"])
    for cell in (c3[2], c3[4], c1[1]):  # turned over: clockwise about its face's normal
        q[cell] = q[cell][::-1]
    areas = np.array(box.cad.areas)
    k = box.cad.faces.index("face_1")
    want_area = float(areas[k]) * 1.01
    areas[k] = want_area
    bad = replace(box, quads=q, cad=replace(box.cad, areas=areas))
    got_area = float(np.asarray(box.cad.areas)[k])  # turning quads over keeps their areas
    assert _face_messages(bad) == [
        f"face_1: 1 quad(s) not strictly convex and counter-clockwise about the face's normal, first quad {c1[1]}",
        f"face_1: quad areas sum to {got_area:.9g}, the face's area is {want_area:.9g}",
        f"face_3: 2 quad(s) not strictly convex and counter-clockwise about the face's normal, "
        f"first quad {min(c3[2], c3[4])}",
    ]
    with pytest.raises(cadquad.errors.InvalidMeshError, match="face_3: 2 quad"):
        bad.validate()
