# Run by tests/test_freecad.py (and docs/freecad_screenshots.sh) in FreeCAD's GUI under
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


def grab_window(path):
    """The whole FreeCAD window as a PNG. Under Xvfb a widget grab leaves the OpenGL
    3-D view blank, so the view is rendered off-screen and painted into its place."""
    mw = Gui.getMainWindow()
    picture = mw.grab()
    area = mw.findChild(QtGui.QMdiArea)
    sub = area.activeSubWindow() if area is not None else None
    target = sub.widget() if sub is not None else area
    rect = QtCore.QRect(target.mapTo(mw, QtCore.QPoint(0, 0)), target.size())
    tmp = path + ".view.png"
    Gui.activeDocument().activeView().saveImage(tmp, rect.width(), rect.height(), "White")
    painter = QtGui.QPainter(picture)
    painter.drawImage(rect, QtGui.QImage(tmp))
    painter.end()
    os.remove(tmp)
    picture.save(path)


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
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        Gui.Selection.clearSelection()
        for name in top + front:
            Gui.Selection.addSelection(doc.Name, obj.Name, name)
        Gui.runCommand(CadQuadGui.COMMAND)
        panel = CadQuadGui.last_panel
        Gui.updateGui()
        if os.environ.get("CADQUAD_PANEL"):  # the task panel, as the user sees it
            grab_window(os.environ["CADQUAD_PANEL"])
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
        Gui.Selection.clearSelection()
        view.viewIsometric()
        view.fitAll()
        Gui.updateGui()
        shot = os.environ["CADQUAD_SHOT"]
        view.saveImage(shot, 1200, 800, "White")
        out["shot"] = shot
        window = os.environ.get("CADQUAD_WINDOW")
        if window:  # the whole FreeCAD window: the tree, the workbench's toolbar
            Gui.Selection.clearSelection()
            Gui.updateGui()
            grab_window(window)
        # The command is one undoable step.
        doc.undo()
        out["after_undo"] = [o.TypeId for o in doc.Objects]
        # A curved face selected: the panel says which, in its message box (recorded
        # here instead of shown: a modal box would wait for a click), and keeps open.
        said = []
        QtGui.QMessageBox.critical = lambda parent, title, text: said.append(text)
        curved = next(
            f"Face{i + 1}" for i, f in enumerate(shape.Faces) if f.Surface.TypeId != "Part::GeomPlane"
        )
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, obj.Name, curved)
        Gui.runCommand(CadQuadGui.COMMAND)
        out["curved_accepted"] = bool(CadQuadGui.last_panel.accept())
        out["curved_said"] = said
        out["curved_objects"] = [o.TypeId for o in doc.Objects]
        Gui.Control.closeDialog()
        # A refinement: the top faces to mesh, finer near the bore's wall (a curved face,
        # selected) and the top front edge (selected), through the panel's two fields.
        bore = max(
            (i for i, f in enumerate(shape.Faces) if f.Surface.TypeId != "Part::GeomPlane"),
            key=lambda i: shape.Faces[i].Area,
        )
        edge = next(
            j
            for j, e in enumerate(shape.Edges)
            if e.Curve.TypeId == "Part::GeomLine"
            and all(abs(v.Point.y) < 1e-9 and abs(v.Point.z - 5) < 1e-9 for v in e.Vertexes)
        )
        Gui.Selection.clearSelection()
        for name in top + [f"Face{bore + 1}", f"Edge{edge + 1}"]:
            Gui.Selection.addSelection(doc.Name, obj.Name, name)
        Gui.runCommand(CadQuadGui.COMMAND)
        panel = CadQuadGui.last_panel
        panel.size.setValue(float(os.environ.get("CADQUAD_SIZE", "2.5")))
        panel.refine_size.setValue(0.6)
        panel.growth.setValue(1.25)
        out["refine_panel_near"] = panel.near
        out["refine_panel_faces"] = panel.faces
        out["refine_accepted"] = bool(panel.accept())
        out["refine_said"] = said[1:]
        refined = panel.result
        out.update(
            refine_quads=refined.Quads,
            refine_faces=list(refined.Faces),
            refine_near=list(refined.RefineNear),
            refine_size=float(refined.RefineSize),
            refine_growth=float(refined.Growth),
            refine_bore=f"Face{bore + 1}",
            refine_edge=f"Edge{edge + 1}",
            top=top,
        )
    except Exception:
        out["error"] = traceback.format_exc()
    print("CADQUAD-RESULT " + json.dumps(out), flush=True)
    FreeCAD.Console.PrintMessage("CADQUAD-RESULT " + json.dumps(out) + "\n")
    with open(os.environ["CADQUAD_SHOT"] + ".json", "w") as fh:
        json.dump(out, fh)
    QtGui.QApplication.instance().quit()


QtCore.QTimer.singleShot(0, run)
