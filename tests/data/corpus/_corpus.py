"""What the corpus scripts share: writing a part's STEP file byte for byte the same every
time, turning faces into B-spline surfaces the way exporters do, and the bent-strip
profiles of IC leads and sheet-metal parts (lines joined by tangent arcs).

Not a part itself: ``make_all.py`` skips files whose name starts with an underscore.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from build123d import Edge, Face, Plane, Shape, Vector, Wire, export_step

#: Every STEP file's header carries this timestamp, so regenerating gives identical bytes.
TIMESTAMP = "2025-01-01T00:00:00"


def write_step(shape: Shape, script: str, label: str | None = None, *, pcurves: bool = False) -> Path:
    """Write ``shape`` next to ``script`` as ``<script name>.step`` (fixed timestamp).

    Without ``pcurves`` the file holds each edge's 3-D curve only, as many CAD systems
    write it (the reader rebuilds the curves on the surfaces); that also halves the file.
    """
    path = Path(script).with_suffix(".step")
    if label is not None:
        shape.label = label
    export_step(shape, path, write_pcurves=pcurves, timestamp=TIMESTAMP)
    return path


def write_brep(shape: Shape, script: str) -> Path:
    """Write ``shape`` next to ``script`` as ``<script name>.brep``, OpenCascade's own format.

    For topology that a STEP round trip does not keep: OpenCascade's STEP reader heals a
    wire that runs twice along one edge into a plain loop, BREP keeps it exactly.
    """
    from OCP.BRepTools import BRepTools

    path = Path(script).with_suffix(".brep")
    BRepTools.Write_s(shape.wrapped, str(path))
    return path


def nurbs(shape: Shape) -> Shape:
    """``shape`` with every surface and curve converted to B-splines (OpenCascade's
    ``BRepBuilderAPI_NurbsConvert``), as many exporters and loft features deliver flat
    faces: a plane becomes a degree-1 ``B_SPLINE_SURFACE`` that is still exactly flat."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    converted = BRepBuilderAPI_NurbsConvert(shape.wrapped, True).Shape()
    return Shape.cast(converted)


def strip_profile(
    segments: Sequence[tuple[float, float]],
    thickness: float,
    *,
    start: tuple[float, float] = (0.0, 0.0),
    heading: float = 0.0,
    plane: Plane = Plane.XZ,
) -> Face:
    """The cross-section of a bent strip (an IC lead, a sheet-metal flange) as a face.

    The strip's centre line starts at ``start`` heading ``heading`` degrees (in the
    plane's own x-y coordinates) and follows ``segments``: ``(length, 0)`` is a straight
    run of that length and ``(radius, angle)`` a bend of that radius (at the centre line)
    turning ``angle`` degrees, positive to the left. Each side of the strip is the
    centre line offset by ``thickness / 2``: straight runs stay lines and bends become
    concentric arcs, every one tangent to its neighbours; square ends close it.
    """
    half = thickness / 2.0
    x, y = start
    a = math.radians(heading)

    def offset(px: float, py: float, ang: float, s: int) -> tuple[float, float]:
        return px - s * half * math.sin(ang), py + s * half * math.cos(ang)

    # Per side (+1 left, -1 right): its edges as point pairs (lines) or triples (arcs), each
    # starting where the one before it ended.
    sides: dict[int, list[tuple[tuple[float, float], ...]]] = {s: [] for s in (+1, -1)}
    ends = {s: offset(x, y, a, s) for s in sides}
    first = dict(ends)
    for length_or_radius, turn in segments:
        if turn == 0:
            x, y = x + length_or_radius * math.cos(a), y + length_or_radius * math.sin(a)
            for s in sides:
                end = offset(x, y, a, s)
                sides[s].append((ends[s], end))
                ends[s] = end
            continue
        r = length_or_radius
        if r <= half:
            raise ValueError(f"bend radius {r} must exceed half the thickness {half}")
        t = math.radians(turn)
        sign = 1.0 if t > 0 else -1.0
        cx, cy = x - sign * r * math.sin(a), y + sign * r * math.cos(a)  # the bend's centre

        def on_arc(ang: float, rad: float, cx: float = cx, cy: float = cy, sign: float = sign):
            return cx + sign * rad * math.sin(ang), cy - sign * rad * math.cos(ang)

        for s in sides:
            rad = r - s * sign * half  # the inner side of the bend has the smaller radius
            end = on_arc(a + t, rad)
            sides[s].append((ends[s], on_arc(a + t / 2, rad), end))
            ends[s] = end
        a += t
        x, y = on_arc(a, r)

    def edge(pts: Sequence[tuple[float, float]]) -> Edge:
        v = [plane.from_local_coords(Vector(px, py, 0.0)) for px, py in pts]
        return Edge.make_line(*v) if len(v) == 2 else Edge.make_three_point_arc(*v)

    edges = [edge(e) for e in sides[-1]]
    edges.append(edge((ends[-1], ends[+1])))  # the far end
    edges += [edge(e[::-1]) for e in reversed(sides[+1])]
    edges.append(edge((first[+1], first[-1])))  # the near end
    return Face(chained_wire(edges))


def chained_wire(edges: Sequence[Edge]) -> Wire:
    """A wire of ``edges``, each joined to the one before it, in order.

    build123d's ``Wire(edges)`` hands them to OpenCascade all at once, and its wire builder
    then merges nearly equal endpoints (an arc's end and the next line's start differ by
    1e-17) in an order that changes from run to run, and the STEP file with it. Added one
    by one, each edge joins the previous one's vertex: the same wire every time.
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeWire

    maker = BRepBuilderAPI_MakeWire()
    for e in edges:  # a loop over a profile's few edges
        maker.Add(e.wrapped)
    return Wire(maker.Wire())


def strip(profile: Face, width: float) -> Shape:
    """``profile`` (a face in the XZ plane) extruded ``width`` along y, centred on y = 0.

    One extrusion of the face moved to y = +width / 2 (its normal is -y), not build123d's
    ``both=True``: that fuses two halves and merges their faces, and the merge rounds a few
    coordinates differently from run to run (1e-17 apart), so the STEP files would differ.
    """
    from build123d import Pos, extrude

    return extrude(Pos(0, width / 2, 0) * profile, width)
