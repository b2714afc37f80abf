# Test helper add-on (tests/test_gui_nodeps.py links it into a throw-away FreeCAD user Mod dir):
# FreeCAD runs every add-on's Init.py before any InitGui.py, so from here on scipy, pyserial
# (serial) and matplotlib cannot be imported — a FreeCAD without them.
import sys as _sys


class _LineGearTestBlocker:
    names = ("scipy", "serial", "matplotlib")

    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] in self.names:
            raise ImportError("%s is not installed (blocked by the LineGear test)" % fullname)
        return None


for _name in list(_sys.modules):
    if _name.split(".")[0] in _LineGearTestBlocker.names:
        del _sys.modules[_name]
_sys.meta_path.insert(0, _LineGearTestBlocker())
