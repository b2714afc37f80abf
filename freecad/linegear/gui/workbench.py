"""The LineGear workbench: toolbar, menu, and a document observer that gives pairs created by
scripts their view provider."""
import FreeCAD
import FreeCADGui

from . import icon

TITLE = "LineGear"


class _PairViewAttacher:
    """Pairs made by ``model.make_pair`` from a script have no view provider yet: attach it
    after their first recompute, and give new wheels and curves a display mode."""

    def slotRecomputedObject(self, obj):
        from .common import is_pair, owning_pair
        if getattr(obj, "ViewObject", None) is None:
            return
        if is_pair(obj):
            if getattr(obj.ViewObject, "Proxy", None) is None:
                from .view_provider import attach
                attach(obj)
        elif owning_pair(obj) is not None and obj.ViewObject.Proxy is None:
            # during the recompute its view provider is not complete: style it right after
            from .qt import QtCore
            doc, name = obj.Document.Name, obj.Name
            QtCore.QTimer.singleShot(0, lambda: _style_later(doc, name))


def _style_later(doc_name, obj_name):
    doc = FreeCAD.listDocuments().get(doc_name)
    obj = doc.getObject(obj_name) if doc is not None else None
    if obj is not None:
        from .view_provider import style_child
        style_child(obj)


_attacher = None


class LineGearWorkbench(FreeCADGui.Workbench):
    MenuText = TITLE
    ToolTip = ("Line gears (space-curve meshing gears) with coplanar axes and controllable "
               "sliding rate (Chen, Li, Xie & Lyu 2018)")
    Icon = icon("LineGear")

    def Initialize(self):
        global _attacher
        from . import commands
        commands.register()
        self.appendToolbar(TITLE, commands.TOOLBAR)
        self.appendMenu(TITLE, [c for c in commands.TOOLBAR if c != "Separator"])
        if _attacher is None:
            _attacher = _PairViewAttacher()
            FreeCAD.addDocumentObserver(_attacher)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def ContextMenu(self, recipient):
        from . import commands
        if recipient == "Tree":
            self.appendContextMenu("", [c for c in commands.TOOLBAR if c != "Separator"])

    def GetClassName(self):
        return "Gui::PythonWorkbench"
