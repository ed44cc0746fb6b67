# The CadQuad workbench: "Quad-mesh selected faces" (cadquad) for FreeCAD's GUI.
import FreeCADGui as Gui


class CadQuadWorkbench(Gui.Workbench):
    MenuText = "CadQuad"
    ToolTip = "All-quadrilateral meshes of planar faces (cadquad), for the FEM workbench"

    def __init__(self):
        import CadQuadResources

        self.__class__.Icon = CadQuadResources.ICON

    def Initialize(self):
        import CadQuadGui  # registers the command

        self.appendToolbar("CadQuad", [CadQuadGui.COMMAND])
        self.appendMenu("CadQuad", [CadQuadGui.COMMAND])

    def GetClassName(self):
        return "Gui::PythonWorkbench"


Gui.addWorkbench(CadQuadWorkbench())
