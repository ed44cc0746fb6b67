# Run by tests/test_freecad.py in FreeCAD (freecadcmd): build a part with FreeCAD's
# Part module, quad-mesh it with the plugin's headless entry, and save what FreeCAD
# holds afterwards (the FemMesh, and FreeCAD's own search for the nodes on each CAD
# edge) to an .npz for the test to check.
#
# Environment: CADQUAD_CASE ("plate" or "bracket"), CADQUAD_SIZE, CADQUAD_ORDER,
# CADQUAD_OUT (the .npz path).
import json
import os

import CadQuadFreeCAD
import FreeCAD
import numpy as np
import Part


def plate():
    """A 100 x 60 x 5 plate with four bolt holes and a central bore."""
    shape = Part.makeBox(100, 60, 5)
    for x, y, r in [(20, 15, 5), (80, 15, 5), (20, 45, 5), (80, 45, 5), (50, 30, 12)]:
        shape = shape.cut(Part.makeCylinder(r, 5, FreeCAD.Vector(x, y, 0)))
    return shape


def bracket():
    """An L-bracket: an L profile (60 x 40, 8 thick) extruded 30, with a square window
    through its long leg: a closed solid of planar faces only."""
    pts = [(0, 0), (60, 0), (60, 8), (8, 8), (8, 40), (0, 40), (0, 0)]
    wire = Part.makePolygon([FreeCAD.Vector(x, y, 0) for x, y in pts])
    shape = Part.Face(wire).extrude(FreeCAD.Vector(0, 0, 30))
    return shape.cut(Part.makeBox(12, 8, 10, FreeCAD.Vector(30, 0, 10)))


case = os.environ["CADQUAD_CASE"]
size = float(os.environ["CADQUAD_SIZE"])
order = int(os.environ.get("CADQUAD_ORDER", "1"))
faces = json.loads(os.environ.get("CADQUAD_FACES", "null"))
doc = FreeCAD.newDocument("cadquad_test")
obj = doc.addObject("Part::Feature", case)
obj.Shape = {"plate": plate, "bracket": bracket}[case]()
doc.recompute()

mesh_obj = CadQuadFreeCAD.mesh_faces(obj, faces, size=size, order=order)
fm = mesh_obj.FemMesh
node_ids = np.array(sorted(fm.Nodes), dtype=np.int64)
nodes = np.array([tuple(fm.Nodes[i]) for i in node_ids.tolist()])
elem_ids = np.array(fm.Faces, dtype=np.int64)
elems = np.array([fm.getElementNodes(int(k)) for k in elem_ids.tolist()], dtype=np.int64)
shape = obj.Shape
meshed = [int(name[4:]) - 1 for name in mesh_obj.Faces]
edges = sorted(
    {j for i in meshed for j, e in enumerate(shape.Edges) if any(e.isSame(fe) for fe in shape.Faces[i].Edges)}
)
found, dist = {}, {}
for j in edges:  # FreeCAD's own search for nodes on each CAD edge, and our distances
    e = shape.Edges[j]
    ids = np.array(sorted(fm.getNodesByEdge(e)), dtype=np.int64)
    found[f"edge{j}"] = ids
    pts = nodes[np.searchsorted(node_ids, ids)]
    dist[f"edge{j}"] = np.array([e.distToShape(Part.Vertex(FreeCAD.Vector(*p)))[0] for p in pts.tolist()])
normals = []
for i in meshed:
    u0, u1, v0, v1 = shape.Faces[i].ParameterRange
    normals.append(tuple(shape.Faces[i].normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))))
face_elems = {f"face{i}": np.array(sorted(fm.getFacesByFace(shape.Faces[i])), dtype=np.int64) for i in meshed}
np.savez(
    os.environ["CADQUAD_OUT"],
    node_ids=node_ids,
    nodes=nodes,
    elem_ids=elem_ids,
    elems=elems,
    meshed=np.array(meshed),
    edges=np.array(edges),
    volume=shape.Volume,
    face_areas=np.array([shape.Faces[i].Area for i in meshed]),
    face_normals=np.array(normals),
    quads=mesh_obj.Quads,
    min_sj=mesh_obj.MinScaledJacobian,
    mean_sj=mesh_obj.MeanScaledJacobian,
    type_id=mesh_obj.TypeId,
    **{f"found_{k}": v for k, v in found.items()},
    **{f"dist_{k}": v for k, v in dist.items()},
    **{f"elems_{k}": v for k, v in face_elems.items()},
)
print("CADQUAD-DONE", mesh_obj.TypeId, len(elem_ids))
