# Run by tests/test_freecad.py in FreeCAD (freecadcmd): a plate in uniaxial tension,
# meshed by the plugin and solved by CalculiX through FreeCAD's own FEM machinery
# (material, 2-D element geometry, fixed and force constraints on geometry edges,
# FemToolsCcx write / run / load). Prints one JSON line for the test to check.
#
# Environment: CADQUAD_WORKDIR (an existing folder for CalculiX's files),
# CADQUAD_ORDER (1 or 2), CADQUAD_SIZE.
import json
import os

import CadQuadFreeCAD
import FreeCAD
import ObjectsFem
import Part
from femtools import ccxtools

L, W, T = 200.0, 20.0, 2.0  # mm
E, NU = 210000.0, 0.3  # MPa
F = 8000.0  # N

doc = FreeCAD.newDocument("tension")
obj = doc.addObject("Part::Feature", "Plate")
obj.Shape = Part.makePlane(L, W)  # in z = 0, from (0, 0) to (L, W)
doc.recompute()


def edge_name(pred):
    """The FreeCAD name of the one edge whose two ends satisfy ``pred``."""
    names = [f"Edge{k + 1}" for k, e in enumerate(obj.Shape.Edges) if all(pred(v.Point) for v in e.Vertexes)]
    assert len(names) == 1, names
    return names[0]


fixed_edge = edge_name(lambda p: abs(p.x) < 1e-9)
loaded_edge = edge_name(lambda p: abs(p.x - L) < 1e-9)
along_x = edge_name(lambda p: abs(p.y) < 1e-9)

analysis = ObjectsFem.makeAnalysis(doc, "Analysis")
solver = ObjectsFem.makeSolverCalculixCcxTools(doc, "CalculiX")
solver.AnalysisType = "static"
solver.GeometricalNonlinearity = "linear"
analysis.addObject(solver)
analysis.addObject(ObjectsFem.makeElementGeometry2D(doc, T, "Thickness"))
material = ObjectsFem.makeMaterialSolid(doc, "Steel")
mat = material.Material
mat["Name"] = "Steel"
mat["YoungsModulus"] = f"{E} MPa"
mat["PoissonRatio"] = f"{NU}"
material.Material = mat
analysis.addObject(material)
fixed = ObjectsFem.makeConstraintFixed(doc, "Fixed")
fixed.References = [(obj, fixed_edge)]
analysis.addObject(fixed)
force = ObjectsFem.makeConstraintForce(doc, "Pull")
force.References = [(obj, loaded_edge)]
force.Force = F
force.Direction = (obj, [along_x])  # along +x, the bottom edge's direction
force.Reversed = False
analysis.addObject(force)

mesh_obj = CadQuadFreeCAD.mesh_faces(
    obj, size=float(os.environ.get("CADQUAD_SIZE", "4")), order=int(os.environ.get("CADQUAD_ORDER", "1"))
)
analysis.addObject(mesh_obj)
doc.recompute()

fea = ccxtools.FemToolsCcx(analysis, solver)
fea.update_objects()
fea.setup_working_dir(os.environ["CADQUAD_WORKDIR"])
fea.setup_ccx()
problems = fea.check_prerequisites()
fea.write_inp_file()
rc = fea.ccx_run()
fea.load_results()
results = [o for o in analysis.Group if o.isDerivedFrom("Fem::FemResultObject")]
out = dict(problems=problems, rc=rc, inp=fea.inp_file_name, n_results=len(results), quads=mesh_obj.Quads)
if results:
    res = results[0]
    disp = {int(n): tuple(d) for n, d in zip(res.NodeNumbers, res.DisplacementVectors, strict=True)}
    ends = sorted(mesh_obj.FemMesh.getNodesByEdge(obj.Shape.Edges[int(loaded_edge[4:]) - 1]))
    clamped = sorted(mesh_obj.FemMesh.getNodesByEdge(obj.Shape.Edges[int(fixed_edge[4:]) - 1]))
    out.update(
        end_ux=[disp[n][0] for n in ends],
        clamped_max=max(max(abs(c) for c in disp[n]) for n in clamped),
        expected=F * L / (E * W * T),
        nodes=mesh_obj.FemMesh.NodeCount,
    )
with open(fea.inp_file_name) as fh:
    out["element_types"] = sorted(
        {line.split("TYPE=")[1].split(",")[0].strip() for line in fh if "TYPE=" in line.upper()}
    )
print("CADQUAD-RESULT " + json.dumps(out))
