# Run by tests/test_freecad.py (and docs/freecad_screenshot.sh) in FreeCAD's GUI under
# Xvfb: build a plate with holes, select two of its faces, run the workbench's command
# "Quad-mesh selected faces", accept its task panel, save a screenshot, quit.
#
# Environment: CADQUAD_SHOT (the PNG to write), CADQUAD_SIZE.
import json
import os
import traceback

import FreeCAD
import FreeCADGui as Gui
import Part
from PySide import QtCore, QtGui


def run():
    out = {}
    try:
        Gui.activateWorkbench("CadQuadWorkbench")
        import CadQuadGui

        doc = FreeCAD.newDocument("plate")
        shape = Part.makeBox(100, 60, 5)
        for x, y, r in [(20, 15, 5), (80, 15, 5), (20, 45, 5), (80, 45, 5), (50, 30, 12)]:
            shape = shape.cut(Part.makeCylinder(r, 5, FreeCAD.Vector(x, y, 0)))
        obj = doc.addObject("Part::Feature", "Plate")
        obj.Shape = shape
        doc.recompute()
        top = [
            f"Face{i + 1}"
            for i, f in enumerate(shape.Faces)
            if f.Surface.TypeId == "Part::GeomPlane" and abs(f.CenterOfMass.z - 5) < 1e-9
        ]
        front = [
            f"Face{i + 1}"
            for i, f in enumerate(shape.Faces)
            if f.Surface.TypeId == "Part::GeomPlane" and abs(f.CenterOfMass.y) < 1e-9
        ]
        Gui.Selection.clearSelection()
        for name in top + front:
            Gui.Selection.addSelection(doc.Name, obj.Name, name)
        Gui.runCommand(CadQuadGui.COMMAND)
        panel = CadQuadGui.last_panel
        out["panel_faces"] = panel.faces
        panel.size.setValue(float(os.environ.get("CADQUAD_SIZE", "2.5")))
        panel.order.setCurrentIndex(0)
        out["accepted"] = bool(panel.accept())
        mesh_obj = panel.result
        out.update(
            quads=mesh_obj.Quads,
            faces=list(mesh_obj.Faces),
            type_id=mesh_obj.TypeId,
            nodes=mesh_obj.FemMesh.NodeCount,
        )
        obj.ViewObject.Transparency = 70
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        Gui.updateGui()
        shot = os.environ["CADQUAD_SHOT"]
        view.saveImage(shot, 1200, 800, "White")
        out["shot"] = shot
    except Exception:
        out["error"] = traceback.format_exc()
    print("CADQUAD-RESULT " + json.dumps(out), flush=True)
    FreeCAD.Console.PrintMessage("CADQUAD-RESULT " + json.dumps(out) + "\n")
    with open(os.environ["CADQUAD_SHOT"] + ".json", "w") as fh:
        json.dump(out, fh)
    QtGui.QApplication.instance().quit()


QtCore.QTimer.singleShot(0, run)
