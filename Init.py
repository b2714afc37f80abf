# LineGear add-on: FreeCAD runs this file at start-up (GUI and console).
# Thin shim: the add-on lives in the ``freecad.linegear`` package; nothing is imported here so
# that a broken optional dependency can never stop FreeCAD from starting.
