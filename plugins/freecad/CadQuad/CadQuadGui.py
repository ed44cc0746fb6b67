"""The GUI command "Quad-mesh selected faces" and its task panel."""

import time

import CadQuadResources
import FreeCAD
import FreeCADGui as Gui

COMMAND = "CadQuad_MeshFaces"

#: The panel last opened (scripts and tests drive it through this).
last_panel = None


def selected_faces():
    """The Part object selected and its selected faces (``[]``: none chosen, so all
    planar faces), or ``(None, [])`` when nothing with a shape is selected."""
    for sel in Gui.Selection.getSelectionEx():
        obj = sel.Object
        if getattr(obj, "Shape", None) is None or obj.Shape.isNull():
            continue
        faces = sorted({n for n in sel.SubElementNames if n.startswith("Face")}, key=lambda n: int(n[4:]))
        return obj, faces
    return None, []


def _default_size(shape) -> float:
    """A twentieth of the bounding box's diagonal, rounded to two significant figures."""
    d = shape.BoundBox.DiagonalLength / 20.0
    return float(f"{d:.2g}") if d > 0 else 1.0


class TaskPanel:
    """Size, scheme, smoothing and element order; OK meshes, Cancel does nothing."""

    def __init__(self, obj, faces):
        import CadQuadFreeCAD
        from PySide import QtGui

        self.obj, self.faces, self.result = obj, faces, None
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Quad-mesh faces")
        self.form.setWindowIcon(QtGui.QIcon(CadQuadResources.ICON))
        layout = QtGui.QFormLayout(self.form)
        chosen = ", ".join(faces) if faces else "all planar faces"
        what = QtGui.QLabel(f"{obj.Label}: {chosen}")
        what.setWordWrap(True)
        layout.addRow("Faces", what)
        self.size = QtGui.QDoubleSpinBox()
        self.size.setDecimals(4)
        self.size.setRange(1e-6, 1e9)
        self.size.setValue(_default_size(obj.Shape))
        self.size.setSuffix(" mm")
        self.size.setToolTip("No quad edge longer than this")
        layout.addRow("Size", self.size)
        self.scheme = QtGui.QComboBox()
        self.scheme.addItems(list(CadQuadFreeCAD.SCHEMES))
        self.scheme.setToolTip("pieces: merged triangle pairs split as in the paper (best quality)")
        layout.addRow("Scheme", self.scheme)
        self.smooth = QtGui.QCheckBox("interior nodes")
        self.smooth.setChecked(True)
        layout.addRow("Smooth", self.smooth)
        self.order = QtGui.QComboBox()
        self.order.addItems(["1: 4-node quads", "2: 8-node quads"])
        layout.addRow("Order", self.order)

    def options(self):
        return dict(
            size=self.size.value(),
            scheme=self.scheme.currentText(),
            smooth=self.smooth.isChecked(),
            order=self.order.currentIndex() + 1,
        )

    def accept(self):
        import CadQuadFreeCAD
        from PySide import QtCore, QtGui

        doc = self.obj.Document
        what = ", ".join(self.faces) if self.faces else "all planar faces"
        Gui.getMainWindow().statusBar().showMessage(f"CadQuad: meshing {self.obj.Label} ({what})...")
        Gui.updateGui()
        start = time.perf_counter()
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        doc.openTransaction("Quad mesh")  # one step for Edit > Undo
        try:
            self.result = CadQuadFreeCAD.mesh_faces(self.obj, self.faces or None, **self.options())
        except Exception as exc:  # cadquad's errors name the problem: show it, keep the panel
            doc.abortTransaction()
            QtGui.QApplication.restoreOverrideCursor()
            Gui.getMainWindow().statusBar().clearMessage()
            FreeCAD.Console.PrintError(f"CadQuad: {exc}\n")
            QtGui.QMessageBox.critical(self.form, "Quad mesh", str(exc))
            return False
        _show(self.result)
        doc.commitTransaction()
        QtGui.QApplication.restoreOverrideCursor()
        FreeCAD.Console.PrintMessage(
            f"CadQuad: {self.result.Quads} quads on {len(self.result.Faces)} faces of {self.obj.Label} "
            f"in {time.perf_counter() - start:.2f} s, scaled Jacobian worst {self.result.MinScaledJacobian:.3f}, "
            f"mean {self.result.MeanScaledJacobian:.3f}\n"
        )
        Gui.getMainWindow().statusBar().clearMessage()
        Gui.Control.closeDialog()
        return True

    def reject(self):
        Gui.Control.closeDialog()
        return True


def _show(mesh_obj):
    """Show the mesh with its element edges, in the active FEM analysis if there is one."""
    vo = mesh_obj.ViewObject
    if vo is not None and "Faces & Wireframe" in vo.listDisplayModes():
        vo.DisplayMode = "Faces & Wireframe"
    try:
        import FemGui

        analysis = FemGui.getActiveAnalysis()
    except Exception:  # no FEM workbench, or no active analysis
        analysis = None
    if analysis is not None:
        analysis.addObject(mesh_obj)
    FreeCAD.ActiveDocument.recompute()


class MeshFacesCommand:
    def GetResources(self):
        return {
            "Pixmap": CadQuadResources.ICON,
            "MenuText": "Quad-mesh selected faces",
            "ToolTip": "Mesh the selected planar faces (all planar faces of the selected object when "
            "none is selected) into quadrilaterals with cadquad, as a FEM mesh",
        }

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def Activated(self):
        global last_panel
        from PySide import QtGui

        obj, faces = selected_faces()
        if obj is None:
            QtGui.QMessageBox.information(
                Gui.getMainWindow(), "Quad mesh", "Select a Part object, or some of its planar faces, first."
            )
            return
        try:
            last_panel = TaskPanel(obj, faces)
        except ImportError as exc:  # cadquad is not importable from FreeCAD's Python
            QtGui.QMessageBox.critical(
                Gui.getMainWindow(), "Quad mesh", f"{exc}\n\nRun plugins/freecad/install.sh from cadquad."
            )
            return
        Gui.Control.showDialog(last_panel)


Gui.addCommand(COMMAND, MeshFacesCommand())
