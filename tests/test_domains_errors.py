"""Bad input: every kind gets a clear error that names the problem and its numbers."""

import json

import numpy as np
import pytest
import shapely

import cadquad
from cadquad import errors

SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


def test_non_convex_names_the_reflex_vertex_and_angle():
    # Vertex 3 at (0.5, 0.4) is reflex: interior angle 2 * (90 + atan(0.1/0.5)) deg.
    poly = [(0, 0), (1, 0), (1, 1), (0.5, 0.4), (0, 1)]
    with pytest.raises(
        errors.NonConvexError, match=r"interior angle 2\d\d\.\d deg at vertex 3 \(x=0\.5, y=0\.4\)"
    ) as ei:
        cadquad.mesh(poly, scheme="quads")  # the paper's scheme needs a convex polygon
    assert isinstance(ei.value, ValueError)
    assert "leave scheme unset" in str(ei.value)  # and the error says what takes a concave one
    want = 180 + 2 * np.degrees(np.arctan(0.6 / 0.5))
    assert f"{want:.1f}" in str(ei.value)


def test_non_convex_reports_user_vertex_index_for_clockwise_input():
    poly = [(0, 0), (1, 0), (1, 1), (0.5, 0.4), (0, 1)][::-1]  # reflex vertex is now index 1
    with pytest.raises(errors.NonConvexError, match=r"at vertex 1 \(x=0\.5, y=0\.4\)"):
        cadquad.mesh(poly, scheme="mapped")


def test_self_intersecting():
    with pytest.raises(
        errors.SelfIntersectionError, match=r"intersects itself: .*Self-intersection\[0\.5 0\.5\]"
    ):
        cadquad.mesh([(0, 0), (1, 1), (1, 0), (0, 1)])


@pytest.mark.parametrize(
    "poly, pattern",
    [
        ([(0, 0), (1, 1)], "at least 3 distinct vertices, got 2"),
        ([(0, 0), (1, 1), (0, 0), (1, 1)], "at least 3 distinct vertices, got 2"),
        ([(0, 0), (1, 0), (1, 0), (0, 1)], r"vertices 1 and 2 coincide at \(x=1, y=0\)"),
        ([(0, 0), (1, 1), (2, 2)], r"zero area: its 3 vertices are collinear"),
        ([(0, 0), (1, np.nan), (0, 1)], r"vertex 1 is not finite: \(x=1.0, y=nan\)"),
        ([(0, 0), (np.inf, 0), (0, 1)], r"vertex 1 is not finite: \(x=inf"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], r"\(x, y\) vertices, got an array of shape \(3, 3\)"),
    ],
)
def test_degenerate_polygons(poly, pattern):
    with pytest.raises(errors.DomainError, match=pattern):
        cadquad.mesh(poly)


def test_unknown_name_lists_the_models():
    with pytest.raises(
        errors.FormatError, match="no such polygon file or bundled model: 'nope' .*eight_sided"
    ):
        cadquad.mesh("nope")


def test_holes_are_refused_by_the_convex_core():
    p = shapely.Polygon(SQUARE, [[(0.4, 0.4), (0.6, 0.4), (0.6, 0.6)]])
    with pytest.raises(errors.DomainError, match="1 hole"):
        cadquad.mesh(p, scheme="quads")
    assert cadquad.mesh(p).validate().scheme == "pieces"  # the default takes it


@pytest.mark.parametrize(
    "kw, pattern",
    [
        ({"divisions": 3}, r"even integer >= 2 .* got 3 \(odd\)"),
        ({"divisions": 0}, r"got 0 \(less than 2\)"),
        ({"divisions": -4}, r"got -4 \(less than 2\)"),
        ({"divisions": 4.0}, r"must be an integer, got 4.0 \(float\)"),
        ({"divisions": True}, "must be an integer, got True"),
        ({"size": 0}, "positive finite number, got 0"),
        ({"size": -0.5}, "positive finite number, got -0.5"),
        ({"size": float("nan")}, "positive finite number, got nan"),
        ({"divisions": 4, "size": 0.1}, "not both"),
        ({"scheme": "quad"}, r"unknown scheme 'quad'; choose one of: quads, fan"),
        ({"numbering": "matlab"}, "unknown numbering 'matlab'"),
        ({"interior_point": "middle"}, "unknown interior point method 'middle'"),
    ],
)
def test_bad_parameters(kw, pattern):
    with pytest.raises(errors.ParameterError, match=pattern):
        cadquad.mesh(SQUARE, **kw)


@pytest.mark.parametrize(
    "point, pattern",
    [
        ((2, 2), r"\(x=2, y=2\) lies outside the polygon, at distance 1.41"),
        ((1, 0.5), r"\(x=1, y=0.5\) lies on the boundary"),
        ((0, 0), "lies on the boundary"),
        ((np.nan, 0.5), "finite"),
        ((1, 2, 3), "finite"),
    ],
)
def test_interior_point_must_be_strictly_inside(point, pattern):
    with pytest.raises(errors.InteriorPointError, match=pattern):
        cadquad.mesh(SQUARE, interior_point=point)


def test_too_large_is_refused_before_allocating():
    with pytest.raises(
        errors.MeshTooLargeError,
        match=r"would have [\d,]+ quads .* need about [\d.]+ [PTEG]iB; this process has",
    ):
        cadquad.mesh("six_sided", divisions=2_000_000)
    with pytest.raises(errors.MeshTooLargeError, match="size="):
        cadquad.mesh(SQUARE, size=1e-300)


def test_bad_polygon_files(tmp_path):
    f = tmp_path / "p.json"
    f.write_text("{ nope")
    with pytest.raises(errors.FormatError, match="not valid JSON: .* line 1"):
        cadquad.mesh(f)
    f.write_text(json.dumps({"type": "Point", "coordinates": [0, 0]}))
    with pytest.raises(errors.FormatError, match="not a polygon file"):
        cadquad.mesh(f)
    g = tmp_path / "p.txt"
    g.write_text("0 0\n1 0\n0 1\n")
    with pytest.raises(errors.FormatError, match="unknown extension '.txt'"):
        cadquad.mesh(g)
    with pytest.raises(errors.FormatError, match="no such polygon file"):
        cadquad.mesh(tmp_path / "missing.json")


def test_errors_share_one_tree():
    # Every error is a CadquadError; the module's warnings (a fallback taken) are warnings,
    # never errors: catching CadquadError must not swallow them, nor they it.
    kinds = {name: getattr(errors, name) for name in errors.__all__}
    warns = {name for name, cls in kinds.items() if issubclass(cls, Warning)}
    assert warns == {"FallbackWarning"}
    for name, cls in kinds.items():
        if name in warns:
            assert issubclass(cls, UserWarning) and not issubclass(cls, errors.CadquadError)
        else:
            assert issubclass(cls, errors.CadquadError)
