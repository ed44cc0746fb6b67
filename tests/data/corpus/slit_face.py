"""A planar face with a slit: its outer wire runs out along one edge and back along it.

A 40 x 40 mm square in the XY plane, (0, 0) .. (40, 40), with a straight slit from the
middle of its left side, (0, 20), to (22, 20): one edge that the outer wire traverses
twice, once in each direction (as a saw cut of zero width, or a split line, comes out of
some CAD exports). At the slit's tip the boundary turns straight back (the material
around the tip spans 360 degrees; the gap, seen as a cut-out, has a zero-degree corner
there), and at its root the slit meets the left side at two 90-degree corners. A Ø8 mm
hole at (28, 10). Written as a bare face (no solid) in OpenCascade's BREP format: a STEP
file holds the doubled edge too, but OpenCascade's STEP reader (which cadquad and Gmsh
use) heals it away, leaving a plain square with a hole.

Exercises: a wire running twice along one edge (issue 15's zero-degree corners).
Regenerate with ``python slit_face.py``; it writes ``slit_face.brep`` here.
"""

from _corpus import write_brep
from build123d import Face
from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex
from OCP.BRepLib import BRepLib
from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pln, gp_Pnt
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopoDS import TopoDS_Wire

SIDE, SLIT_Y, SLIT_TIP, HOLE_D, HOLE_AT = 40.0, 20.0, 22.0, 8.0, (28.0, 10.0)


def vertex(x, y):
    return BRepBuilderAPI_MakeVertex(gp_Pnt(x, y, 0)).Vertex()


corners = {
    "a": vertex(0, 0),
    "b": vertex(SIDE, 0),
    "c": vertex(SIDE, SIDE),
    "d": vertex(0, SIDE),
    "root": vertex(0, SLIT_Y),
    "tip": vertex(SLIT_TIP, SLIT_Y),
}


def line(u, v):
    return BRepBuilderAPI_MakeEdge(corners[u], corners[v]).Edge()


slit = line("root", "tip")
builder = BRep_Builder()
outer = TopoDS_Wire()
builder.MakeWire(outer)
# Counter-clockwise: along the bottom, up the right, back along the top, down the left
# side to the slit's root, out along the slit, back along it, and down to the start.
for e in (line("a", "b"), line("b", "c"), line("c", "d"), line("d", "root"), slit):
    builder.Add(outer, e)
builder.Add(outer, slit.Oriented(TopAbs_REVERSED))
builder.Add(outer, line("root", "a"))
circle = gp_Circ(gp_Ax2(gp_Pnt(*HOLE_AT, 0), gp_Dir(0, 0, -1)), HOLE_D / 2)  # clockwise: a hole
hole = TopoDS_Wire()
builder.MakeWire(hole)
builder.Add(hole, BRepBuilderAPI_MakeEdge(circle).Edge())
maker = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), outer)
maker.Add(hole)
topo_face = maker.Face()
BRepLib.BuildCurves3d_s(topo_face)
part = Face(topo_face)

if __name__ == "__main__":
    write_brep(part, __file__)
