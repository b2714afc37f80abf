"""LineGear GUI layer (FreeCADGui): the workbench, its commands, task panels and view providers.

Importing this package imports nothing heavy; every optional dependency (matplotlib, scipy,
pyserial) is imported inside the command or panel that needs it."""
import os

ADDON_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
ICON_DIR = os.path.join(ADDON_DIR, "resources", "icons")


def icon(name):
    """Absolute path of ``resources/icons/<name>.svg``."""
    return os.path.join(ICON_DIR, name + ".svg")
