"""The mapped scheme records which layout it took (``m.info.layout``)."""

import numpy as np
import pytest

import cadquad
from cadquad.schemes.mapped import assemble, grid

FAMILIES = {"kites", "caps", "block", "ogrid"}


def _spy(monkeypatch):
    """The internal layout name mapped_mesh returned on the last call."""
    seen = []
    real = grid.mapped_mesh

    def spy(*args, **kwargs):
        made = real(*args, **kwargs)
        if made is not None:
            seen.append(made[2])
        return made

    monkeypatch.setattr(assemble, "mapped_mesh", spy)
    return seen


@pytest.mark.parametrize(
    "polygon, kwargs",
    [
        ([(0, 0), (4, 0), (4, 1), (0, 1)], {"size": 0.1}),
        ([(np.cos(t), np.sin(t)) for t in np.linspace(0, 2 * np.pi, 13)[:-1]], {"size": 0.1}),
        ([(0, 0), (3, 0), (3.5, 1), (1, 2), (-0.5, 1)], {"divisions": 4}),
        ([(0, 0), (10, 0), (10.5, 0.5), (10, 1), (0, 1), (-0.5, 0.5)], {"size": 0.2}),
    ],
)
def test_mapped_mesh_records_its_layout(monkeypatch, polygon, kwargs):
    seen = _spy(monkeypatch)
    m = cadquad.mesh(polygon, scheme="mapped", **kwargs)
    assert m.scheme == "mapped"
    family, _, extra = m.info.layout.partition("+")
    assert family in FAMILIES
    assert extra in ("", "transitions")
    # The recorded name is the family of the layout whose grid was built.
    assert seen and seen[-1].startswith(family)
    assert seen[-1].endswith("+transitions") == (extra == "transitions")
    assert len(m.info.subregions) >= 1


def test_other_schemes_record_no_layout():
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    assert cadquad.mesh(square, scheme="quads", divisions=4).info.layout is None
    assert cadquad.mesh(square, scheme="pieces", size=0.2).info.layout is None


def test_fallback_from_mapped_records_no_layout():
    # A triangle at this size needs more than the cap's quads mapped: the pieces mesh it.
    m = cadquad.mesh([(0, 0), (1, 0), (0.5, 0.9)], size=0.1)
    assert m.scheme == "pieces" and m.info.fallbacks
    assert m.info.layout is None
