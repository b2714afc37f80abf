"""FreeCAD runs this after the top-level InitGui.py: the one place the workbench is
registered (registering twice raises "already exists")."""
import FreeCADGui

from .gui.workbench import LineGearWorkbench

if "LineGearWorkbench" not in FreeCADGui.listWorkbenches():
    FreeCADGui.addWorkbench(LineGearWorkbench())
