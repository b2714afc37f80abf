"""Qt modules for every FreeCAD LineGear supports: FreeCAD's own ``PySide`` shim (0.21, 1.x:
PySide2 or PySide6 underneath) or PySide2 directly (0.20, whose shim has no QtWidgets)."""
try:
    from PySide import QtCore, QtGui, QtWidgets          # FreeCAD ≥ 0.21
except ImportError:
    from PySide2 import QtCore, QtGui, QtWidgets         # FreeCAD 0.20

__all__ = ["QtCore", "QtGui", "QtWidgets"]


def is_valid(obj):
    """False when the C++ object behind a Qt wrapper is gone (PySide can hand out such stale
    wrappers, e.g. from findChildren after FreeCAD rebuilt its task-dialog buttons)."""
    if obj is None:
        return False
    for name in ("shiboken6", "shiboken2", "shiboken"):
        try:
            shiboken = __import__(name)
            return bool(shiboken.isValid(obj))
        except (ImportError, AttributeError):
            continue
    try:
        obj.objectName()
        return True
    except RuntimeError:
        return False
