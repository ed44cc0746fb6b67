# Run by tests/test_freecad.py in FreeCAD (freecadcmd): the plugin on many kinds of
# FreeCAD shapes (fillets, chamfers, an ellipse, a B-spline, a tilted plane, a compound,
# a shell with a reversed face, a thin slot, a PartDesign body) and on the STEP models of models/cad read
# with FreeCAD's own importer. Prints one JSON line: per case, what was meshed.
#
# Environment: CADQUAD_MODELS (the models/cad folder).
import glob
import json
import os

import CadQuadFreeCAD
import FreeCAD
import numpy as np
import Part
from FreeCAD import Vector as V

from cadquad.quality import quality

doc = FreeCAD.newDocument("sweep")


def partdesign_body():
    """A PartDesign body as a user makes one: a sketch (a 50 x 30 rectangle round a
    hole), padded 5, two edges filleted."""
    body = doc.addObject("PartDesign::Body", "Body")
    sketch = body.newObject("Sketcher::SketchObject", "Sketch")
    pts = [V(0, 0, 0), V(50, 0, 0), V(50, 30, 0), V(0, 30, 0)]
    for a, b in zip(pts, pts[1:] + pts[:1], strict=True):
        sketch.addGeometry(Part.LineSegment(a, b))
    sketch.addGeometry(Part.Circle(V(25, 15, 0), V(0, 0, 1), 6))
    doc.recompute()
    pad = body.newObject("PartDesign::Pad", "Pad")
    pad.Profile = sketch
    pad.Length = 5
    doc.recompute()
    fillet = body.newObject("PartDesign::Fillet", "Fillet")
    fillet.Base = (pad, ["Edge1", "Edge3"])
    fillet.Radius = 2
    doc.recompute()
    return body


def shapes():
    box = Part.makeBox(40, 30, 10)
    yield "fillet", box.makeFillet(3, box.Edges[:4]), 1.5
    yield "chamfer", box.makeChamfer(2, box.Edges), 1.5
    rect = Part.Face(
        Part.makePolygon([V(-20, -10, 0), V(20, -10, 0), V(20, 10, 0), V(-20, 10, 0), V(-20, -10, 0)])
    )
    yield "ellipse_hole", rect.cut(Part.Face(Part.Wire(Part.Edge(Part.Ellipse(V(0, 0, 0), 8, 4))))), 1.0
    curve = Part.BSplineCurve()
    curve.interpolate([V(0, 0, 0), V(10, 5, 0), V(20, -3, 0), V(30, 0, 0)])
    sides = [Part.Edge(curve), Part.makeLine(V(30, 0, 0), V(30, 20, 0))]
    sides += [Part.makeLine(V(30, 20, 0), V(0, 20, 0)), Part.makeLine(V(0, 20, 0), V(0, 0, 0))]
    yield "bspline_face", Part.Face(Part.Wire(sides)), 1.0
    tilted = Part.makePlane(20, 10)
    tilted.rotate(V(0, 0, 0), V(1, 1, 0), 37)
    yield "tilted", tilted, 1.0
    yield "compound", Part.makeCompound([Part.makePlane(10, 10), Part.makePlane(5, 5, V(20, 0, 0))]), 1.0
    yield "cylinder_caps", Part.makeCylinder(5, 10), 1.0
    yield "thin_slot", Part.makeBox(50, 20, 4).cut(Part.makeBox(30, 0.2, 4, V(10, 9.9, 0))), 1.0
    shell = Part.makeShell([Part.makePlane(10, 10).reversed(), Part.makePlane(10, 10, V(10, 0, 0))])
    yield "shell_reversed", shell, 1.0
    yield "partdesign_pad_fillet", partdesign_body().Shape, 2.0
    for path in sorted(glob.glob(os.path.join(os.environ["CADQUAD_MODELS"], "*.step"))):
        yield "step:" + os.path.basename(path), Part.read(path), 2.0


out = {}
for name, shape, size in shapes():
    try:
        obj = doc.addObject("Part::Feature", "Shape")
        obj.Shape = shape
        mesh_obj = CadQuadFreeCAD.mesh_faces(obj, size=size)
        planar = [f for f in shape.Faces if f.Surface.TypeId == "Part::GeomPlane"]
        curved = {
            e.hashCode(): e.Length for f in planar for e in f.Edges if e.Curve.TypeId != "Part::GeomLine"
        }
        m = CadQuadFreeCAD.mesh(shape, size=size)  # the same call, for the mesh's own numbers
        out[name] = dict(
            size=size,
            quads=mesh_obj.Quads,
            fem_quads=mesh_obj.FemMesh.FaceCount,
            faces=len(mesh_obj.Faces),
            planar=len(planar),
            area=float(m.area),
            planar_area=sum(f.Area for f in planar),
            slack=m.cad.tolerance * sum(curved.values()),
            min_sj=float(quality(m)["scaled_jacobian"].min()),
            longest=float(np.linalg.norm(m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]], axis=1).max()),
        )
    except Exception as exc:
        out[name] = f"{type(exc).__name__}: {exc}"
print("CADQUAD-RESULT " + json.dumps(out))
