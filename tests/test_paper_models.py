"""Fingerprints of the bundled models (the paper's domains): counts, area, a coordinate sum.

The counts follow from the closed forms; the coordinate sum pins the node
positions (interior point, decomposition) so that an unintended change shows.
"""

import json
import math

import numpy as np
import pytest

import cadquad
from cadquad import models

from helpers import check_mesh, shoelace

# name: {scheme: (quads, nodes, sum of all coordinates)} at n = 4, and the area.
FINGERPRINTS = {
    "p1_unit_square": (1.0, {"quads": (24, 33, 0.0), "fan": (48, 57, 0.0)}),
    "p1_quadrilateral": (9.0, {"quads": (24, 33, 190.333333333), "fan": (48, 57, 336.555555556)}),
    "p1_quadrilateral_b": (9.0, {"quads": (24, 33, 190.333333333), "fan": (48, 57, 336.555555556)}),
    "p5_case01_moin": (0.875, {"quads": (84, 99, 86.912698413), "fan": (84, 99, 86.182539683)}),
    "p5_case02_unit_square": (1.0, {"quads": (96, 113, 113.0), "fan": (96, 113, 113.0)}),
    "p5_case03_moin_centered": (0.875, {"quads": (84, 99, -12.087301587), "fan": (84, 99, -12.817460317)}),
    "p5_case04_unit_square_centered": (1.0, {"quads": (96, 113, 0.0), "fan": (96, 113, 0.0)}),
    "p5_case05_six_sided": (0.535, {"quads": (72, 85, 82.428271028), "fan": (72, 85, 82.428271028)}),
    "p5_case06_standard_triangle": (0.5, {"quads": (12, 19, 12.666666667), "fan": (12, 19, 12.666666667)}),
    "p5_case07_equilateral_triangle": (
        math.sqrt(3) / 4,
        {"quads": (12, 19, 14.984827557), "fan": (12, 19, 14.984827557)},
    ),
    "p5_case08_seven_sided": (0.535, {"quads": (84, 99, 94.990251817), "fan": (84, 99, 94.990251817)}),
    "p5_case09_eight_sided": (0.6, {"quads": (96, 113, 116.577777778), "fan": (96, 113, 116.577777778)}),
    "p5_case10_eight_sided": (0.6, {"quads": (96, 113, 116.577777778), "fan": (96, 113, 116.577777778)}),
}


def test_every_model_has_a_fingerprint():
    assert sorted(FINGERPRINTS) == sorted(n for n in models.names() if n not in models.ALIASES)


@pytest.mark.parametrize("name", sorted(FINGERPRINTS))
@pytest.mark.parametrize("scheme", ["quads", "fan"])
def test_fingerprint(name, scheme):
    area, by_scheme = FINGERPRINTS[name]
    quads, nodes, coord_sum = by_scheme[scheme]
    m = cadquad.mesh(name, divisions=4, scheme=scheme)
    assert (len(m.quads), len(m.points)) == (quads, nodes)
    assert math.isclose(m.area, area, rel_tol=1e-12)
    assert math.isclose(float(m.points.sum()), coord_sum, abs_tol=1e-8)
    check_mesh(m, models.load(name).vertices)


@pytest.mark.parametrize("name", sorted(FINGERPRINTS))
def test_model_files_carry_provenance(name):
    data = json.loads((models.models_dir() / f"{name}.json").read_text())
    assert data["name"] == name
    assert data["source"]["program"] in ("Program 1", "Program 5")
    assert data["source"]["case"]
    assert data["notes"]
    assert shoelace(np.array(data["vertices"], dtype=float)) > 0  # the paper lists them counter-clockwise


def test_paper_interior_point_reproduces_program5():
    # Program 5 joins node 1 = (1/2, 1/2) to every side of the Moin polygon.
    model = models.load("moin")
    m = cadquad.mesh(model, divisions=2, scheme="fan", interior_point=model.interior_point)
    assert m.interior_point.tolist() == [0.5, 0.5]
    assert len(m.quads) == 7 * 3  # 7 triangles, 3 quads each (n = 2: one six-node triangle)
    check_mesh(m, model.vertices)


def test_aliases_and_default():
    assert models.load("eight_sided").name == models.DEFAULT == "p5_case09_eight_sided"
    for alias, target in models.ALIASES.items():
        assert models.load(alias).name == target
