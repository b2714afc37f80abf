"""LineGear: a FreeCAD workbench for coplanar-axes line gears with controllable sliding rate.

Layers: ``core`` (numpy/scipy only), ``model`` (FreeCAD App), ``gui`` (FreeCADGui).
Importing this package imports nothing heavy.
"""
__version__ = "0.1.0"
