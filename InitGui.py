# LineGear add-on: FreeCAD runs this file when the GUI starts.
# Thin shim: the workbench is registered once, by freecad/linegear/init_gui.py, which FreeCAD
# imports right after this file (both run; registering here too would fail with
# "already exists").  Nothing is imported here.
