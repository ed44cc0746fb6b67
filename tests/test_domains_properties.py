"""The property run of issue 17: random domains of every kind and scale through ``cadquad.mesh``.

Every call either returns a mesh that ``validate()`` accepts, or raises a
:class:`cadquad.errors.CadquadError` with a message; no other exception, and no
``InvalidMeshError`` from ``mesh()`` itself (a mesh it could not make valid).

Domains: convex, concave (stars, with a spike now and then), with holes, several parts,
and touching (parts at a shared vertex or a vertex on another part's side, a hole at the
exterior, two holes at a point); scales from 1e-150 to 1e150, aspect ratios to 1e4, with
and without ``size=``, under the default and the other schemes.

CI runs the ``cadquad`` profile (60 examples); ``HYPOTHESIS_PROFILE=thorough`` runs 5,000.
With ``CADQUAD_PROPERTY_LOG=path``, each example's outcome and time go to that file (one
JSON object a line), for the report.
"""

import json
import math
import os
import time

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cadquad
from cadquad import errors

#: Long property tests: ``-m slow`` selects them (see pyproject's markers).
pytestmark = pytest.mark.slow

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "cadquad")
EXAMPLES = 5000 if PROFILE == "thorough" else 60
LOG = os.environ.get("CADQUAD_PROPERTY_LOG")


def _ring(rng, k, *, convex, spike=False):
    """A ring of ``k`` vertices about the origin, about 1 across: on a circle (convex) or
    a star of random radii (concave), angles kept a little apart."""
    gaps = rng.uniform(0.2, 1.0, size=k)
    t = np.cumsum(gaps / gaps.sum() * 2 * np.pi)
    r = np.ones(k) if convex else rng.uniform(0.3, 1.0, size=k)
    if spike:
        r[rng.integers(k)] *= 4.0  # a long thin spike: a vertex angle of a few degrees
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def _triangle_at(p, direction, length, half_angle):
    """A triangle with its apex exactly at ``p``, opening along ``direction``."""
    a = math.atan2(direction[1], direction[0])
    return np.array(
        [
            p,
            p + length * np.array([math.cos(a - half_angle), math.sin(a - half_angle)]),
            p + length * np.array([math.cos(a + half_angle), math.sin(a + half_angle)]),
        ]
    )


KINDS = [
    "convex",
    "concave",
    "holes",
    "parts",
    "touching parts",
    "vertex on side",
    "hole at exterior",
    "holes touching",
]


@st.composite
def domains(draw):
    kind = draw(st.sampled_from(KINDS))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    k = int(rng.integers(3, 13))
    if kind == "convex":
        geom = shapely.Polygon(_ring(rng, k, convex=True))
    elif kind == "concave":
        geom = shapely.Polygon(_ring(rng, k + 2, convex=False, spike=rng.random() < 0.2))
    elif kind == "holes":
        outer = shapely.Polygon(_ring(rng, k + 2, convex=rng.random() < 0.5))
        holes = []
        for _ in range(int(rng.integers(1, 4))):
            c = rng.uniform(-0.5, 0.5, size=2)
            hole = shapely.Point(c).buffer(rng.uniform(0.01, 0.2), quad_segs=int(rng.integers(1, 5)))
            if outer.buffer(-0.02).contains(hole) and not any(h.buffer(0.02).intersects(hole) for h in holes):
                holes.append(hole)
        geom = outer.difference(shapely.union_all(holes)) if holes else outer
    elif kind == "parts":
        parts = [
            shapely.Polygon(_ring(rng, k, convex=rng.random() < 0.5)),
            shapely.Polygon(_ring(rng, 5, convex=False)),
        ]
        geom = shapely.MultiPolygon(
            [parts[0], shapely.affinity.translate(parts[1], xoff=2.5 + rng.uniform(0, 2))]
        )
    elif kind == "touching parts":
        # A triangle whose apex is a vertex of a convex polygon, opening outwards.
        a = _ring(rng, k, convex=True)
        i = int(rng.integers(k))
        out = a[i] / np.hypot(*a[i])
        tri = _triangle_at(a[i], out, rng.uniform(0.2, 1.0), rng.uniform(0.05, 0.6))
        geom = shapely.MultiPolygon([shapely.Polygon(a), shapely.Polygon(tri)])
    elif kind == "vertex on side":
        # A triangle's apex exactly on the top side of a box (a horizontal side: exact).
        x = float(rng.uniform(-0.8, 0.8))
        tri = _triangle_at(
            np.array([x, 1.0]), (rng.uniform(-0.5, 0.5), 1.0), rng.uniform(0.2, 1.0), rng.uniform(0.05, 0.7)
        )
        geom = shapely.MultiPolygon([shapely.box(-1, 0, 1, 1), shapely.Polygon(tri)])
    elif kind == "hole at exterior":
        outer = _ring(rng, k, convex=True)
        i = int(rng.integers(k))
        hole = _triangle_at(outer[i], -outer[i], rng.uniform(0.1, 0.8), rng.uniform(0.05, 0.4))
        geom = shapely.Polygon(outer, [hole])
    else:  # two holes meeting at a point inside
        p = rng.uniform(-0.2, 0.2, size=2)
        d = rng.normal(size=2)
        h1 = _triangle_at(p, d, rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.5))
        h2 = _triangle_at(p, -d, rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.5))
        geom = shapely.Polygon(_ring(rng, k + 3, convex=True), [h1, h2])
    if draw(st.integers(0, 9)) == 0:
        # A rotation breaks an exact touch (it must then be refused cleanly); done at unit
        # scale, where the centroid is well defined.
        geom = shapely.affinity.rotate(geom, draw(st.floats(0, 90)), origin=(0, 0))
    aspect = draw(st.sampled_from([1.0, 1.0, 0.3, 0.1, 1e-2, 1e-3, 1e-4]))
    exponent = draw(st.floats(-150.0, 150.0))
    scale = 10.0**exponent
    offset = draw(st.sampled_from([0.0, 0.0, 1.0, 10.0]))
    # Axis-aligned scaling and a shift keep an exact touch exact (equal numbers map to
    # equal numbers).
    geom = shapely.affinity.scale(geom, scale, scale * aspect, origin=(0, 0))
    geom = shapely.affinity.translate(geom, offset * scale, -0.7 * offset * scale * aspect)
    # Mostly the default scheme; the others now and then (on holes and parts the convex
    # ones must refuse cleanly).
    convex_only = ["mapped", "quads", "fan"]
    if kind in ("convex", "concave"):
        scheme = draw(st.sampled_from([None, None, None, *convex_only, "pieces", "triangles"]))
    else:
        scheme = draw(
            st.sampled_from(
                [None, None, None, None, None, "pieces", "triangles", draw(st.sampled_from(convex_only))]
            )
        )
    as_list = kind in ("convex", "concave") and draw(st.booleans())
    domain = np.asarray(geom.exterior.coords)[:-1] if as_list else geom
    return kind, domain, scale, scheme


def _outcome(domain, options):
    try:
        m = cadquad.mesh(domain, **options)
    except errors.InvalidMeshError as exc:  # mesh() could not make its own mesh valid
        raise AssertionError(f"mesh() gave up on an invalid mesh: {exc}") from exc
    except errors.CadquadError as exc:
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        return type(exc).__name__, str(exc)
    m.validate()  # InvalidMeshError here fails the test
    return "mesh", f"{len(m.quads)} quads"


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(case=domains(), rel_size=st.one_of(st.none(), st.floats(0.02, 0.5)))
def test_every_domain_meshes_validly_or_raises_a_clear_error(case, rel_size):
    kind, domain, scale, scheme = case
    options = {"scheme": scheme}
    if rel_size is not None:
        options["size"] = rel_size * scale
    t0 = time.perf_counter()
    outcome, detail = "failed", ""
    try:
        outcome, detail = _outcome(domain, options)
    except BaseException as exc:  # logged too (then raised): the input of a failure, in full
        detail = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        if LOG:
            record = {
                "kind": kind,
                "scale": scale,
                "options": {k: v for k, v in options.items() if v is not None},
                "outcome": outcome,
                "detail": detail[:300],
                "seconds": time.perf_counter() - t0,
                "domain": shapely.to_wkt(
                    shapely.Polygon(domain) if isinstance(domain, np.ndarray) else domain,
                    rounding_precision=-1,
                ),
            }
            with open(LOG, "a", encoding="utf-8") as f:
                f.write(json.dumps(record) + "\n")
