"""The GUI command "Quad-mesh selected faces" and its task panel."""

import time

import CadQuadResources
import FreeCAD
import FreeCADGui as Gui

COMMAND = "CadQuad_MeshFaces"

#: The panel last opened (scripts and tests drive it through this).
last_panel = None


def _by_number(names, kind):
    return sorted(
        {n for n in names if n.startswith(kind) and n[len(kind) :].isdigit()},
        key=lambda n: int(n[len(kind) :]),
    )


def selected_faces():
    """The Part object selected and its selected faces (``[]``: none chosen, so all
    planar faces), or ``(None, [])`` when nothing with a shape is selected."""
    obj, faces, _ = selected()
    return obj, faces


def selected():
    """The Part object selected, its selected faces and its other selected sub-shapes
    (edges, vertices: what a refinement applies near), or ``(None, [], [])``."""
    for sel in Gui.Selection.getSelectionEx():
        obj = sel.Object
        if getattr(obj, "Shape", None) is None or obj.Shape.isNull():
            continue
        names = sel.SubElementNames
        return obj, _by_number(names, "Face"), _by_number(names, "Edge") + _by_number(names, "Vertex")
    return None, [], []


def _default_size(shape) -> float:
    """A twentieth of the bounding box's diagonal, rounded to two significant figures."""
    d = shape.BoundBox.DiagonalLength / 20.0
    return float(f"{d:.2g}") if d > 0 else 1.0


class TaskPanel:
    """Size, scheme, smoothing, element order and a refinement (a finer size and its
    growth near the selected edges, vertices and curved faces); OK meshes, Cancel does nothing."""

    def __init__(self, obj, faces, others=()):
        import CadQuadFreeCAD
        from PySide import QtGui

        self.obj, self.result = obj, None
        # Curved faces cannot be meshed; selected, they are what a refinement applies near.
        kinds = {n: CadQuadFreeCAD._kind(obj.Shape.Faces[int(n[4:]) - 1].Surface) for n in faces}
        self.curved = [n for n in faces if kinds[n] != "PLANE"]
        self.near = list(others) + self.curved
        self.all_faces = list(faces)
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
        near = QtGui.QLabel(", ".join(self.near) if self.near else "(select edges or curved faces)")
        near.setWordWrap(True)
        layout.addRow("Refine near", near)
        self.refine_size = QtGui.QDoubleSpinBox()
        self.refine_size.setDecimals(4)
        self.refine_size.setRange(0.0, 1e9)
        self.refine_size.setSpecialValueText("off")
        self.refine_size.setSuffix(" mm")
        self.refine_size.setToolTip("The element size at the selected edges and curved faces (off: none)")
        layout.addRow("Refinement size", self.refine_size)
        self.growth = QtGui.QDoubleSpinBox()
        self.growth.setDecimals(2)
        self.growth.setRange(1.0, 3.0)
        self.growth.setSingleStep(0.05)
        self.growth.setValue(1.2)
        self.growth.setToolTip("Neighbour size ratio away from the refinement (1.2: 20 % larger per element)")
        layout.addRow("Growth", self.growth)

    @property
    def faces(self):
        """The faces to mesh: the selected ones, less the curved ones a refinement applies near."""
        if self.refine_size.value() > 0:
            return [n for n in self.all_faces if n not in self.curved]
        return self.all_faces

    def options(self):
        out = dict(
            size=self.size.value(),
            scheme=self.scheme.currentText(),
            smooth=self.smooth.isChecked(),
            order=self.order.currentIndex() + 1,
        )
        if self.refine_size.value() > 0:
            out.update(
                refine_size=self.refine_size.value(), growth=self.growth.value(), refine_near=self.near
            )
        return out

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

        obj, faces, others = selected()
        if obj is None:
            QtGui.QMessageBox.information(
                Gui.getMainWindow(), "Quad mesh", "Select a Part object, or some of its planar faces, first."
            )
            return
        try:
            last_panel = TaskPanel(obj, faces, others)
        except ImportError as exc:  # cadquad is not importable from FreeCAD's Python
            QtGui.QMessageBox.critical(
                Gui.getMainWindow(), "Quad mesh", f"{exc}\n\nRun plugins/freecad/install.sh from cadquad."
            )
            return
        Gui.Control.showDialog(last_panel)


Gui.addCommand(COMMAND, MeshFacesCommand())
