# Run by tests/test_freecad.py in FreeCAD (freecadcmd): quad-mesh a plate with a bore,
# finer near the bore's wall (a curved face) and one straight edge, through the plugin's
# headless entry; report the counts, the edge/size ratios and the recorded properties.
import json
import traceback

import CadQuadFreeCAD
import FreeCAD
import numpy as np
import Part

out = {}
try:
    doc = FreeCAD.newDocument("refine")
    obj = doc.addObject("Part::Feature", "Plate")
    obj.Shape = Part.makeBox(100, 60, 5).cut(Part.makeCylinder(12, 5, FreeCAD.Vector(50, 30, 0)))
    doc.recompute()
    shape = obj.Shape
    bore = next(f"Face{i + 1}" for i, f in enumerate(shape.Faces) if f.Surface.TypeId != "Part::GeomPlane")
    # The top edge along x = 0: a straight CAD edge.
    edge = next(
        f"Edge{j + 1}"
        for j, e in enumerate(shape.Edges)
        if e.Curve.TypeId == "Part::GeomLine"
        and max(abs(v.Point.x) for v in e.Vertexes) < 1e-9
        and min(v.Point.z for v in e.Vertexes) > 4.9
    )
    plain = CadQuadFreeCAD.mesh_faces(obj, None, size=4.0, name="Plain")
    graded = CadQuadFreeCAD.mesh_faces(
        obj, None, size=4.0, refine_size=0.8, growth=1.2, refine_near=[bore, edge], name="Graded"
    )
    fm = graded.FemMesh
    ids = sorted(fm.Nodes)
    xyz = np.array([tuple(fm.Nodes[i]) for i in ids])
    where = {i: k for k, i in enumerate(ids)}
    quads = np.array([[where[n] for n in fm.getElementNodes(int(k))] for k in fm.Faces])
    a, b = xyz[quads], xyz[np.roll(quads, -1, axis=1)]
    length = np.linalg.norm(b - a, axis=-1).ravel()
    mid = (0.5 * (a + b)).reshape(-1, 3)
    to_bore = np.abs(np.hypot(mid[:, 0] - 50, mid[:, 1] - 30) - 12)
    to_edge = np.hypot(mid[:, 0], mid[:, 2] - 5)
    local = np.minimum(4.0, 0.8 + 0.2 * np.minimum(to_bore, to_edge))
    out.update(
        plain=plain.Quads,
        graded=graded.Quads,
        worst_ratio=float((length / local).max()),
        near_bore_longest=float(length[to_bore < 0.5].max()),
        far_longest=float(length[np.minimum(to_bore, to_edge) > 25].max()),
        refine_near=list(graded.RefineNear),
        refine_size=float(graded.RefineSize),
        growth=float(graded.Growth),
        faces=list(graded.Faces),
        bore=bore,
        edge=edge,
        min_sj=float(graded.MinScaledJacobian),
    )
    for bad, fine in ((["Edge999"], 0.8), (["Wire1"], 0.8), ([bore], 1e-4)):
        try:
            CadQuadFreeCAD.mesh_faces(obj, None, size=4.0, refine_size=fine, refine_near=bad, name="Bad")
            out[f"bad_{bad[0]}"] = "no error"
        except ValueError as exc:
            out[f"bad_{bad[0]}"] = str(exc)
except Exception:
    out["error"] = traceback.format_exc()
print("CADQUAD-RESULT " + json.dumps(out))
